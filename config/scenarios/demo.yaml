# The scenario publisher's demo (make run), as it was written in ros/scenario_publisher.py
# before issue 11: the publisher loops it every 10 s. Format: docs/SCENARIOS.md.
name: demo
domain: automotive
description: >-
  The make-run demo, 10 s (looped by the publisher): 1 s at rest; 1-4 s a 0.5 rad/s yaw rate
  (0.2 s raised-cosine edges); 4-7 s a turn at 5 m/s (0.5 s edges) with a yaw rate of
  sin^2(pi (t - 4) / 3) rad/s; 7-10 s rolling at 0.3 sin(pi (t - 7)) rad/s (0.3 s edges).
duration_s: 10.0
angular_velocity:
  x:
    - {kind: sine, amplitude: 0.3, frequency_hz: 0.5, phase_rad: -21.991148575128552,  # -7 pi
       envelope: {kind: window, start_s: 7.0, end_s: 10.0, edge_s: 0.3}}
  z:
    - {kind: window, amplitude: 0.5, start_s: 1.0, end_s: 4.0, edge_s: 0.2}
    - {kind: pulse, amplitude: 1.0, start_s: 4.0, width_s: 3.0}   # sin^2(pi x), x = (t - 4) / 3
linear_velocity:
  x:
    - {kind: window, amplitude: 5.0, start_s: 4.0, end_s: 7.0, edge_s: 0.5}
cross_axis:
  - gyro_axis: x
    term: omega_dot
    note: >-
      d omega_x/dt up to 1.37 rad/s^2 on its own axis: the output lags by the group delay tau_g
      = 2.26 ms, an error of up to tau_g |d omega/dt| = 0.178 deg/s
  - gyro_axis: x
    term: omega_x_V
    note: >-
      (omega x V)_y (its a2 axis) up to 5 m/s^2: a static sense deflection the demodulator
      rejects; the rest, ADC quantisation, is up to 0.036 deg/s (7.3e-3 deg/s per m/s^2, the
      worse V x omega figure of docs/SENSOR.md)
  - gyro_axis: x
    term: g
    note: >-
      gravity along its a2 axis (y) up to 1.74 m/s^2 = 0.178 g: 0.00029 deg/s at 1.65e-3 deg/s/g
  - gyro_axis: y
    term: g
    note: >-
      gravity along its a2 axis (z) up to 9.81 m/s^2 = 1 g: 0.0016 deg/s at 1.65e-3 deg/s/g
  - gyro_axis: z
    term: omega_dot
    note: >-
      d omega_z/dt up to 3.93 rad/s^2 on its own axis: the output lags by the group delay tau_g
      = 2.26 ms, an error of up to tau_g |d omega/dt| = 0.508 deg/s
  - gyro_axis: z
    term: V_dot
    note: >-
      dV_x/dt (its a2 axis) up to 15.7 m/s^2 = 1.6 g: steady g-sensitivity 1.65e-3 deg/s/g gives
      0.0026 deg/s (a step would ring up to 17.2 deg/s/g, 27.6 deg/s; these smooth onsets excite
      far less)
