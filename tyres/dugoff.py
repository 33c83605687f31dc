"""Dugoff tyre model (Dugoff, Fancher & Segel, 1970), in ISO signs.

Dugoff's paper (Dugoff 1970) writes the model with the *braking* slip
``s = (V_x - Omega R_e) / V_x`` (s > 0 when braking):

    lambda = mu Fz (1 - s) / (2 sqrt((C_k s)^2 + (C_a tan a)^2)),
    f(lambda) = lambda (2 - lambda) if lambda < 1 else 1,
    |Fx| = C_k s / (1 - s) f(lambda),   |Fy| = C_a tan a / (1 - s) f(lambda).

This package uses the ISO slip ratio ``kappa = (Omega R_e - V_x) / |V_x| = -s`` (kappa > 0
when driving, see :mod:`tyres.base`), so here

    lambda = mu Fz (1 + kappa) / (2 sqrt((C_k kappa)^2 + (C_a tan alpha)^2)),
    Fx = +C_k kappa / (1 + kappa) f(lambda),
    Fy = -C_a tan(alpha) / (1 + kappa) f(lambda),

i.e. Fx has the sign of kappa and Fy the sign opposite to alpha (forces oppose slip).
Properties used by the tests: at small slip ``Fx -> C_k kappa`` and ``Fy -> -C_a alpha``
(the :class:`~tyres.linear.LinearTyre`); the resultant force never exceeds ``mu Fz``; the
pure lateral force tends to ``-mu Fz sign(alpha)`` as alpha -> 90 deg.

Implementation: with ``sigma = sqrt((C_k kappa)^2 + (C_a tan alpha)^2)`` and
``q = mu Fz (1 + kappa) / 2`` (so ``lambda = q / sigma``) the force per unit "linear force" is

    g = 1 / (1 + kappa)                          if sigma <= q   (lambda >= 1, adhesion)
    g = mu Fz (2 sigma - q) / (2 sigma^2)        otherwise       (lambda <  1, sliding)

and ``Fx = C_k kappa g``, ``Fy = -C_a tan(alpha) g``. The second form is f(lambda)/(1 + kappa)
with the (1 + kappa) cancelled, so nothing divides by zero at zero slip (sigma = 0 is the
adhesion branch) nor at a locked wheel (kappa = -1). A slip ratio below -1 (wheel spinning
backwards) is treated as -1 in the factor (1 + kappa); negative loads as zero load.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from truthsim.core.checks import positive

from .base import TyreModel

__all__ = ["DugoffLateral", "DugoffTyre", "dugoff_lateral_force", "dugoff_lateral_force_scalar"]


class DugoffLateral(NamedTuple):
    """Pure lateral Dugoff force and its exact partial derivatives.

    force: Fy [N] (ISO sign); d_slip_angle: dFy/d alpha [N/rad];
    d_cornering_stiffness: dFy/dC_alpha [rad]; d_friction_coefficient: dFy/d mu [N].
    """

    force: np.ndarray
    d_slip_angle: np.ndarray
    d_cornering_stiffness: np.ndarray
    d_friction_coefficient: np.ndarray


def dugoff_lateral_force(
    slip_angle: ArrayLike,
    vertical_load: ArrayLike,
    cornering_stiffness: ArrayLike,
    friction_coefficient: ArrayLike,
) -> DugoffLateral:
    """Pure lateral (kappa = 0) Dugoff force Fy [N] and its partial derivatives, vectorised.

    slip_angle alpha [rad], vertical_load Fz [N] (negative treated as 0), cornering_stiffness
    C_alpha [N/rad], friction_coefficient mu [-]. With ``u = C_alpha tan(alpha)`` and
    ``q = mu Fz / 2`` (so lambda = q / |u|):

    * adhesion, ``|u| <= q`` (lambda >= 1): ``Fy = -u``;
      dFy/d alpha = -C_alpha (1 + tan^2 alpha), dFy/dC_alpha = -tan(alpha), dFy/d mu = 0;
    * sliding, ``|u| > q`` (lambda < 1): ``Fy = -sign(u) (2 q - q^2 / |u|)``
      (= -u lambda (2 - lambda));
      dFy/d alpha = -q^2 (1 + tan^2 alpha) / (C_alpha tan^2 alpha),
      dFy/dC_alpha = -q^2 / (C_alpha^2 tan alpha), dFy/d mu = -sign(u) Fz (1 - lambda).

    Force and all three derivatives are continuous at lambda = 1 (the force is C1 there),
    and alpha = 0 is in the adhesion branch (Fy = 0, dFy/d alpha = -C_alpha). There are no
    input checks, so that the function can run inside a filter whose state holds C_alpha or
    mu: any real C_alpha is accepted (C_alpha = 0 gives zero force); mu is expected >= 0.
    """
    alpha = np.asarray(slip_angle, dtype=float)
    load = np.maximum(np.asarray(vertical_load, dtype=float), 0.0)
    stiffness = np.asarray(cornering_stiffness, dtype=float)
    mu = np.asarray(friction_coefficient, dtype=float)

    tan_alpha = np.tan(alpha)
    u = stiffness * tan_alpha  # the linear force magnitude, C_alpha tan(alpha) [N]
    size = np.abs(u)
    q = 0.5 * mu * load  # lambda = q / |u|
    adhesion = (size <= q) | (size == 0.0)
    # Safe divisors: the sliding branch has |u| > 0, hence tan(alpha) != 0 and C_alpha != 0.
    size_safe = np.where(adhesion, 1.0, size)
    tan_safe = np.where(adhesion, 1.0, tan_alpha)
    stiffness_safe = np.where(adhesion, 1.0, stiffness)
    sec_squared = 1.0 + tan_alpha * tan_alpha  # d tan(alpha) / d alpha
    sign_u = np.sign(u)
    q_squared = q * q

    force = np.where(adhesion, -u, -sign_u * (2.0 * q - q_squared / size_safe))
    d_slip_angle = np.where(
        adhesion,
        -stiffness * sec_squared,
        -q_squared * sec_squared / (stiffness_safe * tan_safe * tan_safe),
    )
    d_cornering_stiffness = np.where(
        adhesion, -tan_alpha, -q_squared / (stiffness_safe * stiffness_safe * tan_safe)
    )
    d_friction_coefficient = np.where(adhesion, 0.0, -sign_u * load * (1.0 - q / size_safe))
    return DugoffLateral(force, d_slip_angle, d_cornering_stiffness, d_friction_coefficient)


def dugoff_lateral_force_scalar(
    slip_angle: float,
    vertical_load: float,
    cornering_stiffness: float,
    friction_coefficient: float,
) -> tuple[float, float, float, float]:
    """:func:`dugoff_lateral_force` for one tyre or axle: the same equations, branch by branch.

    Returns (Fy [N], dFy/d alpha [N/rad], dFy/dC_alpha [rad], dFy/d mu [N]) as floats; the
    arguments and the equations are those of :func:`dugoff_lateral_force`. This is the scalar
    form numba compiles into the ``dugoff-ekf`` kernel (:mod:`observers.kernels.compiled`
    registers it with ``numba.extending.register_jitable``); it is plain arithmetic on floats,
    and runs as ordinary Python too. Tests check it agrees with :func:`dugoff_lateral_force`.
    """
    alpha = slip_angle
    load = max(vertical_load, 0.0)
    stiffness = cornering_stiffness
    tan_alpha = math.tan(alpha)
    u = stiffness * tan_alpha  # the linear force magnitude, C_alpha tan(alpha) [N]
    size = abs(u)
    q = 0.5 * friction_coefficient * load  # lambda = q / |u|
    sec_squared = 1.0 + tan_alpha * tan_alpha  # d tan(alpha) / d alpha
    if size <= q or size == 0.0:  # adhesion, lambda >= 1
        return -u, -stiffness * sec_squared, -tan_alpha, 0.0
    sign_u = 1.0 if u > 0.0 else -1.0  # sliding: |u| > 0
    q_squared = q * q
    return (
        -sign_u * (2.0 * q - q_squared / size),
        -q_squared * sec_squared / (stiffness * tan_alpha * tan_alpha),
        -q_squared / (stiffness * stiffness * tan_alpha),
        -sign_u * load * (1.0 - q / size),
    )


class DugoffTyre(TyreModel):
    """Dugoff tyre with constant stiffnesses and friction coefficient (ISO signs).

    cornering_stiffness C_alpha [N/rad] (> 0), slip_stiffness C_kappa [N] per unit slip
    ratio (> 0), friction_coefficient mu [-] (> 0). Camber has no effect. See the module
    docstring for the equations; the constructor values are kept as
    ``nominal_cornering_stiffness``, ``nominal_slip_stiffness``, ``friction_coefficient``.
    """

    def __init__(
        self,
        cornering_stiffness: float,
        slip_stiffness: float,
        friction_coefficient: float,
    ) -> None:
        self.nominal_cornering_stiffness = positive(
            "cornering_stiffness", cornering_stiffness, "N/rad"
        )
        self.nominal_slip_stiffness = positive("slip_stiffness", slip_stiffness, "N")
        self.friction_coefficient = positive("friction_coefficient", friction_coefficient, "-")

    def __repr__(self) -> str:
        return (
            f"DugoffTyre(cornering_stiffness={self.nominal_cornering_stiffness!r}, "
            f"slip_stiffness={self.nominal_slip_stiffness!r}, "
            f"friction_coefficient={self.friction_coefficient!r})"
        )

    def forces(
        self,
        vertical_load: ArrayLike,
        slip_angle: ArrayLike,
        slip_ratio: ArrayLike,
        camber: ArrayLike = 0.0,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Combined-slip Dugoff forces ``(Fx, Fy)`` [N]; camber [rad] is ignored."""
        load = np.maximum(np.asarray(vertical_load, dtype=float), 0.0)
        kappa = np.asarray(slip_ratio, dtype=float)
        alpha = np.asarray(slip_angle, dtype=float)
        shape = np.broadcast_shapes(load.shape, kappa.shape, alpha.shape, np.shape(camber))

        linear_x = self.nominal_slip_stiffness * kappa  # C_k kappa [N]
        linear_y = self.nominal_cornering_stiffness * np.tan(alpha)  # C_a tan(alpha) [N]
        sigma = np.hypot(linear_x, linear_y)
        rolling = np.maximum(1.0 + kappa, 0.0)  # (1 + kappa), clipped at a locked wheel
        peak = self.friction_coefficient * load  # mu Fz [N]
        q = 0.5 * peak * rolling  # lambda = q / sigma
        adhesion = (sigma <= q) | (sigma == 0.0)
        rolling_safe = np.where(adhesion & (rolling > 0.0), rolling, 1.0)
        sigma_safe = np.where(adhesion, 1.0, sigma)
        g = np.where(
            adhesion,
            1.0 / rolling_safe,  # f(lambda) = 1
            peak * (2.0 * sigma_safe - q) / (2.0 * sigma_safe * sigma_safe),  # f / (1 + kappa)
        )
        Fx = np.broadcast_to(linear_x * g, shape).copy()
        Fy = np.broadcast_to(-linear_y * g, shape).copy()
        return Fx, Fy

    def cornering_stiffness(self, vertical_load: ArrayLike, camber: ArrayLike = 0.0) -> np.ndarray:
        """C_alpha [N/rad], the same at every load (slope of Fy at zero slip)."""
        shape = np.broadcast_shapes(np.shape(vertical_load), np.shape(camber))
        return np.full(shape, self.nominal_cornering_stiffness)

    def slip_stiffness(self, vertical_load: ArrayLike, camber: ArrayLike = 0.0) -> np.ndarray:
        """C_kappa [N], the same at every load (slope of Fx at zero slip)."""
        shape = np.broadcast_shapes(np.shape(vertical_load), np.shape(camber))
        return np.full(shape, self.nominal_slip_stiffness)
