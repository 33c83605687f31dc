"""Offline Rauch–Tung–Striebel smoothing of an EKF run, for logs processed after the drive.

A causal filter estimates x_k from the samples up to k; after the drive the whole log is
known, and the fixed-interval smoother estimates x_k from all of it (Rauch, Tung & Striebel,
AIAA J. 3 (1965); Särkkä, Bayesian Filtering and Smoothing (2013), Eq. 8.6 / 9.2 for the
extended form). With the filter's update x⁺_k, P⁺_k and its prediction x⁻_{k+1}, P⁻_{k+1}
through the transition Jacobian F_{k+1} = ∂f/∂x at x⁺_k, backwards from the last sample::

    G_k  = P⁺_k F_{k+1}ᵀ (P̃⁻_{k+1})⁻¹
    xˢ_k = x⁺_k + G_k (xˢ_{k+1} − x⁻_{k+1})
    Pˢ_k = P⁺_k + G_k (Pˢ_{k+1} − P̃⁻_{k+1}) G_kᵀ                                      (RTS)

starting from xˢ_n = x⁺_n, Pˢ_n = P⁺_n, with P̃⁻ = P⁻ (the plain RTS smoother) wherever the
filter's update used its optimal gain. A sample where the filter held its estimate (below its
minimum speed, or the first one) has F = I and x⁻ = x⁺ of the sample before, so the smoothed
estimate is carried through it unchanged.

Held (Schmidt) states — the consider-parameter backward pass. ``track-ekf`` holds its
stiffness (and μ) on straights with a Schmidt update (Schmidt 1966; Zanetti & D'Souza,
"Recursive implementations of the Schmidt-Kalman 'consider' filter", J. Astronaut. Sci. 60
(2013)): the gain rows of the held states c are zero, K = [K̄_s; 0] with K̄ = P⁻ Hᵀ S⁻¹ the
optimal gain, and the Joseph form gives the true error covariance of that suboptimal update.
Such a P⁺ is not a posterior: with A = P⁻ Hᵀ::

    P⁻ − P⁺ = [[A_s S⁻¹ A_sᵀ, A_s S⁻¹ A_cᵀ], [A_c S⁻¹ A_sᵀ, 0]]

is indefinite once the measurement correlates with c (A_c ≠ 0), so the plain (RTS), whose
Pˢ_k ≤ P⁺_k rests on Pˢ_{k+1} ≤ P⁺_{k+1} ≤ P⁻_{k+1}, can give a smoothed variance above the
filter's (on the ISO double lane change, 1 % above). The backward pass therefore treats c as
a considered parameter at such a sample: the information the forward update declined for
c, Δ = K̄_c S K̄_cᵀ = A_c S⁻¹ A_cᵀ (recorded by the filter,
:meth:`~observers.ekf.PredictionRecord.decline`), is added back to c's prior::

    P̃⁻_{k+1} = P⁻_{k+1} + Δ_{k+1}        (Δ on the held block, zero elsewhere)       (C1)

as if c could have changed by that much at a sample from which the filter chose not to learn
it. Then P̃⁻_{k+1} − P⁺_{k+1} = A S⁻¹ Aᵀ ≥ 0, the same relation as after an optimal update,
and P̃⁻_{k+1} ≥ F P⁺_k Fᵀ; by induction from Pˢ_n = P⁺_n, every Pˢ_k of (RTS) with (C1) is
positive semi-definite and Pˢ_k ≤ P⁺_k. Where nothing is held, Δ = 0 and (RTS) is the plain
smoother (on a linear model, batch least squares). A held state's smoothed estimate is
carried back through a straight, blended with its filtered value by the considered spread.

Any :class:`~observers.ekf.ExtendedKalmanFilter` can be smoothed: it records (F, x⁻, P⁻, Δ) per
sample while :func:`smooth` runs it (in its compiled loop when it declares one,
:mod:`observers.kernels.cycle`; else in the Python loop, the tested reference). Other observers
raise :class:`SmoothingError`; a filter whose causal run diverged
(:mod:`observers.truth_free.divergence`)
raises :class:`~observers.truth_free.divergence.DivergenceError` before the backward pass. The
smoothed
run keeps the filter's innovations (its NIS is the causal filter's). :func:`smooth` runs the
backward pass compiled (:func:`rts_backward_pass_compiled`); :func:`rts_backward_pass` is its
numpy reference.
"""

from __future__ import annotations

import time as wall_clock

import numpy as np
import pandas as pd

from observers.base import Observer, ObserverRun
from observers.ekf import ExtendedKalmanFilter
from observers.truth_free.divergence import require_no_divergence

#: relative slack of the check Pˢ_k ≤ P⁺_k on the diagonal (rounding)
VARIANCE_TOLERANCE = 1e-6


class SmoothingError(ValueError):
    """The observer cannot be smoothed, or its recorded predictions cannot be inverted."""


def smooth(
    observer: Observer, log: pd.DataFrame | np.ndarray, measured: np.ndarray | None = None
) -> ObserverRun:
    """Run ``observer`` over a whole log (:mod:`observers.logs.tables` format, or the checked signal
    array of :func:`observers.logs.tables.log_signals`) and return the RTS-smoothed run (module
    docstring). The observer is reset first, as by :meth:`Observer.run`; ``measured`` as
    there (samples without a measurement are predictions, which the backward pass smooths
    like any other).
    """
    check_smoothable(observer)
    observer.record_predictions = True
    observer.prediction_capacity = max(len(log), 1)
    try:
        # records every sample: in the compiled loop, or the Python one for a filter without it
        filtered = observer.run(log, measured=measured)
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
    require_no_divergence(filtered, observer.vehicle)  # a diverged filter is not smoothed
    start = wall_clock.perf_counter()
    n = record.count
    states, covariances = rts_backward_pass_compiled(
        filtered.states,
        filtered.covariances,
        record.jacobians[:n],
        record.states[:n],
        record.covariances[:n],
        observer.name,
        declined_information=record.declined[:n],
        time=filtered.time,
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
    *,
    declined_information: np.ndarray | None = None,
    time: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """(RTS) with (C1) of the module docstring. Arrays per sample k = 0..n−1: x⁺_k (n, m),
    P⁺_k (n, m, m), and F_k, x⁻_k, P⁻_k of the prediction *into* sample k (entry 0 is
    unused); declined_information: Δ_k (n, m, m) of samples whose update held states (None:
    no state was held). Returns the smoothed states (n, m) and covariances (n, m, m).

    With (C1), Pˢ_k ≤ P⁺_k holds exactly; a smoothed variance above the filter's beyond
    rounding, or a non-finite gain or state, is a numerical failure and raises
    :class:`SmoothingError` naming the sample (and its time, given ``time``) — never a
    silently wrong result. A P̃⁻ that is exactly singular (a state the filter holds with zero
    variance) is inverted in the least-squares sense (pseudo-inverse), which leaves such a
    state as filtered.
    """
    n = filtered_states.shape[0]
    states = filtered_states.copy()
    covariances = filtered_covariances.copy()
    for k in range(n - 2, -1, -1):
        _backward_step(
            k, filtered_states, filtered_covariances, transition_jacobians, predicted_states,
            predicted_covariances, declined_information, time, owner, states, covariances,
        )  # fmt: skip
    return states, covariances


def rts_backward_pass_compiled(
    filtered_states: np.ndarray,
    filtered_covariances: np.ndarray,
    transition_jacobians: np.ndarray,
    predicted_states: np.ndarray,
    predicted_covariances: np.ndarray,
    owner: str = "smoother",
    *,
    declined_information: np.ndarray | None = None,
    time: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """:func:`rts_backward_pass`, the same recursion and checks, in compiled loops
    (:mod:`observers.kernels.smoother`; P̃⁻ solved by Cholesky instead of LU, so the results
    agree with the numpy pass to rounding). A sample the compiled loop cannot do on its own
    (P̃⁻ not positive definite) is done by the numpy step, pseudo-inverse included; a failed
    check raises the numpy step's :class:`SmoothingError`."""
    from observers.kernels import smoother  # imports numba

    n = filtered_states.shape[0]
    states = np.ascontiguousarray(filtered_states, dtype=float).copy()
    covariances = np.ascontiguousarray(filtered_covariances, dtype=float).copy()
    arrays = [
        np.ascontiguousarray(a, dtype=float)
        for a in (filtered_states, filtered_covariances, transition_jacobians, predicted_states,
                  predicted_covariances)
    ]  # fmt: skip
    m = filtered_states.shape[1]
    declined = (
        np.empty((0, m, m))
        if declined_information is None
        else np.ascontiguousarray(declined_information, dtype=float)
    )
    k = n - 2
    while k >= 0:
        code, k = smoother.backward_pass(*arrays, declined, states, covariances, k,
                                         VARIANCE_TOLERANCE)  # fmt: skip
        if code == smoother.DONE:
            break
        _backward_step(
            k,
            filtered_states,
            filtered_covariances,
            transition_jacobians,
            predicted_states,
            predicted_covariances,
            declined_information,
            time,
            owner,
            states,
            covariances,
        )  # fmt: skip  (raises SmoothingError where the compiled check failed)
        k -= 1
    return states, covariances


def _backward_step(
    k: int,
    filtered_states: np.ndarray,
    filtered_covariances: np.ndarray,
    transition_jacobians: np.ndarray,
    predicted_states: np.ndarray,
    predicted_covariances: np.ndarray,
    declined_information: np.ndarray | None,
    time: np.ndarray | None,
    owner: str,
    states: np.ndarray,
    covariances: np.ndarray,
) -> None:
    """Sample k of (RTS) with (C1) in numpy, into ``states[k]``, ``covariances[k]`` (sample
    k + 1 already smoothed there); raises :class:`SmoothingError` on a numerical failure."""

    def where(k: int) -> str:
        return f"sample {k}" + (f" (t = {time[k]:.2f} s)" if time is not None else "")

    F, predicted, P_predicted = (
        transition_jacobians[k + 1], predicted_states[k + 1], predicted_covariances[k + 1]
    )  # fmt: skip
    if declined_information is not None:
        P_predicted = P_predicted + declined_information[k + 1]  # (C1)
    P = filtered_covariances[k]
    FP = F @ P
    try:
        gain = np.linalg.solve(P_predicted, FP).T  # G = P Fᵀ (P̃⁻)⁻¹, P̃⁻ symmetric
    except np.linalg.LinAlgError:
        gain = (np.linalg.pinv(P_predicted) @ FP).T
    if not np.all(np.isfinite(gain)):
        raise SmoothingError(
            f"{owner}: smoother gain is not finite at {where(k)} (predicted covariance "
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
            f"{owner}: the backward pass failed numerically at {where(k)} (state {i}: "
            f"smoothed variance {variance[i]:.3g} above the filter's "
            f"{filtered_variance[i]:.3g}, or a non-finite estimate), so no smoothed "
            "estimate is given"
        )
