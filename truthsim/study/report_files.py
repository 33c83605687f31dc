"""A study's report files: results tables, ``study.md`` and the figures.

Written into the study's output folder beside its run store: staged, then moved in, each file
atomically (a reader never sees half a file; :func:`truthsim.output.files.output_folder`):

* ``results.csv`` (and ``results.parquet`` when pyarrow is installed — the extra ``parquet``):
  one row per point, observer and seed (:func:`truthsim.study.execute.results_frame`);
* ``consistency.csv``: one row per point and observer, ANEES / ANIS with their 95 % intervals
  and verdicts (:mod:`truthsim.study.monte_carlo_consistency`);
* ``breakdown.csv``: the breakdown point per observer and road friction with its interval;
* ``study.md``: the answer table, consistency, the mismatch matrix and the factor effects;
* ``figures/``: ``regime_map.png``, ``mismatch.png``, ``consistency.png``, ``main_effects.png``.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd

from truthsim.output.files import atomic_write, inside, output_folder, write_frame, write_text
from truthsim.study.analysis import (
    REGIME_X,
    RegimeBands,
    binned,
    breakdown_table,
    main_effects,
    mismatch_axes,
    mismatch_matrix,
    regime_bands,
)
from truthsim.study.design import Study
from truthsim.study.execute import StudyResult
from truthsim.study.run import point_truth_model, point_vehicle
from truthsim.study.store import STORE_FILES

REGIME_METRICS = (
    ("beta_rmse_deg", "β RMSE [deg]"),
    ("yaw_rate_rmse_deg_s", "r RMSE [deg/s]"),
    ("stiffness_error_pct", "|CF|, |CR| mean rel. error [%]"),
)


def study_bands(result: StudyResult) -> RegimeBands | None:
    """The regime bands of the study's truth with its first point's tyres."""
    study = result.study
    first = study.points()[0]
    vehicle = point_vehicle(study, first)
    return regime_bands(point_truth_model(study, first, vehicle))


def write_report(
    result: StudyResult, out: Path, *, figures: bool = True, force: bool = False
) -> list[str]:
    """Write every report file into the study folder ``out``, staged and moved in together
    (:func:`truthsim.output.files.output_folder`; the run store stays, and so do the figures
    when ``figures`` is False); returns the file names written. ``force``: replace files of
    the report's names that truthsim did not write (as for :func:`run_study`)."""
    study = result.study
    written = []
    keep = [*STORE_FILES, *([] if figures else ["figures/*"])]
    with output_folder(Path(out), kind="study", force=force, keep=keep) as staging:
        write_frame(result.results, inside(staging, "results.csv"))
        written.append("results.csv")
        try:
            import pyarrow  # noqa: F401
        except ImportError:
            pass
        else:
            frame = result.results
            texts = [c for c in frame.columns if not pd.api.types.is_numeric_dtype(frame[c])]
            parquet = frame.astype(dict.fromkeys(texts, "string"))  # NaN in a failed run's texts
            atomic_write(
                inside(staging, "results.parquet"), lambda p: parquet.to_parquet(p, index=False)
            )
            written.append("results.parquet")
        write_frame(result.consistency, inside(staging, "consistency.csv"))
        written.append("consistency.csv")
        bands = study_bands(result)
        breakdown = breakdown_table(
            result.results, study.report.breakdown_beta_rmse_deg, study.report.bootstrap_samples
        )
        write_frame(breakdown, inside(staging, "breakdown.csv"))
        written.append("breakdown.csv")
        write_text(study_markdown(result, breakdown, bands), inside(staging, "study.md"))
        written.append("study.md")
        if figures:
            from truthsim.study import report_figures

            folder = inside(staging, "figures")
            folder.mkdir()
            for name in report_figures.draw_all(result, breakdown, bands, folder):
                written.append(f"figures/{name}")
    return written


def _fmt(value: float, decimals: int = 2) -> str:
    return "–" if value is None or not math.isfinite(value) else f"{value:.{decimals}f}"


def _breakdown_cell(row: pd.Series) -> str:
    if not math.isfinite(row["breakdown"]):
        share = row["reached_share"]
        resampled = (
            f"; in {100 * share:.0f} % of resamples" if math.isfinite(share) and share else ""
        )
        return f"not reached (≤ {_fmt(row['max_tested'])} tested{resampled})"
    interval = (
        f" [{_fmt(row['lower'])}, {_fmt(row['upper'])}]" if math.isfinite(row["lower"]) else ""
    )
    return f"{_fmt(row['breakdown'])}{interval}"


def _body_disturbance_sentence(study: Study) -> str:
    """The study's body disturbance in words (:mod:`truthsim.pipeline.body_disturbance`), ""
    without one (``study.md`` then reads as before)."""
    disturbance = study.body_disturbance
    if disturbance is None:
        return ""
    return (
        f" Body disturbance in the truth: lateral force σ {disturbance.lateral_force_std_n:g} N,"
        f" τ {disturbance.lateral_force_time_s:g} s; yaw moment σ "
        f"{disturbance.yaw_moment_std_n_m:g} N m, τ {disturbance.yaw_moment_time_s:g} s."
    )


def study_markdown(result: StudyResult, breakdown: pd.DataFrame, bands: RegimeBands | None) -> str:
    """``study.md`` (module docstring)."""
    study, results = result.study, result.results
    thresholds = study.report.breakdown_beta_rmse_deg
    status = results.groupby(["status"]).size().to_dict()
    lost = (
        int(results["outcome"].astype(str).str.startswith("lost control").sum())
        if ("outcome" in results)
        else 0
    )
    runs = len(results) // max(1, len(study.observers))
    points = study.points()
    drawn = ""
    if study.design.kind != "grid" and len(points) < study.design.points:
        drawn = f" ({study.design.points} drawn, {len(points)} distinct)"
    lines = [
        f"# Study {study.name}",
        "",
        study.description,
        "",
        f"Truth `{study.truth}`, vehicle `{study.vehicle}`, design {study.design.kind}{drawn}: "
        f"{len(points)} points × {len(study.seeds)} seeds = {runs} truth runs, each "
        f"observed by {', '.join(f'`{o.label}`' for o in study.observers)}."
        + _body_disturbance_sentence(study),
        f"Run rows: {', '.join(f'{n} {s}' for s, n in sorted(status.items()))}; rows of runs "
        f"that lost control: {lost} (scored up to the loss).",
        f"This run: {result.ran} points in {result.seconds:.0f} s on {result.executor}"
        + (f"; {result.resumed} points were already stored." if result.resumed else "."),
        "",
        "## Up to which lateral acceleration, relative to the road's grip, can each observer be "
        "trusted?",
        "",
        "Breakdown point: the a_y,peak / (μ g) at which the median β RMSE (over seeds, speeds "
        f"and every other factor) first exceeds the threshold "
        f"({' and '.join(f'{t:g}' for t in thresholds)} deg), with its 95 % bootstrap "
        f"interval ({study.report.bootstrap_samples} resamples). In g: multiply by μ.",
        "",
    ]
    if not breakdown.empty:
        by = "road_friction" if "road_friction" in breakdown else None
        levels = list(dict.fromkeys(breakdown[by])) if by else [None]
        heads = [f"μ = {v:g}" for v in levels] if by else ["breakdown a_y/μg [95 % CI]"]
        lines.append("| observer | β RMSE threshold | " + " | ".join(heads) + " |")
        lines.append("|---|---|" + "---|" * len(levels))
        for (observer, threshold), part in breakdown.groupby(
            ["observer", "threshold_deg"], sort=False
        ):
            cells = [
                _breakdown_cell(part[part[by] == level].iloc[0] if by else part.iloc[0])
                for level in levels
            ]
            lines.append(f"| `{observer}` | {threshold:g} deg | " + " | ".join(cells) + " |")
    lines.append("")
    if bands is not None:
        lines += [
            f"The truth's tyres (static load, {bands.axle} axle first): linear below "
            f"a_y/μg = {bands.linear_limit:.2f} (lateral force 5 % short of Kyα·α), "
            f"transitional to {bands.nonlinear_limit:.2f} (20 % short), nonlinear beyond.",
            "",
        ]
    if (results["status"] == "ok").any():
        lines += _regime_table(results, bands)
        lines += _consistency_section(result, bands)
        lines += _mismatch_section(result)
        lines += _effects_section(result)
    else:
        reasons = results["reason"].value_counts().head(3)
        lines += [
            "**No run finished**, so there is nothing to score. Most common reasons "
            "(the `reason` column of results.csv):",
            "",
            *(f"- {count} × {reason}" for reason, count in reasons.items()),
            "",
        ]
    lines += [
        "## Files",
        "",
        "`results.csv` / `results.parquet` (one row per point, observer and seed), "
        "`consistency.csv`, `breakdown.csv`, `figures/` (regime map, mismatch matrix, ANEES "
        "over time, main effects). Re-running the same command resumes from `runs.sqlite`.",
        "",
    ]
    return "\n".join(lines)


def _regime_table(results: pd.DataFrame, bands: RegimeBands | None) -> list[str]:
    ok = results[results["status"] == "ok"]
    if ok.empty:
        return []
    lines = [
        "Median β RMSE [deg] (10-90 %) per a_y/μg bin:",
        "",
    ]
    observers = list(dict.fromkeys(ok["observer"]))
    tables = {
        o: binned(ok[ok["observer"] == o][REGIME_X], ok[ok["observer"] == o]["beta_rmse_deg"])
        for o in observers
    }
    centres = sorted({c for t in tables.values() for c in t["centre"]})
    header = "| a_y/μg |" + ("  band |" if bands else "") + "".join(f" `{o}` |" for o in observers)
    lines += [header, "|---|" + ("---|" if bands else "") + "---|" * len(observers)]
    for centre in centres:
        cells = []
        for o in observers:
            row = tables[o][tables[o]["centre"] == centre]
            cells.append(
                f"{row['median'].iloc[0]:.2f} ({row['p10'].iloc[0]:.2f}-{row['p90'].iloc[0]:.2f})"
                if len(row)
                else "–"
            )
        band = f" {bands.band(centre)} |" if bands else ""
        lines.append(f"| {centre:.1f} |{band} " + " | ".join(cells) + " |")
    return [*lines, ""]


def _consistency_section(result: StudyResult, bands: RegimeBands | None) -> list[str]:
    table = result.consistency
    if table.empty or "anees_pass" not in table:
        return []
    x = result.results.groupby("point")[REGIME_X].median()
    band = table["point"].map(x).map(bands.band) if bands is not None else None
    names = ("linear", "transitional", "nonlinear") if bands is not None else ()
    lines = [
        "## Is the covariance believable? Monte Carlo consistency (Bar-Shalom)",
        "",
        f"Per point, over its {len(result.study.seeds)} seeds: the ANEES and ANIS averaged over "
        "the scored steps, against their two-sided 95 % χ² interval. Share of points inside "
        "it: ANEES over sideslip and yaw rate (2 states), per tyre regime of the point; ANEES "
        "over every state the truth carries (with the stiffness, against the static "
        "reference); ANIS (needs no truth). Median ANEES in brackets (consistent: about the "
        "state count).",
        "",
        "| observer | " + "".join(f"β, r: {n} | " for n in names) + "β, r: all | all states "
        "| ANIS |",
        "|---|" + "---|" * (len(names) + 3),
    ]
    for observer, part in table.groupby("observer", sort=False):
        cells = []
        for name in names:
            inside = part[band[part.index] == name]
            cells.append(
                f"{_fmt(inside['anees_vehicle_pass'].mean())} "
                f"({_fmt(inside['anees_vehicle'].median(), 1)})"
                if len(inside)
                else "–"
            )
        cells.append(
            f"{_fmt(part['anees_vehicle_pass'].mean())} ({_fmt(part['anees_vehicle'].median(), 1)})"
        )
        cells.append(f"{_fmt(part['anees_pass'].mean())} ({_fmt(part['anees'].median(), 1)})")
        cells.append(f"{_fmt(part['anis_pass'].mean())} ({_fmt(part['anis'].median(), 1)})")
        lines.append(f"| `{observer}` | " + " | ".join(cells) + " |")
    lines.append("")
    return lines


def _mismatch_section(result: StudyResult) -> list[str]:
    axes = mismatch_axes(result.study)
    if axes is None:
        return []
    rows, columns, metric = axes
    lines = [f"## Mismatch matrix: median {metric} over {rows} × {columns}", ""]
    observers = (
        [None] if "observer" in (rows, columns) else list(dict.fromkeys(result.results["observer"]))
    )
    for observer in observers:
        matrix = mismatch_matrix(result.results, rows, columns, metric, observer)
        if observer is not None:
            lines.append(f"`{observer}`:")
            lines.append("")
        lines.append(f"| {rows} \\ {columns} | " + " | ".join(map(str, matrix.columns)) + " |")
        lines.append("|---|" + "---|" * len(matrix.columns))
        for level, values in matrix.iterrows():
            lines.append(f"| {level} | " + " | ".join(_fmt(v, 3) for v in values) + " |")
        lines.append("")
    return lines


def _effects_section(result: StudyResult) -> list[str]:
    factors = result.study.varied_factors()
    if not factors:
        return []
    effects = main_effects(result.results, factors, "beta_rmse_deg")
    lines = ["## Main effects on β RMSE (median over everything else) [deg]", ""]
    for factor, part in effects.groupby("factor", sort=False):
        table = part.pivot(index="level", columns="observer", values="beta_rmse_deg")
        lines.append(f"| {factor} | " + " | ".join(f"`{o}`" for o in table.columns) + " |")
        lines.append("|---|" + "---|" * len(table.columns))
        for level, values in table.iterrows():
            label = f"{level:g}" if isinstance(level, (float, np.floating)) else str(level)
            lines.append(f"| {label} | " + " | ".join(_fmt(v, 3) for v in values) + " |")
        lines.append("")
    return lines
