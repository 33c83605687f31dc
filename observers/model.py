"""The linear single-track ("bicycle") model of docs/models/observers.md, the paper's Eq. (1)-(2).

This is the one home of those equations: the observers use them as their process model and
the linear truth in ``truthsim`` integrates them. Plain floats or numpy arrays in, SI units.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from truthsim.core.checks import positive


@dataclass(frozen=True)
class SingleTrackParameters:
    """Plain vehicle parameters an observer needs (Reina & Messina 2019, Table 1 for the paper car).

    mass [kg], yaw_inertia [kg m^2], cg_to_front_axle a and cg_to_rear_axle b [m], and the
    nominal axle cornering stiffness (both tyres of an axle) [N/rad].
    """

    mass: float
    yaw_inertia: float
    cg_to_front_axle: float
    cg_to_rear_axle: float
    cornering_stiffness_front: float
    cornering_stiffness_rear: float

    def __post_init__(self) -> None:
        for name in (
            "mass",
            "yaw_inertia",
            "cg_to_front_axle",
            "cg_to_rear_axle",
            "cornering_stiffness_front",
            "cornering_stiffness_rear",
        ):
            positive(name, getattr(self, name))

    @property
    def wheelbase(self) -> float:
        """a + b [m]."""
        return self.cg_to_front_axle + self.cg_to_rear_axle


def single_track_derivatives(
    sideslip: float | np.ndarray,
    yaw_rate: float | np.ndarray,
    steer_angle: float | np.ndarray,
    speed: float | np.ndarray,
    cornering_stiffness_front: float | np.ndarray,
    cornering_stiffness_rear: float | np.ndarray,
    vehicle: SingleTrackParameters,
) -> tuple[float | np.ndarray, float | np.ndarray]:
    """Sideslip rate [rad/s] and yaw acceleration [rad/s^2] of the linear model,
    docs/models/observers.md.

    sideslip β [rad], yaw_rate r [rad/s], steer_angle δ (road wheel) [rad], speed u [m/s] > 0,
    axle cornering stiffness CF, CR [N/rad]::

        β̇ = −(CF+CR)/(M u) β + ((CR b − CF a)/(M u²) − 1) r + CF/(M u) δ
        ṙ = (CR b − CF a)/I β − (CF a² + CR b²)/(I u) r + CF a/I δ
    """
    m, i_z = vehicle.mass, vehicle.yaw_inertia
    a, b = vehicle.cg_to_front_axle, vehicle.cg_to_rear_axle
    cf, cr, u = cornering_stiffness_front, cornering_stiffness_rear, speed
    beta_dot = (
        -(cf + cr) / (m * u) * sideslip
        + ((cr * b - cf * a) / (m * u * u) - 1.0) * yaw_rate
        + cf / (m * u) * steer_angle
    )
    r_dot = (
        (cr * b - cf * a) / i_z * sideslip
        - (cf * a * a + cr * b * b) / (i_z * u) * yaw_rate
        + cf * a / i_z * steer_angle
    )
    return beta_dot, r_dot


def steady_state_yaw_rate_gain(speed: float, vehicle: SingleTrackParameters) -> float:
    """Steady-state yaw-rate gain r/δ = u / (L + K u²) [1/s], K the understeer gradient.

    K = M/L (b/CF − a/CR) [rad s²/m] (Gillespie, Fundamentals of Vehicle Dynamics, Eq. 6-15).
    """
    a, b, length = vehicle.cg_to_front_axle, vehicle.cg_to_rear_axle, vehicle.wheelbase
    cf, cr = vehicle.cornering_stiffness_front, vehicle.cornering_stiffness_rear
    understeer_gradient = vehicle.mass / length * (b / cf - a / cr)
    return speed / (length + understeer_gradient * speed * speed)


def appendix_jacobian_entries(
    sideslip: float,
    yaw_rate: float,
    cornering_stiffness_front: float,
    cornering_stiffness_rear: float,
    steer_angle: float,
    speed: float,
    vehicle: SingleTrackParameters,
) -> tuple[float, float, float, float, float, float, float, float]:
    """The non-zero partials of β̇ and ṙ of the linear model, the paper's Appendix
    (docs/models/observers.md).

    Returns (A31, A32, A35, A36, A41, A42, A45, A46): ∂β̇/∂(β, r, CF, CR), then ∂ṙ/∂(β, r, CF,
    CR), as a flat tuple of floats (plain arithmetic, also compiled, :mod:`observers.kernels`)::

        A31 = −(CF+CR)/(M u)              A32 = −(CF a − CR b)/(M u²) − 1
        A35 = δ/(M u) − β/(M u) − a r/(M u²)        A36 = b r/(M u²) − β/(M u)
        A41 = −(CF a − CR b)/I            A42 = −(CF a² + CR b²)/(I u)
        A45 = a δ/I − a β/I − a² r/(I u)          A46 = b β/I − b² r/(I u)
    """
    beta, r, cf, cr = sideslip, yaw_rate, cornering_stiffness_front, cornering_stiffness_rear
    m, i_z = vehicle.mass, vehicle.yaw_inertia
    a, b = vehicle.cg_to_front_axle, vehicle.cg_to_rear_axle
    u, delta = speed, steer_angle
    return (
        -(cf + cr) / (m * u),  # A31
        -(cf * a - cr * b) / (m * u * u) - 1.0,  # A32
        delta / (m * u) - beta / (m * u) - a * r / (m * u * u),  # A35
        b * r / (m * u * u) - beta / (m * u),  # A36
        -(cf * a - cr * b) / i_z,  # A41
        -(cf * a * a + cr * b * b) / (i_z * u),  # A42
        a * delta / i_z - a * beta / i_z - a * a * r / (i_z * u),  # A45
        b * beta / i_z - b * b * r / (i_z * u),  # A46
    )


def euler_transition(
    sideslip: float,
    yaw_rate: float,
    sideslip_rate: float,
    yaw_acceleration: float,
    cornering_stiffness_front: float,
    cornering_stiffness_rear: float,
    steer_angle: float,
    speed: float,
    time_step: float,
    vehicle: SingleTrackParameters,
) -> tuple[list[float], list[list[float]], list[list[float]]]:
    """One step of the paper's Euler-discretised model and its Jacobians (Reina & Messina 2019, Eq.
    8; docs/models/observers.md).

    Kinematic state k = [β, r, β̇, ṙ]::

        β_{k+1} = β_k + Δt β̇_k      r_{k+1} = r_k + Δt ṙ_k
        β̇_{k+1} = f3(β_k, r_k, CF, CR, δ_k)      ṙ_{k+1} = f4(β_k, r_k, CF, CR, δ_k)

    Returns k_next (4), ∂k_next/∂k (4 x 4) and ∂k_next/∂(CF, CR) (4 x 2) as plain lists of
    floats (the filters assemble their matrices from them in one step; this runs at every
    sample). The entries are the paper's Appendix A31..A46 (:func:`appendix_jacobian_entries`).
    """
    beta, r, cf, cr = sideslip, yaw_rate, cornering_stiffness_front, cornering_stiffness_rear
    dt = time_step
    f3, f4 = single_track_derivatives(beta, r, steer_angle, speed, cf, cr, vehicle)
    a31, a32, a35, a36, a41, a42, a45, a46 = appendix_jacobian_entries(
        beta, r, cf, cr, steer_angle, speed, vehicle
    )
    k_next = [beta + dt * sideslip_rate, r + dt * yaw_acceleration, f3, f4]
    d_kinematic = [
        [1.0, 0.0, dt, 0.0],
        [0.0, 1.0, 0.0, dt],
        [a31, a32, 0.0, 0.0],
        [a41, a42, 0.0, 0.0],
    ]
    d_stiffness = [[0.0, 0.0], [0.0, 0.0], [a35, a36], [a45, a46]]
    return k_next, d_kinematic, d_stiffness


def steer_noise_gain(
    cornering_stiffness_front: float, speed: float, vehicle: SingleTrackParameters
) -> tuple[float, float]:
    """The non-zero entries Bx[3,1] = CF/(M u) and Bx[4,1] = a CF/I (docs/models/observers.md,
    1-based): how a
    steer disturbance enters β̇ and ṙ."""
    cf = cornering_stiffness_front
    return cf / (vehicle.mass * speed), vehicle.cg_to_front_axle * cf / vehicle.yaw_inertia


def rate_state_measurement(x: np.ndarray, speed: float) -> tuple[np.ndarray, np.ndarray]:
    """h = [r, u β̇ + u r] and H for a state that starts [β, r, β̇, ...] (docs/models/observers.md,
    h1, h2):
    H = [[0 1 0 0 ...], [0 u u 0 ...]]."""
    H = np.zeros((2, x.size))
    H[0, 1] = 1.0
    H[1, 1] = H[1, 2] = speed
    return np.array([x[1], speed * (x[2] + x[1])]), H


def sensor_noise_covariance(
    gyro_noise_std_deg_s: float, accelerometer_noise_std: float
) -> np.ndarray:
    """R = diag(σ_gyro², σ_acc²) with σ_gyro in deg/s and σ_acc in m/s²
    (docs/models/observers.md)."""
    return np.diag([math.radians(gyro_noise_std_deg_s) ** 2, accelerometer_noise_std**2])


# --- physical bounds of the settings the EKFs share (observers.base.setting) ----------------
# (low, high, unit). Beyond them a setting stops describing a car or a sensor: a noise density
# of 1e-300 makes R or Qd exactly singular, 1e300 overflows its square. The reasons, for
# docs/reference/divergence-and-smoothing.md:
#: σ_δ of the road-wheel steer angle [deg]: 1e-4 deg is below any steering sensor's
#: resolution, 30 deg is no measurement at all
STEER_NOISE_BOUNDS = (1e-4, 30.0, "deg")
#: σ_gyro [deg/s]: a navigation-grade gyro's noise is about 1e-4 deg/s; 100 deg/s is a
#: yaw-rate signal with no information left
GYRO_NOISE_BOUNDS = (1e-4, 100.0, "deg/s")
#: σ_acc [m/s²]: 1e-4 m/s² (10 µg) is a navigation-grade accelerometer; 50 m/s² (5 g) is
#: more than any car's lateral acceleration
ACCELEROMETER_NOISE_BOUNDS = (1e-4, 50.0, "m/s^2")
#: prior σ of each kinematic state [deg, deg/s, deg/s, deg/s²]: 1e-4 to half a turn
KINEMATIC_PRIOR_BOUNDS = (1e-4, 180.0, "deg, deg/s, deg/s or deg/s^2")
#: random-walk intensity σ_C of an axle cornering stiffness [N/rad/√s]: from 1e-9, a stiffness
#: held as known (a variance of 1e-18 N²/rad² a second, still far above round-off against a
#: stiffness of 1e5 N/rad), up to 1e7, a hundred times a car axle's stiffness per √s
STIFFNESS_NOISE_BOUNDS = (1e-9, 1e7, "N/rad/sqrt(s)")
#: an axle cornering stiffness (a prior or a fixed value) as a fraction of the vehicle's
#: nominal one: a tenth to five times (inside the divergence envelope's ten times,
#: observers.truth_free.divergence)
STIFFNESS_FRACTION_BOUNDS = (0.1, 5.0, "of nominal")
#: prior σ of the stiffness as a fraction of the nominal one: from 1e-9, a stiffness given
#: as known, to ten times
STIFFNESS_STD_FRACTION_BOUNDS = (1e-9, 10.0, "of nominal")
#: the smallest stiffness a saturating model uses, as a fraction of the nominal one
STIFFNESS_FLOOR_BOUNDS = (1e-3, 1.0, "of nominal")
#: a tyre-road friction coefficient: from ice (0.05) to beyond racing slicks (3)
FRICTION_BOUNDS = (0.05, 3.0, "")
#: the smallest μ a saturating model uses, and a prior σ of μ
FRICTION_FLOOR_BOUNDS = (1e-3, 3.0, "")
#: random-walk intensity of μ [1/√s]
FRICTION_NOISE_BOUNDS = (1e-6, 10.0, "1/sqrt(s)")


class StiffnessPriorSettings(Protocol):
    """The two settings every adaptive filter's stiffness prior is made of."""

    initial_stiffness_fraction: float
    initial_stiffness_std_fraction: float


def stiffness_prior(
    vehicle: SingleTrackParameters, settings: StiffnessPriorSettings
) -> tuple[np.ndarray, np.ndarray]:
    """Prior mean and standard deviation of (CF, CR) [N/rad] of an adaptive filter: the
    settings' ``initial_stiffness_fraction`` and ``initial_stiffness_std_fraction`` of the
    vehicle's nominal axle stiffness."""
    nominal = np.array([vehicle.cornering_stiffness_front, vehicle.cornering_stiffness_rear])
    return (
        settings.initial_stiffness_fraction * nominal,
        settings.initial_stiffness_std_fraction * nominal,
    )
