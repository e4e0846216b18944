# Built-in scenario (issue 11: moved from scenarios/catalogue.py, values unchanged).
# Format: docs/SCENARIOS.md.
name: roll_maneuver
domain: aerospace
description: >-
  Aircraft at 80 m/s: roll-rate pulse to 1.5 rad/s (0.3 s edges) into a 60 deg bank at 1-2 s
  and out again at 4-5 s, with a nose-up pitch coupling of -0.05 (p / 1.5)^2 rad/s (up to 4
  m/s^2 normal V x omega load): large roll rate with cross-axis rate and gravity rotating
  through y/z.
duration_s: 7.0
angular_velocity:
  x:
    - {kind: window, amplitude: 1.5, start_s: 1.0, end_s: 2.0, edge_s: 0.3}
    - {kind: window, amplitude: -1.5, start_s: 4.0, end_s: 5.0, edge_s: 0.3}
  y:   # -0.05 (p / 1.5)^2: each roll window squared (they do not overlap)
    - kind: window
      amplitude: -0.05
      start_s: 1.0
      end_s: 2.0
      edge_s: 0.3
      envelope: {kind: window, start_s: 1.0, end_s: 2.0, edge_s: 0.3}
    - kind: window
      amplitude: -0.05
      start_s: 4.0
      end_s: 5.0
      edge_s: 0.3
      envelope: {kind: window, start_s: 4.0, end_s: 5.0, edge_s: 0.3}
linear_velocity:
  x:
    - {kind: constant, value: 80.0}
cross_axis:
  - gyro_axis: x
    term: omega_dot
    note: >-
      d omega_x/dt up to 7.85 rad/s^2 on its own axis: the output lags by the group delay tau_g
      = 2.26 ms, an error of up to tau_g |d omega/dt| = 1.02 deg/s
  - gyro_axis: x
    term: g
    note: >-
      gravity along its a2 axis (y) up to 8.5 m/s^2 = 0.867 g: 0.0014 deg/s at 1.65e-3 deg/s/g
  - gyro_axis: y
    term: omega_dot
    note: >-
      d omega_y/dt up to 0.34 rad/s^2 on its own axis: the output lags by the group delay tau_g
      = 2.26 ms, an error of up to tau_g |d omega/dt| = 0.044 deg/s
  - gyro_axis: y
    term: omega_x_V
    note: >-
      (omega x V)_z (its a2 axis) up to 4 m/s^2: a static sense deflection the demodulator
      rejects; the rest, ADC quantisation, is up to 0.029 deg/s (7.3e-3 deg/s per m/s^2, the
      worse V x omega figure of docs/SENSOR.md)
  - gyro_axis: y
    term: g
    note: >-
      gravity along its a2 axis (z) up to 9.81 m/s^2 = 1 g: 0.0016 deg/s at 1.65e-3 deg/s/g
  - gyro_axis: z
    term: g
    note: >-
      gravity along its a2 axis (x) up to 0.51 m/s^2 = 0.052 g: 8.6e-05 deg/s at 1.65e-3 deg/s/g
