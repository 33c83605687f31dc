"""``dugoff-ekf``'s model as a scalar function (:mod:`observers.estimators.dugoff_ekf` derives it:
(D1),
(D2), the positivity guard), one copy for the Python filter and the compiled loop
(:mod:`observers.kernels`; the calling convention of :mod:`observers.kernels.single_track`,
whose :func:`~observers.kernels.single_track.rate_state_measurement` is its measurement).
"""

from __future__ import annotations

from enum import IntEnum

import numpy as np

from observers.kernels.single_track import (
    CG_TO_FRONT_AXLE,
    CG_TO_REAR_AXLE,
    MASS,
    STEER_NOISE_VARIANCE,
    STIFFNESS_NOISE_VARIANCE,
    YAW_INERTIA,
)
from tyres.dugoff import dugoff_lateral_force_scalar

# --- parameter record layout (after single_track's MASS … STIFFNESS_NOISE_VARIANCE, 0-5) ------
#: σ_μ² [1 per s], static axle loads [N], stiffness floors [N/rad], μ floor [-]
FRICTION_NOISE_VARIANCE = 6
AXLE_LOAD_FRONT, AXLE_LOAD_REAR = 7, 8
STIFFNESS_FLOOR_FRONT, STIFFNESS_FLOOR_REAR = 9, 10
FRICTION_COEFFICIENT_FLOOR = 11


class DugoffState(IntEnum):
    """dugoff-ekf's state x = [β, r, β̇, ṙ, CF, CR, μ]."""

    SIDESLIP = 0  # β [rad]
    YAW_RATE = 1  # r [rad/s]
    SIDESLIP_RATE = 2  # β̇ [rad/s]
    YAW_ACCELERATION = 3  # ṙ [rad/s²]
    STIFFNESS_FRONT = 4  # CF [N/rad]
    STIFFNESS_REAR = 5  # CR [N/rad]
    FRICTION = 6  # μ [-]


STATE_SIZE = len(DugoffState)


def dugoff_ekf_transition(
    x: np.ndarray,
    steer_angle: float,
    speed: float,
    time_step: float,
    previous_lateral_acceleration: float,
    parameters: np.ndarray,
    x_next: np.ndarray,
    F: np.ndarray,
    Qd: np.ndarray,
) -> None:
    """x = [β, r, β̇, ṙ, CF, CR, μ]: (D1)-(D2) with the positivity guard, the chain-rule rows of
    F and Qd = Δt Bx Q Bxᵀ (:meth:`observers.estimators.dugoff_ekf.DugoffEKF.transition` derives
    them)."""
    m, i_z = parameters[MASS], parameters[YAW_INERTIA]
    a, b = parameters[CG_TO_FRONT_AXLE], parameters[CG_TO_REAR_AXLE]
    u, delta, dt = speed, steer_angle, time_step
    beta, r, beta_dot, r_dot = (
        x[DugoffState.SIDESLIP],
        x[DugoffState.YAW_RATE],
        x[DugoffState.SIDESLIP_RATE],
        x[DugoffState.YAW_ACCELERATION],
    )
    # positivity guard: the model uses the projected parameters
    stiffness_front = max(x[DugoffState.STIFFNESS_FRONT], parameters[STIFFNESS_FLOOR_FRONT])
    stiffness_rear = max(x[DugoffState.STIFFNESS_REAR], parameters[STIFFNESS_FLOOR_REAR])
    mu = max(x[DugoffState.FRICTION], parameters[FRICTION_COEFFICIENT_FLOOR])
    force_front, slope_front, by_stiffness_front, by_friction_front = dugoff_lateral_force_scalar(
        beta + a * r / u - delta, parameters[AXLE_LOAD_FRONT], stiffness_front, mu
    )
    force_rear, slope_rear, by_stiffness_rear, by_friction_rear = dugoff_lateral_force_scalar(
        beta - b * r / u, parameters[AXLE_LOAD_REAR], stiffness_rear, mu
    )
    x_next[DugoffState.SIDESLIP] = beta + dt * beta_dot
    x_next[DugoffState.YAW_RATE] = r + dt * r_dot
    x_next[DugoffState.SIDESLIP_RATE] = (force_front + force_rear) / (m * u) - r  # D1
    x_next[DugoffState.YAW_ACCELERATION] = (a * force_front - b * force_rear) / i_z  # D2
    x_next[DugoffState.STIFFNESS_FRONT] = stiffness_front
    x_next[DugoffState.STIFFNESS_REAR] = stiffness_rear
    x_next[DugoffState.FRICTION] = mu
    for i in range(STATE_SIZE):
        F[i, i] = 1.0
    F[DugoffState.SIDESLIP_RATE, DugoffState.SIDESLIP_RATE] = 0.0
    F[DugoffState.YAW_ACCELERATION, DugoffState.YAW_ACCELERATION] = 0.0
    F[DugoffState.SIDESLIP, DugoffState.SIDESLIP_RATE] = dt
    F[DugoffState.YAW_RATE, DugoffState.YAW_ACCELERATION] = dt
    F[DugoffState.SIDESLIP_RATE, DugoffState.SIDESLIP] = (slope_front + slope_rear) / (m * u)
    F[DugoffState.SIDESLIP_RATE, DugoffState.YAW_RATE] = (a * slope_front - b * slope_rear) / (
        m * u * u
    ) - 1.0
    F[DugoffState.SIDESLIP_RATE, DugoffState.STIFFNESS_FRONT] = by_stiffness_front / (m * u)
    F[DugoffState.SIDESLIP_RATE, DugoffState.STIFFNESS_REAR] = by_stiffness_rear / (m * u)
    F[DugoffState.SIDESLIP_RATE, DugoffState.FRICTION] = (by_friction_front + by_friction_rear) / (
        m * u
    )
    F[DugoffState.YAW_ACCELERATION, DugoffState.SIDESLIP] = (a * slope_front - b * slope_rear) / i_z
    F[DugoffState.YAW_ACCELERATION, DugoffState.YAW_RATE] = (
        a * a * slope_front + b * b * slope_rear
    ) / (i_z * u)
    F[DugoffState.YAW_ACCELERATION, DugoffState.STIFFNESS_FRONT] = a * by_stiffness_front / i_z
    F[DugoffState.YAW_ACCELERATION, DugoffState.STIFFNESS_REAR] = -b * by_stiffness_rear / i_z
    F[DugoffState.YAW_ACCELERATION, DugoffState.FRICTION] = (
        a * by_friction_front - b * by_friction_rear
    ) / i_z
    to_beta_dot, to_r_dot = -slope_front / (m * u), -a * slope_front / i_z  # Bx steer column
    steer_variance = parameters[STEER_NOISE_VARIANCE]
    Qd[DugoffState.SIDESLIP_RATE, DugoffState.SIDESLIP_RATE] = dt * (
        to_beta_dot * to_beta_dot * steer_variance
    )
    Qd[DugoffState.SIDESLIP_RATE, DugoffState.YAW_ACCELERATION] = dt * (
        to_beta_dot * to_r_dot * steer_variance
    )
    Qd[DugoffState.YAW_ACCELERATION, DugoffState.SIDESLIP_RATE] = Qd[
        DugoffState.SIDESLIP_RATE, DugoffState.YAW_ACCELERATION
    ]
    Qd[DugoffState.YAW_ACCELERATION, DugoffState.YAW_ACCELERATION] = dt * (
        to_r_dot * to_r_dot * steer_variance
    )
    Qd[DugoffState.STIFFNESS_FRONT, DugoffState.STIFFNESS_FRONT] = (
        dt * parameters[STIFFNESS_NOISE_VARIANCE]
    )
    Qd[DugoffState.STIFFNESS_REAR, DugoffState.STIFFNESS_REAR] = Qd[
        DugoffState.STIFFNESS_FRONT, DugoffState.STIFFNESS_FRONT
    ]
    Qd[DugoffState.FRICTION, DugoffState.FRICTION] = dt * parameters[FRICTION_NOISE_VARIANCE]
