"""Tyre force models and Magic Formula property files (.tir) for truthsim.

Models (all :class:`TyreModel`, ISO sign convention, vectorised over wheels):

* :class:`MagicFormulaTyre` — MF 5.2 / PAC2002, pure and combined slip, from a .tir file;
* :class:`LinearTyre` — ``Fy = -C_alpha alpha``, ``Fx = C_kappa kappa``;
* :class:`DugoffTyre` — Dugoff's saturating model; :func:`dugoff_lateral_force` gives the
  pure lateral force with exact partial derivatives (for an EKF Jacobian).

Linear range of a Magic Formula tyre (:mod:`tyres.linear_range`): the centred pure-slip lateral
curve, its peak, where it departs from Kyα·α (:func:`~tyres.linear_range.linear_range_limits`)
and the slip angle for a lateral force. Road friction:
:meth:`MagicFormulaTyre.with_friction_scaling` (λμx, λμy).

Property files: :func:`read_tir` returns a :class:`TirFile`. The project's own files (the
paper's tyres) are in :data:`DATA_DIR`: :data:`PAPER_FRONT_TYRE_FILE`,
:data:`PAPER_REAR_TYRE_FILE`.

This package imports nothing else of the project (numpy and the standard library; numba in
:mod:`tyres.magic_formula_kernel`, the compiled forces of the truth model's hot loop).
"""

from pathlib import Path

from .base import TyreModel
from .dugoff import DugoffLateral, DugoffTyre, dugoff_lateral_force
from .linear import LinearTyre
from .magic_formula import (
    COMBINED_SLIP_COEFFICIENTS,
    SCALING_FACTORS,
    CombinedSlipCoefficients,
    LateralFactors,
    LongitudinalFactors,
    MagicFormulaCoefficients,
    MagicFormulaTyre,
)
from .tir import (
    MissingCoefficientError,
    TirError,
    TirFile,
    TirFormatError,
    TirTable,
    TirUnitError,
    TirValueError,
    read_tir,
)

#: Folder of the project's .tir files.
DATA_DIR: Path = Path(__file__).resolve().parent / "data"
#: The paper's front tyre, 215/45 ZR18 (Reina & Messina 2019, Table 4).
PAPER_FRONT_TYRE_FILE: Path = DATA_DIR / "paper_front_215_45ZR18.tir"
#: The paper's rear tyre, 275/40 ZR18 (Reina & Messina 2019, Table 4).
PAPER_REAR_TYRE_FILE: Path = DATA_DIR / "paper_rear_275_40ZR18.tir"

__all__ = [
    "COMBINED_SLIP_COEFFICIENTS",
    "DATA_DIR",
    "PAPER_FRONT_TYRE_FILE",
    "PAPER_REAR_TYRE_FILE",
    "SCALING_FACTORS",
    "CombinedSlipCoefficients",
    "DugoffLateral",
    "DugoffTyre",
    "LateralFactors",
    "LinearTyre",
    "LongitudinalFactors",
    "MagicFormulaCoefficients",
    "MagicFormulaTyre",
    "MissingCoefficientError",
    "TirError",
    "TirFile",
    "TirFormatError",
    "TirTable",
    "TirUnitError",
    "TirValueError",
    "TyreModel",
    "dugoff_lateral_force",
    "read_tir",
]
