"""``track-ukf``: the unscented Kalman filter on ``track-ekf``'s model (docs/models/ukf.md).

The model is that of :class:`~observers.estimators.track_ekf.TrackEKF` (saturating axle curves with
a
friction state, a_y from the axle forces, accelerometer and steer offsets, stiffness and
friction adapted only while excited; its module docstring derives it), not a copy of it: the
functions of :mod:`observers.kernels.track`, called here from Python and compiled into
:func:`observers.kernels.unscented.track_ukf_log`:

* the mean is projected onto the floors before the sigma points are drawn, as track-ekf
  projects its mean: CF, CR ≥ their floors, μ ≥ its floor and ≥ the friction margin × |a_y|/g
  of the last measured a_y (``track_ekf_project``);
* f of each sigma point is the Euler step of (T2) evaluated at the point projected onto the
  same floors, the point's own CF, CR and μ carried on unprojected
  (:func:`observers.kernels.unscented_models.track_ukf_transition`): the counterpart of
  track-ekf's identity rows of F, which keep the variance of a parameter at its floor (a
  projection of the sigma points themselves would collapse it there);
* Qd: track-ekf's at the (projected) mean, with its gated random walks of CF, CR and μ.
* h: (T3), ``track_ekf_measurement``, through the sigma points of the prediction.
* the update holds CF, CR outside the excitation band and μ while not excited
  (``track_ekf_held``): their gain rows are zero, so they keep their estimate and variance.

The saturating axle curve is where the unscented transform differs from the linearisation:
the sigma points see the curve bend over ±√m standard deviations of slip, where the EKF sees
only its slope at the mean.

Settings: those of ``track-ekf`` with the same defaults (chosen by track-ekf's author on the
first half of the real log; docs/results/real-log.md), and the unscented transform's α, β, κ.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from observers.base import ObserverSettingsError
from observers.estimators.track_ekf import TrackEKF, TrackEKFSettings
from observers.kernels import track, unscented_models
from observers.ukf import UKFOnEKFModel, UnscentedSettings


@dataclass(frozen=True)
class TrackUKFSettings(UnscentedSettings, TrackEKFSettings):
    """Settings of ``track-ukf``: every setting of ``track-ekf``
    (:class:`~observers.estimators.track_ekf.TrackEKFSettings`, same defaults, ranges and
    constraints),
    then the unscented transform's (:class:`~observers.ukf.UnscentedSettings`)."""

    def __post_init__(self) -> None:
        try:
            super().__post_init__()  # every bound, the unscented ones too, and the constraints
        except ObserverSettingsError as exc:
            raise ObserverSettingsError(f"track-ukf: {exc.detail}", exc.detail) from None


class TrackUKF(UKFOnEKFModel):
    """Sideslip, yaw rate, axle stiffness, friction and sensor offsets by the unscented
    transform on track-ekf's model."""

    name = "track-ukf"
    description = (
        "unscented Kalman filter on track-ekf's model: saturating axles with μ, sensor offsets"
    )
    state_names = TrackEKF.state_names
    Settings = TrackUKFSettings
    compiled_model = "observers.kernels.unscented:TRACK_UKF"
    ekf_class = TrackEKF

    def transition(
        self,
        x: np.ndarray,
        steer_angle: float,
        speed: float,
        time_step: float,
        previous_lateral_acceleration: float,
    ) -> tuple[np.ndarray, np.ndarray]:
        """track-ekf's prediction of one sigma point: the Euler step of (T2) at the point
        projected onto the floors, its own CF, CR, μ carried on, and Qd with the gated random
        walks (:func:`observers.kernels.unscented_models.track_ukf_transition`)."""
        m = x.size
        x_next, F, Qd = np.empty(m), np.zeros((m, m)), np.zeros((m, m))
        unscented_models.track_ukf_transition(
            x.tolist(), steer_angle, speed, time_step, previous_lateral_acceleration,
            self._record_values, x_next, F, Qd,
        )  # fmt: skip
        return x_next, Qd

    def projected_mean(self, x: np.ndarray, previous_lateral_acceleration: float) -> np.ndarray:
        """track-ekf's projection of the mean onto the floors
        (:func:`observers.kernels.track.track_ekf_project`)."""
        projected = np.empty(x.size)
        track.track_ekf_project(
            x.tolist(), previous_lateral_acceleration, self._record_values, projected
        )
        return projected

    def held_states(self, x: np.ndarray, lateral_acceleration: float) -> list[int]:
        """CF, CR outside the excitation band, μ while not excited
        (:func:`observers.kernels.track.track_ekf_held`)."""
        held = np.zeros(x.size, dtype=bool)
        track.track_ekf_held(x.tolist(), lateral_acceleration, self._record_values, held)
        return np.flatnonzero(held).tolist()
