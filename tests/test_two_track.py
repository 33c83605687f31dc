"""Tests of the 7-DOF two-track truth model (truthsim.models.two_track,
docs/models/truth-models.md).

Physics checks (closed forms, the linear single-track limit, symmetry, the ISO 3888-1 lane
change), robustness checks (low speed, solver failure) and a stored regression of the
right-hand side. The simulations are kept short so the file runs in well under a minute.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from maneuvers import DoubleLaneChange, Maneuver, SinePassing, StepSteer
from maneuvers.base import VehiclePose
from truthsim.core import signal_names
from truthsim.errors import ConfigError, SimulationError
from truthsim.models.base import POSITION_X, POSITION_Y, YAW_ANGLE, ControlInput, SolverSettings
from truthsim.models.single_track import LinearSingleTrack
from truthsim.models.two_track import (
    CORNERING_STIFFNESS_FRONT_SECANT,
    CORNERING_STIFFNESS_FRONT_TANGENT,
    CORNERING_STIFFNESS_REAR_SECANT,
    CORNERING_STIFFNESS_REAR_TANGENT,
    LONGITUDINAL_ACCELERATION,
    N_STATES,
    WHEELS,
    TwoTrackModel,
)
from truthsim.pipeline import runner as bench
from truthsim.pipeline.simulate import SimulationSettings, simulate
from truthsim.pipeline.understeer import measure_understeer_gradient
from truthsim.vehicle import GRAVITY, load_vehicle
from tyres import LinearTyre, MagicFormulaTyre

VEHICLE = load_vehicle("paper-sedan")
TWO_TRACK = VEHICLE.require_two_track()
WEIGHT = VEHICLE.mass * GRAVITY
QUIET = SimulationSettings(steer_noise_std=0.0)
SPEED_80 = 80.0 / 3.6
TEST_TYRE_FILE = Path(__file__).parent / "data" / "tyres" / "mf_185_80R14_microbus.tir"
LOAD_COLUMNS = [f"vertical_load_{wheel} [N]" for wheel in WHEELS]


@pytest.fixture(scope="module")
def model() -> TwoTrackModel:
    return TwoTrackModel(VEHICLE)


@pytest.fixture(scope="module")
def sine_run(model: TwoTrackModel) -> pd.DataFrame:
    """Paper sine manoeuvre (80 km/h, 60 deg), 4 s, with the default steer noise: ~0.7 g."""
    return simulate(model, SinePassing(duration=4.0), VEHICLE.steering_ratio)


@pytest.fixture(scope="module")
def steady_turn(model: TwoTrackModel) -> pd.DataFrame:
    """30 deg steering-wheel step at 80 km/h, held 3.35 s: a steady turn at about 0.5 g."""
    maneuver = StepSteer(speed=SPEED_80, amplitude=math.radians(30.0), duration=4.0)
    return simulate(model, maneuver, VEHICLE.steering_ratio, QUIET)


# ---------------------------------------------------------------- parameters, equilibrium


def test_actual_axle_cornering_stiffness_is_the_spec_value(model: TwoTrackModel) -> None:
    # docs/models/truth-models.md: about 161 kN/rad front and 234 kN/rad rear with the Table 1
    # geometry
    front, rear = model.static_cornering_stiffness()
    assert front == pytest.approx(161.1e3, rel=1e-3)
    assert rear == pytest.approx(233.7e3, rel=1e-3)


@pytest.mark.parametrize(
    "options",
    [{}, {"rolling_resistance_coefficient": 0.012, "drag_area": 0.7}],
    ids=["no-resistance", "rolling-and-drag"],
)
def test_initial_state_is_an_equilibrium(options: dict) -> None:
    plant = TwoTrackModel(VEHICLE, **options)
    state = plant.initial_state(SPEED_80)
    rates = plant.derivatives(0.0, state, ControlInput(steer_angle=0.0, target_speed=SPEED_80))
    expected = np.zeros(N_STATES)
    expected[7] = SPEED_80  # only X moves
    np.testing.assert_allclose(rates, expected, atol=1e-9)


def test_invalid_parameters_name_the_field() -> None:
    with pytest.raises(ConfigError, match="low_speed_limit = 0.0"):
        TwoTrackModel(VEHICLE, low_speed_limit=0.0)
    with pytest.raises(ConfigError, match="drag_area = -1.0"):
        TwoTrackModel(VEHICLE, drag_area=-1.0)
    with pytest.raises(ConfigError, match="ackermann_fraction = 2.0"):
        TwoTrackModel(VEHICLE, ackermann_fraction=2.0)
    with pytest.raises(ConfigError, match="no 'two_track' section"):
        TwoTrackModel(dataclasses.replace(VEHICLE, two_track=None))


# ---------------------------------------------------------------- loads


def test_vertical_loads_sum_to_weight_at_every_sample(sine_run: pd.DataFrame) -> None:
    loads = sine_run[LOAD_COLUMNS].to_numpy()
    np.testing.assert_allclose(loads.sum(axis=1), WEIGHT, rtol=1e-9)
    # and the loads really move: more than 2 kN between the front wheels at the peaks
    assert np.max(np.abs(loads[:, 0] - loads[:, 1])) > 2000.0


def test_vertical_loads_stay_non_negative_and_sum_to_weight_at_wheel_lift(
    model: TwoTrackModel,
) -> None:
    ax, ay = np.meshgrid(np.linspace(-15.0, 15.0, 13), np.linspace(-20.0, 20.0, 17))
    loads = model.vertical_loads(ax, ay)
    assert loads.shape == (*ax.shape, 4)
    assert np.all(loads >= 0.0)
    np.testing.assert_allclose(loads.sum(axis=-1), WEIGHT, rtol=1e-12)


def test_steady_turn_load_transfer_matches_closed_form(steady_turn: pd.DataFrame) -> None:
    final = steady_turn.iloc[-1]
    lateral_acceleration = final[signal_names.LATERAL_ACCELERATION]
    assert lateral_acceleration > 0.4 * GRAVITY  # a real turn, not a straight line
    assert abs(final[signal_names.YAW_ACCELERATION]) < 1e-4  # steady
    # ΔF_z per wheel = M a_y h share / t (outer = right wheel gains in a left turn)
    h, share = TWO_TRACK.cg_height, TWO_TRACK.roll_stiffness_front_share
    moment = VEHICLE.mass * lateral_acceleration * h
    front = 0.5 * (final["vertical_load_fr [N]"] - final["vertical_load_fl [N]"])
    rear = 0.5 * (final["vertical_load_rr [N]"] - final["vertical_load_rl [N]"])
    assert front == pytest.approx(moment * share / TWO_TRACK.track_front, rel=1e-3)
    assert rear == pytest.approx(moment * (1.0 - share) / TWO_TRACK.track_rear, rel=1e-3)
    # the lagged accelerations behind the loads have caught up with the actual ones
    assert abs(final["load_transfer_lateral_acceleration_lag [m/s^2]"]) < 1e-3


# ---------------------------------------------------------------- truth frame


def test_truth_frame_has_every_documented_column(sine_run: pd.DataFrame) -> None:
    expected = [
        *signal_names.CORE_TRUTH_COLUMNS,
        LONGITUDINAL_ACCELERATION,
        POSITION_X,
        POSITION_Y,
        YAW_ANGLE,
        "lateral_velocity [m/s]",
        CORNERING_STIFFNESS_FRONT_SECANT,
        CORNERING_STIFFNESS_FRONT_TANGENT,
        CORNERING_STIFFNESS_REAR_SECANT,
        CORNERING_STIFFNESS_REAR_TANGENT,
    ]
    for wheel in WHEELS:
        for quantity in (
            "vertical_load_{} [N]",
            "slip_angle_{} [rad]",
            "slip_ratio_{} [-]",
            "longitudinal_force_{} [N]",
            "lateral_force_{} [N]",
            "friction_utilisation_{} [-]",
            "wheel_speed_{} [rad/s]",
        ):
            expected.append(quantity.format(wheel))
    missing = [name for name in expected if name not in sine_run.columns]
    assert not missing
    assert np.all(np.isfinite(sine_run[expected].to_numpy()))
    assert len(sine_run) == 401


def test_truth_signals_are_consistent(sine_run: pd.DataFrame, model: TwoTrackModel) -> None:
    front, rear = model.static_cornering_stiffness()
    np.testing.assert_array_equal(sine_run[signal_names.CORNERING_STIFFNESS_FRONT], front)
    np.testing.assert_array_equal(sine_run[signal_names.CORNERING_STIFFNESS_REAR], rear)
    vx = sine_run[signal_names.SPEED].to_numpy()
    vy = sine_run["lateral_velocity [m/s]"].to_numpy()
    np.testing.assert_allclose(sine_run[signal_names.SIDESLIP], np.arctan(vy / vx), rtol=1e-12)
    # straight running at t = 0: the tangent stiffness is the static Kya (at alpha = -SHy)
    first = sine_run.iloc[0]
    assert first[CORNERING_STIFFNESS_FRONT_TANGENT] == pytest.approx(front, rel=0.01)
    assert first[CORNERING_STIFFNESS_REAR_TANGENT] == pytest.approx(rear, rel=0.01)
    # at 0.7 g the tyres saturate: the effective stiffness drops well below the static one
    assert sine_run[CORNERING_STIFFNESS_FRONT_TANGENT].min() < 0.7 * front
    utilisation = sine_run[[f"friction_utilisation_{wheel} [-]" for wheel in WHEELS]]
    assert 0.5 < utilisation.to_numpy().max() < 1.0


def test_rate_columns_are_the_derivatives_of_the_state_columns(
    steady_turn: pd.DataFrame,
) -> None:
    # Once the steering is held (the step's ramp ends at 0.65 s), the signals are smooth and
    # the central difference of the sideslip and yaw-rate columns matches the rate columns.
    step = 0.01
    time = steady_turn[signal_names.TIME].to_numpy()
    held = (time[1:-1] > 0.7) & (time[1:-1] < 2.0)
    for rate, signal in (
        (signal_names.SIDESLIP_RATE, signal_names.SIDESLIP),
        (signal_names.YAW_ACCELERATION, signal_names.YAW_RATE),
    ):
        values = steady_turn[signal].to_numpy()
        central = (values[2:] - values[:-2]) / (2.0 * step)
        derivative = steady_turn[rate].to_numpy()[1:-1]
        scale = np.max(np.abs(derivative[held]))
        assert scale > 0.0
        assert np.max(np.abs(central[held] - derivative[held])) < 0.01 * scale, signal


def test_speed_hold_keeps_the_target_speed(sine_run: pd.DataFrame) -> None:
    deviation = np.abs(sine_run[signal_names.SPEED] - SPEED_80)
    assert deviation.max() < 0.5 / 3.6  # 0.5 km/h


# ---------------------------------------------------------------- linear limit, symmetry


def _small_step_responses(plant: TwoTrackModel) -> tuple[pd.DataFrame, pd.DataFrame]:
    """2 deg steering-wheel step at 80 km/h (a_y ≈ 0.03 g) on ``plant`` and on the linear
    single-track model with the plant's actual axle stiffness."""
    maneuver = StepSteer(speed=SPEED_80, amplitude=math.radians(2.0), duration=3.0)
    front, rear = plant.static_cornering_stiffness()
    linear = LinearSingleTrack(VEHICLE.with_cornering_stiffness(front, rear).single_track())
    return (
        simulate(plant, maneuver, VEHICLE.steering_ratio, QUIET),
        simulate(linear, maneuver, VEHICLE.steering_ratio, QUIET),
    )


def _relative_rms_difference(actual: np.ndarray, reference: np.ndarray) -> float:
    return float(np.sqrt(np.mean((actual - reference) ** 2)) / np.sqrt(np.mean(reference**2)))


def test_small_steer_matches_linear_single_track_with_actual_stiffness(
    model: TwoTrackModel,
) -> None:
    # The paper tyres (shifts SHy, SVy zeroed in the files): at small slip each axle's
    # stiffness is the static Kya sum, so the 7-DOF must reduce to the bicycle model
    # (issue: within 3 %; measured well inside 1 %).
    two_track, linear = _small_step_responses(model)
    for column in (signal_names.YAW_RATE, signal_names.SIDESLIP):
        actual, reference = two_track[column].to_numpy(), linear[column].to_numpy()
        assert actual[-1] == pytest.approx(reference[-1], rel=0.01), column
        assert _relative_rms_difference(actual, reference) < 0.01, column


def test_linear_tyres_reproduce_the_linear_single_track_model() -> None:
    # With linear tyres (no load sensitivity) the steady state is the bicycle model's; in
    # the transient the wheels' spin inertia acts like about 1.4 % more yaw inertia (the
    # outer wheels must spin up as the car yaws), so the yaw rate lags by < 0.5 %.
    front, rear = TwoTrackModel(VEHICLE).static_cornering_stiffness()
    plant = TwoTrackModel(
        VEHICLE,
        tyre_front=LinearTyre(cornering_stiffness=0.5 * front, slip_stiffness=7e4),
        tyre_rear=LinearTyre(cornering_stiffness=0.5 * rear, slip_stiffness=8e4),
    )
    two_track, linear = _small_step_responses(plant)
    for column in (signal_names.YAW_RATE, signal_names.SIDESLIP):
        actual, reference = two_track[column].to_numpy(), linear[column].to_numpy()
        assert actual[-1] == pytest.approx(reference[-1], rel=1e-4), column
        assert _relative_rms_difference(actual, reference) < 0.005, column


def test_mirrored_steer_gives_mirrored_motion(model: TwoTrackModel) -> None:
    left = simulate(model, SinePassing(duration=2.0), VEHICLE.steering_ratio, QUIET)
    mirrored = SinePassing(duration=2.0, amplitude=-math.radians(60.0))
    right = simulate(model, mirrored, VEHICLE.steering_ratio, QUIET)
    assert np.max(np.abs(left[signal_names.YAW_RATE])) > 0.2  # a real manoeuvre
    for column in (
        "lateral_velocity [m/s]",
        signal_names.YAW_RATE,
        signal_names.SIDESLIP,
        POSITION_Y,
    ):
        np.testing.assert_allclose(right[column], -left[column], rtol=0, atol=1e-9)
    for column in (signal_names.SPEED, POSITION_X):
        np.testing.assert_allclose(right[column], left[column], rtol=0, atol=1e-9)
    np.testing.assert_allclose(
        right["vertical_load_fr [N]"], left["vertical_load_fl [N]"], rtol=1e-9
    )


# ---------------------------------------------------------------- manoeuvres


def test_understeer_gradient_is_positive(model: TwoTrackModel) -> None:
    result = measure_understeer_gradient(model, VEHICLE.wheelbase, VEHICLE.steering_ratio)
    # understeer; the closed form with the actual stiffness is 0.43 deg/g, load transfer
    # adds some: about 0.48 deg/g
    assert 0.3 < result.understeer_gradient_deg_per_g < 0.7


def test_understeer_measurement_reproduces_the_linear_closed_form() -> None:
    linear = LinearSingleTrack(VEHICLE.single_track())
    result = measure_understeer_gradient(linear, VEHICLE.wheelbase, VEHICLE.steering_ratio)
    a, b = VEHICLE.cg_to_front_axle, VEHICLE.cg_to_rear_axle
    closed_form = (
        VEHICLE.mass / VEHICLE.wheelbase
        * (b / VEHICLE.cornering_stiffness_front - a / VEHICLE.cornering_stiffness_rear)
    )  # fmt: skip
    assert result.understeer_gradient == pytest.approx(closed_form, rel=0.005)


def test_driver_keeps_iso3888_1_lane_change_within_the_cones(model: TwoTrackModel) -> None:
    body = VEHICLE.require_body()
    maneuver = DoubleLaneChange(
        vehicle_width=body.width,
        wheelbase=VEHICLE.wheelbase,
        steering_ratio=VEHICLE.steering_ratio,
    )
    truth = simulate(model, maneuver, VEHICLE.steering_ratio)
    assert bench.cone_hits(maneuver, truth, VEHICLE) == 0  # the runner's own count
    assert np.max(np.abs(truth[signal_names.SPEED] - maneuver.speed)) < 0.5 / 3.6
    np.testing.assert_allclose(truth[LOAD_COLUMNS].sum(axis=1), WEIGHT, rtol=1e-9)


# ---------------------------------------------------------------- robustness


class _Launch(Maneuver):
    """Straight start from ``initial`` to ``target`` speed with a fixed steering angle."""

    kind = "launch"

    def __init__(self, initial: float, target: float, steering_wheel: float) -> None:
        self._initial, self._target, self._angle = initial, target, steering_wheel

    @property
    def duration(self) -> float:
        return 3.0

    @property
    def initial_speed(self) -> float:
        return self._initial

    def target_speed(self, time: float) -> float:
        return self._target

    def steering_wheel_angle(self, pose: VehiclePose) -> float:
        return self._angle


@pytest.mark.parametrize("initial_speed", [0.5, 0.0])
def test_low_speed_start_stays_finite(model: TwoTrackModel, initial_speed: float) -> None:
    maneuver = _Launch(initial_speed, target=5.0, steering_wheel=math.radians(45.0))
    truth = simulate(model, maneuver, VEHICLE.steering_ratio)
    assert np.all(np.isfinite(truth.to_numpy()))
    speed = truth[signal_names.SPEED].to_numpy()
    assert speed[-1] == pytest.approx(5.0, abs=0.3)  # it accelerated to the target
    slip_ratio = truth[[f"slip_ratio_{wheel} [-]" for wheel in WHEELS]].to_numpy()
    assert np.max(np.abs(slip_ratio)) < 0.5  # no blow-up of the slip at low speed
    assert np.max(np.abs(truth[signal_names.YAW_RATE])) < 1.0


class _NaNAfter(TwoTrackModel):
    """A model whose right-hand side turns NaN after 25 ms."""

    def derivatives(self, time: float, state: np.ndarray, control: ControlInput) -> np.ndarray:
        rates = super().derivatives(time, state, control)
        if time > 0.025:
            rates[1] = math.nan
        return rates


@pytest.mark.parametrize("method", ["default", "Radau"])
def test_solver_failure_raises_simulation_error_with_solver_message(method: str) -> None:
    solver = TwoTrackModel.solver if method == "default" else SolverSettings(method=method)
    with pytest.raises(SimulationError) as failure:
        simulate(_NaNAfter(VEHICLE, solver=solver), SinePassing(duration=0.1), 20.0)
    message = str(failure.value)
    assert "Required step size is less than spacing between numbers" in message
    assert solver.method in message and "t = 0.020 s" in message


def test_nan_state_from_a_silent_solver_raises_simulation_error() -> None:
    # LSODA does not stop on NaN; the loop's finite-state check catches it
    plant = _NaNAfter(VEHICLE, solver=SolverSettings(method="LSODA"))
    with pytest.raises(SimulationError, match="non-finite after t = 0.020 s"):
        simulate(plant, SinePassing(duration=0.1), VEHICLE.steering_ratio)


# ---------------------------------------------------------------- stored regression

REGRESSION_STATE = np.array(
    [20.0, -0.3, 0.25, 61.0, 61.5, 60.8, 61.9, 12.0, -3.0, 0.3, 0.05, 0.4, 4.5]
)
REGRESSION_CONTROL = ControlInput(steer_angle=0.03, target_speed=20.5)
REGRESSION_CASES = {
    "plain": (
        {},
        [1.4315015715663615, -1.771876479271688, 0.26510842557050995, -99.69033699992643,
         -107.01163904362733, 180.4826809964147, 84.35008115414603, 19.195385844510522,
         5.623803186489109, 0.25, 0.41882531050638816, 221.3003143132723,
         -254.37529585433757],
    ),
    "resistance-ackermann": (
        {"rolling_resistance_coefficient": 0.012, "drag_area": 0.7, "ackermann_fraction": 0.5},
        [1.311482466262088, -1.77387604616457, 0.26348195699833843, -104.9045159765111,
         -122.15220093301144, 209.73888064243238, 108.37908080016372, 19.195385844510522,
         5.623803186489109, 0.25, 0.41882531050638816, 197.2964932524176, -254.775209232914],
    ),
}  # fmt: skip


@pytest.mark.parametrize("case", sorted(REGRESSION_CASES))
def test_derivatives_regression(case: str) -> None:
    # paper-sedan geometry with the (unmodified) microbus test tyre on both axles
    options, expected = REGRESSION_CASES[case]
    tyre = MagicFormulaTyre.from_tir(TEST_TYRE_FILE)
    plant = TwoTrackModel(VEHICLE, tyre_front=tyre, tyre_rear=tyre, **options)
    rates = plant.derivatives(0.0, REGRESSION_STATE, REGRESSION_CONTROL)
    np.testing.assert_allclose(rates, expected, rtol=1e-9, atol=1e-12)
