# Tuned on the FIRST HALF of the shared real log only (t = 149.99-274.99 s of examples/real-log/data/stanford_track_20140222_part1.csv);
# scored on the second half in docs/guide/tuning.md (python benchmarks/tune_real_log.py).
# dugoff-ekf settings tuned by truthsim tune (innovation-likelihood, 100 trials, seed 1)
# on examples/real-log/data/stanford_track_20140222_part1.csv, span t = 149.99 to 274.99 s
# best innovation-likelihood -7.39836 - (trial 96); defaults -3.55515
# command: truthsim tune dugoff-ekf --on examples/real-log/data/stanford_track_20140222_part1.csv --channels examples/real-log/stanford-track.channels.yaml --vehicle stanford-track-car --trials 100 --seed 1 --objective innovation-likelihood --from-s 149.99 --to-s 274.99 --measured-noise --workers 1 --quiet --out truthsim-tunings/dugoff-ekf.innovation-likelihood
steer_noise_std_deg: 5.006047901
stiffness_noise_std: 3500.443769
friction_noise_std: 0.0006560072691
gyro_noise_std_deg_s: 0.4247089537
accelerometer_noise_std: 1.091823337
initial_stiffness_std_fraction: 0.0107747835
initial_friction_std: 0.9852206884
