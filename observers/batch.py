"""One observer over many logs at once: the compiled kernels with a parallel loop over logs.

For studies that run the same observer on hundreds or thousands of logs, each with its own
vehicle parameters and settings (e.g. the observer's model mismatch varied run by run)::

    from observers.adaptive_ekf import AdaptiveEKF
    from observers.batch import run_many

    runs = run_many(AdaptiveEKF, vehicles, settings, logs)  # one ObserverRun per log

The built-in EKFs (:data:`observers.compiled.COMPILED_FILTERS`) run in one numba ``prange``
over logs on all cores; each log's result is bitwise the one ``observer.run(log)`` gives, since
every log runs the same compiled single-log kernel. Any other observer class runs log by log
through :meth:`Observer.run <observers.base.Observer.run>`, so the call works for plug-ins too.

Memory: the outputs of all logs are allocated at once (for ``adaptive-ekf`` about 400 bytes
per sample, 0.4 GB for 1000 logs of 1001 samples); each run's arrays are views of them.
"""

from __future__ import annotations

import time as wall_clock
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import pandas as pd

from observers import log as cols
from observers.base import Observer, ObserverRun
from observers.model import SingleTrackParameters

#: a log for :func:`run_many`: a table in the format of observers.log, or its (n, 5) columns
Log = pd.DataFrame | np.ndarray


def run_many(
    observer_class: type[Observer],
    vehicles: SingleTrackParameters | Sequence[SingleTrackParameters],
    settings: Any,
    logs: Sequence[Log],
) -> list[ObserverRun]:
    """Run ``observer_class`` over every log; one :class:`ObserverRun` per log, in order.

    vehicles: one :class:`SingleTrackParameters` for every log, or a sequence of one per log.
    settings: ``None`` (the defaults), one settings object of the class's ``Settings``, or a
    mapping as for :meth:`Observer.from_settings`, used for every log; or a list or tuple of
    those, one per log. logs: DataFrames in the format of :mod:`observers.log`, or (n, 5) float
    arrays of its :data:`~observers.log.LOG_COLUMNS` in that order; lengths may differ.

    ``seconds_per_step`` of each run is the wall-clock time of the whole parallel loop over
    the number of samples of all logs: the amortised cost of one observer step.
    """
    count = len(logs)
    per_log_vehicles = _one_per_log(vehicles, count, "vehicles", SingleTrackParameters)
    per_log_settings = _one_per_log(settings, count, "settings", None)
    observers = [
        observer_class.from_settings(vehicle, chosen)
        if isinstance(chosen, Mapping)
        else observer_class(vehicle, chosen)
        for vehicle, chosen in zip(per_log_vehicles, per_log_settings, strict=True)
    ]
    if count == 0:
        return []
    from observers import compiled  # imports numba, and compiles on first use

    kernels = compiled.compiled_filter_of(observer_class)
    if kernels is None:
        return [observer.run(log) for observer, log in zip(observers, logs, strict=True)]

    signals = [cols.log_signals(log, f"log {index}") for index, log in enumerate(logs)]
    lengths = np.array([len(s) for s in signals])
    starts = np.concatenate([[0], np.cumsum(lengths)])
    outputs = compiled.allocate_outputs(int(starts[-1]), len(observer_class.state_names))
    stacked = np.concatenate(signals)
    start = wall_clock.perf_counter()
    kernels.logs_kernel(
        stacked,
        starts,
        np.stack([observer.x for observer in observers]),
        np.stack([observer.P for observer in observers]),
        np.stack([observer._R for observer in observers]),
        np.stack([kernels.parameters(observer) for observer in observers]),
        float(observers[0].min_speed),
        float(observers[0].nominal_time_step),
        outputs,
    )
    seconds_per_step = (wall_clock.perf_counter() - start) / starts[-1]
    runs = []
    for i, observer in enumerate(observers):
        rows = slice(starts[i], starts[i + 1])
        log_outputs = compiled.EKFOutputs(*(array[rows] for array in outputs))
        runs.append(
            compiled.make_run(observer, stacked[rows, 0].copy(), log_outputs, seconds_per_step)
        )
    return runs


def _one_per_log(value: Any, count: int, what: str, single_type: type | None) -> list[Any]:
    """``value`` repeated ``count`` times, or the list/tuple of one per log, checked."""
    is_single = (
        isinstance(value, single_type) if single_type else not isinstance(value, list | tuple)
    )
    if is_single:
        return [value] * count
    if len(value) != count:
        raise ValueError(f"run_many: {len(value)} {what} for {count} logs")
    return list(value)
