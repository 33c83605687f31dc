"""Where a Magic Formula tyre's lateral force stops being linear in the slip angle.

Pure maths on one tyre's pure-slip lateral curve at a vertical load, camber 0, slip ratio 0
(Pacejka, *Tyre and Vehicle Dynamics*, 2nd ed., eqs 4.E19-4.E30, as in
:mod:`tyres.magic_formula`). The curve used here is the *centred, odd* part of the
characteristic::

    F(a) = (F_c(a) − F_c(−a)) / 2,    F_c(a) = F_y0(a − S_Hy) − S_Vy

with ``a`` the slip angle measured from the curve's centre (α_y of eq. 4.E20). The centring
removes the ply-steer and conicity offsets S_Hy, S_Vy, which shift the curve but are no loss
of linearity; the odd part averages the two branches, which differ when the curvature
factor E_y depends on the sign of α_y (PEY3 ≠ 0, as in the paper's tyre files). It is what
an axle sees in a turn: its left and right tyres are the file's tyre and the mirrored one
(:mod:`truthsim.models.two_track`), working on the two branches. F(a) has the slope
|Kyα| at a = 0 and its peak D_y = μ_y F_z (4.E22) where the sine reaches 1.

Road friction: scaling λμy (LMUY, :meth:`MagicFormulaTyre.with_friction_scaling`) by μ
scales D_y (and S_Vy, which the centring removes) and leaves Kyα, C_y, E_y and S_Hy, so
B_y = Kyα / (C_y D_y) grows as 1/μ and the centred curve is F(a; μ) = μ F(a/μ; 1): a
departure from linearity lies at μ times the slip angle, with exactly the same utilisation
|F| / D_y (and the same 1 − d ratio to the unchanged Kyα·a). The tests check this on the
paper's tyres at two loads.

Functions take a :class:`~tyres.magic_formula.MagicFormulaTyre` and return plain floats;
slip angles in rad, forces and loads in N.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .magic_formula import MagicFormulaTyre

__all__ = [
    "LinearRangeLimit",
    "PeakLateralForce",
    "centred_lateral_force",
    "linear_range_limits",
    "peak_lateral_force",
    "slip_angle_for_lateral_force",
]

#: the slip angles [rad] searched for the peak: the curve is sampled up to this angle
_SEARCH_LIMIT = math.radians(60.0)
#: samples of the coarse search for the peak before the bisection refines it
_SEARCH_SAMPLES = 2001
#: bisection stops at this slip-angle width [rad]
_TOLERANCE = 1e-12


@dataclass(frozen=True)
class LinearRangeLimit:
    """Where the lateral force falls short of the linear tyre by ``departure``.

    departure [-]: |F| = (1 − departure) |Kyα| a there; slip_angle a [rad] (from the
    curve's centre); lateral_force |F| [N]; utilisation |F| / D_y [-], D_y = μ_y F_z the
    curve's peak (Pacejka 4.E22); vertical_load [N]; cornering_stiffness |Kyα| [N/rad].
    """

    departure: float
    slip_angle: float
    lateral_force: float
    utilisation: float
    vertical_load: float
    cornering_stiffness: float


@dataclass(frozen=True)
class PeakLateralForce:
    """The peak of the centred lateral curve: slip_angle [rad], lateral_force |F| [N] (= D_y
    when the curve reaches it, within the search) at vertical_load [N]."""

    slip_angle: float
    lateral_force: float
    vertical_load: float


def _checked(tyre: MagicFormulaTyre, vertical_load: float) -> float:
    if not isinstance(tyre, MagicFormulaTyre):
        raise TypeError(f"tyre = {tyre!r}: expected MagicFormulaTyre")
    if isinstance(vertical_load, bool) or not isinstance(vertical_load, (int, float)):
        raise ValueError(f"vertical_load = {vertical_load!r}: expected a number > 0 [N]")
    if not (math.isfinite(vertical_load) and vertical_load > 0.0):
        raise ValueError(f"vertical_load = {vertical_load!r}: expected a finite number > 0 [N]")
    return float(vertical_load)


def centred_lateral_force(
    tyre: MagicFormulaTyre, vertical_load: float, slip_angle: np.ndarray | float
) -> np.ndarray:
    """|F(a)| [N] of the centred, odd pure-slip curve (module docstring) at slip angles
    ``slip_angle`` a [rad] from the curve's centre, camber 0."""
    load = _checked(tyre, vertical_load)
    a = np.abs(np.asarray(slip_angle, dtype=float))
    factors = tyre.lateral_factors(load)
    shift, offset = float(factors.horizontal_shift), float(factors.vertical_shift)
    _, plus = tyre.pure_slip_forces(load, a - shift, 0.0)
    _, minus = tyre.pure_slip_forces(load, -a - shift, 0.0)
    return np.abs(0.5 * ((plus - offset) - (minus - offset)))


def _bisect(function, low: float, high: float) -> float:
    """The root of ``function`` in [low, high] (signs differ at the ends), by bisection."""
    f_low = function(low)
    while high - low > _TOLERANCE:
        middle = 0.5 * (low + high)
        f_middle = function(middle)
        if (f_middle > 0.0) == (f_low > 0.0):
            low, f_low = middle, f_middle
        else:
            high = middle
    return 0.5 * (low + high)


def peak_lateral_force(tyre: MagicFormulaTyre, vertical_load: float) -> PeakLateralForce:
    """The peak of the centred curve |F(a)|: the largest of samples up to 60 deg, refined by
    a golden-section search between its neighbours."""
    load = _checked(tyre, vertical_load)
    angles = np.linspace(0.0, _SEARCH_LIMIT, _SEARCH_SAMPLES)
    forces = centred_lateral_force(tyre, load, angles)
    best = int(np.argmax(forces))
    low, high = angles[max(best - 1, 0)], angles[min(best + 1, angles.size - 1)]
    ratio = (math.sqrt(5.0) - 1.0) / 2.0
    while high - low > _TOLERANCE:
        left, right = high - ratio * (high - low), low + ratio * (high - low)
        if centred_lateral_force(tyre, load, left) >= centred_lateral_force(tyre, load, right):
            high = right
        else:
            low = left
    angle = 0.5 * (low + high)
    return PeakLateralForce(angle, float(centred_lateral_force(tyre, load, angle)), load)


def linear_range_limits(
    tyre: MagicFormulaTyre, vertical_load: float, departures: tuple[float, ...] = (0.05, 0.20)
) -> tuple[LinearRangeLimit, ...]:
    """For each departure d (0 < d < 1): the slip angle a where the centred lateral force
    |F(a)| falls short of the linear tyre |Kyα| a by d, i.e. |F(a)| = (1 − d) |Kyα| a, and
    the utilisation |F(a)| / D_y there, at ``vertical_load`` [N], camber 0.

    |F(a)| / (|Kyα| a) falls from 1 at a = 0; the departure is searched up to the curve's
    peak (:func:`peak_lateral_force`) and, when the ratio at the peak is still above 1 − d,
    beyond it up to 60 deg; ValueError if it is not reached there.
    """
    load = _checked(tyre, vertical_load)
    stiffness = float(tyre.cornering_stiffness(load))
    peak_force = float(tyre.lateral_factors(load).peak_factor)
    peak = peak_lateral_force(tyre, load)
    limits = []
    for departure in departures:
        if isinstance(departure, bool) or not (
            isinstance(departure, (int, float)) and 0.0 < departure < 1.0
        ):
            raise ValueError(f"departure = {departure!r}: expected a number between 0 and 1")

        def shortfall(angle: float, keep: float = 1.0 - departure) -> float:
            return float(centred_lateral_force(tyre, load, angle)) - keep * stiffness * angle

        high = peak.slip_angle if shortfall(peak.slip_angle) < 0.0 else _SEARCH_LIMIT
        if shortfall(high) >= 0.0:
            raise ValueError(
                f"{tyre!r} at {load:g} N: the lateral force stays within {departure:.0%} of "
                f"Kya·a up to {math.degrees(high):g} deg"
            )
        low = 1e-9 * high  # where the curve is linear: shortfall > 0
        angle = _bisect(shortfall, low, high)
        force = float(centred_lateral_force(tyre, load, angle))
        limits.append(
            LinearRangeLimit(
                departure=float(departure),
                slip_angle=angle,
                lateral_force=force,
                utilisation=force / peak_force,
                vertical_load=load,
                cornering_stiffness=stiffness,
            )
        )
    return tuple(limits)


def slip_angle_for_lateral_force(
    tyre: MagicFormulaTyre, lateral_force: float, vertical_load: float
) -> tuple[float, bool]:
    """(slip angle a [rad] ≥ 0, saturated): the slip angle on the rising branch of the
    centred curve, from 0 to the peak, at which |F(a)| = |lateral_force| [N], at
    ``vertical_load`` [N], camber 0. When |lateral_force| is above the peak the tyre cannot
    give it: the peak's slip angle is returned with ``saturated`` True (else False)."""
    load = _checked(tyre, vertical_load)
    if isinstance(lateral_force, bool) or not isinstance(lateral_force, (int, float)):
        raise ValueError(f"lateral_force = {lateral_force!r}: expected a number [N]")
    if not math.isfinite(lateral_force):
        raise ValueError(f"lateral_force = {lateral_force!r}: expected a finite number [N]")
    wanted = abs(float(lateral_force))
    if wanted == 0.0:
        return 0.0, False
    peak = peak_lateral_force(tyre, load)
    if wanted >= peak.lateral_force:
        return peak.slip_angle, True
    angle = _bisect(
        lambda a: float(centred_lateral_force(tyre, load, a)) - wanted, 0.0, peak.slip_angle
    )
    return float(angle), False
