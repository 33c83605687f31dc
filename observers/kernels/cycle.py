"""The EKF cycle of :mod:`observers.ekf`, compiled once for every filter that declares a
compiled model (:attr:`observers.ekf.ExtendedKalmanFilter.compiled_model`).

:meth:`Observer.run <observers.base.Observer.run>` sends a log here when the filter's class
declares a compiled model and changes none of the model in Python
(:meth:`~observers.ekf.ExtendedKalmanFilter.compiled`); ``run(log, reference=True)`` runs the
Python loop, which stays the tested reference. :func:`observers.estimators.many_logs.run_many` runs
the same
kernels over many logs at once, and :func:`observers.estimators.rts.smooth` uses the recorded
predictions of a compiled run.

The cycle, written once in :func:`ekf_log` and driven by a filter's model functions
(:mod:`observers.kernels`; their calling convention: :mod:`observers.kernels.single_track`):

* the first sample is an update of the prior only (no prediction);
* the time step is the difference of successive time stamps (``nominal_time_step`` for the
  first sample), counted over every sample, held ones included;
* the prediction to sample k uses the input (δ, u) of the last sample at or above
  ``min_speed`` (updated, or predicted to without a measurement), and the lateral
  acceleration of the last updated sample (0 before the first; track-ekf's gating reads it);
* a sample without measurements (NaN yaw rate or lateral acceleration: a short gap,
  :meth:`observers.base.Observer.run` with ``measured``) is predicted to, not updated;
* below ``min_speed`` the estimate and covariance are held, ``updated`` is False and the
  innovation and its covariance are NaN;
* the update is the Joseph form, then symmetrised (:func:`_update`); the states the model's
  ``held`` function names get no gain (a Schmidt update, as
  :meth:`observers.ekf.ExtendedKalmanFilter._update` with ``held``).

numba options: ``cache=True`` (the first run compiles and stores the machine code under
``__pycache__``; :func:`drop_stale_cache`), fastmath off: IEEE arithmetic in program order,
so the same inputs give bitwise the same outputs, alone or in a batch. The cycle helpers are
inlined (``inline="always"``) into each filter's kernel, where the state size is a constant,
so that LLVM can unroll the m × m loops: an adaptive-ekf step measured 0.34 µs so, against
0.55 µs with the helpers called and the size read from the arrays. (Skipping the zeros of F
and H, in branches or by index lists, measured slower than these dense loops.)
"""

from __future__ import annotations

import hashlib
import time as wall_clock
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from enum import IntEnum
from pathlib import Path
from typing import NamedTuple

import numba
import numpy as np
from numba import njit

from observers.base import ObserverRun
from observers.ekf import CycleEnd, ExtendedKalmanFilter, PredictionRecord


class SignalColumn(IntEnum):
    """The columns of a log's signal array (:func:`observers.logs.tables.log_signals`, in the
    order of :data:`truthsim.core.signal_names.LOG_COLUMNS`)."""

    TIME = 0  # t [s]
    STEER_ANGLE = 1  # δ [rad]
    SPEED = 2  # u [m/s]
    YAW_RATE = 3  # r [rad/s]
    LATERAL_ACCELERATION = 4  # a_y [m/s²]


class EKFOutputs(NamedTuple):
    """The output arrays a kernel fills, one row per sample: states (n, m), covariances
    (n, m, m) (or (0, m, m): not kept), innovations (n, 2), innovation_covariances (n, 2, 2),
    updated (n,) bool; and, for the RTS smoother (:mod:`observers.estimators.rts`), the prediction
    into
    each sample: jacobians F_k (n, m, m), predicted_states x⁻_k (n, m), predicted_covariances
    P⁻_k (n, m, m) and the information a Schmidt update declined, declined (n, m, m) (each
    with 0 rows: not recorded)."""

    states: np.ndarray
    covariances: np.ndarray
    innovations: np.ndarray
    innovation_covariances: np.ndarray
    updated: np.ndarray
    jacobians: np.ndarray
    predicted_states: np.ndarray
    predicted_covariances: np.ndarray
    declined: np.ndarray


# --- the EKF cycle ----------------------------------------------------------------------------
@njit(cache=True, inline="always")
def _predict_covariance(P: np.ndarray, F: np.ndarray, Qd: np.ndarray, FP: np.ndarray) -> None:
    """P ← F P Fᵀ + Qd in place (``FP`` is scratch of P's shape)."""
    m = P.shape[0]
    for i in range(m):
        for j in range(m):
            total = 0.0
            for k in range(m):
                total += F[i, k] * P[k, j]
            FP[i, j] = total
    for i in range(m):
        for j in range(m):
            total = 0.0
            for k in range(m):
                total += FP[i, k] * F[j, k]
            P[i, j] = total + Qd[i, j]


@njit(cache=True, inline="always")
def _update(
    x: np.ndarray,
    P: np.ndarray,
    innovation: np.ndarray,
    H: np.ndarray,
    R: np.ndarray,
    S: np.ndarray,
    PHt: np.ndarray,
    K: np.ndarray,
    KS: np.ndarray,
    held: np.ndarray,
    any_held: bool,
    declined: np.ndarray,
) -> None:
    """Measurement update of (x, P) in place for p = 2 measurements; writes S.

    S = H P Hᵀ + R, K = P Hᵀ S⁻¹ (S⁻¹ in closed form, as observers.ekf), x ← x + K ν, the
    Joseph form P ← (I − K H) P (I − K H)ᵀ + K R Kᵀ, then P ← (P + Pᵀ)/2. The Joseph form is
    evaluated expanded, which is the same matrix for any gain K (it uses no optimality of K,
    so it keeps the Joseph form's robustness; only P = Pᵀ, i.e. H P = (P Hᵀ)ᵀ)::

        (I − K H) P (I − K H)ᵀ + K R Kᵀ = P − K (P Hᵀ)ᵀ − (P Hᵀ) Kᵀ + K S Kᵀ

    That is 3 m² p products instead of 2 m³. Scratch: PHt, K, KS (m × 2).

    held (m,) bools, any_held: the rows of K zeroed (a Schmidt update); then ``declined``
    (m, m, or of size 0: not recorded) gets K̄_c S K̄_cᵀ on the held block, K̄ the optimal
    gain (:meth:`observers.ekf.PredictionRecord.decline`).
    """
    m = P.shape[0]
    for i in range(m):
        for j in range(2):
            total = 0.0
            for k in range(m):
                total += P[i, k] * H[j, k]
            PHt[i, j] = total
    for i in range(2):
        for j in range(2):
            total = 0.0
            for k in range(m):
                total += H[i, k] * PHt[k, j]
            S[i, j] = total + R[i, j]
    determinant = S[0, 0] * S[1, 1] - S[0, 1] * S[1, 0]
    inverse_00 = S[1, 1] / determinant
    inverse_01 = -S[0, 1] / determinant
    inverse_10 = -S[1, 0] / determinant
    inverse_11 = S[0, 0] / determinant
    for i in range(m):
        K[i, 0] = PHt[i, 0] * inverse_00 + PHt[i, 1] * inverse_10
        K[i, 1] = PHt[i, 0] * inverse_01 + PHt[i, 1] * inverse_11
        KS[i, 0] = K[i, 0] * S[0, 0] + K[i, 1] * S[1, 0]
        KS[i, 1] = K[i, 0] * S[0, 1] + K[i, 1] * S[1, 1]
    if any_held:
        if declined.size > 0:
            for i in range(m):
                for j in range(m):
                    if held[i] and held[j]:
                        declined[i, j] = KS[i, 0] * K[j, 0] + KS[i, 1] * K[j, 1]
        for i in range(m):
            if held[i]:
                K[i, 0] = K[i, 1] = KS[i, 0] = KS[i, 1] = 0.0
    for i in range(m):
        x[i] += K[i, 0] * innovation[0] + K[i, 1] * innovation[1]
    for i in range(m):
        for j in range(m):
            gain_term = K[i, 0] * PHt[j, 0] + K[i, 1] * PHt[j, 1]  # (K (P Hᵀ)ᵀ)_ij
            gain_term_transposed = PHt[i, 0] * K[j, 0] + PHt[i, 1] * K[j, 1]  # (P Hᵀ Kᵀ)_ij
            noise_term = KS[i, 0] * K[j, 0] + KS[i, 1] * K[j, 1]  # (K S Kᵀ)_ij
            P[i, j] = P[i, j] - gain_term - gain_term_transposed + noise_term
    for i in range(m):
        for j in range(i + 1, m):
            mean = 0.5 * (P[i, j] + P[j, i])
            P[i, j] = mean
            P[j, i] = mean


@njit(cache=True, inline="always")
def store_step(
    k: int,
    x: np.ndarray,
    P: np.ndarray,
    innovation: np.ndarray,
    S: np.ndarray,
    was_updated: bool,
    outputs: EKFOutputs,
) -> None:
    """Write the estimate after sample k into the output rows (NaN innovation if held); the
    covariance only if the outputs keep covariances (:func:`allocate_outputs`). Public: every
    compiled cycle writes its outputs through it (the EKF cycle here, the UKF cycle of
    :mod:`observers.kernels.unscented`)."""
    m = x.size
    keep_covariances = outputs.covariances.shape[0] > 0
    for i in range(m):
        outputs.states[k, i] = x[i]
        if keep_covariances:
            for j in range(m):
                outputs.covariances[k, i, j] = P[i, j]
    for i in range(2):
        outputs.innovations[k, i] = innovation[i] if was_updated else np.nan
        for j in range(2):
            outputs.innovation_covariances[k, i, j] = S[i, j] if was_updated else np.nan
    outputs.updated[k] = was_updated


@njit(cache=True, inline="always")
def _record(
    k: int, F: np.ndarray, predicted: bool, x: np.ndarray, P: np.ndarray, outputs: EKFOutputs
) -> None:
    """Keep the prediction into sample k for the smoother: F (I when nothing was predicted),
    x⁻, P⁻ (as :meth:`observers.ekf.ExtendedKalmanFilter._record_prediction`)."""
    m = x.size
    for i in range(m):
        outputs.predicted_states[k, i] = x[i]
        for j in range(m):
            outputs.predicted_covariances[k, i, j] = P[i, j]
            if predicted:
                outputs.jacobians[k, i, j] = F[i, j]
            else:
                outputs.jacobians[k, i, j] = 1.0 if i == j else 0.0
            outputs.declined[k, i, j] = 0.0


@njit(cache=True, inline="always")
def ekf_log(
    transition: Callable,
    measurement: Callable,
    held_states: Callable,
    state_size: int,
    signals: np.ndarray,
    initial_state: np.ndarray,
    initial_covariance: np.ndarray,
    measurement_covariance: np.ndarray,
    parameters: np.ndarray,
    min_speed: float,
    nominal_time_step: float,
    outputs: EKFOutputs,
) -> None:
    """The cycle of observers.ekf over one log (module docstring), inlined into each kernel.

    transition, measurement: the model functions (:mod:`observers.kernels.single_track`);
    held_states(x, lateral_acceleration, parameters, held) -> bool: which states the update
    holds (:func:`observers.kernels.single_track.nothing_held` for most filters). F, Qd and H
    start as zeros and keep the zeros a model does not write.
    """
    m = state_size
    x, P = np.empty(m), np.empty((m, m))
    for i in range(m):
        x[i] = initial_state[i]
        for j in range(m):
            P[i, j] = initial_covariance[i, j]
    x_next, F, Qd, FP = np.empty(m), np.zeros((m, m)), np.zeros((m, m)), np.empty((m, m))
    h, H, innovation, S = np.empty(2), np.zeros((2, m)), np.empty(2), np.empty((2, 2))
    PHt, K, KS = np.empty((m, 2)), np.empty((m, 2)), np.empty((m, 2))
    held = np.zeros(m, dtype=np.bool_)
    no_record = np.empty((0, 0))
    recording = outputs.jacobians.shape[0] > 0
    have_input, last_steer, last_speed = False, 0.0, 0.0
    last_lateral_acceleration = 0.0
    for k in range(signals.shape[0]):
        time_step = (
            nominal_time_step
            if k == 0
            else signals[k, SignalColumn.TIME] - signals[k - 1, SignalColumn.TIME]
        )
        steer_angle, speed = signals[k, SignalColumn.STEER_ANGLE], signals[k, SignalColumn.SPEED]
        if speed < min_speed:  # hold (observers.ekf, minimum speed)
            if recording:
                _record(k, F, False, x, P, outputs)
            store_step(k, x, P, innovation, S, False, outputs)
            continue
        if have_input:  # predict with the last input above the limit
            transition(
                x, last_steer, last_speed, time_step, last_lateral_acceleration, parameters,
                x_next, F, Qd,
            )  # fmt: skip
            for i in range(m):
                x[i] = x_next[i]
            _predict_covariance(P, F, Qd, FP)
        if recording:
            _record(k, F, have_input, x, P, outputs)
        have_input, last_steer, last_speed = True, steer_angle, speed
        lateral_acceleration = signals[k, SignalColumn.LATERAL_ACCELERATION]
        if np.isnan(signals[k, SignalColumn.YAW_RATE]) or np.isnan(lateral_acceleration):
            store_step(k, x, P, innovation, S, False, outputs)  # no measurement: predicted only
            continue
        last_lateral_acceleration = lateral_acceleration
        any_held = held_states(x, lateral_acceleration, parameters, held)
        measurement(x, steer_angle, speed, parameters, h, H)
        innovation[0] = signals[k, SignalColumn.YAW_RATE] - h[0]
        innovation[1] = lateral_acceleration - h[1]
        declined = outputs.declined[k] if recording else no_record
        _update(
            x, P, innovation, H, measurement_covariance, S, PHt, K, KS, held, any_held, declined
        )
        store_step(k, x, P, innovation, S, True, outputs)


@njit(cache=True, inline="always")
def rows_of(outputs: EKFOutputs, first: int, end: int) -> EKFOutputs:
    """The output rows first:end (views); a record with no rows stays empty."""
    recording = outputs.jacobians.shape[0] > 0
    return EKFOutputs(
        outputs.states[first:end],
        outputs.covariances[first:end],
        outputs.innovations[first:end],
        outputs.innovation_covariances[first:end],
        outputs.updated[first:end],
        outputs.jacobians[first:end] if recording else outputs.jacobians,
        outputs.predicted_states[first:end] if recording else outputs.predicted_states,
        outputs.predicted_covariances[first:end] if recording else outputs.predicted_covariances,
        outputs.declined[first:end] if recording else outputs.declined,
    )


# --- running a declared compiled model ------------------------------------------------------------
def allocate_outputs(
    samples: int, states: int, keep_covariances: bool = True, record_predictions: bool = False
) -> EKFOutputs:
    """Uninitialised output arrays for ``samples`` rows of an m = ``states`` filter; without
    ``keep_covariances`` the covariance array has no rows and the kernels skip it; with
    ``record_predictions`` the smoother's record has a row per sample (else none)."""
    recorded = samples if record_predictions else 0
    return EKFOutputs(
        np.empty((samples, states)),
        np.empty((samples if keep_covariances else 0, states, states)),
        np.empty((samples, 2)),
        np.empty((samples, 2, 2)),
        np.empty(samples, dtype=bool),
        np.empty((recorded, states, states)),
        np.empty((recorded, states)),
        np.empty((recorded, states, states)),
        np.empty((recorded, states, states)),
    )


def timed_call(kernel: Callable[..., None], *arguments: object) -> float:
    """Call ``kernel(*arguments)``; returns the wall-clock time of the call alone [s].

    The first call of a kernel in a process compiles it or loads it from numba's cache (0.1 s
    to a few seconds); that happens before the clock starts (``Dispatcher.compile`` for the
    arguments' types), so ``seconds_per_step`` is the cost of the loop, as for the Python loop.
    (Later calls skip that step, as it costs about 0.1 ms; the callers here always pass the
    same array types, C-contiguous float64.)
    """
    if not kernel.overloads:
        kernel.compile(tuple(numba.typeof(argument) for argument in arguments))
    start = wall_clock.perf_counter()
    kernel(*arguments)
    return wall_clock.perf_counter() - start


def make_run(
    observer: ExtendedKalmanFilter,
    time: np.ndarray,
    outputs: EKFOutputs,
    seconds_per_step: float,
) -> ObserverRun:
    """The :class:`ObserverRun` of filled outputs (the arrays are used, not copied)."""
    return ObserverRun(
        observer=observer.name,
        state_names=tuple(observer.state_names),
        time=time,
        states=outputs.states,
        covariances=outputs.covariances,
        innovations=outputs.innovations,
        innovation_covariances=outputs.innovation_covariances,
        updated=outputs.updated,
        seconds_per_step=seconds_per_step,
    )


def end_of_log(
    observer: ExtendedKalmanFilter, signals: np.ndarray, outputs: EKFOutputs
) -> CycleEnd:
    """Where the log left the cycle: the last estimate, time, input above the minimum speed,
    and the lateral acceleration of the last updated sample (0.0 if none)."""
    above_limit = np.flatnonzero(~(signals[:, SignalColumn.SPEED] < observer.min_speed))
    last_input = (
        None
        if above_limit.size == 0
        else (
            float(signals[above_limit[-1], SignalColumn.STEER_ANGLE]),
            float(signals[above_limit[-1], SignalColumn.SPEED]),
        )
    )
    updated = np.flatnonzero(outputs.updated)
    return CycleEnd(
        state=outputs.states[-1].copy(),
        covariance=outputs.covariances[-1].copy(),
        time=float(signals[-1, SignalColumn.TIME]),
        last_input=last_input,
        last_lateral_acceleration=(
            float(signals[updated[-1], SignalColumn.LATERAL_ACCELERATION]) if updated.size else 0.0
        ),
    )


@dataclass(frozen=True)
class CompiledModel:
    """A filter's compiled loops, one log (``log_kernel``) and many logs in parallel
    (``logs_kernel``), as :mod:`observers.kernels.compiled` builds them; a filter class names
    one in its ``compiled_model``.

    log_kernel(signals, initial_state, initial_covariance, measurement_covariance, parameters,
    min_speed, nominal_time_step, outputs); logs_kernel(signals, starts, …, outputs) with one
    row of each per log (log i is rows starts[i]:starts[i + 1] of signals and outputs).
    """

    log_kernel: Callable[..., None]
    logs_kernel: Callable[..., None]

    def run(
        self, observer: ExtendedKalmanFilter, signals: np.ndarray, record_predictions: bool = False
    ) -> ObserverRun:
        """Run a just-reset observer over a checked log (the (n, 5) columns of
        :func:`observers.logs.tables.log_signals`); hand the end state back to it
        (:meth:`~observers.ekf.ExtendedKalmanFilter.resume_from`), so that ``step`` continues
        from there. ``seconds_per_step``: the wall-clock time of the kernel call over n.
        record_predictions: also fill the smoother's record, left as the observer's
        ``prediction_record`` (:class:`~observers.ekf.PredictionRecord`)."""
        outputs = allocate_outputs(
            len(signals), len(observer.state_names), record_predictions=record_predictions
        )
        elapsed = timed_call(
            self.log_kernel,
            signals,
            observer.x,
            observer.P,
            np.array(observer.measurement_covariance(), dtype=float),
            observer.kernel_parameters(),
            float(observer.min_speed),
            float(observer.nominal_time_step),
            outputs,
        )
        observer.resume_from(end_of_log(observer, signals, outputs))
        if record_predictions:
            observer.prediction_record = PredictionRecord.of_arrays(
                outputs.jacobians, outputs.predicted_states, outputs.predicted_covariances,
                outputs.declined,
            )  # fmt: skip
        return make_run(
            observer, signals[:, SignalColumn.TIME].copy(), outputs, elapsed / len(signals)
        )

    def run_many(
        self,
        observers: Sequence[ExtendedKalmanFilter],
        signals: Sequence[np.ndarray],
        keep_covariances: bool = True,
    ) -> list[ObserverRun]:
        """Each just-reset observer over its checked log, all in one parallel loop
        (:func:`observers.estimators.many_logs.run_many`); ``seconds_per_step`` is the whole loop's
        time over
        all samples. Without ``keep_covariances`` each run's covariances are a read-only NaN
        array of the usual shape that takes no memory."""
        lengths = np.array([len(s) for s in signals])
        starts = np.concatenate([[0], np.cumsum(lengths)])
        size = len(observers[0].state_names)
        outputs = allocate_outputs(int(starts[-1]), size, keep_covariances)
        stacked = np.concatenate(signals)
        elapsed = timed_call(
            self.logs_kernel,
            stacked,
            starts,
            np.stack([observer.x for observer in observers]),
            np.stack([observer.P for observer in observers]),
            np.stack([np.asarray(o.measurement_covariance(), dtype=float) for o in observers]),
            np.stack([observer.kernel_parameters() for observer in observers]),
            float(observers[0].min_speed),
            float(observers[0].nominal_time_step),
            outputs,
        )
        seconds_per_step = elapsed / starts[-1]
        not_kept = np.full((size, size), np.nan)
        runs = []
        for i, observer in enumerate(observers):
            rows = slice(starts[i], starts[i + 1])
            log_outputs = EKFOutputs(*(array[rows] for array in outputs))
            if not keep_covariances:
                covariances = np.broadcast_to(not_kept, (lengths[i], size, size))
                log_outputs = log_outputs._replace(covariances=covariances)
            runs.append(make_run(observer, stacked[rows, 0].copy(), log_outputs, seconds_per_step))
        return runs


# --- the compile cache --------------------------------------------------------------------------
def drop_stale_cache(cache_dir: Path, sources: tuple[Path, ...], prefix: str) -> None:
    """Delete the cached kernels of module ``prefix`` in ``cache_dir`` when a file they are
    compiled from has changed.

    numba re-uses a cached kernel as long as the file that defines it is unchanged; it does not
    notice an edit of a function the kernel calls from another file (the cycle, the model
    functions, φ1, the Dugoff force). So a digest of the ``sources`` is kept beside the cache;
    when it differs, the cached kernels (``PREFIX.*.nbi`` / ``.nbc``) are deleted and compile
    again on their first call.
    """
    digest = hashlib.sha256(b"".join(path.read_bytes() for path in sources)).hexdigest()
    stamp = cache_dir / f"{prefix}.sources.sha256"
    try:
        if stamp.is_file() and stamp.read_text() == digest:
            return
        for path in cache_dir.glob(f"{prefix}.*.nb[ci]"):
            path.unlink(missing_ok=True)
        cache_dir.mkdir(parents=True, exist_ok=True)
        stamp.write_text(digest)
    except OSError:  # a read-only cache directory: numba compiles in memory then
        pass
