"""Writing a benchmark's outputs: results.csv, results.md, time series, figures, console table.

Every file is written to a temporary name in the output folder and renamed into place, so an
interrupted run never leaves a half-written file behind.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path

import pandas as pd

from observers.truth_free.divergence import DIVERGED
from truthsim.output.files import inside, write_frame, write_text
from truthsim.pipeline import metrics
from truthsim.pipeline.metrics import METRICS, mean_over_seeds
from truthsim.pipeline.runner import BenchResult
from truthsim.pipeline.sensors import log_with_reference

#: the metrics of the paper's Tables 2-3 (mean relative errors), in the paper's order
PAPER_TABLE_METRICS = (
    "yaw_rate_mean_rel_error_pct",
    "beta_mean_rel_error_pct",
    "cf_mean_rel_error_pct",
    "cr_mean_rel_error_pct",
)


def write_report(
    result: BenchResult,
    out: Path,
    figures: bool = True,
    on_figure: Callable[[str], None] | None = None,
) -> list[Path]:
    """Write every output of a benchmark into the folder ``out`` (which must exist and is
    normally a staging folder, :func:`~truthsim.output.files.output_folder`); returns the
    files written. Every path is checked to lie inside ``out``. on_figure: called before each
    figure (:func:`~truthsim.output.figures.write_figures`)."""
    from contextlib import nullcontext

    from truthsim.output.figures import collect_figures, start_figures

    # the figures are drawn in worker processes while the tables are written here
    drawing = start_figures(result, inside(out, "figures")) if figures else nullcontext()
    with drawing:
        written = _write_tables(result, out)
        if figures:
            written += collect_figures(drawing, on_figure)
    return written


def _write_tables(result: BenchResult, out: Path) -> list[Path]:
    """results.csv, results.md and the time series of :func:`write_report`."""
    written = []
    results = result.results_frame()
    write_frame(results, inside(out, "results.csv"))
    written.append(out / "results.csv")
    write_text(results_markdown(result, results), inside(out, "results.md"))
    written.append(out / "results.md")
    for case_run in result.case_runs:
        folder = ("timeseries", case_run.case.name, f"seed-{case_run.seed}")
        series = inside(out, *folder, "log_and_truth.csv")
        log = log_with_reference(case_run.log, case_run.truth, case_run.scoring_reference)
        write_frame(log, series)
        written.append(series)
        for label, run in case_run.runs.items():
            path = inside(out, *folder, f"{label}.csv")
            write_frame(run.columns(), path)
            written.append(path)
    return written


def _format(value: float, decimals: int) -> str:
    return (
        "—"
        if value is None or (isinstance(value, float) and math.isnan(value))
        else (f"{value:.{decimals}f}")
    )


def results_markdown(result: BenchResult, results: pd.DataFrame) -> str:
    """results.md: the table of every case and observer, then ours beside the paper's."""
    suite = result.suite
    seeds = sorted(set(results["seed"]))
    lines = [
        f"# truthsim benchmark: {suite.name}",
        "",
        suite.description,
        "",
        f"Vehicle `{result.vehicle.name}`; seeds {', '.join(map(str, seeds))}; metrics after a "
        f"{suite.adaptation_window:g} s adaptation window "
        "(definitions: `truthsim/pipeline/metrics.py`). "
        "Values are means over the seeds. — = does not apply (e.g. stiffness of `fixed-ekf`) "
        "or, for settling times, never settled within ±5 %.",
        "",
    ]
    lost = [run for run in result.case_runs if run.outcome.lost_control]
    for run in lost:
        lines.append(
            f"- warning: case `{run.case.name}`, seed {run.seed}: {run.outcome}; its metrics "
            "are computed on the truth up to there"
        )
    diverged = [
        (run, label, values["divergence"])
        for run in result.case_runs
        for label, values in run.metrics.items()
        if values.get("observer_status") == DIVERGED
    ]
    for run, label, where in diverged:
        lines.append(
            f"- warning: case `{run.case.name}`, seed {run.seed}: `{label}` {where}; its "
            "metrics are empty and the means below are over the other seeds"
        )
    if lost or diverged:
        lines.append("")
    lines += ["## All cases", ""]
    means = mean_over_seeds(results)
    truths = {c.name: c.truth for c in suite.cases}
    shown = [m for m in METRICS if m.in_markdown]
    header = ["case", "truth", "observer"] + [m.header for m in shown]
    lines.append("| " + " | ".join(header) + " |")
    lines.append("|" + "---|" * len(header))
    for (case, observer), row in means.iterrows():
        cells = [case, truths[case], observer]
        cells += [_format(row[m.name], m.decimals) for m in shown]
        lines.append("| " + " | ".join(cells) + " |")

    lines += _mean_error_tables(suite, means)

    paper_rows = []
    for case in suite.cases:
        for label, values in case.paper.items():
            for metric, paper_value in values.items():
                if (case.name, label) not in means.index:
                    continue
                ours = means.loc[(case.name, label)][metric]
                paper_rows.append((case.name, label, metric, ours, paper_value))
    if paper_rows:
        lines += [
            "",
            "## Beside the paper (Reina & Messina 2019)",
            "",
            "The paper's values are one simulation each with unpublished seeds and details; "
            "compare shape and order of magnitude.",
            "",
            "| case | observer | metric | ours | paper |",
            "|---|---|---|---|---|",
        ]
        for case, label, metric, ours, paper_value in paper_rows:
            lines.append(f"| {case} | {label} | {metric} | {_format(ours, 3)} | {paper_value:g} |")
    return "\n".join(lines) + "\n"


def _mean_error_tables(suite, means: pd.DataFrame) -> list[str]:
    """The paper's Tables 2-3 layout: mean relative errors [%] per case, ours (paper)."""
    lines: list[str] = []
    labels = [o.label for o in suite.observers]
    symbols = [metrics.metric(name).symbol for name in PAPER_TABLE_METRICS]
    for label in labels:
        cases = [
            c for c in suite.cases if any(m in c.paper.get(label, {}) for m in PAPER_TABLE_METRICS)
        ]
        if not cases:
            continue
        lines += [
            "",
            f"## Mean relative errors of `{label}` [%] — ours (paper), cf. the paper's Tables 2-3",
            "",
            "| case | " + " | ".join(symbols) + " |",
            "|---|" + "---|" * len(PAPER_TABLE_METRICS),
        ]
        for case in cases:
            paper = case.paper.get(label, {})
            cells = []
            for name in PAPER_TABLE_METRICS:
                ours = _format(means.loc[(case.name, label)][name], 2)
                cells.append(f"{ours} ({paper[name]:g})" if name in paper else ours)
            lines.append(f"| {case.name} | " + " | ".join(cells) + " |")
    return lines


def console_table(results: pd.DataFrame) -> str:
    """A compact fixed-width summary for the terminal (the metrics marked ``on_console``)."""
    means = mean_over_seeds(results)
    shown = [m for m in METRICS if m.on_console]
    headers = ["case", "observer"] + [m.header for m in shown]
    rows = [
        [case, observer] + [_format(row[m.name], m.decimals) for m in shown]
        for (case, observer), row in means.iterrows()
    ]
    widths = [max(len(str(x)) for x in col) for col in zip(headers, *rows, strict=True)]

    def line(cells: list[str]) -> str:
        padded = [
            cell.ljust(width) if i < 2 else cell.rjust(width)
            for i, (cell, width) in enumerate(zip(cells, widths, strict=True))
        ]
        return "  ".join(padded)

    out = [line(headers), "  ".join("-" * w for w in widths)]
    out += [line(r) for r in rows]
    return "\n".join(out)
