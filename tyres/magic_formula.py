"""Magic Formula tyre, MF 5.2 / PAC2002 family ("PAC96" steady state): forces Fx, Fy.

Equations: H. B. Pacejka, *Tyre and Vehicle Dynamics*, ch. 4, §4.3.2 (equation numbers as
in the 2nd ed., 2006), in the MF 5.2 / PAC2002 form (Pacejka 2012, §4.3; the tyre pages
of docs/models/truth-models.md):

* pure longitudinal slip, eqs (4.E9)-(4.E18);
* pure lateral slip, eqs (4.E19)-(4.E30), with the PAC2002 cornering stiffness
  ``Kya = PKY1 Fz0' sin(2 atan(Fz / (PKY2 Fz0'))) (1 - PKY3 |gamma|) LKY``
  (the book's later pKy4..pKy7 and turn-slip factors zeta are not part of MF 5.2);
* combined slip, eqs (4.E50)-(4.E57) for Fx and (4.E58)-(4.E67) for Fy.

Where Pacejka puts them: the vertical shifts SVx, SVy are added *outside* the sine, the
horizontal shifts SHx, SHy are added to the slip (``kappa_x = kappa + SHx``,
``alpha_y = alpha + SHy``).

Details fixed here (all identical to the README equations while the factors are 1):

* ``Cx = PCX1 LCX`` and ``Cy = PCY1 LCY`` (the book's lambda_C factors);
* camber is scaled as in MF-Tyre 5.2: ``gamma_x = gamma LGAX`` (used in mu_x) and
  ``gamma_y = gamma LGAY`` (used in Kya, SHy, SVy, mu_y, Ey, DVyk);
* every curvature factor is clipped at 1: Ex, Ey (README) and also Exa, Eyk (book);
* ``Bx = Kxk / (Cx Dx + eps)``, ``By = Kya / (Cy Dy + eps)`` with eps = 1e-9 N (the
  book's epsilon), so a wheel with zero load gives zero force instead of 0/0;
* a negative vertical load (wheel off the ground) is treated as zero load: zero force.

Scaling factors (lambda) missing from a file default to 1; PDX3 (camber effect on mu_x,
absent from many PAC2002 files, e.g. the chrono sedan file) defaults to 0. Every name that
was defaulted is listed in :attr:`MagicFormulaCoefficients.defaulted`. Any other
coefficient the model needs and the file lacks is an error naming it and the file.

Combined slip: the R* coefficients come as a set. A file without any of them is
pure-slip data; :meth:`MagicFormulaTyre.from_tir` then refuses to build the tyre unless
``combined_slip=False`` is passed, in which case ``forces`` returns the pure-slip forces
``Fx = Fx0(kappa)``, ``Fy = Fy0(alpha)`` and ``tyre.combined_slip`` is False. A file with
only part of the set is an error (names the missing ones).

Mounting side: a .tir file describes the tyre on the side named by TYRESIDE; pass
``mirrored=True`` for the same tyre on the other side of the car (offsets change sign).

Units: loads and forces [N], slip angle and camber [rad], slip ratio [-], radius [m].
Sign convention: ISO / TYDEX-W, see :mod:`tyres.base` (PKY1 < 0).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from types import SimpleNamespace
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from . import magic_formula_equations as equations
from .base import TyreModel
from .tir import MissingCoefficientError, TirFile, TirValueError, read_tir

__all__ = [
    "COMBINED_SLIP_COEFFICIENTS",
    "CombinedSlipCoefficients",
    "LateralFactors",
    "LongitudinalFactors",
    "MagicFormulaCoefficients",
    "MagicFormulaTyre",
    "SCALING_FACTORS",
]


#: PROPERTY_FILE_FORMAT values whose equations are the MF 5.2 / PAC2002 set used here.
SUPPORTED_FILE_FORMATS = frozenset({"PAC2002", "PAC96", "MF_05", "MF_52"})

#: Scaling factors read from a file (default 1 when absent).
SCALING_FACTORS = (
    "LFZO",
    "LCX",
    "LMUX",
    "LEX",
    "LKX",
    "LHX",
    "LVX",
    "LGAX",
    "LCY",
    "LMUY",
    "LEY",
    "LKY",
    "LHY",
    "LVY",
    "LGAY",
    "LXAL",
    "LYKA",
    "LVYKA",
)

#: Coefficients that default to 0 when absent from a file (listed in ``defaulted``).
ZERO_DEFAULT_COEFFICIENTS = ("PDX3",)

#: The combined-slip set: all present, or none (pure-slip data).
COMBINED_SLIP_COEFFICIENTS = (
    "RBX1",
    "RBX2",
    "RCX1",
    "REX1",
    "REX2",
    "RHX1",
    "RBY1",
    "RBY2",
    "RBY3",
    "RCY1",
    "REY1",
    "REY2",
    "RHY1",
    "RHY2",
    "RVY1",
    "RVY2",
    "RVY3",
    "RVY4",
    "RVY5",
    "RVY6",
)


def _check_finite(owner: object, source: str) -> None:
    """Every field of a coefficient dataclass must be a finite real number; store floats."""
    for item in fields(owner):  # type: ignore[arg-type]
        if item.name in ("source", "defaulted", "combined"):
            continue
        value = getattr(owner, item.name)
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise TirValueError(f"{source}: {item.name} = {value!r}: expected a real number")
        if not math.isfinite(value):
            raise TirValueError(f"{source}: {item.name} = {value!r}: expected a finite number")
        object.__setattr__(owner, item.name, float(value))


@dataclass(frozen=True)
class CombinedSlipCoefficients:
    """Combined-slip coefficients (Pacejka eqs 4.E50-4.E67), names as in the .tir file."""

    RBX1: float  # slope factor for combined-slip Fx reduction [-]
    RBX2: float  # variation of slope of Fx reduction with kappa [-]
    RCX1: float  # shape factor for combined-slip Fx reduction [-]
    REX1: float  # curvature factor of combined Fx [-]
    REX2: float  # curvature factor of combined Fx with load [-]
    RHX1: float  # shift factor for combined-slip Fx reduction [rad]
    RBY1: float  # slope factor for combined Fy reduction [-]
    RBY2: float  # variation of slope of Fy reduction with alpha [-]
    RBY3: float  # shift term for alpha in slope of Fy reduction [rad]
    RCY1: float  # shape factor for combined Fy reduction [-]
    REY1: float  # curvature factor of combined Fy [-]
    REY2: float  # curvature factor of combined Fy with load [-]
    RHY1: float  # shift factor for combined Fy reduction [-]
    RHY2: float  # shift factor for combined Fy reduction with load [-]
    RVY1: float  # kappa-induced side force SVyk/(mu_y Fz) at nominal load [-]
    RVY2: float  # variation of SVyk/(mu_y Fz) with load [-]
    RVY3: float  # variation of SVyk/(mu_y Fz) with camber [1/rad]
    RVY4: float  # variation of SVyk/(mu_y Fz) with alpha [1/rad]
    RVY5: float  # variation of SVyk/(mu_y Fz) with kappa [-]
    RVY6: float  # variation of SVyk/(mu_y Fz) with atan(kappa) [-]
    source: str = "<coefficients>"

    def __post_init__(self) -> None:
        _check_finite(self, self.source)


@dataclass(frozen=True)
class MagicFormulaCoefficients:
    """Validated MF 5.2 / PAC2002 coefficients; coefficient names as in the .tir file.

    nominal_load is FNOMIN [N], unloaded_radius is UNLOADED_RADIUS [m]. ``combined`` is
    None for pure-slip data. ``source`` names where the numbers came from (used in error
    messages); ``defaulted`` lists the names that were absent from the file and defaulted.
    """

    nominal_load: float
    unloaded_radius: float
    # pure longitudinal slip, eqs (4.E9)-(4.E18)
    PCX1: float  # shape factor Cfx [-]
    PDX1: float  # longitudinal friction mu_x at nominal load [-]
    PDX2: float  # variation of mu_x with load [-]
    PEX1: float  # curvature Efx at nominal load [-]
    PEX2: float  # variation of Efx with load [-]
    PEX3: float  # variation of Efx with load squared [-]
    PEX4: float  # factor in Efx while driving [-]
    PKX1: float  # slip stiffness Kfx/Fz at nominal load [-]
    PKX2: float  # variation of Kfx/Fz with load [-]
    PKX3: float  # exponent in Kfx/Fz with load [-]
    PHX1: float  # horizontal shift SHx at nominal load [-]
    PHX2: float  # variation of SHx with load [-]
    PVX1: float  # vertical shift SVx/Fz at nominal load [-]
    PVX2: float  # variation of SVx/Fz with load [-]
    # pure lateral slip, eqs (4.E19)-(4.E30)
    PCY1: float  # shape factor Cfy [-]
    PDY1: float  # lateral friction mu_y at nominal load [-]
    PDY2: float  # variation of mu_y with load [-]
    PDY3: float  # variation of mu_y with camber squared [1/rad^2]
    PEY1: float  # curvature Efy at nominal load [-]
    PEY2: float  # variation of Efy with load [-]
    PEY3: float  # zero-order camber dependency of Efy [-]
    PEY4: float  # variation of Efy with camber [1/rad]
    PKY1: float  # maximum of Kfy/Fznom [-] (ISO: negative)
    PKY2: float  # load at which Kfy reaches its maximum, /Fznom [-]
    PKY3: float  # variation of Kfy/Fznom with camber [1/rad]
    PHY1: float  # horizontal shift SHy at nominal load [rad]
    PHY2: float  # variation of SHy with load [rad]
    PHY3: float  # variation of SHy with camber [-]
    PVY1: float  # vertical shift SVy/Fz at nominal load [-]
    PVY2: float  # variation of SVy/Fz with load [-]
    PVY3: float  # variation of SVy/Fz with camber [1/rad]
    PVY4: float  # variation of SVy/Fz with camber and load [1/rad]
    PDX3: float = 0.0  # variation of mu_x with camber squared [1/rad^2]
    # scaling factors (lambda), 1 = as measured
    LFZO: float = 1.0  # nominal (rated) load
    LCX: float = 1.0  # Fx shape factor
    LMUX: float = 1.0  # Fx peak friction coefficient
    LEX: float = 1.0  # Fx curvature factor
    LKX: float = 1.0  # Fx slip stiffness
    LHX: float = 1.0  # Fx horizontal shift
    LVX: float = 1.0  # Fx vertical shift
    LGAX: float = 1.0  # camber for Fx
    LCY: float = 1.0  # Fy shape factor
    LMUY: float = 1.0  # Fy peak friction coefficient
    LEY: float = 1.0  # Fy curvature factor
    LKY: float = 1.0  # Fy cornering stiffness
    LHY: float = 1.0  # Fy horizontal shift
    LVY: float = 1.0  # Fy vertical shift
    LGAY: float = 1.0  # camber for Fy
    LXAL: float = 1.0  # alpha influence on Fx (combined slip)
    LYKA: float = 1.0  # kappa influence on Fy (combined slip)
    LVYKA: float = 1.0  # kappa-induced Fy (combined slip)
    combined: CombinedSlipCoefficients | None = None
    source: str = "<coefficients>"
    defaulted: tuple[str, ...] = field(default=())

    def __post_init__(self) -> None:
        _check_finite(self, self.source)
        if self.combined is not None and not isinstance(self.combined, CombinedSlipCoefficients):
            raise TypeError(
                f"{self.source}: combined = {self.combined!r}: expected "
                "CombinedSlipCoefficients or None"
            )
        positive = {
            "nominal_load": "FNOMIN [N]",
            "unloaded_radius": "UNLOADED_RADIUS [m]",
            "LFZO": "nominal load scaling",
            "PCX1": "Fx shape factor",
            "PCY1": "Fy shape factor",
            "LCX": "Fx shape scaling",
            "LCY": "Fy shape scaling",
            "PDX1": "Fx friction",
            "PDY1": "Fy friction",
            "LMUX": "Fx friction scaling",
            "LMUY": "Fy friction scaling",
            "PKX1": "Fx slip stiffness",
            "PKY2": "load of maximum cornering stiffness",
        }
        for name, meaning in positive.items():
            value = getattr(self, name)
            if value <= 0.0:
                raise TirValueError(f"{self.source}: {name} = {value!r} ({meaning}): expected > 0")
        if self.PKY1 >= 0.0:
            raise TirValueError(
                f"{self.source}: PKY1 = {self.PKY1!r}: expected < 0 (ISO sign convention, "
                "Fy < 0 for alpha > 0; a published magnitude pKy1 > 0 must be negated)"
            )

    @property
    def reference_load(self) -> float:
        """Adapted nominal load Fz0' = LFZO FNOMIN [N], eq. (4.E1)."""
        return self.LFZO * self.nominal_load

    @classmethod
    def from_tir(cls, tir: TirFile | str | Path) -> MagicFormulaCoefficients:
        """Coefficients from a .tir file (a path, or a :class:`~tyres.tir.TirFile`).

        Raises MissingCoefficientError naming every missing coefficient and the file.
        """
        if not isinstance(tir, TirFile):
            tir = read_tir(tir)
        source = str(tir.path)
        _check_file_format(tir)

        required = [
            item.name
            for item in fields(cls)
            if item.name
            not in ("combined", "source", "defaulted", "nominal_load", "unloaded_radius")
            and item.name not in SCALING_FACTORS
            and item.name not in ZERO_DEFAULT_COEFFICIENTS
        ]
        missing = [name for name in ("FNOMIN", "UNLOADED_RADIUS", *required) if name not in tir]
        if missing:
            raise MissingCoefficientError(
                f"{source}: coefficient(s) {', '.join(missing)} missing; the MF 5.2 model "
                "needs them"
            )

        values: dict[str, float] = {name: tir.get_number(name) for name in required}
        defaulted: list[str] = []
        for name in (*SCALING_FACTORS, *ZERO_DEFAULT_COEFFICIENTS):
            if name in tir:
                values[name] = tir.get_number(name)
            else:
                defaulted.append(name)

        present = [name for name in COMBINED_SLIP_COEFFICIENTS if name in tir]
        combined = None
        if present:
            absent = [name for name in COMBINED_SLIP_COEFFICIENTS if name not in tir]
            if absent:
                raise MissingCoefficientError(
                    f"{source}: combined-slip coefficient(s) {', '.join(absent)} missing "
                    f"(the file has {', '.join(present)}); give the whole R* set or none"
                )
            combined = CombinedSlipCoefficients(
                **{name: tir.get_number(name) for name in COMBINED_SLIP_COEFFICIENTS},
                source=source,
            )

        return cls(
            nominal_load=tir.get_number("FNOMIN"),
            unloaded_radius=tir.get_number("UNLOADED_RADIUS"),
            combined=combined,
            source=source,
            defaulted=tuple(defaulted),
            **values,
        )


def _check_file_format(tir: TirFile) -> None:
    file_format = tir.get("PROPERTY_FILE_FORMAT", None)
    if file_format is not None and str(file_format).upper() not in SUPPORTED_FILE_FORMATS:
        raise TirValueError(
            f"{tir.path}: PROPERTY_FILE_FORMAT = {file_format!r} is not supported; expected one "
            f"of {', '.join(sorted(SUPPORTED_FILE_FORMATS))} (MF 5.2 / PAC2002 equations)"
        )
    fit_type = tir.get("FITTYP", None)
    if isinstance(fit_type, float) and fit_type >= 60:
        raise TirValueError(
            f"{tir.path}: FITTYP = {fit_type:g} is an MF 6.x file; only MF 5.2 / PAC2002 "
            "equations are implemented"
        )


class LateralFactors(NamedTuple):
    """Pure-lateral Magic Formula factors at a load and camber (Pacejka 4.E19-4.E30).

    stiffness: Kya = By Cy Dy, signed (ISO: negative) [N/rad]; shape_factor Cy [-];
    peak_factor Dy [N]; horizontal_shift SHy [rad]; vertical_shift SVy [N].
    """

    stiffness: np.ndarray
    shape_factor: np.ndarray
    peak_factor: np.ndarray
    horizontal_shift: np.ndarray
    vertical_shift: np.ndarray


class LongitudinalFactors(NamedTuple):
    """Pure-longitudinal factors (Pacejka 4.E9-4.E18).

    stiffness: Kxk = Bx Cx Dx [N] (per unit slip ratio); shape_factor Cx [-]; peak_factor
    Dx [N]; horizontal_shift SHx [-]; vertical_shift SVx [N].
    """

    stiffness: np.ndarray
    shape_factor: np.ndarray
    peak_factor: np.ndarray
    horizontal_shift: np.ndarray
    vertical_shift: np.ndarray


def _common_shape(first: np.ndarray, second: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Both arrays broadcast to their common shape (fresh, writeable arrays)."""
    shape = np.broadcast_shapes(np.shape(first), np.shape(second))
    return np.broadcast_to(first, shape).copy(), np.broadcast_to(second, shape).copy()


#: the numeric fields of MagicFormulaCoefficients, in declaration order
FILE_COEFFICIENTS = tuple(
    item.name
    for item in fields(MagicFormulaCoefficients)
    if item.name not in ("combined", "source", "defaulted")
)
#: the names of a tyre's parameter record (:attr:`MagicFormulaTyre.parameters`), in order
PARAMETER_FIELDS = (
    "reference_load", "combined_slip", "mirrored", *FILE_COEFFICIENTS,
    *COMBINED_SLIP_COEFFICIENTS,
)  # fmt: skip


def parameter_values(
    coefficients: MagicFormulaCoefficients, combined_slip: bool, mirrored: bool
) -> dict[str, float]:
    """The parameter record of a tyre as {name: float}, names :data:`PARAMETER_FIELDS`:
    reference load LFZO FNOMIN [N], the flags as 1.0 / 0.0, the file's coefficients and
    the combined-slip ones (0.0 for pure-slip data, then unused)."""
    values = {
        "reference_load": float(coefficients.reference_load),
        "combined_slip": 1.0 if combined_slip else 0.0,
        "mirrored": 1.0 if mirrored else 0.0,
    }
    for name in FILE_COEFFICIENTS:
        values[name] = float(getattr(coefficients, name))
    for name in COMBINED_SLIP_COEFFICIENTS:
        combined = coefficients.combined
        values[name] = 0.0 if combined is None else float(getattr(combined, name))
    return values


class MagicFormulaTyre(TyreModel):
    """MF 5.2 / PAC2002 steady-state tyre (forces only, no moments, no relaxation).

    Build it with :meth:`from_tir` or from a :class:`MagicFormulaCoefficients`. All methods
    take numpy arrays that broadcast together (e.g. the four wheels at once) and return
    arrays (numpy scalars for scalar input).

    combined_slip: True (default) gives combined-slip forces and needs the R* coefficients;
    False gives the pure-slip forces Fx0(kappa), Fy0(alpha), chosen explicitly.
    mirrored: False (default) uses the characteristic as measured, on the side named by the
    file's TYRESIDE (all files here: LEFT). True gives the same tyre mounted on the other
    side of the car: ``Fy(alpha, kappa, gamma) = -Fy_file(-alpha, kappa, -gamma)``,
    ``Fx(alpha, kappa, gamma) = Fx_file(-alpha, kappa, -gamma)``, so that conicity and
    ply-steer offsets (PHY*, PVY*) change sign.

    Attributes: ``coefficients``; ``combined_slip``; ``mirrored``; ``nominal_load`` FNOMIN
    [N]; ``reference_load`` LFZO FNOMIN [N]; ``unloaded_radius`` [m].
    """

    #: the road scales its peak friction (LMUX, LMUY): :meth:`with_friction_scaling`
    scales_friction = True

    def __init__(
        self,
        coefficients: MagicFormulaCoefficients,
        combined_slip: bool = True,
        mirrored: bool = False,
    ) -> None:
        if not isinstance(coefficients, MagicFormulaCoefficients):
            raise TypeError(f"coefficients = {coefficients!r}: expected MagicFormulaCoefficients")
        if combined_slip and coefficients.combined is None:
            raise MissingCoefficientError(
                f"{coefficients.source}: no combined-slip coefficients "
                f"({', '.join(COMBINED_SLIP_COEFFICIENTS)}): this is pure-slip data; pass "
                "combined_slip=False to use pure-slip forces (Fx = Fx0, Fy = Fy0) knowingly"
            )
        self.coefficients = coefficients
        self.combined_slip = bool(combined_slip)
        self.mirrored = bool(mirrored)
        self.nominal_load = coefficients.nominal_load
        #: the flat parameter record the equations read (:mod:`tyres.magic_formula_equations`):
        #: every coefficient by its file name, ``reference_load``, ``combined_slip`` and
        #: ``mirrored`` (1.0 / 0.0); :func:`tyres.magic_formula_kernel.coefficient_record`
        #: copies it for compiled code
        self.parameters = SimpleNamespace(
            **parameter_values(coefficients, self.combined_slip, self.mirrored)
        )
        self.reference_load = coefficients.reference_load
        self.unloaded_radius = coefficients.unloaded_radius

    @classmethod
    def from_tir(
        cls, path: str | Path, combined_slip: bool = True, mirrored: bool = False
    ) -> MagicFormulaTyre:
        """Tyre from a .tir property file (see the module docstring for the rules)."""
        return cls(
            MagicFormulaCoefficients.from_tir(path),
            combined_slip=combined_slip,
            mirrored=mirrored,
        )

    def with_friction_scaling(self, factor: float) -> MagicFormulaTyre:
        """The same tyre on a road of relative friction ``factor`` (> 0, 1 = as measured):
        a copy whose peak-friction scaling factors are multiplied by it,
        LMUX' = factor · LMUX and LMUY' = factor · LMUY (Pacejka §4.3.2, the λμx, λμy of
        eqs 4.E13 and 4.E23).

        What that scales, in the MF 5.2 / PAC2002 equations of this module: the friction
        coefficients μx (4.E13) and μy (4.E23), hence the peak factors Dx = μx Fz (4.E12)
        and Dy = μy Fz (4.E22), the vertical shifts SVx (4.E18) and SVy (4.E29), which carry
        λμ, and in combined slip the κ-induced side force SVyk (4.E66-4.E67, ∝ μy).
        What it does not change: the slip stiffnesses Kxκ (4.E15) and Kyα (4.E25), so the
        cornering stiffness is the same and the stiffness factors Bx = Kxκ / (Cx Dx),
        By = Kyα / (Cy Dy) grow as 1 / factor; the shape Cx, Cy, the curvatures Ex, Ey and
        the horizontal shifts SHx, SHy. So the force curve keeps its slope at zero slip and
        saturates at ``factor`` times the force, at a smaller slip.
        """
        if isinstance(factor, bool) or not isinstance(factor, (int, float)):
            raise ValueError(f"friction factor = {factor!r}: expected a number > 0")
        if not (math.isfinite(factor) and factor > 0.0):
            raise ValueError(f"friction factor = {factor!r}: expected a finite number > 0")
        c = self.coefficients
        scaled = replace(c, LMUX=c.LMUX * factor, LMUY=c.LMUY * factor)
        return MagicFormulaTyre(scaled, combined_slip=self.combined_slip, mirrored=self.mirrored)

    def __repr__(self) -> str:
        return (
            f"MagicFormulaTyre({self.coefficients.source!r}, "
            f"combined_slip={self.combined_slip}, mirrored={self.mirrored})"
        )

    # ---------------------------------------------------------------- public interface

    def forces(
        self,
        vertical_load: ArrayLike,
        slip_angle: ArrayLike,
        slip_ratio: ArrayLike,
        camber: ArrayLike = 0.0,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Longitudinal and lateral force ``(Fx, Fy)`` [N], combined slip when enabled.

        vertical_load [N] (negative = wheel in the air: zero force), slip_angle [rad],
        slip_ratio [-], camber [rad]. Combined: Fx = Gxa Fx0 (4.E50),
        Fy = Gyk Fy0 + SVyk (4.E58).
        """
        camber = float(camber) if np.ndim(camber) == 0 else np.asarray(camber, dtype=float)
        Fx, Fy = equations.forces(
            self.parameters,
            np.asarray(vertical_load, dtype=float),
            np.asarray(slip_angle, dtype=float),
            np.asarray(slip_ratio, dtype=float),
            camber,
        )
        return (Fx, Fy) if self.combined_slip else _common_shape(Fx, Fy)

    def pure_slip_forces(
        self,
        vertical_load: ArrayLike,
        slip_angle: ArrayLike,
        slip_ratio: ArrayLike,
        camber: ArrayLike = 0.0,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Pure-slip forces ``(Fx0(kappa), Fy0(alpha))`` [N], eqs (4.E9) and (4.E19)."""
        Fz, alpha, kappa, gamma = self._inputs(vertical_load, slip_angle, slip_ratio, camber)
        c = self.parameters
        dfz = equations.normalised_load_increment(c, Fz)
        Fx0 = equations.pure_longitudinal_force(c, Fz, dfz, kappa, gamma * c.LGAX)
        Fy0, _ = equations.pure_lateral_force(c, Fz, dfz, alpha, gamma * c.LGAY)
        Fx0, Fy0 = _common_shape(Fx0, Fy0)
        return (Fx0, -Fy0) if self.mirrored else (Fx0, Fy0)

    def combined_slip_weights(
        self, vertical_load: ArrayLike, slip_angle: ArrayLike, slip_ratio: ArrayLike
    ) -> tuple[np.ndarray, np.ndarray]:
        """Weighting functions ``(Gxa, Gyk)`` [-] of combined slip, eqs (4.E51), (4.E59).

        Gxa = 1 at slip_angle = 0 and Gyk = 1 at slip_ratio = 0 (normalised).
        """
        if self.coefficients.combined is None:
            raise MissingCoefficientError(
                f"{self.coefficients.source}: no combined-slip coefficients in this tyre"
            )
        Fz, alpha, kappa, _ = self._inputs(vertical_load, slip_angle, slip_ratio, 0.0)
        dfz = equations.normalised_load_increment(self.parameters, Fz)
        return equations.combined_slip_weights(self.parameters, dfz, alpha, kappa)

    def cornering_stiffness(self, vertical_load: ArrayLike, camber: ArrayLike = 0.0) -> np.ndarray:
        """Cornering stiffness magnitude ``|Kya|`` [N/rad] (PAC2002 form of eq. 4.E25).

        It is the slope |dFy0/d alpha| at alpha_y = 0, i.e. at alpha = -SHy (not at
        alpha = 0, where the slope differs slightly because of the shift).
        """
        return np.abs(self.lateral_factors(vertical_load, camber).stiffness)

    def slip_stiffness(self, vertical_load: ArrayLike, camber: ArrayLike = 0.0) -> np.ndarray:
        """Longitudinal slip stiffness ``Kxk`` [N] per unit slip ratio, eq. (4.E15)."""
        return self.longitudinal_factors(vertical_load, camber).stiffness

    def lateral_factors(self, vertical_load: ArrayLike, camber: ArrayLike = 0.0) -> LateralFactors:
        """Kya, Cy, Dy, SHy, SVy of the pure lateral curve at a load [N] and camber [rad].

        ``Fy0 = Dy sin(Cy atan(By ay - Ey (By ay - atan(By ay)))) + SVy`` with
        ``ay = alpha + SHy`` and ``By = Kya / (Cy Dy)``; for a mirrored tyre SHy and SVy
        are those of the mirrored curve.
        """
        c = self.parameters
        Fz, _, _, gamma = self._inputs(vertical_load, 0.0, 0.0, camber)
        dfz = equations.normalised_load_increment(c, Fz)
        K_ya, C_y, D_y, S_Hy, S_Vy, _ = equations.lateral_terms(c, Fz, dfz, gamma * c.LGAY)
        if self.mirrored:
            S_Hy, S_Vy = -S_Hy, -S_Vy
        return LateralFactors(K_ya, np.broadcast_to(C_y, np.shape(K_ya)), D_y, S_Hy, S_Vy)

    def longitudinal_factors(
        self, vertical_load: ArrayLike, camber: ArrayLike = 0.0
    ) -> LongitudinalFactors:
        """Kxk, Cx, Dx, SHx, SVx of the pure longitudinal curve at a load [N], camber [rad]."""
        c = self.parameters
        Fz, _, _, gamma = self._inputs(vertical_load, 0.0, 0.0, camber)
        dfz = equations.normalised_load_increment(c, Fz)
        K_xk, C_x, D_x, S_Hx, S_Vx = equations.longitudinal_terms(c, Fz, dfz, gamma * c.LGAX)
        return LongitudinalFactors(K_xk, np.broadcast_to(C_x, np.shape(D_x)), D_x, S_Hx, S_Vx)

    # ---------------------------------------------------------------- the equations

    def _inputs(self, vertical_load, slip_angle, slip_ratio, camber):
        """Float arrays (they broadcast in the equations), the file's characteristic: for a
        mirrored tyre the slip angle and camber negated; negative loads become 0.

        A scalar camber stays a Python float, so the usual camber = 0 costs no array work.
        """
        Fz = np.maximum(np.asarray(vertical_load, dtype=float), 0.0)
        alpha = np.asarray(slip_angle, dtype=float)
        kappa = np.asarray(slip_ratio, dtype=float)
        gamma = float(camber) if np.ndim(camber) == 0 else np.asarray(camber, dtype=float)
        if self.mirrored:  # evaluate the file's characteristic at (-alpha, -gamma)
            alpha, gamma = -alpha, -gamma
        return Fz, alpha, kappa, gamma
