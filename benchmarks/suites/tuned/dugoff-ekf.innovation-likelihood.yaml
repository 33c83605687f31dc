# Tuned on the FIRST HALF of the shared real log only (t = 149.99-274.99 s of examples/real-log/data/stanford_track_20140222_part1.csv);
# scored on the second half in docs/guide/tuning.md (python benchmarks/tune_real_log.py).
# dugoff-ekf settings tuned by truthsim tune (innovation-likelihood, horizon 3 s, 100 trials, seed 1)
# on examples/real-log/data/stanford_track_20140222_part1.csv, span t = 149.99 to 274.99 s
# best innovation-likelihood -4.17992 - (trial 74); defaults 4.96798
# command: truthsim tune dugoff-ekf --on examples/real-log/data/stanford_track_20140222_part1.csv --channels examples/real-log/stanford-track.channels.yaml --vehicle stanford-track-car --trials 100 --seed 1 --objective innovation-likelihood --from-s 149.99 --to-s 274.99 --horizon-s 3 --quiet --out truthsim-tunings/dugoff-ekf.innovation-likelihood
steer_noise_std_deg: 3.471619128
stiffness_noise_std: 7.424138971
friction_noise_std: 0.009973592953
gyro_noise_std_deg_s: 1.557815739
accelerometer_noise_std: 1.440573946
initial_stiffness_std_fraction: 0.02149399274
initial_friction_std: 0.02102289922
