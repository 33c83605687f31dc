"""The single-track filters' models as scalar functions: ``adaptive-ekf``, ``fixed-ekf`` and
``adaptive-ekf-zoh`` (docs/models/observers.md), one copy for the Python filters and the
compiled loops (:mod:`observers.kernels`).

Every function writes into arrays it is given and returns nothing, so that compiled code
allocates nothing per sample. Shapes, with m the filter's state size::

    transition(x, steer_angle, speed, time_step, previous_lateral_acceleration,
               parameters, x_next, F, Qd)
        x (m,) the estimate after sample k−1; steer_angle δ [rad] and speed u [m/s] of sample
        k−1 (held over the step); time_step Δt [s]; previous_lateral_acceleration: the last
        measured a_y [m/s²] (unused by these models, read by track-ekf's gating);
        parameters: the filter's record (layout below); writes x⁻ (m,), F = ∂f/∂x (m, m)
        and Qd (m, m).
    measurement(x, steer_angle, speed, parameters, h, H)
        at sample k's own δ and u; writes h (2,) = [r, a_y] predicted and H (2, m).

F, Qd and H must hold zeros where a model writes nothing (the entries each function writes
are the same at every call, so buffers are zeroed once).

Parameter record (one float vector, :meth:`~observers.ekf.ExtendedKalmanFilter.kernel_parameters`
of the filter): the vehicle, then the filter's noise and constants, at the indices below. SI
units: kg, kg m², m, rad², N/rad.
"""

from __future__ import annotations

import math
from enum import IntEnum
from typing import NamedTuple

import numpy as np

from observers.model import (
    SingleTrackParameters,
    appendix_jacobian_entries,
    single_track_derivatives,
    steer_noise_gain,
)
from observers.zoh import COMPLEX_STEP, zoh_step

# --- parameter record layout ------------------------------------------------------------------
#: every filter: vehicle mass [kg], yaw inertia [kg m²], CG to front / rear axle [m]
MASS, YAW_INERTIA, CG_TO_FRONT_AXLE, CG_TO_REAR_AXLE = 0, 1, 2, 3
#: every filter: σ_δ² [rad²] (Qd carries Δt σ_δ², docs/models/observers.md)
STEER_NOISE_VARIANCE = 4
#: adaptive-ekf, adaptive-ekf-zoh, dugoff-ekf: σ_CF² = σ_CR² [(N/rad)² per s]
STIFFNESS_NOISE_VARIANCE = 5
#: fixed-ekf: the constant axle cornering stiffness CF, CR [N/rad]
FIXED_STIFFNESS_FRONT, FIXED_STIFFNESS_REAR = 5, 6
#: record lengths
ADAPTIVE_PARAMETERS, FIXED_PARAMETERS = 6, 7


# --- state layouts ----------------------------------------------------------------------------
class RateState(IntEnum):
    """fixed-ekf's state x = [β, r, β̇, ṙ], also the first four entries of the adaptive and the
    Dugoff states (:func:`rate_state_measurement` reads them)."""

    SIDESLIP = 0  # β [rad]
    YAW_RATE = 1  # r [rad/s]
    SIDESLIP_RATE = 2  # β̇ [rad/s]
    YAW_ACCELERATION = 3  # ṙ [rad/s²]


class AdaptiveState(IntEnum):
    """adaptive-ekf's state x = [β, r, β̇, ṙ, CF, CR] (the paper's Eq. 8)."""

    SIDESLIP = 0  # β [rad]
    YAW_RATE = 1  # r [rad/s]
    SIDESLIP_RATE = 2  # β̇ [rad/s]
    YAW_ACCELERATION = 3  # ṙ [rad/s²]
    STIFFNESS_FRONT = 4  # CF [N/rad]
    STIFFNESS_REAR = 5  # CR [N/rad]


class ZohState(IntEnum):
    """adaptive-ekf-zoh's state x = [β, r, CF, CR] (Z1)."""

    SIDESLIP = 0  # β [rad]
    YAW_RATE = 1  # r [rad/s]
    STIFFNESS_FRONT = 2  # CF [N/rad]
    STIFFNESS_REAR = 3  # CR [N/rad]


class VehicleConstants(NamedTuple):
    """The vehicle fields the model functions of :mod:`observers.model` read, with the names of
    :class:`~observers.model.SingleTrackParameters`, as a tuple that compiled code can build."""

    mass: float
    yaw_inertia: float
    cg_to_front_axle: float
    cg_to_rear_axle: float


def vehicle_of(parameters: np.ndarray) -> VehicleConstants:
    """The vehicle of a parameter record."""
    return VehicleConstants(
        parameters[MASS],
        parameters[YAW_INERTIA],
        parameters[CG_TO_FRONT_AXLE],
        parameters[CG_TO_REAR_AXLE],
    )


def vehicle_record(vehicle: SingleTrackParameters, steer_noise_std_deg: float) -> list[float]:
    """Record entries MASS … STEER_NOISE_VARIANCE from a vehicle and σ_δ [deg]."""
    v = vehicle
    steer_noise_variance = math.radians(steer_noise_std_deg) ** 2
    return [v.mass, v.yaw_inertia, v.cg_to_front_axle, v.cg_to_rear_axle, steer_noise_variance]


# --- adaptive-ekf (observers.estimators.adaptive_ekf)
# -----------------------------------------------------
def adaptive_ekf_transition(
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
    """x = [β, r, β̇, ṙ, CF, CR]: the Euler step (the paper's Eq. 8), its Jacobian (the
    paper's Appendix A31..A46) and Qd = Δt Bx Q Bxᵀ with Q = diag(σ_δ², σ_CF², σ_CR²)
    (docs/models/observers.md)."""
    vehicle = vehicle_of(parameters)
    beta, r, beta_dot, r_dot, cf, cr = (
        x[AdaptiveState.SIDESLIP],
        x[AdaptiveState.YAW_RATE],
        x[AdaptiveState.SIDESLIP_RATE],
        x[AdaptiveState.YAW_ACCELERATION],
        x[AdaptiveState.STIFFNESS_FRONT],
        x[AdaptiveState.STIFFNESS_REAR],
    )
    f3, f4 = single_track_derivatives(beta, r, steer_angle, speed, cf, cr, vehicle)
    a31, a32, a35, a36, a41, a42, a45, a46 = appendix_jacobian_entries(
        beta, r, cf, cr, steer_angle, speed, vehicle
    )
    x_next[AdaptiveState.SIDESLIP] = beta + time_step * beta_dot
    x_next[AdaptiveState.YAW_RATE] = r + time_step * r_dot
    x_next[AdaptiveState.SIDESLIP_RATE] = f3
    x_next[AdaptiveState.YAW_ACCELERATION] = f4
    x_next[AdaptiveState.STIFFNESS_FRONT] = cf
    x_next[AdaptiveState.STIFFNESS_REAR] = cr
    F[AdaptiveState.SIDESLIP, AdaptiveState.SIDESLIP] = 1.0
    F[AdaptiveState.SIDESLIP, AdaptiveState.SIDESLIP_RATE] = time_step
    F[AdaptiveState.YAW_RATE, AdaptiveState.YAW_RATE] = 1.0
    F[AdaptiveState.YAW_RATE, AdaptiveState.YAW_ACCELERATION] = time_step
    F[AdaptiveState.SIDESLIP_RATE, AdaptiveState.SIDESLIP] = a31
    F[AdaptiveState.SIDESLIP_RATE, AdaptiveState.YAW_RATE] = a32
    F[AdaptiveState.SIDESLIP_RATE, AdaptiveState.STIFFNESS_FRONT] = a35
    F[AdaptiveState.SIDESLIP_RATE, AdaptiveState.STIFFNESS_REAR] = a36
    F[AdaptiveState.YAW_ACCELERATION, AdaptiveState.SIDESLIP] = a41
    F[AdaptiveState.YAW_ACCELERATION, AdaptiveState.YAW_RATE] = a42
    F[AdaptiveState.YAW_ACCELERATION, AdaptiveState.STIFFNESS_FRONT] = a45
    F[AdaptiveState.YAW_ACCELERATION, AdaptiveState.STIFFNESS_REAR] = a46
    F[AdaptiveState.STIFFNESS_FRONT, AdaptiveState.STIFFNESS_FRONT] = 1.0
    F[AdaptiveState.STIFFNESS_REAR, AdaptiveState.STIFFNESS_REAR] = 1.0
    to_beta_dot, to_r_dot = steer_noise_gain(cf, speed, vehicle)  # Bx[3,1], Bx[4,1]
    steer_variance = time_step * parameters[STEER_NOISE_VARIANCE]
    Qd[AdaptiveState.SIDESLIP_RATE, AdaptiveState.SIDESLIP_RATE] = steer_variance * to_beta_dot**2
    Qd[AdaptiveState.SIDESLIP_RATE, AdaptiveState.YAW_ACCELERATION] = (
        steer_variance * to_beta_dot * to_r_dot
    )
    Qd[AdaptiveState.YAW_ACCELERATION, AdaptiveState.SIDESLIP_RATE] = Qd[
        AdaptiveState.SIDESLIP_RATE, AdaptiveState.YAW_ACCELERATION
    ]
    Qd[AdaptiveState.YAW_ACCELERATION, AdaptiveState.YAW_ACCELERATION] = (
        steer_variance * to_r_dot**2
    )
    Qd[AdaptiveState.STIFFNESS_FRONT, AdaptiveState.STIFFNESS_FRONT] = (
        time_step * parameters[STIFFNESS_NOISE_VARIANCE]
    )
    Qd[AdaptiveState.STIFFNESS_REAR, AdaptiveState.STIFFNESS_REAR] = Qd[
        AdaptiveState.STIFFNESS_FRONT, AdaptiveState.STIFFNESS_FRONT
    ]


def rate_state_measurement(
    x: np.ndarray,
    steer_angle: float,
    speed: float,
    parameters: np.ndarray,
    h: np.ndarray,
    H: np.ndarray,
) -> None:
    """A state that starts [β, r, β̇, …]: h = [r, u β̇ + u r], H = [[0 1 0 …], [0 u u 0 …]]
    (docs/models/observers.md, h1, h2; adaptive-ekf, fixed-ekf, dugoff-ekf)."""
    h[0] = x[RateState.YAW_RATE]
    h[1] = speed * (x[RateState.SIDESLIP_RATE] + x[RateState.YAW_RATE])
    H[0, RateState.YAW_RATE] = 1.0
    H[1, RateState.YAW_RATE] = speed
    H[1, RateState.SIDESLIP_RATE] = speed


# --- fixed-ekf (observers.estimators.fixed_ekf)
# -----------------------------------------------------------
def fixed_ekf_transition(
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
    """x = [β, r, β̇, ṙ]: adaptive-ekf's rows without CF, CR, which are the record's constants
    FIXED_STIFFNESS_FRONT, FIXED_STIFFNESS_REAR; Qd = Δt Bx σ_δ² Bxᵀ."""
    vehicle = vehicle_of(parameters)
    cf, cr = parameters[FIXED_STIFFNESS_FRONT], parameters[FIXED_STIFFNESS_REAR]
    beta, r, beta_dot, r_dot = (
        x[RateState.SIDESLIP],
        x[RateState.YAW_RATE],
        x[RateState.SIDESLIP_RATE],
        x[RateState.YAW_ACCELERATION],
    )
    f3, f4 = single_track_derivatives(beta, r, steer_angle, speed, cf, cr, vehicle)
    a31, a32, _, _, a41, a42, _, _ = appendix_jacobian_entries(
        beta, r, cf, cr, steer_angle, speed, vehicle
    )
    x_next[RateState.SIDESLIP] = beta + time_step * beta_dot
    x_next[RateState.YAW_RATE] = r + time_step * r_dot
    x_next[RateState.SIDESLIP_RATE] = f3
    x_next[RateState.YAW_ACCELERATION] = f4
    F[RateState.SIDESLIP, RateState.SIDESLIP] = 1.0
    F[RateState.SIDESLIP, RateState.SIDESLIP_RATE] = time_step
    F[RateState.YAW_RATE, RateState.YAW_RATE] = 1.0
    F[RateState.YAW_RATE, RateState.YAW_ACCELERATION] = time_step
    F[RateState.SIDESLIP_RATE, RateState.SIDESLIP] = a31
    F[RateState.SIDESLIP_RATE, RateState.YAW_RATE] = a32
    F[RateState.YAW_ACCELERATION, RateState.SIDESLIP] = a41
    F[RateState.YAW_ACCELERATION, RateState.YAW_RATE] = a42
    to_beta_dot, to_r_dot = steer_noise_gain(cf, speed, vehicle)
    steer_variance = time_step * parameters[STEER_NOISE_VARIANCE]
    Qd[RateState.SIDESLIP_RATE, RateState.SIDESLIP_RATE] = steer_variance * to_beta_dot**2
    Qd[RateState.SIDESLIP_RATE, RateState.YAW_ACCELERATION] = (
        steer_variance * to_beta_dot * to_r_dot
    )
    Qd[RateState.YAW_ACCELERATION, RateState.SIDESLIP_RATE] = Qd[
        RateState.SIDESLIP_RATE, RateState.YAW_ACCELERATION
    ]
    Qd[RateState.YAW_ACCELERATION, RateState.YAW_ACCELERATION] = steer_variance * to_r_dot**2


# --- adaptive-ekf-zoh (observers.estimators.adaptive_ekf_zoh)
# ---------------------------------------------
def zoh_transition(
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
    """x = [β, r, CF, CR]: (Z1) with δ, u held, F by e^{AΔt} and complex steps, Qd with Bx's
    steer column Ψ b (:mod:`observers.estimators.adaptive_ekf_zoh` derives them)."""
    vehicle = vehicle_of(parameters)
    beta, r, cf, cr = (
        x[ZohState.SIDESLIP],
        x[ZohState.YAW_RATE],
        x[ZohState.STIFFNESS_FRONT],
        x[ZohState.STIFFNESS_REAR],
    )
    dt = time_step
    step_front = COMPLEX_STEP * max(abs(cf), 1.0)
    step_rear = COMPLEX_STEP * max(abs(cr), 1.0)
    by_front = zoh_step(beta, r, complex(cf, step_front), cr, steer_angle, speed, dt, vehicle)
    by_rear = zoh_step(beta, r, cf, complex(cr, step_rear), steer_angle, speed, dt, vehicle)
    (beta_f, r_f), psi, a = by_front
    (beta_r, r_r), _, _ = by_rear
    p11, p12, p21, p22 = psi[0].real, psi[1].real, psi[2].real, psi[3].real
    a11, a12, a21, a22 = a[0].real, a[1].real, a[2].real, a[3].real
    F[ZohState.SIDESLIP, ZohState.SIDESLIP] = 1.0 + p11 * a11 + p12 * a21
    F[ZohState.SIDESLIP, ZohState.YAW_RATE] = p11 * a12 + p12 * a22
    F[ZohState.SIDESLIP, ZohState.STIFFNESS_FRONT] = beta_f.imag / step_front
    F[ZohState.SIDESLIP, ZohState.STIFFNESS_REAR] = beta_r.imag / step_rear
    F[ZohState.YAW_RATE, ZohState.SIDESLIP] = p21 * a11 + p22 * a21
    F[ZohState.YAW_RATE, ZohState.YAW_RATE] = 1.0 + p21 * a12 + p22 * a22
    F[ZohState.YAW_RATE, ZohState.STIFFNESS_FRONT] = r_f.imag / step_front
    F[ZohState.YAW_RATE, ZohState.STIFFNESS_REAR] = r_r.imag / step_rear
    F[ZohState.STIFFNESS_FRONT, ZohState.STIFFNESS_FRONT] = 1.0
    F[ZohState.STIFFNESS_REAR, ZohState.STIFFNESS_REAR] = 1.0
    b1, b2 = steer_noise_gain(cf, speed, vehicle)  # b = [CF/(M u), a CF/I]
    g1, g2 = p11 * b1 + p12 * b2, p21 * b1 + p22 * b2  # Bx steer column Ψ b
    steer_variance = dt * parameters[STEER_NOISE_VARIANCE]
    Qd[ZohState.SIDESLIP, ZohState.SIDESLIP] = steer_variance * g1 * g1
    Qd[ZohState.SIDESLIP, ZohState.YAW_RATE] = steer_variance * g1 * g2
    Qd[ZohState.YAW_RATE, ZohState.SIDESLIP] = Qd[ZohState.SIDESLIP, ZohState.YAW_RATE]
    Qd[ZohState.YAW_RATE, ZohState.YAW_RATE] = steer_variance * g2 * g2
    Qd[ZohState.STIFFNESS_FRONT, ZohState.STIFFNESS_FRONT] = (
        dt * parameters[STIFFNESS_NOISE_VARIANCE]
    )
    Qd[ZohState.STIFFNESS_REAR, ZohState.STIFFNESS_REAR] = Qd[
        ZohState.STIFFNESS_FRONT, ZohState.STIFFNESS_FRONT
    ]
    x_next[ZohState.SIDESLIP] = beta_f.real
    x_next[ZohState.YAW_RATE] = r_f.real
    x_next[ZohState.STIFFNESS_FRONT] = cf
    x_next[ZohState.STIFFNESS_REAR] = cr


def zoh_measurement(
    x: np.ndarray,
    steer_angle: float,
    speed: float,
    parameters: np.ndarray,
    h: np.ndarray,
    H: np.ndarray,
) -> None:
    """(Z2): h = [r, u (f3(z, θ, δ_k) + r)], H = [[0, 1, 0, 0], [u A31, u (A32 + 1), u A35,
    u A36]] with the paper's Appendix entries at (z_k, δ_k)."""
    vehicle = vehicle_of(parameters)
    beta, r, cf, cr = (
        x[ZohState.SIDESLIP],
        x[ZohState.YAW_RATE],
        x[ZohState.STIFFNESS_FRONT],
        x[ZohState.STIFFNESS_REAR],
    )
    u = speed
    f3, _ = single_track_derivatives(beta, r, steer_angle, u, cf, cr, vehicle)
    a31, a32, a35, a36, _, _, _, _ = appendix_jacobian_entries(
        beta, r, cf, cr, steer_angle, u, vehicle
    )
    h[0] = r
    h[1] = u * (f3 + r)
    H[0, ZohState.YAW_RATE] = 1.0
    H[1, ZohState.SIDESLIP] = u * a31
    H[1, ZohState.YAW_RATE] = u * (a32 + 1.0)
    H[1, ZohState.STIFFNESS_FRONT] = u * a35
    H[1, ZohState.STIFFNESS_REAR] = u * a36


def nothing_held(
    x: np.ndarray, lateral_acceleration: float, parameters: np.ndarray, held: np.ndarray
) -> bool:
    """The update-gating hook of a filter that holds no state: writes nothing, returns False
    (track-ekf's :func:`observers.kernels.track.track_ekf_held` is the other one)."""
    return False
