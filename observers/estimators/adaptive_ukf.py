"""``ukf``: the unscented Kalman filter on the augmented single-track model of ``adaptive-ekf``
(Reina & Messina 2019; docs/models/ukf.md).

The model is that of :class:`~observers.estimators.adaptive_ekf.AdaptiveEKF`, not a copy of it:
state
x = [β, r, β̇, ṙ, CF, CR], the paper's Euler step (Eq. 8) as f, Qd = Δt Bx Q Bxᵀ at the mean,
h = [r, u β̇ + u r], R = diag(σ_gyro², σ_acc²), the same prior; the functions are those of
:mod:`observers.kernels.single_track` (``adaptive_ekf_transition``, whose Jacobian the UKF
does not use, and ``rate_state_measurement``), called from Python through that observer and
compiled into :func:`observers.kernels.unscented.adaptive_ukf_log`. The cycle is the unscented
one of :mod:`observers.ukf`: where the EKF propagates the mean through f and the covariance
through the Jacobian, the sigma points carry the products of the stiffness with β, r and δ
through f, so the predicted β̇ and ṙ include the covariance of CF, CR with β and r that the
linearisation drops.

Settings: those of ``adaptive-ekf`` with the same defaults (the paper's noise levels), and
the unscented transform's α, β, κ (:class:`~observers.ukf.UnscentedSettings`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from observers.base import check_setting_bounds
from observers.estimators.adaptive_ekf import AdaptiveEKF, AdaptiveEKFSettings
from observers.ukf import UKFOnEKFModel, UnscentedSettings


@dataclass(frozen=True)
class AdaptiveUKFSettings(UnscentedSettings, AdaptiveEKFSettings):
    """Settings of ``ukf``: every setting of ``adaptive-ekf``
    (:class:`~observers.estimators.adaptive_ekf.AdaptiveEKFSettings`, same defaults and ranges),
    then
    the unscented transform's (:class:`~observers.ukf.UnscentedSettings`)."""

    def __post_init__(self) -> None:
        check_setting_bounds(self, "ukf")


class AdaptiveUKF(UKFOnEKFModel):
    """Sideslip, yaw rate and front/rear cornering stiffness by the unscented transform."""

    name = "ukf"
    description = (
        "unscented Kalman filter on adaptive-ekf's model: β, r and axle cornering stiffness"
    )
    state_names = AdaptiveEKF.state_names
    Settings = AdaptiveUKFSettings
    compiled_model = "observers.kernels.unscented:UKF"
    ekf_class = AdaptiveEKF

    def transition(
        self,
        x: np.ndarray,
        steer_angle: float,
        speed: float,
        time_step: float,
        previous_lateral_acceleration: float,
    ) -> tuple[np.ndarray, np.ndarray]:
        """adaptive-ekf's Euler step (the paper's Eq. 8) and Qd = Δt Bx Q Bxᵀ at x."""
        x_next, _, Qd = self.model.transition(x, steer_angle, speed, time_step)
        return x_next, Qd
