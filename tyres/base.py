"""The tyre-model interface shared by every tyre in this package.

Sign convention (ISO 8855 / TYDEX-W, as used by MF-Tyre property files):
wheel axes x forward, y left, z up.

* slip angle ``alpha = atan(V_sy / |V_x|)`` [rad], where ``V_sy`` is the lateral velocity
  of the wheel centre in wheel axes: a wheel sliding to the left has ``alpha > 0``;
* slip ratio ``kappa = (Omega * R_e - V_x) / |V_x|`` [-]: ``kappa > 0`` when driving;
* lateral force ``F_y`` opposes the slip: ``F_y < 0`` for ``alpha > 0`` (``PKY1 < 0``);
* longitudinal force ``F_x > 0`` for ``kappa > 0``.

``cornering_stiffness`` is reported as a positive magnitude [N/rad], so that at small
slip ``F_y = -cornering_stiffness * alpha``.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import ClassVar

import numpy as np
from numpy.typing import ArrayLike


class TyreModel(ABC):
    """A steady-state tyre force model, evaluated for any number of wheels at once.

    Every argument broadcasts with numpy rules, so a (4,) array evaluates the four wheels of a
    car in one call.
    """

    #: True for a tyre whose friction limit a road can scale: :meth:`with_friction_scaling`
    #: then gives the same tyre on a road of any relative friction > 0. False (the default):
    #: only the tyre data's own road, factor 1
    scales_friction: ClassVar[bool] = False

    def with_friction_scaling(self, factor: float) -> TyreModel:
        """The same tyre on a road of relative friction ``factor`` (1 = the tyre data's grip).
        The default, for a tyre that cannot scale its friction: itself for factor 1, else
        ValueError naming the tyre. A tyre with ``scales_friction`` overrides it."""
        if factor == 1.0:
            return self
        raise ValueError(
            f"{type(self).__name__} cannot scale its friction: road friction {factor!r} "
            "needs a tyre with scales_friction (tyres.magic_formula.MagicFormulaTyre)"
        )

    @abstractmethod
    def forces(
        self,
        vertical_load: ArrayLike,
        slip_angle: ArrayLike,
        slip_ratio: ArrayLike,
        camber: ArrayLike = 0.0,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Longitudinal and lateral tyre force ``(F_x, F_y)`` [N] in wheel axes.

        vertical_load [N] (>= 0), slip_angle [rad], slip_ratio [-], camber [rad].
        """

    @abstractmethod
    def cornering_stiffness(self, vertical_load: ArrayLike, camber: ArrayLike = 0.0) -> np.ndarray:
        """Cornering stiffness magnitude ``|dF_y/d alpha|`` at zero slip [N/rad]."""
