# Tuned on the FIRST HALF of the shared real log only (t = 149.99-274.99 s of examples/real-log/data/stanford_track_20140222_part1.csv);
# scored on the second half in docs/guide/tuning.md (python benchmarks/tune_real_log.py).
# ukf settings tuned by truthsim tune (beta-rmse over 5 blocks, worst regret against the defaults, 100 trials, seed 1)
# on examples/real-log/data/stanford_track_20140222_part1.csv, span t = 149.99 to 274.99 s
# best beta-rmse -0.0136883 deg (trial 93); defaults 0
# command: truthsim tune ukf --on examples/real-log/data/stanford_track_20140222_part1.csv --channels examples/real-log/stanford-track.channels.yaml --vehicle stanford-track-car --trials 100 --seed 1 --objective beta-rmse --from-s 149.99 --to-s 274.99 --blocks 5 --block-score worst-regret --workers 1 --quiet --out truthsim-tunings/ukf.beta-rmse
steer_noise_std_deg: 0.01210458073
stiffness_noise_std: 5153.055274
gyro_noise_std_deg_s: 4.099395163
accelerometer_noise_std: 2.993830819
initial_stiffness_std_fraction: 0.03275052543
unscented_alpha: 0.448296108
unscented_kappa: 2.42714576
