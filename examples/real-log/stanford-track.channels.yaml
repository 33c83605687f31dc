# Channel map of the real track log in examples/real-log/data/stanford_track_20140222_part1.csv
# (MBDS sideslip-angle-vehicle-estimation, dataset 20140222_01_01_03_250lm): which of its
# columns is which of our signals, in which unit and sign (observers/logs/channels.py).
# The source is already in SI units with ISO 8855 signs (+ left; a_y ≈ vx·r and r follows δ,
# correlation 0.98 each), and its `delta` is the road-wheel angle (mean of the front wheels).
time: {channel: t, unit: s}
signals:
  steer_angle: {channel: delta, unit: rad}             # road-wheel angle, + left
  speed: {channel: vx, unit: m/s}                      # INS forward speed at the CG
  yaw_rate: {channel: yawRate, unit: rad/s}            # + turning left
  lateral_acceleration: {channel: ayCG, unit: m/s^2}   # at the CG, + left
truth:
  sideslip: {channel: beta_true, unit: rad}            # GNSS/INS sideslip at the CG
  yaw_rate: {channel: yawRate, unit: rad/s}            # no independent truth: the gyro itself
inputs:                                                # read by truthsim replay / calibrate
  steer_angle_front_left: {channel: deltaFL, unit: rad}   # road-wheel angle of each front wheel
  steer_angle_front_right: {channel: deltaFR, unit: rad}
  longitudinal_acceleration: {channel: axCG, unit: m/s^2}
