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

The compiled model functions, a public contract for any other compiled cycle that runs the
built-in filters' models (the UKF's, :mod:`observers.kernels.unscented`):
:func:`compiled_model_function` and the module attributes ``adaptive_ekf_transition``,
``fixed_ekf_transition``, ``zoh_transition``, ``dugoff_ekf_transition``,
``track_ekf_transition``, ``rate_state_measurement``, ``zoh_measurement``,
``track_ekf_measurement``, ``nothing_held`` and ``track_ekf_held``. Each is the function of
the same name in :mod:`observers.kernels.single_track`, :mod:`~observers.kernels.dugoff` or
:mod:`~observers.kernels.track`, compiled, with that function's calling convention::

    transition(x, steer_angle, speed, time_step, previous_lateral_acceleration,
               parameters, x_next, F, Qd) -> None
    measurement(x, steer_angle, speed, parameters, h, H) -> None
    held(x, lateral_acceleration, parameters, held_mask) -> bool

F, Qd and H must be zeros on entry. A caller may rely on these names and signatures, on the
parameter record of the filter's ``kernel_parameters()``, and on what ``x_next``, ``h`` and
``held_mask`` hold; F and H are the EKF's Jacobians and Qd its discrete process noise (an
additive-noise UKF may use Qd as its Q). Importing this module registers the model functions
with numba (``register_jitable``), so that compiled code may also call them directly.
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


def compiled_model_function(function):  # noqa: ANN001, ANN202 - a function in, compiled out
    """A model function as a compiled value a compiled cycle can be given as an argument
    (numba inlines it into the kernel that calls it)."""
    return njit(cache=True, inline="always")(function)


adaptive_ekf_transition = compiled_model_function(single_track.adaptive_ekf_transition)
fixed_ekf_transition = compiled_model_function(single_track.fixed_ekf_transition)
zoh_transition = compiled_model_function(single_track.zoh_transition)
dugoff_ekf_transition = compiled_model_function(dugoff.dugoff_ekf_transition)
track_ekf_transition = compiled_model_function(track.track_ekf_transition)
rate_state_measurement = compiled_model_function(single_track.rate_state_measurement)
zoh_measurement = compiled_model_function(single_track.zoh_measurement)
track_ekf_measurement = compiled_model_function(track.track_ekf_measurement)
nothing_held = compiled_model_function(single_track.nothing_held)
track_ekf_held = compiled_model_function(track.track_ekf_held)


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
        adaptive_ekf_transition,
        rate_state_measurement,
        nothing_held,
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
        fixed_ekf_transition,
        rate_state_measurement,
        nothing_held,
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
        zoh_transition,
        zoh_measurement,
        nothing_held,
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
        dugoff_ekf_transition,
        rate_state_measurement,
        nothing_held,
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
        track_ekf_transition,
        track_ekf_measurement,
        track_ekf_held,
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
