"""Monte Carlo consistency of a filter: ANEES and ANIS over the seeds of one study point.

Bar-Shalom, Li & Kirubarajan, "Estimation with Applications to Tracking and Navigation"
(2001), §5.4.2 and §5.4.3: over N independent runs, at every step k

    ANEES_k = (1/N) Σ_i ε_ik,   ε_ik = (x̂_ik − x_ik)ᵀ P_ik⁻¹ (x̂_ik − x_ik)   (n_x states)
    ANIS_k  = (1/N) Σ_i ν_ikᵀ S_ik⁻¹ ν_ik                                     (n_z measurements)

For a consistent filter N·ANEES_k is χ² with N·n_x degrees of freedom (so ANEES_k is about
n_x, not 1: it is not divided by the state count), and ANEES_k lies in the two-sided 95 %
interval [χ²_{N n_x}(0.025), χ²_{N n_x}(0.975)] / N (and ANIS_k likewise with n_z) at 95 % of
the steps. The states are the observer's states the truth carries (as for the Mahalanobis
distance, :func:`truthsim.pipeline.metrics.mahalanobis_distance`); the steps are the scored
ones (after the adaptation window, where the filter made an update).

Two ANEES: over every state the truth carries (with the adaptive filters' stiffness
states, whose truth is the truth model's static reference stiffness — on the 7-DOF truth not
an instantaneous value, so this one also measures how far the stiffness estimate is from the
static value against its σ), and ``anees_vehicle`` over sideslip and yaw rate only (n = 2), the
states whose σ a user reads off the estimate.

Verdict per point: ``anees`` is the mean of ANEES_k over the scored steps and the point
*passes* when it lies inside the interval — a lenient test, since an average over correlated
steps varies less than one step does, so a filter whose covariance is too large or too small
by a constant factor fails it while a few excursions do not. ``anees_inside_share`` is the
share of steps whose ANEES_k is inside; about 0.95 for a consistent filter. A run that lost
control contributes the steps it has; each step's interval uses the runs present there.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from observers.base import ObserverRun
from truthsim.core import signal_names
from truthsim.pipeline.metrics import mahalanobis_distance

#: two-sided acceptance probability of the intervals
CONFIDENCE = 0.95
#: the vehicle states of the second ANEES (every observer estimates them; the truth of the
#: stiffness states is the truth model's static reference, not an instantaneous value)
VEHICLE_STATES = (signal_names.SIDESLIP, signal_names.YAW_RATE)


@dataclass(frozen=True)
class Consistency:
    """One observer at one point (module docstring), per step k: time [s]; anees over every
    state the truth carries (``state_count`` of them); anees_vehicle over sideslip and yaw
    rate; anis over the ``measurement_count`` measurements; runs present; scored (after the
    adaptation window)."""

    time: np.ndarray
    anees: np.ndarray
    anees_vehicle: np.ndarray
    anis: np.ndarray
    runs: np.ndarray
    scored: np.ndarray
    state_count: int
    measurement_count: int

    def series(self) -> np.ndarray:
        """(5, k): time, ANEES_k, ANEES_k of sideslip and yaw rate, ANIS_k, runs present."""
        return np.vstack([self.time, self.anees, self.anees_vehicle, self.anis, self.runs])

    def summary(self, prefix: str, values: np.ndarray, dimension: int) -> dict[str, float]:
        """{prefix, prefix_lower, prefix_upper, prefix_inside_share, prefix_pass}: the mean
        over the scored steps, its interval, the share of steps inside theirs, the verdict."""
        keys = [f"{prefix}{s}" for s in ("", "_lower", "_upper", "_inside_share", "_pass")]
        steps = self.scored & np.isfinite(values) & (self.runs > 0)
        if not dimension or not np.any(steps):
            return dict.fromkeys(keys, math.nan)
        lower, upper = chi2_interval(self.runs, dimension)
        inside = (values[steps] >= lower[steps]) & (values[steps] <= upper[steps])
        runs = int(np.max(self.runs[steps]))
        low, high = (float(v[0]) for v in chi2_interval(np.array([runs]), dimension))
        mean = float(np.mean(values[steps]))
        verdict = float(low <= mean <= high)
        return dict(zip(keys, (mean, low, high, float(np.mean(inside)), verdict), strict=True))

    def summaries(self) -> dict[str, float]:
        """The ANEES and ANIS verdicts (module docstring) as result columns."""
        return {
            "consistency_runs": float(np.max(self.runs)) if self.runs.size else 0.0,
            "nees_states": float(self.state_count),
            **self.summary("anees", self.anees, self.state_count),
            **self.summary("anees_vehicle", self.anees_vehicle, len(VEHICLE_STATES)),
            **self.summary("anis", self.anis, self.measurement_count),
        }


def chi2_interval(runs: np.ndarray, dimension: int) -> tuple[np.ndarray, np.ndarray]:
    """[χ²_{N m}((1−c)/2), χ²_{N m}((1+c)/2)] / N for each N of ``runs`` (NaN where N = 0)."""
    from scipy.stats import chi2

    runs = np.asarray(runs, float)
    with np.errstate(invalid="ignore", divide="ignore"):
        dof = np.where(runs > 0, runs * dimension, np.nan)
        lower = chi2.ppf((1.0 - CONFIDENCE) / 2.0, dof) / runs
        upper = chi2.ppf((1.0 + CONFIDENCE) / 2.0, dof) / runs
    return lower, upper


def monte_carlo_consistency(
    runs: Sequence[ObserverRun],
    truths: Sequence[dict[str, np.ndarray]],
    adaptation_window: float,
) -> Consistency:
    """ANEES_k and ANIS_k of one observer over the runs of one point (module docstring).
    truths: each run's truth columns by name, aligned with its samples. Runs may be shorter
    than the longest (a run that lost control); steps are aligned by index."""
    length = max(run.time.size for run in runs)
    nees = np.full((len(runs), length), np.nan)
    nees_vehicle = np.full((len(runs), length), np.nan)
    nis = np.full((len(runs), length), np.nan)
    state_count, measurement_count = 0, 0
    for i, (run, truth) in enumerate(zip(runs, truths, strict=True)):
        n = run.time.size
        distance, state_count = mahalanobis_distance(run, truth)
        nees[i, :n] = distance**2
        vehicle_truth = {name: truth[name] for name in VEHICLE_STATES if name in truth}
        distance, count = mahalanobis_distance(run, vehicle_truth)
        if count == len(VEHICLE_STATES):
            nees_vehicle[i, :n] = distance**2
        nis[i, :n] = run.normalised_innovation_squared()
        measurement_count = run.innovations.shape[1]
    time = max(runs, key=lambda run: run.time.size).time
    valid = np.isfinite(nees) & np.isfinite(nis)
    counts = valid.sum(axis=0)

    def average(values: np.ndarray) -> np.ndarray:
        with np.errstate(invalid="ignore"):
            total = np.where(valid, values, 0.0).sum(axis=0)
            return np.where(counts > 0, total / counts, np.nan)

    scored = time >= time[0] + adaptation_window
    return Consistency(
        time, average(nees), average(nees_vehicle), average(nis), counts, scored,
        state_count, measurement_count,
    )  # fmt: skip
