"""What a study's results say: the regime map, the breakdown point, the tyre's own regime
bands, the mismatch matrix and the factor effects.

Regime map: each run's error against x = a_y,peak / (μ g), the measured peak over the road
friction (``peak_lateral_acceleration_per_friction``), in bins of width :data:`BIN_WIDTH` centred on
0, 0.1, 0.2, …; per bin the median and the 10-90 % band over every seed and every other factor.

Breakdown point of an observer: the x at which the bin median of its β RMSE first exceeds
the threshold (default 0.5 deg), linearly interpolated between the last bin below and the
first above — the lateral acceleration, relative to the road's grip, up to which its sideslip
estimate can be trusted. Bins with fewer than :data:`MIN_BIN_RUNS` runs are skipped. Its 95 %
confidence interval is the 2.5-97.5 % range over bootstrap resamples of the runs (Efron &
Tibshirani 1993, percentile method), with a fixed seed so the report is reproducible. NaN
when the median never exceeds the threshold in the tested range ("not reached").

Regime bands from the tyres: per axle, the friction utilisation |Fy| / (μ Fz) at which the
pure-slip lateral force falls 5 % and 20 % short of the linear Kyα·α (:func:`tyres.linear_range.
linear_range_limits`, at static load); in steady cornering an axle's utilisation is
a_y / (μ g), so these are band edges on the same x: linear below the first axle's 5 %,
nonlinear beyond its 20 %, transitional between.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd

from truthsim.models.base import TruthModel
from truthsim.study.design import Study
from truthsim.study.steering import magic_formula_tyres
from truthsim.vehicle import GRAVITY
from tyres.linear_range import linear_range_limits

#: width of the regime-map bins in a_y / (μ g)
BIN_WIDTH = 0.1
#: bins with fewer runs are left out of the medians and the breakdown point
MIN_BIN_RUNS = 3
#: the regime map's x column
REGIME_X = "peak_lateral_acceleration_per_friction"
#: a factor with more levels than this is binned in the main-effects table and plot
MAX_EFFECT_LEVELS = 12


@dataclass(frozen=True)
class RegimeBands:
    """Band edges in a_y / (μ g): linear below ``linear_limit`` (5 % departure of the first
    axle), nonlinear above ``nonlinear_limit`` (20 %); the axle that departs first."""

    linear_limit: float
    nonlinear_limit: float
    axle: str

    def band(self, x: float) -> str:
        if x < self.linear_limit:
            return "linear"
        return "transitional" if x < self.nonlinear_limit else "nonlinear"


def regime_bands(truth_model: TruthModel) -> RegimeBands | None:
    """The bands of the truth's tyres at static load (module docstring); None for a truth
    without Magic Formula tyres (a linear truth has no nonlinear regime)."""
    tyres = magic_formula_tyres(truth_model)
    if tyres is None:
        return None
    front, rear = tyres
    vehicle = truth_model.observer_parameters()
    weight = vehicle.mass * GRAVITY
    loads = {
        "front": weight * vehicle.cg_to_rear_axle / vehicle.wheelbase / 2.0,
        "rear": weight * vehicle.cg_to_front_axle / vehicle.wheelbase / 2.0,
    }
    limits = {
        axle: linear_range_limits(tyre, loads[axle], departures=(0.05, 0.20))
        for axle, tyre in (("front", front), ("rear", rear))
    }
    first = min(limits, key=lambda axle: limits[axle][0].utilisation)
    return RegimeBands(limits[first][0].utilisation, limits[first][1].utilisation, first)


def bin_centres(x: np.ndarray) -> np.ndarray:
    """The bin centre of each x (module docstring)."""
    return np.round(np.asarray(x, float) / BIN_WIDTH) * BIN_WIDTH


def binned(x: np.ndarray, y: np.ndarray) -> pd.DataFrame:
    """Per bin with at least :data:`MIN_BIN_RUNS` finite runs: centre, runs, median, p10, p90."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    keep = np.isfinite(x) & np.isfinite(y)
    frame = pd.DataFrame({"centre": bin_centres(x[keep]), "y": y[keep]})
    groups = frame.groupby("centre")["y"]
    table = pd.DataFrame(
        {
            "runs": groups.size(),
            "median": groups.median(),
            "p10": groups.quantile(0.10),
            "p90": groups.quantile(0.90),
        }
    ).reset_index()
    return table[table["runs"] >= MIN_BIN_RUNS].reset_index(drop=True)


def _bin_medians(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(bin centres, median of y) of the bins with at least :data:`MIN_BIN_RUNS` runs, x and
    y finite — numpy only, as the bootstrap calls it a thousand times per observer."""
    centres = bin_centres(x)
    order = np.lexsort((y, centres))
    centres, y = centres[order], y[order]
    starts = np.flatnonzero(np.r_[True, centres[1:] != centres[:-1]])
    counts = np.diff(np.r_[starts, centres.size])
    keep = counts >= MIN_BIN_RUNS
    starts, counts = starts[keep], counts[keep]
    lower = y[starts + (counts - 1) // 2]
    upper = y[starts + counts // 2]
    return centres[starts], 0.5 * (lower + upper)


def breakdown_point(x: np.ndarray, y: np.ndarray, threshold: float) -> float:
    """The x where the binned median of y first exceeds ``threshold`` (module docstring);
    the first bin's centre if it is already above, NaN if no bin is."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    keep = np.isfinite(x) & np.isfinite(y)
    centre, median = _bin_medians(x[keep], y[keep])
    above = np.flatnonzero(median > threshold)
    if not above.size:
        return math.nan
    i = int(above[0])
    if i == 0:
        return float(centre[0])
    fraction = (threshold - median[i - 1]) / (median[i] - median[i - 1])
    return float(centre[i - 1] + fraction * (centre[i] - centre[i - 1]))


@dataclass(frozen=True)
class Breakdown:
    """A breakdown point [a_y / (μ g)] with its 95 % bootstrap interval; runs used; share of
    resamples in which the threshold was reached."""

    point: float
    lower: float
    upper: float
    runs: int
    reached_share: float


def breakdown_with_interval(
    x: np.ndarray, y: np.ndarray, threshold: float, samples: int, seed: int = 0
) -> Breakdown:
    """:func:`breakdown_point` and its percentile-bootstrap 95 % interval over ``samples``
    resamples of the runs (module docstring)."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    keep = np.isfinite(x) & np.isfinite(y)
    x, y = x[keep], y[keep]
    point = breakdown_point(x, y, threshold)
    if x.size == 0:
        return Breakdown(math.nan, math.nan, math.nan, 0, math.nan)
    rng = np.random.default_rng(seed)
    values = np.array(
        [breakdown_point(x[idx], y[idx], threshold)
         for idx in rng.integers(0, x.size, size=(samples, x.size))]
    )  # fmt: skip
    reached = np.isfinite(values)
    if np.mean(reached) < 0.5:
        lower = upper = math.nan
    else:
        lower, upper = (float(v) for v in np.percentile(values[reached], [2.5, 97.5]))
    return Breakdown(point, lower, upper, int(x.size), float(np.mean(reached)))


def breakdown_table(
    results: pd.DataFrame,
    thresholds: tuple[float, ...],
    samples: int,
    by: str | None = "road_friction",
) -> pd.DataFrame:
    """Breakdown point per observer and threshold [deg] (and per level of ``by``, when the
    study varies it, highest first)."""
    rows = []
    ok = results[results["status"] == "ok"]
    varied = by is not None and by in ok and ok[by].nunique() > 1
    levels = sorted(ok[by].unique(), reverse=True) if varied else [None]
    for observer in results["observer"].unique():
        for threshold in thresholds:
            for level in levels:
                part = ok[ok["observer"] == observer]
                if level is not None:
                    part = part[part[by] == level]
                x = part[REGIME_X].to_numpy(float)
                result = breakdown_with_interval(
                    x, part["beta_rmse_deg"].to_numpy(float), threshold, samples
                )
                rows.append(
                    {
                        "observer": observer,
                        "threshold_deg": threshold,
                        **({by: level} if level is not None else {}),
                        "breakdown": result.point,
                        "lower": result.lower,
                        "upper": result.upper,
                        "runs": result.runs,
                        "reached_share": result.reached_share,
                        "max_tested": float(np.nanmax(x)) if x.size else math.nan,
                    }
                )
    return pd.DataFrame(rows)


def mismatch_matrix(
    results: pd.DataFrame, rows: str, columns: str, metric: str, observer: str | None
) -> pd.DataFrame:
    """Median of ``metric`` over the runs of each (rows level, columns level), for one
    observer (``None`` when ``rows`` or ``columns`` is ``observer`` itself)."""
    part = results[results["status"] == "ok"]
    if observer is not None:
        part = part[part["observer"] == observer]
    return part.pivot_table(index=rows, columns=columns, values=metric, aggfunc="median")


def main_effects(results: pd.DataFrame, factors: list[str], metric: str) -> pd.DataFrame:
    """Median of ``metric`` per observer and per level of each factor (a numeric factor with
    more than :data:`MAX_EFFECT_LEVELS` distinct values — a sampled range — is cut into 5
    quantile bins, labelled by their median to 3 significant digits)."""
    ok = results[results["status"] == "ok"]
    rows = []
    for factor in factors:
        values = ok[factor]
        if pd.api.types.is_numeric_dtype(values) and values.nunique() > MAX_EFFECT_LEVELS:
            bins = pd.qcut(values, 5, duplicates="drop")
            medians = values.groupby(bins, observed=True).transform("median")
            levels = medians.map(lambda v: float(f"{v:.3g}"))
        else:
            levels = values
        table = ok.groupby(["observer", levels.rename("level")])[metric].median()
        for (observer, level), value in table.items():
            rows.append({"factor": factor, "level": level, "observer": observer, metric: value})
    return pd.DataFrame(rows)


def mismatch_axes(study: Study) -> tuple[str, str, str] | None:
    """(rows, columns, metric) of the mismatch matrix: the study's choice, else its first two
    varied factors (or observer and the first varied factor) and β RMSE."""
    chosen = study.report.mismatch
    if chosen is not None:
        return chosen
    varied = [f for f in study.varied_factors() if f != "maneuver"]
    varied = varied or study.varied_factors()
    if len(varied) >= 2:
        return varied[0], varied[1], "beta_rmse_deg"
    if varied:
        return "observer", varied[0], "beta_rmse_deg"
    return None
