"""Aerodynamic downforce of the 7-DOF truth (truthsim.models.two_track, "Aerodynamic
downforce"): the closed-form axle loads, the compiled kernel against the numpy right-hand
side, the vehicle file's checks, and the calibration's two downforce parameters."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from truthsim.errors import ConfigError
from truthsim.models.base import ControlInput
from truthsim.models.two_track import TwoTrackModel
from truthsim.twin.calibrate import PARAMETERS, Twin, calibrate, parse_fit_names
from truthsim.twin.replay import SensorErrors
from truthsim.vehicle import GRAVITY, load_vehicle, vehicle_from_mapping

from .test_two_track_kernel import RATE_FLOOR, RELATIVE, random_states

VEHICLE = load_vehicle("paper-sedan")
DOWNFORCE_AREA = 3.0  # C_z A [m^2]
FRONT_SHARE = 0.4
AERO_VEHICLE = dataclasses.replace(
    VEHICLE,
    two_track=dataclasses.replace(
        VEHICLE.require_two_track(),
        downforce_area=DOWNFORCE_AREA,
        downforce_front_share=FRONT_SHARE,
    ),
)


def test_axle_loads_carry_the_weight_plus_half_rho_cz_a_v_squared() -> None:
    plain = TwoTrackModel(VEHICLE)
    aero = TwoTrackModel(AERO_VEHICLE, air_density=1.2)
    speed = np.array([0.0, 10.0, 30.0, 50.0])
    downforce = 0.5 * 1.2 * DOWNFORCE_AREA * speed**2  # 0 … 4500 N
    weight = VEHICLE.mass * GRAVITY
    static_front, static_rear = VEHICLE.static_axle_loads()
    zero = np.zeros_like(speed)
    loads = aero.vertical_loads(zero, zero, speed)
    np.testing.assert_allclose(loads.sum(axis=-1), weight + downforce, rtol=1e-13)
    np.testing.assert_allclose(loads[:, 0] + loads[:, 1], static_front + FRONT_SHARE * downforce)
    np.testing.assert_allclose(
        loads[:, 2] + loads[:, 3], static_rear + (1.0 - FRONT_SHARE) * downforce
    )
    # in a turn and under braking: the transfer is the car's own (aero adds no moment)
    ax, ay = np.full(4, -3.0), np.full(4, 5.0)
    turning, plain_turning = aero.vertical_loads(ax, ay, speed), plain.vertical_loads(ax, ay)
    np.testing.assert_allclose(turning.sum(axis=-1), weight + downforce, rtol=1e-13)
    np.testing.assert_allclose(
        turning[:, 1] - turning[:, 0], plain_turning[:, 1] - plain_turning[:, 0], rtol=1e-12
    )
    np.testing.assert_allclose(
        turning[:, 3] - turning[:, 2], plain_turning[:, 3] - plain_turning[:, 2], rtol=1e-12
    )
    # no downforce: the loads do not depend on the speed
    np.testing.assert_array_equal(plain.vertical_loads(ax, ay, speed), plain.vertical_loads(ax, ay))


@pytest.mark.parametrize("brake_by_load", [False, True])
def test_kernel_matches_numpy_with_downforce(brake_by_load: bool) -> None:
    model = TwoTrackModel(AERO_VEHICLE, drag_area=0.7, brake_by_load=brake_by_load)
    assert model.kernel is not None
    record = model.kernel_parameters()
    assert record["downforce_gain"][0] == pytest.approx(0.5 * 1.2 * DOWNFORCE_AREA)
    assert record["downforce_front_share"][0] == FRONT_SHARE
    states, controls = random_states(np.random.default_rng(16), 200)
    for state, control in zip(states, controls, strict=True):
        kernel = model.derivatives(0.0, state, control)
        reference = model.reference_derivatives(0.0, state, control)
        assert np.all(np.isfinite(reference))
        np.testing.assert_array_less(
            np.abs(kernel - reference), RELATIVE * (np.abs(reference) + RATE_FLOOR)
        )


def test_downforce_changes_the_forces_only_at_speed() -> None:
    plain, aero = TwoTrackModel(VEHICLE), TwoTrackModel(AERO_VEHICLE)
    assert plain.kernel_parameters()["downforce_gain"][0] == 0.0
    control = ControlInput(0.03, 40.0)
    state = plain.initial_state(40.0)
    state[1], state[2] = -0.4, 0.3
    state[12] = 6.0
    # at standstill-like speed the two agree exactly; at 40 m/s the extra load (2880 N) gives
    # more lateral force at the same slip (the tyres' load sensitivity)
    slow = state.copy()
    slow[0] = 0.0
    np.testing.assert_array_equal(
        plain.derivatives(0.0, slow, control), aero.derivatives(0.0, slow, control)
    )
    assert aero.derivatives(0.0, state, control)[1] > plain.derivatives(0.0, state, control)[1]


def test_initial_state_is_an_equilibrium_with_downforce() -> None:
    model = TwoTrackModel(AERO_VEHICLE, drag_area=0.7)
    state = model.initial_state(45.0)
    rates = model.derivatives(0.0, state, ControlInput(0.0, 45.0))
    np.testing.assert_allclose(rates[3:7], 0.0, atol=1e-6)  # wheel spin at equilibrium
    assert abs(rates[0]) < 1e-6


@pytest.mark.parametrize(
    ("field", "value", "message"),
    [
        ("downforce_area", -1.0, "two_track.downforce_area = -1.0: expected a number >= 0"),
        ("downforce_front_share", 1.5, "two_track.downforce_front_share = 1.5: expected a number"),
        ("downforce_front_share", "front", "two_track.downforce_front_share = 'front'"),
    ],
)
def test_vehicle_file_checks_the_downforce_fields(field: str, value: object, message: str) -> None:
    data = dataclasses.asdict(VEHICLE)
    data.pop("sources")
    two_track = data["two_track"]
    two_track.update({key: str(two_track[key]) for key in ("tyre_front", "tyre_rear")})
    two_track[field] = value
    with pytest.raises(ConfigError, match=message.replace("(", r"\(")):
        vehicle_from_mapping(data)


def test_calibration_fits_the_downforce_parameters() -> None:
    assert parse_fit_names("downforce_area,downforce_front_share") == (
        "downforce_area",
        "downforce_front_share",
    )
    with pytest.raises(ConfigError, match="did you mean 'downforce_area'"):
        parse_fit_names("downforce_aera")
    assert PARAMETERS["downforce_area"].bounds[0] == 0.0
    twin = Twin(VEHICLE, SensorErrors()).with_values(
        {"downforce_area": 2.5, "downforce_front_share": 0.35}
    )
    assert twin.value("downforce_area") == 2.5
    assert twin.vehicle.two_track.downforce_front_share == 0.35
    record = twin.model().kernel_parameters()
    assert record["downforce_gain"][0] == pytest.approx(0.5 * 1.2 * 2.5)
    assert math.isclose(record["downforce_front_share"][0], 0.35)


def test_calibration_of_downforce_refuses_a_car_without_two_track_or_a_start_at_zero() -> None:
    plain = dataclasses.replace(VEHICLE, two_track=None)
    with pytest.raises(ConfigError, match="no 'two_track' section: the fit of downforce_area"):
        calibrate(plain, None, ("downforce_area",))
    # the vehicle has no downforce (0 m^2, the lower bound): the fit needs a start inside
    with pytest.raises(
        ConfigError,
        match=r"downforce_area: the vehicle's value 0 is outside the fit's bounds 0\.\.8 m\^2; "
        r"give a start value inside them with --start downforce_area=VALUE",
    ):
        calibrate(VEHICLE, None, ("downforce_area", "downforce_front_share"))
