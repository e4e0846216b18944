# Built-in scenario (issue 11: moved from scenarios/catalogue.py, values unchanged).
# Format: docs/SCENARIOS.md.
name: coning
domain: aerospace
description: >-
  Classic coning, half-angle beta = 0.02 rad about world x at Omega = 2 pi 5 Hz (beta ramped
  in over 0.4 s, C2), no translation: transverse rates Omega sin(beta) = 0.63 rad/s in
  quadrature and the rectified coning rate -Omega (1 - cos beta) = -6.3e-3 rad/s about body x.
duration_s: 4.0
coning: {half_angle_rad: 0.02, frequency_hz: 5.0, ramp_s: 0.4}
cross_axis:
  - gyro_axis: x
    term: omega_dot
    note: >-
      d omega_x/dt up to 0.0396 rad/s^2 on its own axis: the output lags by the group delay
      tau_g = 2.26 ms, an error of up to tau_g |d omega/dt| = 0.00513 deg/s
  - gyro_axis: x
    term: g
    note: >-
      gravity along its a2 axis (y) up to 0.000985 m/s^2 = 0.0001 g: 1.7e-07 deg/s at 1.65e-3
      deg/s/g
  - gyro_axis: y
    term: omega_dot
    note: >-
      d omega_y/dt up to 19.7 rad/s^2 on its own axis: the output lags by the group delay tau_g
      = 2.26 ms, an error of up to tau_g |d omega/dt| = 2.56 deg/s
  - gyro_axis: y
    term: g
    note: >-
      gravity along its a2 axis (z) up to 9.81 m/s^2 = 1 g: 0.0016 deg/s at 1.65e-3 deg/s/g
  - gyro_axis: z
    term: omega_dot
    note: >-
      d omega_z/dt up to 20.1 rad/s^2 on its own axis: the output lags by the group delay tau_g
      = 2.26 ms, an error of up to tau_g |d omega/dt| = 2.6 deg/s
  - gyro_axis: z
    term: g
    note: >-
      gravity along its a2 axis (x) up to 0.196 m/s^2 = 0.02 g: 3.3e-05 deg/s at 1.65e-3 deg/s/g
