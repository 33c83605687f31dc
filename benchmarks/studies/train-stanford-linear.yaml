# Training data for the learned-sideslip observer (docs/guide/learned-observer.md): the linear
# single-track model with the real track car's published data (truthsim/vehicles/
# stanford-track-car.yaml; the model fixed-ekf runs), driven through step steers and sine
# passing of two wavelengths, domain-randomised by a Latin hypercube over speed, peak lateral
# acceleration, sensor noise, sensor biases, steer offset and gyro latency (the linear tyres
# have no friction limit: no road friction factor, peak a_y up to 1.6 g as on the real log).
# Train with
#
#   truthsim train --data train-stanford-linear --out model.joblib
#
# (the leaderboard's model was trained on it until the twin's replay of the log's first half
# replaced it: docs/guide/learned-observer.md).
# As a study it also runs (truthsim study train-stanford-linear): adaptive-ekf on the same runs.
name: train-stanford-linear
description: >-
  linear single-track stanford-track-car, step steers and sine passing at 60-200 km/h, peak
  a_y 0.1-1.6 g, sensor noise ×0.5-2, gyro and accelerometer biases,
  steer offset, gyro latency: 160 Latin-hypercube points, 1 seed (training data).
truth: linear-single-track
vehicle: stanford-track-car
sample_rate_hz: 100
steer_noise_std_deg: 0.03
adaptation_window_s: 1.0
maneuvers:
  step-steer: {type: step-steer, duration_s: 8}
  sine-passing: {type: sine-passing, duration_s: 8}
  sine-long: {type: sine-passing, wavelength_m: 150, duration_s: 10}
observers: [adaptive-ekf]
seeds: 1
factors:
  maneuver: [step-steer, sine-passing, sine-long]
  speed_kph: {min: 60, max: 200}
  target_lateral_acceleration_mu_g: {min: 0.1, max: 1.6}
  sensor_noise_scale: {min: 0.5, max: 2.0}
  gyro_bias_deg_s: {min: -0.5, max: 0.5}
  accelerometer_bias_m_s2: {min: -0.3, max: 0.3}
  steer_angle_offset_deg: {min: -0.3, max: 0.3}
  gyro_latency_s: {min: 0.0, max: 0.05}
design: {type: latin-hypercube, points: 160, seed: 1}
