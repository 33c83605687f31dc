"""Writing a benchmark's outputs: results.csv, results.md, time series, figures, console table.

Every file is written to a temporary name in the output folder and renamed into place, so an
interrupted run never leaves a half-written file behind.
"""

from __future__ import annotations

import math
from pathlib import Path

import pandas as pd

from observers.log import TRUE_PREFIX
from truthsim.output.files import write_frame, write_text
from truthsim.pipeline.runner import RESULT_COLUMNS, BenchResult

#: metrics shown in results.md and on the console: column, header, decimals
SUMMARY_METRICS = (
    ("beta_rmse_deg", "β RMSE [deg]", 3),
    ("yaw_rate_rmse_deg_s", "r RMSE [deg/s]", 3),
    ("beta_mean_rel_error_pct", "β err [%]", 2),
    ("yaw_rate_mean_rel_error_pct", "r err [%]", 2),
    ("cf_mean_rel_error_pct", "CF err [%]", 2),
    ("cr_mean_rel_error_pct", "CR err [%]", 2),
    ("cf_final_error_pct", "CF final [%]", 2),
    ("cr_final_error_pct", "CR final [%]", 2),
    ("cf_settling_time_s", "CF settle [s]", 2),
    ("cr_settling_time_s", "CR settle [s]", 2),
    ("mahalanobis_outlier_share", "Mahal. > cut", 3),
    ("nis_outlier_share", "NIS > cut", 3),
    ("us_per_step", "µs/step", 1),
)
def write_report(result: BenchResult, out: Path, figures: bool = True) -> list[Path]:
    """Write every output of a benchmark into ``out``; returns the files written."""
    out.mkdir(parents=True, exist_ok=True)
    written = []
    results = result.results_frame()
    write_frame(results, out / "results.csv")
    written.append(out / "results.csv")
    write_text(results_markdown(result, results), out / "results.md")
    written.append(out / "results.md")
    for case_run in result.case_runs:
        folder = out / "timeseries" / case_run.case.name / f"seed-{case_run.seed}"
        combined = case_run.log.copy()
        for column in case_run.truth.columns:
            if column != "t [s]":
                combined[TRUE_PREFIX + column] = case_run.truth[column].to_numpy()
        write_frame(combined, folder / "log_and_truth.csv")
        written.append(folder / "log_and_truth.csv")
        for label, run in case_run.runs.items():
            write_frame(run.to_frame(), folder / f"{label}.csv")
            written.append(folder / f"{label}.csv")
    if figures:
        from truthsim.output.figures import write_figures

        written += write_figures(result, out / "figures")
    return written


def _mean_over_seeds(results: pd.DataFrame) -> pd.DataFrame:
    return results.groupby(["case", "observer"], sort=False)[list(RESULT_COLUMNS[4:])].mean()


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
        f"{suite.adaptation_window:g} s adaptation window (definitions: `observers/metrics.py`). "
        "Values are means over the seeds. — = does not apply (e.g. stiffness of `fixed-ekf`) "
        "or, for settling times, never settled within ±5 %.",
        "",
        "## All cases",
        "",
    ]
    means = _mean_over_seeds(results)
    truths = {c.name: c.truth for c in suite.cases}
    header = ["case", "truth", "observer"] + [h for _, h, _ in SUMMARY_METRICS]
    lines.append("| " + " | ".join(header) + " |")
    lines.append("|" + "---|" * len(header))
    for (case, observer), row in means.iterrows():
        cells = [case, truths[case], observer]
        cells += [_format(row[c], d) for c, _, d in SUMMARY_METRICS]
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
            "## Beside the paper (Reina & Messina 2019, SPEC §7)",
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


MEAN_ERROR_METRICS = (
    ("yaw_rate_mean_rel_error_pct", "r"),
    ("beta_mean_rel_error_pct", "β"),
    ("cf_mean_rel_error_pct", "CF"),
    ("cr_mean_rel_error_pct", "CR"),
)


def _mean_error_tables(suite, means: pd.DataFrame) -> list[str]:
    """The paper's Tables 2-3 layout: mean relative errors [%] per case, ours (paper)."""
    lines: list[str] = []
    labels = [o.label for o in suite.observers]
    for label in labels:
        cases = [
            c
            for c in suite.cases
            if any(m in c.paper.get(label, {}) for m, _ in MEAN_ERROR_METRICS)
        ]
        if not cases:
            continue
        lines += [
            "",
            f"## Mean relative errors of `{label}` [%] — ours (paper), cf. the paper's Tables 2-3",
            "",
            "| case | " + " | ".join(name for _, name in MEAN_ERROR_METRICS) + " |",
            "|---|" + "---|" * len(MEAN_ERROR_METRICS),
        ]
        for case in cases:
            paper = case.paper.get(label, {})
            cells = []
            for metric, _ in MEAN_ERROR_METRICS:
                ours = _format(means.loc[(case.name, label)][metric], 2)
                cells.append(f"{ours} ({paper[metric]:g})" if metric in paper else ours)
            lines.append(f"| {case.name} | " + " | ".join(cells) + " |")
    return lines


def console_table(results: pd.DataFrame) -> str:
    """A compact fixed-width summary for the terminal."""
    means = _mean_over_seeds(results)
    shown = SUMMARY_METRICS[:8] + (SUMMARY_METRICS[12],)
    headers = ["case", "observer"] + [h for _, h, _ in shown]
    rows = [
        [case, observer] + [_format(row[c], d) for c, _, d in shown]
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
