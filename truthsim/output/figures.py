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

Rendering: the figures are plain :class:`~matplotlib.figure.Figure` objects on an Agg canvas
and never pass through ``pyplot``, so no display is needed, the process-wide backend is left
alone, and no figure stays registered (nothing to leak over many cases). Files are written
atomically (:func:`truthsim.output.files.atomic_write`) without a version stamp in the metadata, so
the same result gives the same bytes.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from maneuvers import StepSteer
from observers.base import ObserverRun
from observers.truth_free.divergence import DIVERGED
from truthsim.core import signal_names
from truthsim.models.base import POSITION_X, POSITION_Y, AxleSignals
from truthsim.output.files import atomic_write
from truthsim.pipeline.metrics import (
    METRICS_BY_NAME,
    MetricSettings,
    mahalanobis_cutoff,
    mahalanobis_distance,
    mean_over_seeds,
)

if TYPE_CHECKING:
    from matplotlib.axes import Axes

    from truthsim.pipeline.runner import BenchResult, CaseRun

#: resolution of the PNG files [dots per inch]
DPI = 110
#: confidence of the Mahalanobis cut-off and the settling band (the metrics' defaults)
CONFIDENCE = MetricSettings().confidence
SETTLING_BAND_PCT = 100.0 * MetricSettings().settling_band
#: axle -> (observer stiffness state, label)
AXLES = {
    "front": (signal_names.CORNERING_STIFFNESS_FRONT, "front"),
    "rear": (signal_names.CORNERING_STIFFNESS_REAR, "rear"),
}
#: the error metrics of the paper's Tables 2-3 (mean relative errors) and of docs/results/paper.md
#: (RMSE),
#: drawn by :func:`mean_errors_figure` (titles and units from the metric table)
MEAN_ERROR_METRICS = (
    "yaw_rate_mean_rel_error_pct",
    "beta_mean_rel_error_pct",
    "beta_rmse_deg",
    "cf_mean_rel_error_pct",
    "cr_mean_rel_error_pct",
    "yaw_rate_rmse_deg_s",
)
#: a bar chart whose largest and smallest values differ by more than this gets a log scale
LOG_SCALE_RATIO = 30.0

TRUTH_STYLE = {"color": "black", "linewidth": 1.8, "label": "truth"}
MEASURED_STYLE = {
    "color": "0.55",
    "marker": ".",
    "markersize": 2.5,
    "linestyle": "none",
    "alpha": 0.6,
}
_PALETTE = (
    "tab:blue",
    "tab:red",
    "tab:green",
    "tab:purple",
    "tab:orange",
    "tab:brown",
    "tab:pink",
    "tab:olive",
    "tab:cyan",
    "tab:gray",
)
_LINESTYLES = ("-", "--", ":", "-.")


# ---------------------------------------------------------------------------- entry point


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
    on_figure(label) is called before each of the :func:`figure_candidates`.
    """
    folder = Path(folder)
    written: list[Path] = []
    for case_run in first_seed_runs(result):
        for name, build in CASE_FIGURES.items():
            if on_figure:
                on_figure(f"{case_run.case.name} {name}")
            figure = build(result, case_run)
            if figure is not None:
                written.append(
                    save_figure(figure, figure_path(folder, case_run.case.name, name), dpi)
                )
    for name, build in SUITE_FIGURES.items():
        if on_figure:
            on_figure(f"{result.suite.name} {name}")
        figure = build(result)
        if figure is not None:
            written.append(save_figure(figure, figure_path(folder, result.suite.name, name), dpi))
    return written


def figure_path(folder: Path, owner: str, figure: str) -> Path:
    """``folder / "<owner>__<figure>.png"``, characters unsafe in file names replaced by _."""
    return Path(folder) / f"{_safe_name(owner)}__{figure}.png"


def save_figure(figure: Figure, path: Path, dpi: float = DPI) -> Path:
    """Write ``figure`` as a PNG, atomically, and release it; returns ``path``."""
    atomic_write(
        path,
        lambda tmp: figure.savefig(tmp, format="png", dpi=dpi, metadata={"Software": None}),
    )
    figure.clear()
    return path


def first_seed_runs(result: BenchResult) -> list[CaseRun]:
    """The first CaseRun of every case, in the order the cases first appear."""
    first: dict[str, CaseRun] = {}
    for case_run in result.case_runs:
        first.setdefault(case_run.case.name, case_run)
    return list(first.values())


# ---------------------------------------------------------------------------- helpers


def _safe_name(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9._-]", "_", name) or "_"


def _new_figure(
    rows: int,
    columns: int = 1,
    *,
    width: float = 9.0,
    row_height: float = 3.0,
    sharex: bool = True,
    **kwargs,
) -> tuple[Figure, np.ndarray]:
    figure = Figure(figsize=(width, row_height * rows + 0.6), layout="constrained")
    FigureCanvasAgg(figure)
    axes = figure.subplots(rows, columns, sharex=sharex, squeeze=False, **kwargs)
    return figure, axes.ravel()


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
    return {label: _PALETTE[i % len(_PALETTE)] for i, label in enumerate(labels)}


def observer_linestyles(result: BenchResult) -> dict[str, str]:
    """A line style per observer label (solid, dashed, dash-dot, dotted, …, in the order of
    :func:`observer_colours`): where two observers' estimates coincide, the second still
    shows."""
    return {label: _LINESTYLES[i % len(_LINESTYLES)] for i, label in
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


# ---------------------------------------------------------------------------- per case


def sideslip_figure(result: BenchResult, case_run: CaseRun) -> Figure | None:
    """β of the truth and the observers, β error; plus r on the 7-DOF truth (Figs. 3, 7, 11)."""
    truth_beta = _column(case_run.truth, signal_names.SIDESLIP)
    runs = {
        k: r for k, r in _aligned_runs(case_run).items() if signal_names.SIDESLIP in r.state_names
    }
    if truth_beta is None or not runs:
        return None
    time = case_run.truth[signal_names.TIME].to_numpy(dtype=float)
    truth_r = _column(case_run.truth, signal_names.YAW_RATE)
    with_r = _has_tyre_signals(case_run) and truth_r is not None
    colours = observer_colours(result)
    styles = observer_linestyles(result)
    figure, axes = _new_figure(3 if with_r else 2)
    beta_ax, error_ax = axes[0], axes[1]

    beta_ax.plot(time, np.degrees(truth_beta), **TRUTH_STYLE)
    _shade_adaptation_window(error_ax, result, time[0])
    error_ax.axhline(0.0, color="black", linewidth=0.8)
    for label, run in runs.items():
        estimate = _state(run, signal_names.SIDESLIP)
        settings = _settings_text(result, label)
        beta_ax.plot(
            run.time,
            np.degrees(estimate),
            color=colours[label],
            linestyle=styles[label],
            linewidth=1.2,
            label=f"{label} ({settings})" if settings else label,
        )
        rmse = _format(_metric(case_run, label, "beta_rmse_deg"))
        error_ax.plot(
            run.time,
            np.degrees(estimate - truth_beta),
            color=colours[label],
            linestyle=styles[label],
            linewidth=1.0,
            label=f"{label}: RMSE {rmse} deg",
        )
    beta_ax.set_ylabel("sideslip β [deg]")
    error_ax.set_ylabel("β error (estimate − truth) [deg]")
    beta_ax.legend(loc="best", fontsize=8)
    error_ax.legend(
        loc="best", fontsize=8, title="RMSE after the adaptation window", title_fontsize=8
    )
    if with_r:
        r_ax = axes[2]
        r_ax.plot(time, np.degrees(truth_r), **TRUTH_STYLE)
        for label, run in runs.items():
            estimate = _state(run, signal_names.YAW_RATE)
            if estimate is None:
                continue
            rmse = _format(_metric(case_run, label, "yaw_rate_rmse_deg_s"))
            r_ax.plot(
                run.time,
                np.degrees(estimate),
                color=colours[label],
                linestyle=styles[label],
                linewidth=1.0,
                label=f"{label}: RMSE {rmse} deg/s",
            )
        r_ax.set_ylabel("yaw rate r [deg/s]")
        r_ax.legend(loc="best", fontsize=8)
    for ax in axes:
        ax.grid(True, alpha=0.3)
    axes[-1].set_xlabel("time [s]")
    _title(
        figure,
        ("Sideslip angle and yaw rate" if with_r else "Sideslip angle") + ": observers and truth",
        case_run,
        "Figs. 3, 7, 11" if with_r else "Figs. 3, 7",
    )
    return figure


def mahalanobis_data(case_run: CaseRun) -> dict[str, tuple[np.ndarray, np.ndarray, int, float]]:
    """Per observer: (time [s], M_k, m states used, cut-off sqrt(χ²_{m,0.99})).

    M_k over the observer's states that the truth carries (:func:`mahalanobis_distance`);
    observers without any such state are left out.
    """
    truth = {c: case_run.truth[c].to_numpy(dtype=float) for c in case_run.truth.columns}
    data = {}
    for label, run in _aligned_runs(case_run).items():
        distance, dimension = mahalanobis_distance(run, truth)
        if dimension:
            data[label] = (run.time, distance, dimension, mahalanobis_cutoff(dimension, CONFIDENCE))
    return data


def mahalanobis_figure(result: BenchResult, case_run: CaseRun) -> Figure | None:
    """M_k of every observer and its cut-off, log y-scale (Fig. 4).

    Each cut-off line carries ``gid = "cutoff:<label>"``.
    """
    data = mahalanobis_data(case_run)
    if not data:
        return None
    colours = observer_colours(result)
    styles = observer_linestyles(result)
    figure, (ax,) = _new_figure(1, row_height=4.0)
    start = min(float(time[0]) for time, *_ in data.values())
    _shade_adaptation_window(ax, result, start)
    floor = 1e-3 * min(cutoff for *_, cutoff in data.values())
    for label, (time, distance, dimension, cutoff) in data.items():
        share = _metric(case_run, label, "mahalanobis_outlier_share")
        share_text = f", {100 * share:.1f} % of steps above" if math.isfinite(share) else ""
        ax.plot(
            time,
            np.maximum(distance, floor),
            color=colours[label],
            linestyle=styles[label],
            linewidth=1.0,
            label=f"{label} (m = {dimension}{share_text})",
        )
        ax.axhline(
            cutoff,
            color=colours[label],
            linestyle="--",
            linewidth=1.2,
            gid=f"cutoff:{label}",
            label=rf"{label} cut-off $\sqrt{{\chi^2_{{{dimension},\,{CONFIDENCE:g}}}}}$"
            f" = {cutoff:.2f}",
        )
    ax.set_yscale("log")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("Mahalanobis distance M [-]")
    ax.grid(True, which="major", alpha=0.3)
    figure.legend(loc="outside lower center", ncols=2, fontsize=8)
    _title(figure, "Mahalanobis distance of the estimate from the truth", case_run, "Fig. 4")
    return figure


def stiffness_figure(result: BenchResult, case_run: CaseRun) -> Figure | None:
    """CF, CR estimates with ±3σ bands and the truth (Figs. 5, 10), [kN/rad]."""
    runs = {
        label: run
        for label, run in _aligned_runs(case_run).items()
        if signal_names.CORNERING_STIFFNESS_FRONT in run.state_names
        or signal_names.CORNERING_STIFFNESS_REAR in run.state_names
    }
    if not runs:
        return None
    colours = observer_colours(result)
    styles = observer_linestyles(result)
    time = case_run.truth[signal_names.TIME].to_numpy(dtype=float)
    figure, axes = _new_figure(2)
    for ax, (axle, (name, text)) in zip(axes, AXLES.items(), strict=True):
        symbol = "$C_F$" if axle == "front" else "$C_R$"
        shown = []
        truth = _column(case_run.truth, name)
        if truth is not None:
            ax.plot(
                time,
                truth / 1e3,
                color="black",
                linewidth=1.8,
                linestyle="--",
                label="truth (reference)",
            )
            shown.append(truth / 1e3)
        signals = _axle_signals(case_run, axle)
        instantaneous = (
            ()
            if signals is None
            else zip(
                (signals.secant_stiffness, signals.tangent_stiffness),
                (":", "-"),
                ("secant", "tangent"),
                strict=True,
            )
        )
        for column, style, kind in instantaneous:
            values = _column(case_run.truth, column)
            if values is not None:
                ax.plot(
                    time,
                    values / 1e3,
                    color="0.45",
                    linewidth=0.7,
                    linestyle=style,
                    label=f"truth, instantaneous {kind}",
                )
                shown.append(values / 1e3)
        for label, run in runs.items():
            estimate = _state(run, name)
            if estimate is None:
                continue
            band = 3.0 * _sigma(run, name)
            colour = colours[label]
            final = _metric(case_run, label, f"c{axle[0]}_final_error_pct")
            ax.fill_between(
                run.time,
                (estimate - band) / 1e3,
                (estimate + band) / 1e3,
                color=colour,
                alpha=0.18,
                linewidth=0,
                label=f"{label} ±3σ",
            )
            ax.plot(
                run.time,
                estimate / 1e3,
                color=colour,
                linestyle=styles[label],
                linewidth=1.3,
                label=f"{label} (final error {_format(final, 1)} %)",
            )
            shown.append(estimate / 1e3)
        limits = _limits(*shown)
        if limits is not None:
            ax.set_ylim(*limits)
        ax.set_ylabel(f"{text} axle {symbol} [kN/rad]")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize=8)
    axes[-1].set_xlabel("time [s]")
    _title(figure, "Axle cornering stiffness: estimates with ±3σ bands", case_run, "Figs. 5, 10")
    return figure


def measurements_figure(result: BenchResult, case_run: CaseRun) -> Figure | None:
    """Measured and filtered yaw rate and lateral acceleration, and the truth (Fig. 6)."""
    log = case_run.log
    measured_r = _column(log, signal_names.YAW_RATE)
    measured_ay = _column(log, signal_names.LATERAL_ACCELERATION)
    speed = _column(log, signal_names.SPEED)
    if measured_r is None or measured_ay is None or speed is None:
        return None
    log_time = log[signal_names.TIME].to_numpy(dtype=float)
    runs = {
        k: r
        for k, r in case_run.runs.items()
        if r.time.size == log_time.size and not _diverged(case_run, k)
    }
    colours = observer_colours(result)
    styles = observer_linestyles(result)
    figure, (r_ax, ay_ax) = _new_figure(2)
    r_ax.plot(log_time, np.degrees(measured_r), **MEASURED_STYLE, label="measured (gyro)")
    ay_ax.plot(log_time, measured_ay, **MEASURED_STYLE, label="measured (accelerometer)")
    time = case_run.truth[signal_names.TIME].to_numpy(dtype=float)
    truth_r = _column(case_run.truth, signal_names.YAW_RATE)
    truth_ay = _column(case_run.truth, signal_names.LATERAL_ACCELERATION)
    if truth_r is not None:
        r_ax.plot(time, np.degrees(truth_r), **TRUTH_STYLE)
    if truth_ay is not None:
        ay_ax.plot(time, truth_ay, **TRUTH_STYLE)
    for label, run in runs.items():
        r = _state(run, signal_names.YAW_RATE)
        beta_rate = _state(run, signal_names.SIDESLIP_RATE)
        if r is not None:
            r_ax.plot(
                run.time,
                np.degrees(r),
                color=colours[label],
                linestyle=styles[label],
                linewidth=1.1,
                label=f"{label} (filtered)",
            )
        if r is not None and beta_rate is not None:
            ay_ax.plot(
                run.time,
                speed * (beta_rate + r),
                color=colours[label],
                linestyle=styles[label],
                linewidth=1.1,
                label=f"{label}: u (β̇ + r)",
            )
    r_ax.set_ylabel("yaw rate r [deg/s]")
    ay_ax.set_ylabel("lateral acceleration $a_y$ [m/s²]")
    ay_ax.set_xlabel("time [s]")
    for ax in (r_ax, ay_ax):
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize=8, markerscale=3)
    _title(
        figure, "Measured against filtered yaw rate and lateral acceleration", case_run, "Fig. 6"
    )
    return figure


def path_figure(result: BenchResult, case_run: CaseRun) -> Figure | None:
    """Closed-loop cases: driven path, reference path, cones; equal aspect, then y stretched."""
    reference = getattr(case_run.maneuver, "reference_path", None)
    x = _column(case_run.truth, POSITION_X)
    y = _column(case_run.truth, POSITION_Y)
    if reference is None or x is None or y is None:
        return None
    cones = getattr(case_run.maneuver, "cones", None)
    cone_x = np.asarray(getattr(cones, "cone_x", ()), dtype=float)
    cone_y = np.asarray(getattr(cones, "cone_y", ()), dtype=float)
    x_low, x_high = float(np.min(x)) - 5.0, float(np.max(x)) + 5.0
    ref_x, ref_y = np.asarray(reference.x, dtype=float), np.asarray(reference.y, dtype=float)
    keep = (ref_x >= x_low) & (ref_x <= x_high)
    figure = Figure(figsize=(11.0, 5.6), layout="constrained")
    FigureCanvasAgg(figure)
    true_ax, stretched_ax = figure.subplots(2, 1, height_ratios=(1, 2.2))
    for ax in (true_ax, stretched_ax):
        ax.plot(
            ref_x[keep],
            ref_y[keep],
            color="tab:green",
            linestyle="--",
            linewidth=1.2,
            label="reference path",
        )
        ax.plot(x, y, color="black", linewidth=1.4, label="driven path (CG, truth)")
        if cone_x.size:
            ax.plot(
                cone_x,
                cone_y,
                linestyle="none",
                marker="^",
                markersize=5,
                color="tab:orange",
                markeredgecolor="0.2",
                markeredgewidth=0.5,
                label=f"cones ({getattr(cones, 'standard', 'course')})",
            )
        ax.set_xlim(x_low, x_high)
        ax.set_ylabel("y [m]")
        ax.grid(True, alpha=0.3)
    true_ax.set_aspect("equal", adjustable="box")
    true_ax.set_title("to scale (equal aspect)", fontsize=9)
    stretched_ax.set_title("lateral scale stretched", fontsize=9)
    stretched_ax.set_xlabel("x [m]")
    stretched_ax.legend(loc="best", fontsize=8)
    hits = case_run.cone_hits
    hits_text = f", cones hit: {hits:g}" if hits is not None and math.isfinite(hits) else ""
    _title(
        figure, f"Path (closed-loop {getattr(case_run.maneuver, 'kind', '')}{hits_text})", case_run
    )
    return figure


def tyre_curve_data(case_run: CaseRun) -> dict[str, tuple[np.ndarray, np.ndarray, float]]:
    """Per axle of a truth with tyre-level signals: (axle slip angle [rad], ΣF_y of its
    wheels [N], reference C [N/rad]), from the columns its truth model declares
    (:class:`~truthsim.models.base.AxleSignals`); C the truth's (constant) reference axle
    stiffness. Axles whose columns are missing are left out.
    """
    truth = case_run.truth
    data = {}
    for axle in AXLES:
        signals = _axle_signals(case_run, axle)
        if signals is None:
            continue
        forces = [_column(truth, c) for c in signals.wheel_lateral_forces]
        slip = _column(truth, signals.slip_angle)
        c = _column(truth, signals.reference_stiffness)
        if any(f is None for f in forces) or slip is None or c is None:
            continue
        data[axle] = (slip, np.sum(forces, axis=0), float(np.mean(c)))
    return data


def tyre_curves_figure(result: BenchResult, case_run: CaseRun) -> Figure | None:
    """ΣF_y against axle slip angle with the linear line −C α, front and rear (Fig. 9)."""
    data = tyre_curve_data(case_run)
    if not data:
        return None
    colours = observer_colours(result)
    figure, axes = _new_figure(1, len(data), width=11.0, row_height=4.2, sharex=False)
    for ax, (axle, (slip, force, stiffness)) in zip(axes, data.items(), strict=True):
        name = AXLES[axle][0]
        alpha_deg = np.degrees(slip)
        ax.plot(
            alpha_deg,
            force / 1e3,
            linestyle="none",
            marker=".",
            markersize=2.5,
            color="black",
            alpha=0.5,
            label=r"truth (Magic Formula), $\Sigma F_y$ of the axle",
        )
        reach = max(float(np.max(np.abs(slip))), 1e-4)
        line = np.linspace(-reach, reach, 3)
        ax.plot(
            np.degrees(line),
            -stiffness * line / 1e3,
            color="tab:green",
            linewidth=1.4,
            label=f"linear −C α, C = {stiffness / 1e3:.1f} kN/rad (reference)",
        )
        for label, run in _aligned_runs(case_run).items():
            estimate = _state(run, name)
            if estimate is None:
                continue
            final = float(estimate[-1])
            ax.plot(
                np.degrees(line),
                -final * line / 1e3,
                color=colours[label],
                linestyle="--",
                linewidth=1.1,
                label=f"{label} final −Ĉ α, Ĉ = {final / 1e3:.1f} kN/rad",
            )
        ax.axhline(0.0, color="0.6", linewidth=0.6)
        ax.axvline(0.0, color="0.6", linewidth=0.6)
        ax.set_xlabel(f"{axle} axle slip angle α [deg]")
        ax.set_ylabel(rf"{axle} axle lateral force $\Sigma F_y$ [kN]")
        ax.set_title(f"{axle} axle", fontsize=9)
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize=7, markerscale=3)
    _title(figure, "Lateral tyre characteristic of the axles", case_run, "Fig. 9")
    return figure


#: per-case figures: file-name part -> builder (result, case_run) -> Figure or None
CASE_FIGURES: dict[str, Callable[[BenchResult, CaseRun], Figure | None]] = {
    "sideslip": sideslip_figure,
    "mahalanobis": mahalanobis_figure,
    "stiffness": stiffness_figure,
    "measurements": measurements_figure,
    "path": path_figure,
    "tyre_curves": tyre_curves_figure,
}


# ---------------------------------------------------------------------------- suite level


def stiffness_sweep_figure(result: BenchResult) -> Figure | None:
    """CF, CR error [%] over time for every step-steer case (first seed), Fig. 8."""
    lines = []
    for case_run in first_seed_runs(result):
        if not isinstance(case_run.maneuver, StepSteer):
            continue
        for label, run in _aligned_runs(case_run).items():
            pair = []
            for name in (
                signal_names.CORNERING_STIFFNESS_FRONT,
                signal_names.CORNERING_STIFFNESS_REAR,
            ):
                estimate, truth = _state(run, name), _column(case_run.truth, name)
                pair.append(
                    None
                    if estimate is None or truth is None
                    else 100.0 * (estimate - truth) / truth
                )
            if any(p is not None for p in pair):
                lines.append((case_run, label, run.time, pair))
    if not lines:
        return None
    case_names = list(dict.fromkeys(case_run.case.name for case_run, *_ in lines))
    labels = list(dict.fromkeys(label for _, label, *_ in lines))
    truths = sorted({case_run.case.truth for case_run, *_ in lines})
    figure, axes = _new_figure(2, row_height=3.4)
    for i, (ax, symbol) in enumerate(zip(axes, ("$C_F$", "$C_R$"), strict=True)):
        ax.axhspan(
            -SETTLING_BAND_PCT,
            SETTLING_BAND_PCT,
            color="0.9",
            zorder=0,
            label=f"±{SETTLING_BAND_PCT:g} % settling band",
        )
        ax.axhline(0.0, color="black", linewidth=0.8)
        for case_run, label, time, pair in lines:
            if pair[i] is None:
                continue
            colour = _PALETTE[case_names.index(case_run.case.name) % len(_PALETTE)]
            style = _LINESTYLES[labels.index(label) % len(_LINESTYLES)]
            text = case_run.case.name if len(labels) == 1 else f"{case_run.case.name}, {label}"
            if len(truths) > 1:
                text += f" [{case_run.case.truth}]"
            ax.plot(time, pair[i], color=colour, linestyle=style, linewidth=1.2, label=text)
        ax.set_ylabel(f"{symbol} error (estimate − truth) [%]")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize=7)
    axes[-1].set_xlabel("time [s]")
    observers_text = ", ".join(labels)
    figure.suptitle(
        "Stiffness convergence across the step-steer cases  (cf. Reina & Messina 2019, Fig. 8)"
        f"\nsuite {result.suite.name} — truth: {', '.join(truths)} — {observers_text} — "
        "first seed",
        fontsize=10,
    )
    return figure


def mean_error_table(result: BenchResult) -> dict[str, list[tuple[str, str, str, float]]]:
    """Per metric of :data:`MEAN_ERROR_METRICS`: rows (case, observer, "ours"|"paper", value).

    Ours are means over the seeds; the paper's come from the cases' ``paper`` mappings. NaN
    values (a metric that does not apply) are left out.
    """
    frame = result.results_frame()
    names = list(MEAN_ERROR_METRICS)
    means = mean_over_seeds(frame)
    table: dict[str, list[tuple[str, str, str, float]]] = {m: [] for m in names}
    for case in result.suite.cases:
        for metric in names:
            for label in dict.fromkeys(o.label for o in result.suite.observers):
                if (case.name, label) in means.index:
                    value = float(means.loc[(case.name, label), metric])
                    if math.isfinite(value):
                        table[metric].append((case.name, label, "ours", value))
                paper = case.paper.get(label, {}).get(metric)
                if isinstance(paper, (int, float)) and math.isfinite(paper):
                    table[metric].append((case.name, label, "paper", float(paper)))
    return table


def mean_errors_figure(result: BenchResult) -> Figure | None:
    """Bar charts of the errors per case, ours beside the paper's where the suite has them:
    mean relative errors of r, β, CF, CR (the paper's Tables 2-3) and the RMSE of β and r
    (docs/results/paper.md). A panel whose values span more than :data:`LOG_SCALE_RATIO` is
    log-scaled."""
    table = mean_error_table(result)
    if not any(table.values()):
        return None
    colours = observer_colours(result)
    case_order = [c.name for c in result.suite.cases]
    width = max(12.0, 3 * (0.55 * len(case_order) + 1.0))
    figure, axes = _new_figure(2, 3, width=width, row_height=3.6, sharex=False)
    for ax, name in zip(axes, MEAN_ERROR_METRICS, strict=True):
        entry = METRICS_BY_NAME[name]
        title, unit = entry.description, entry.unit
        rows = table[name]
        ax.set_title(title, fontsize=9)
        ax.set_ylabel(f"{'mean relative error' if unit == '%' else 'RMSE'} [{unit}]")
        ax.grid(True, axis="y", alpha=0.3)
        if not rows:
            ax.text(0.5, 0.5, "no values", ha="center", va="center", transform=ax.transAxes)
            ax.set_xticks([])
            continue
        cases = [c for c in case_order if any(row[0] == c for row in rows)]
        order = list(colours)
        series = sorted(
            dict.fromkeys((row[1], row[2]) for row in rows),
            key=lambda item: (order.index(item[0]) if item[0] in order else len(order), item[1]),
        )
        bar = 0.8 / len(series)
        values = {(row[0], row[1], row[2]): row[3] for row in rows}
        for j, (label, source) in enumerate(series):
            positions, heights = [], []
            for i, case in enumerate(cases):
                if (case, label, source) in values:
                    positions.append(i - 0.4 + (j + 0.5) * bar)
                    heights.append(values[(case, label, source)])
            paper = source == "paper"
            bars = ax.bar(
                positions,
                heights,
                width=bar,
                color=colours.get(label, "0.5"),
                alpha=0.45 if paper else 0.9,
                hatch="//" if paper else None,
                edgecolor="0.25",
                linewidth=0.5,
                label=f"{label}, {'paper' if paper else 'ours'}",
            )
            ax.bar_label(bars, fmt="%.3g", fontsize=6, padding=2, rotation=90)
        positive = [row[3] for row in rows if row[3] > 0]
        if positive and max(positive) > LOG_SCALE_RATIO * min(positive):
            ax.set_yscale("log")
            ax.set_ylim(min(positive) / 2.0, max(positive) * 6.0)
            ax.set_ylabel(ax.get_ylabel() + ", log scale")
        elif positive:
            ax.set_ylim(0.0, max(positive) * 1.3)
        ax.set_xticks(range(len(cases)), cases, rotation=25, ha="right", fontsize=7)
    # one legend for all panels, below them, so that it covers no bar
    handles: dict[str, object] = {}
    for ax in axes:
        for handle, text in zip(*ax.get_legend_handles_labels(), strict=True):
            handles.setdefault(text, handle)
    if handles:
        figure.legend(list(handles.values()), list(handles), loc="outside lower center",
                      ncols=min(4, len(handles)), fontsize=7)  # fmt: skip
    seeds = sorted({case_run.seed for case_run in result.case_runs})
    figure.suptitle(
        "Errors per case, ours beside the paper's  (cf. Reina & Messina 2019, Tables 2-3)"
        f"\nsuite {result.suite.name} — ours: mean over seeds "
        f"{', '.join(map(str, seeds))} (after the {result.suite.adaptation_window:g} s "
        "adaptation window); paper: one simulation each (compare shape and order of magnitude)",
        fontsize=10,
    )
    return figure


#: lateral acceleration below which the paper finds the linear-tyre observer trustworthy [g]
LINEAR_REGIME_LIMIT_G = 0.4
REGIME_METRICS = ("beta_rmse_deg", "cf_final_error_pct", "cr_final_error_pct")


def regime_data(result: BenchResult) -> dict[str, tuple[np.ndarray, dict[str, np.ndarray]]]:
    """Per observer: (peak |a_y| [g] per case, sorted; metric name -> values), means over
    the seeds, from the results table."""
    means = mean_over_seeds(result.results_frame())
    data = {}
    for label in dict.fromkeys(means.index.get_level_values("observer")):
        rows = means.xs(label, level="observer").sort_values("peak_lateral_acceleration_g")
        data[label] = (
            rows["peak_lateral_acceleration_g"].to_numpy(),
            {name: rows[name].to_numpy() for name in REGIME_METRICS},
        )
    return data


def regime_figure(result: BenchResult) -> Figure | None:
    """Errors against the peak lateral acceleration of each case: where linear-tyre
    observers break down (docs/results/paper.md: trustworthy below about 0.4 g). Drawn for suites of
    three
    or more cases."""
    if len(result.suite.cases) < 3:
        return None
    colours = observer_colours(result)
    styles = observer_linestyles(result)
    figure, axes = _new_figure(len(REGIME_METRICS), row_height=2.6)
    for label, (peak, metrics) in regime_data(result).items():
        for ax, name in zip(axes, REGIME_METRICS, strict=True):
            if np.all(np.isnan(metrics[name])):
                continue
            ax.plot(peak, metrics[name], marker="o", linestyle=styles[label],
                    color=colours.get(label), label=label, lw=1.2)  # fmt: skip
    for ax, name in zip(axes, REGIME_METRICS, strict=True):
        ax.axvline(LINEAR_REGIME_LIMIT_G, color="0.4", ls="--", lw=0.9)
        ax.set_ylabel(METRICS_BY_NAME[name].header)
        ax.grid(True, alpha=0.3)
    axes[0].text(
        LINEAR_REGIME_LIMIT_G, 1.0, " 0.4 g: the paper's limit for the linear observer",
        transform=axes[0].get_xaxis_transform(), fontsize=7, va="top", color="0.3",
    )  # fmt: skip
    axes[0].legend(fontsize=7, loc="best")
    axes[-1].set_xlabel("peak lateral acceleration of the case [g]")
    figure.suptitle(
        f"Linear vs nonlinear tyre regime: errors against peak lateral acceleration\n"
        f"suite {result.suite.name} — means over seeds "
        f"{', '.join(map(str, sorted({c.seed for c in result.case_runs})))}",
        fontsize=10,
    )
    return figure


#: suite-level figures: file-name part -> builder (result) -> Figure or None
SUITE_FIGURES: dict[str, Callable[[BenchResult], Figure | None]] = {
    "stiffness_sweep": stiffness_sweep_figure,
    "mean_errors": mean_errors_figure,
    "regime": regime_figure,
}
