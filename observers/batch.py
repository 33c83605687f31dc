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

Memory: the outputs of all logs are allocated at once (for ``adaptive-ekf`` 392 bytes per
sample, 0.39 GB for 1000 logs of 1001 samples, three quarters of it the covariances); each
run's arrays are views of them. ``keep_covariances=False`` leaves the covariances out.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import pandas as pd

from observers import compiled
from observers import log as cols
from observers.base import Observer, ObserverRun, settings_from_mapping
from observers.model import SingleTrackParameters

#: a log for :func:`run_many`: a table in the format of observers.log, or its (n, 5) columns
Log = pd.DataFrame | np.ndarray


def run_many(
    observer_class: type[Observer],
    vehicles: SingleTrackParameters | Sequence[SingleTrackParameters],
    settings: Any,
    logs: Sequence[Log],
    *,
    keep_covariances: bool = True,
) -> list[ObserverRun]:
    """Run ``observer_class`` over every log; one :class:`ObserverRun` per log, in order.

    vehicles: one :class:`SingleTrackParameters` for every log, or a sequence of one per log.
    settings: ``None`` (the defaults), one settings object of the class's ``Settings``, or a
    mapping as for :meth:`Observer.from_settings`, used for every log; or a list or tuple of
    those, one per log. logs: DataFrames in the format of :mod:`observers.log`, or (n, 5) float
    arrays of its :data:`~observers.log.LOG_COLUMNS` in that order; lengths may differ.

    ``seconds_per_step`` of each run is the wall-clock time of the whole parallel loop over
    the number of samples of all logs: the amortised cost of one observer step.

    keep_covariances=False (built-in EKFs only) does not store the state covariances, three
    quarters of the output of ``adaptive-ekf`` (288 of 392 bytes per sample): each run's
    ``covariances`` is then a read-only NaN array of the usual shape that takes no memory.
    Everything else is as with the default; :func:`truthsim.pipeline.metrics.score` then gives every
    metric but the Mahalanobis outlier share (NaN). The outputs are 3.8 × smaller, and the
    batch is faster, since writing fresh memory is part of its cost.
    """
    count = len(logs)
    if isinstance(vehicles, SingleTrackParameters):
        per_log_vehicles = [vehicles] * count
    else:
        per_log_vehicles = list(vehicles)
        _require_one_per_log(per_log_vehicles, count, "vehicles")
    if isinstance(settings, list | tuple):
        _require_one_per_log(settings, count, "settings")
        default = observer_class.Settings()
        per_log_settings = [_settings_object(observer_class, s, default) for s in settings]
    else:  # one for all logs: built (and checked) once
        per_log_settings = [_settings_object(observer_class, settings, None)] * count
    observers = [
        observer_class(vehicle, chosen)
        for vehicle, chosen in zip(per_log_vehicles, per_log_settings, strict=True)
    ]
    if count == 0:
        return []
    kernels = compiled.compiled_filter_of(observer_class)
    if kernels is None:
        return [observer.run(log) for observer, log in zip(observers, logs, strict=True)]

    signals = [cols.log_signals(log, f"log {index}") for index, log in enumerate(logs)]
    lengths = np.array([len(s) for s in signals])
    starts = np.concatenate([[0], np.cumsum(lengths)])
    size = len(observer_class.state_names)
    outputs = compiled.allocate_outputs(int(starts[-1]), size, keep_covariances)
    stacked = np.concatenate(signals)
    elapsed = compiled.timed_call(
        kernels.logs_kernel,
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
    seconds_per_step = elapsed / starts[-1]
    not_kept = np.full((size, size), np.nan)
    runs = []
    for i, observer in enumerate(observers):
        rows = slice(starts[i], starts[i + 1])
        log_outputs = compiled.EKFOutputs(*(array[rows] for array in outputs))
        if not keep_covariances:
            covariances = np.broadcast_to(not_kept, (lengths[i], size, size))
            log_outputs = log_outputs._replace(covariances=covariances)
        runs.append(
            compiled.make_run(observer, stacked[rows, 0].copy(), log_outputs, seconds_per_step)
        )
    return runs


def _settings_object(observer_class: type[Observer], settings: Any, default: Any) -> Any:
    """A settings object from None (``default``, or the class's defaults), a mapping (as for
    :meth:`Observer.from_settings`) or a settings object."""
    if settings is None:
        return observer_class.Settings() if default is None else default
    if isinstance(settings, Mapping):
        return settings_from_mapping(observer_class.Settings, settings, observer_class.name)
    return settings


def _require_one_per_log(values: Sequence[Any], count: int, what: str) -> None:
    if len(values) != count:
        raise ValueError(f"run_many: {len(values)} {what} for {count} logs")
