"""Road friction (issue #8 part 1): the scaled tyres, the 7-DOF truth on a low-friction road,
loss of control in the single and batched simulation, the suite key and the result columns."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from maneuvers import StepSteer
from truthsim.core import signal_names
from truthsim.errors import ConfigError, SimulationError
from truthsim.models.base import ControlInput
from truthsim.models.registry import make_truth_model
from truthsim.models.two_track import SIDESLIP_LIMIT_DEG, TwoTrackModel
from truthsim.models.two_track_kernel import axle_slip_angles
from truthsim.pipeline import runner
from truthsim.pipeline.batch import Run, simulate_many_with_outcome
from truthsim.pipeline.simulate import (
    SimulationOutcome,
    SimulationSettings,
    simulate,
    simulate_with_outcome,
)
from truthsim.pipeline.suite import load_suite, suite_from_mapping
from truthsim.vehicle import GRAVITY, load_vehicle
from tyres import PAPER_FRONT_TYRE_FILE, PAPER_REAR_TYRE_FILE, MagicFormulaTyre
from tyres.magic_formula_kernel import coefficient_record, magic_formula_forces

VEHICLE = load_vehicle("paper-sedan")
LOW_FRICTION = 0.35
SPEED = 80 / 3.6


def _step(angle_deg: float, duration: float = 4.0) -> StepSteer:
    return StepSteer(speed=SPEED, amplitude=math.radians(angle_deg), duration=duration)


# ---------------------------------------------------------------- the scaled tyre


@pytest.mark.parametrize("load", [2000.0, 4000.0])
@pytest.mark.parametrize("tyre_file", [PAPER_FRONT_TYRE_FILE, PAPER_REAR_TYRE_FILE])
def test_road_friction_scales_the_peak_force_and_keeps_the_cornering_stiffness(tyre_file, load):
    tyre = MagicFormulaTyre.from_tir(tyre_file)
    low = tyre.with_friction_scaling(LOW_FRICTION)
    assert low.coefficients.LMUY == pytest.approx(LOW_FRICTION * tyre.coefficients.LMUY)
    assert low.coefficients.LMUX == pytest.approx(LOW_FRICTION * tyre.coefficients.LMUX)
    # Kya (4.E25) and Kxk (4.E15) carry no lambda_mu: unchanged
    assert low.cornering_stiffness(load) == pytest.approx(tyre.cornering_stiffness(load), rel=1e-15)
    assert low.slip_stiffness(load) == pytest.approx(tyre.slip_stiffness(load), rel=1e-15)
    # the peak factors Dy, Dx and the largest pure-slip forces scale with mu
    assert low.lateral_factors(load).peak_factor == pytest.approx(
        LOW_FRICTION * tyre.lateral_factors(load).peak_factor, rel=1e-12
    )
    alpha = np.linspace(-0.5, 0.5, 20001)
    kappa = np.linspace(-0.5, 0.5, 20001)
    peak_fy = np.max(np.abs(tyre.pure_slip_forces(load, alpha, 0.0)[1]))
    peak_fy_low = np.max(np.abs(low.pure_slip_forces(load, alpha, 0.0)[1]))
    assert peak_fy_low / peak_fy == pytest.approx(LOW_FRICTION, rel=1e-4)
    peak_fx = np.max(np.abs(tyre.pure_slip_forces(load, 0.0, kappa)[0]))
    peak_fx_low = np.max(np.abs(low.pure_slip_forces(load, 0.0, kappa)[0]))
    assert peak_fx_low / peak_fx == pytest.approx(LOW_FRICTION, rel=1e-4)
    # the same slope at zero slip: within 0.1 % at 0.01 deg
    small = math.radians(0.01)
    slope = -(tyre.forces(load, small, 0.0)[1] - tyre.forces(load, -small, 0.0)[1]) / (2 * small)
    slope_low = -(low.forces(load, small, 0.0)[1] - low.forces(load, -small, 0.0)[1]) / (2 * small)
    assert slope_low == pytest.approx(slope, rel=1e-3)


def test_the_compiled_tyre_follows_the_scaled_coefficients():
    low = MagicFormulaTyre.from_tir(PAPER_FRONT_TYRE_FILE).with_friction_scaling(LOW_FRICTION)
    record = coefficient_record(low)
    for alpha, kappa in ((0.02, 0.0), (0.1, 0.05), (-0.2, -0.1)):
        expected = low.forces(3500.0, alpha, kappa)
        compiled = magic_formula_forces(record[0], 3500.0, alpha, kappa, 0.0)
        assert compiled == pytest.approx(tuple(float(f) for f in expected), rel=1e-12, abs=1e-9)


@pytest.mark.parametrize("factor", [0.0, -0.3, math.inf, math.nan, True, "0.5"])
def test_a_bad_friction_factor_is_refused(factor):
    tyre = MagicFormulaTyre.from_tir(PAPER_FRONT_TYRE_FILE)
    with pytest.raises(ValueError, match="friction factor"):
        tyre.with_friction_scaling(factor)


# ---------------------------------------------------------------- the truth models


def test_the_7dof_truth_scales_both_tyres_and_its_kernel():
    model = make_truth_model("two-track-7dof", VEHICLE, LOW_FRICTION)
    assert isinstance(model, TwoTrackModel) and model.road_friction == LOW_FRICTION
    for tyre in (model.tyre_front, model.tyre_rear):
        assert tyre.coefficients.LMUX == tyre.coefficients.LMUY == pytest.approx(LOW_FRICTION)
    assert model.kernel.tyre_front["LMUY"][0] == pytest.approx(LOW_FRICTION)
    assert model.kernel.tyre_rear["LMUX"][0] == pytest.approx(LOW_FRICTION)
    # the observers are told the same stiffness on any road: Kya does not change
    dry = make_truth_model("two-track-7dof", VEHICLE)
    assert model.static_cornering_stiffness() == pytest.approx(dry.static_cornering_stiffness())


@pytest.mark.parametrize("truth", ["linear-single-track", "linear-single-track-discrete"])
def test_a_linear_truth_refuses_road_friction(truth):
    with pytest.raises(ConfigError, match=rf"road_friction = 0\.5: truth model '{truth}'"):
        make_truth_model(truth, VEHICLE, 0.5)
    assert make_truth_model(truth, VEHICLE, 1.0).name == truth  # 1 is every model's road


@pytest.mark.parametrize("value", [0.0, -1.0, math.nan, "wet"])
def test_make_truth_model_refuses_a_bad_road_friction(value):
    with pytest.raises(ConfigError, match="road_friction"):
        make_truth_model("two-track-7dof", VEHICLE, value)


def test_road_friction_one_is_todays_truth():
    today = TwoTrackModel(VEHICLE)
    on_dry = make_truth_model("two-track-7dof", VEHICLE, 1.0)
    maneuver = _step(100.0, duration=8.0)
    settings = SimulationSettings(seed=(1, 2, 0))
    truth = simulate(on_dry, maneuver, VEHICLE.steering_ratio, settings)
    pd.testing.assert_frame_equal(
        truth, simulate(today, maneuver, VEHICLE.steering_ratio, settings), check_exact=True
    )
    assert len(truth) == 801  # the whole manoeuvre: the 0.95 g step does not lose control
    # tyre-regimes' 100 deg step (results.csv of main: 0.947827 g at seed 1)
    peak = float(np.max(np.abs(truth[signal_names.LATERAL_ACCELERATION]))) / GRAVITY
    assert peak == pytest.approx(0.9478, abs=2e-3)


# ---------------------------------------------------------------- loss of control


def test_a_step_beyond_the_grip_of_a_wet_road_ends_in_a_recorded_loss_of_control():
    # 50 deg at the steering wheel, 80 km/h: the linear single-track model's steady state
    # is about 0.9 g (0.875 g); a road of mu 0.35 gives about 0.37 g
    model = make_truth_model("two-track-7dof", VEHICLE, LOW_FRICTION)
    result = simulate_with_outcome(model, _step(50.0), VEHICLE.steering_ratio)
    outcome, truth = result.outcome, result.truth
    assert outcome.lost_control and not outcome.completed
    assert 1.0 < outcome.time < 2.5  # after the ramp (0.5-0.65 s), within about 1 s
    assert "axle sliding" in outcome.reason
    assert str(outcome).startswith(f"lost control at t = {outcome.time:.2f} s: ")
    assert truth[signal_names.TIME].iloc[-1] == pytest.approx(outcome.time)
    assert len(truth) == round(outcome.time * 100) + 1
    assert np.all(np.isfinite(truth.to_numpy()))
    peak = float(np.max(np.abs(truth[signal_names.LATERAL_ACCELERATION]))) / GRAVITY
    assert 0.3 < peak < 0.4  # what the wet road gives, not what the steering asked
    # friction use is relative to the scaled peak: the tyres are at their limit
    utilisation = truth[list(model.signals.friction_utilisation)].to_numpy()
    assert 0.95 < np.max(utilisation) < 1.1
    # simulate() returns the same truth frame
    pd.testing.assert_frame_equal(
        simulate(model, _step(50.0), VEHICLE.steering_ratio), truth, check_exact=True
    )


def test_the_model_says_why_it_lost_control():
    model = make_truth_model("two-track-7dof", VEHICLE)
    state = model.initial_state(SPEED)
    straight = ControlInput(steer_angle=0.0, target_speed=SPEED)
    assert model.loss_of_control(0.0, state, straight) is None
    spinning = state.copy()
    spinning[1] = SPEED * math.tan(math.radians(SIDESLIP_LIMIT_DEG + 1.0))
    assert "sideslip" in model.loss_of_control(0.0, spinning, straight)
    yawing = state.copy()
    yawing[2] = 3.0
    assert "yaw rate" in model.loss_of_control(0.0, yawing, straight)
    locked = state.copy()
    locked[3] = 0.0  # front-left wheel stopped at 80 km/h
    assert "FL locking" in model.loss_of_control(0.0, locked, straight)
    # the front tyres peak at 7.6 deg: a 16 deg slip angle is beyond twice that
    steered = ControlInput(steer_angle=math.radians(16.0), target_speed=SPEED)
    assert "front axle sliding" in model.loss_of_control(0.0, state, steered)


@pytest.mark.parametrize("ackermann", [0.0, 1.0])
def test_the_loss_of_control_check_sees_the_truths_slip_angles(ackermann):
    model = TwoTrackModel(VEHICLE, ackermann_fraction=ackermann)
    quiet = SimulationSettings(steer_noise_std=0.0)  # the applied steer is the command
    truth = simulate(model, _step(60.0, duration=2.0), VEHICLE.steering_ratio, quiet)
    for k in (0, 60, 150, len(truth) - 1):
        row = truth.iloc[k]
        slip = axle_slip_angles(
            row[signal_names.SPEED], row["lateral_velocity [m/s]"], row[signal_names.YAW_RATE],
            row["steer_angle_command [rad]"], model.kernel_parameters(),
        )  # fmt: skip
        expected = [row["slip_angle_front [rad]"], row["slip_angle_rear [rad]"]]
        assert slip == pytest.approx(expected, abs=1e-12)


def test_an_outcome_that_lost_control_needs_when_and_why():
    with pytest.raises(ConfigError, match="lost control needs"):
        SimulationOutcome(lost_control=True)
    assert str(SimulationOutcome()) == "completed"


def test_in_a_batch_one_run_losing_control_leaves_the_others_alone():
    model = make_truth_model("two-track-7dof", VEHICLE, LOW_FRICTION)
    settings = SimulationSettings(seed=(1, 2, 0))
    maneuvers = [_step(20.0), _step(50.0), _step(-15.0)]
    batch = simulate_many_with_outcome(
        model, [Run(m, settings) for m in maneuvers], VEHICLE.steering_ratio
    )
    singles = [simulate_with_outcome(model, m, VEHICLE.steering_ratio, settings) for m in maneuvers]
    assert [r.outcome.lost_control for r in batch] == [False, True, False]
    assert batch[1].outcome.time == pytest.approx(singles[1].outcome.time, abs=0.02)
    assert np.all(np.isfinite(batch[1].truth.to_numpy()))
    for together, alone in zip(batch, singles, strict=True):
        assert len(together.truth) == len(alone.truth) or together.outcome.lost_control
        rows = min(len(together.truth), len(alone.truth))
        for column, tolerance in ((signal_names.YAW_RATE, 1e-4), (signal_names.SIDESLIP, 1e-5)):
            difference = np.abs(
                together.truth[column].to_numpy()[:rows] - alone.truth[column].to_numpy()[:rows]
            )
            assert np.max(difference) < tolerance, column
    assert len(batch[0].truth) == len(batch[2].truth) == 401  # the others drove to the end


def test_a_solver_failure_names_the_case_and_the_seed(monkeypatch):
    suite = suite_from_mapping(
        {
            "truth": "two-track-7dof",
            "vehicle": "paper-sedan",
            "seeds": [3],
            "observers": ["fixed-ekf"],
            "cases": [{"name": "wet-step", "road_friction": 0.5, "maneuver": {
                "type": "step-steer", "speed_kph": 80, "steering_wheel_angle_deg": 20,
                "duration_s": 2}}],
        },
        Path("suite.yaml"),
    )  # fmt: skip

    def failing(*args, **kwargs):
        raise SimulationError("two-track-7dof: scipy DOP853 failed between t = 1.000 s and …")

    monkeypatch.setattr(runner, "simulate_with_outcome", failing)
    with pytest.raises(SimulationError, match=r"^case wet-step \(seed 3\): two-track-7dof"):
        runner.run_suite(suite)


# ---------------------------------------------------------------- the suite key


def _suite(case_keys: dict, truth: str = "two-track-7dof") -> dict:
    case = {"name": "c1", "maneuver": {"type": "step-steer"}, **case_keys}
    return {"truth": truth, "vehicle": "paper-sedan", "seeds": [1], "observers": ["fixed-ekf"],
            "cases": [case]}  # fmt: skip


def test_a_case_takes_road_friction():
    suite = suite_from_mapping(_suite({"road_friction": 0.35}), Path("s.yaml"))
    assert suite.cases[0].road_friction == 0.35
    assert suite_from_mapping(_suite({}), Path("s.yaml")).cases[0].road_friction == 1.0


@pytest.mark.parametrize(
    ("value", "expected"),
    [(0, "expected a finite number > 0"), (-0.2, "> 0"), ("wet", "expected a number"),
     (True, "expected a number"), (float("inf"), "finite")],
)  # fmt: skip
def test_a_bad_road_friction_names_case_field_and_value(value, expected):
    with pytest.raises(ConfigError, match=r"cases\[0\] \(c1\)\.road_friction = ") as error:
        suite_from_mapping(_suite({"road_friction": value}), Path("s.yaml"))
    assert expected in str(error.value)


def test_a_linear_truth_case_refuses_road_friction():
    with pytest.raises(ConfigError, match=r"road_friction = 0\.6: truth model 'linear-single"):
        suite_from_mapping(_suite({"road_friction": 0.6}, "linear-single-track"), Path("s.yaml"))


def test_the_built_in_suites_run_on_the_tyre_data_grip():
    for name in ("paper-7dof", "tyre-regimes", "paper-linear"):
        assert {case.road_friction for case in load_suite(name).cases} == {1.0}


# ---------------------------------------------------------------- end to end

WET_SUITE = """\
name: wet
description: a step beyond the grip of a wet road, and one within the grip of a dry one
truth: two-track-7dof
vehicle: paper-sedan
seeds: [1]
observers:
  - name: adaptive-ekf
    settings: {initial_stiffness_fraction: 0.7}
  - name: fixed-ekf
cases:
  - name: wet-step
    road_friction: 0.35
    maneuver: {type: step-steer, speed_kph: 80, steering_wheel_angle_deg: 50, duration_s: 4}
  - name: dry-step
    maneuver: {type: step-steer, speed_kph: 80, steering_wheel_angle_deg: 20, duration_s: 3}
"""


@pytest.mark.slow
@pytest.mark.parametrize("batched", [False, True])
def test_a_suite_with_road_friction_through_the_installed_script(tmp_path, batched):
    from tests.test_cli import truthsim

    suite = tmp_path / "wet.yaml"
    suite.write_text(WET_SUITE)
    out = tmp_path / "report"
    options = ["--batched"] if batched else []
    done = truthsim(
        "bench", "--suite", str(suite), "--out", str(out), "--no-figures", *options, cwd=tmp_path
    )
    assert done.returncode == 0, done.stderr
    assert "warning: case wet-step, seed 1: lost control at t = 1." in done.stderr
    results = pd.read_csv(out / "results.csv")
    columns = list(results.columns)
    start = columns.index("road_friction")
    assert columns[start : start + 4] == [
        "road_friction", "peak_friction_utilisation", "peak_lateral_acceleration_per_friction",
        "outcome",
    ]  # fmt: skip
    assert columns[start - 1] == "truth_warnings"  # appended after the last one then
    assert columns[start + 4 :] == ["observer_status", "divergence"]  # and the later ones
    wet = results[results["case"] == "wet-step"].iloc[0]
    dry = results[results["case"] == "dry-step"].iloc[0]
    assert wet["road_friction"] == 0.35 and dry["road_friction"] == 1.0
    assert wet["outcome"].startswith("lost control at t = 1.") and "axle sliding" in wet["outcome"]
    assert dry["outcome"] == "completed"
    for row in (wet, dry):
        assert row["peak_lateral_acceleration_per_friction"] == pytest.approx(
            row["peak_lateral_acceleration_g"] / row["road_friction"], rel=1e-8
        )
    assert 0.3 < wet["peak_lateral_acceleration_g"] < 0.4  # what mu = 0.35 gives
    assert 0.95 < wet["peak_friction_utilisation"] < 1.1  # relative to the scaled peak
    assert 0.3 < dry["peak_friction_utilisation"] < 0.5  # 0.35 g on a dry road
    # the observers were scored on the truth up to the loss of control
    series = pd.read_csv(out / "timeseries" / "wet-step" / "seed-1" / "log_and_truth.csv")
    lost_at = float(wet["outcome"].split("t = ")[1].split(" s")[0])
    assert series[signal_names.TIME].iloc[-1] == pytest.approx(lost_at, abs=0.006)
    assert np.isfinite(wet["beta_rmse_deg"])
    report = (out / "results.md").read_text()
    assert "- warning: case `wet-step`, seed 1: lost control at t = 1." in report
