"""What ``truthsim tune`` writes and prints when its trials are done (:mod:`truthsim.tuning.study`
runs them): ``best-settings.yaml`` with its header, ``trials.csv``, ``objective.png`` and the
console's summary (docs/guide/tuning.md)."""

from __future__ import annotations

import dataclasses
import math
import shlex
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from observers.base import Observer, settings_with
from observers.installed import get_observer
from truthsim.tuning.objectives import Objective
from truthsim.tuning.space import settings_yaml

BEST = "best-settings.yaml"
TRIALS = "trials.csv"
FIGURE = "objective.png"


@dataclass(frozen=True)
class Trial:
    """One finished trial: number, ``ok`` or ``failed``, the objective (NaN when failed),
    the reason of a failure, the wall-clock seconds, the tuned values by name."""

    number: int
    state: str
    value: float
    failure: str
    seconds: float
    params: dict[str, float]


@dataclass(frozen=True)
class TuneResult:
    """A tuning: the observer, the objective, the trials in order, the best trial (None when
    every trial failed), the full settings mapping of the best trial (held settings and tuned
    values), the defaults' value (trial 0) and the folder."""

    observer: str
    objective: str
    trials: list[Trial]
    best: Trial | None
    best_settings: dict[str, Any]
    default_value: float
    out: Path

    def frame(self) -> pd.DataFrame:
        """trials.csv: trial, state, objective, best_so_far, seconds, failure, one column per
        tuned setting."""
        rows, best = [], math.inf
        for trial in self.trials:
            if trial.state == "ok":
                best = min(best, trial.value)
            rows.append({
                "trial": trial.number, "state": trial.state, "objective": trial.value,
                "best_so_far": best if math.isfinite(best) else math.nan,
                "seconds": trial.seconds, "failure": trial.failure, **trial.params,
            })  # fmt: skip
        return pd.DataFrame(rows)


def trials_of(study: Any) -> list[Trial]:
    from optuna.trial import TrialState

    found = []
    for t in sorted(study.get_trials(deepcopy=False), key=lambda t: t.number):
        if t.state == TrialState.COMPLETE and "failure" not in t.user_attrs:
            state, value = "ok", float(t.value)
        elif t.state in (TrialState.COMPLETE, TrialState.FAIL):
            state, value = "failed", math.nan
        else:
            continue
        failure = str(t.user_attrs.get("failure", ""))
        seconds = float(t.user_attrs.get("seconds", math.nan))
        found.append(Trial(t.number, state, value, failure, seconds, dict(t.params)))
    return found


def finish(
    job: Any, goal: Objective, study: Any, source: str, from_s, to_s, command, on
) -> TuneResult:
    """Write best-settings.yaml, trials.csv and objective.png; the result."""
    from truthsim.output.files import write_frame, write_text
    from truthsim.output.plotting import save_figure

    folder = Path(job.folder)
    trials = trials_of(study)
    ok = [t for t in trials if t.state == "ok"]
    best = min(ok, key=lambda t: (t.value, t.number)) if ok else None
    default = next((t for t in trials if t.number == 0), None)
    default_value = default.value if default is not None else math.nan
    observer_class = get_observer(job.observer)
    best_settings = settings_with(observer_class.Settings, best.params if best else {}, job.held)
    ordered = {name: best_settings[name] for name in _field_order(observer_class, best_settings)}
    result = TuneResult(job.observer, job.objective, trials, best, ordered, default_value, folder)
    span = "" if from_s is None and to_s is None else (
        f", span t = {from_s if from_s is not None else 'start'}"
        f" to {to_s if to_s is not None else 'end'} s")  # fmt: skip
    if command is None:
        command = _command_line(job, on, from_s, to_s)
    header = [
        f"{job.observer} settings tuned by truthsim tune ({job.objective}"
        + (f" over {job.blocks} blocks, {_block_label(job)}" if job.blocks != 1 else "")
        + (f", horizon {job.horizon_s:g} s" if job.horizon_s is not None else "")
        + f", {len(trials)} trials, seed {job.seed})",
        f"on {source}{span}",
        f"best {job.objective} {best.value:.6g} {goal.unit} (trial {best.number}); defaults "
        f"{default_value:.6g}"
        if best
        else "every trial failed: these are the defaults",
        f"command: {command}",
    ]
    write_text(settings_yaml(ordered, header), folder / BEST)
    write_frame(result.frame(), folder / TRIALS)
    save_figure(objective_figure(result, goal), folder / FIGURE)
    return result


def _block_label(job: Any) -> str:
    if job.baseline is None:
        return "mean + std"
    return "worst regret against the defaults"


def _field_order(observer_class: type[Observer], settings: Mapping[str, Any]) -> list[str]:
    return [f.name for f in dataclasses.fields(observer_class.Settings) if f.name in settings]


def _command_line(job: Any, on, from_s, to_s) -> str:
    words = ["truthsim", "tune", job.observer, "--on", str(on), "--objective", job.objective,
             "--trials", str(job.trials), "--seed", str(job.seed)]  # fmt: skip
    if from_s is not None:
        words += ["--from-s", f"{from_s:g}"]
    if to_s is not None:
        words += ["--to-s", f"{to_s:g}"]
    if job.blocks != 1:
        words += ["--blocks", str(job.blocks)]
    if job.horizon_s is not None:
        words += ["--horizon-s", f"{job.horizon_s:g}"]
    for key, value in job.held.items():
        words += ["--set", f"{key}={value}"]
    return shlex.join(words)


def objective_figure(result: TuneResult, goal: Objective):
    """The objective of every trial (failed ones marked at the top), the best so far, and the
    defaults' value."""
    from truthsim.output.plotting import new_figure

    figure = new_figure(8, 4.5, layout="constrained")
    ax = figure.subplots()
    frame = result.frame()
    ok = frame[frame.state == "ok"]
    failed = frame[frame.state == "failed"]
    ax.scatter(ok.trial, ok.objective, s=14, color="tab:blue", label="trial")
    ax.step(frame.trial, frame.best_so_far, where="post", color="tab:red", label="best so far")
    if math.isfinite(result.default_value):
        ax.axhline(result.default_value, color="0.4", ls="--", lw=1, label="defaults (trial 0)")
    if len(failed):
        top = float(ok.objective.max()) if len(ok) else 1.0
        ax.scatter(failed.trial, np.full(len(failed), top), marker="x", color="0.3",
                   label=f"failed ({len(failed)})")  # fmt: skip
    if len(ok) and goal.name != "innovation-likelihood" and float(ok.objective.min()) > 0:
        ax.set_yscale("log")
    ax.set_xlabel("trial")
    ax.set_ylabel(f"{goal.name} [{goal.unit}]")
    best = f"best {result.best.value:.4g} (trial {result.best.number})" if result.best else ""
    ax.set_title(f"truthsim tune {result.observer}: {goal.name}, {best}")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return figure


def summary_lines(result: TuneResult, tuned: Sequence[str] = ()) -> list[str]:
    """The console's lines after a tuning."""
    failed = sum(1 for t in result.trials if t.state == "failed")
    lines = [f"{len(result.trials)} trials ({failed} failed) of {result.observer} on "
             f"{result.objective}"]  # fmt: skip
    if result.best is None:
        lines.append("every trial failed (trials.csv says why); no settings tuned")
    else:
        lines.append(
            f"best {result.objective} = {result.best.value:.6g} (trial {result.best.number}); "
            f"defaults: {result.default_value:.6g}"
        )
        lines += [f"  {name} = {value}" for name, value in result.best.params.items()]
    out = result.out
    lines.append(f"settings: {out / BEST}   trials: {out / TRIALS}   figure: {out / FIGURE}")
    return lines
