"""Plausibility of a simulated truth: what a run did that its model or its inputs cannot
stand for, said in words instead of passed on silently.

* A linear-tyre truth (its :attr:`~truthsim.models.base.TruthModel.max_lateral_acceleration`
  is set, 1 g for the single-track models) driven beyond that: no real tyre gives 1 g and
  more with forces proportional to slip, so the run's numbers describe no car.
* A steering trace recorded finer than the truth's sample grid with content above that
  grid's Nyquist frequency f_N = f_s / 2 (more than :data:`ALIASED_SHARE` of its variance,
  from the trace's spectrum on its own median interval): the truth takes the trace at the
  grid's instants, so that content is aliased to a lower frequency or lost (Shannon: a
  signal sampled at f_s is determined only up to f_s / 2) — a 1 kHz trace of a 100 Hz
  steering robot's vibration is point-sampled on the 100 Hz grid. Low-pass it below f_N or
  raise ``sample_rate_hz``.
* A speed the truth could not hold: its speed stayed more than
  :data:`SPEED_GAP_LIMIT` (and 5 %) off the manoeuvre's target for more than
  :data:`SPEED_GAP_TIME` (e.g. a steering trace that brakes harder than the speed hold can).

:func:`truth_warnings` returns the sentences; the runner puts them in the ``truth_warnings``
column of results.csv and the CLI prints them.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from maneuvers import Maneuver, SteeringTrace
from truthsim.core import signal_names
from truthsim.models.base import TARGET_SPEED, TruthModel
from truthsim.vehicle import GRAVITY

#: a speed gap [m/s] (and 5 % of the target) held for longer than SPEED_GAP_TIME [s] is
#: reported
SPEED_GAP_LIMIT = 0.5
SPEED_GAP_SHARE = 0.05
SPEED_GAP_TIME = 1.0
#: share of a steering trace's variance above the truth's Nyquist frequency that is reported
ALIASED_SHARE = 0.01


def truth_warnings(
    truth_model: TruthModel, truth: pd.DataFrame, maneuver: Maneuver | None = None
) -> list[str]:
    """Sentences on what the run did beyond its model's range, and on a steering trace
    (``maneuver``) finer than the truth's sample grid (module docstring)."""
    warnings = []
    time = truth[signal_names.TIME].to_numpy(dtype=float)
    if isinstance(maneuver, SteeringTrace) and time.size > 1:
        warning = aliasing_warning(maneuver, float(np.median(np.diff(time))))
        if warning:
            warnings.append(warning)
    limit = truth_model.max_lateral_acceleration
    if limit is not None:
        lateral = np.abs(truth[signal_names.LATERAL_ACCELERATION].to_numpy(dtype=float))
        beyond = np.flatnonzero(lateral > limit)
        if beyond.size:
            warnings.append(
                f"{truth_model.name} reached {lateral.max() / GRAVITY:.2f} g (above "
                f"{limit / GRAVITY:g} g from t = {time[beyond[0]]:.2f} s): beyond any real "
                "tyre's range for a linear tyre model; use two-track-7dof"
            )
    if TARGET_SPEED in truth:
        target = truth[TARGET_SPEED].to_numpy(dtype=float)
        speed = truth[signal_names.SPEED].to_numpy(dtype=float)
        gap = speed - target
        off = np.abs(gap) > np.maximum(SPEED_GAP_LIMIT, SPEED_GAP_SHARE * np.abs(target))
        start = _first_run_longer_than(time, off, SPEED_GAP_TIME)
        if start is not None:
            worst = int(np.argmax(np.abs(gap)))
            warnings.append(
                f"{truth_model.name} could not follow the target speed from t = "
                f"{time[start]:.2f} s: {abs(gap[worst]):.2f} m/s "
                f"{'above' if gap[worst] > 0 else 'below'} it at t = {time[worst]:.2f} s "
                f"(speed {speed[worst]:.2f} m/s, target {target[worst]:.2f} m/s)"
            )
    return warnings


def share_above(time: np.ndarray, values: np.ndarray, frequency: float) -> float:
    """The share of the variance of ``values`` (sampled at ``time`` [s]) above ``frequency``
    [Hz]: from the one-sided power spectrum of the samples put on their median interval
    (linear interpolation), the mean removed; 0 when that interval cannot resolve it."""
    interval = float(np.median(np.diff(time)))
    if not 1.0 / (2.0 * interval) > frequency:
        return 0.0
    uniform = np.arange(time[0], time[-1], interval)
    resampled = np.interp(uniform, time, values)
    power = np.abs(np.fft.rfft(resampled - resampled.mean())) ** 2
    total = float(power[1:].sum())
    if total == 0.0:
        return 0.0
    frequencies = np.fft.rfftfreq(resampled.size, interval)
    return float(power[frequencies > frequency].sum() / total)


def aliasing_warning(trace: SteeringTrace, sample_interval: float) -> str | None:
    """The sentence on a steering trace with content above the Nyquist frequency of the
    truth's ``sample_interval`` [s] (module docstring), or None."""
    nyquist = 0.5 / sample_interval
    share = share_above(trace.time, trace.angle, nyquist)
    if share <= ALIASED_SHARE:
        return None
    interval = float(np.median(np.diff(trace.time)))
    return (
        f"steering trace {trace.source}: {100 * share:.3g} % of its variance is above "
        f"{nyquist:g} Hz, the Nyquist frequency of the {1 / sample_interval:g} Hz sample "
        f"rate (the trace is sampled every {interval:.3g} s); the truth takes it at the "
        "sample instants, so that content is aliased or lost: low-pass the trace below "
        f"{nyquist:g} Hz or raise sample_rate_hz"
    )


def _first_run_longer_than(time: np.ndarray, flags: np.ndarray, duration: float) -> int | None:
    """Index where the first run of True in ``flags`` longer than ``duration`` [s] starts."""
    start = None
    for k in np.flatnonzero(np.diff(np.concatenate([[False], flags, [False]]).astype(int))):
        if start is None:
            start = int(k)
        else:
            if time[int(k) - 1] - time[start] > duration:
                return start
            start = None
    return None
