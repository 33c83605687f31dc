"""What the benchmark figures (:mod:`truthsim.output.case_figures`,
:mod:`truthsim.output.suite_figures`) read from a run and how they label it: the runs drawn
(the first seed of each case; observers that did not diverge), their states and ±σ, the
truth's columns, a fixed colour and line style per observer, the titles."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from observers.base import ObserverRun
from observers.truth_free.divergence import DIVERGED
from truthsim.core import signal_names
from truthsim.models.base import AxleSignals
from truthsim.output.plotting import LINESTYLES, PALETTE
from truthsim.pipeline.metrics import MetricSettings

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from truthsim.pipeline.runner import BenchResult, CaseRun

#: confidence of the Mahalanobis cut-off and the settling band (the metrics' defaults)
CONFIDENCE = MetricSettings().confidence
SETTLING_BAND_PCT = 100.0 * MetricSettings().settling_band
#: axle -> (observer stiffness state, label)
AXLES = {
    "front": (signal_names.CORNERING_STIFFNESS_FRONT, "front"),
    "rear": (signal_names.CORNERING_STIFFNESS_REAR, "rear"),
}


def first_seed_runs(result: BenchResult) -> list[CaseRun]:
    """The first CaseRun of every case, in the order the cases first appear."""
    first: dict[str, CaseRun] = {}
    for case_run in result.case_runs:
        first.setdefault(case_run.case.name, case_run)
    return list(first.values())


def _title(figure: Figure, what: str, case_run: CaseRun, paper: str = "") -> None:
    case = case_run.case
    reference = f"  (cf. Reina & Messina 2019, {paper})" if paper else ""
    figure.suptitle(
        f"{what}{reference}\ncase {case.name} — truth: {case.truth} — seed {case_run.seed}",
        fontsize=10,
    )


def observer_colours(result: BenchResult) -> dict[str, str]:
    """A fixed colour per observer label, in the order of the suite's observers."""
    labels = [o.label for o in result.suite.observers]
    for case_run in result.case_runs:
        labels += [label for label in case_run.runs if label not in labels]
    return {label: PALETTE[i % len(PALETTE)] for i, label in enumerate(labels)}


def observer_linestyles(result: BenchResult) -> dict[str, str]:
    """A line style per observer label (solid, dashed, dash-dot, dotted, …, in the order of
    :func:`observer_colours`): where two observers' estimates coincide, the second still
    shows."""
    return {label: LINESTYLES[i % len(LINESTYLES)] for i, label in
            enumerate(observer_colours(result))}  # fmt: skip


def _state(run: ObserverRun, name: str) -> np.ndarray | None:
    if name not in run.state_names:
        return None
    return run.states[:, run.state_names.index(name)]


def _sigma(run: ObserverRun, name: str) -> np.ndarray:
    i = run.state_names.index(name)
    return np.sqrt(np.clip(run.covariances[:, i, i], 0.0, None))


def _column(frame, name: str) -> np.ndarray | None:
    if name not in frame.columns:
        return None
    return frame[name].to_numpy(dtype=float)


def _aligned_runs(case_run: CaseRun) -> dict[str, ObserverRun]:
    """The observer runs that have one sample per truth row (all of them, from the runner)
    and did not diverge (a diverged run is not drawn as an estimate:
    observers/truth_free/divergence.py)."""
    n = len(case_run.truth)
    return {
        label: run
        for label, run in case_run.runs.items()
        if run.time.size == n and not _diverged(case_run, label)
    }


def _diverged(case_run: CaseRun, label: str) -> bool:
    return case_run.metrics.get(label, {}).get("observer_status") == DIVERGED


def _metric(case_run: CaseRun, label: str, name: str) -> float:
    value = case_run.metrics.get(label, {}).get(name, math.nan)
    return float(value) if value is not None else math.nan


def _shade_adaptation_window(ax: Axes, result: BenchResult, start: float) -> None:
    window = result.suite.adaptation_window
    if window > 0:
        ax.axvspan(start, start + window, color="0.92", zorder=0, label="adaptation window")


def _settings_text(result: BenchResult, label: str) -> str:
    for entry in result.suite.observers:
        if entry.label == label and entry.settings:
            return ", ".join(
                f"{k} {v:g}" if isinstance(v, float) else f"{k} {v}"
                for k, v in entry.settings.items()
            )
    return ""


def _axle_signals(case_run: CaseRun, axle: str) -> AxleSignals | None:
    """The tyre-level columns of ``axle`` its truth model declares (None if it has none)."""
    return case_run.truth_model.signals.axles.get(axle)


def _has_tyre_signals(case_run: CaseRun) -> bool:
    return bool(case_run.truth_model.signals.axles)


def _limits(*arrays: np.ndarray, margin: float = 0.08) -> tuple[float, float] | None:
    """Range of the finite values of ``arrays`` (1st-99th percentile of each), with margin."""
    lows, highs = [], []
    for values in arrays:
        values = np.asarray(values, dtype=float)
        values = values[np.isfinite(values)]
        if values.size:
            lows.append(np.percentile(values, 1.0))
            highs.append(np.percentile(values, 99.0))
    if not lows:
        return None
    low, high = min(lows), max(highs)
    span = high - low if high > low else max(abs(high), 1.0)
    return low - margin * span, high + margin * span


def _format(value: float, decimals: int = 3) -> str:
    return "—" if not math.isfinite(value) else f"{value:.{decimals}f}"

