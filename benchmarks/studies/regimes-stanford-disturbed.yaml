# regimes-stanford (benchmarks/studies/regimes-stanford.yaml: the `regimes` design on the shipped
# twin stanford-track-car, every built-in observer) plus the 7-DOF truth's body disturbance: an
# unmodelled lateral force F_d at the CG and yaw moment M_d, two first-order Gauss-Markov
# processes in the body equations (truthsim.pipeline.body_disturbance, docs/guide/twin.md). Their
# levels are the ones estimated on the shared part of the real log (t = 150-400 s) by the shipped
# twin's calibration command (truthsim/vehicles/stanford-track-car.yaml) with --body-disturbance:
#
#   truthsim calibrate --log examples/real-log/data/stanford_track_20140222_part1.csv \
#     --channels examples/real-log/stanford-track.channels.yaml \
#     --vehicle examples/real-log/stanford-track-car-initial.yaml --stiffness-from-vehicle \
#     --fit friction_scale,roll_stiffness_front_share,cornering_stiffness_factor_front,steer_angle_offset_deg,gyro_bias_deg_s,accelerometer_bias_m_s2,latency_s,roll_gradient_deg_per_g,steer_angle_braking_offset_deg_per_m_s2,longitudinal_stiffness_scale_rear,yaw_inertia \
#     --start friction_scale=1.1,roll_gradient_deg_per_g=1.0 \
#     --from-s 150 --to-s 400 --name stanford-track-car --body-disturbance --out twin.yaml
#
# (the fit is the shipped twin's to the last digit; twin.yaml's two_track.replay_lateral_force_
# disturbance_std_n / _time_s and replay_yaw_moment_disturbance_std_n_m / _time_s are the four
# values below). Everything else is regimes-stanford's.
name: regimes-stanford-disturbed
description: >-
  7-DOF twin of stanford-track-car with the body disturbance estimated on the real log
  (F_d 393 N, 0.36 s; M_d 274 N m, 0.67 s): step steers and sine passing at 40-120 km/h, target
  peak a_y from 0.1 to 1.0 μg, road friction 1.0 / 0.6 / 0.35, 5 seeds; the five built-in
  observers with their default settings, the twin's calibrated sensor errors.
truth: two-track-7dof
vehicle: stanford-track-car
sample_rate_hz: 100
steer_noise_std_deg: 0.03
adaptation_window_s: 1.0
body_disturbance:
  lateral_force_std_n: 393.35256
  lateral_force_time_s: 0.35677
  yaw_moment_std_n_m: 273.62274
  yaw_moment_time_s: 0.66588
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
