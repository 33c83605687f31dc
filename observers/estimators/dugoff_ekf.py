"""The paper's "Dugoff-tyre EKF": the adaptive EKF with Dugoff axle forces and friction
(docs/models/observers.md).

Same filter as ``adaptive-ekf`` (:mod:`observers.estimators.adaptive_ekf`): the same Euler
structure,
measurements, noise model and settings, but the axle lateral forces come from the Dugoff tyre
model (:func:`tyres.dugoff.dugoff_lateral_force`, the one home of that formula), so that the
model stays valid when the tyres saturate, and the friction coefficient μ is estimated too.

State x = [β, r, β̇, ṙ, CF, CR, μ] (indices 0..6 below, counted from 0): sideslip [rad], yaw
rate [rad/s], sideslip rate [rad/s], yaw acceleration [rad/s²], front and rear axle cornering
stiffness [N/rad], tyre-road friction coefficient [-]; the last three are random walks.

Axle slip angles [rad] and static axle loads [N] (g = 9.81 m/s², L = a + b)::

    αF = β + a r/u − δ           αR = β − b r/u                          (docs/models/observers.md)
    FzF = M g b/L                FzR = M g a/L
    FyF = Dugoff(αF, FzF, CF, μ)   FyR = Dugoff(αR, FzR, CR, μ)         (ISO signs)

Discrete model, first-order Euler with the rates as states (the paper's Eq. 8)::

    β_{k+1} = β_k + Δt β̇_k                      r_{k+1} = r_k + Δt ṙ_k
    β̇_{k+1} = (FyF + FyR)/(M u) − r_k          (D1)
    ṙ_{k+1} = (a FyF − b FyR)/I                 (D2)
    CF_{k+1} = CF_k,  CR_{k+1} = CR_k,  μ_{k+1} = μ_k

Reduction to the paper's filter: in the Dugoff adhesion branch (λ ≥ 1, i.e. small slip or
large μ) Fy = −C tan α = −C α + O(α³). Substituting Fy = −C α into (D1), (D2) gives exactly
the paper's linear single-track equations (:func:`observers.model.single_track_derivatives`)::

    (FyF + FyR)/(M u) − r = −(CF+CR)/(M u) β + ((CR b − CF a)/(M u²) − 1) r + CF/(M u) δ
    (a FyF − b FyR)/I     = (CR b − CF a)/I β − (CF a² + CR b²)/(I u) r + CF a/I δ

so this filter differs from ``adaptive-ekf`` only by tan α − α ≈ α³/3 while no tyre saturates.

Measurements z = [r_gyro, a_y], h = [r, u β̇ + u r], as in the paper.

Positivity guard: Dugoff's model needs C > 0 and μ > 0. The transition projects the parameters
onto CF, CR ≥ ``stiffness_floor_fraction`` × nominal and μ ≥ ``friction_coefficient_floor``
before using them (the projected values are also the predicted parameters). The covariance is
propagated with the unconstrained random-walk rows (identity), and the force derivatives are
taken at the projected values, so that a parameter pushed onto its floor by a measurement
update keeps its uncertainty and can move back up. Away from the floors the Jacobian is exact.

Low speed: below ``min_speed`` the filter holds its estimate (:mod:`observers.ekf`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from observers.base import ObserverSettingsError, check_setting_bounds, setting
from observers.ekf import ExtendedKalmanFilter
from observers.kernels.dugoff import dugoff_ekf_transition
from observers.kernels.single_track import rate_state_measurement, vehicle_record
from observers.model import (
    ACCELEROMETER_NOISE_BOUNDS,
    FRICTION_BOUNDS,
    FRICTION_FLOOR_BOUNDS,
    FRICTION_NOISE_BOUNDS,
    GYRO_NOISE_BOUNDS,
    KINEMATIC_PRIOR_BOUNDS,
    STEER_NOISE_BOUNDS,
    STIFFNESS_FLOOR_BOUNDS,
    STIFFNESS_FRACTION_BOUNDS,
    STIFFNESS_NOISE_BOUNDS,
    STIFFNESS_STD_FRACTION_BOUNDS,
    sensor_noise_covariance,
    stiffness_prior,
)
from truthsim.core import signal_names

#: gravitational acceleration used for the static axle loads [m/s²]
GRAVITY = 9.81


@dataclass(frozen=True)
class DugoffEKFSettings:
    """Settings of ``dugoff-ekf`` (the kinematic and stiffness ones as for ``adaptive-ekf``).

    initial_stiffness_fraction: CF0, CR0 as a fraction of the nominal axle stiffness (0.7:
    30 % low, as in the paper); initial_friction_coefficient: μ0 [-];
    steer_noise_std_deg: σ_δ [deg]; stiffness_noise_std: σ_CF = σ_CR [N/rad per sqrt(s)];
    friction_noise_std: σ_μ, random-walk intensity of μ [1 per sqrt(s)] (the μ variance grows
    by σ_μ² Δt per step; 0.02 lets μ move by about 0.02 in 1 s when nothing is learnt);
    gyro_noise_std_deg_s: σ_gyro [deg/s]; accelerometer_noise_std: σ_acc [m/s²];
    initial_std: prior standard deviations of (β [deg], r [deg/s], β̇ [deg/s], ṙ [deg/s²]);
    initial_stiffness_std_fraction: prior σ of CF, CR as a fraction of the nominal stiffness;
    initial_friction_std: prior σ of μ [-];
    friction_coefficient_floor: smallest μ the model uses [-] (positivity guard, must be below
    initial_friction_coefficient); stiffness_floor_fraction: smallest CF, CR the model uses, as
    a fraction of the nominal stiffness (must be below initial_stiffness_fraction).
    Each setting's accepted range is declared with it (:func:`observers.base.setting`).
    """

    initial_stiffness_fraction: float = setting(0.7, *STIFFNESS_FRACTION_BOUNDS)
    initial_friction_coefficient: float = setting(1.0, *FRICTION_BOUNDS)
    steer_noise_std_deg: float = setting(0.3, *STEER_NOISE_BOUNDS, tune=(0.01, 10.0), scale="log")
    stiffness_noise_std: float = setting(
        500.0, *STIFFNESS_NOISE_BOUNDS, tune=(1.0, 1e5), scale="log"
    )
    friction_noise_std: float = setting(0.02, *FRICTION_NOISE_BOUNDS, tune=(1e-4, 1.0), scale="log")
    gyro_noise_std_deg_s: float = setting(1.0, *GYRO_NOISE_BOUNDS, tune=(0.01, 10.0), scale="log")
    accelerometer_noise_std: float = setting(
        0.5, *ACCELEROMETER_NOISE_BOUNDS, tune=(0.01, 5.0), scale="log"
    )
    initial_std: tuple[float, float, float, float] = setting(
        (1.0, 1.0, 1.0, 1.0), *KINEMATIC_PRIOR_BOUNDS
    )
    initial_stiffness_std_fraction: float = setting(
        0.3, *STIFFNESS_STD_FRACTION_BOUNDS, tune=(0.01, 1.0), scale="log"
    )
    initial_friction_std: float = setting(
        0.3, *FRICTION_FLOOR_BOUNDS, tune=(0.01, 1.0), scale="log"
    )
    friction_coefficient_floor: float = setting(0.05, *FRICTION_FLOOR_BOUNDS)
    stiffness_floor_fraction: float = setting(0.05, *STIFFNESS_FLOOR_BOUNDS)

    def __post_init__(self) -> None:
        # initial_std: β [deg], r [deg/s], β̇ [deg/s], ṙ [deg/s²]
        check_setting_bounds(self, "dugoff-ekf")
        if not self.friction_coefficient_floor < self.initial_friction_coefficient:
            detail = (
                f"friction_coefficient_floor = {self.friction_coefficient_floor!r}: "
                f"must be below initial_friction_coefficient = "
                f"{self.initial_friction_coefficient!r}"
            )
            raise ObserverSettingsError(f"dugoff-ekf: {detail}", detail)
        if not self.stiffness_floor_fraction < self.initial_stiffness_fraction:
            detail = (
                f"stiffness_floor_fraction = {self.stiffness_floor_fraction!r}: "
                f"must be below initial_stiffness_fraction = {self.initial_stiffness_fraction!r}"
            )
            raise ObserverSettingsError(f"dugoff-ekf: {detail}", detail)


class DugoffEKF(ExtendedKalmanFilter):
    """Sideslip, yaw rate, axle cornering stiffness and friction with Dugoff tyres
    (docs/models/observers.md)."""

    name = "dugoff-ekf"
    description = "augmented EKF with Dugoff axle tyres: β, r, axle cornering stiffness and μ"
    state_names = (
        signal_names.SIDESLIP,
        signal_names.YAW_RATE,
        signal_names.SIDESLIP_RATE,
        signal_names.YAW_ACCELERATION,
        signal_names.CORNERING_STIFFNESS_FRONT,
        signal_names.CORNERING_STIFFNESS_REAR,
        signal_names.FRICTION_COEFFICIENT,
    )
    Settings = DugoffEKFSettings
    compiled_model = "observers.kernels.compiled:DUGOFF_EKF"

    def _reset_estimate(self) -> None:
        v, s = self.vehicle, self.settings
        weight = v.mass * GRAVITY
        #: static axle loads [N]: front M g b/L, rear M g a/L
        self.axle_loads = np.array(
            [weight * v.cg_to_rear_axle / v.wheelbase, weight * v.cg_to_front_axle / v.wheelbase]
        )
        #: smallest axle cornering stiffness the model uses [N/rad] (front, rear)
        self.stiffness_floors = s.stiffness_floor_fraction * np.array(
            [v.cornering_stiffness_front, v.cornering_stiffness_rear]
        )
        super()._reset_estimate()

    def kernel_parameters(self) -> np.ndarray:
        """The record of :mod:`observers.kernels.dugoff`: the vehicle, σ_δ², σ_CF², σ_μ², the
        axle loads, the stiffness floors and the μ floor."""
        s = self.settings
        return np.array(
            vehicle_record(self.vehicle, s.steer_noise_std_deg)
            + [s.stiffness_noise_std**2, s.friction_noise_std**2]
            + self.axle_loads.tolist()
            + self.stiffness_floors.tolist()
            + [s.friction_coefficient_floor]
        )

    def initial_state(self) -> np.ndarray:
        """β, r, β̇, ṙ = 0; CF, CR at ``initial_stiffness_fraction`` of nominal; μ0."""
        mean = stiffness_prior(self.vehicle, self.settings)[0]
        return np.concatenate([np.zeros(4), mean, [self.settings.initial_friction_coefficient]])

    def initial_covariance(self) -> np.ndarray:
        s = self.settings
        kinematic = np.radians(np.asarray(s.initial_std, dtype=float))
        spread = [
            kinematic,
            stiffness_prior(self.vehicle, self.settings)[1],
            [s.initial_friction_std],
        ]
        return np.diag(np.concatenate(spread) ** 2)

    def measurement_covariance(self) -> np.ndarray:
        s = self.settings
        return sensor_noise_covariance(s.gyro_noise_std_deg_s, s.accelerometer_noise_std)

    def transition(
        self, x: np.ndarray, steer_angle: float, speed: float, time_step: float
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """f(x) (module docstring, D1-D2), its Jacobian F and Qd, for one step Δt.

        With the Dugoff partial derivatives of each axle force (i = F, R)::

            Fα_i = ∂Fy_i/∂α_i [N/rad]   FC_i = ∂Fy_i/∂C_i [rad]   Fμ_i = ∂Fy_i/∂μ [N]

        and the slip-angle partials ∂αF/∂β = ∂αR/∂β = 1, ∂αF/∂r = a/u, ∂αR/∂r = −b/u,
        ∂αF/∂δ = −1, the chain rule gives the rows of F for β̇ (row 2) and ṙ (row 3)::

            ∂β̇/∂β  = (FαF + FαR)/(M u)               ∂ṙ/∂β  = (a FαF − b FαR)/I
            ∂β̇/∂r  = (a FαF − b FαR)/(M u²) − 1      ∂ṙ/∂r  = (a² FαF + b² FαR)/(I u)
            ∂β̇/∂CF = FCF/(M u)                        ∂ṙ/∂CF = a FCF/I
            ∂β̇/∂CR = FCR/(M u)                        ∂ṙ/∂CR = −b FCR/I
            ∂β̇/∂μ  = (FμF + FμR)/(M u)               ∂ṙ/∂μ  = (a FμF − b FμR)/I

        (columns β̇, ṙ zero); rows 0-1 are the Euler rows [1 0 Δt 0 …], [0 1 0 Δt …]; rows 4-6
        identity (random walks). With the linear tyre (Fα = −C, FC = −α, Fμ = 0) these are the
        paper's Appendix entries A31..A46.

        Process noise Qd = Δt Bx Q Bxᵀ, Q = diag(σ_δ², σ_CF², σ_CR², σ_μ²). Bx's steer
        column is ∂f/∂δ of this model: [0, 0, −FαF/(M u), −a FαF/I, 0, 0, 0], which is the
        paper's [0, 0, CF/(M u), a CF/I] at small slip and shrinks as the front tyres saturate;
        the other columns put σ_CF, σ_CR, σ_μ on CF, CR, μ.
        """
        return self._model_transition(dugoff_ekf_transition, x, steer_angle, speed, time_step)

    def measurement(
        self, x: np.ndarray, steer_angle: float, speed: float
    ) -> tuple[np.ndarray, np.ndarray]:
        """h = [r, u β̇ + u r] (docs/models/observers.md)."""
        return self._model_measurement(rate_state_measurement, x, steer_angle, speed)
