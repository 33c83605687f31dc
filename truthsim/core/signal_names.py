"""The signal names: the columns of a measurement log, of a truth and of an estimate table.

One name per quantity, the SI unit in brackets, used by every package of the project (the
observers, the log reading, the simulator, the scoring), so that a column is spelt once. A log
is a table, one row per sample, with the columns of :data:`LOG_COLUMNS`::

    t [s]                          sample time, strictly increasing
    steer_angle [rad]              road-wheel steer angle (steering-wheel angle / ratio), + left
    speed [m/s]                    forward speed
    yaw_rate [rad/s]               yaw-rate gyro, + turning left
    lateral_acceleration [m/s^2]   lateral accelerometer at the CG, + left

The format and its checks: :mod:`observers.logs.tables`. This module imports nothing.
"""

from __future__ import annotations

TIME = "t [s]"
STEER_ANGLE = "steer_angle [rad]"
SPEED = "speed [m/s]"
YAW_RATE = "yaw_rate [rad/s]"
LATERAL_ACCELERATION = "lateral_acceleration [m/s^2]"
SIDESLIP = "sideslip [rad]"
SIDESLIP_RATE = "sideslip_rate [rad/s]"
YAW_ACCELERATION = "yaw_acceleration [rad/s^2]"
CORNERING_STIFFNESS_FRONT = "cornering_stiffness_front [N/rad]"
CORNERING_STIFFNESS_REAR = "cornering_stiffness_rear [N/rad]"
FRICTION_COEFFICIENT = "friction_coefficient [-]"
#: track-ekf's sensor-offset states (observers.estimators.track_ekf)
ACCELEROMETER_OFFSET = "accelerometer_offset [m/s^2]"
STEER_OFFSET = "steer_offset [rad]"

#: the columns every log must have, in this order
LOG_COLUMNS = (TIME, STEER_ANGLE, SPEED, YAW_RATE, LATERAL_ACCELERATION)
#: the ground-truth columns every truth model produces
CORE_TRUTH_COLUMNS = (
    TIME,
    SIDESLIP,
    YAW_RATE,
    LATERAL_ACCELERATION,
    SIDESLIP_RATE,
    YAW_ACCELERATION,
    STEER_ANGLE,
    SPEED,
    CORNERING_STIFFNESS_FRONT,
    CORNERING_STIFFNESS_REAR,
)
TRUE_PREFIX = "true_"
#: columns of an observer's estimate table besides ``t [s]`` and the states (ObserverRun.to_frame)
NIS = "nis [-]"
UPDATED = "updated [-]"
