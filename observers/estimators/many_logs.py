"""One observer over many logs at once: the compiled kernels with a parallel loop over logs.

For studies that run the same observer on hundreds or thousands of logs, each with its own
vehicle parameters and settings (e.g. the observer's model mismatch varied run by run)::

    from observers.estimators.adaptive_ekf import AdaptiveEKF
    from observers.estimators.many_logs import run_many

    runs = run_many(AdaptiveEKF, vehicles, settings, logs)  # one ObserverRun per log

The EKFs that declare a compiled model
(:attr:`observers.ekf.ExtendedKalmanFilter.compiled_model`, :mod:`observers.kernels`) run in
one numba ``prange`` over logs on all cores; each log's result is bitwise the one
``observer.run(log)`` gives, since every log runs the same compiled single-log kernel. Any
other observer class runs log by log through :meth:`Observer.run
<observers.base.Observer.run>`, so the call works for plug-ins too.

Memory: the outputs of all logs are allocated at once (for ``adaptive-ekf`` 392 bytes per
sample, 0.39 GB for 1000 logs of 1001 samples, three quarters of it the covariances); each
run's arrays are views of them. ``keep_covariances=False`` leaves the covariances out.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import pandas as pd

from observers.base import Observer, ObserverRun, settings_from_mapping
from observers.ekf import ExtendedKalmanFilter
from observers.logs.tables import log_signals
from observers.model import SingleTrackParameters

#: a log for :func:`run_many`: a table in the format of observers.logs.tables, or its (n, 5) columns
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
    those, one per log. logs: DataFrames in the format of :mod:`observers.logs.tables`, or (n, 5)
    float
    arrays of its :data:`~truthsim.core.signal_names.LOG_COLUMNS` in that order; lengths may differ.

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
    compiled = observers[0].compiled() if isinstance(observers[0], ExtendedKalmanFilter) else None
    if compiled is None:
        return [observer.run(log) for observer, log in zip(observers, logs, strict=True)]
    signals = [log_signals(log, f"log {index}") for index, log in enumerate(logs)]
    return compiled.run_many(observers, signals, keep_covariances)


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
