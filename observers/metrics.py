"""Scores of an observer run against ground truth (SPEC §6; the paper's Tables 2-3).

Definitions (k runs over the samples at or after the adaptation window, default 1 s, where
the filter made an update):

* RMSE of β [deg] and r [deg/s]: sqrt(mean((x̂_k − x_k)²)).
* mean relative error [%]: 100 · mean|x̂_k − x_k| / mean|x_k| — a ratio of means, so it
  stays finite where the truth crosses zero (the paper does not publish its definition).
* final error [%]: signed, 100 · (x̂ − x)/x at the last sample (negative = underestimate).
* settling time [s]: the earliest time from which |x̂ − x| ≤ 5 % of |x| holds to the end of
  the run (over all samples); NaN when the last sample is outside the band.
* Mahalanobis distance M_k = sqrt(e_kᵀ P_k⁻¹ e_k), e_k = x̂_k − x_k, over the observer's states
  that the truth carries; cut-off sqrt(χ²_{m,0.99}); the share of steps above it (> 1 %:
  the filter is inconsistent).
* NIS_k = ν_kᵀ S_k⁻¹ ν_k against χ²_{p,0.99}: needs no truth, so it also scores real logs.
* cost: wall-clock µs per observer step, measured by :meth:`Observer.run`.

A metric that does not apply (no truth for it, a state the observer does not estimate) is NaN.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from scipy.stats import chi2

from observers import log as cols
from observers.base import ObserverRun

#: the metric names, in the order of the published results.csv columns (after the keys)
METRIC_NAMES = (
    "beta_rmse_deg",
    "yaw_rate_rmse_deg_s",
    "beta_mean_rel_error_pct",
    "yaw_rate_mean_rel_error_pct",
    "cf_mean_rel_error_pct",
    "cr_mean_rel_error_pct",
    "cf_final_error_pct",
    "cr_final_error_pct",
    "cf_settling_time_s",
    "cr_settling_time_s",
    "mahalanobis_outlier_share",
    "nis_outlier_share",
    "us_per_step",
)


@dataclass(frozen=True)
class MetricSettings:
    """adaptation_window [s]; settling_band [-] (0.05 = ±5 %); confidence of the χ² cut-offs."""

    adaptation_window: float = 1.0
    settling_band: float = 0.05
    confidence: float = 0.99

    def __post_init__(self) -> None:
        if not (math.isfinite(self.adaptation_window) and self.adaptation_window >= 0):
            raise ValueError(
                f"adaptation_window = {self.adaptation_window!r}: expected a number >= 0 [s]"
            )
        if not 0 < self.settling_band < 1:
            raise ValueError(f"settling_band = {self.settling_band!r}: expected 0 < band < 1")
        if not 0 < self.confidence < 1:
            raise ValueError(f"confidence = {self.confidence!r}: expected 0 < confidence < 1")


def mahalanobis_distance(
    run: ObserverRun, truth: Mapping[str, np.ndarray]
) -> tuple[np.ndarray, int]:
    """(M_k for every sample, m = number of states used); m = 0 and NaN if no truth."""
    used = [i for i, name in enumerate(run.state_names) if name in truth]
    if not used:
        return np.full(run.time.size, np.nan), 0
    error = run.states[:, used] - np.column_stack([truth[run.state_names[i]] for i in used])
    covariance = run.covariances[:, used][:, :, used]
    solved = np.linalg.solve(covariance, error[..., None])[..., 0]
    return np.sqrt(np.einsum("ij,ij->i", error, solved)), len(used)


def mahalanobis_cutoff(dimension: int, confidence: float = 0.99) -> float:
    """sqrt(χ²_{m, confidence})."""
    return float(np.sqrt(chi2.ppf(confidence, dimension)))


def nis_cutoff(dimension: int, confidence: float = 0.99) -> float:
    """χ²_{p, confidence}."""
    return float(chi2.ppf(confidence, dimension))


def score(
    run: ObserverRun,
    truth: Mapping[str, np.ndarray],
    settings: MetricSettings = MetricSettings(),
) -> dict[str, float]:
    """All metrics of :data:`METRIC_NAMES` for one run (NaN where one does not apply).

    ``truth`` maps state names (``"sideslip [rad]"`` …) to arrays aligned with ``run.time``.
    """
    for name, values in truth.items():
        if len(values) != run.time.size:
            raise ValueError(
                f"truth column {name!r} has {len(values)} samples, the run has {run.time.size}"
            )
    scored = (run.time >= run.time[0] + settings.adaptation_window) & run.updated
    result = dict.fromkeys(METRIC_NAMES, math.nan)

    def error_of(state: str) -> tuple[np.ndarray, np.ndarray] | None:
        if state not in run.state_names or state not in truth:
            return None
        return run.states[:, run.state_names.index(state)], np.asarray(truth[state], float)

    for state, prefix, scale in (
        (cols.SIDESLIP, "beta", math.degrees(1.0)),
        (cols.YAW_RATE, "yaw_rate", math.degrees(1.0)),
        (cols.CORNERING_STIFFNESS_FRONT, "cf", 1.0),
        (cols.CORNERING_STIFFNESS_REAR, "cr", 1.0),
    ):
        pair = error_of(state)
        if pair is None or not np.any(scored):
            continue
        estimate, true = pair
        error = estimate[scored] - true[scored]
        if prefix in ("beta", "yaw_rate"):
            unit = "deg" if prefix == "beta" else "deg_s"
            result[f"{prefix}_rmse_{unit}"] = scale * float(np.sqrt(np.mean(error**2)))
        mean_true = float(np.mean(np.abs(true[scored])))
        if mean_true > 0:
            result[f"{prefix}_mean_rel_error_pct"] = (
                100.0 * float(np.mean(np.abs(error))) / mean_true
            )
        if prefix in ("cf", "cr"):
            result[f"{prefix}_final_error_pct"] = 100.0 * (estimate[-1] - true[-1]) / true[-1]
            result[f"{prefix}_settling_time_s"] = settling_time(
                run.time, estimate, true, settings.settling_band
            )

    distance, dimension = mahalanobis_distance(run, truth)
    if dimension and np.any(scored):
        cutoff = mahalanobis_cutoff(dimension, settings.confidence)
        distances = distance[scored]
        if np.all(np.isfinite(distances)):  # NaN: no covariances (observers.batch) or broken
            result["mahalanobis_outlier_share"] = float(np.mean(distances > cutoff))
    if np.any(scored):
        nis = run.normalised_innovation_squared()[scored]
        cutoff = nis_cutoff(len(run.innovations[0]), settings.confidence)
        result["nis_outlier_share"] = float(np.mean(nis > cutoff))
    result["us_per_step"] = 1e6 * run.seconds_per_step
    return result


def settling_time(time: np.ndarray, estimate: np.ndarray, true: np.ndarray, band: float) -> float:
    """Earliest time from which |estimate − true| ≤ band·|true| holds to the end [s]."""
    inside = np.abs(estimate - true) <= band * np.abs(true)
    if not inside[-1]:
        return math.nan
    outside = np.flatnonzero(~inside)
    return float(time[0] if outside.size == 0 else time[outside[-1] + 1])
