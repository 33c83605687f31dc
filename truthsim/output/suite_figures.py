"""The suite-level figures of a benchmark run (:mod:`truthsim.output.figures` lists them):
stiffness convergence over the step-steer cases, errors per case beside the paper's, errors
against the peak lateral acceleration; each a builder (result) ->
:class:`~matplotlib.figure.Figure` or None."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from maneuvers import StepSteer
from truthsim.core import signal_names
from truthsim.output.figure_helpers import (
    SETTLING_BAND_PCT,
    _aligned_runs,
    _column,
    _state,
    first_seed_runs,
    observer_colours,
    observer_linestyles,
)
from truthsim.output.plotting import LINESTYLES, PALETTE, new_axes
from truthsim.pipeline.metrics import METRICS_BY_NAME, mean_over_seeds

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from truthsim.pipeline.runner import BenchResult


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


def stiffness_sweep_figure(result: BenchResult) -> Figure | None:
    """CF, CR error [%] over time for every step-steer case (first seed), Fig. 8."""
    lines = []
    for case_run in first_seed_runs(result):
        if not isinstance(case_run.maneuver, StepSteer):
            continue
        for label, run in _aligned_runs(case_run).items():
            pair = []
            stiffness_names = (
                signal_names.CORNERING_STIFFNESS_FRONT, signal_names.CORNERING_STIFFNESS_REAR
            )  # fmt: skip
            for name in stiffness_names:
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
    figure, axes = new_axes(2, row_height=3.4)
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
            colour = PALETTE[case_names.index(case_run.case.name) % len(PALETTE)]
            style = LINESTYLES[labels.index(label) % len(LINESTYLES)]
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
    figure, axes = new_axes(2, 3, width=width, row_height=3.6, sharex=False)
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
    figure, axes = new_axes(len(REGIME_METRICS), row_height=2.6)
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
