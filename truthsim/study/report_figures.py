"""The figures of a study's report (:mod:`truthsim.study.report_files`): the regime map, the
mismatch matrix, the main effects and ANEES over time, made and saved the one way of
:mod:`truthsim.output.plotting` (no pyplot, no global backend, atomic files)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pandas as pd

from truthsim.output.plotting import new_figure, save_figure
from truthsim.study.analysis import (
    REGIME_X,
    RegimeBands,
    binned,
    main_effects,
    mismatch_axes,
    mismatch_matrix,
)
from truthsim.study.execute import StudyResult
from truthsim.study.monte_carlo_consistency import chi2_interval

if TYPE_CHECKING:
    from matplotlib.figure import Figure

ROWS = (
    (("beta_rmse_deg",), "β RMSE [deg]"),
    (("yaw_rate_rmse_deg_s",), "r RMSE [deg/s]"),
    (("cf_mean_rel_error_pct", "cr_mean_rel_error_pct"), "stiffness mean rel. error [%]"),
)


def draw_all(
    result: StudyResult, breakdown: pd.DataFrame, bands: RegimeBands | None, folder: Path
) -> list[str]:
    """Draw every figure into ``folder``; returns the file names."""
    names = []
    ok = result.results[result.results["status"] == "ok"]
    if not ok.empty:
        names.append(_regime_map(result, ok, breakdown, bands, folder))
        axes = mismatch_axes(result.study)
        if axes is not None:
            names.append(_mismatch(result, *axes, folder))
        if result.study.varied_factors():
            names.append(_main_effects(result, folder))
    if result.series and not result.consistency.empty:
        names.append(_consistency(result, folder))
    return names


def _subplots(width: float, height: float, columns: int, rows: int = 1, **kwargs):
    """A figure (tight layout, as the study's figures always had) and its axes (rows,
    columns)."""
    figure = new_figure(width, height, layout="tight")
    return figure, figure.subplots(rows, columns, squeeze=False, **kwargs)


def _save(figure: Figure, folder: Path, name: str) -> str:
    save_figure(figure, folder / name)
    return name


def _regime_map(
    result: StudyResult,
    ok: pd.DataFrame,
    breakdown: pd.DataFrame,
    bands: RegimeBands | None,
    folder: Path,
) -> str:
    observers = list(dict.fromkeys(ok["observer"]))
    figure, axes = _subplots(3.6 * len(observers), 8.0, len(observers), len(ROWS), sharex=True)
    threshold = result.study.report.breakdown_beta_rmse_deg[0]
    for j, observer in enumerate(observers):
        part = ok[ok["observer"] == observer]
        for i, (metrics, label) in enumerate(ROWS):
            ax = axes[i, j]
            if bands is not None:
                ax.axvspan(bands.linear_limit, bands.nonlinear_limit, color="0.92", zorder=0)
                ax.axvspan(bands.nonlinear_limit, 1.3, color="0.82", zorder=0)
            if part[list(metrics)].isna().all().all():
                ax.text(0.5, 0.5, "not estimated", ha="center", va="center",
                        transform=ax.transAxes, fontsize=8, color="0.4")  # fmt: skip
            for metric, colour in zip(metrics, ("C0", "C1"), strict=False):
                values = part[metric].to_numpy(float)
                if metric.startswith("c"):
                    values = np.abs(values)
                table = binned(part[REGIME_X].to_numpy(float), values)
                if table.empty:
                    continue
                ax.plot(part[REGIME_X], values, ".", color=colour, alpha=0.15, ms=3)
                ax.fill_between(table["centre"], table["p10"], table["p90"], color=colour,
                                alpha=0.25, lw=0)  # fmt: skip
                ax.plot(
                    table["centre"],
                    table["median"],
                    "-o",
                    color=colour,
                    ms=3,
                    label=metric.split("_")[0].upper() if len(metrics) > 1 else "median",
                )
            if i == 0:
                ax.set_title(observer)
                ax.axhline(threshold, color="k", lw=0.8, ls=":")
                rows = breakdown[
                    (breakdown["observer"] == observer) & (breakdown["threshold_deg"] == threshold)
                ]
                for _, row in rows.iterrows():
                    if math.isfinite(row["breakdown"]):
                        ax.axvline(row["breakdown"], color="C3", lw=0.8, ls="--")
            if j == 0:
                ax.set_ylabel(label)
            if i == len(ROWS) - 1:
                ax.set_xlabel("a_y,peak / (μ g) [-]")
            if len(metrics) > 1 and j == 0:
                ax.legend(fontsize=7)
            ax.set_xlim(0.0, max(1.05, float(np.nanmax(ok[REGIME_X])) + 0.05))
            ax.grid(alpha=0.3)
    figure.suptitle(
        "Regime map: median and 10-90 % over seeds and factors; shaded: transitional and "
        "nonlinear tyre range; dashed: breakdown points",
        fontsize=9,
    )
    return _save(figure, folder, "regime_map.png")


def _mismatch(result: StudyResult, rows: str, columns: str, metric: str, folder: Path) -> str:
    observers = (
        [None] if "observer" in (rows, columns) else list(dict.fromkeys(result.results["observer"]))
    )
    figure, axes = _subplots(4.0 * len(observers), 3.6, len(observers))
    matrices = [mismatch_matrix(result.results, rows, columns, metric, o) for o in observers]
    values = np.concatenate([m.to_numpy(float).ravel() for m in matrices])
    low, high = np.nanmin(values), np.nanmax(values)  # one colour scale for every observer
    for ax, observer, matrix in zip(axes[0], observers, matrices, strict=True):
        image = ax.imshow(
            matrix.to_numpy(float), cmap="viridis", aspect="auto", vmin=low, vmax=high
        )
        ax.set_xticks(range(len(matrix.columns)), [str(c) for c in matrix.columns], fontsize=7)
        ax.set_yticks(range(len(matrix.index)), [str(i) for i in matrix.index], fontsize=7)
        ax.set_xlabel(columns)
        ax.set_ylabel(rows)
        for (r, c), value in np.ndenumerate(matrix.to_numpy(float)):
            if np.isfinite(value):
                colour = "k" if value > 0.5 * (low + high) else "w"
                ax.text(c, r, f"{value:.2g}", ha="center", va="center", fontsize=6, color=colour)
        ax.set_title(observer or metric, fontsize=9)
        figure.colorbar(image, ax=ax, shrink=0.8)
    figure.suptitle(f"Mismatch matrix: median {metric} (one colour scale)", fontsize=9)
    return _save(figure, folder, "mismatch.png")


def _main_effects(result: StudyResult, folder: Path) -> str:
    factors = result.study.varied_factors()
    effects = main_effects(result.results, factors, "beta_rmse_deg")
    figure, axes = _subplots(3.2 * len(factors), 3.2, len(factors), sharey=True)
    for ax, factor in zip(axes[0], factors, strict=True):
        part = effects[effects["factor"] == factor]
        for observer, lines in part.groupby("observer", sort=False):
            labels = [f"{v:g}" if isinstance(v, (int, float)) else str(v) for v in lines["level"]]
            ax.plot(labels, lines["beta_rmse_deg"], "-o", ms=3, label=observer)
        ax.set_xlabel(factor, fontsize=8)
        ax.tick_params(labelsize=7)
        ax.grid(alpha=0.3)
    axes[0, 0].set_ylabel("median β RMSE [deg]")
    axes[0, 0].legend(fontsize=7)
    figure.suptitle("Main effects on β RMSE", fontsize=9)
    return _save(figure, folder, "main_effects.png")


def _consistency(result: StudyResult, folder: Path) -> str:
    """ANEES_k of sideslip and yaw rate over time with its 95 % bounds, per observer, for the
    points with the lowest, middle and highest median a_y / (μ g)."""
    observers = list(dict.fromkeys(result.consistency["observer"]))
    picked = _picked_points(result)
    x = result.results.groupby("point")[REGIME_X].median()
    figure, axes = _subplots(3.8 * len(observers), 3.4, len(observers), sharey=True)
    for ax, observer in zip(axes[0], observers, strict=True):
        for k, point in enumerate(picked):
            series = result.series.get(point, {}).get(observer)
            if series is None:
                continue
            time, _, anees_vehicle, _, runs = series
            lower, upper = chi2_interval(runs, 2)
            colour = f"C{k}"
            label = f"{point} ({x[point]:.2f})" if point in x and np.isfinite(x[point]) else point
            ax.semilogy(time, anees_vehicle, color=colour, lw=0.8, label=label)
            ax.plot(time, lower, color=colour, lw=0.5, ls="--")
            ax.plot(time, upper, color=colour, lw=0.5, ls="--")
        ax.set_title(observer, fontsize=9)
        ax.set_xlabel("t [s]")
        ax.grid(alpha=0.3)
    axes[0, 0].set_ylabel("ANEES_k of β, r (dashed: 95 % χ² bounds)")
    axes[0, 0].legend(fontsize=7, title="point (a_y/μg)", title_fontsize=7)
    return _save(figure, folder, "consistency.png")


def _picked_points(result: StudyResult) -> list[str]:
    points = list(result.series)
    if REGIME_X in result.results:
        order = (
            result.results.groupby("point")[REGIME_X].median().dropna().sort_values().index.tolist()
        )
        points = order or points
    if len(points) <= 3:
        return points
    return [points[0], points[len(points) // 2], points[-1]]
