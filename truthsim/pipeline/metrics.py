"""Scores of an observer run against ground truth (docs/guide/suites.md; the paper's Tables 2-3),
and the
one table of the result columns.

Every column of ``results.csv`` after the four keys is declared once, in :data:`METRICS` —
its name, header, unit, what it means, the function that computes it, which observers it
applies to and how it is summarised over seeds. ``results.csv``, ``results.md``, the console
table, ``truthsim estimate`` and the figures all read this table. Adding a metric is one
entry at the end (published columns are never renamed or reordered; docs/guide/suites.md).

Definitions (k runs over the samples at or after the adaptation window, default 1 s, where
the filter made an update — the *scored* samples):

* RMSE of β [deg] and r [deg/s]: sqrt(mean((x̂_k − x_k)²)). A truth sample that is NaN (a
  real log's truth channel with holes) is left out of the RMSE, the mean relative error and
  the Mahalanobis share.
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
* stiffness against the secant: the mean relative error of CF, CR against the truth model's
  instantaneous secant axle stiffness (:class:`~truthsim.models.base.AxleSignals`) instead of
  its static reference value.

A metric that does not apply (no truth for it, a state the observer does not estimate) is NaN.
A run that diverged (:mod:`observers.truth_free.divergence`) is not scored: its row's
``observer_status``
is ``diverged``, ``divergence`` says where and why, and its observer metrics are NaN.
A run that lost control (the ``outcome`` column, :mod:`truthsim.pipeline.simulate`) is scored on
its truth up to the loss of control.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from observers.base import ObserverRun
from truthsim.core import signal_names
from truthsim.core.checks import near_miss, non_negative
from truthsim.errors import ConfigError
from truthsim.models.base import TruthSignals

#: columns that identify a row of results.csv, in order
RESULT_KEY_COLUMNS = ("suite", "case", "observer", "seed")


@dataclass(frozen=True)
class MetricSettings:
    """adaptation_window [s]; settling_band [-] (0.05 = ±5 %); confidence of the χ² cut-offs."""

    adaptation_window: float = 1.0
    settling_band: float = 0.05
    confidence: float = 0.99

    def __post_init__(self) -> None:
        non_negative("adaptation_window", self.adaptation_window, "s", error=ConfigError)
        if not 0 < self.settling_band < 1:
            raise ConfigError(f"settling_band = {self.settling_band!r}: expected 0 < band < 1")
        if not 0 < self.confidence < 1:
            raise ConfigError(f"confidence = {self.confidence!r}: expected 0 < confidence < 1")


@dataclass(frozen=True)
class RunContext:
    """What the result columns are computed from: one observer run on one (case, seed).

    run: the observer's estimates; truth: truth columns by name, aligned with ``run.time``;
    settings: the metric settings; signals: the truth model's declaration (None for a real
    log); case_values: the case's own columns (``truth``, ``observer_type``,
    ``peak_lateral_acceleration_g``, ``cone_hits``), filled by the runner.
    """

    run: ObserverRun
    truth: Mapping[str, np.ndarray]
    settings: MetricSettings = MetricSettings()
    signals: TruthSignals | None = None
    case_values: Mapping[str, float | str] = field(default_factory=dict)

    def __post_init__(self) -> None:
        for name, values in self.truth.items():
            if len(values) != self.run.time.size:
                raise ConfigError(
                    f"truth column {name!r} has {len(values)} samples, the run has "
                    f"{self.run.time.size}"
                )
        scored = (self.run.time >= self.run.time[0] + self.settings.adaptation_window) & (
            self.run.updated
        )
        object.__setattr__(self, "scored", scored)

    scored: np.ndarray = field(init=False, repr=False)

    def estimate_and_truth(
        self, state: str, truth_column: str | None = None
    ) -> tuple[np.ndarray, np.ndarray] | None:
        """(estimate of ``state``, truth of it — or of ``truth_column`` instead), or None when
        the observer does not estimate it, the truth lacks it or no sample is scored."""
        truth_column = truth_column or state
        if state not in self.run.state_names or truth_column not in self.truth:
            return None
        if not np.any(self.scored):
            return None
        estimate = self.run.states[:, self.run.state_names.index(state)]
        return estimate, np.asarray(self.truth[truth_column], float)


@dataclass(frozen=True)
class Metric:
    """One result column (module docstring).

    name: the column in results.csv; header: its heading in results.md and on the console;
    description: what it is, in words (figure titles); unit; decimals shown in tables;
    compute: RunContext -> value; applies_to: which observers get a value, in words;
    symbol: the quantity's symbol where a table of several metrics names only that (the
    paper's Tables 2-3 layout: r, β, CF, CR);
    summary: how values over seeds are combined (``"mean"``, or ``"first"`` for a label);
    kind: ``"observer"`` (needs only the run and the truth: also scored on a log by
    ``truthsim estimate``) or ``"case"`` (a property of the case, filled by the runner);
    in_markdown, on_console: shown in results.md's table / in the console summary.
    """

    name: str
    header: str
    description: str
    unit: str
    decimals: int
    compute: Callable[[RunContext], float | str]
    applies_to: str
    symbol: str = ""
    summary: str = "mean"
    kind: str = "observer"
    in_markdown: bool = True
    on_console: bool = False

    def __post_init__(self) -> None:
        if self.summary not in ("mean", "first"):
            raise ConfigError(f"metric {self.name}: summary = {self.summary!r}: mean or first")
        if self.kind not in ("observer", "case"):
            raise ConfigError(f"metric {self.name}: kind = {self.kind!r}: observer or case")


# ---------------------------------------------------------------------------- the maths


def rmse_deg(context: RunContext, state: str) -> float:
    """sqrt(mean((x̂ − x)²)) over the scored samples, rad -> deg (rad/s -> deg/s)."""
    pair = context.estimate_and_truth(state)
    if pair is None:
        return math.nan
    estimate, true = pair
    scored = context.scored & np.isfinite(true)  # a real log's truth may have holes
    if not np.any(scored):
        return math.nan
    error = estimate[scored] - true[scored]
    return math.degrees(1.0) * float(np.sqrt(np.mean(error**2)))


def mean_relative_error_pct(
    context: RunContext, state: str, truth_column: str | None = None
) -> float:
    """100 · mean|x̂ − x| / mean|x| over the scored samples; NaN where mean|x| = 0."""
    pair = context.estimate_and_truth(state, truth_column)
    if pair is None:
        return math.nan
    estimate, true = pair
    scored = context.scored & np.isfinite(true)
    if not np.any(scored):
        return math.nan
    mean_true = float(np.mean(np.abs(true[scored])))
    if not mean_true > 0:
        return math.nan
    return 100.0 * float(np.mean(np.abs(estimate[scored] - true[scored]))) / mean_true


def final_error_pct(context: RunContext, state: str) -> float:
    """100 · (x̂ − x)/x at the last sample (signed)."""
    pair = context.estimate_and_truth(state)
    if pair is None:
        return math.nan
    estimate, true = pair
    return 100.0 * (estimate[-1] - true[-1]) / true[-1]


def settling_time(time: np.ndarray, estimate: np.ndarray, true: np.ndarray, band: float) -> float:
    """Earliest time from which |estimate − true| ≤ band·|true| holds to the end [s]."""
    inside = np.abs(estimate - true) <= band * np.abs(true)
    if not inside[-1]:
        return math.nan
    outside = np.flatnonzero(~inside)
    return float(time[0] if outside.size == 0 else time[outside[-1] + 1])


def settling_time_s(context: RunContext, state: str) -> float:
    """:func:`settling_time` of ``state`` within the settings' band."""
    pair = context.estimate_and_truth(state)
    if pair is None:
        return math.nan
    return settling_time(context.run.time, *pair, context.settings.settling_band)


#: samples per block of the batched linear algebra
_CHUNK = 50_000


def mahalanobis_distance(
    run: ObserverRun, truth: Mapping[str, np.ndarray]
) -> tuple[np.ndarray, int]:
    """(M_k for every sample, m = number of states used); m = 0 and NaN if no truth."""
    used = [i for i, name in enumerate(run.state_names) if name in truth]
    if not used:
        return np.full(run.time.size, np.nan), 0
    error = run.states[:, used] - np.column_stack([truth[run.state_names[i]] for i in used])
    squared = np.empty(run.time.size)
    every_state = used == list(range(len(run.state_names)))
    for start in range(0, run.time.size, _CHUNK):  # bounded memory on hour-long logs
        rows = slice(start, start + _CHUNK)
        covariance = run.covariances[rows]
        if not every_state:
            covariance = covariance[:, used][:, :, used]
        solved = np.linalg.solve(covariance, error[rows, :, None])[..., 0]
        squared[rows] = np.einsum("ij,ij->i", error[rows], solved)
    return np.sqrt(squared), len(used)


def chi2_quantile(dimension: int, confidence: float = 0.99) -> float:
    """χ²_{m, confidence} (:func:`observers.truth_free.consistency.chi2_quantile`)."""
    from observers.truth_free.consistency import chi2_quantile as quantile

    return quantile(confidence, dimension)


def mahalanobis_cutoff(dimension: int, confidence: float = 0.99) -> float:
    """sqrt(χ²_{m, confidence})."""
    return float(np.sqrt(chi2_quantile(dimension, confidence)))


def nis_cutoff(dimension: int, confidence: float = 0.99) -> float:
    """χ²_{p, confidence}."""
    return chi2_quantile(dimension, confidence)


def mahalanobis_outlier_share(context: RunContext) -> float:
    """Share of scored steps whose M_k exceeds sqrt(χ²_{m,confidence})."""
    distance, dimension = mahalanobis_distance(context.run, context.truth)
    if not dimension or not np.any(context.scored):
        return math.nan
    used = [name for name in context.run.state_names if name in context.truth]
    with_truth = context.scored & np.all(
        [np.isfinite(np.asarray(context.truth[name], float)) for name in used], axis=0
    )
    if not np.any(with_truth):
        return math.nan
    distances = distance[with_truth]
    # no covariances (observers.estimators.many_logs) or broken
    if not np.all(np.isfinite(distances)):
        return math.nan
    cutoff = mahalanobis_cutoff(dimension, context.settings.confidence)
    return float(np.mean(distances > cutoff))


def nis_outlier_share(context: RunContext) -> float:
    """Share of scored steps whose NIS exceeds χ²_{p,confidence}; NaN for an observer without
    measurements (no innovations: ``learned-sideslip``)."""
    run = context.run
    if not np.any(context.scored) or run.innovations.shape[1] == 0:
        return math.nan
    nis = run.normalised_innovation_squared()[context.scored]
    cutoff = nis_cutoff(len(run.innovations[0]), context.settings.confidence)
    return float(np.mean(nis > cutoff))


def vs_secant_pct(context: RunContext, state: str) -> float:
    """Mean relative error of a stiffness state against the truth model's instantaneous
    secant stiffness of that axle; NaN when the model declares none."""
    if context.signals is None:
        return math.nan
    secant = context.signals.secant_stiffness(state)
    if secant is None:
        return math.nan
    return mean_relative_error_pct(context, state, truth_column=secant)


def _case_value(name: str) -> Callable[[RunContext], float | str]:
    def value(context: RunContext) -> float | str:
        return context.case_values.get(name, math.nan)

    return value


# ---------------------------------------------------------------------------- the table

_SIDESLIP, _YAW_RATE = signal_names.SIDESLIP, signal_names.YAW_RATE
_CF, _CR = signal_names.CORNERING_STIFFNESS_FRONT, signal_names.CORNERING_STIFFNESS_REAR
_WITH = "observers that estimate {}"

#: every result column after the keys, in the order of results.csv (module docstring)
METRICS: tuple[Metric, ...] = (
    Metric("beta_rmse_deg", "β RMSE [deg]", "RMSE of sideslip β", "deg", 3,
           lambda c: rmse_deg(c, _SIDESLIP), _WITH.format("sideslip"), on_console=True),
    Metric("yaw_rate_rmse_deg_s", "r RMSE [deg/s]", "RMSE of yaw rate r", "deg/s", 3,
           lambda c: rmse_deg(c, _YAW_RATE), _WITH.format("yaw rate"), on_console=True),
    Metric("beta_mean_rel_error_pct", "β err [%]", "mean relative error of sideslip β", "%", 2,
           lambda c: mean_relative_error_pct(c, _SIDESLIP), _WITH.format("sideslip"),
           on_console=True, symbol="β"),
    Metric("yaw_rate_mean_rel_error_pct", "r err [%]", "mean relative error of yaw rate r",
           "%", 2, lambda c: mean_relative_error_pct(c, _YAW_RATE), _WITH.format("yaw rate"),
           on_console=True, symbol="r"),
    Metric("cf_mean_rel_error_pct", "CF err [%]",
           "mean relative error of front stiffness $C_F$", "%", 2,
           lambda c: mean_relative_error_pct(c, _CF), _WITH.format("front stiffness"),
           on_console=True, symbol="CF"),
    Metric("cr_mean_rel_error_pct", "CR err [%]",
           "mean relative error of rear stiffness $C_R$", "%", 2,
           lambda c: mean_relative_error_pct(c, _CR), _WITH.format("rear stiffness"),
           on_console=True, symbol="CR"),
    Metric("cf_final_error_pct", "CF final [%]", "final error of front stiffness $C_F$", "%",
           2, lambda c: final_error_pct(c, _CF), _WITH.format("front stiffness"),
           on_console=True),
    Metric("cr_final_error_pct", "CR final [%]", "final error of rear stiffness $C_R$", "%",
           2, lambda c: final_error_pct(c, _CR), _WITH.format("rear stiffness"),
           on_console=True),
    Metric("cf_settling_time_s", "CF settle [s]", "settling time of front stiffness (±5 %)",
           "s", 2, lambda c: settling_time_s(c, _CF), _WITH.format("front stiffness")),
    Metric("cr_settling_time_s", "CR settle [s]", "settling time of rear stiffness (±5 %)",
           "s", 2, lambda c: settling_time_s(c, _CR), _WITH.format("rear stiffness")),
    Metric("mahalanobis_outlier_share", "Mahal. > cut",
           "share of steps with the Mahalanobis distance above its cut-off", "-", 3,
           mahalanobis_outlier_share, "observers with a state the truth carries"),
    Metric("nis_outlier_share", "NIS > cut", "share of steps with the NIS above its cut-off",
           "-", 3, nis_outlier_share, "every observer"),
    Metric("us_per_step", "µs/step", "cost per observer step", "µs", 1,
           lambda c: 1e6 * c.run.seconds_per_step, "every observer", on_console=True),
    Metric("truth", "truth", "the case's truth model", "-", 0, _case_value("truth"),
           "every observer", summary="first", kind="case", in_markdown=False),
    Metric("observer_type", "observer type", "the registered observer name", "-", 0,
           _case_value("observer_type"), "every observer", summary="first", kind="case",
           in_markdown=False),
    Metric("peak_lateral_acceleration_g", "peak a_y [g]",
           "peak |lateral acceleration| of the truth", "g", 2,
           _case_value("peak_lateral_acceleration_g"), "every observer (a case value)",
           kind="case", in_markdown=False),
    Metric("cone_hits", "cones hit", "cones hit on a course with cones", "-", 0,
           _case_value("cone_hits"), "every observer (a case value; NaN without cones)",
           kind="case", in_markdown=False),
    Metric("cf_mean_rel_error_vs_secant_pct", "CF err vs secant [%]",
           "mean relative error of $C_F$ against the secant axle stiffness", "%", 2,
           lambda c: vs_secant_pct(c, _CF),
           _WITH.format("front stiffness") + ", on a truth with tyre-level signals",
           in_markdown=False),
    Metric("cr_mean_rel_error_vs_secant_pct", "CR err vs secant [%]",
           "mean relative error of $C_R$ against the secant axle stiffness", "%", 2,
           lambda c: vs_secant_pct(c, _CR),
           _WITH.format("rear stiffness") + ", on a truth with tyre-level signals",
           in_markdown=False),
    Metric("truth_warnings", "truth warnings",
           "what the truth did beyond its model's range (pipeline/truth_checks.py)", "-", 0,
           _case_value("truth_warnings"), "every observer (a case value; empty: none)",
           summary="first", kind="case", in_markdown=False),
    Metric("road_friction", "road μ",
           "road friction: the scaling of the tyres' peak friction λμx, λμy (1 = tyre data)",
           "-", 2, _case_value("road_friction"), "every observer (a case value)",
           kind="case", in_markdown=False),
    Metric("peak_friction_utilisation", "peak friction use",
           "largest √(Fx² + Fy²) / (μ_peak Fz) of any wheel, μ_peak of the road-scaled tyre",
           "-", 2, _case_value("peak_friction_utilisation"),
           "every observer (a case value; NaN for a truth without friction-limited tyres)",
           kind="case", in_markdown=False),
    Metric("peak_lateral_acceleration_per_friction", "peak a_y / μ [g]",
           "peak |lateral acceleration| of the truth over the road friction", "g", 2,
           _case_value("peak_lateral_acceleration_per_friction"),
           "every observer (a case value)", kind="case", in_markdown=False),
    Metric("outcome", "outcome",
           "how the run ended: completed, or lost control at t (scored up to there)", "-", 0,
           _case_value("outcome"), "every observer (a case value)", summary="first",
           kind="case", in_markdown=False),
    Metric("observer_status", "observer status",
           "ok, or diverged (observers/truth_free/divergence.py): then this row's observer "
           "metrics are empty", "-", 0, _case_value("observer_status"),
           "every observer (set by the runner)",
           summary="first", kind="case", in_markdown=False),
    Metric("divergence", "divergence",
           "where and why the observer diverged: sample, time and rule (empty: ok)", "-", 0,
           _case_value("divergence"), "every observer (set by the runner)", summary="first",
           kind="case", in_markdown=False),
)  # fmt: skip

METRICS_BY_NAME: dict[str, Metric] = {metric.name: metric for metric in METRICS}
#: the columns of results.csv, in order
RESULT_COLUMNS: tuple[str, ...] = RESULT_KEY_COLUMNS + tuple(m.name for m in METRICS)
#: the metrics of an observer run alone (what ``truthsim estimate`` scores on a log)
OBSERVER_METRICS: tuple[Metric, ...] = tuple(m for m in METRICS if m.kind == "observer")


def metric(name: str) -> Metric:
    """The table entry of the column ``name``."""
    if name not in METRICS_BY_NAME:
        raise ConfigError(
            f"unknown metric {name!r}{near_miss(name, METRICS_BY_NAME)}; "
            f"known: {', '.join(METRICS_BY_NAME)}"
        )
    return METRICS_BY_NAME[name]


def result_values(context: RunContext, diverged: bool) -> dict[str, float | str]:
    """Every :data:`METRICS` column of one run, by name; a diverged run's observer metrics
    are NaN (empty in results.csv): a diverged run is not an estimate to score
    (:mod:`observers.truth_free.divergence`). Its case values are kept, ``observer_status`` and
    ``divergence`` among them."""
    return {
        m.name: (math.nan if diverged and m.kind == "observer" else m.compute(context))
        for m in METRICS
    }


def score(
    run: ObserverRun,
    truth: Mapping[str, np.ndarray],
    settings: MetricSettings = MetricSettings(),
    signals: TruthSignals | None = None,
) -> dict[str, float]:
    """Every observer metric of :data:`METRICS` for one run, by column name (NaN where one
    does not apply). ``truth`` maps state names (``"sideslip [rad]"`` …) to arrays aligned
    with ``run.time``; ``signals``: the truth model's declaration, for the secant scores."""
    context = RunContext(run, truth, settings, signals)
    return {m.name: m.compute(context) for m in OBSERVER_METRICS}


def mean_over_seeds(results: pd.DataFrame) -> pd.DataFrame:
    """The numeric result columns averaged over the seeds, one row per (case, observer) in
    the order they first appear (each metric's ``summary`` is ``"mean"``)."""
    numeric = [m.name for m in METRICS if m.summary == "mean" and m.name in results.columns]
    return results.groupby(["case", "observer"], sort=False)[numeric].mean()
