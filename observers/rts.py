"""Offline Rauch–Tung–Striebel smoothing of an EKF run, for logs processed after the drive.

A causal filter estimates x_k from the samples up to k; after the drive the whole log is
known, and the fixed-interval smoother estimates x_k from all of it (Rauch, Tung & Striebel,
AIAA J. 3 (1965); Särkkä, Bayesian Filtering and Smoothing (2013), Eq. 8.6 / 9.2 for the
extended form). With the filter's update x⁺_k, P⁺_k and its prediction x⁻_{k+1}, P⁻_{k+1}
through the transition Jacobian F_{k+1} = ∂f/∂x at x⁺_k, backwards from the last sample::

    G_k  = P⁺_k F_{k+1}ᵀ (P⁻_{k+1})⁻¹
    xˢ_k = x⁺_k + G_k (xˢ_{k+1} − x⁻_{k+1})
    Pˢ_k = P⁺_k + G_k (Pˢ_{k+1} − P⁻_{k+1}) G_kᵀ                                      (RTS)

starting from xˢ_n = x⁺_n, Pˢ_n = P⁺_n. Pˢ_k ≤ P⁺_k. A sample where the filter held its
estimate (below its minimum speed, or the first one) has F = I and x⁻ = x⁺ of the sample
before, so the smoothed estimate is carried through it unchanged.

Any :class:`~observers.ekf.ExtendedKalmanFilter` can be smoothed: it records (F, x⁻, P⁻) per
sample while :func:`smooth` runs it (its Python loop, the tested reference of the compiled
one). Other observers raise :class:`SmoothingError`. The smoothed run keeps the filter's
innovations (its NIS is the causal filter's).
"""

from __future__ import annotations

import time as wall_clock

import numpy as np
import pandas as pd

from observers.base import Observer, ObserverRun
from observers.ekf import ExtendedKalmanFilter

#: relative slack of the check Pˢ_k ≤ P⁺_k on the diagonal (rounding)
VARIANCE_TOLERANCE = 1e-6


class SmoothingError(ValueError):
    """The observer cannot be smoothed, or its recorded predictions cannot be inverted."""


def smooth(
    observer: Observer, log: pd.DataFrame | np.ndarray, measured: np.ndarray | None = None
) -> ObserverRun:
    """Run ``observer`` over a whole log (:mod:`observers.log` format, or the checked signal
    array of :func:`observers.log.log_signals`) and return the RTS-smoothed run (module
    docstring). The observer is reset first, as by :meth:`Observer.run`; ``measured`` as
    there (samples without a measurement are predictions, which the backward pass smooths
    like any other).
    """
    check_smoothable(observer)
    observer.record_predictions = True
    observer.prediction_capacity = max(len(log), 1)
    try:
        filtered = observer.run(log, reference=True, measured=measured)  # records every sample
        record = observer.prediction_record
    finally:
        del observer.record_predictions, observer.prediction_capacity  # back to the class's
        observer.prediction_record = None
    if record is None or len(record) != filtered.time.size:
        raise SmoothingError(
            f"{observer.name}: recorded {len(record or ())} predictions for "
            f"{filtered.time.size} "
            "samples; its _step must call _record_prediction once per sample"
        )
    start = wall_clock.perf_counter()
    n = record.count
    states, covariances = rts_backward_pass(
        filtered.states,
        filtered.covariances,
        record.jacobians[:n],
        record.states[:n],
        record.covariances[:n],
        observer.name,
    )
    elapsed = wall_clock.perf_counter() - start
    return ObserverRun(
        observer=filtered.observer,
        state_names=filtered.state_names,
        time=filtered.time,
        states=states,
        covariances=covariances,
        innovations=filtered.innovations,
        innovation_covariances=filtered.innovation_covariances,
        updated=filtered.updated,
        seconds_per_step=filtered.seconds_per_step + elapsed / filtered.time.size,
    )


def check_smoothable(observer: Observer) -> None:
    """Raise :class:`SmoothingError` unless ``observer`` records what the smoother needs."""
    if not isinstance(observer, ExtendedKalmanFilter):
        raise SmoothingError(
            f"{observer.name}: cannot be smoothed: the RTS smoother needs an EKF-type observer "
            "(observers.ekf.ExtendedKalmanFilter) that records its predictions; "
            f"{type(observer).__name__} does not"
        )


def rts_backward_pass(
    filtered_states: np.ndarray,
    filtered_covariances: np.ndarray,
    transition_jacobians: np.ndarray,
    predicted_states: np.ndarray,
    predicted_covariances: np.ndarray,
    owner: str = "smoother",
) -> tuple[np.ndarray, np.ndarray]:
    """(RTS) of the module docstring. Arrays per sample k = 0..n−1: x⁺_k (n, m), P⁺_k
    (n, m, m), and F_k, x⁻_k, P⁻_k of the prediction *into* sample k (entry 0 is unused).
    Returns the smoothed states (n, m) and covariances (n, m, m). A smoothed variance above
    the filter's (beyond rounding), which (RTS) cannot give when the filter's covariances are
    posteriors, or a non-finite state raises :class:`SmoothingError` (never a silently
    diverged result).

    A P⁻ that is exactly singular (a state the filter holds with zero variance) is inverted
    in the least-squares sense (pseudo-inverse), which leaves such a state as filtered.
    """
    n = filtered_states.shape[0]
    states = filtered_states.copy()
    covariances = filtered_covariances.copy()
    for k in range(n - 2, -1, -1):
        F, predicted, P_predicted = (
            transition_jacobians[k + 1], predicted_states[k + 1], predicted_covariances[k + 1]
        )  # fmt: skip
        P = filtered_covariances[k]
        FP = F @ P
        try:
            gain = np.linalg.solve(P_predicted, FP).T  # G = P Fᵀ (P⁻)⁻¹, P⁻ symmetric
        except np.linalg.LinAlgError:
            gain = (np.linalg.pinv(P_predicted) @ FP).T
        if not np.all(np.isfinite(gain)):
            raise SmoothingError(
                f"{owner}: smoother gain is not finite at sample {k} (predicted covariance "
                "not invertible)"
            )
        states[k] = filtered_states[k] + gain @ (states[k + 1] - predicted)
        smoothed = P + gain @ (covariances[k + 1] - P_predicted) @ gain.T
        covariances[k] = 0.5 * (smoothed + smoothed.T)
        variance, filtered_variance = np.diagonal(covariances[k]), np.diagonal(P)
        grown = ~(variance <= filtered_variance * (1.0 + VARIANCE_TOLERANCE) + 1e-300)
        if np.any(grown) or not np.all(np.isfinite(states[k])):
            i = int(np.argmax(grown)) if np.any(grown) else 0
            raise SmoothingError(
                f"{owner}: the backward pass is unstable at sample {k} (state {i}: smoothed "
                f"variance {variance[i]:.3g} above the filter's {filtered_variance[i]:.3g}); "
                "the filter's covariances are not posteriors there (e.g. a gain held to zero "
                "for long stretches), so no smoothed estimate is given"
            )
    return states, covariances
