"""The paper's conventional observer: the same EKF with the stiffness held fixed
(docs/models/observers.md).

State x = [β, r, β̇, ṙ] with the same Euler model, measurements and noise as ``adaptive-ekf``
(:mod:`observers.estimators.adaptive_ekf`), but CF and CR are constants — by default 20 % below the
nominal values, as in the paper's comparison.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from observers.base import check_setting_bounds, setting
from observers.ekf import ExtendedKalmanFilter
from observers.kernels.single_track import (
    fixed_ekf_transition,
    rate_state_measurement,
    vehicle_record,
)
from observers.model import (
    ACCELEROMETER_NOISE_BOUNDS,
    GYRO_NOISE_BOUNDS,
    KINEMATIC_PRIOR_BOUNDS,
    STEER_NOISE_BOUNDS,
    STIFFNESS_FRACTION_BOUNDS,
    sensor_noise_covariance,
)
from truthsim.core import signal_names


@dataclass(frozen=True)
class FixedEKFSettings:
    """Settings of ``fixed-ekf``.

    stiffness_fraction: CF, CR used, as a fraction of the nominal axle stiffness (paper: 0.8);
    noise and prior settings as for ``adaptive-ekf`` (accepted ranges declared with each).
    """

    stiffness_fraction: float = setting(0.8, *STIFFNESS_FRACTION_BOUNDS)
    steer_noise_std_deg: float = setting(0.3, *STEER_NOISE_BOUNDS, tune=(0.01, 10.0), scale="log")
    gyro_noise_std_deg_s: float = setting(1.0, *GYRO_NOISE_BOUNDS, tune=(0.01, 10.0), scale="log")
    accelerometer_noise_std: float = setting(
        0.5, *ACCELEROMETER_NOISE_BOUNDS, tune=(0.01, 5.0), scale="log"
    )
    initial_std: tuple[float, float, float, float] = setting(
        (1.0, 1.0, 1.0, 1.0), *KINEMATIC_PRIOR_BOUNDS
    )

    def __post_init__(self) -> None:
        # initial_std: β [deg], r [deg/s], β̇ [deg/s], ṙ [deg/s²]
        check_setting_bounds(self, "fixed-ekf")


class FixedStiffnessEKF(ExtendedKalmanFilter):
    """Sideslip and yaw rate with fixed axle cornering stiffness (the paper's baseline)."""

    name = "fixed-ekf"
    description = "conventional EKF on [β, r, β̇, ṙ] with fixed stiffness (default 20 % low)"
    state_names = (
        signal_names.SIDESLIP,
        signal_names.YAW_RATE,
        signal_names.SIDESLIP_RATE,
        signal_names.YAW_ACCELERATION,
    )
    Settings = FixedEKFSettings
    compiled_model = "observers.kernels.compiled:FIXED_EKF"

    @property
    def cornering_stiffness(self) -> tuple[float, float]:
        """The (front, rear) axle stiffness the filter uses [N/rad]."""
        fraction = self.settings.stiffness_fraction
        return (
            fraction * self.vehicle.cornering_stiffness_front,
            fraction * self.vehicle.cornering_stiffness_rear,
        )

    def initial_state(self) -> np.ndarray:
        return np.zeros(4)

    def initial_covariance(self) -> np.ndarray:
        return np.diag(np.radians(np.asarray(self.settings.initial_std, dtype=float)) ** 2)

    def measurement_covariance(self) -> np.ndarray:
        s = self.settings
        return sensor_noise_covariance(s.gyro_noise_std_deg_s, s.accelerometer_noise_std)

    def kernel_parameters(self) -> np.ndarray:
        """The record of :mod:`observers.kernels.single_track`: the vehicle, σ_δ², and the
        stiffness :attr:`cornering_stiffness` gives."""
        record = vehicle_record(self.vehicle, self.settings.steer_noise_std_deg)
        return np.array(record + list(self.cornering_stiffness))

    def transition(
        self, x: np.ndarray, steer_angle: float, speed: float, time_step: float
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """f, its Jacobian and Qd = Δt Bx σ_δ² Bxᵀ: adaptive-ekf's rows without CF, CR
        (:func:`observers.kernels.single_track.fixed_ekf_transition`)."""
        return self._model_transition(fixed_ekf_transition, x, steer_angle, speed, time_step)

    def measurement(
        self, x: np.ndarray, steer_angle: float, speed: float
    ) -> tuple[np.ndarray, np.ndarray]:
        """h = [r, u β̇ + u r] (docs/models/observers.md)."""
        return self._model_measurement(rate_state_measurement, x, steer_angle, speed)
