# Tuned on the FIRST HALF of the shared real log only (t = 149.99-274.99 s of examples/real-log/data/stanford_track_20140222_part1.csv);
# scored on the second half in docs/guide/tuning.md (python benchmarks/tune_real_log.py).
# track-ukf settings tuned by truthsim tune (innovation-likelihood, horizon 3 s, 100 trials, seed 1)
# on examples/real-log/data/stanford_track_20140222_part1.csv, span t = 149.99 to 274.99 s
# best innovation-likelihood -4.21688 - (trial 44); defaults -2.78195
# command: truthsim tune track-ukf --on examples/real-log/data/stanford_track_20140222_part1.csv --channels examples/real-log/stanford-track.channels.yaml --vehicle stanford-track-car --trials 100 --seed 1 --objective innovation-likelihood --from-s 149.99 --to-s 274.99 --horizon-s 3 --quiet --out truthsim-tunings/track-ukf.innovation-likelihood
initial_stiffness_std_fraction: 0.6540691526
initial_friction_std: 0.2733999233
axle_force_noise_std: 14.97486433
stiffness_noise_std: 1542.184983
friction_noise_std: 0.000236248476
accelerometer_offset_noise_std: 0.01446121763
steer_offset_noise_std_deg: 0.01067902308
initial_accelerometer_offset_std: 0.03924443537
initial_steer_offset_std_deg: 0.01579474496
gyro_noise_std_deg_s: 1.436551503
accelerometer_noise_std: 0.9394005449
unscented_alpha: 0.4959550701
unscented_kappa: 1.934841446
