"""Tests of the tyres package: .tir reader, Magic Formula, linear and Dugoff tyres."""

from __future__ import annotations

import dataclasses
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

import tyres
from tyres import (
    DugoffTyre,
    LinearTyre,
    MagicFormulaCoefficients,
    MagicFormulaTyre,
    MissingCoefficientError,
    TirFormatError,
    TirUnitError,
    dugoff_lateral_force,
    read_tir,
)
from tyres.dugoff import dugoff_lateral_force_scalar

DATA = Path(__file__).resolve().parent / "data" / "tyres"
SEDAN = DATA / "pac02_245_40R18_sedan.tir"  # pure slip only (no R* coefficients)
MICROBUS = DATA / "mf_185_80R14_microbus.tir"  # complete, with combined slip

# Paper vehicle (Reina & Messina 2019, Table 1) for the static axle loads.
MASS, A_FRONT, B_REAR, GRAVITY = 1400.0, 1.22, 1.04, 9.81
WHEELBASE = A_FRONT + B_REAR
FRONT_TYRE_LOAD = MASS * GRAVITY * B_REAR / (2.0 * WHEELBASE)  # per tyre [N]
REAR_TYRE_LOAD = MASS * GRAVITY * A_FRONT / (2.0 * WHEELBASE)


def sedan() -> MagicFormulaTyre:
    return MagicFormulaTyre.from_tir(SEDAN, combined_slip=False)


def microbus() -> MagicFormulaTyre:
    return MagicFormulaTyre.from_tir(MICROBUS)


def every_mf_tyre() -> list[MagicFormulaTyre]:
    return [
        sedan(),
        microbus(),
        MagicFormulaTyre.from_tir(tyres.PAPER_FRONT_TYRE_FILE),
        MagicFormulaTyre.from_tir(tyres.PAPER_REAR_TYRE_FILE),
    ]


def with_coefficients(tyre: MagicFormulaTyre, **changes: float) -> MagicFormulaTyre:
    """The same tyre with some pure-slip and/or combined-slip coefficients replaced."""
    coefficients = tyre.coefficients
    combined_changes = {k: v for k, v in changes.items() if k.startswith("R")}
    pure_changes = {k: v for k, v in changes.items() if not k.startswith("R")}
    if combined_changes:
        pure_changes["combined"] = dataclasses.replace(coefficients.combined, **combined_changes)
    return MagicFormulaTyre(
        dataclasses.replace(coefficients, **pure_changes), combined_slip=tyre.combined_slip
    )


# --------------------------------------------------------------------------- .tir reader


def test_reader_reads_sections_values_strings_and_tables():
    tir = read_tir(SEDAN)
    assert tir.get("FNOMIN") == 4850.0
    assert tir.get("pex4") == pytest.approx(-3.7604e-5, rel=1e-15)  # case-insensitive key
    assert tir.sections["LATERAL_COEFFICIENTS"]["PKY1"] == -21.92
    assert tir.get("PROPERTY_FILE_FORMAT") == "PAC2002"  # quotes stripped
    assert tir.get("TYRESIDE") == "LEFT"  # trailing $ comment removed
    assert "CONTACT_MODEL" not in tir  # commented out with '!'
    shape = tir.tables["SHAPE"]
    assert shape.columns == ("radial", "width")
    assert shape.rows == ((1.0, 0.0), (1.0, 0.4), (1.0, 0.9), (0.9, 1.0))
    assert read_tir(MICROBUS).get("FILE_VERSION") == 3.0


def test_reader_comments_quotes_and_number_forms(tmp_path):
    path = tmp_path / "forms.tir"
    path.write_text(
        "$ header comment\n"
        "  ! indented comment\n"
        "[UNITS]\n"
        "LENGTH = 'METER'   ! upper case unit accepted\n"
        "FORCE='Newton'\n"
        "[MODEL] $ comment after a section\n"
        "NAME = 'a $ b ! c'   $ comment characters inside quotes are kept\n"
        "FORTRAN = 1.5D+02\n"
        "SMALL = -3.7604e-005\n"
        "MY_OWN_KEY = 7\n"
    )
    tir = read_tir(path)
    assert tir.get("NAME") == "a $ b ! c"
    assert tir.get("FORTRAN") == 150.0
    assert tir.get("SMALL") == -3.7604e-5
    assert tir.get("MY_OWN_KEY") == 7.0  # unknown keys are kept
    assert tir.get("ABSENT", 0.5) == 0.5


def test_reader_malformed_line_names_file_and_line(tmp_path):
    path = tmp_path / "broken.tir"
    path.write_text("[MODEL]\nA = 1\nthis line is not tir\nB = 2\n")
    with pytest.raises(TirFormatError, match=r"broken\.tir, line 3") as error:
        read_tir(path)
    assert error.value.line_number == 3


@pytest.mark.parametrize(
    ("text", "line", "reason"),
    [
        ("A = 1\n", 1, "before any"),
        ("[MODEL]\nPKY1 = -21.9x2\n", 2, "neither a number"),
        ("[MODEL]\nPKY1 =\n", 2, "neither a number"),
        ("[MODEL]\nA = 1\nA = 2\n", 3, "repeated"),
        ("[SHAPE]\n{radial width}\n 1.0 0.0\n 1.0\n", 4, "2 numbers"),
    ],
)
def test_reader_format_errors(tmp_path, text, line, reason):
    path = tmp_path / "bad.tir"
    path.write_text(text)
    with pytest.raises(TirFormatError, match=reason) as error:
        read_tir(path)
    assert error.value.line_number == line
    assert "bad.tir" in str(error.value)


def test_reader_rejects_non_si_unit(tmp_path):
    path = tmp_path / "mm.tir"
    path.write_text("[UNITS]\nLENGTH = 'mm'\nFORCE = 'newton'\n")
    with pytest.raises(TirUnitError, match=r"mm\.tir.*LENGTH = 'mm'.*meter"):
        read_tir(path)
    path.write_text("[UNITS]\nFORCE = 'meter'\n")  # SI, but not a force unit
    with pytest.raises(TirUnitError, match="FORCE"):
        read_tir(path)


def test_reader_missing_key_names_key_and_file():
    with pytest.raises(MissingCoefficientError, match=r"pac02_245_40R18_sedan\.tir.*NOT_THERE"):
        read_tir(SEDAN).get("NOT_THERE")


# --------------------------------------------------------------- coefficients from files


def write_without(tmp_path: Path, source: Path, *keys: str) -> Path:
    """A copy of ``source`` without the lines that assign ``keys``."""
    kept = [
        line for line in source.read_text().splitlines() if line.split("=")[0].strip() not in keys
    ]
    path = tmp_path / f"without_{'_'.join(keys)}.tir"
    path.write_text("\n".join(kept) + "\n")
    return path


def test_missing_coefficient_names_coefficient_and_file(tmp_path):
    path = write_without(tmp_path, MICROBUS, "PKY2")
    with pytest.raises(MissingCoefficientError, match=r"without_PKY2\.tir.*PKY2"):
        MagicFormulaTyre.from_tir(path)


def test_partial_combined_slip_set_is_an_error(tmp_path):
    path = write_without(tmp_path, MICROBUS, "RVY6", "REX2")
    with pytest.raises(MissingCoefficientError, match=r"REX2, RVY6"):
        MagicFormulaTyre.from_tir(path, combined_slip=False)


def test_pure_slip_file_needs_explicit_choice():
    with pytest.raises(MissingCoefficientError, match="combined_slip=False"):
        MagicFormulaTyre.from_tir(SEDAN)
    tyre = MagicFormulaTyre.from_tir(SEDAN, combined_slip=False)
    assert tyre.combined_slip is False
    assert tyre.coefficients.combined is None
    assert tyre.coefficients.defaulted == ("PDX3",)  # recorded, not silent
    assert microbus().combined_slip is True
    assert microbus().coefficients.defaulted == ()


def test_missing_scaling_factors_default_to_one(tmp_path):
    path = write_without(tmp_path, MICROBUS, "LKY", "LMUY")
    tyre = MagicFormulaTyre.from_tir(path)
    assert tyre.coefficients.LKY == 1.0
    assert tyre.coefficients.LMUY == 1.0
    assert set(tyre.coefficients.defaulted) == {"LKY", "LMUY"}
    expected = microbus().forces(3000.0, 0.1, 0.05)  # the file has LKY = LMUY = 1
    np.testing.assert_array_equal(tyre.forces(3000.0, 0.1, 0.05), expected)


def test_attributes_and_validation():
    coefficients = MagicFormulaCoefficients.from_tir(read_tir(SEDAN))
    tyre = MagicFormulaTyre(coefficients, combined_slip=False)
    assert coefficients.source == str(SEDAN)
    assert tyre.nominal_load == 4850.0
    assert tyre.reference_load == pytest.approx(0.81 * 4850.0, rel=1e-15)
    assert tyre.unloaded_radius == 0.344
    with pytest.raises(ValueError, match=r"PKY1 = 38\.3662.*ISO"):
        dataclasses.replace(tyre.coefficients, PKY1=38.3662)
    with pytest.raises(ValueError, match="nominal_load"):
        dataclasses.replace(tyre.coefficients, nominal_load=-1.0)
    with pytest.raises(ValueError, match="PDY1 = nan"):
        dataclasses.replace(tyre.coefficients, PDY1=float("nan"))


def test_unsupported_file_format(tmp_path):
    path = tmp_path / "mf61.tir"
    path.write_text(MICROBUS.read_text().replace("'PAC2002'", "'MF_61'"))
    with pytest.raises(tyres.TirValueError, match="MF_61"):
        MagicFormulaTyre.from_tir(path)


def test_every_file_error_is_a_tir_error(tmp_path):
    """The CLI reports tyres.TirError as a user error (no traceback)."""
    for error in (TirFormatError, TirUnitError, MissingCoefficientError, tyres.TirValueError):
        assert issubclass(error, tyres.TirError)
    path = tmp_path / "text.tir"
    path.write_text(MICROBUS.read_text().replace("= -12.536 ", "= 'steep'"))
    with pytest.raises(tyres.TirValueError, match=r"PKY1 = 'steep'.*number"):
        MagicFormulaTyre.from_tir(path)


# ------------------------------------------------------------------ Magic Formula physics


@pytest.mark.parametrize("tyre", every_mf_tyre(), ids=["sedan", "microbus", "front", "rear"])
@pytest.mark.parametrize("load", [1500.0, 4000.0, 7000.0])
@pytest.mark.parametrize("camber", [0.0, 0.03])
def test_slope_at_zero_alpha_y_is_cornering_stiffness(tyre, load, camber):
    factors = tyre.lateral_factors(load, camber)
    alpha_zero = -factors.horizontal_shift  # alpha_y = alpha + SHy = 0
    step = 1e-6
    upper = tyre.pure_slip_forces(load, alpha_zero + step, 0.0, camber)[1]
    lower = tyre.pure_slip_forces(load, alpha_zero - step, 0.0, camber)[1]
    slope = (upper - lower) / (2.0 * step)
    assert slope == pytest.approx(-tyre.cornering_stiffness(load, camber), rel=1e-7)
    assert factors.stiffness < 0.0  # ISO: Fy < 0 for alpha > 0


@pytest.mark.parametrize("tyre", every_mf_tyre(), ids=["sedan", "microbus", "front", "rear"])
@pytest.mark.parametrize("load", [2000.0, 4500.0])
def test_lateral_peak_is_dy_plus_svy(tyre, load):
    factors = tyre.lateral_factors(load)

    def lateral(alpha: float) -> float:
        return float(tyre.pure_slip_forces(load, alpha, 0.0)[1])

    # ISO: the positive peak is at negative slip angle and the negative one at positive.
    highest = minimize_scalar(
        lambda a: -lateral(a), bounds=(-0.6, 0.0), method="bounded", options={"xatol": 1e-10}
    )
    lowest = minimize_scalar(lateral, bounds=(0.0, 0.6), method="bounded", options={"xatol": 1e-10})
    peak, shift = factors.peak_factor, factors.vertical_shift
    assert -highest.fun == pytest.approx(peak + shift, rel=1e-9)
    assert lowest.fun == pytest.approx(-peak + shift, rel=1e-9)


def test_cornering_stiffness_equals_pac2002_formula():
    tyre = sedan()
    c = tyre.coefficients
    for load, camber in [(1000.0, 0.0), (3928.5, 0.0), (6000.0, -0.05)]:
        reference = c.LFZO * c.nominal_load
        expected = abs(
            c.PKY1
            * reference
            * math.sin(2.0 * math.atan(load / (c.PKY2 * reference)))
            * (1.0 - c.PKY3 * abs(camber))
            * c.LKY
        )
        assert tyre.cornering_stiffness(load, camber) == pytest.approx(expected, rel=1e-14)


def test_paper_axle_cornering_stiffness():
    """docs/models/truth-models.md: the sum of the two tyres' Kya at static load, ~161 / ~234
    kN/rad."""
    front = MagicFormulaTyre.from_tir(tyres.PAPER_FRONT_TYRE_FILE)
    rear = MagicFormulaTyre.from_tir(tyres.PAPER_REAR_TYRE_FILE)
    front_axle = 2.0 * front.cornering_stiffness(FRONT_TYRE_LOAD)
    rear_axle = 2.0 * rear.cornering_stiffness(REAR_TYRE_LOAD)
    assert front_axle == pytest.approx(161e3, rel=0.01)
    assert rear_axle == pytest.approx(234e3, rel=0.01)
    assert front_axle == pytest.approx(161110.93094, rel=1e-9)  # the number reported
    assert rear_axle == pytest.approx(233695.58559, rel=1e-9)
    assert front.nominal_load == rear.nominal_load == 4000.0
    assert front.reference_load == 4000.0  # LFZO = 1


@pytest.mark.parametrize("tyre", every_mf_tyre()[1:], ids=["microbus", "front", "rear"])
def test_combined_equals_pure_when_other_slip_is_zero(tyre):
    loads = np.array([2000.0, 4000.0, 6000.0])
    slip = np.array([-0.2, 0.03, 0.15])
    g_xa, _ = tyre.combined_slip_weights(loads, 0.0, slip)
    _, g_yk = tyre.combined_slip_weights(loads, slip, 0.0)
    np.testing.assert_allclose(g_xa, 1.0, rtol=0, atol=1e-15)  # Gxa = 1 at alpha = 0
    np.testing.assert_allclose(g_yk, 1.0, rtol=0, atol=1e-15)  # Gyk = 1 at kappa = 0
    fx, _ = tyre.forces(loads, 0.0, slip)
    _, fy = tyre.forces(loads, slip, 0.0)
    np.testing.assert_allclose(fx, tyre.pure_slip_forces(loads, 0.0, slip)[0], rtol=1e-14)
    np.testing.assert_allclose(fy, tyre.pure_slip_forces(loads, slip, 0.0)[1], rtol=1e-14)
    # and combined slip does reduce the forces
    fx_both, fy_both = tyre.forces(4000.0, 0.1, 0.1)
    fx_pure, fy_pure = tyre.pure_slip_forces(4000.0, 0.1, 0.1)
    assert abs(fx_both) < 0.9 * abs(fx_pure)
    assert abs(fy_both) < 0.9 * abs(fy_pure)


PURE_ASYMMETRY = dict(
    PHY1=0.0,
    PHY2=0.0,
    PHY3=0.0,
    PVY1=0.0,
    PVY2=0.0,
    PVY3=0.0,
    PVY4=0.0,
    PEY3=0.0,
    PEY4=0.0,
    PHX1=0.0,
    PHX2=0.0,
    PVX1=0.0,
    PVX2=0.0,
    PEX4=0.0,
)
COMBINED_ASYMMETRY = dict(RBY3=0.0, RHY1=0.0, RHY2=0.0, RVY1=0.0, RVY2=0.0, RVY3=0.0, RHX1=0.0)


def test_odd_symmetry_without_shifts():
    """With shifts (and the sign-dependent curvatures PEY3/4, PEX4) zeroed, Fy is odd in alpha
    and Fx odd in kappa; each is even in the other slip."""
    loads = np.array([2500.0, 4000.0, 6000.0])
    alpha = np.array([0.01, 0.08, 0.3])
    kappa = np.array([0.02, -0.05, 0.2])
    tyre = with_coefficients(microbus(), **PURE_ASYMMETRY, **COMBINED_ASYMMETRY)
    fx, fy = tyre.forces(loads, alpha, kappa)
    fx_a, fy_a = tyre.forces(loads, -alpha, kappa)
    fx_k, fy_k = tyre.forces(loads, alpha, -kappa)
    np.testing.assert_allclose(fy_a, -fy, rtol=1e-13)
    np.testing.assert_allclose(fx_a, fx, rtol=1e-13)
    np.testing.assert_allclose(fx_k, -fx, rtol=1e-13)
    # Fy is even in kappa only without the kappa-induced side force RVY*: checked in pure slip
    pure = with_coefficients(sedan(), **PURE_ASYMMETRY)
    np.testing.assert_allclose(
        pure.forces(loads, -alpha, 0.0)[1], -pure.forces(loads, alpha, 0.0)[1], rtol=1e-13
    )
    np.testing.assert_allclose(
        pure.forces(loads, 0.0, -kappa)[0], -pure.forces(loads, 0.0, kappa)[0], rtol=1e-13
    )
    # the real tyre is not symmetric (the test can fail)
    real = microbus().forces(loads, alpha, kappa)[1]
    assert np.max(np.abs(microbus().forces(loads, -alpha, kappa)[1] + real)) > 10.0


def test_curvature_factor_is_clipped_at_one():
    base = with_coefficients(sedan(), PEY2=0.0, PEY3=0.0, PEY4=0.0, PEX2=0.0, PEX3=0.0, PEX4=0.0)
    at_one = with_coefficients(base, PEY1=1.0, PEX1=1.0)
    above = with_coefficients(base, PEY1=3.0, PEX1=2.0)
    forces_one = at_one.forces([3000.0, 5000.0], [0.05, 0.3], [0.05, 0.3])
    forces_above = above.forces([3000.0, 5000.0], [0.05, 0.3], [0.05, 0.3])
    np.testing.assert_array_equal(forces_one, forces_above)


# Regression values, computed once with this implementation after it had been checked against
# an independent scalar transcription of the README equations (agreement ~1e-13) and, for
# the sedan point (4000 N, 0.05 rad, 0, 0), by hand (Fy0 ~ -2802.6 N with rounded steps).
# Columns: vertical_load [N], slip_angle [rad], slip_ratio [-], camber [rad], Fx [N], Fy [N].
REGRESSION = {
    "sedan (pure slip)": (
        SEDAN,
        False,
        [
            (4000.0, 0.05, 0.0, 0.0, 110.82168667860618, -2803.0297254191887),
            (3000.0, -0.1, 0.05, 0.02, 2588.1279015811747, 3145.898383019897),
            (5500.0, 0.02, -0.1, -0.03, -5966.279463943308, -1412.4760634258207),
            (2000.0, 0.3, 0.3, 0.0, 2367.8643223967483, -2128.3553271168707),
        ],
    ),
    "microbus (combined)": (
        MICROBUS,
        True,
        [
            (4000.0, 0.05, 0.0, 0.0, -108.4139597764208, -2027.8531354130646),
            (3000.0, -0.1, 0.05, 0.02, 1378.9222890106175, 2579.438815930641),
            (5500.0, 0.02, -0.1, -0.03, -5482.718023029003, -746.338131936616),
            (2000.0, 0.3, 0.3, 0.0, 1265.6181485827472, -983.7274548194407),
            (4200.0, 0.06, -0.04, 0.02, -2188.030488326069, -2394.889900716507),
        ],
    ),
    "paper front (combined, kappa-induced Fy)": (
        tyres.PAPER_FRONT_TYRE_FILE,
        True,
        [
            (4000.0, 0.05, 0.0, 0.0, 0.0, -3460.185841324489),
            (3000.0, -0.1, 0.05, 0.02, 1566.7259289445046, 3112.8501300143166),
            (5500.0, 0.02, -0.1, -0.03, -5829.037981664426, -1756.1898481284331),
            (2000.0, 0.3, 0.3, 0.0, 1532.5350914904277, -1716.2471728141304),
        ],
    ),
}


@pytest.mark.parametrize("case", list(REGRESSION))
def test_regression_values(case):
    path, combined, rows = REGRESSION[case]
    tyre = MagicFormulaTyre.from_tir(path, combined_slip=combined)
    table = np.array(rows)
    fx, fy = tyre.forces(table[:, 0], table[:, 1], table[:, 2], table[:, 3])  # all at once
    np.testing.assert_allclose(fx, table[:, 4], rtol=1e-9)
    np.testing.assert_allclose(fy, table[:, 5], rtol=1e-9)
    for row in rows:  # one wheel at a time gives the same numbers
        single = tyre.forces(*row[:4])
        assert single[0] == pytest.approx(row[4], rel=1e-9)
        assert single[1] == pytest.approx(row[5], rel=1e-9)


def test_zero_and_negative_load_give_zero_force_without_warnings():
    tyre = microbus()
    with np.errstate(all="raise"):
        fx, fy = tyre.forces([0.0, -100.0, 3000.0], [0.1, 0.1, 0.0], [0.1, 0.1, 0.0])
    np.testing.assert_array_equal(fx[:2], 0.0)
    np.testing.assert_array_equal(fy[:2], 0.0)
    assert tyre.cornering_stiffness(0.0) == 0.0


def test_broadcasting_and_shapes():
    tyre = microbus()
    fx, fy = tyre.forces(np.full(4, 3500.0), 0.02, np.array([0.0, 0.01, 0.02, 0.03]))
    assert fx.shape == fy.shape == (4,)
    fx, fy = sedan().forces(np.full(4, 3500.0), 0.02, 0.0)  # pure slip: Fx0 has no alpha
    assert fx.shape == fy.shape == (4,)
    assert tyre.cornering_stiffness(np.full((2, 4), 3000.0)).shape == (2, 4)


def test_paper_tyres_have_no_force_at_zero_slip():
    """The paper tyre files have their pure-slip shifts zeroed (see their header)."""
    for path in (tyres.PAPER_FRONT_TYRE_FILE, tyres.PAPER_REAR_TYRE_FILE):
        fx, fy = MagicFormulaTyre.from_tir(path).forces(
            np.array([2000.0, 4000.0, 6000.0]), 0.0, 0.0
        )
        np.testing.assert_array_equal(fx, 0.0)
        np.testing.assert_array_equal(fy, 0.0)


def test_mirrored_tyre():
    left = MagicFormulaTyre.from_tir(MICROBUS)
    right = MagicFormulaTyre.from_tir(MICROBUS, mirrored=True)
    loads = np.array([3000.0, 5000.0])
    alpha, kappa, camber = np.array([0.04, -0.1]), np.array([0.05, -0.02]), 0.02
    fx_r, fy_r = right.forces(loads, alpha, kappa, camber)
    fx_l, fy_l = left.forces(loads, -alpha, kappa, -camber)
    np.testing.assert_array_equal(fx_r, fx_l)
    np.testing.assert_array_equal(fy_r, -fy_l)
    offset = left.forces(4000.0, 0.0, 0.0)[1]  # conicity / ply-steer offset of the file
    assert abs(offset) > 1.0
    assert right.forces(4000.0, 0.0, 0.0)[1] == -offset
    shift_left = left.lateral_factors(4000.0).vertical_shift
    assert right.lateral_factors(4000.0).vertical_shift == -shift_left
    assert right.cornering_stiffness(4000.0) == left.cornering_stiffness(4000.0)


def test_slip_stiffness_is_slope_of_fx():
    tyre = sedan()
    shift = tyre.longitudinal_factors(4000.0).horizontal_shift
    step = 1e-7
    slope = (
        tyre.forces(4000.0, 0.0, -shift + step)[0] - tyre.forces(4000.0, 0.0, -shift - step)[0]
    ) / (2.0 * step)
    assert slope == pytest.approx(tyre.slip_stiffness(4000.0), rel=1e-6)


# ------------------------------------------------------------------------- linear tyre


def test_linear_tyre():
    tyre = LinearTyre(cornering_stiffness=80e3, slip_stiffness=100e3)
    fx, fy = tyre.forces([3000.0, 5000.0], [0.01, -0.02], [0.02, 0.0])
    np.testing.assert_array_equal(fx, [2000.0, 0.0])
    np.testing.assert_array_equal(fy, [-800.0, 1600.0])
    np.testing.assert_array_equal(tyre.cornering_stiffness([1000.0, 7000.0]), [80e3, 80e3])
    scaled = LinearTyre(80e3, 100e3, reference_load=4000.0)
    assert scaled.cornering_stiffness(2000.0) == 40e3
    assert scaled.forces(6000.0, 0.01, 0.0)[1] == pytest.approx(-1200.0, rel=1e-15)
    with pytest.raises(ValueError, match=r"cornering_stiffness = -1\.0"):
        LinearTyre(-1.0, 100e3)
    with pytest.raises(ValueError, match="slip_stiffness = .stiff.: expected a positive number"):
        LinearTyre(80e3, "stiff")


# ------------------------------------------------------------------------- Dugoff tyre

C_ALPHA, C_KAPPA, MU = 80e3, 100e3, 0.9


def test_dugoff_reduces_to_linear_at_small_slip():
    dugoff, linear = DugoffTyre(C_ALPHA, C_KAPPA, MU), LinearTyre(C_ALPHA, C_KAPPA)
    loads = np.array([2000.0, 4000.0, 6000.0])
    for alpha, kappa in [(1e-4, 0.0), (-1e-4, 0.0), (0.0, 1e-4), (0.0, -1e-4), (1e-4, 1e-4)]:
        fx_d, fy_d = dugoff.forces(loads, alpha, kappa)
        fx_l, fy_l = linear.forces(loads, alpha, kappa)
        np.testing.assert_allclose(fx_d, fx_l, rtol=1e-3, atol=0.0)
        np.testing.assert_allclose(fy_d, fy_l, rtol=1e-3, atol=0.0)
    np.testing.assert_array_equal(dugoff.cornering_stiffness(loads), C_ALPHA)


def test_dugoff_saturates_at_mu_fz_and_opposes_slip():
    tyre = DugoffTyre(C_ALPHA, C_KAPPA, MU)
    load = 4000.0
    alpha, kappa = np.meshgrid(np.linspace(-1.5, 1.5, 61), np.linspace(-0.99, 1.5, 51))
    fx, fy = tyre.forces(load, alpha, kappa)
    assert np.all(np.hypot(fx, fy) <= MU * load * (1.0 + 1e-12))
    assert np.all(np.sign(fy) == -np.sign(alpha))
    assert np.all(np.sign(fx) == np.sign(kappa))
    _, fy_sliding = tyre.forces(load, 1.55, 0.0)
    assert abs(fy_sliding) == pytest.approx(MU * load, rel=1e-3)
    assert fy_sliding < 0.0


def test_dugoff_zero_slip_and_locked_wheel_are_finite():
    tyre = DugoffTyre(C_ALPHA, C_KAPPA, MU)
    with np.errstate(all="raise"):
        fx, fy = tyre.forces(
            [4000.0, 4000.0, 0.0, 4000.0], [0.0, 0.05, 0.05, 0.0], [0.0, -1.0, 0.1, -1.5]
        )
    np.testing.assert_array_equal(fx[[0, 2]], 0.0)
    np.testing.assert_array_equal(fy[[0, 2]], 0.0)
    assert fx[1] < 0.0 and fy[1] < 0.0  # locked wheel: braking force, still side force
    assert math.hypot(fx[1], fy[1]) == pytest.approx(MU * 4000.0, rel=1e-12)  # full sliding
    assert fx[3] == pytest.approx(-MU * 4000.0, rel=1e-12)


def test_dugoff_class_matches_lateral_function():
    tyre = DugoffTyre(C_ALPHA, C_KAPPA, MU)
    alpha = np.linspace(-0.4, 0.4, 41)
    expected = dugoff_lateral_force(alpha, 4000.0, C_ALPHA, MU).force
    np.testing.assert_allclose(tyre.forces(4000.0, alpha, 0.0)[1], expected, rtol=1e-14)


def slip_angle_for_lambda(lam: float, load: float = 4000.0) -> float:
    """Slip angle at which the Dugoff lambda = mu Fz / (2 C_alpha |tan alpha|) equals lam."""
    return math.atan(MU * load / (2.0 * C_ALPHA * lam))


@pytest.mark.parametrize("lam", [0.2, 0.7, 0.99, 1.01, 1.6, 8.0])
@pytest.mark.parametrize("side", [1.0, -1.0])
def test_dugoff_partial_derivatives_match_finite_differences(lam, side):
    load = 4000.0
    alpha = side * slip_angle_for_lambda(lam, load)
    result = dugoff_lateral_force(alpha, load, C_ALPHA, MU)
    assert (result.d_friction_coefficient == 0.0) == (lam >= 1.0)  # branch really taken

    def force(a: float = alpha, c: float = C_ALPHA, m: float = MU) -> float:
        return float(dugoff_lateral_force(a, load, c, m).force)

    steps = {"a": 1e-7, "c": 1e-3, "m": 1e-8}
    numeric = {
        "a": (force(a=alpha + steps["a"]) - force(a=alpha - steps["a"])) / (2 * steps["a"]),
        "c": (force(c=C_ALPHA + steps["c"]) - force(c=C_ALPHA - steps["c"])) / (2 * steps["c"]),
        "m": (force(m=MU + steps["m"]) - force(m=MU - steps["m"])) / (2 * steps["m"]),
    }
    scale = {"a": C_ALPHA, "c": abs(math.tan(alpha)), "m": load}  # magnitudes of each partial
    assert result.d_slip_angle == pytest.approx(numeric["a"], rel=1e-6, abs=1e-7 * scale["a"])
    assert result.d_cornering_stiffness == pytest.approx(
        numeric["c"], rel=1e-6, abs=1e-7 * scale["c"]
    )
    assert result.d_friction_coefficient == pytest.approx(
        numeric["m"], rel=1e-6, abs=1e-7 * scale["m"]
    )


def test_dugoff_partials_continuous_at_lambda_one_and_at_zero_slip():
    load = 4000.0
    below = dugoff_lateral_force(slip_angle_for_lambda(1.0 - 1e-9), load, C_ALPHA, MU)
    above = dugoff_lateral_force(slip_angle_for_lambda(1.0 + 1e-9), load, C_ALPHA, MU)
    for name in ("force", "d_slip_angle", "d_cornering_stiffness"):
        assert getattr(below, name) == pytest.approx(getattr(above, name), rel=1e-6)
    assert abs(below.d_friction_coefficient) < 1e-5 * load
    with np.errstate(all="raise"):
        zero = dugoff_lateral_force(0.0, load, C_ALPHA, MU)
    assert tuple(map(float, zero)) == (0.0, -C_ALPHA, 0.0, 0.0)
    vector = dugoff_lateral_force(np.array([0.0, 0.01, 0.3]), np.full(3, load), C_ALPHA, MU)
    assert vector.force.shape == (3,)


#: (slip angle [rad], load [N], C_alpha [N/rad], mu): both branches, both signs, zero slip,
#: zero and negative load (also used by tests/test_compiled.py for the compiled twin)
DUGOFF_SCALAR_CASES = [
    (alpha, load, stiffness, mu)
    for alpha in np.radians([-30.0, -8.0, -1.5, -0.01, 0.0, 0.01, 0.7, 3.0, 12.0, 45.0])
    for load in (4000.0, 0.0, -10.0)
    for stiffness in (80e3, 160e3)
    for mu in (0.3, 1.0)
]


def test_scalar_dugoff_agrees_with_the_vectorised_model():
    reference = dugoff_lateral_force(*np.array(DUGOFF_SCALAR_CASES).T)
    for i, case in enumerate(DUGOFF_SCALAR_CASES):
        expected = [float(field[i]) for field in reference]
        np.testing.assert_allclose(
            dugoff_lateral_force_scalar(*case), expected, rtol=1e-12, atol=1e-12 * 4000.0
        )
    sliding = np.count_nonzero(reference.d_friction_coefficient)
    assert 10 < sliding < len(DUGOFF_SCALAR_CASES)  # both branches are covered


def test_dugoff_input_checks():
    with pytest.raises(ValueError, match="friction_coefficient = 0"):
        DugoffTyre(C_ALPHA, C_KAPPA, 0)
    with pytest.raises(ValueError, match="cornering_stiffness = inf"):
        DugoffTyre(float("inf"), C_KAPPA, MU)


# ------------------------------------------------------------------------ package hygiene


def test_tyres_imports_nothing_else_of_the_project():
    """Only the bottom layer (truthsim.core, and the lazy package __init__ it sits in)."""
    code = (
        "import sys, tyres; "
        "bad = [m for m in sys.modules if m.split('.')[0] in "
        "('truthsim', 'observers', 'maneuvers', 'benchmarks') "
        "and m != 'truthsim' and not m.startswith('truthsim.core')]; "
        "print(','.join(bad))"
    )
    root = Path(tyres.__file__).resolve().parent.parent
    result = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=root
    )
    assert result.stdout.strip() == ""
