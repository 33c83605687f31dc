"""Plausibility of a simulated truth: what a run did that its model or its inputs cannot
stand for, said in words instead of passed on silently.

* A linear-tyre truth (its :attr:`~truthsim.models.base.TruthModel.max_lateral_acceleration`
  is set, 1 g for the single-track models) driven beyond that: no real tyre gives 1 g and
  more with forces proportional to slip, so the run's numbers describe no car.
* A speed the truth could not hold: its speed stayed more than
  :data:`SPEED_GAP_LIMIT` (and 5 %) off the manoeuvre's target for more than
  :data:`SPEED_GAP_TIME` (e.g. a steering trace that brakes harder than the speed hold can).

:func:`truth_warnings` returns the sentences; the runner puts them in the ``truth_warnings``
column of results.csv and the CLI prints them.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from observers import log as cols
from truthsim.models.base import TARGET_SPEED, TruthModel
from truthsim.vehicle import GRAVITY

#: a speed gap [m/s] (and 5 % of the target) held for longer than SPEED_GAP_TIME [s] is
#: reported
SPEED_GAP_LIMIT = 0.5
SPEED_GAP_SHARE = 0.05
SPEED_GAP_TIME = 1.0


def truth_warnings(truth_model: TruthModel, truth: pd.DataFrame) -> list[str]:
    """Sentences on what the run did beyond its model's range (module docstring)."""
    warnings = []
    time = truth[cols.TIME].to_numpy(dtype=float)
    limit = truth_model.max_lateral_acceleration
    if limit is not None:
        lateral = np.abs(truth[cols.LATERAL_ACCELERATION].to_numpy(dtype=float))
        beyond = np.flatnonzero(lateral > limit)
        if beyond.size:
            warnings.append(
                f"{truth_model.name} reached {lateral.max() / GRAVITY:.2f} g (above "
                f"{limit / GRAVITY:g} g from t = {time[beyond[0]]:.2f} s): beyond any real "
                "tyre's range for a linear tyre model; use two-track-7dof"
            )
    if TARGET_SPEED in truth:
        target = truth[TARGET_SPEED].to_numpy(dtype=float)
        speed = truth[cols.SPEED].to_numpy(dtype=float)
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
