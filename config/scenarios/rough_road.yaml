# Built-in scenario (issue 11: moved from scenarios/catalogue.py, values unchanged).
# Format: docs/SCENARIOS.md.
name: rough_road
domain: automotive
description: >-
  15 m/s on a rough road: roll and pitch rate vibration of 0.08 / 0.10 rad/s at 1.7 / 2.3 Hz
  (body modes) plus 0.04 / 0.05 rad/s at 11.7 / 12.3 Hz (wheel hop), heave velocity 0.15 m/s
  at 1.5 Hz and 0.02 m/s at 12 Hz, slow yaw 0.05 rad/s at 0.1 Hz, all ramped in over 1 s. V
  stays along the body axes (the body follows the road undulation), so the pitch rate adds a V
  x omega heave of up to 2.3 m/s^2: vibration rectification and g-sensitivity.
duration_s: 10.0
angular_velocity:
  x:
    - {kind: cosine, amplitude: 0.08, frequency_hz: 1.7, envelope: {kind: ramp, start_s: 0.0, width_s: 1.0}}
    - {kind: cosine, amplitude: 0.04, frequency_hz: 11.7, envelope: {kind: ramp, start_s: 0.0, width_s: 1.0}}
  y:
    - {kind: cosine, amplitude: 0.10, frequency_hz: 2.3, envelope: {kind: ramp, start_s: 0.0, width_s: 1.0}}
    - {kind: cosine, amplitude: 0.05, frequency_hz: 12.3, envelope: {kind: ramp, start_s: 0.0, width_s: 1.0}}
  z:
    - {kind: sine, amplitude: 0.05, frequency_hz: 0.1, envelope: {kind: ramp, start_s: 0.0, width_s: 1.0}}
linear_velocity:
  x:
    - {kind: constant, value: 15.0}
  z:
    - {kind: cosine, amplitude: 0.15, frequency_hz: 1.5, envelope: {kind: ramp, start_s: 0.0, width_s: 1.0}}
    - {kind: cosine, amplitude: 0.02, frequency_hz: 12.0, envelope: {kind: ramp, start_s: 0.0, width_s: 1.0}}
cross_axis:
  - gyro_axis: x
    term: omega_dot
    note: >-
      d omega_x/dt up to 3.8 rad/s^2 on its own axis: the output lags by the group delay tau_g =
      2.26 ms, an error of up to tau_g |d omega/dt| = 0.491 deg/s
  - gyro_axis: x
    term: omega_x_V
    note: >-
      (omega x V)_y (its a2 axis) up to 0.764 m/s^2: a static sense deflection the demodulator
      rejects; the rest, ADC quantisation, is up to 0.0056 deg/s (7.3e-3 deg/s per m/s^2, the
      worse V x omega figure of docs/SENSOR.md)
  - gyro_axis: x
    term: g
    note: >-
      gravity along its a2 axis (y) up to 0.0821 m/s^2 = 0.00838 g: 1.4e-05 deg/s at 1.65e-3
      deg/s/g
  - gyro_axis: y
    term: omega_dot
    note: >-
      d omega_y/dt up to 5.31 rad/s^2 on its own axis: the output lags by the group delay tau_g
      = 2.26 ms, an error of up to tau_g |d omega/dt| = 0.687 deg/s
  - gyro_axis: y
    term: V_dot
    note: >-
      dV_z/dt (its a2 axis) up to 2.89 m/s^2 = 0.295 g: steady g-sensitivity 1.65e-3 deg/s/g
      gives 0.00049 deg/s (a step would ring up to 17.2 deg/s/g, 5.08 deg/s; these smooth onsets
      excite far less)
  - gyro_axis: y
    term: omega_x_V
    note: >-
      (omega x V)_z (its a2 axis) up to 2.25 m/s^2: a static sense deflection the demodulator
      rejects; the rest, ADC quantisation, is up to 0.016 deg/s (7.3e-3 deg/s per m/s^2, the
      worse V x omega figure of docs/SENSOR.md)
  - gyro_axis: y
    term: g
    note: >-
      gravity along its a2 axis (z) up to 9.81 m/s^2 = 1 g: 0.0017 deg/s at 1.65e-3 deg/s/g
  - gyro_axis: z
    term: omega_dot
    note: >-
      d omega_z/dt up to 0.0496 rad/s^2 on its own axis: the output lags by the group delay
      tau_g = 2.26 ms, an error of up to tau_g |d omega/dt| = 0.00643 deg/s
  - gyro_axis: z
    term: omega_x_V
    note: >-
      (omega x V)_x (its a2 axis) up to 0.0255 m/s^2: a static sense deflection the demodulator
      rejects; the rest, ADC quantisation, is up to 0.00019 deg/s (7.3e-3 deg/s per m/s^2, the
      worse V x omega figure of docs/SENSOR.md)
  - gyro_axis: z
    term: g
    note: >-
      gravity along its a2 axis (x) up to 0.0764 m/s^2 = 0.00779 g: 1.3e-05 deg/s at 1.65e-3
      deg/s/g
