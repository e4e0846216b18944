# Built-in scenario (issue 11: moved from scenarios/catalogue.py, values unchanged).
# Format: docs/SCENARIOS.md.
name: launch_vibration
domain: aerospace
description: >-
  Axial thrust along body x ramped to 3 g (0.5 -> 1.5 s, speed to about 120 m/s) with angular
  vibration of three incommensurate tones per axis (0.05 / 0.035 / 0.025 rad/s at 10 sqrt(n)
  Hz, 14-64 Hz): high axial g with broadband cross-axis rates, and V x omega lateral vibration
  growing with the speed to about 1.2 g. Starts level, so gravity stays along body z.
duration_s: 5.0
angular_velocity:   # three tones per axis at 10 sqrt(n) Hz
  x:
    - {kind: sine, amplitude: 0.05, frequency_hz: 14.142135623730951, phase_rad: 0.0,  # 10 sqrt(2)
       envelope: {kind: ramp, start_s: 0.5, width_s: 1.0}}
    - {kind: sine, amplitude: 0.035, frequency_hz: 26.457513110645905, phase_rad: 1.0,  # 10 sqrt(7)
       envelope: {kind: ramp, start_s: 0.5, width_s: 1.0}}
    - {kind: sine, amplitude: 0.025, frequency_hz: 53.85164807134504, phase_rad: 2.0,  # 10 sqrt(29)
       envelope: {kind: ramp, start_s: 0.5, width_s: 1.0}}
  y:
    - {kind: sine, amplitude: 0.05, frequency_hz: 17.32050807568877, phase_rad: 0.5,  # 10 sqrt(3)
       envelope: {kind: ramp, start_s: 0.5, width_s: 1.0}}
    - {kind: sine, amplitude: 0.035, frequency_hz: 33.166247903553995, phase_rad: 1.5,  # 10 sqrt(11)
       envelope: {kind: ramp, start_s: 0.5, width_s: 1.0}}
    - {kind: sine, amplitude: 0.025, frequency_hz: 60.82762530298219, phase_rad: 2.5,  # 10 sqrt(37)
       envelope: {kind: ramp, start_s: 0.5, width_s: 1.0}}
  z:
    - {kind: sine, amplitude: 0.05, frequency_hz: 22.360679774997898, phase_rad: 0.3,  # 10 sqrt(5)
       envelope: {kind: ramp, start_s: 0.5, width_s: 1.0}}
    - {kind: sine, amplitude: 0.035, frequency_hz: 36.05551275463989, phase_rad: 1.3,  # 10 sqrt(13)
       envelope: {kind: ramp, start_s: 0.5, width_s: 1.0}}
    - {kind: sine, amplitude: 0.025, frequency_hz: 64.03124237432849, phase_rad: 2.3,  # 10 sqrt(41)
       envelope: {kind: ramp, start_s: 0.5, width_s: 1.0}}
linear_velocity:
  x:   # 3 g_n = 3 x 9.80665 m/s^2 ramped in
    - {kind: ramp_integral, slope: 29.41995, start_s: 0.5, width_s: 1.0}
cross_axis:
  - gyro_axis: x
    term: omega_dot
    note: >-
      d omega_x/dt up to 18.6 rad/s^2 on its own axis: the output lags by the group delay tau_g
      = 2.26 ms, an error of up to tau_g |d omega/dt| = 2.41 deg/s
  - gyro_axis: x
    term: omega_x_V
    note: >-
      (omega x V)_y (its a2 axis) up to 11.7 m/s^2: a static sense deflection the demodulator
      rejects; the rest, ADC quantisation, is up to 0.085 deg/s (7.3e-3 deg/s per m/s^2, the
      worse V x omega figure of docs/SENSOR.md)
  - gyro_axis: x
    term: g
    note: >-
      gravity along its a2 axis (y) up to 0.00824 m/s^2 = 0.000841 g: 1.4e-06 deg/s at 1.65e-3
      deg/s/g
  - gyro_axis: y
    term: omega_dot
    note: >-
      d omega_y/dt up to 22.2 rad/s^2 on its own axis: the output lags by the group delay tau_g
      = 2.26 ms, an error of up to tau_g |d omega/dt| = 2.87 deg/s
  - gyro_axis: y
    term: omega_x_V
    note: >-
      (omega x V)_z (its a2 axis) up to 12 m/s^2: a static sense deflection the demodulator
      rejects; the rest, ADC quantisation, is up to 0.088 deg/s (7.3e-3 deg/s per m/s^2, the
      worse V x omega figure of docs/SENSOR.md)
  - gyro_axis: y
    term: g
    note: >-
      gravity along its a2 axis (z) up to 9.81 m/s^2 = 1 g: 0.0016 deg/s at 1.65e-3 deg/s/g
  - gyro_axis: z
    term: omega_dot
    note: >-
      d omega_z/dt up to 25 rad/s^2 on its own axis: the output lags by the group delay tau_g =
      2.26 ms, an error of up to tau_g |d omega/dt| = 3.23 deg/s
  - gyro_axis: z
    term: V_dot
    note: >-
      dV_x/dt (its a2 axis) up to 29.4 m/s^2 = 3 g: steady g-sensitivity 1.65e-3 deg/s/g gives
      0.005 deg/s (a step would ring up to 17.2 deg/s/g, 51.6 deg/s; these smooth onsets excite
      far less)
  - gyro_axis: z
    term: g
    note: >-
      gravity along its a2 axis (x) up to 0.00677 m/s^2 = 0.00069 g: 1.1e-06 deg/s at 1.65e-3
      deg/s/g
