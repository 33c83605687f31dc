"""Linear tyre: forces proportional to slip, ``Fy = -C_alpha alpha``, ``Fx = C_kappa kappa``.

The single-track observer model of the paper uses exactly this tyre (per axle). By default
the stiffnesses are constant (load-independent). With ``reference_load`` given they scale
in proportion to the vertical load, ``C(Fz) = C Fz / reference_load`` — a common
first-order model of load sensitivity, off unless asked for.

Sign convention: ISO, see :mod:`tyres.base`.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from truthsim.core.checks import positive

from .base import TyreModel

__all__ = ["LinearTyre"]


class LinearTyre(TyreModel):
    """Tyre with forces linear in slip: ``Fy = -C_alpha alpha`` [N], ``Fx = C_kappa kappa`` [N].

    cornering_stiffness: C_alpha [N/rad] (> 0); slip_stiffness: C_kappa [N] per unit slip
    ratio (> 0); reference_load [N]: if given, both stiffnesses are the values at this load
    and scale with ``vertical_load / reference_load``; if None (default) they are constant.
    Camber has no effect.

    The constructor values are kept as ``nominal_cornering_stiffness``,
    ``nominal_slip_stiffness`` and ``reference_load``.
    """

    def __init__(
        self,
        cornering_stiffness: float,
        slip_stiffness: float,
        reference_load: float | None = None,
    ) -> None:
        self.nominal_cornering_stiffness = positive(
            "cornering_stiffness", cornering_stiffness, "N/rad"
        )
        self.nominal_slip_stiffness = positive("slip_stiffness", slip_stiffness, "N")
        self.reference_load = (
            None if reference_load is None else positive("reference_load", reference_load, "N")
        )

    def __repr__(self) -> str:
        return (
            f"LinearTyre(cornering_stiffness={self.nominal_cornering_stiffness!r}, "
            f"slip_stiffness={self.nominal_slip_stiffness!r}, "
            f"reference_load={self.reference_load!r})"
        )

    def _load_factor(self, vertical_load: ArrayLike) -> np.ndarray:
        """1 for constant stiffness, else ``max(Fz, 0) / reference_load``."""
        load = np.asarray(vertical_load, dtype=float)
        if self.reference_load is None:
            return np.ones_like(load)
        return np.maximum(load, 0.0) / self.reference_load

    def forces(
        self,
        vertical_load: ArrayLike,
        slip_angle: ArrayLike,
        slip_ratio: ArrayLike,
        camber: ArrayLike = 0.0,
    ) -> tuple[np.ndarray, np.ndarray]:
        """``(Fx, Fy) = (C_kappa kappa, -C_alpha alpha)`` [N]; camber [rad] is ignored."""
        factor = self._load_factor(vertical_load)
        alpha = np.asarray(slip_angle, dtype=float)
        kappa = np.asarray(slip_ratio, dtype=float)
        shape = np.broadcast_shapes(factor.shape, alpha.shape, kappa.shape, np.shape(camber))
        longitudinal = np.broadcast_to(self.nominal_slip_stiffness * factor * kappa, shape)
        lateral = np.broadcast_to(-self.nominal_cornering_stiffness * factor * alpha, shape)
        return longitudinal.copy(), lateral.copy()

    def cornering_stiffness(self, vertical_load: ArrayLike, camber: ArrayLike = 0.0) -> np.ndarray:
        """C_alpha [N/rad] at the given load (constant unless ``reference_load`` is set)."""
        factor = self._load_factor(vertical_load)
        shape = np.broadcast_shapes(factor.shape, np.shape(camber))
        return np.broadcast_to(self.nominal_cornering_stiffness * factor, shape).copy()

    def slip_stiffness(self, vertical_load: ArrayLike, camber: ArrayLike = 0.0) -> np.ndarray:
        """C_kappa [N] at the given load (constant unless ``reference_load`` is set)."""
        factor = self._load_factor(vertical_load)
        shape = np.broadcast_shapes(factor.shape, np.shape(camber))
        return np.broadcast_to(self.nominal_slip_stiffness * factor, shape).copy()
