"""What ``truthsim tune`` minimises: one number per observer run (docs/guide/tuning.md).

Every objective is computed over the run's *scored* samples, those the metrics score
(:class:`truthsim.pipeline.metrics.RunContext`): at or after the adaptation window (1 s)
from the run's first sample, where the filter made a measurement update. With ν_k the
innovation and S_k its covariance at update k (p measurements), NIS_k = ν_kᵀ S_k⁻¹ ν_k:

* ``beta-rmse`` [deg]: the sideslip RMSE against the log's truth,
  sqrt(mean((β̂_k − β_k)²)), exactly the ``beta_rmse_deg`` result column. It needs a truth
  sideslip channel.
* ``innovation-likelihood`` [-]: the Gaussian negative log-likelihood of the innovations per
  update, without its constant,

      L = (1/N) Σ_k [ log det S_k + ν_kᵀ S_k⁻¹ ν_k ]

  (the "prediction error decomposition" of a state-space model's likelihood: Harvey,
  *Forecasting, Structural Time Series Models and the Kalman Filter*, 1989, §3.4; the
  full −log-likelihood is (N p log 2π + N L)/2, so minimising L is maximum likelihood).
  S_k is in SI units (rad/s, m/s²), so L is a log-likelihood density in those units; only
  differences of L mean anything. No truth is used.
* ``nis-consistency`` [-]: C = |log(mean_k NIS_k / p)|. A consistent filter has
  E[NIS] = p (χ²(p) distributed), so C = 0 there; C = log 2 when the mean NIS is twice (or
  half) its expectation. No truth is used. It only asks that S_k be the right size on
  average, so many settings reach C ≈ 0: it is a check, not a good tuning criterion alone.

A mean over a suite's runs (:mod:`truthsim.tuning.study`) is the plain mean of these.

With ``--horizon-s H`` the ``innovation-likelihood`` is computed, as above, on runs that get
the measurements of only every h-th sample (:func:`truthsim.tuning.horizon.horizon_cases`): each
update's ν and S are then the prediction h samples ahead and its covariance, and L is the
likelihood of the measurements H apart (docs/guide/tuning.md, "The prediction horizon").

Blocks (``--blocks K``): :func:`block_masks` cuts a run's scored samples into K contiguous
blocks; :func:`block_score` makes one number of the objective on each, their
:func:`mean_plus_spread` or their :func:`worst_regret` against the defaults' values.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np

from observers.base import ObserverRun
from truthsim.core import signal_names
from truthsim.core.checks import near_miss
from truthsim.errors import ConfigError
from truthsim.pipeline.metrics import MetricSettings, RunContext, rmse_deg


def _context(
    run: ObserverRun,
    truth: Mapping[str, np.ndarray],
    settings: MetricSettings,
    within: np.ndarray | None,
) -> RunContext:
    """The run's metric context, its scored samples restricted to ``within`` (a boolean
    mask over the run's samples: a block, :func:`block_masks`) when given."""
    context = RunContext(run, truth, settings)
    if within is not None:
        object.__setattr__(context, "scored", context.scored & within)
    return context


def beta_rmse(
    run: ObserverRun,
    truth: Mapping[str, np.ndarray],
    settings: MetricSettings,
    within: np.ndarray | None = None,
) -> float:
    """The β RMSE [deg] of the run's scored samples (``within`` them, if given) against
    ``truth[sideslip]``."""
    return rmse_deg(_context(run, truth, settings, within), signal_names.SIDESLIP)


def _scored_innovations(
    run: ObserverRun,
    truth: Mapping[str, np.ndarray],
    settings: MetricSettings,
    within: np.ndarray | None,
) -> tuple[np.ndarray, np.ndarray]:
    """(ν_k (N, p), S_k (N, p, p)) at the scored updates (``within``) with finite values."""
    scored = _context(run, truth, settings, within).scored
    innovations = run.innovations[scored]
    covariances = run.innovation_covariances[scored]
    finite = np.isfinite(innovations).all(axis=1) & np.isfinite(covariances).all(axis=(1, 2))
    return innovations[finite], covariances[finite]


def innovation_likelihood(
    run: ObserverRun,
    truth: Mapping[str, np.ndarray],
    settings: MetricSettings,
    within: np.ndarray | None = None,
) -> float:
    """L = mean_k [log det S_k + ν_kᵀ S_k⁻¹ ν_k] (module docstring); NaN without a scored
    update or where an S_k is not positive definite."""
    innovations, covariances = _scored_innovations(run, truth, settings, within)
    if not len(innovations):
        return math.nan
    sign, log_det = np.linalg.slogdet(covariances)
    if np.any(sign <= 0):
        return math.nan
    solved = np.linalg.solve(covariances, innovations[..., None])[..., 0]
    nis = np.einsum("ij,ij->i", innovations, solved)
    return float(np.mean(log_det + nis))


def nis_consistency(
    run: ObserverRun,
    truth: Mapping[str, np.ndarray],
    settings: MetricSettings,
    within: np.ndarray | None = None,
) -> float:
    """C = |log(mean NIS / p)| (module docstring); NaN without a scored update."""
    innovations, covariances = _scored_innovations(run, truth, settings, within)
    if not len(innovations):
        return math.nan
    solved = np.linalg.solve(covariances, innovations[..., None])[..., 0]
    mean_nis = float(np.mean(np.einsum("ij,ij->i", innovations, solved)))
    if not mean_nis > 0:
        return math.nan
    return abs(math.log(mean_nis / innovations.shape[1]))


@dataclass(frozen=True)
class Objective:
    """A tuning objective: its name, unit, whether it needs the sideslip truth, the function
    of (run, truth, metric settings[, within]) it is, and one line saying what it is."""

    name: str
    unit: str
    needs_truth: bool
    compute: Callable[..., float]
    description: str


OBJECTIVES: dict[str, Objective] = {
    o.name: o
    for o in (
        Objective("beta-rmse", "deg", True, beta_rmse, "β RMSE against the truth sideslip"),
        Objective(
            "innovation-likelihood",
            "-",
            False,
            innovation_likelihood,
            "mean of log det S + νᵀS⁻¹ν over the updates (no truth)",
        ),  # fmt: skip
        Objective(
            "nis-consistency",
            "-",
            False,
            nis_consistency,
            "|log(mean NIS / p)| over the updates (no truth)",
        ),  # fmt: skip
    )
}


def get_objective(name: str) -> Objective:
    """The objective called ``name``; ConfigError with a near miss otherwise."""
    if name not in OBJECTIVES:
        raise ConfigError(
            f"--objective {name!r}: unknown objective{near_miss(name, OBJECTIVES)}; "
            f"expected one of {', '.join(OBJECTIVES)}"
        )
    return OBJECTIVES[name]


def block_masks(
    run: ObserverRun, truth: Mapping[str, np.ndarray], settings: MetricSettings, blocks: int
) -> list[np.ndarray]:
    """The run's scored samples cut, in time order, into ``blocks`` contiguous blocks of
    equal count (the first ones one sample longer where it does not divide), each a boolean
    mask over the run's samples (docs/guide/tuning.md, "Blocks")."""
    scored = np.flatnonzero(RunContext(run, truth, settings).scored)
    masks = []
    for part in np.array_split(scored, blocks):
        mask = np.zeros(run.time.size, dtype=bool)
        mask[part] = True
        masks.append(mask)
    return masks


def mean_plus_spread(values: np.ndarray | list[float]) -> float:
    """J = mean_b J_b + std_b J_b (population standard deviation) of the per-block values
    J_b: the robust score of a trial over blocks (docs/guide/tuning.md, "Blocks"). NaN if a
    value is not finite."""
    values = np.asarray(values, dtype=float)
    if not values.size or not np.all(np.isfinite(values)):
        return math.nan
    return float(np.mean(values) + np.std(values))


def worst_regret(values: np.ndarray | list[float], baseline: np.ndarray | list[float]) -> float:
    """R = max_b (J_b − J_b⁰): the largest loss, over the blocks, against the baseline's
    per-block values J_b⁰ (the observer's defaults: docs/guide/tuning.md, "Blocks"). R ≤ 0
    means no worse than the defaults in every block; the defaults themselves score 0. Blocks
    where J_b⁰ is not finite (the defaults failed there) are left out; with none left, the
    mean of the J_b. NaN if a J_b is not finite."""
    values = np.asarray(values, dtype=float)
    baseline = np.asarray(baseline, dtype=float)
    if not values.size or not np.all(np.isfinite(values)):
        return math.nan
    known = np.isfinite(baseline)
    if not np.any(known):
        return float(np.mean(values))
    return float(np.max(values[known] - baseline[known]))


#: how a trial's per-block values make its score (``--block-score``)
BLOCK_SCORES = ("mean-spread", "worst-regret")


def block_values(
    objective: Objective,
    run: ObserverRun,
    truth: Mapping[str, np.ndarray],
    settings: MetricSettings,
    blocks: int,
) -> np.ndarray:
    """The objective on each of ``blocks`` contiguous blocks of the run (:func:`block_masks`)."""
    masks = block_masks(run, truth, settings, blocks)
    return np.array([objective.compute(run, truth, settings, m) for m in masks])


def block_score(
    objective: Objective,
    run: ObserverRun,
    truth: Mapping[str, np.ndarray],
    settings: MetricSettings,
    blocks: int = 1,
    baseline: np.ndarray | None = None,
) -> float:
    """The objective of one run: over all its scored samples (``blocks`` = 1); with more
    blocks, :func:`mean_plus_spread` of its per-block values, or :func:`worst_regret`
    against ``baseline`` (the defaults' per-block values) when that is given."""
    if blocks == 1:
        return objective.compute(run, truth, settings)
    values = block_values(objective, run, truth, settings, blocks)
    if baseline is not None:
        return worst_regret(values, baseline)
    return mean_plus_spread(values)
