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
    beta, r, beta_dot, r_dot, cf, cr = x[0], x[1], x[2], x[3], x[4], x[5]
    f3, f4 = single_track_derivatives(beta, r, steer_angle, speed, cf, cr, vehicle)
    a31, a32, a35, a36, a41, a42, a45, a46 = appendix_jacobian_entries(
        beta, r, cf, cr, steer_angle, speed, vehicle
    )
    x_next[0] = beta + time_step * beta_dot
    x_next[1] = r + time_step * r_dot
    x_next[2], x_next[3], x_next[4], x_next[5] = f3, f4, cf, cr
    F[0, 0], F[0, 2] = 1.0, time_step
    F[1, 1], F[1, 3] = 1.0, time_step
    F[2, 0], F[2, 1], F[2, 4], F[2, 5] = a31, a32, a35, a36
    F[3, 0], F[3, 1], F[3, 4], F[3, 5] = a41, a42, a45, a46
    F[4, 4], F[5, 5] = 1.0, 1.0
    to_beta_dot, to_r_dot = steer_noise_gain(cf, speed, vehicle)  # Bx[3,1], Bx[4,1]
    steer_variance = time_step * parameters[STEER_NOISE_VARIANCE]
    Qd[2, 2] = steer_variance * to_beta_dot**2
    Qd[2, 3] = Qd[3, 2] = steer_variance * to_beta_dot * to_r_dot
    Qd[3, 3] = steer_variance * to_r_dot**2
    Qd[4, 4] = Qd[5, 5] = time_step * parameters[STIFFNESS_NOISE_VARIANCE]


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
    h[0] = x[1]
    h[1] = speed * (x[2] + x[1])
    H[0, 1] = 1.0
    H[1, 1] = speed
    H[1, 2] = speed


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
    beta, r, beta_dot, r_dot = x[0], x[1], x[2], x[3]
    f3, f4 = single_track_derivatives(beta, r, steer_angle, speed, cf, cr, vehicle)
    a31, a32, _, _, a41, a42, _, _ = appendix_jacobian_entries(
        beta, r, cf, cr, steer_angle, speed, vehicle
    )
    x_next[0] = beta + time_step * beta_dot
    x_next[1] = r + time_step * r_dot
    x_next[2], x_next[3] = f3, f4
    F[0, 0], F[0, 2] = 1.0, time_step
    F[1, 1], F[1, 3] = 1.0, time_step
    F[2, 0], F[2, 1] = a31, a32
    F[3, 0], F[3, 1] = a41, a42
    to_beta_dot, to_r_dot = steer_noise_gain(cf, speed, vehicle)
    steer_variance = time_step * parameters[STEER_NOISE_VARIANCE]
    Qd[2, 2] = steer_variance * to_beta_dot**2
    Qd[2, 3] = Qd[3, 2] = steer_variance * to_beta_dot * to_r_dot
    Qd[3, 3] = steer_variance * to_r_dot**2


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
    beta, r, cf, cr = x[0], x[1], x[2], x[3]
    dt = time_step
    step_front = COMPLEX_STEP * max(abs(cf), 1.0)
    step_rear = COMPLEX_STEP * max(abs(cr), 1.0)
    by_front = zoh_step(beta, r, complex(cf, step_front), cr, steer_angle, speed, dt, vehicle)
    by_rear = zoh_step(beta, r, cf, complex(cr, step_rear), steer_angle, speed, dt, vehicle)
    (beta_f, r_f), psi, a = by_front
    (beta_r, r_r), _, _ = by_rear
    p11, p12, p21, p22 = psi[0].real, psi[1].real, psi[2].real, psi[3].real
    a11, a12, a21, a22 = a[0].real, a[1].real, a[2].real, a[3].real
    F[0, 0] = 1.0 + p11 * a11 + p12 * a21
    F[0, 1] = p11 * a12 + p12 * a22
    F[0, 2] = beta_f.imag / step_front
    F[0, 3] = beta_r.imag / step_rear
    F[1, 0] = p21 * a11 + p22 * a21
    F[1, 1] = 1.0 + p21 * a12 + p22 * a22
    F[1, 2] = r_f.imag / step_front
    F[1, 3] = r_r.imag / step_rear
    F[2, 2], F[3, 3] = 1.0, 1.0
    b1, b2 = steer_noise_gain(cf, speed, vehicle)  # b = [CF/(M u), a CF/I]
    g1, g2 = p11 * b1 + p12 * b2, p21 * b1 + p22 * b2  # Bx steer column Ψ b
    steer_variance = dt * parameters[STEER_NOISE_VARIANCE]
    Qd[0, 0] = steer_variance * g1 * g1
    Qd[0, 1] = Qd[1, 0] = steer_variance * g1 * g2
    Qd[1, 1] = steer_variance * g2 * g2
    Qd[2, 2] = Qd[3, 3] = dt * parameters[STIFFNESS_NOISE_VARIANCE]
    x_next[0], x_next[1], x_next[2], x_next[3] = beta_f.real, r_f.real, cf, cr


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
    beta, r, cf, cr = x[0], x[1], x[2], x[3]
    u = speed
    f3, _ = single_track_derivatives(beta, r, steer_angle, u, cf, cr, vehicle)
    a31, a32, a35, a36, _, _, _, _ = appendix_jacobian_entries(
        beta, r, cf, cr, steer_angle, u, vehicle
    )
    h[0] = r
    h[1] = u * (f3 + r)
    H[0, 1] = 1.0
    H[1, 0], H[1, 1], H[1, 2], H[1, 3] = u * a31, u * (a32 + 1.0), u * a35, u * a36


def nothing_held(
    x: np.ndarray, lateral_acceleration: float, parameters: np.ndarray, held: np.ndarray
) -> bool:
    """The update-gating hook of a filter that holds no state: writes nothing, returns False
    (track-ekf's :func:`observers.kernels.track.track_ekf_held` is the other one)."""
    return False
