# Tuned on the FIRST HALF of the shared real log only (t = 149.99-274.99 s of examples/real-log/data/stanford_track_20140222_part1.csv);
# scored on the second half in docs/guide/tuning.md (python benchmarks/tune_real_log.py).
# track-ekf settings tuned by truthsim tune (innovation-likelihood, 100 trials, seed 1)
# on examples/real-log/data/stanford_track_20140222_part1.csv, span t = 149.99 to 274.99 s
# best innovation-likelihood -7.52245 - (trial 88); defaults -6.88475
# command: truthsim tune track-ekf --on examples/real-log/data/stanford_track_20140222_part1.csv --channels examples/real-log/stanford-track.channels.yaml --vehicle stanford-track-car --trials 100 --seed 1 --objective innovation-likelihood --from-s 149.99 --to-s 274.99 --measured-noise --workers 1 --quiet --out truthsim-tunings/track-ekf.innovation-likelihood
initial_stiffness_std_fraction: 0.9007472573
initial_friction_std: 0.469553248
axle_force_noise_std: 16.44179291
stiffness_noise_std: 31914.07822
friction_noise_std: 0.001832258287
accelerometer_offset_noise_std: 0.0001835690342
steer_offset_noise_std_deg: 0.08150420346
initial_accelerometer_offset_std: 0.198181728
initial_steer_offset_std_deg: 1.206402178
gyro_noise_std_deg_s: 0.4247089537
accelerometer_noise_std: 1.091823337
