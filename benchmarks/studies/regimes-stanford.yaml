# The `regimes` design (benchmarks/studies/regimes.yaml: 5 speeds x 10 target a_y levels x 3 road
# frictions x 2 manoeuvres, 5 seeds) on the calibrated twin of the real track car
# (truthsim/vehicles/stanford-track-car.yaml, calibrated by truthsim calibrate on the shared log,
# docs/guide/twin.md), with every built-in observer including track-ekf. The twin's own sensor
# errors and noise levels (the vehicle file's sensors section: biases, steer offset, latency,
# white noise at the calibration residuals' level) apply: the study has no sensors section of
# its own.
name: regimes-stanford
description: >-
  7-DOF twin of stanford-track-car: step steers and sine passing at 40-120 km/h, target peak
  a_y from 0.1 to 1.0 μg, road friction 1.0 / 0.6 / 0.35, 5 seeds; the five built-in observers
  with their default settings, the twin's calibrated sensor errors.
truth: two-track-7dof
vehicle: stanford-track-car
sample_rate_hz: 100
steer_noise_std_deg: 0.03
adaptation_window_s: 1.0
maneuvers:
  step-steer: {type: step-steer, duration_s: 6}
  sine-passing: {type: sine-passing, duration_s: 6}
observers: [adaptive-ekf, fixed-ekf, dugoff-ekf, adaptive-ekf-zoh, track-ekf]
seeds: 5
factors:
  maneuver: [step-steer, sine-passing]
  speed_kph: [40, 60, 80, 100, 120]
  target_lateral_acceleration_mu_g: [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0]
  road_friction: [1.0, 0.6, 0.35]
design: grid
report:
  breakdown_beta_rmse_deg: [0.5, 0.2, 0.1]
  mismatch: {rows: road_friction, columns: speed_kph, metric: beta_rmse_deg}
  bootstrap_samples: 1000
