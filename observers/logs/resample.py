"""Putting a log's channels on the observer's time grid, and what happens at gaps.

Sampling (:func:`prepare_log`):

* A log whose channels share one time base with a steady interval (every interval within
  1 % of the median, no missing sample) is used as it is: no value changes, the observer runs
  at the log's own rate (a simulated log gives exactly the numbers it gave before).
* Otherwise — channels at different rates (an MDF4 file), jitter, missing samples — every
  measured signal is interpolated linearly (``numpy.interp``) onto a uniform grid
  t_k = t_0 + k·h, h = the observer's time step (0.01 s for the built-in observers), over the
  span every signal covers. The signals are continuous quantities (angles, rates, speed,
  acceleration), so linear interpolation between the samples on either side is the plain
  choice; no filtering is applied (a channel sampled above 1/h is point-sampled, not
  averaged). Truth channels are interpolated the same way and are NaN where a neighbouring
  sample is missing.

Gaps: in each measured channel, an interval between two valid samples longer than
``interval_factor`` (2.5) times that channel's median interval is a gap, and so is any
stretch of missing samples (empty or NaN cells), however short. Gaps of all channels are
merged; no measurement is interpolated across a gap. Then:

* a gap up to ``max_predicted_gap`` (0.1 s) is predicted through: the observer steps through
  the gap's grid points without a measurement (:meth:`observers.base.Observer.run` with
  ``measured``: the EKFs predict at every step and update again at the first sample after
  the gap), with the steer angle and speed interpolated linearly across the gap as their
  inputs; those grid points are marked 1 in the ``gap [-]`` column. (The frame holds the
  interpolated measurements there too, for the plausibility checks; the observer is not
  given them.)
* a longer gap re-initialises the observer: grid points inside it are left out, and it starts
  again from its prior at the first sample after the gap, marked 2
  (:func:`observers.estimators.gapped_runs.run_with_gaps` runs it segment by segment).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from observers.logs.sources import SourceChannel, SourceLog
from observers.logs.tables import LogError
from truthsim.core import signal_names
from truthsim.core.checks import positive

#: the column of the estimates that marks samples after a gap (module docstring)
GAP = "gap [-]"
NO_GAP, PREDICTED, REINITIALISED = 0, 1, 2


@dataclass(frozen=True)
class GapSettings:
    """interval_factor [-]: an interval above this times the channel's median interval is a
    gap; max_predicted_gap [s]: longer gaps re-initialise the observer; steady_tolerance [-]:
    intervals within this fraction of the median count as steady (no resampling)."""

    interval_factor: float = 2.5
    max_predicted_gap: float = 0.1
    steady_tolerance: float = 0.01

    def __post_init__(self) -> None:
        positive("interval_factor", self.interval_factor)
        positive("max_predicted_gap", self.max_predicted_gap, "s")
        positive("steady_tolerance", self.steady_tolerance)


@dataclass(frozen=True)
class Gap:
    """A stretch without data in at least one measured channel: start, end [s] (the valid
    samples on either side), the channels it is in, and whether the observer predicted
    through it or was re-initialised after it."""

    start: float
    end: float
    channels: tuple[str, ...]
    kind: str  # "predicted" or "re-initialised"

    @property
    def duration(self) -> float:
        return self.end - self.start


@dataclass(frozen=True)
class MissingRun:
    """Consecutive missing (NaN or empty) samples of one channel: first and last time [s]."""

    column: str
    channel: str
    start: float
    end: float
    samples: int


@dataclass(frozen=True)
class PreparedLog:
    """A log on the observer's grid (module docstring).

    frame: :data:`truthsim.core.signal_names.LOG_COLUMNS` then the truth columns (``true_``
    prefix), one
    row per sample the observer gets; gap_marks (n,): 0, 1 (inside a short gap: predicted,
    no measurement) or 2 (re-initialised here, after a long gap); gaps, missing: what was
    found; resampled: whether the values were interpolated; time_step: h [s] (the log's
    median interval when not resampled); intervals: each measured channel's median sample
    interval [s].
    """

    source: SourceLog
    frame: pd.DataFrame
    gap_marks: np.ndarray
    gaps: tuple[Gap, ...]
    missing: tuple[MissingRun, ...]
    resampled: bool
    time_step: float
    intervals: dict[str, float]

    @property
    def measured(self) -> np.ndarray:
        """(n,) bools: False inside a short gap, where the observer gets no measurement."""
        return self.gap_marks != PREDICTED

    def signals(self) -> np.ndarray:
        """The (n, 5) array of :data:`truthsim.core.signal_names.LOG_COLUMNS`."""
        return self.frame[list(signal_names.LOG_COLUMNS)].to_numpy(dtype=float)

    def truth(self) -> dict[str, np.ndarray]:
        """Truth by observer state name (``sideslip [rad]``), NaN where missing."""
        return {
            c.removeprefix(signal_names.TRUE_PREFIX): self.frame[c].to_numpy()
            for c in self.frame.columns
            if c.startswith(signal_names.TRUE_PREFIX)
        }


def missing_runs(channel: SourceChannel) -> list[MissingRun]:
    """The runs of NaN samples of one channel."""
    missing = np.isnan(channel.values)
    if not missing.any():
        return []
    edges = np.diff(np.concatenate([[0], missing.astype(np.int8), [0]]))
    starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
    return [
        MissingRun(channel.column, channel.channel, float(channel.time[s]),
                   float(channel.time[e - 1]), int(e - s))
        for s, e in zip(starts, ends, strict=True)
    ]  # fmt: skip


def median_interval(time: np.ndarray) -> float:
    """Median sample interval [s] of a time array (inf for fewer than two samples)."""
    return float(np.median(np.diff(time))) if time.size > 1 else float("inf")


def prepare_log(
    source: SourceLog, time_step: float, settings: GapSettings = GapSettings()
) -> PreparedLog:
    """The source's channels on the observer's grid of ``time_step`` [s] (module docstring)."""
    positive("time_step", time_step, "s")
    missing = tuple(run for channel in source.signals for run in missing_runs(channel))
    intervals = {}
    for channel in source.signals:
        valid = ~np.isnan(channel.values)
        intervals[channel.column] = median_interval(channel.time[valid])
    if source.shared_time and not missing and _steady(source.signals[0].time, settings):
        columns = {signal_names.TIME: source.signals[0].time}
        for channel in (*source.signals, *source.truth):
            columns[channel.column] = channel.values
        frame = pd.DataFrame(columns, copy=False)  # the source's arrays, not a copy
        median = median_interval(source.signals[0].time)
        marks = np.zeros(len(frame), dtype=np.int8)
        return PreparedLog(source, frame, marks, (), missing, False, median, intervals)
    return _resample(source, time_step, settings, missing, intervals)


def _steady(time: np.ndarray, settings: GapSettings) -> bool:
    steps = np.diff(time)
    median = float(np.median(steps))
    return bool(np.all(np.abs(steps - median) <= settings.steady_tolerance * median))


def _resample(
    source: SourceLog,
    time_step: float,
    settings: GapSettings,
    missing: tuple[MissingRun, ...],
    intervals: dict[str, float],
) -> PreparedLog:
    valid = [(c, ~np.isnan(c.values)) for c in source.signals]
    for channel, ok in valid:
        if ok.sum() < 2:
            raise LogError(
                f"{source.path}: channel {channel.channel!r} ({channel.column}) has "
                f"{int(ok.sum())} valid sample(s); at least two are needed"
            )
    start = max(float(c.time[ok][0]) for c, ok in valid)
    end = min(float(c.time[ok][-1]) for c, ok in valid)
    if end - start < time_step:
        spans = ", ".join(f"{c.channel} {c.time[ok][0]:.6g}-{c.time[ok][-1]:.6g} s"
                          for c, ok in valid)  # fmt: skip
        raise LogError(
            f"{source.path}: the measured channels do not overlap in time ({spans}); expected "
            "one common stretch of at least one observer step"
        )
    count = int(np.floor((end - start) / time_step + 1e-9)) + 1
    grid = start + time_step * np.arange(count)
    raw_gaps: list[tuple[float, float, str]] = []
    for channel, ok in valid:
        time = channel.time[ok]
        steps = np.diff(time)
        limit = settings.interval_factor * intervals[channel.column]
        skipped = np.diff(np.flatnonzero(ok)) > 1  # missing samples between these two
        for i in np.flatnonzero((steps > limit) | skipped):
            raw_gaps.append((float(time[i]), float(time[i + 1]), channel.channel))
    gaps = _merged(raw_gaps, settings)
    keep = np.ones(count, dtype=bool)
    marks = np.zeros(count, dtype=np.int8)
    for gap in gaps:  # grid points strictly inside (start, end); searchsorted: many gaps
        inside = slice(np.searchsorted(grid, gap.start, "right"), np.searchsorted(grid, gap.end))
        if gap.kind == "predicted":
            marks[inside] = PREDICTED
            continue
        keep[inside] = False
        after = np.searchsorted(grid, gap.end)
        if after < count:
            marks[after] = REINITIALISED
    frame = {signal_names.TIME: grid}
    for channel, ok in valid:
        frame[channel.column] = np.interp(grid, channel.time[ok], channel.values[ok])
    for channel in source.truth:
        frame[channel.column] = np.interp(
            grid, channel.time, channel.values, left=np.nan, right=np.nan
        )
    table = pd.DataFrame(frame)[keep].reset_index(drop=True)
    marks = marks[keep]
    table, marks = _drop_short_segments(table, marks)
    return PreparedLog(source, table, marks, tuple(gaps), missing, True, time_step, intervals)


def _merged(raw: list[tuple[float, float, str]], settings: GapSettings) -> list[Gap]:
    """Overlapping gaps of several channels as one gap each, classified by duration."""
    merged: list[list] = []
    for start, end, channel in sorted(raw):
        if merged and start < merged[-1][1]:
            merged[-1][1] = max(merged[-1][1], end)
            if channel not in merged[-1][2]:
                merged[-1][2].append(channel)
        else:
            merged.append([start, end, [channel]])
    return [
        Gap(start, end, tuple(channels),
            "predicted" if end - start <= settings.max_predicted_gap else "re-initialised")
        for start, end, channels in merged
    ]  # fmt: skip


def _drop_short_segments(table: pd.DataFrame, marks: np.ndarray):
    """A stretch between two re-initialisations needs two samples for the observer; a
    single sample is dropped (the next stretch is re-initialised anyway)."""
    starts = [0, *np.flatnonzero(marks == REINITIALISED).tolist(), len(marks)]
    drop = np.zeros(len(marks), dtype=bool)
    for first, after in zip(starts[:-1], starts[1:], strict=True):
        if after - first < 2:
            drop[first:after] = True
            if after < len(marks):
                marks[after] = REINITIALISED
    return table[~drop].reset_index(drop=True), marks[~drop]


def segments(gap_marks: np.ndarray) -> list[slice]:
    """The stretches between re-initialisations (each starts at 0 or a mark 2)."""
    starts = [0, *[int(i) for i in np.flatnonzero(gap_marks == REINITIALISED) if i > 0]]
    ends = [*starts[1:], len(gap_marks)]
    return [slice(a, b) for a, b in zip(starts, ends, strict=True)]
