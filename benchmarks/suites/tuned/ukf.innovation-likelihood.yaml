# Tuned on the FIRST HALF of the shared real log only (t = 149.99-274.99 s of examples/real-log/data/stanford_track_20140222_part1.csv);
# scored on the second half in docs/guide/tuning.md (python benchmarks/tune_real_log.py).
# ukf settings tuned by truthsim tune (innovation-likelihood, horizon 3 s, 100 trials, seed 1)
# on examples/real-log/data/stanford_track_20140222_part1.csv, span t = 149.99 to 274.99 s
# best innovation-likelihood -3.71936 - (trial 32); defaults 1.74849
# command: truthsim tune ukf --on examples/real-log/data/stanford_track_20140222_part1.csv --channels examples/real-log/stanford-track.channels.yaml --vehicle stanford-track-car --trials 100 --seed 1 --objective innovation-likelihood --from-s 149.99 --to-s 274.99 --horizon-s 3 --quiet --out truthsim-tunings/ukf.innovation-likelihood
steer_noise_std_deg: 0.01628529257
stiffness_noise_std: 923.6385704
gyro_noise_std_deg_s: 2.387113319
accelerometer_noise_std: 1.301147851
initial_stiffness_std_fraction: 0.04403003304
unscented_alpha: 0.3376358609
unscented_kappa: 1.577289116
