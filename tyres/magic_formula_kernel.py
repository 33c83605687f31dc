"""Compiled Magic Formula forces for one wheel: the hot loop of the 7-DOF truth.

The same MF 5.2 / PAC2002 equations as :meth:`tyres.magic_formula.MagicFormulaTyre.forces`
(Pacejka, *Tyre and Vehicle Dynamics*, 2nd ed., ch. 4; equation numbers as there and in
:mod:`tyres.magic_formula`), written for one wheel at a time with plain floats so that
numba compiles them (``@njit(cache=True)``, no fastmath: IEEE arithmetic as numpy's).
:class:`~tyres.magic_formula.MagicFormulaTyre` stays the reference; the tests compare the
two to 1e-12.

The coefficients have one home, the tyre's :class:`MagicFormulaCoefficients`:
:func:`coefficient_record` copies them, by name, into a one-element numpy record array
(dtype :data:`COEFFICIENT_DTYPE`) that the compiled function reads field by field. Besides
the file's coefficients the record holds the tyre's reference load Fz0' = LFZO FNOMIN [N]
and two flags (1.0 / 0.0): ``combined_slip`` and ``mirrored``, with the meaning they have
on :class:`MagicFormulaTyre`. A pure-slip tyre stores zeros for the R* coefficients, which
are then not used.

Units: load and forces [N], slip angle and camber [rad], slip ratio [-].
"""

from __future__ import annotations

import math
from dataclasses import fields

import numpy as np
from numba import njit

from .magic_formula import (
    _EPSILON_FORCE,
    COMBINED_SLIP_COEFFICIENTS,
    MagicFormulaCoefficients,
    MagicFormulaTyre,
)

__all__ = ["COEFFICIENT_DTYPE", "coefficient_record", "magic_formula_forces"]

#: the numeric fields of MagicFormulaCoefficients, in declaration order
_FILE_COEFFICIENTS = tuple(
    item.name
    for item in fields(MagicFormulaCoefficients)
    if item.name not in ("combined", "source", "defaulted")
)
#: one record of everything the compiled forces need, every field a float64
COEFFICIENT_DTYPE = np.dtype(
    [
        (name, np.float64)
        for name in (
            "reference_load",
            "combined_slip",
            "mirrored",
            *_FILE_COEFFICIENTS,
            *COMBINED_SLIP_COEFFICIENTS,
        )
    ]
)


def coefficient_record(tyre: MagicFormulaTyre) -> np.ndarray:
    """The tyre's coefficients as a one-element record array of :data:`COEFFICIENT_DTYPE`
    (read them in compiled code as ``record[0].PKY1`` …)."""
    if not isinstance(tyre, MagicFormulaTyre):
        raise TypeError(f"tyre = {tyre!r}: expected MagicFormulaTyre")
    coefficients = tyre.coefficients
    record = np.zeros(1, dtype=COEFFICIENT_DTYPE)
    record["reference_load"] = tyre.reference_load
    record["combined_slip"] = 1.0 if tyre.combined_slip else 0.0
    record["mirrored"] = 1.0 if tyre.mirrored else 0.0
    for name in _FILE_COEFFICIENTS:
        record[name] = getattr(coefficients, name)
    if coefficients.combined is not None:
        for name in COMBINED_SLIP_COEFFICIENTS:
            record[name] = getattr(coefficients.combined, name)
    return record


@njit(cache=True)
def _sign(value):
    """numpy's sign for a float: −1, 0 or +1."""
    if value > 0.0:
        return 1.0
    if value < 0.0:
        return -1.0
    return 0.0 * value  # 0 (NaN stays NaN)


@njit(cache=True)
def _at_most_one(value):
    """min(value, 1) that keeps a NaN (as numpy's minimum does)."""
    return 1.0 if value > 1.0 else value


@njit(cache=True)
def _magic_sine(B, C, D, E, x):
    """D sin(C atan(B x − E (B x − atan(B x)))): the Magic Formula (Pacejka §4.3.1)."""
    Bx = B * x
    return D * math.sin(C * math.atan(Bx - E * (Bx - math.atan(Bx))))


@njit(cache=True)
def _magic_cosine(B, C, E, x):
    """cos(C atan(B x − E (B x − atan(B x)))), the weighting function of combined slip."""
    Bx = B * x
    return math.cos(C * math.atan(Bx - E * (Bx - math.atan(Bx))))


@njit(cache=True)
def magic_formula_forces(c, vertical_load, slip_angle, slip_ratio, camber):
    """(F_x, F_y) [N] of one wheel in wheel axes, as MagicFormulaTyre.forces.

    c: one record of :data:`COEFFICIENT_DTYPE` (``coefficient_record(tyre)[0]``);
    vertical_load [N] (negative: wheel in the air, zero force), slip_angle [rad],
    slip_ratio [-], camber [rad]. Combined slip: F_x = G_xα F_x0 (4.E50),
    F_y = G_yκ F_y0 + S_Vyκ (4.E58); pure slip: F_x0 (4.E9), F_y0 (4.E19).
    """
    Fz = 0.0 if vertical_load < 0.0 else vertical_load
    alpha = slip_angle
    kappa = slip_ratio
    gamma = camber
    if c.mirrored != 0.0:  # the file's characteristic at (−α, −γ), F_y negated below
        alpha = -alpha
        gamma = -gamma
    Fz0 = c.reference_load  # Fz0' = LFZO FNOMIN, (4.E1)
    dfz = (Fz - Fz0) / Fz0  # (4.E2a)

    # pure longitudinal slip, (4.E9)-(4.E18)
    gamma_x = gamma * c.LGAX
    C_x = c.PCX1 * c.LCX  # (4.E11)
    mu_x = (c.PDX1 + c.PDX2 * dfz) * (1.0 - c.PDX3 * gamma_x**2) * c.LMUX  # (4.E13)
    D_x = mu_x * Fz  # (4.E12)
    K_xk = Fz * (c.PKX1 + c.PKX2 * dfz) * math.exp(c.PKX3 * dfz) * c.LKX  # (4.E15)
    S_Hx = (c.PHX1 + c.PHX2 * dfz) * c.LHX  # (4.E17)
    S_Vx = Fz * (c.PVX1 + c.PVX2 * dfz) * c.LVX * c.LMUX  # (4.E18)
    kappa_x = kappa + S_Hx  # (4.E10)
    E_x = (c.PEX1 + c.PEX2 * dfz + c.PEX3 * dfz**2) * (1.0 - c.PEX4 * _sign(kappa_x))
    E_x = _at_most_one(E_x * c.LEX)  # (4.E14), E_x <= 1
    B_x = K_xk / (C_x * D_x + _EPSILON_FORCE)  # (4.E16)
    Fx0 = _magic_sine(B_x, C_x, D_x, E_x, kappa_x) + S_Vx  # (4.E9)

    # pure lateral slip, (4.E19)-(4.E30), PAC2002 cornering stiffness
    gamma_y = gamma * c.LGAY
    K_ya = (  # (4.E25), MF 5.2 form; negative (ISO) because PKY1 < 0
        c.PKY1
        * Fz0
        * math.sin(2.0 * math.atan(Fz / (c.PKY2 * Fz0)))
        * (1.0 - c.PKY3 * abs(gamma_y))
        * c.LKY
    )
    C_y = c.PCY1 * c.LCY  # (4.E21)
    mu_y = (c.PDY1 + c.PDY2 * dfz) * (1.0 - c.PDY3 * gamma_y**2) * c.LMUY  # (4.E23)
    D_y = mu_y * Fz  # (4.E22)
    S_Hy = (c.PHY1 + c.PHY2 * dfz) * c.LHY + c.PHY3 * gamma_y  # (4.E27)
    S_Vy = (  # (4.E29)
        Fz * ((c.PVY1 + c.PVY2 * dfz) * c.LVY + (c.PVY3 + c.PVY4 * dfz) * gamma_y) * c.LMUY
    )
    alpha_y = alpha + S_Hy  # (4.E20)
    E_y = (c.PEY1 + c.PEY2 * dfz) * (1.0 - (c.PEY3 + c.PEY4 * gamma_y) * _sign(alpha_y))
    E_y = _at_most_one(E_y * c.LEY)  # (4.E24), E_y <= 1
    B_y = K_ya / (C_y * D_y + _EPSILON_FORCE)  # (4.E26)
    Fy0 = _magic_sine(B_y, C_y, D_y, E_y, alpha_y) + S_Vy  # (4.E19)

    if c.combined_slip == 0.0:
        Fx = Fx0
        Fy = Fy0
    else:
        # F_x reduction by slip angle, (4.E51)-(4.E57)
        B_xa = c.RBX1 * math.cos(math.atan(c.RBX2 * kappa)) * c.LXAL  # (4.E54)
        C_xa = c.RCX1  # (4.E55)
        E_xa = _at_most_one(c.REX1 + c.REX2 * dfz)  # (4.E56)
        S_Hxa = c.RHX1  # (4.E57)
        alpha_s = alpha + S_Hxa  # (4.E53)
        G_xa = (  # (4.E51) / (4.E52)
            _magic_cosine(B_xa, C_xa, E_xa, alpha_s) / _magic_cosine(B_xa, C_xa, E_xa, S_Hxa)
        )
        # F_y reduction by slip ratio, (4.E59)-(4.E65)
        B_yk = c.RBY1 * math.cos(math.atan(c.RBY2 * (alpha - c.RBY3))) * c.LYKA  # (4.E62)
        C_yk = c.RCY1  # (4.E63)
        E_yk = _at_most_one(c.REY1 + c.REY2 * dfz)  # (4.E64)
        S_Hyk = c.RHY1 + c.RHY2 * dfz  # (4.E65)
        kappa_s = kappa + S_Hyk  # (4.E61)
        G_yk = (  # (4.E59) / (4.E60)
            _magic_cosine(B_yk, C_yk, E_yk, kappa_s) / _magic_cosine(B_yk, C_yk, E_yk, S_Hyk)
        )
        # side force induced by longitudinal slip, (4.E66)-(4.E67)
        D_Vyk = (  # (4.E67)
            mu_y
            * Fz
            * (c.RVY1 + c.RVY2 * dfz + c.RVY3 * gamma_y)
            * math.cos(math.atan(c.RVY4 * alpha))
        )
        S_Vyk = D_Vyk * math.sin(c.RVY5 * math.atan(c.RVY6 * kappa)) * c.LVYKA  # (4.E66)
        Fx = G_xa * Fx0
        Fy = G_yk * Fy0 + S_Vyk
    if c.mirrored != 0.0:
        Fy = -Fy
    return Fx, Fy
