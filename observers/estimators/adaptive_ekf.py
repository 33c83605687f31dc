"""The augmented adaptive EKF of Reina & Messina (2019), exactly as published
(docs/models/observers.md).

State x = [β, r, β̇, ṙ, CF, CR]: sideslip [rad], yaw rate [rad/s], sideslip rate [rad/s],
yaw acceleration [rad/s²], front and rear axle cornering stiffness [N/rad], the last two as
random walks. First-order Euler discretisation with the rates as states (the paper's Eq. 8)::

    β_{k+1} = β_k + Δt β̇_k          r_{k+1} = r_k + Δt ṙ_k
    β̇_{k+1} = f3(β_k, r_k, CF_k, CR_k, δ_k)    ṙ_{k+1} = f4(...)    CF, CR constant

with f3, f4 the single-track equations (:func:`observers.model.single_track_derivatives`).
Measurements z = [r_gyro, a_y], h = [r, u β̇ + u r]. Qd = Δt Bx Q Bxᵀ with
Q = diag(σ_δ², σ_CF², σ_CR²); R = diag(σ_gyro², σ_acc²). Jacobian rows: the paper's Appendix.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from observers.base import check_setting_bounds, setting
from observers.ekf import ExtendedKalmanFilter
from observers.kernels.single_track import (
    adaptive_ekf_transition,
    rate_state_measurement,
    vehicle_record,
)
from observers.model import (
    ACCELEROMETER_NOISE_BOUNDS,
    GYRO_NOISE_BOUNDS,
    KINEMATIC_PRIOR_BOUNDS,
    STEER_NOISE_BOUNDS,
    STIFFNESS_FRACTION_BOUNDS,
    STIFFNESS_NOISE_BOUNDS,
    STIFFNESS_STD_FRACTION_BOUNDS,
    sensor_noise_covariance,
    stiffness_prior,
)
from truthsim.core import signal_names


@dataclass(frozen=True)
class AdaptiveEKFSettings:
    """Settings of ``adaptive-ekf`` (defaults: the paper's values, docs/models/observers.md).

    initial_stiffness_fraction: CF0, CR0 as a fraction of the nominal axle stiffness
    (the paper starts 30 % low: 0.7); steer_noise_std_deg σ_δ; stiffness_noise_std σ_CF = σ_CR
    [N/rad]; gyro_noise_std_deg_s σ_gyro; accelerometer_noise_std σ_acc [m/s²];
    initial_std: prior standard deviations of (β [deg], r [deg/s], β̇ [deg/s], ṙ [deg/s²]);
    initial_stiffness_std_fraction: prior σ of CF, CR as a fraction of the nominal stiffness.

    Each setting's accepted range is declared with it (:func:`observers.base.setting`; the
    reasons at the bounds in :mod:`observers.model`).
    """

    initial_stiffness_fraction: float = setting(0.7, *STIFFNESS_FRACTION_BOUNDS)
    steer_noise_std_deg: float = setting(0.3, *STEER_NOISE_BOUNDS, tune=(0.01, 10.0), scale="log")
    stiffness_noise_std: float = setting(
        500.0, *STIFFNESS_NOISE_BOUNDS, tune=(1.0, 1e5), scale="log"
    )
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

    def __post_init__(self) -> None:
        # initial_std: β [deg], r [deg/s], β̇ [deg/s], ṙ [deg/s²]
        check_setting_bounds(self, "adaptive-ekf")


class AdaptiveEKF(ExtendedKalmanFilter):
    """Sideslip, yaw rate and front/rear cornering stiffness (Reina & Messina 2019)."""

    name = "adaptive-ekf"
    description = "augmented EKF of Reina & Messina (2019): β, r and axle cornering stiffness"
    state_names = (
        signal_names.SIDESLIP,
        signal_names.YAW_RATE,
        signal_names.SIDESLIP_RATE,
        signal_names.YAW_ACCELERATION,
        signal_names.CORNERING_STIFFNESS_FRONT,
        signal_names.CORNERING_STIFFNESS_REAR,
    )
    Settings = AdaptiveEKFSettings
    compiled_model = "observers.kernels.compiled:ADAPTIVE_EKF"

    def initial_state(self) -> np.ndarray:
        """β, r, β̇, ṙ = 0; CF, CR at ``initial_stiffness_fraction`` of nominal."""
        return np.concatenate([np.zeros(4), stiffness_prior(self.vehicle, self.settings)[0]])

    def initial_covariance(self) -> np.ndarray:
        kinematic = np.radians(np.asarray(self.settings.initial_std, dtype=float))
        return np.diag(
            np.concatenate([kinematic, stiffness_prior(self.vehicle, self.settings)[1]]) ** 2
        )

    def measurement_covariance(self) -> np.ndarray:
        s = self.settings
        return sensor_noise_covariance(s.gyro_noise_std_deg_s, s.accelerometer_noise_std)

    def kernel_parameters(self) -> np.ndarray:
        """The record of :mod:`observers.kernels.single_track`: the vehicle, σ_δ², σ_CF²."""
        s = self.settings
        record = vehicle_record(self.vehicle, s.steer_noise_std_deg)
        return np.array(record + [s.stiffness_noise_std**2])

    def transition(
        self, x: np.ndarray, steer_angle: float, speed: float, time_step: float
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """f, its Jacobian (the paper's Appendix) and Qd = Δt Bx Q Bxᵀ
        (docs/models/observers.md), by
        :func:`observers.kernels.single_track.adaptive_ekf_transition`."""
        return self._model_transition(adaptive_ekf_transition, x, steer_angle, speed, time_step)

    def measurement(
        self, x: np.ndarray, steer_angle: float, speed: float
    ) -> tuple[np.ndarray, np.ndarray]:
        """h = [r, u β̇ + u r] (docs/models/observers.md)."""
        return self._model_measurement(rate_state_measurement, x, steer_angle, speed)
