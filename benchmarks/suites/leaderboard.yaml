# The leaderboard: every built-in observer at its defaults (and the seven filters at settings
# tuned on the real log's first half) on the paper's two 7-DOF cases (as in
# paper-7dof.yaml: 7-DOF two-track truth with PAC96 tyres, paper-sedan) and on the two halves of
# the real track log (examples/real-log/, stanford-track-car; log cases, docs/guide/suites.md):
# first half 149.99-274.99 s, second half 275.00-399.99 s of the log's own time (12 501 and
# 12 500 samples; tuned settings are chosen on the first half only and reported on the second).
# learned-sideslip runs the model shipped beside this file, trained on simulation only: the
# 7-DOF twin of the car calibrated on the log's first half (r and a_y only, never the sideslip:
# twin-first-half/), driven through the first half by the real driver's steer and speed
# (truthsim replay), its labels the twin's own simulated sideslip, its inputs the twin's
# virtual sensors. No measured sideslip and nothing of the second half went in:
#
#   truthsim replay --log examples/real-log/data/stanford_track_20140222_part1.csv \
#     --channels examples/real-log/stanford-track.channels.yaml \
#     --vehicle benchmarks/suites/twin-first-half/stanford-track-car-first-half.yaml \
#     --from-s 149.99 --to-s 274.99 --out truthsim-tunings/replay-first-half --no-figures
#   truthsim train --data truthsim-tunings/replay-first-half/twin.csv \
#     --vehicle stanford-track-car --out benchmarks/suites/learned-sideslip-sim.joblib
#
# (its metadata carry the second command; docs/guide/learned-observer.md compares it with the
# models trained on the train-stanford-linear and train-stanford-randomised studies). On the
# paper's sedan it runs outside the car it was trained for: its rows there show what a model
# trained for one car does on another.
# The log and its map ship with truthsim: real-log:FILE is examples/real-log/FILE in a checkout.
name: leaderboard
description: >-
  Every built-in observer at its defaults, and the seven filters at settings tuned on the
  log's first half: the paper's 7-DOF DLC at 40 km/h and overtaking at
  100 km/h (paper-sedan), and the two halves of the real track log (stanford-track-car), β
  scored against the log's GNSS/INS sideslip.
truth: two-track-7dof
vehicle: paper-sedan
seeds: [1]
sample_rate_hz: 100
steer_noise_std_deg: 0.03
adaptation_window_s: 1.0
sensors:
  gyro_noise_std_deg_s: 1.0
  accelerometer_noise_std_m_s2: 0.5
observers:
  - adaptive-ekf
  - fixed-ekf
  - dugoff-ekf
  - adaptive-ekf-zoh
  - track-ekf
  - ukf
  - track-ukf
  - name: learned-sideslip
    label: learned-sideslip-sim
    settings: {model: learned-sideslip-sim.joblib}
  # tuned on the log's first half only (100 trials, beta-rmse, each trial scored by its worst
  # loss against the defaults over 5 blocks of the half; the commands are in the files'
  # headers, docs/guide/tuning.md): their second-half rows are the held-out test
  - {name: adaptive-ekf, label: adaptive-ekf-tuned, settings: tuned/adaptive-ekf.beta-rmse.yaml}
  - {name: fixed-ekf, label: fixed-ekf-tuned, settings: tuned/fixed-ekf.beta-rmse.yaml}
  - {name: dugoff-ekf, label: dugoff-ekf-tuned, settings: tuned/dugoff-ekf.beta-rmse.yaml}
  - name: adaptive-ekf-zoh
    label: adaptive-ekf-zoh-tuned
    settings: tuned/adaptive-ekf-zoh.beta-rmse.yaml
  - {name: track-ekf, label: track-ekf-tuned, settings: tuned/track-ekf.beta-rmse.yaml}
  - {name: ukf, label: ukf-tuned, settings: tuned/ukf.beta-rmse.yaml}
  - {name: track-ukf, label: track-ukf-tuned, settings: tuned/track-ukf.beta-rmse.yaml}
cases:
  - name: dlc-40kph
    maneuver: {type: double-lane-change, standard: iso3888-1, speed_kph: 40}
  - name: overtake-100kph
    maneuver: {type: overtaking, speed_kph: 100, transition_length_m: 40}
  - name: real-log-first-half
    log: real-log:data/stanford_track_20140222_part1.csv
    channels: real-log:stanford-track.channels.yaml
    vehicle: stanford-track-car
    from_s: 149.99
    to_s: 274.99
  - name: real-log-second-half
    log: real-log:data/stanford_track_20140222_part1.csv
    channels: real-log:stanford-track.channels.yaml
    vehicle: stanford-track-car
    from_s: 275.0
    to_s: 399.99
