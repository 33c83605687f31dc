"""``dugoff-ekf``'s model as a scalar function (:mod:`observers.estimators.dugoff_ekf` derives it:
(D1),
(D2), the positivity guard), one copy for the Python filter and the compiled loop
(:mod:`observers.kernels`; the calling convention of :mod:`observers.kernels.single_track`,
whose :func:`~observers.kernels.single_track.rate_state_measurement` is its measurement).
"""

from __future__ import annotations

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
    beta, r, beta_dot, r_dot = x[0], x[1], x[2], x[3]
    # positivity guard: the model uses the projected parameters
    stiffness_front = max(x[4], parameters[STIFFNESS_FLOOR_FRONT])
    stiffness_rear = max(x[5], parameters[STIFFNESS_FLOOR_REAR])
    mu = max(x[6], parameters[FRICTION_COEFFICIENT_FLOOR])
    force_front, slope_front, by_stiffness_front, by_friction_front = dugoff_lateral_force_scalar(
        beta + a * r / u - delta, parameters[AXLE_LOAD_FRONT], stiffness_front, mu
    )
    force_rear, slope_rear, by_stiffness_rear, by_friction_rear = dugoff_lateral_force_scalar(
        beta - b * r / u, parameters[AXLE_LOAD_REAR], stiffness_rear, mu
    )
    x_next[0] = beta + dt * beta_dot
    x_next[1] = r + dt * r_dot
    x_next[2] = (force_front + force_rear) / (m * u) - r  # D1
    x_next[3] = (a * force_front - b * force_rear) / i_z  # D2
    x_next[4], x_next[5], x_next[6] = stiffness_front, stiffness_rear, mu
    for i in range(7):
        F[i, i] = 1.0
    F[2, 2] = F[3, 3] = 0.0
    F[0, 2] = F[1, 3] = dt
    F[2, 0] = (slope_front + slope_rear) / (m * u)
    F[2, 1] = (a * slope_front - b * slope_rear) / (m * u * u) - 1.0
    F[2, 4] = by_stiffness_front / (m * u)
    F[2, 5] = by_stiffness_rear / (m * u)
    F[2, 6] = (by_friction_front + by_friction_rear) / (m * u)
    F[3, 0] = (a * slope_front - b * slope_rear) / i_z
    F[3, 1] = (a * a * slope_front + b * b * slope_rear) / (i_z * u)
    F[3, 4] = a * by_stiffness_front / i_z
    F[3, 5] = -b * by_stiffness_rear / i_z
    F[3, 6] = (a * by_friction_front - b * by_friction_rear) / i_z
    to_beta_dot, to_r_dot = -slope_front / (m * u), -a * slope_front / i_z  # Bx steer column
    steer_variance = parameters[STEER_NOISE_VARIANCE]
    Qd[2, 2] = dt * (to_beta_dot * to_beta_dot * steer_variance)
    Qd[2, 3] = Qd[3, 2] = dt * (to_beta_dot * to_r_dot * steer_variance)
    Qd[3, 3] = dt * (to_r_dot * to_r_dot * steer_variance)
    Qd[4, 4] = Qd[5, 5] = dt * parameters[STIFFNESS_NOISE_VARIANCE]
    Qd[6, 6] = dt * parameters[FRICTION_NOISE_VARIANCE]
