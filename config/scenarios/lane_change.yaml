# Built-in scenario (issue 11: moved from scenarios/catalogue.py, values unchanged).
# Format: docs/SCENARIOS.md.
name: lane_change
domain: automotive
description: >-
  Double lane change at 25 m/s: each lane change is a +/- pair of 1 s raised-cosine yaw-rate
  pulses of 0.25 rad/s (3.1 m offset, 6.25 m/s^2 peak lateral), there at 1-3 s and back at
  4.5-6.5 s, with a synthetic roll rate of -0.1 times the yaw rate (a kinematic cross-axis
  input, not a suspension roll model): transient yaw/roll cross-coupling with lateral specific
  force.
duration_s: 8.0
angular_velocity:
  x:   # -0.1 times the yaw rate
    - {kind: pulse, amplitude: -0.025, start_s: 1.0, width_s: 1.0}
    - {kind: pulse, amplitude: 0.025, start_s: 2.0, width_s: 1.0}
    - {kind: pulse, amplitude: 0.025, start_s: 4.5, width_s: 1.0}
    - {kind: pulse, amplitude: -0.025, start_s: 5.5, width_s: 1.0}
  z:
    - {kind: pulse, amplitude: 0.25, start_s: 1.0, width_s: 1.0}
    - {kind: pulse, amplitude: -0.25, start_s: 2.0, width_s: 1.0}
    - {kind: pulse, amplitude: -0.25, start_s: 4.5, width_s: 1.0}
    - {kind: pulse, amplitude: 0.25, start_s: 5.5, width_s: 1.0}
linear_velocity:
  x:
    - {kind: constant, value: 25.0}
cross_axis:
  - gyro_axis: x
    term: omega_dot
    note: >-
      d omega_x/dt up to 0.0785 rad/s^2 on its own axis: the output lags by the group delay
      tau_g = 2.26 ms, an error of up to tau_g |d omega/dt| = 0.0102 deg/s
  - gyro_axis: x
    term: omega_x_V
    note: >-
      (omega x V)_y (its a2 axis) up to 6.25 m/s^2: a static sense deflection the demodulator
      rejects; the rest, ADC quantisation, is up to 0.046 deg/s (7.3e-3 deg/s per m/s^2, the
      worse V x omega figure of docs/SENSOR.md)
  - gyro_axis: x
    term: g
    note: >-
      gravity along its a2 axis (y) up to 0.122 m/s^2 = 0.0125 g: 2.1e-05 deg/s at 1.65e-3
      deg/s/g
  - gyro_axis: y
    term: g
    note: >-
      gravity along its a2 axis (z) up to 9.81 m/s^2 = 1 g: 0.0016 deg/s at 1.65e-3 deg/s/g
  - gyro_axis: z
    term: omega_dot
    note: >-
      d omega_z/dt up to 0.785 rad/s^2 on its own axis: the output lags by the group delay tau_g
      = 2.26 ms, an error of up to tau_g |d omega/dt| = 0.102 deg/s
  - gyro_axis: z
    term: g
    note: >-
      gravity along its a2 axis (x) up to 0.00765 m/s^2 = 0.00078 g: 1.3e-06 deg/s at 1.65e-3
      deg/s/g
