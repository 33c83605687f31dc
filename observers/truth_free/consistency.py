"""What an observer run says without any truth: NIS against its χ² band, excitation.

On a real log without a sideslip channel nothing can be scored, but the filter still tells
how well its model fits the measurements and when its parameters could be learned.

* NIS_k = ν_kᵀ S_k⁻¹ ν_k is χ²(p)-distributed (p = 2 measurements) when the model and its noise
  levels are right (Bar-Shalom, Li & Kirubarajan 2001, §5.4). Its mean over a window of N
  updates, times N, is then χ²(pN): the window mean lies inside
  [χ²_{pN, α/2} / N, χ²_{pN, 1-α/2} / N] with probability 1 − α (α = 0.05). The window is
  1 s. Successive NIS values are not independent on a real log, so the band is a yardstick,
  not a test.
* A segment is *inconsistent* where the 1-s mean NIS stays above the band's upper edge for
  more than 1 s: the innovations are larger than the filter's own covariance allows — the
  model (linear tyres, fixed noise levels) does not fit there.
* An observer without measurement updates (``learned-sideslip``) has no NIS: its band,
  shares and segments are NaN and empty.
* Excitation of a stiffness: the axle's slip angle from the estimates, α_F = δ − β − a r / u,
  α_R = −β + b r / u (docs/models/observers.md), is at least 0.5 deg in magnitude (below it the axle
  force is
  within the accelerometer's noise for the cars here and its stiffness cannot be told). For
  observers that estimate the stiffness, also the share of updates where its posterior
  variance fell: the measurement brought more information than the random walk added.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.special import gammaincinv

from observers.base import ObserverRun
from observers.model import SingleTrackParameters
from truthsim.core import signal_names

WINDOW = 1.0  # s
CONFIDENCE = 0.95
MIN_SEGMENT = 1.0  # s
EXCITATION_SLIP = math.radians(0.5)  # rad


@dataclass(frozen=True)
class Segment:
    """An inconsistent stretch: start, end [s], and its mean NIS [-]."""

    start: float
    end: float
    mean_nis: float

    @property
    def duration(self) -> float:
        return self.end - self.start


@dataclass(frozen=True)
class Consistency:
    """The no-truth summary of one run (module docstring).

    time [s], nis (NaN where not updated), nis_window_mean: the 1-s mean; band of a single
    NIS and of the window mean (lower, upper); share_in_band: updated samples whose NIS lies
    inside the single-sample band; share_window_above: share of the time the window mean is
    above its band; segments: inconsistent stretches; slip angles [rad] of both axles;
    excitation: axle -> share of the updated samples with |α| ≥ 0.5 deg; learning: stiffness
    state -> share of updates where its variance fell (observers that estimate it).
    """

    time: np.ndarray
    nis: np.ndarray
    nis_window_mean: np.ndarray
    single_band: tuple[float, float]
    window_band: tuple[float, float]
    share_in_band: float
    share_window_above: float
    segments: tuple[Segment, ...]
    slip_front: np.ndarray
    slip_rear: np.ndarray
    excitation: dict[str, float]
    learning: dict[str, float]
    measurements: int
    window_samples: int


def chi2_quantile(probability: float, dof: float) -> float:
    """The quantile of χ²(dof): x with P(χ² ≤ x) = probability, 2 P⁻¹(dof/2, probability)
    through the inverse regularised lower incomplete gamma function (the formula, and so the
    bits, of ``scipy.stats.chi2.ppf``, without importing scipy.stats, which takes about a
    second)."""
    return float(2.0 * gammaincinv(dof / 2, probability))


def nis_band(
    measurements: int, samples: int, confidence: float = CONFIDENCE
) -> tuple[float, float]:
    """Two-sided band of the mean of ``samples`` independent χ²(p) values (module docstring)."""
    alpha = 1.0 - confidence
    dof = measurements * samples
    return (
        chi2_quantile(alpha / 2, dof) / samples,
        chi2_quantile(1 - alpha / 2, dof) / samples,
    )


def window_mean(values: np.ndarray, samples: int) -> np.ndarray:
    """Centred moving mean over ``samples`` samples, ignoring NaN; NaN where fewer than half
    the window's samples have a value (also at both ends and on a log shorter than it)."""
    finite = np.isfinite(values)
    total = np.concatenate([[0.0], np.cumsum(np.where(finite, values, 0.0))])
    count = np.concatenate([[0], np.cumsum(finite)])
    index = np.arange(values.size)
    low = np.clip(index - samples // 2, 0, values.size)
    high = np.clip(index - samples // 2 + samples, 0, values.size)
    number = count[high] - count[low]
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = (total[high] - total[low]) / number
    return np.where(number > 0.5 * samples, mean, np.nan)


def consistency(
    run: ObserverRun, signals: np.ndarray, vehicle: SingleTrackParameters
) -> Consistency:
    """The no-truth summary of a run on the (n, 5) log signals it ran on."""
    time = run.time
    steps = np.diff(time)
    time_step = float(np.median(steps)) if steps.size else 0.01
    samples = max(2, int(round(WINDOW / time_step)))
    nis = run.normalised_innovation_squared()
    p = run.innovations.shape[1]
    updated = run.updated
    if p == 0:  # no measurement update (learned-sideslip): no NIS, no band
        single = band = (math.nan, math.nan)
        mean = np.full(time.size, np.nan)
        share_in_band = share_above = math.nan
        segments: tuple[Segment, ...] = ()
    else:
        single = nis_band(p, 1)
        band = nis_band(p, samples)
        mean = window_mean(nis, samples)
        share_in_band = (
            float(np.mean((nis[updated] >= single[0]) & (nis[updated] <= single[1])))
            if updated.any() else math.nan
        )  # fmt: skip
        above = np.isfinite(mean) & (mean > band[1])
        segments = _segments(time, above, mean, time_step)
        share_above = float(np.mean(above[updated])) if updated.any() else math.nan

    beta = run.states[:, run.state_names.index(signal_names.SIDESLIP)]
    if signal_names.YAW_RATE in run.state_names:
        yaw_rate = run.states[:, run.state_names.index(signal_names.YAW_RATE)]
    else:  # an observer that estimates only β: the slip angles take the measured yaw rate
        yaw_rate = signals[:, 3]
    steer, speed = signals[:, 1], signals[:, 2]
    safe_speed = np.maximum(speed, 0.1)
    slip_front = steer - beta - vehicle.cg_to_front_axle * yaw_rate / safe_speed
    slip_rear = -beta + vehicle.cg_to_rear_axle * yaw_rate / safe_speed
    excitation = {}
    for axle, slip in (("front", slip_front), ("rear", slip_rear)):
        excitation[axle] = (
            float(np.mean(np.abs(slip[updated]) >= EXCITATION_SLIP)) if updated.any() else math.nan
        )
    learning = {}
    for name in (signal_names.CORNERING_STIFFNESS_FRONT, signal_names.CORNERING_STIFFNESS_REAR):
        if name in run.state_names:
            i = run.state_names.index(name)
            variance = run.covariances[:, i, i]
            if variance.size > 1 and np.all(np.isfinite(variance)):
                fell = (variance[1:] < variance[:-1]) & updated[1:]
                learning[name] = float(fell.sum() / max(int(updated[1:].sum()), 1))
    return Consistency(
        time, nis, mean, single, band, share_in_band, share_above, segments,
        slip_front, slip_rear, excitation, learning, p, samples,
    )  # fmt: skip


def _segments(
    time: np.ndarray, above: np.ndarray, mean: np.ndarray, time_step: float
) -> tuple[Segment, ...]:
    edges = np.diff(np.concatenate([[0], above.astype(np.int8), [0]]))
    starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
    found = []
    for s, e in zip(starts, ends, strict=True):
        start, end = float(time[s]), float(time[e - 1]) + time_step
        if end - start > MIN_SEGMENT:
            found.append(Segment(start, end, float(np.nanmean(mean[s:e]))))
    return tuple(found)
