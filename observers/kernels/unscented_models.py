"""What the UKFs add to the EKFs' model functions, in the same calling convention
(:mod:`observers.kernels.single_track`) and, like them, plain scalar Python that the Python
filters call and :mod:`observers.kernels.unscented` compiles (docs/models/ukf.md).

``project(x, previous_lateral_acceleration, parameters, out)`` maps the mean onto the
parameters its model may use before the sigma points are drawn (track-ekf projects its mean
there too); ``track_ukf_transition`` is track-ekf's prediction of one sigma point with the
EKF's treatment of that projection: the model is evaluated at the projected point, and the
parameter states are carried on unprojected (track-ekf's identity rows of F), so that the
sigma points below a floor keep the spread of the covariance.
"""

from __future__ import annotations

import numpy as np

from observers.kernels import track


def unprojected(
    x: np.ndarray, previous_lateral_acceleration: float, parameters: np.ndarray, out: np.ndarray
) -> None:
    """A model without floors: ``out`` = x."""
    for i in range(x.shape[0]):
        out[i] = x[i]


def track_ukf_transition(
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
    """One sigma point through track-ekf's prediction: the Euler step of (T2) at the point
    projected onto the floors (:func:`observers.kernels.track.track_ekf_project`,
    :func:`~observers.kernels.track.track_ekf_euler_step`), then CF, CR and μ of the point
    itself (not their projection), and Qd with the gated random walks
    (:func:`~observers.kernels.track.track_ekf_gate_process_noise`; at the mean, which the
    cycle has projected, these are track-ekf's)."""
    projected = np.empty(track.STATE_SIZE)
    track.track_ekf_project(x, previous_lateral_acceleration, parameters, projected)
    track.track_ekf_euler_step(
        projected, steer_angle, speed, time_step, previous_lateral_acceleration, parameters,
        x_next, F, Qd,
    )  # fmt: skip
    x_next[track.TrackState.STIFFNESS_FRONT] = x[track.TrackState.STIFFNESS_FRONT]
    x_next[track.TrackState.STIFFNESS_REAR] = x[track.TrackState.STIFFNESS_REAR]
    x_next[track.TrackState.FRICTION] = x[track.TrackState.FRICTION]
    track.track_ekf_gate_process_noise(
        x_next, previous_lateral_acceleration, time_step, parameters, Qd
    )
