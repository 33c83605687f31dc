"""The Magic Formula compiled: :mod:`tyres.magic_formula_equations` for numba, the hot loop
of the 7-DOF truth.

The equations are written once, in :mod:`tyres.magic_formula_equations` (Pacejka, *Tyre and
Vehicle Dynamics*, 2nd ed., ch. 4), and :class:`~tyres.magic_formula.MagicFormulaTyre` calls
them on numpy arrays. Importing this module registers them with numba
(``numba.extending.register_jitable``), so that compiled code calls them on plain floats,
one wheel at a time (no fastmath: IEEE arithmetic in program order).

The parameter record: :func:`coefficient_record` copies a tyre's
:attr:`~tyres.magic_formula.MagicFormulaTyre.parameters` (its coefficients by file name, the
reference load Fz0' = LFZO FNOMIN [N] and the flags ``combined_slip`` and ``mirrored``, 1.0 /
0.0) into a one-element numpy record array of :data:`COEFFICIENT_DTYPE`; compiled code reads
it field by field (``record[0].PKY1`` …).

Units: load and forces [N], slip angle and camber [rad], slip ratio [-].
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numba.extending import register_jitable

from . import magic_formula_equations as equations
from .magic_formula import PARAMETER_FIELDS, MagicFormulaTyre

__all__ = ["COEFFICIENT_DTYPE", "coefficient_record", "magic_formula_forces"]

#: one record of everything the compiled forces need, every field a float64
COEFFICIENT_DTYPE = np.dtype([(name, np.float64) for name in PARAMETER_FIELDS])

for _function in (
    equations.magic_sine,
    equations.magic_cosine,
    equations.normalised_load_increment,
    equations.longitudinal_terms,
    equations.pure_longitudinal_force,
    equations.lateral_terms,
    equations.pure_lateral_force,
    equations.combined_slip_weights,
    equations.kappa_induced_side_force,
    equations.forces,
):
    register_jitable(_function)

#: (F_x, F_y) [N] of one wheel in wheel axes, :func:`tyres.magic_formula_equations.forces`
#: compiled: magic_formula_forces(record[0], vertical_load, slip_angle, slip_ratio, camber);
#: numba caches it beside magic_formula_equations.py and notices an edit of that file
magic_formula_forces = njit(cache=True)(equations.forces)


def coefficient_record(tyre: MagicFormulaTyre) -> np.ndarray:
    """The tyre's parameter record as a one-element record array of :data:`COEFFICIENT_DTYPE`
    (read it in compiled code as ``record[0].PKY1`` …)."""
    if not isinstance(tyre, MagicFormulaTyre):
        raise TypeError(f"tyre = {tyre!r}: expected MagicFormulaTyre")
    record = np.zeros(1, dtype=COEFFICIENT_DTYPE)
    for name in PARAMETER_FIELDS:
        record[name] = getattr(tyre.parameters, name)
    return record
