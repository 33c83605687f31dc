# Tuned on the FIRST HALF of the shared real log only (t = 149.99-274.99 s of examples/real-log/data/stanford_track_20140222_part1.csv);
# scored on the second half in docs/guide/tuning.md (python benchmarks/tune_real_log.py).
# track-ukf settings tuned by truthsim tune (innovation-likelihood, 100 trials, seed 1)
# on examples/real-log/data/stanford_track_20140222_part1.csv, span t = 149.99 to 274.99 s
# best innovation-likelihood -7.53195 - (trial 75); defaults -6.8853
# command: truthsim tune track-ukf --on examples/real-log/data/stanford_track_20140222_part1.csv --channels examples/real-log/stanford-track.channels.yaml --vehicle stanford-track-car --trials 100 --seed 1 --objective innovation-likelihood --from-s 149.99 --to-s 274.99 --measured-noise --workers 1 --quiet --out truthsim-tunings/track-ukf.innovation-likelihood
initial_stiffness_std_fraction: 0.5840998323
initial_friction_std: 0.02119503888
axle_force_noise_std: 9.044692975
stiffness_noise_std: 34711.15523
friction_noise_std: 0.005567825893
accelerometer_offset_noise_std: 0.0001413232558
steer_offset_noise_std_deg: 0.09313920753
initial_accelerometer_offset_std: 0.6688082928
initial_steer_offset_std_deg: 1.557108817
gyro_noise_std_deg_s: 0.4247089537
accelerometer_noise_std: 1.091823337
unscented_alpha: 0.2692376269
unscented_kappa: 0.1558322154
