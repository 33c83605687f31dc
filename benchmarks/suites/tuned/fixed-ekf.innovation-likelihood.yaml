# Tuned on the FIRST HALF of the shared real log only (t = 149.99-274.99 s of examples/real-log/data/stanford_track_20140222_part1.csv);
# scored on the second half in docs/guide/tuning.md (python benchmarks/tune_real_log.py).
# fixed-ekf settings tuned by truthsim tune (innovation-likelihood, horizon 3 s, 100 trials, seed 1)
# on examples/real-log/data/stanford_track_20140222_part1.csv, span t = 149.99 to 274.99 s
# best innovation-likelihood -2.65641 - (trial 77); defaults 12.7191
# command: truthsim tune fixed-ekf --on examples/real-log/data/stanford_track_20140222_part1.csv --channels examples/real-log/stanford-track.channels.yaml --vehicle stanford-track-car --trials 100 --seed 1 --objective innovation-likelihood --from-s 149.99 --to-s 274.99 --horizon-s 3 --quiet --out truthsim-tunings/fixed-ekf.innovation-likelihood
steer_noise_std_deg: 6.919836511
gyro_noise_std_deg_s: 3.428840557
accelerometer_noise_std: 1.484691322
