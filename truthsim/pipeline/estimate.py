"""An observer on a measurement file: read through a channel map, check, resample, run, score.

    file --read_source--> channels in SI --check_source--> --prepare_log--> the observer's grid
         --check_signals--> --run_with_gaps--> estimates --score / consistency--> results

Every step but the wiring lives in :mod:`observers` (channels, sources, resample,
plausibility, consistency): it runs on a real car's log without any simulator code. This is
what ``truthsim estimate`` and :func:`truthsim.api.estimate` call. A plausibility error (or a
warning with ``strict``) raises :class:`observers.logs.plausibility.PlausibilityError` before the
observer runs, so nothing is written; a run that diverged (:mod:`observers.truth_free.divergence`)
raises
:class:`observers.truth_free.divergence.DivergenceError` before anything is scored or written.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from observers.base import Observer, ObserverRun
from observers.estimators.gapped_runs import run_with_gaps
from observers.logs.channels import ChannelMap, load_channel_map
from observers.logs.plausibility import (
    Finding,
    check_signals,
    check_source,
    check_truth,
    raise_on_errors,
)
from observers.logs.resample import GAP, GapSettings, PreparedLog, prepare_log
from observers.logs.sources import read_source
from observers.truth_free.consistency import Consistency, consistency
from observers.truth_free.divergence import require_no_divergence
from truthsim.pipeline.metrics import MetricSettings, RunContext, score

DEFAULT_GAPS = GapSettings()
DEFAULT_METRICS = MetricSettings()


@dataclass(frozen=True)
class EstimateResult:
    """One observer on one log: the run (None when not kept: its covariances are the bulk of
    an hour-long run's memory), the estimates as written (ObserverRun.columns, then
    ``gap [-]``), the log as the observer got it, the plausibility findings, the metrics (NaN
    without truth), the no-truth consistency summary, and for each truth column the (valid,
    scored) sample counts."""

    observer: str
    run: ObserverRun | None
    estimates: dict[str, np.ndarray]
    prepared: PreparedLog
    findings: tuple[Finding, ...]
    metrics: dict[str, float]
    consistency: Consistency
    scored_samples: dict[str, tuple[int, int]]


def check_log(
    path: str | Path,
    observer: Observer,
    channels: ChannelMap | str | Path | None = None,
    *,
    strict: bool = False,
    gaps: GapSettings = DEFAULT_GAPS,
) -> tuple[PreparedLog, list[Finding]]:
    """Read ``path`` through the map (None: the file's channels carry our names), run the
    plausibility checks and put the signals on the observer's grid; raises
    PlausibilityError on an error (or a warning under ``strict``)."""
    channel_map = channels if isinstance(channels, ChannelMap) or channels is None else (
        load_channel_map(channels))  # fmt: skip
    source = read_source(path, channel_map, tuple(observer.state_names))
    time_step = float(observer.nominal_time_step)
    findings = check_source(source, time_step)
    raise_on_errors(findings, str(path), strict)
    prepared = prepare_log(source, time_step, gaps)
    min_speed = float(getattr(observer, "min_speed", 0.0))
    findings += check_signals(prepared, observer.vehicle.wheelbase, min_speed, time_step)
    raise_on_errors(findings, str(path), strict)
    return prepared, findings


def estimate_log(
    path: str | Path,
    observer: Observer,
    channels: ChannelMap | str | Path | None = None,
    *,
    strict: bool = False,
    gaps: GapSettings = DEFAULT_GAPS,
    metric_settings: MetricSettings = DEFAULT_METRICS,
    progress: Callable[[str], None] | None = None,
    smooth: bool = False,
    keep_run: bool = True,
) -> EstimateResult:
    """Check, run and score ``observer`` on the log at ``path`` (module docstring);
    ``smooth``: the RTS-smoothed run (:mod:`observers.estimators.rts`) instead of the causal one;
    ``keep_run=False`` lets the run (and its covariances) go once the estimates, metrics and
    consistency summary are made."""
    say = progress or (lambda message: None)
    say(f"reading and checking {path}")
    prepared, findings = check_log(path, observer, channels, strict=strict, gaps=gaps)
    say(f"{observer.name} on {len(prepared.frame)} samples" + (", smoothed" if smooth else ""))
    run = run_with_gaps(observer, prepared, smooth=smooth)
    require_no_divergence(run, observer.vehicle)  # a diverged run is not scored
    say("scoring")
    truth = prepared.truth()
    context = RunContext(run, truth, metric_settings)
    findings += check_truth(prepared, context.scored)
    raise_on_errors(findings, str(path), strict)
    metrics = score(run, truth, metric_settings)
    counts = {
        name: (int(np.isfinite(values).sum()), int((np.isfinite(values) & context.scored).sum()))
        for name, values in truth.items()
    }
    summary = consistency(run, prepared.signals(), observer.vehicle)
    estimates = run.columns()
    estimates[GAP] = prepared.gap_marks.astype(int)
    if not keep_run:
        del context
        run = None
    return EstimateResult(
        observer.name, run, estimates, prepared, tuple(findings), metrics, summary, counts
    )
