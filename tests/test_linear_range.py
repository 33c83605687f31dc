"""tyres.linear_range: the centred lateral curve, its peak, the linear-range limits and the
slip angle for a lateral force, with numbers on the paper's tyres (issue #8)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tyres import PAPER_FRONT_TYRE_FILE, PAPER_REAR_TYRE_FILE, MagicFormulaTyre
from tyres.linear_range import (
    centred_lateral_force,
    linear_range_limits,
    peak_lateral_force,
    slip_angle_for_lateral_force,
)

FRONT = MagicFormulaTyre.from_tir(PAPER_FRONT_TYRE_FILE)


def test_the_centred_curve_starts_with_the_cornering_stiffness_and_peaks_near_dy():
    load = 4000.0
    small = 1e-6
    slope = float(centred_lateral_force(FRONT, load, small)) / small
    assert slope == pytest.approx(float(FRONT.cornering_stiffness(load)), rel=1e-6)
    peak = peak_lateral_force(FRONT, load)
    # regression values; the odd part of the two branches (PEY3 != 0) peaks just below Dy
    assert math.degrees(peak.slip_angle) == pytest.approx(7.6804, abs=1e-3)
    assert peak.lateral_force == pytest.approx(4194.91, abs=0.05)
    dy = float(FRONT.lateral_factors(load).peak_factor)
    assert 0.999 * dy < peak.lateral_force <= dy
    # it is a maximum: the curve is lower on both sides
    for offset in (-1e-3, 1e-3):
        assert centred_lateral_force(FRONT, load, peak.slip_angle + offset) < peak.lateral_force


@pytest.mark.parametrize(
    ("load", "angles_deg", "utilisations"),
    [
        (2000.0, (0.95801, 2.14796), (0.372089, 0.702534)),
        (4000.0, (0.96550, 2.16427), (0.372375, 0.702921)),
    ],
)
def test_linear_range_limits_of_the_paper_front_tyre(load, angles_deg, utilisations):
    limits = linear_range_limits(FRONT, load)
    assert [limit.departure for limit in limits] == [0.05, 0.20]
    stiffness = float(FRONT.cornering_stiffness(load))
    dy = float(FRONT.lateral_factors(load).peak_factor)
    for limit, angle, utilisation in zip(limits, angles_deg, utilisations, strict=True):
        assert math.degrees(limit.slip_angle) == pytest.approx(angle, abs=1e-4)
        assert limit.utilisation == pytest.approx(utilisation, abs=1e-5)
        # the definitions: |F| = (1 - d) Kya a and utilisation = |F| / Dy
        assert limit.lateral_force == pytest.approx(
            (1.0 - limit.departure) * stiffness * limit.slip_angle, rel=1e-9
        )
        assert limit.utilisation == pytest.approx(limit.lateral_force / dy, rel=1e-12)
        assert limit.cornering_stiffness == stiffness and limit.vertical_load == load


@pytest.mark.parametrize("tyre_file", [PAPER_FRONT_TYRE_FILE, PAPER_REAR_TYRE_FILE])
@pytest.mark.parametrize("load", [2000.0, 4000.0])
def test_on_a_low_friction_road_the_departure_moves_in_and_the_utilisation_stays(tyre_file, load):
    tyre = MagicFormulaTyre.from_tir(tyre_file)
    for friction in (0.35, 0.7):
        low = tyre.with_friction_scaling(friction)
        pairs = zip(linear_range_limits(tyre, load), linear_range_limits(low, load), strict=True)
        for dry, wet in pairs:
            # Kya stays, By grows as 1/mu: F(a; mu) = mu F(a/mu; 1)
            assert wet.slip_angle == pytest.approx(friction * dry.slip_angle, rel=1e-8)
            assert wet.utilisation == pytest.approx(dry.utilisation, rel=1e-8)
            assert wet.lateral_force == pytest.approx(friction * dry.lateral_force, rel=1e-8)
        assert peak_lateral_force(low, load).slip_angle == pytest.approx(
            friction * peak_lateral_force(tyre, load).slip_angle, rel=1e-6
        )


def test_slip_angle_for_lateral_force_inverts_the_rising_branch():
    load = 3000.0
    peak = peak_lateral_force(FRONT, load)
    for share in (0.1, 0.5, 0.9, 0.999):
        angle, saturated = slip_angle_for_lateral_force(FRONT, share * peak.lateral_force, load)
        assert not saturated and 0.0 < angle < peak.slip_angle
        assert float(centred_lateral_force(FRONT, load, angle)) == pytest.approx(
            share * peak.lateral_force, rel=1e-9
        )
    # the sign of the force does not matter (ISO: Fy < 0 for a > 0)
    assert slip_angle_for_lateral_force(FRONT, -1500.0, load) == slip_angle_for_lateral_force(
        FRONT, 1500.0, load
    )
    # in the linear range a ≈ F / Kya
    angle, _ = slip_angle_for_lateral_force(FRONT, 100.0, load)
    assert angle == pytest.approx(100.0 / float(FRONT.cornering_stiffness(load)), rel=1e-3)
    assert slip_angle_for_lateral_force(FRONT, 0.0, load) == (0.0, False)
    # above the peak: the peak's slip angle, flagged
    assert slip_angle_for_lateral_force(FRONT, 2.0 * peak.lateral_force, load) == (
        pytest.approx(peak.slip_angle),
        True,
    )


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: linear_range_limits(FRONT, 0.0), "vertical_load"),
        (lambda: linear_range_limits(FRONT, 3000.0, departures=(1.2,)), "departure"),
        (lambda: slip_angle_for_lateral_force(FRONT, math.nan, 3000.0), "lateral_force"),
        (lambda: peak_lateral_force(FRONT, -5.0), "vertical_load"),
    ],
)
def test_bad_inputs_are_named(call, message):
    with pytest.raises(ValueError, match=message):
        call()


def test_the_functions_take_only_magic_formula_tyres():
    with pytest.raises(TypeError, match="MagicFormulaTyre"):
        peak_lateral_force(object(), 3000.0)
    assert np.all(np.isfinite(centred_lateral_force(FRONT, 3000.0, np.linspace(0, 1, 5))))
