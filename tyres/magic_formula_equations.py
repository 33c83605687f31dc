"""The Magic Formula's equations, written once: MF 5.2 / PAC2002 forces of
:class:`tyres.magic_formula.MagicFormulaTyre` (Pacejka, *Tyre and Vehicle Dynamics*, 2nd ed.,
ch. 4, §4.3.2; equation numbers as there and in :mod:`tyres.magic_formula`).

Every function here is plain Python on numpy's functions, so that it runs two ways:

* from Python, on numpy arrays that broadcast together (the four wheels of a car, or a
  whole run's samples): what :class:`~tyres.magic_formula.MagicFormulaTyre`'s methods call;
* compiled by numba on plain floats (:mod:`tyres.magic_formula_kernel` registers them with
  ``numba.extending.register_jitable``): what the 7-DOF truth's compiled right-hand side
  calls for one wheel at a time.

Nothing here branches on a force, a load or a slip (only on the flags of the parameter
record), so both ways compute the same equations in the same order; numpy's and the C
library's transcendental functions may differ in the last bit (numpy's SIMD arctan, exp).

``c``, the parameter record, is any object with the attributes (floats) ``reference_load``
Fz0' = LFZO FNOMIN [N], ``combined_slip`` and ``mirrored`` (1.0 / 0.0, the meaning they have
on :class:`~tyres.magic_formula.MagicFormulaTyre`), every coefficient of
:class:`~tyres.magic_formula.MagicFormulaCoefficients` by its file name (PCX1 …, LMUY …) and
the combined-slip coefficients (RBX1 …; zeros for a pure-slip tyre, then unused): the
tyre's ``parameters`` in Python, one element of
:func:`tyres.magic_formula_kernel.coefficient_record` in compiled code.

Units: loads and forces [N], slip angle and camber [rad], slip ratio [-].
"""

from __future__ import annotations

import numpy as np

#: Small force [N] added to Cx Dx and Cy Dy (Pacejka's epsilon) so that Fz = 0 gives B = 0.
EPSILON_FORCE = 1e-9


def magic_sine(B, C, D, E, x):  # noqa: ANN001, ANN201 - floats or arrays
    """D sin(C atan(B x − E (B x − atan(B x)))): the Magic Formula itself (Pacejka §4.3.1)."""
    Bx = B * x
    return D * np.sin(C * np.arctan(Bx - E * (Bx - np.arctan(Bx))))


def magic_cosine(B, C, E, x):  # noqa: ANN001, ANN201 - floats or arrays
    """cos(C atan(B x − E (B x − atan(B x)))), the weighting function of combined slip."""
    Bx = B * x
    return np.cos(C * np.arctan(Bx - E * (Bx - np.arctan(Bx))))


def normalised_load_increment(c, Fz):  # noqa: ANN001, ANN201
    """dfz = (Fz − Fz0') / Fz0' [-], Pacejka (4.E2a)."""
    return (Fz - c.reference_load) / c.reference_load


def longitudinal_terms(c, Fz, dfz, gamma_x):  # noqa: ANN001, ANN201
    """Kxk, Cx, Dx, SHx, SVx of the pure longitudinal curve: Pacejka (4.E11)-(4.E18) (Ex
    depends on the slip); gamma_x = γ LGAX [rad]."""
    C_x = c.PCX1 * c.LCX  # (4.E11)
    mu_x = (c.PDX1 + c.PDX2 * dfz) * (1.0 - c.PDX3 * gamma_x**2) * c.LMUX  # (4.E13)
    D_x = mu_x * Fz  # (4.E12)
    K_xk = Fz * (c.PKX1 + c.PKX2 * dfz) * np.exp(c.PKX3 * dfz) * c.LKX  # (4.E15)
    S_Hx = (c.PHX1 + c.PHX2 * dfz) * c.LHX  # (4.E17)
    S_Vx = Fz * (c.PVX1 + c.PVX2 * dfz) * c.LVX * c.LMUX  # (4.E18)
    return K_xk, C_x, D_x, S_Hx, S_Vx


def pure_longitudinal_force(c, Fz, dfz, kappa, gamma_x):  # noqa: ANN001, ANN201
    """Fx0 [N], Pacejka (4.E9): Dx sin(Cx atan(Bx κx − Ex (Bx κx − atan Bx κx))) + SVx."""
    K_xk, C_x, D_x, S_Hx, S_Vx = longitudinal_terms(c, Fz, dfz, gamma_x)
    kappa_x = kappa + S_Hx  # (4.E10)
    E_x = (c.PEX1 + c.PEX2 * dfz + c.PEX3 * dfz**2) * (1.0 - c.PEX4 * np.sign(kappa_x))
    E_x = np.minimum(E_x * c.LEX, 1.0)  # (4.E14), Ex <= 1
    B_x = K_xk / (C_x * D_x + EPSILON_FORCE)  # (4.E16)
    return magic_sine(B_x, C_x, D_x, E_x, kappa_x) + S_Vx  # (4.E9), SVx outside the sine


def lateral_terms(c, Fz, dfz, gamma_y):  # noqa: ANN001, ANN201
    """Kyα, Cy, Dy, SHy, SVy, μy of the pure lateral curve: Pacejka (4.E21)-(4.E30), the
    PAC2002 cornering stiffness; gamma_y = γ LGAY [rad]."""
    Fz0 = c.reference_load  # Fz0' = LFZO FNOMIN, (4.E1)
    K_ya = (  # (4.E25), MF 5.2 form; negative (ISO) because PKY1 < 0
        c.PKY1
        * Fz0
        * np.sin(2.0 * np.arctan(Fz / (c.PKY2 * Fz0)))
        * (1.0 - c.PKY3 * abs(gamma_y))
        * c.LKY
    )
    C_y = c.PCY1 * c.LCY  # (4.E21)
    mu_y = (c.PDY1 + c.PDY2 * dfz) * (1.0 - c.PDY3 * gamma_y**2) * c.LMUY  # (4.E23)
    D_y = mu_y * Fz  # (4.E22)
    S_Hy = (c.PHY1 + c.PHY2 * dfz) * c.LHY + c.PHY3 * gamma_y  # (4.E27)
    S_Vy = Fz * ((c.PVY1 + c.PVY2 * dfz) * c.LVY + (c.PVY3 + c.PVY4 * dfz) * gamma_y) * c.LMUY
    return K_ya, C_y, D_y, S_Hy, S_Vy, mu_y  # S_Vy: (4.E29)


def pure_lateral_force(c, Fz, dfz, alpha, gamma_y):  # noqa: ANN001, ANN201
    """(Fy0 [N], μy [-]), Pacejka (4.E19) with αy = α + SHy (4.E20)."""
    K_ya, C_y, D_y, S_Hy, S_Vy, mu_y = lateral_terms(c, Fz, dfz, gamma_y)
    alpha_y = alpha + S_Hy  # (4.E20)
    E_y = (c.PEY1 + c.PEY2 * dfz) * (1.0 - (c.PEY3 + c.PEY4 * gamma_y) * np.sign(alpha_y))
    E_y = np.minimum(E_y * c.LEY, 1.0)  # (4.E24), Ey <= 1
    B_y = K_ya / (C_y * D_y + EPSILON_FORCE)  # (4.E26)
    Fy0 = magic_sine(B_y, C_y, D_y, E_y, alpha_y) + S_Vy  # (4.E19), SVy outside the sine
    return Fy0, mu_y


def combined_slip_weights(c, dfz, alpha, kappa):  # noqa: ANN001, ANN201
    """(Gxα, Gyκ) [-]: Pacejka (4.E51)-(4.E57) and (4.E59)-(4.E65)."""
    # Fx reduction by slip angle
    B_xa = c.RBX1 * np.cos(np.arctan(c.RBX2 * kappa)) * c.LXAL  # (4.E54)
    C_xa = c.RCX1  # (4.E55)
    E_xa = np.minimum(c.REX1 + c.REX2 * dfz, 1.0)  # (4.E56)
    S_Hxa = c.RHX1  # (4.E57)
    alpha_s = alpha + S_Hxa  # (4.E53)
    G_xa = (  # (4.E51) / (4.E52)
        magic_cosine(B_xa, C_xa, E_xa, alpha_s) / magic_cosine(B_xa, C_xa, E_xa, S_Hxa)
    )
    # Fy reduction by slip ratio
    B_yk = c.RBY1 * np.cos(np.arctan(c.RBY2 * (alpha - c.RBY3))) * c.LYKA  # (4.E62)
    C_yk = c.RCY1  # (4.E63)
    E_yk = np.minimum(c.REY1 + c.REY2 * dfz, 1.0)  # (4.E64)
    S_Hyk = c.RHY1 + c.RHY2 * dfz  # (4.E65)
    kappa_s = kappa + S_Hyk  # (4.E61)
    G_yk = (  # (4.E59) / (4.E60)
        magic_cosine(B_yk, C_yk, E_yk, kappa_s) / magic_cosine(B_yk, C_yk, E_yk, S_Hyk)
    )
    return G_xa, G_yk


def kappa_induced_side_force(c, Fz, dfz, mu_y, alpha, kappa, gamma_y):  # noqa: ANN001, ANN201
    """SVyκ [N], the side force induced by longitudinal slip, Pacejka (4.E66)-(4.E67)."""
    D_Vyk = (  # (4.E67)
        mu_y * Fz * (c.RVY1 + c.RVY2 * dfz + c.RVY3 * gamma_y) * np.cos(np.arctan(c.RVY4 * alpha))
    )
    return D_Vyk * np.sin(c.RVY5 * np.arctan(c.RVY6 * kappa)) * c.LVYKA  # (4.E66)


def forces(c, vertical_load, slip_angle, slip_ratio, camber):  # noqa: ANN001, ANN201
    """(Fx, Fy) [N] in wheel axes: combined slip Fx = Gxα Fx0 (4.E50), Fy = Gyκ Fy0 + SVyκ
    (4.E58) when ``c.combined_slip``, else the pure-slip Fx0 (4.E9), Fy0 (4.E19).

    vertical_load [N] (negative: the wheel in the air, zero force), slip_angle [rad],
    slip_ratio [-], camber [rad]. A mirrored tyre (``c.mirrored``) is the file's
    characteristic at (−α, −γ) with Fy negated.
    """
    Fz = np.maximum(vertical_load, 0.0)
    alpha = slip_angle
    gamma = camber
    if c.mirrored != 0.0:
        alpha = -alpha
        gamma = -gamma
    dfz = normalised_load_increment(c, Fz)
    gamma_y = gamma * c.LGAY
    Fx0 = pure_longitudinal_force(c, Fz, dfz, slip_ratio, gamma * c.LGAX)
    Fy0, mu_y = pure_lateral_force(c, Fz, dfz, alpha, gamma_y)
    if c.combined_slip == 0.0:
        Fx = Fx0
        Fy = Fy0
    else:
        G_xa, G_yk = combined_slip_weights(c, dfz, alpha, slip_ratio)
        S_Vyk = kappa_induced_side_force(c, Fz, dfz, mu_y, alpha, slip_ratio, gamma_y)
        Fx = G_xa * Fx0
        Fy = G_yk * Fy0 + S_Vyk
    if c.mirrored != 0.0:
        Fy = -Fy
    return Fx, Fy
