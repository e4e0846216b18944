# Built-in scenario (issue 11: moved from scenarios/catalogue.py, values unchanged).
# Format: docs/SCENARIOS.md.
name: yaw_at_speed
domain: automotive
description: >-
  Forward speed V1 = 20 m/s with the yaw rate ramped (0.5 -> 1.5 s) into a steady 0.5 rad/s
  turn: the V x omega (Coriolis) cross term of Section 5.5 of the paper, 10 m/s^2 (about 1 g,
  a hard turn) centripetal specific force along +y on top of 1 g along z.
duration_s: 10.0
angular_velocity:
  z:
    - {kind: ramp, amplitude: 0.5, start_s: 0.5, width_s: 1.0}
linear_velocity:
  x:
    - {kind: constant, value: 20.0}
cross_axis:
  - gyro_axis: x
    term: omega_x_V
    note: >-
      (omega x V)_y (its a2 axis) up to 10 m/s^2: a static sense deflection the demodulator
      rejects; the rest, ADC quantisation, is up to 0.073 deg/s (7.3e-3 deg/s per m/s^2, the
      worse V x omega figure of docs/SENSOR.md)
  - gyro_axis: y
    term: g
    note: >-
      gravity along its a2 axis (z) up to 9.81 m/s^2 = 1 g: 0.0016 deg/s at 1.65e-3 deg/s/g
  - gyro_axis: z
    term: omega_dot
    note: >-
      d omega_z/dt up to 0.785 rad/s^2 on its own axis: the output lags by the group delay tau_g
      = 2.26 ms, an error of up to tau_g |d omega/dt| = 0.102 deg/s
