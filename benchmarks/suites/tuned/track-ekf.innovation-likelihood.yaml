# Tuned on the FIRST HALF of the shared real log only (t = 149.99-274.99 s of examples/real-log/data/stanford_track_20140222_part1.csv);
# scored on the second half in docs/guide/tuning.md (python benchmarks/tune_real_log.py).
# track-ekf settings tuned by truthsim tune (innovation-likelihood, horizon 3 s, 100 trials, seed 1)
# on examples/real-log/data/stanford_track_20140222_part1.csv, span t = 149.99 to 274.99 s
# best innovation-likelihood -4.32679 - (trial 94); defaults -1.80326
# command: truthsim tune track-ekf --on examples/real-log/data/stanford_track_20140222_part1.csv --channels examples/real-log/stanford-track.channels.yaml --vehicle stanford-track-car --trials 100 --seed 1 --objective innovation-likelihood --from-s 149.99 --to-s 274.99 --horizon-s 3 --quiet --out truthsim-tunings/track-ekf.innovation-likelihood
initial_stiffness_std_fraction: 0.1660129966
initial_friction_std: 0.0296534792
axle_force_noise_std: 0.1999320872
stiffness_noise_std: 8.185012634
friction_noise_std: 0.03229190983
accelerometer_offset_noise_std: 5.530764261e-05
steer_offset_noise_std_deg: 0.05009315423
initial_accelerometer_offset_std: 0.012174514
initial_steer_offset_std_deg: 0.1770478249
gyro_noise_std_deg_s: 1.515130732
accelerometer_noise_std: 1.239754247
