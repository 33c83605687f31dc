# Tuned on the FIRST HALF of the shared real log only (t = 149.99-274.99 s of examples/real-log/data/stanford_track_20140222_part1.csv);
# scored on the second half in docs/guide/tuning.md (python benchmarks/tune_real_log.py).
# track-ekf settings tuned by truthsim tune (beta-rmse over 5 blocks, worst regret against the defaults, 100 trials, seed 1)
# on examples/real-log/data/stanford_track_20140222_part1.csv, span t = 149.99 to 274.99 s
# best beta-rmse 0 deg (trial 0); defaults 0
# command: truthsim tune track-ekf --on examples/real-log/data/stanford_track_20140222_part1.csv --channels examples/real-log/stanford-track.channels.yaml --vehicle stanford-track-car --trials 100 --seed 1 --objective beta-rmse --from-s 149.99 --to-s 274.99 --blocks 5 --block-score worst-regret --workers 1 --quiet --out truthsim-tunings/track-ekf.beta-rmse
initial_stiffness_std_fraction: 0.3
initial_friction_std: 0.3
axle_force_noise_std: 10.0
stiffness_noise_std: 2000.0
friction_noise_std: 0.01
accelerometer_offset_noise_std: 0.002
steer_offset_noise_std_deg: 0.006
initial_accelerometer_offset_std: 0.5
initial_steer_offset_std_deg: 0.5
gyro_noise_std_deg_s: 1.0
accelerometer_noise_std: 0.5
