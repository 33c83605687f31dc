# Tuned on the FIRST HALF of the shared real log only (t = 149.99-274.99 s of examples/real-log/data/stanford_track_20140222_part1.csv);
# scored on the second half in docs/guide/tuning.md (python benchmarks/tune_real_log.py).
# dugoff-ekf settings tuned by truthsim tune (beta-rmse over 5 blocks, worst regret against the defaults, 100 trials, seed 1)
# on examples/real-log/data/stanford_track_20140222_part1.csv, span t = 149.99 to 274.99 s
# best beta-rmse -0.209957 deg (trial 43); defaults 0
# command: truthsim tune dugoff-ekf --on examples/real-log/data/stanford_track_20140222_part1.csv --channels examples/real-log/stanford-track.channels.yaml --vehicle stanford-track-car --trials 100 --seed 1 --objective beta-rmse --from-s 149.99 --to-s 274.99 --blocks 5 --block-score worst-regret --workers 1 --quiet --out truthsim-tunings/dugoff-ekf.beta-rmse
steer_noise_std_deg: 9.742477957
stiffness_noise_std: 39.96626539
friction_noise_std: 0.002430151714
gyro_noise_std_deg_s: 0.2004040979
accelerometer_noise_std: 0.4364137677
initial_stiffness_std_fraction: 0.02472928982
initial_friction_std: 0.4566393587
