# Tuned on the FIRST HALF of the shared real log only (t = 149.99-274.99 s of examples/real-log/data/stanford_track_20140222_part1.csv);
# scored on the second half in docs/guide/tuning.md (python benchmarks/tune_real_log.py).
# adaptive-ekf settings tuned by truthsim tune (innovation-likelihood, horizon 3 s, 100 trials, seed 1)
# on examples/real-log/data/stanford_track_20140222_part1.csv, span t = 149.99 to 274.99 s
# best innovation-likelihood -3.73163 - (trial 83); defaults 2.39492
# command: truthsim tune adaptive-ekf --on examples/real-log/data/stanford_track_20140222_part1.csv --channels examples/real-log/stanford-track.channels.yaml --vehicle stanford-track-car --trials 100 --seed 1 --objective innovation-likelihood --from-s 149.99 --to-s 274.99 --horizon-s 3 --quiet --out truthsim-tunings/adaptive-ekf.innovation-likelihood
steer_noise_std_deg: 0.01680723306
stiffness_noise_std: 150.4167721
gyro_noise_std_deg_s: 2.324418061
accelerometer_noise_std: 1.265447398
initial_stiffness_std_fraction: 0.06548451813
