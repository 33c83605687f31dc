"""``track-ekf``'s model as scalar functions (:mod:`observers.estimators.track_ekf` derives it:
(T1), (T1b),
(T2), (T3), the projection and the excitation gating), one copy for the Python filter and the
compiled loop (:mod:`observers.kernels`; the calling convention is that of
:mod:`observers.kernels.single_track`).

State x = [β, r, CF, CR, μ, b_ay, δ0] (indices :class:`TrackState`):
sideslip [rad], yaw rate [rad/s], axle cornering stiffness [N/rad], friction coefficient [-],
accelerometer offset [m/s²], steer-angle offset [rad].
"""

from __future__ import annotations

import math
from enum import IntEnum

import numpy as np

from observers.kernels.single_track import (
    CG_TO_FRONT_AXLE,
    CG_TO_REAR_AXLE,
    MASS,
    YAW_INERTIA,
)

#: gravitational acceleration used for the static axle loads and the friction floor [m/s²]
GRAVITY = 9.81


class TrackState(IntEnum):
    """The indices of track-ekf's state x = [β, r, CF, CR, μ, b_ay, δ0]."""

    SIDESLIP = 0  # β [rad]
    YAW_RATE = 1  # r [rad/s]
    STIFFNESS_FRONT = 2  # CF [N/rad]
    STIFFNESS_REAR = 3  # CR [N/rad]
    FRICTION = 4  # μ [-]
    ACCELEROMETER_OFFSET = 5  # b_ay [m/s²]
    STEER_OFFSET = 6  # δ0 [rad]


STATE_SIZE = len(TrackState)

# --- parameter record layout (after the vehicle's MASS … CG_TO_REAR_AXLE, 0-3) ------------------
#: σ_F² per axle [N²/s]; σ_C² [(N/rad)²/s]; σ_μ² [1/s]
AXLE_FORCE_NOISE_VARIANCE, STIFFNESS_NOISE_VARIANCE, FRICTION_NOISE_VARIANCE = 4, 5, 6
#: σ_b² [(m/s²)²/s] and σ_δ0² [rad²/s] of the offsets' random walks (0 when not estimated)
ACC_OFFSET_NOISE_VARIANCE, STEER_OFFSET_NOISE_VARIANCE = 7, 8
#: static axle loads FzF = M g b/L, FzR = M g a/L [N]
AXLE_LOAD_FRONT, AXLE_LOAD_REAR = 9, 10
#: the projection (module 5 of observers.estimators.track_ekf): stiffness floors [N/rad], μ floor
# [-],
#: friction margin [-]
STIFFNESS_FLOOR_FRONT, STIFFNESS_FLOOR_REAR, FRICTION_COEFFICIENT_FLOOR, FRICTION_MARGIN = (
    11, 12, 13, 14
)  # fmt: skip
#: the gating: stiffness excitation band (low, high) |a_y| [m/s²], friction excitation fraction
STIFFNESS_BAND_LOW, STIFFNESS_BAND_HIGH, FRICTION_EXCITATION_FRACTION = 15, 16, 17
#: κ of (T3) [rad/g]; the axle curve (:data:`TYRE_MODEL_CODES`)
ROLL_GAIN, TYRE_MODEL = 18, 19
PARAMETER_COUNT = 20
#: tyre_model setting -> its code in the record
TYRE_MODEL_CODES = {"algebraic": 0.0, "tanh": 1.0, "linear": 2.0}
LINEAR = 2.0


def tanh_axle_force(
    slip_angle: float, cornering_stiffness: float, friction_coefficient: float, load: float
) -> tuple[float, float, float, float]:
    """(T1) Fy = −μ Fz tanh(C α/(μ Fz)) [N] and its partials ∂Fy/∂α [N/rad], ∂Fy/∂C [rad],
    ∂Fy/∂μ [N]. slip_angle α [rad], cornering_stiffness C [N/rad] > 0, friction μ > 0,
    load Fz [N] > 0. With s = C α/(μ Fz)::

        ∂Fy/∂α = −C sech² s      ∂Fy/∂C = −α sech² s      ∂Fy/∂μ = −Fz (tanh s − s sech² s)
    """
    limit = friction_coefficient * load
    s = cornering_stiffness * slip_angle / limit
    tanh_s = math.tanh(s)
    sech2 = 1.0 - tanh_s * tanh_s
    return (
        -limit * tanh_s,
        -cornering_stiffness * sech2,
        -slip_angle * sech2,
        -load * (tanh_s - s * sech2),
    )


def algebraic_axle_force(
    slip_angle: float, cornering_stiffness: float, friction_coefficient: float, load: float
) -> tuple[float, float, float, float]:
    """(T1b) Fy = −C α / √(1 + s²), s = C α/(μ Fz) [N], and its partials (α, C, μ)::

        ∂Fy/∂α = −C (1 + s²)^(−3/2)     ∂Fy/∂C = −α (1 + s²)^(−3/2)
        ∂Fy/∂μ = −Fz s³ (1 + s²)^(−3/2)

    The same slope C at zero slip and limit μ Fz as (T1), but it bends earlier and approaches
    the limit more slowly (1 − 1/(2 s²) instead of 1 − 2 e^(−2 s)).
    """
    limit = friction_coefficient * load
    s = cornering_stiffness * slip_angle / limit
    root = math.sqrt(1.0 + s * s)
    bend = 1.0 / (root * root * root)
    return (
        -limit * s / root,
        -cornering_stiffness * bend,
        -slip_angle * bend,
        -load * s * s * s * bend,
    )


def linear_axle_force(
    slip_angle: float, cornering_stiffness: float, friction_coefficient: float, load: float
) -> tuple[float, float, float, float]:
    """Fy = −C α [N] and its partials (α, C, μ), the paper's linear axle
    (docs/models/observers.md)."""
    return -cornering_stiffness * slip_angle, -cornering_stiffness, -slip_angle, 0.0


def axle_force(
    tyre_model: float,
    slip_angle: float,
    cornering_stiffness: float,
    friction_coefficient: float,
    load: float,
) -> tuple[float, float, float, float]:
    """The axle curve the record's TYRE_MODEL code names (:data:`TYRE_MODEL_CODES`)."""
    if tyre_model == 0.0:
        return algebraic_axle_force(slip_angle, cornering_stiffness, friction_coefficient, load)
    if tyre_model == 1.0:
        return tanh_axle_force(slip_angle, cornering_stiffness, friction_coefficient, load)
    return linear_axle_force(slip_angle, cornering_stiffness, friction_coefficient, load)


def axle_forces(
    x: np.ndarray, steer_angle: float, speed: float, parameters: np.ndarray
) -> tuple[tuple[float, float, float, float], tuple[float, float, float, float]]:
    """Slip angles αF = β + a r/u − (δ − δ0), αR = β − b r/u (docs/models/observers.md, with
    the steer offset) and the axle curve's forces with their partials:
    ((FyF, ∂α, ∂C, ∂μ), (FyR, ∂α, ∂C, ∂μ))."""
    a, b = parameters[CG_TO_FRONT_AXLE], parameters[CG_TO_REAR_AXLE]
    beta, r, mu = x[TrackState.SIDESLIP], x[TrackState.YAW_RATE], x[TrackState.FRICTION]
    slip_front = beta + a * r / speed - (steer_angle - x[TrackState.STEER_OFFSET])
    slip_rear = beta - b * r / speed
    tyre = parameters[TYRE_MODEL]
    return (
        axle_force(
            tyre, slip_front, x[TrackState.STIFFNESS_FRONT], mu, parameters[AXLE_LOAD_FRONT]
        ),
        axle_force(tyre, slip_rear, x[TrackState.STIFFNESS_REAR], mu, parameters[AXLE_LOAD_REAR]),
    )


def track_ekf_project(
    x: np.ndarray, lateral_acceleration: float, parameters: np.ndarray, out: np.ndarray
) -> None:
    """The parameters the model may use (observers.estimators.track_ekf, 5): ``out`` = x with CF,
    CR above
    their floors and (saturating curves) μ above its floor and above the friction margin
    times |a_y|/g, a_y [m/s²] the last measured lateral acceleration."""
    for i in range(STATE_SIZE):
        out[i] = x[i]
    out[TrackState.STIFFNESS_FRONT] = max(
        x[TrackState.STIFFNESS_FRONT], parameters[STIFFNESS_FLOOR_FRONT]
    )
    out[TrackState.STIFFNESS_REAR] = max(
        x[TrackState.STIFFNESS_REAR], parameters[STIFFNESS_FLOOR_REAR]
    )
    if parameters[TYRE_MODEL] != LINEAR:
        out[TrackState.FRICTION] = max(
            x[TrackState.FRICTION],
            parameters[FRICTION_COEFFICIENT_FLOOR],
            parameters[FRICTION_MARGIN] * abs(lateral_acceleration) / GRAVITY,
        )


def track_ekf_euler_step(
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
    """Euler step of (T2) over Δt from a projected x, its exact Jacobian F = I + Δt ∂f/∂x
    (:meth:`observers.estimators.track_ekf.TrackEKF.transition` lists the partials), and Qd of the
    axle-force disturbance and the offsets' random walks (the gated ones:
    :func:`track_ekf_gate_process_noise`); previous_lateral_acceleration is unused here (the
    calling convention of :mod:`observers.kernels.single_track`)."""
    m, i_z = parameters[MASS], parameters[YAW_INERTIA]
    a, b, u, dt = parameters[CG_TO_FRONT_AXLE], parameters[CG_TO_REAR_AXLE], speed, time_step
    front, rear = axle_forces(x, steer_angle, speed, parameters)
    force_front, slope_front, by_stiffness_front, by_friction_front = front
    force_rear, slope_rear, by_stiffness_rear, by_friction_rear = rear
    beta_dot = (force_front + force_rear) / (m * u) - x[TrackState.YAW_RATE]
    r_dot = (a * force_front - b * force_rear) / i_z
    for i in range(STATE_SIZE):
        x_next[i] = x[i]
        F[i, i] = 1.0
    x_next[TrackState.SIDESLIP] += dt * beta_dot
    x_next[TrackState.YAW_RATE] += dt * r_dot
    F[TrackState.SIDESLIP, TrackState.SIDESLIP] += dt * ((slope_front + slope_rear) / (m * u))
    F[TrackState.SIDESLIP, TrackState.YAW_RATE] = dt * (
        (a * slope_front - b * slope_rear) / (m * u * u) - 1.0
    )
    F[TrackState.SIDESLIP, TrackState.STIFFNESS_FRONT] = dt * (by_stiffness_front / (m * u))
    F[TrackState.SIDESLIP, TrackState.STIFFNESS_REAR] = dt * (by_stiffness_rear / (m * u))
    F[TrackState.SIDESLIP, TrackState.FRICTION] = dt * (
        (by_friction_front + by_friction_rear) / (m * u)
    )
    F[TrackState.SIDESLIP, TrackState.STEER_OFFSET] = dt * (slope_front / (m * u))
    F[TrackState.YAW_RATE, TrackState.SIDESLIP] = dt * ((a * slope_front - b * slope_rear) / i_z)
    F[TrackState.YAW_RATE, TrackState.YAW_RATE] += dt * (
        (a * a * slope_front + b * b * slope_rear) / (i_z * u)
    )
    F[TrackState.YAW_RATE, TrackState.STIFFNESS_FRONT] = dt * (a * by_stiffness_front / i_z)
    F[TrackState.YAW_RATE, TrackState.STIFFNESS_REAR] = dt * (-b * by_stiffness_rear / i_z)
    F[TrackState.YAW_RATE, TrackState.FRICTION] = dt * (
        (a * by_friction_front - b * by_friction_rear) / i_z
    )
    F[TrackState.YAW_RATE, TrackState.STEER_OFFSET] = dt * (a * slope_front / i_z)
    # axle-force disturbance: per axle σ_F, entering β̇ as 1/(M u) and ṙ as (a, −b)/I
    to_beta_dot, to_r_dot_front, to_r_dot_rear = 1.0 / (m * u), a / i_z, -b / i_z
    force_variance = dt * parameters[AXLE_FORCE_NOISE_VARIANCE]
    sideslip, yaw_rate = TrackState.SIDESLIP, TrackState.YAW_RATE
    Qd[sideslip, sideslip] = force_variance * (
        to_beta_dot * to_beta_dot + to_beta_dot * to_beta_dot
    )
    Qd[sideslip, yaw_rate] = force_variance * (
        to_beta_dot * to_r_dot_front + to_beta_dot * to_r_dot_rear
    )
    Qd[yaw_rate, sideslip] = Qd[sideslip, yaw_rate]
    Qd[yaw_rate, yaw_rate] = force_variance * (
        to_r_dot_front * to_r_dot_front + to_r_dot_rear * to_r_dot_rear
    )
    Qd[TrackState.ACCELEROMETER_OFFSET, TrackState.ACCELEROMETER_OFFSET] = (
        dt * parameters[ACC_OFFSET_NOISE_VARIANCE]
    )
    Qd[TrackState.STEER_OFFSET, TrackState.STEER_OFFSET] = (
        dt * parameters[STEER_OFFSET_NOISE_VARIANCE]
    )


def stiffness_excited(lateral_acceleration: float, parameters: np.ndarray) -> bool:
    """CF, CR adapt at this measured |a_y| [m/s²] (the stiffness excitation band)."""
    size = abs(lateral_acceleration)
    return parameters[STIFFNESS_BAND_LOW] <= size <= parameters[STIFFNESS_BAND_HIGH]


def friction_excited(
    lateral_acceleration: float, friction_coefficient: float, parameters: np.ndarray
) -> bool:
    """μ adapts at this measured |a_y| [m/s²] (saturating curves only): |a_y| > the
    friction excitation fraction times μ g."""
    return parameters[TYRE_MODEL] != LINEAR and abs(lateral_acceleration) > (
        parameters[FRICTION_EXCITATION_FRACTION] * friction_coefficient * GRAVITY
    )


def track_ekf_gate_process_noise(
    x_next: np.ndarray,
    previous_lateral_acceleration: float,
    time_step: float,
    parameters: np.ndarray,
    Qd: np.ndarray,
) -> None:
    """The gated random walks (observers.estimators.track_ekf, 4): σ_C on CF, CR while the last
    measured
    a_y excites them, σ_μ on μ likewise; zero otherwise."""
    stiffness = stiffness_excited(previous_lateral_acceleration, parameters)
    stiffness_variance = time_step * parameters[STIFFNESS_NOISE_VARIANCE] if stiffness else 0.0
    Qd[TrackState.STIFFNESS_FRONT, TrackState.STIFFNESS_FRONT] = stiffness_variance
    Qd[TrackState.STIFFNESS_REAR, TrackState.STIFFNESS_REAR] = stiffness_variance
    friction = friction_excited(
        previous_lateral_acceleration, x_next[TrackState.FRICTION], parameters
    )
    Qd[TrackState.FRICTION, TrackState.FRICTION] = (
        time_step * parameters[FRICTION_NOISE_VARIANCE] if friction else 0.0
    )


def track_ekf_transition(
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
    """The whole prediction of track-ekf: project x (:func:`track_ekf_project`, into
    ``x_next`` as scratch), the Euler step (:func:`track_ekf_euler_step`), the gated noise
    (:func:`track_ekf_gate_process_noise`); the convention of
    :mod:`observers.kernels.single_track`."""
    track_ekf_project(x, previous_lateral_acceleration, parameters, x_next)
    projected = x_next.copy()
    track_ekf_euler_step(
        projected,
        steer_angle,
        speed,
        time_step,
        previous_lateral_acceleration,
        parameters,
        x_next,
        F,
        Qd,
    )
    track_ekf_gate_process_noise(x_next, previous_lateral_acceleration, time_step, parameters, Qd)


def track_ekf_measurement(
    x: np.ndarray,
    steer_angle: float,
    speed: float,
    parameters: np.ndarray,
    h: np.ndarray,
    H: np.ndarray,
) -> None:
    """(T3): h = [r, (1 + κ)(FyF + FyR)/M + b_ay] and its Jacobian H."""
    m, a, b, u = parameters[MASS], parameters[CG_TO_FRONT_AXLE], parameters[CG_TO_REAR_AXLE], speed
    front, rear = axle_forces(x, steer_angle, speed, parameters)
    scale = (1.0 + parameters[ROLL_GAIN]) / m  # (T3): the roll's share of gravity
    h[0] = x[TrackState.YAW_RATE]
    h[1] = scale * (front[0] + rear[0]) + x[TrackState.ACCELEROMETER_OFFSET]
    H[0, TrackState.YAW_RATE] = 1.0
    H[1, TrackState.SIDESLIP] = scale * (front[1] + rear[1])
    H[1, TrackState.YAW_RATE] = scale * (a * front[1] - b * rear[1]) / u
    H[1, TrackState.STIFFNESS_FRONT] = scale * front[2]
    H[1, TrackState.STIFFNESS_REAR] = scale * rear[2]
    H[1, TrackState.FRICTION] = scale * (front[3] + rear[3])
    H[1, TrackState.ACCELEROMETER_OFFSET] = 1.0
    H[1, TrackState.STEER_OFFSET] = scale * front[1]


def track_ekf_held(
    x: np.ndarray, lateral_acceleration: float, parameters: np.ndarray, held: np.ndarray
) -> bool:
    """The update's Schmidt gating (observers.estimators.track_ekf, 4) at the measured a_y [m/s²]
    and the
    predicted x: held[i] is set True for each state that gets no gain (CF, CR outside the
    excitation band; μ not excited), False for the others; returns whether any is held."""
    for i in range(STATE_SIZE):
        held[i] = False
    if not stiffness_excited(lateral_acceleration, parameters):
        held[TrackState.STIFFNESS_FRONT] = held[TrackState.STIFFNESS_REAR] = True
    if not friction_excited(lateral_acceleration, x[TrackState.FRICTION], parameters):
        held[TrackState.FRICTION] = True
    return held[TrackState.STIFFNESS_FRONT] or held[TrackState.FRICTION]
