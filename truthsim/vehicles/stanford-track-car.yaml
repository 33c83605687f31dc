# The small sports car of the real track log in examples/real-log/data/ (MBDS
# sideslip-angle-vehicle-estimation, dataset 20140222_01_01_03_250lm, MIT licence): a 1965
# Ferrari 250 LM. The single-track data are the published ones (what the observers use); the
# two_track section and the sensors section are its calibrated 7-DOF twin (docs/guide/twin.md),
# obtained on the whole shared part of the log (t = 150-400 s) with
#
#   truthsim calibrate --log examples/real-log/data/stanford_track_20140222_part1.csv \
#     --channels examples/real-log/stanford-track.channels.yaml \
#     --vehicle examples/real-log/stanford-track-car-initial.yaml --stiffness-from-vehicle \
#     --fit friction_scale,roll_stiffness_front_share,cornering_stiffness_factor_front,steer_angle_offset_deg,gyro_bias_deg_s,accelerometer_bias_m_s2,latency_s,roll_gradient_deg_per_g,steer_angle_braking_offset_deg_per_m_s2,longitudinal_stiffness_scale_rear,yaw_inertia \
#     --start friction_scale=1.1,roll_gradient_deg_per_g=1.0 \
#     --from-s 150 --to-s 400 --name stanford-track-car --out truthsim/vehicles/stanford-track-car.yaml
#
# Not fitted: the rear axle's tyre cornering stiffness is the published one (120 000 N/rad at
# static load: λKyα rear 0.68848 of the paper sedan's PAC2002 rear file, --stiffness-from-vehicle),
# the front axle's is the published 70 000 N/rad times a fitted factor (1.112: 77.9 kN/rad);
# the steer sensor gain is 1: the log's steer channel is the road-wheel angle as logged. Also
# not fitted: the starting file's typical CG height, track, wheel radius and wheel inertia.
# Fitted to the measured yaw rate and lateral acceleration only (never the sideslip channel),
# 11 parameters: λμ of all four tyres (LMUY = LMUX), the roll stiffness front share, the front
# stiffness factor, the steer sensor offset, gyro and accelerometer bias, latency, the roll
# gradient, the steer reading's braking offset (brake steer: -0.028 deg per m/s^2 of
# deceleration), the rear tyres' longitudinal slip stiffness (λKxκ rear, LKX: 0.39 of the base
# file's) and the truth's yaw inertia (two_track.yaw_inertia, 861 kg m^2; the observers keep
# the published 1606); docs/guide/twin.md, "Brake steer, power oversteer and the yaw inertia";
# 57 truth runs, 33 s. Fit on 150-400 s: r RMSE 1.19 deg/s, a_y RMSE 1.17 m/s^2 (beta against
# the INS sideslip, not fitted: 0.386 deg). How it predicts the half it was not calibrated on:
# docs/guide/twin.md. The sensors section's white-noise levels are the measured channels' own
# noise (RMS of each minus its 0.21 s moving average on 150-400 s).
name: stanford-track-car
mass: 982.0
yaw_inertia: 1606.0
cg_to_front_axle: 1.33
cg_to_rear_axle: 1.07
cornering_stiffness_front: 70000.0
cornering_stiffness_rear: 120000.0
steering_ratio: 15.0
body:
  width: 1.7
  length: 4.09
  cg_to_front_bumper: 2.13
two_track:
  cg_height: 0.4
  track_front: 1.35
  track_rear: 1.35
  wheel_radius: 0.31
  wheel_inertia_front: 1.0
  wheel_inertia_rear: 1.2
  roll_stiffness_front_share: 0.75269
  tyre_front: stanford-track-car_front.tir
  tyre_rear: stanford-track-car_rear.tir
  yaw_inertia: 861.351
  roll_gradient_deg_per_g: 1.45042
sensors:
  gyro_noise_std_deg_s: 0.459193
  accelerometer_noise_std_m_s2: 1.063676
  gyro_bias_deg_s: -0.132478
  accelerometer_bias_m_s2: 0.022033
  steer_angle_offset_deg: -0.015623
  accelerometer_position_x_m: 0.0
  steer_angle_braking_offset_deg_per_m_s2: -0.028435
  gyro_latency_s: 0.022928
  accelerometer_latency_s: 0.022928
  steer_angle_latency_s: 0.0
sources:
  two_track: typical values (not published); the calibration fits the tyres, inertia
    and sensors
  mass: examples/real-log/data/README.md (source repository's estimator scripts)
  yaw_inertia: 'examples/real-log/data/README.md: m/12 (1.7^2 + 4.09^2)'
  cg_to_front_axle: examples/real-log/data/README.md
  cg_to_rear_axle: examples/real-log/data/README.md
  cornering_stiffness_front: examples/real-log/data/README.md (source's linear Kalman
    filter)
  cornering_stiffness_rear: examples/real-log/data/README.md (source's linear Kalman
    filter)
  steering_ratio: not published; typical sports-car value, used only for steering-wheel
    channels
  body: length from examples/real-log/data/README.md; width 1.7 m as in the source's
    inertia estimate
  calibration: friction_scale = 1.0994 ± 0.0021 -, roll_stiffness_front_share = 0.75269
    ± 0.0024 -, cornering_stiffness_factor_front = 1.1123 ± 0.0019 -, steer_angle_offset_deg
    = -0.015623 ± 0.0025 deg, gyro_bias_deg_s = -0.13248 ± 0.017 deg/s, accelerometer_bias_m_s2
    = 0.022033 ± 0.0098 m/s^2, latency_s = 0.022928 ± 0.00063 s, roll_gradient_deg_per_g
    = 1.4504 ± 0.077 deg/g, steer_angle_braking_offset_deg_per_m_s2 = -0.028435 ±
    0.00031 deg/(m/s^2), longitudinal_stiffness_scale_rear = 0.38593 ± 0.0016 -, yaw_inertia
    = 861.35 ± 10 kg m^2
  tyre_stiffness: 'truthsim calibrate --stiffness-from-vehicle: λKyα front 0.61375,
    rear 0.68848 set so that each axle''s cornering stiffness at static load is cornering_stiffness_front
    / _rear above; front × 1.1123 fitted (λKyα 0.68267, 77.9 kN/rad)'
  sensors: 'truthsim calibrate: biases, steer offset, lever arm and latency as fitted
    (or the vehicle''s); white-noise levels = the calibration span''s measured yaw
    rate and a_y minus their 0.21 s moving average (RMS)'
