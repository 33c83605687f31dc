"""When an observer's run stops being an estimate: the divergence rules.

A filter can run to the end of a log and still have lost track long before: its state left
what a car can do, its covariance stopped being a covariance, or its innovations stayed far
larger than that covariance allows. Such a run is *diverged*: ``truthsim estimate`` refuses
to score it (exit status 3), a suite or a study marks its row ``diverged`` with the sample
and the reason and leaves its metrics empty. :func:`find_divergence` applies the four rules
below to a finished :class:`~observers.base.ObserverRun` and returns the earliest sample at
which one holds (ties in this order). It reads only the run's arrays, so the compiled and
the Python loops of an EKF, which give the same run, are judged the same.

1. **Non-finite state.** Any state is NaN or infinite.
2. **Physical envelope** (:data:`ENVELOPE`, by state name, so a plug-in observer's states
   of those names are judged too):

   * sideslip |β| < 90 deg: β = atan(v/u), and every observer here holds its estimate below
     its minimum speed, so u > 0 where it estimates;
   * axle cornering stiffness 0 < C < 10 × the vehicle's nominal one: a stiffness ≤ 0 is a
     tyre pushing the wrong way, ten times the nominal one no tyre of the car;
   * friction coefficient 0 < μ < 5 (racing slicks reach about 2);
   * accelerometer offset |b_ay| < g/2 (a sensor mounted or a road banked by 30 deg);
   * steer-angle offset |δ0| < 10 deg at the road wheels.

   The rates (β̇, ṙ) and the yaw rate are measured or tied to the measurements, so rule 4
   judges them.
3. **Covariance** P_k: every entry finite; every variance ≥ 0, and a state with exactly zero
   variance (held by its settings) has a zero row; the correlation matrix
   C = D^(-1/2) P D^(-1/2) of the other states positive definite to working precision, i.e.
   λ_min(C) > m² ε (m states, ε the machine epsilon; m ε λ_max(C) is the accuracy of a
   symmetric eigensolver, Golub & Van Loan, Matrix Computations, 4th ed., §8.1, and
   λ_max(C) ≤ tr C = m). A run without covariances
   (:func:`observers.estimators.many_logs.run_many` with
   ``keep_covariances=False``: NaN from the first sample, where a filter's covariance is its
   finite prior) is judged without it.
4. **NIS far above its band for long.** With NIS_k = ν_kᵀ S_k⁻¹ ν_k, the mean over the
   updates of the last :data:`NIS_WINDOW` = 5 s is above :data:`NIS_FACTOR` = 1000 times the
   upper edge of that mean's 95 % band (:func:`observers.truth_free.consistency.nis_band`, χ²(pN)/N;
   2.18 for p = 2 and N = 500 at 100 Hz, so the threshold is 2179), with at least half of
   the window's samples updated. Then the innovations are on average √1000 ≈ 32 times
   larger than the filter's own innovation covariance allows, for 5 s: longer than any
   transient of the built-in manoeuvres (a step steer settles within 1 s, a lane change
   takes 3-4 s).
   Measured on the built-in data, the largest 5-s mean NIS of a run that is an estimate is
   547 (fixed-ekf with linear tyres at 0.95 g, ``tyre-regimes``), and 225 on the real track
   log (fixed-ekf, default settings): 4 and 10 times below the threshold. A filter whose
   sensor noise is set a thousand times too small goes above it within seconds.

The thresholds are constants of this module; the reference page is
``docs/reference/divergence-and-smoothing.md``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from observers.base import ObserverRun
from observers.model import SingleTrackParameters
from truthsim.core import signal_names

#: length of the NIS window of rule 4 [s]
NIS_WINDOW = 5.0
#: how far above the upper edge of its 95 % band the window's mean NIS must be (rule 4)
NIS_FACTOR = 1000.0
#: gravitational acceleration for the accelerometer-offset bound [m/s²]
GRAVITY = 9.81
#: rows of covariances checked at a time (bounded memory on hour-long logs)
_CHUNK = 50_000

DIVERGED = "diverged"
OK = "ok"


@dataclass(frozen=True)
class StateBound:
    """Rule 2 for one state: ``low < value < high`` in the state's unit; with ``nominal``
    (``"front"`` or ``"rear"``) the bounds are fractions of the vehicle's nominal axle
    cornering stiffness. ``why``: the physical reason, for the message."""

    state: str
    low: float
    high: float
    why: str
    nominal: str | None = None

    def limits(self, vehicle: SingleTrackParameters) -> tuple[float, float]:
        """(low, high) in the state's unit for this vehicle."""
        if self.nominal is None:
            return self.low, self.high
        scale = (
            vehicle.cornering_stiffness_front
            if self.nominal == "front"
            else vehicle.cornering_stiffness_rear
        )
        return self.low * scale, self.high * scale


#: the physical envelope of rule 2 (module docstring)
ENVELOPE: tuple[StateBound, ...] = (
    StateBound(signal_names.SIDESLIP, -math.pi / 2, math.pi / 2,
               "|β| < 90 deg while moving forward"),
    StateBound(signal_names.CORNERING_STIFFNESS_FRONT, 0.0, 10.0,
               "0 < CF < 10 × the nominal front axle stiffness", "front"),
    StateBound(signal_names.CORNERING_STIFFNESS_REAR, 0.0, 10.0,
               "0 < CR < 10 × the nominal rear axle stiffness", "rear"),
    StateBound(signal_names.FRICTION_COEFFICIENT, 0.0, 5.0, "0 < μ < 5"),
    StateBound(signal_names.ACCELEROMETER_OFFSET, -GRAVITY / 2, GRAVITY / 2, "|b_ay| < g/2"),
    StateBound(signal_names.STEER_OFFSET, -math.radians(10.0), math.radians(10.0), "|δ0| < 10 deg"),
)  # fmt: skip


@dataclass(frozen=True)
class Divergence:
    """Where a run diverged: the sample index (0-based), its time [s] and the reason."""

    sample: int
    time: float
    reason: str

    def __str__(self) -> str:
        return f"diverged at sample {self.sample} (t = {self.time:.2f} s): {self.reason}"


class DivergenceError(RuntimeError):
    """An observer's run diverged (:func:`find_divergence`); nothing of it is scored.
    ``truthsim estimate`` exits with status 3 on it."""

    def __init__(self, observer: str, divergence: Divergence) -> None:
        super().__init__(f"{observer} {divergence}; nothing scored or written")
        self.observer = observer
        self.divergence = divergence


def find_divergence(
    run: ObserverRun, vehicle: SingleTrackParameters | None
) -> Divergence | None:
    """The earliest sample at which one of the module's rules holds, or None. Without a
    ``vehicle`` the stiffness bounds, which are fractions of its nominal stiffness, are left
    out (the sign of a stiffness is still judged: it must be > 0)."""
    found = [
        _non_finite_state(run),
        _outside_envelope(run, vehicle),
        _bad_covariance(run),
        _nis_far_above_band(run),
    ]
    found = [item for item in found if item is not None]
    if not found:
        return None
    sample, reason = min(found, key=lambda item: item[0])  # stable: ties in rule order
    return Divergence(sample, float(run.time[sample]), reason)


def require_no_divergence(run: ObserverRun, vehicle: SingleTrackParameters) -> None:
    """Raise :class:`DivergenceError` if the run diverged."""
    divergence = find_divergence(run, vehicle)
    if divergence is not None:
        raise DivergenceError(run.observer, divergence)


def _first(mask: np.ndarray) -> int | None:
    return int(np.argmax(mask)) if np.any(mask) else None


def _non_finite_state(run: ObserverRun) -> tuple[int, str] | None:
    bad = ~np.isfinite(run.states)
    k = _first(bad.any(axis=1))
    if k is None:
        return None
    i = int(np.argmax(bad[k]))
    return k, f"{run.state_names[i]} is {run.states[k, i]} (not finite)"


def _outside_envelope(
    run: ObserverRun, vehicle: SingleTrackParameters | None
) -> tuple[int, str] | None:
    earliest: tuple[int, str] | None = None
    for bound in ENVELOPE:
        if bound.state not in run.state_names:
            continue
        values = run.states[:, run.state_names.index(bound.state)]
        if vehicle is None and bound.nominal is not None:
            low, high = 0.0, math.inf  # no nominal stiffness to scale the bounds by
        else:
            low, high = bound.limits(vehicle)
        with np.errstate(invalid="ignore"):
            outside = np.isfinite(values) & ~((values > low) & (values < high))
        k = _first(outside)
        if k is not None and (earliest is None or k < earliest[0]):
            earliest = (
                k,
                f"{bound.state} = {values[k]:.4g} outside the physical envelope "
                f"({bound.why}: {low:.4g} to {high:.4g})",
            )
    return earliest


def _bad_covariance(run: ObserverRun) -> tuple[int, str] | None:
    """Rule 3: the numpy rule (:func:`_bad_covariance_in`) on each block of covariances
    that the compiled screen does not pass whole."""
    covariances = run.covariances
    n, m = run.time.size, len(run.state_names)
    if n == 0 or covariances.shape[0] != n or np.all(np.isnan(covariances[0])):
        return None  # not kept (module docstring, rule 3)
    from observers.truth_free.covariance_screen import PIVOT_MARGIN, first_doubtful_row

    shift = m * m * np.finfo(float).eps
    for start in range(0, n, _CHUNK):
        block = np.asarray(covariances[start : start + _CHUNK])
        screened = np.ascontiguousarray(block, dtype=float)
        if first_doubtful_row(screened, shift, PIVOT_MARGIN) < 0:
            continue  # every row clearly passes (observers.truth_free.covariance_screen)
        found = _bad_covariance_in(block, m)
        if found is not None:
            return start + found[0], found[1]
    return None


def _bad_covariance_in(P: np.ndarray, m: int) -> tuple[int, str] | None:
    """Rule 3 on a block of covariances: (first bad row, reason) or None.

    Positive definiteness to working precision: λ_min(C) > m² ε, which is m ε λ_max(C) for
    the largest λ_max a correlation matrix can have (its trace, m), tested by a Cholesky
    factorisation of C − m² ε I (it exists exactly when that matrix is positive definite);
    the eigenvalues are computed only to report a block that fails.
    """
    finite = np.isfinite(P).all(axis=(1, 2))
    if not finite.all():  # (the copies are skipped when they would change nothing)
        P = np.where(finite[:, None, None], P, 0.0)
    variance = np.diagonal(P, axis1=1, axis2=2)
    held = variance == 0.0
    negative = (variance < 0.0).any(axis=1)
    held_not_zero = np.zeros(len(P), dtype=bool)
    if held.any():
        held_not_zero = (held & (np.abs(P).max(axis=2) > 0.0)).any(axis=1)
    checkable = finite & ~negative & ~held_not_zero
    spread = np.sqrt(np.where(checkable[:, None] & ~held, variance, 1.0))
    if not checkable.all():
        P = np.where(checkable[:, None, None], P, 0.0)
    C = P / spread[:, :, None] / spread[:, None, :]
    index = np.arange(m)
    C[:, index, index] = np.where(held | ~checkable[:, None], 1.0, C[:, index, index])
    shift = m * m * np.finfo(float).eps
    try:
        np.linalg.cholesky(C - shift * np.eye(m))
        not_definite = np.zeros(len(P), dtype=bool)
        smallest = np.ones(len(P))
    except np.linalg.LinAlgError:
        smallest = np.linalg.eigvalsh(C)[:, 0]
        not_definite = checkable & (smallest <= shift)
    problems = (
        (~finite, "the state covariance has a non-finite entry"),
        (negative & finite, "the state covariance has a negative variance"),
        (held_not_zero & finite & ~negative,
         "a state with zero variance has non-zero covariances"),
        (not_definite, "the state covariance is not positive definite (smallest eigenvalue "
                       "of its correlation matrix {:.3g})"),
    )  # fmt: skip
    candidates = []
    for mask, text in problems:
        k = _first(mask)
        if k is not None:
            candidates.append((k, text.format(smallest[k]) if "{" in text else text))
    return min(candidates, key=lambda item: item[0]) if candidates else None


def _nis_far_above_band(run: ObserverRun) -> tuple[int, str] | None:
    from observers.truth_free.consistency import (
        nis_band,  # scipy.special: imported when first needed
    )

    n = run.time.size
    if n < 2 or run.innovations.shape[1] == 0:
        return None
    time_step = float(np.median(np.diff(run.time)))
    window = max(2, int(round(NIS_WINDOW / time_step)))
    if n < window:
        return None
    nis = run.normalised_innovation_squared()
    used = run.updated & np.isfinite(nis)
    total = np.concatenate([[0.0], np.cumsum(np.where(used, nis, 0.0))])
    count = np.concatenate([[0], np.cumsum(used)])
    number = count[window:] - count[:-window]  # samples k = window-1 .. n-1
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = (total[window:] - total[:-window]) / number
    threshold = NIS_FACTOR * nis_band(run.innovations.shape[1], window)[1]
    far = (number >= window / 2) & (mean > threshold)
    k = _first(far)
    if k is None:
        return None
    return (
        window - 1 + k,
        f"mean NIS {mean[k]:.4g} over the last {NIS_WINDOW:g} s, above {threshold:.4g} "
        f"({NIS_FACTOR:g} × the upper edge of its 95 % band): the innovations are far "
        "larger than the filter's own covariance allows",
    )


def status_columns(divergence: Divergence | None) -> dict[str, str]:
    """The two result columns of a run: ``observer_status`` (``"ok"`` or ``"diverged"``) and
    ``divergence`` (where and why, empty when ok)."""
    if divergence is None:
        return {"observer_status": OK, "divergence": ""}
    return {"observer_status": DIVERGED, "divergence": str(divergence)}
