"""The UKF cycle of :mod:`observers.ukf`, compiled once, and the compiled models of ``ukf`` and
``track-ukf`` (docs/models/ukf.md).

:meth:`Observer.run <observers.base.Observer.run>` sends a log here when a UKF class declares
a compiled model (``compiled_model = "observers.kernels.unscented:UKF"``) and changes none of
its model in Python (:meth:`observers.ukf.UnscentedKalmanFilter.compiled`);
``run(log, reference=True)`` runs the Python loop, the tested reference.

:func:`ukf_log` is the cycle written once for any model in the calling convention of
:mod:`observers.kernels.single_track`: the same rules as the EKF cycle
(:mod:`observers.kernels.cycle`: first sample update-only, held below ``min_speed``, a NaN
measurement predicted to only, the last measured a_y handed to the transition, the model's
``held`` states given no gain), the sigma points, weights and covariance update of
:mod:`observers.ukf`, and, where the Cholesky factorisation of P fails, the rest of the run
NaN, as the Python loop leaves it.

The models are not copied: the kernels call the EKFs' model functions
(:mod:`observers.kernels.single_track`, :mod:`observers.kernels.track`), in the compiled form
the EKF kernels use (:mod:`observers.kernels.compiled`), for f and Qd (the Jacobian they also
write is not used) and for h; the output rows are written as the EKF cycle writes them.
``track-ukf`` projects its mean as ``track-ekf`` does and predicts each sigma point by
:func:`observers.kernels.unscented_models.track_ukf_transition`. numba options as in
:mod:`observers.kernels.cycle`: ``cache=True``, IEEE arithmetic in program order, the cycle
inlined into each kernel with the state size a constant.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from numba import njit

from observers import model, zoh
from observers.base import ObserverRun
from observers.kernels import compiled as ekf_kernels  # registers the model functions
from observers.kernels import cycle, single_track, track, unscented_models
from observers.kernels.cycle import (
    EKFOutputs,
    SignalColumn,
    allocate_outputs,
    drop_stale_cache,
    end_of_log,
    make_run,
    store_step,
    timed_call,
)

if TYPE_CHECKING:
    from observers.ukf import UnscentedKalmanFilter


# --- the unscented transform ----------------------------------------------------------------
@njit(cache=True, inline="always")
def _cholesky(P: np.ndarray, L: np.ndarray) -> bool:
    """L ← the lower Cholesky factor of P; a state with exactly zero variance and a zero row
    gets a zero column (:func:`observers.ukf.covariance_square_root`). False if P is not
    positive definite otherwise (or not finite)."""
    m = P.shape[0]
    for j in range(m):
        for i in range(m):
            L[i, j] = 0.0
    for j in range(m):
        if P[j, j] == 0.0:
            for i in range(m):
                if P[j, i] != 0.0:
                    return False
            continue
        pivot = P[j, j]
        for k in range(j):
            pivot -= L[j, k] * L[j, k]
        if not pivot > 0.0:
            return False
        root = np.sqrt(pivot)
        L[j, j] = root
        for i in range(j + 1, m):
            total = P[i, j]
            for k in range(j):
                total -= L[i, k] * L[j, k]
            L[i, j] = total / root
    return True


@njit(cache=True, inline="always")
def _sigma_points(x: np.ndarray, L: np.ndarray, scale: float, points: np.ndarray) -> None:
    """points (2m+1, m) ← x, x + γ L_i, x − γ L_i (L_i the columns of L)."""
    m = x.size
    for j in range(m):
        points[0, j] = x[j]
    for i in range(m):
        for j in range(m):
            spread = scale * L[j, i]
            points[1 + i, j] = x[j] + spread
            points[1 + m + i, j] = x[j] - spread


@njit(cache=True, inline="always")
def _fill_nan_from(k: int, outputs: EKFOutputs) -> None:
    """Rows k.. NaN and not updated: the factorisation failed (observers.ukf)."""
    keep_covariances = outputs.covariances.shape[0] > 0
    for row in range(k, outputs.states.shape[0]):
        outputs.states[row, :] = np.nan
        if keep_covariances:
            outputs.covariances[row, :, :] = np.nan
        outputs.innovations[row, :] = np.nan
        outputs.innovation_covariances[row, :, :] = np.nan
        outputs.updated[row] = False


@njit(cache=True, inline="always")
def ukf_log(
    project: Callable,
    transition: Callable,
    measurement: Callable,
    held_states: Callable,
    state_size: int,
    signals: np.ndarray,
    initial_state: np.ndarray,
    initial_covariance: np.ndarray,
    measurement_covariance: np.ndarray,
    mean_weights: np.ndarray,
    covariance_weights: np.ndarray,
    scale: float,
    parameters: np.ndarray,
    min_speed: float,
    nominal_time_step: float,
    outputs: EKFOutputs,
) -> None:
    """The cycle of observers.ukf over one log (module docstring), inlined into each kernel.

    project, transition, measurement, held_states: the model functions (the calling
    convention of :mod:`observers.kernels.single_track` and
    :mod:`observers.kernels.unscented_models`; F and H written into scratch and not used, Qd
    taken from the mean's call). mean_weights, covariance_weights (2m+1,) and scale γ:
    :class:`observers.ukf.UnscentedWeights`.
    """
    m = state_size
    count = 2 * m + 1
    x, P, L = np.empty(m), np.empty((m, m)), np.empty((m, m))
    for i in range(m):
        x[i] = initial_state[i]
        for j in range(m):
            P[i, j] = initial_covariance[i, j]
    points, propagated = np.empty((count, m)), np.empty((count, m))
    x_next, F, Qd, noise = np.empty(m), np.zeros((m, m)), np.zeros((m, m)), np.empty((m, m))
    h, H = np.empty(2), np.zeros((2, m))
    predicted = np.empty((count, 2))
    z_mean, innovation, S = np.empty(2), np.zeros(2), np.zeros((2, 2))
    C, K, KS = np.empty((m, 2)), np.empty((m, 2)), np.empty((m, 2))
    held = np.zeros(m, dtype=np.bool_)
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
            store_step(k, x, P, innovation, S, False, outputs)
            continue
        if have_input:  # predict with the last input above the limit
            project(x, last_lateral_acceleration, parameters, x)  # the mean onto the floors
            if not _cholesky(P, L):
                _fill_nan_from(k, outputs)
                return
            _sigma_points(x, L, scale, points)
            for s in range(count):  # s = 0 is the mean: its Qd is the step's
                transition(
                    points[s], last_steer, last_speed, time_step, last_lateral_acceleration,
                    parameters, x_next, F, Qd,
                )  # fmt: skip
                for j in range(m):
                    propagated[s, j] = x_next[j]
                if s == 0:
                    for i in range(m):
                        for j in range(m):
                            noise[i, j] = Qd[i, j]
            for j in range(m):  # x⁻ = Y_0 + Σ W_i (Y_i − Y_0) (observers.ukf.weighted_mean)
                total = 0.0
                for s in range(1, count):
                    total += mean_weights[s] * (propagated[s, j] - propagated[0, j])
                x[j] = propagated[0, j] + total
            for i in range(m):
                for j in range(i, m):
                    total = 0.0
                    for s in range(count):
                        total += (
                            covariance_weights[s]
                            * (propagated[s, i] - x[i])
                            * (propagated[s, j] - x[j])
                        )
                    P[i, j] = total + 0.5 * (noise[i, j] + noise[j, i])
                    P[j, i] = P[i, j]
        have_input, last_steer, last_speed = True, steer_angle, speed
        lateral_acceleration = signals[k, SignalColumn.LATERAL_ACCELERATION]
        if np.isnan(signals[k, SignalColumn.YAW_RATE]) or np.isnan(lateral_acceleration):
            store_step(k, x, P, innovation, S, False, outputs)  # no measurement: predicted only
            continue
        last_lateral_acceleration = lateral_acceleration
        # the update: sigma points of (x⁻, P⁻) through h
        if not _cholesky(P, L):
            _fill_nan_from(k, outputs)
            return
        _sigma_points(x, L, scale, points)
        for s in range(count):
            measurement(points[s], steer_angle, speed, parameters, h, H)
            predicted[s, 0], predicted[s, 1] = h[0], h[1]
        for j in range(2):
            total = 0.0
            for s in range(1, count):
                total += mean_weights[s] * (predicted[s, j] - predicted[0, j])
            z_mean[j] = predicted[0, j] + total
        for i in range(2):
            for j in range(2):
                total = 0.0
                for s in range(count):
                    total += (
                        covariance_weights[s]
                        * (predicted[s, i] - z_mean[i])
                        * (predicted[s, j] - z_mean[j])
                    )
                S[i, j] = total + measurement_covariance[i, j]
        for i in range(m):
            for j in range(2):
                total = 0.0
                for s in range(count):
                    deviation = points[s, i] - x[i]
                    total += covariance_weights[s] * deviation * (predicted[s, j] - z_mean[j])
                C[i, j] = total
        innovation[0] = signals[k, SignalColumn.YAW_RATE] - z_mean[0]
        innovation[1] = lateral_acceleration - z_mean[1]
        held_states(x, lateral_acceleration, parameters, held)
        determinant = S[0, 0] * S[1, 1] - S[0, 1] * S[1, 0]
        inverse_00, inverse_01 = S[1, 1] / determinant, -S[0, 1] / determinant
        inverse_10, inverse_11 = -S[1, 0] / determinant, S[0, 0] / determinant
        for i in range(m):
            if held[i]:  # a Schmidt update: no gain
                K[i, 0] = 0.0
                K[i, 1] = 0.0
            else:
                K[i, 0] = C[i, 0] * inverse_00 + C[i, 1] * inverse_10
                K[i, 1] = C[i, 0] * inverse_01 + C[i, 1] * inverse_11
            KS[i, 0] = K[i, 0] * S[0, 0] + K[i, 1] * S[1, 0]
            KS[i, 1] = K[i, 0] * S[0, 1] + K[i, 1] * S[1, 1]
            x[i] += K[i, 0] * innovation[0] + K[i, 1] * innovation[1]
        for i in range(m):  # P ← P − K Cᵀ − C Kᵀ + K S Kᵀ, symmetric by construction
            for j in range(i, m):
                value = (
                    P[i, j]
                    - (K[i, 0] * C[j, 0] + K[i, 1] * C[j, 1])
                    - (C[i, 0] * K[j, 0] + C[i, 1] * K[j, 1])
                    + (KS[i, 0] * K[j, 0] + KS[i, 1] * K[j, 1])
                )
                P[i, j] = value
                P[j, i] = value
        store_step(k, x, P, innovation, S, True, outputs)


# --- the models: the EKFs' model functions as observers.kernels.compiled compiles them, and
# what the UKFs add (observers.kernels.unscented_models) --------------------------------------
_unprojected = ekf_kernels.compiled_model_function(unscented_models.unprojected)
_track_ekf_project = ekf_kernels.compiled_model_function(track.track_ekf_project)
_track_ukf_transition = ekf_kernels.compiled_model_function(unscented_models.track_ukf_transition)


@njit(cache=True)
def adaptive_ukf_log(
    signals: np.ndarray,
    initial_state: np.ndarray,
    initial_covariance: np.ndarray,
    measurement_covariance: np.ndarray,
    mean_weights: np.ndarray,
    covariance_weights: np.ndarray,
    scale: float,
    parameters: np.ndarray,
    min_speed: float,
    nominal_time_step: float,
    outputs: EKFOutputs,
) -> None:
    """``ukf`` over one log: signals (n, 5) in, the output arrays (n, …) filled."""
    ukf_log(
        _unprojected,
        ekf_kernels.adaptive_ekf_transition,
        ekf_kernels.rate_state_measurement,
        ekf_kernels.nothing_held,
        6,
        signals,
        initial_state,
        initial_covariance,
        measurement_covariance,
        mean_weights,
        covariance_weights,
        scale,
        parameters,
        min_speed,
        nominal_time_step,
        outputs,
    )


@njit(cache=True)
def track_ukf_log(
    signals: np.ndarray,
    initial_state: np.ndarray,
    initial_covariance: np.ndarray,
    measurement_covariance: np.ndarray,
    mean_weights: np.ndarray,
    covariance_weights: np.ndarray,
    scale: float,
    parameters: np.ndarray,
    min_speed: float,
    nominal_time_step: float,
    outputs: EKFOutputs,
) -> None:
    """``track-ukf`` over one log (as :func:`adaptive_ukf_log`)."""
    ukf_log(
        _track_ekf_project,
        _track_ukf_transition,
        ekf_kernels.track_ekf_measurement,
        ekf_kernels.track_ekf_held,
        7,
        signals,
        initial_state,
        initial_covariance,
        measurement_covariance,
        mean_weights,
        covariance_weights,
        scale,
        parameters,
        min_speed,
        nominal_time_step,
        outputs,
    )


# --- running a declared compiled model ------------------------------------------------------------
@dataclass(frozen=True)
class CompiledUnscentedModel:
    """A UKF's compiled loop over one log, ``log_kernel(signals, initial_state,
    initial_covariance, measurement_covariance, mean_weights, covariance_weights, scale,
    parameters, min_speed, nominal_time_step, outputs)``; a UKF class names one in its
    ``compiled_model``."""

    log_kernel: Callable[..., None]

    def run(self, observer: UnscentedKalmanFilter, signals: np.ndarray) -> ObserverRun:
        """Run a just-reset observer over a checked log (the (n, 5) columns of
        :func:`observers.logs.tables.log_signals`) and hand the end state back to it
        (:meth:`~observers.ukf.UnscentedKalmanFilter.resume_from`). ``seconds_per_step``: the
        wall-clock time of the kernel call over n."""
        outputs = allocate_outputs(len(signals), len(observer.state_names))
        w = observer.weights
        elapsed = timed_call(
            self.log_kernel,
            signals,
            observer.x,
            observer.P,
            np.array(observer.measurement_covariance(), dtype=float),
            w.mean,
            w.covariance,
            float(w.scale),
            observer.kernel_parameters(),
            float(observer.min_speed),
            float(observer.nominal_time_step),
            outputs,
        )
        observer.resume_from(end_of_log(observer, signals, outputs))
        return make_run(
            observer, signals[:, SignalColumn.TIME].copy(), outputs, elapsed / len(signals)
        )


# --- the entries the filters name in compiled_model -------------------------------------------
UKF = CompiledUnscentedModel(adaptive_ukf_log)
TRACK_UKF = CompiledUnscentedModel(track_ukf_log)

#: the files whose functions numba compiles into these kernels
KERNEL_SOURCES = tuple(
    Path(module.__file__)
    for module in (model, zoh, cycle, single_track, track, unscented_models, ekf_kernels)
) + (Path(__file__),)

drop_stale_cache(Path(adaptive_ukf_log.stats.cache_path), KERNEL_SOURCES, "unscented")
