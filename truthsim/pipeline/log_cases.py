"""A suite's log cases: every observer on a recorded log, scored against its truth channels.

A log case (:class:`~truthsim.pipeline.suite.LogCase`) is read through its channel map once
(:func:`observers.logs.sources.read_source`), cut to its span, and put on each observer's grid as
``truthsim estimate`` does (:func:`observers.logs.resample.prepare_log`, plausibility checks,
:func:`observers.estimators.gapped_runs.run_with_gaps`). Scored: the map's truth channels, except a
truth
channel that reads the same file channel as a measured signal — a map's ``truth: yaw_rate``
naming the gyro is the measurement itself, and an observer's filtered r would be scored
against its own input (:func:`scored_truth_columns`). A run that diverged is not scored
(:mod:`observers.truth_free.divergence`), as in a simulated case. The case values of its row:
``truth``
is ``log``, the peak lateral acceleration is the measured one, the columns of a simulated
road and tyres (cone hits, road friction, friction use) are empty, ``outcome`` is
``completed``.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

import maneuvers
from observers.base import Observer
from observers.estimators.gapped_runs import run_with_gaps
from observers.logs.channels import ChannelMap, load_channel_map
from observers.logs.plausibility import check_signals, check_source, raise_on_errors
from observers.logs.resample import GapSettings, median_interval, prepare_log
from observers.logs.sources import SourceLog, read_source
from observers.model import SingleTrackParameters
from observers.truth_free.divergence import find_divergence, status_columns
from truthsim.core import signal_names
from truthsim.errors import ConfigError
from truthsim.models.base import TruthSignals
from truthsim.pipeline.metrics import MetricSettings, RunContext, result_values
from truthsim.pipeline.suite import LOG_TRUTH, Case, LogCase, ObserverEntry
from truthsim.vehicle import GRAVITY, load_vehicle


@dataclass(frozen=True)
class LogTruthModel:
    """What a log case has in place of a truth model for the report: no tyre-level signals,
    and the case vehicle's single-track parameters for the observers."""

    parameters: SingleTrackParameters
    signals: TruthSignals = field(default_factory=TruthSignals)

    def observer_parameters(self) -> SingleTrackParameters:
        return self.parameters


@dataclass(frozen=True)
class LogManeuver:
    """A log case's stand-in for a manoeuvre (the report reads ``kind`` and ``duration``)."""

    duration: float
    kind: str = "recorded log"


def span_rows(time: np.ndarray, from_s: float | None, to_s: float | None, where: str) -> slice:
    """The rows with from_s ≤ t ≤ to_s [s, the log's own time], as a slice; ConfigError for a
    bound outside the log's span or a span under 1 s."""
    start, end = float(time[0]), float(time[-1])
    low = start if from_s is None else float(from_s)
    high = end if to_s is None else float(to_s)
    slack = median_interval(time) if time.size > 1 else 0.0
    for name, value in (("from_s", low), ("to_s", high)):
        if not (math.isfinite(value) and start - slack - 1e-9 <= value <= end + slack + 1e-9):
            raise ConfigError(f"{where}: {name} = {value:g}: outside the log's span "
                              f"{start:g}-{end:g} s")  # fmt: skip
    if high - low < 1.0:
        raise ConfigError(f"{where}: from_s = {low:g}, to_s = {high:g}: the span must be at "
                          "least 1 s long")  # fmt: skip
    first = int(np.searchsorted(time, low - 1e-9, side="left"))
    last = int(np.searchsorted(time, high + 1e-9, side="right"))
    return slice(first, last)


def channel_map_of(case: LogCase) -> ChannelMap | None:
    return None if case.channels is None else load_channel_map(case.channels)


def scored_truth_columns(source: SourceLog) -> list[str]:
    """The truth columns of ``source`` that are truths: not the file channel of one of its
    measured signals (module docstring)."""
    measured = {channel.channel for channel in source.signals}
    return [c.column for c in source.truth if c.channel not in measured]


def span_source(source: SourceLog, case: LogCase, where: str) -> SourceLog:
    """The source's samples with from_s ≤ t ≤ to_s (every channel cut on its own time)."""
    time = source.signals[0].time
    rows = span_rows(time, case.from_s, case.to_s, where)
    low, high = float(time[rows][0]), float(time[rows][-1])

    def cut(channel):
        keep = (channel.time >= low - 1e-9) & (channel.time <= high + 1e-9)
        return dataclasses.replace(channel, time=channel.time[keep], values=channel.values[keep])

    return dataclasses.replace(
        source,
        signals=tuple(cut(c) for c in source.signals),
        truth=tuple(cut(c) for c in source.truth),
        inputs=tuple(cut(c) for c in source.inputs),
    )


def read_log_case(case: Case, state_names: Sequence[str]) -> SourceLog:
    """The log of a log case, read through its map and cut to its span."""
    assert case.log is not None
    source = read_source(case.log.path, channel_map_of(case.log), tuple(state_names))
    return span_source(source, case.log, f"case {case.name}")


def validate_log_case(
    case: Case, entries: Sequence[ObserverEntry], classes: dict[str, type[Observer]]
) -> None:
    """Everything a log case needs before a suite runs: its map, its vehicle, each observer
    built with its settings for that vehicle."""
    assert case.log is not None
    channel_map_of(case.log)
    parameters = load_vehicle(case.log.vehicle).single_track()
    for entry in entries:
        classes[entry.label].from_settings(parameters, entry.settings)


def run_log_case(
    case: Case,
    entries: Sequence[ObserverEntry],
    classes: dict[str, type[Observer]],
    metric_settings: MetricSettings,
    warn: Callable[[str], None] | None = None,
):
    """Every observer of the suite on the log case (module docstring): (the stand-in truth
    model, the truth frame, the log, the runs and the result rows by label, the stand-in
    manoeuvre), for the runner's :class:`~truthsim.pipeline.runner.CaseRun`."""
    assert case.log is not None
    vehicle = load_vehicle(case.log.vehicle)
    parameters = vehicle.single_track()
    states = sorted({s for entry in entries for s in classes[entry.label].state_names})
    source = read_log_case(case, states)
    kept = set(scored_truth_columns(source))
    source = dataclasses.replace(source, truth=tuple(c for c in source.truth if c.column in kept))
    where = f"case {case.name} ({case.log.path})"
    prepared_by_step = {}
    runs, metrics = {}, {}
    for entry in entries:
        observer = classes[entry.label].from_settings(parameters, entry.settings)
        step = float(observer.nominal_time_step)
        if step not in prepared_by_step:
            findings = check_source(source, step)
            raise_on_errors(findings, where, False)
            prepared_by_step[step] = prepare_log(source, step, GapSettings())
        prepared = prepared_by_step[step]
        min_speed = float(getattr(observer, "min_speed", 0.0))
        raise_on_errors(
            check_signals(prepared, parameters.wheelbase, min_speed, step), where, False
        )
        run = run_with_gaps(observer, prepared)
        divergence = find_divergence(run, parameters)
        if divergence is not None and warn:
            warn(f"case {case.name}: {entry.label} {divergence} (not scored)")
        truth = prepared.truth()
        values = {**log_case_values(prepared.frame), "observer_type": entry.name,
                  **status_columns(divergence)}  # fmt: skip
        context = RunContext(run, truth, metric_settings, None, values)
        runs[entry.label] = run
        metrics[entry.label] = result_values(context, divergence is not None)
    prepared = prepared_by_step[min(prepared_by_step)] if prepared_by_step else None
    log = (
        prepared.frame[list(signal_names.LOG_COLUMNS)].copy()
        if prepared is not None
        else pd.DataFrame()
    )
    truth_frame = pd.DataFrame(
        {signal_names.TIME: log[signal_names.TIME].to_numpy()} if len(log) else {}
    )
    if prepared is not None:
        for name, values in prepared.truth().items():
            truth_frame[name] = values
    duration = (
        float(log[signal_names.TIME].iloc[-1] - log[signal_names.TIME].iloc[0]) if len(log) else 0.0
    )
    maneuver: maneuvers.Maneuver = LogManeuver(duration)  # type: ignore[assignment]
    return LogTruthModel(parameters), truth_frame, log, runs, metrics, maneuver


def log_case_values(frame: pd.DataFrame) -> dict[str, float | str]:
    """The case columns of a log case's rows (module docstring)."""
    peak = float(np.max(np.abs(frame[signal_names.LATERAL_ACCELERATION].to_numpy(dtype=float))))
    return {
        "truth": LOG_TRUTH,
        "peak_lateral_acceleration_g": peak / GRAVITY,
        "cone_hits": math.nan,
        "truth_warnings": "",
        "road_friction": math.nan,
        "peak_friction_utilisation": math.nan,
        "peak_lateral_acceleration_per_friction": math.nan,
        "outcome": "completed",
    }

