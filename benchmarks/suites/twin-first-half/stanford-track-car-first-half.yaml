# Calibrated by truthsim calibrate (docs/guide/twin.md):
#   truthsim calibrate --log examples/real-log/data/stanford_track_20140222_part1.csv --channels examples/real-log/stanford-track.channels.yaml --vehicle examples/real-log/stanford-track-car-initial.yaml --stiffness-from-vehicle --fit friction_scale,roll_stiffness_front_share,steer_angle_gain,steer_angle_offset_deg,gyro_bias_deg_s,accelerometer_bias_m_s2,latency_s,roll_gradient_deg_per_g --start friction_scale=1.1,roll_gradient_deg_per_g=1.0 --from-s 150 --to-s 275 --name stanford-track-car-first-half --out benchmarks/suites/twin-first-half/stanford-track-car-first-half.yaml
# Fitted to the measured yaw rate and lateral acceleration only: friction_scale, roll_stiffness_front_share, steer_angle_gain, steer_angle_offset_deg, gyro_bias_deg_s, accelerometer_bias_m_s2, latency_s, roll_gradient_deg_per_g.
# Fit: r RMSE 1.46 deg/s, a_y RMSE 1.26 m/s^2 on the calibration span.
name: stanford-track-car-first-half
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
  roll_stiffness_front_share: 0.84522
  tyre_front: stanford-track-car-first-half_front.tir
  tyre_rear: stanford-track-car-first-half_rear.tir
  roll_gradient_deg_per_g: 1.49446
sensors:
  gyro_noise_std_deg_s: 0.424711
  accelerometer_noise_std_m_s2: 1.091783
  gyro_bias_deg_s: -0.751295
  accelerometer_bias_m_s2: -0.278261
  steer_angle_offset_deg: -0.171191
  accelerometer_position_x_m: 0.0
  steer_angle_gain: 0.797549
  gyro_latency_s: 0.005424
  accelerometer_latency_s: 0.005424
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
  calibration: friction_scale = 1.0376 ± 0.0032 -, roll_stiffness_front_share = 0.84522
    ± 0.0081 -, steer_angle_gain = 0.79755 ± 0.0028 -, steer_angle_offset_deg = -0.17119
    ± 0.0039 deg, gyro_bias_deg_s = -0.7513 ± 0.028 deg/s, accelerometer_bias_m_s2
    = -0.27826 ± 0.015 m/s^2, latency_s = 0.0054239 ± 0.001 s, roll_gradient_deg_per_g
    = 1.4945 ± 0.12 deg/g
  tyre_stiffness: 'truthsim calibrate --stiffness-from-vehicle: λKyα front 0.61375,
    rear 0.68848 set so that each axle''s cornering stiffness at static load is cornering_stiffness_front
    / _rear above (not fitted)'
  sensors: 'truthsim calibrate: biases, steer offset, lever arm and latency as fitted
    (or the vehicle''s); white-noise levels = the calibration span''s measured yaw
    rate and a_y minus their 0.21 s moving average (RMS)'
