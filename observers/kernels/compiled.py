"""The compiled models of the built-in EKFs: each filter's model functions compiled into the
one EKF cycle (:func:`observers.kernels.cycle.ekf_log`), for one log and for many.

A filter names its entry here in ``compiled_model`` (``"observers.kernels.compiled:NAME"``);
nothing here names a filter class. Each entry is a :class:`~observers.kernels.cycle.CompiledModel`
of two kernels written out below: numba caches a kernel only when it is a module-level
function (one generic loop given the model as an argument was tried: numba then does not
cache it, and every process spends about 1 s per filter compiling it again — 4.6 s against
0.2 s for the four filters' first batches in a process with a warm cache). The model itself
is not here: these kernels call the functions of :mod:`observers.kernels.single_track`,
:mod:`observers.kernels.dugoff` and :mod:`observers.kernels.track`, which the Python filters
call too.

Many logs at once (:func:`observers.estimators.many_logs.run_many`): one ``prange`` loop per
filter, over
logs: log i is rows starts[i]:starts[i + 1] of the stacked signals and outputs, with its own
prior, R and parameter row. Each log runs the same compiled single-log kernel as alone, so the
results are bitwise those of the single-log kernel.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from numba import njit, prange
from numba.extending import register_jitable

import tyres.dugoff
from observers import model, zoh
from observers.kernels import cycle, dugoff, single_track, track
from observers.kernels.cycle import CompiledModel, EKFOutputs, ekf_log, rows_of

# The model functions, usable from compiled code: they stay plain Python functions for the
# Python path; numba compiles them into each kernel that calls them.
for _function in (
    model.single_track_derivatives,
    model.appendix_jacobian_entries,
    model.steer_noise_gain,
    zoh.phi1_2x2,
    zoh.system_matrix,
    zoh.zoh_step,
    tyres.dugoff.dugoff_lateral_force_scalar,
    single_track.vehicle_of,
    track.tanh_axle_force,
    track.algebraic_axle_force,
    track.linear_axle_force,
    track.axle_force,
    track.axle_forces,
    track.track_ekf_project,
    track.track_ekf_euler_step,
    track.stiffness_excited,
    track.friction_excited,
    track.track_ekf_gate_process_noise,
):
    register_jitable(_function)


def _hook(function):  # noqa: ANN001, ANN202 - a model function in, its compiled form out
    """A model function as a compiled value the cycle can be given (inlined into the kernel)."""
    return njit(cache=True, inline="always")(function)


_adaptive_ekf_transition = _hook(single_track.adaptive_ekf_transition)
_fixed_ekf_transition = _hook(single_track.fixed_ekf_transition)
_zoh_transition = _hook(single_track.zoh_transition)
_dugoff_ekf_transition = _hook(dugoff.dugoff_ekf_transition)
_track_ekf_transition = _hook(track.track_ekf_transition)
_rate_state_measurement = _hook(single_track.rate_state_measurement)
_zoh_measurement = _hook(single_track.zoh_measurement)
_track_ekf_measurement = _hook(track.track_ekf_measurement)
_nothing_held = _hook(single_track.nothing_held)
_track_ekf_held = _hook(track.track_ekf_held)


# --- one log ---------------------------------------------------------------------------------
@njit(cache=True)
def adaptive_ekf_log(
    signals: np.ndarray,
    initial_state: np.ndarray,
    initial_covariance: np.ndarray,
    measurement_covariance: np.ndarray,
    parameters: np.ndarray,
    min_speed: float,
    nominal_time_step: float,
    outputs: EKFOutputs,
) -> None:
    """``adaptive-ekf`` over one log: signals (n, 5) in, the output arrays (n, …) filled."""
    ekf_log(
        _adaptive_ekf_transition,
        _rate_state_measurement,
        _nothing_held,
        6,
        signals,
        initial_state,
        initial_covariance,
        measurement_covariance,
        parameters,
        min_speed,
        nominal_time_step,
        outputs,
    )


@njit(cache=True)
def fixed_ekf_log(
    signals: np.ndarray,
    initial_state: np.ndarray,
    initial_covariance: np.ndarray,
    measurement_covariance: np.ndarray,
    parameters: np.ndarray,
    min_speed: float,
    nominal_time_step: float,
    outputs: EKFOutputs,
) -> None:
    """``fixed-ekf`` over one log (as :func:`adaptive_ekf_log`)."""
    ekf_log(
        _fixed_ekf_transition,
        _rate_state_measurement,
        _nothing_held,
        4,
        signals,
        initial_state,
        initial_covariance,
        measurement_covariance,
        parameters,
        min_speed,
        nominal_time_step,
        outputs,
    )


@njit(cache=True)
def adaptive_ekf_zoh_log(
    signals: np.ndarray,
    initial_state: np.ndarray,
    initial_covariance: np.ndarray,
    measurement_covariance: np.ndarray,
    parameters: np.ndarray,
    min_speed: float,
    nominal_time_step: float,
    outputs: EKFOutputs,
) -> None:
    """``adaptive-ekf-zoh`` over one log (as :func:`adaptive_ekf_log`)."""
    ekf_log(
        _zoh_transition,
        _zoh_measurement,
        _nothing_held,
        4,
        signals,
        initial_state,
        initial_covariance,
        measurement_covariance,
        parameters,
        min_speed,
        nominal_time_step,
        outputs,
    )


@njit(cache=True)
def dugoff_ekf_log(
    signals: np.ndarray,
    initial_state: np.ndarray,
    initial_covariance: np.ndarray,
    measurement_covariance: np.ndarray,
    parameters: np.ndarray,
    min_speed: float,
    nominal_time_step: float,
    outputs: EKFOutputs,
) -> None:
    """``dugoff-ekf`` over one log (as :func:`adaptive_ekf_log`)."""
    ekf_log(
        _dugoff_ekf_transition,
        _rate_state_measurement,
        _nothing_held,
        7,
        signals,
        initial_state,
        initial_covariance,
        measurement_covariance,
        parameters,
        min_speed,
        nominal_time_step,
        outputs,
    )


@njit(cache=True)
def track_ekf_log(
    signals: np.ndarray,
    initial_state: np.ndarray,
    initial_covariance: np.ndarray,
    measurement_covariance: np.ndarray,
    parameters: np.ndarray,
    min_speed: float,
    nominal_time_step: float,
    outputs: EKFOutputs,
) -> None:
    """``track-ekf`` over one log (as :func:`adaptive_ekf_log`)."""
    ekf_log(
        _track_ekf_transition,
        _track_ekf_measurement,
        _track_ekf_held,
        7,
        signals,
        initial_state,
        initial_covariance,
        measurement_covariance,
        parameters,
        min_speed,
        nominal_time_step,
        outputs,
    )


# --- many logs at once ----------------------------------------------------------------------


@njit(cache=True, parallel=True)
def adaptive_ekf_logs(
    signals: np.ndarray,
    starts: np.ndarray,
    initial_states: np.ndarray,
    initial_covariances: np.ndarray,
    measurement_covariances: np.ndarray,
    parameters: np.ndarray,
    min_speed: float,
    nominal_time_step: float,
    outputs: EKFOutputs,
) -> None:
    """:func:`adaptive_ekf_log` over many logs: log i is rows starts[i]:starts[i + 1]."""
    for i in prange(starts.size - 1):
        first, end = starts[i], starts[i + 1]
        adaptive_ekf_log(
            signals[first:end],
            initial_states[i],
            initial_covariances[i],
            measurement_covariances[i],
            parameters[i],
            min_speed,
            nominal_time_step,
            rows_of(outputs, first, end),
        )


@njit(cache=True, parallel=True)
def fixed_ekf_logs(
    signals: np.ndarray,
    starts: np.ndarray,
    initial_states: np.ndarray,
    initial_covariances: np.ndarray,
    measurement_covariances: np.ndarray,
    parameters: np.ndarray,
    min_speed: float,
    nominal_time_step: float,
    outputs: EKFOutputs,
) -> None:
    """:func:`fixed_ekf_log` over many logs: log i is rows starts[i]:starts[i + 1]."""
    for i in prange(starts.size - 1):
        first, end = starts[i], starts[i + 1]
        fixed_ekf_log(
            signals[first:end],
            initial_states[i],
            initial_covariances[i],
            measurement_covariances[i],
            parameters[i],
            min_speed,
            nominal_time_step,
            rows_of(outputs, first, end),
        )


@njit(cache=True, parallel=True)
def adaptive_ekf_zoh_logs(
    signals: np.ndarray,
    starts: np.ndarray,
    initial_states: np.ndarray,
    initial_covariances: np.ndarray,
    measurement_covariances: np.ndarray,
    parameters: np.ndarray,
    min_speed: float,
    nominal_time_step: float,
    outputs: EKFOutputs,
) -> None:
    """:func:`adaptive_ekf_zoh_log` over many logs: log i is rows starts[i]:starts[i + 1]."""
    for i in prange(starts.size - 1):
        first, end = starts[i], starts[i + 1]
        adaptive_ekf_zoh_log(
            signals[first:end],
            initial_states[i],
            initial_covariances[i],
            measurement_covariances[i],
            parameters[i],
            min_speed,
            nominal_time_step,
            rows_of(outputs, first, end),
        )


@njit(cache=True, parallel=True)
def dugoff_ekf_logs(
    signals: np.ndarray,
    starts: np.ndarray,
    initial_states: np.ndarray,
    initial_covariances: np.ndarray,
    measurement_covariances: np.ndarray,
    parameters: np.ndarray,
    min_speed: float,
    nominal_time_step: float,
    outputs: EKFOutputs,
) -> None:
    """:func:`dugoff_ekf_log` over many logs: log i is rows starts[i]:starts[i + 1]."""
    for i in prange(starts.size - 1):
        first, end = starts[i], starts[i + 1]
        dugoff_ekf_log(
            signals[first:end],
            initial_states[i],
            initial_covariances[i],
            measurement_covariances[i],
            parameters[i],
            min_speed,
            nominal_time_step,
            rows_of(outputs, first, end),
        )


@njit(cache=True, parallel=True)
def track_ekf_logs(
    signals: np.ndarray,
    starts: np.ndarray,
    initial_states: np.ndarray,
    initial_covariances: np.ndarray,
    measurement_covariances: np.ndarray,
    parameters: np.ndarray,
    min_speed: float,
    nominal_time_step: float,
    outputs: EKFOutputs,
) -> None:
    """:func:`track_ekf_log` over many logs: log i is rows starts[i]:starts[i + 1]."""
    for i in prange(starts.size - 1):
        first, end = starts[i], starts[i + 1]
        track_ekf_log(
            signals[first:end],
            initial_states[i],
            initial_covariances[i],
            measurement_covariances[i],
            parameters[i],
            min_speed,
            nominal_time_step,
            rows_of(outputs, first, end),
        )


# --- the entries the filters name in compiled_model ---------------------------------------------
ADAPTIVE_EKF = CompiledModel(adaptive_ekf_log, adaptive_ekf_logs)
FIXED_EKF = CompiledModel(fixed_ekf_log, fixed_ekf_logs)
ADAPTIVE_EKF_ZOH = CompiledModel(adaptive_ekf_zoh_log, adaptive_ekf_zoh_logs)
DUGOFF_EKF = CompiledModel(dugoff_ekf_log, dugoff_ekf_logs)
TRACK_EKF = CompiledModel(track_ekf_log, track_ekf_logs)

#: the files whose functions numba compiles into these kernels
KERNEL_SOURCES = tuple(
    Path(module.__file__)
    for module in (model, zoh, tyres.dugoff, cycle, single_track, dugoff, track)
) + (Path(__file__),)

cycle.drop_stale_cache(Path(adaptive_ekf_log.stats.cache_path), KERNEL_SOURCES, "compiled")
