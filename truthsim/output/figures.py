"""Figures of a benchmark run, in the spirit of Reina & Messina (2019) (docs/guide/suites.md,
docs/results/paper.md).

:func:`write_figures` draws PNG files into a folder, for every case of a
:class:`~truthsim.pipeline.runner.BenchResult` (its first seed only, so the count stays
bounded), named ``<case>__<figure>.png``:

    sideslip       β [deg] of the truth and of every observer, and each observer's β error
                   (paper Figs. 3 and 7); on a truth with tyre-level signals (the 7-DOF)
                   also r [deg/s] (Fig. 11)
    mahalanobis    each observer's Mahalanobis distance M_k against its cut-off
                   sqrt(χ²_{m,0.99}), log scale (Fig. 4)
    stiffness      CF, CR estimates [kN/rad] with ±3σ bands and the truth's reference value;
                   on a truth with tyre-level signals also its instantaneous secant /
                   tangent axle stiffness
                   (Figs. 5, 10)
    measurements   measured gyro / accelerometer samples, filtered r and filtered
                   a_y = u (β̇ + r), truth (Fig. 6)
    path           closed-loop cases: driven path, reference path and cones, equal aspect
    tyre_curves    truth with tyre-level signals: axle lateral force against axle slip
                   angle, with the linear tyre line −C α (Fig. 9)

and two suite-level figures, ``<suite>__<figure>.png``:

    stiffness_sweep  CF, CR error [%] of the stiffness-estimating observers over time, one
                     line per step-steer case (Fig. 8)
    mean_errors      mean relative errors of r, β, CF, CR per case (means over the seeds),
                     the paper's values beside ours where the suite has them (Tables 2-3)

A figure that needs data a case does not have (no stiffness state, no cones, no per-wheel
forces …) is not drawn; what a truth frame has, its truth model declares
(:attr:`~truthsim.models.base.TruthModel.signals`). Metric names, units and titles come from
the one metric table, :data:`truthsim.pipeline.metrics.METRICS`. Each builder in
:data:`CASE_FIGURES` / :data:`SUITE_FIGURES` returns a :class:`matplotlib.figure.Figure` (or
``None``) so it can be inspected before saving.

The builders live in :mod:`truthsim.output.case_figures` and
:mod:`truthsim.output.suite_figures`, what they share in :mod:`truthsim.output.figure_helpers`;
figures are made and saved the one way of :mod:`truthsim.output.plotting` (no ``pyplot``,
atomic files, the same result gives the same bytes).
"""

from __future__ import annotations

import functools
import re
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

from truthsim.output.case_figures import (
    mahalanobis_figure,
    measurements_figure,
    path_figure,
    sideslip_figure,
    stiffness_figure,
    tyre_curves_figure,
)
from truthsim.output.figure_helpers import first_seed_runs
from truthsim.output.plotting import DPI, FigureJobs, save_figure
from truthsim.output.suite_figures import mean_errors_figure, regime_figure, stiffness_sweep_figure

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from truthsim.pipeline.runner import BenchResult, CaseRun


def figure_candidates(result: BenchResult) -> int:
    """How many figures :func:`write_figures` considers (each drawn if its data exist)."""
    return len(first_seed_runs(result)) * len(CASE_FIGURES) + len(SUITE_FIGURES)


def write_figures(
    result: BenchResult,
    folder: Path,
    *,
    dpi: float = DPI,
    on_figure: Callable[[str], None] | None = None,
) -> list[Path]:
    """Draw every figure of ``result`` into ``folder``; returns the PNG files written.

    Per case (first seed): ``<case>__<figure>.png`` for each applicable figure of
    :data:`CASE_FIGURES`; then ``<suite>__<figure>.png`` for :data:`SUITE_FIGURES`.
    on_figure(label) is called before each of the :func:`figure_candidates` is collected.
    The figures are drawn in worker processes, one per processor
    (:class:`~truthsim.output.plotting.FigureJobs`).
    """
    with start_figures(result, folder, dpi=dpi) as jobs:
        return collect_figures(jobs, on_figure)


def start_figures(result: BenchResult, folder: Path, *, dpi: float = DPI) -> FigureJobs:
    """Start drawing the figures of :func:`write_figures` (in worker processes where there
    is more than one processor); :func:`collect_figures` waits for them."""
    folder = Path(folder)
    jobs, labels = [], []
    for case_run in first_seed_runs(result):
        for name, build in CASE_FIGURES.items():
            labels.append(f"{case_run.case.name} {name}")
            path = figure_path(folder, case_run.case.name, name)
            jobs.append(functools.partial(_draw, build, (result, case_run), path, dpi))
    for name, build in SUITE_FIGURES.items():
        labels.append(f"{result.suite.name} {name}")
        path = figure_path(folder, result.suite.name, name)
        jobs.append(functools.partial(_draw, build, (result,), path, dpi))
    return FigureJobs(jobs, labels=labels)


def collect_figures(
    jobs: FigureJobs, on_figure: Callable[[str], None] | None = None
) -> list[Path]:
    """The PNG files the jobs of :func:`start_figures` wrote, in their order;
    on_figure(label) before each job's result is collected."""
    written = []
    results = jobs.results()
    for label in jobs.labels:
        if on_figure:
            on_figure(label)
        path = next(results)
        if path is not None:
            written.append(path)
    return written


def _draw(build: Callable[..., Figure | None], data: tuple, path: Path, dpi: float) -> Path | None:
    figure = build(*data)
    return None if figure is None else save_figure(figure, path, dpi)


def figure_path(folder: Path, owner: str, figure: str) -> Path:
    """``folder / "<owner>__<figure>.png"``, characters unsafe in file names replaced by _."""
    return Path(folder) / f"{_safe_name(owner)}__{figure}.png"


def _safe_name(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9._-]", "_", name) or "_"


#: per-case figures: file-name part -> builder (result, case_run) -> Figure or None
CASE_FIGURES: dict[str, Callable[[BenchResult, CaseRun], Figure | None]] = {
    "sideslip": sideslip_figure,
    "mahalanobis": mahalanobis_figure,
    "stiffness": stiffness_figure,
    "measurements": measurements_figure,
    "path": path_figure,
    "tyre_curves": tyre_curves_figure,
}


#: suite-level figures: file-name part -> builder (result) -> Figure or None
SUITE_FIGURES: dict[str, Callable[[BenchResult], Figure | None]] = {
    "stiffness_sweep": stiffness_sweep_figure,
    "mean_errors": mean_errors_figure,
    "regime": regime_figure,
}
