"""Many 7-DOF runs integrated together (truthsim.pipeline.batch.simulate_many) against the same runs
one at a time (truthsim.pipeline.simulate.simulate)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from scipy.integrate import DOP853, RK23, RK45

from maneuvers import DoubleLaneChange, SinePassing, StepSteer
from truthsim.core import signal_names
from truthsim.errors import ConfigError
from truthsim.models.base import POSITION_Y, SolverSettings
from truthsim.models.single_track import DiscreteLinearSingleTrack
from truthsim.models.two_track import TwoTrackModel
from truthsim.pipeline.batch import PER_RUN_METHODS, Run, simulate_many
from truthsim.pipeline.simulate import (
    STEER_ANGLE_COMMAND,
    STEERING_WHEEL_ANGLE,
    TARGET_SPEED,
    SimulationSettings,
    simulate,
)
from truthsim.vehicle import load_vehicle

VEHICLE = load_vehicle("paper-sedan")
RATIO = VEHICLE.steering_ratio
#: controls and noise: the same numbers, bit for bit
CONTROL_COLUMNS = (
    STEERING_WHEEL_ANGLE,
    STEER_ANGLE_COMMAND,
    signal_names.STEER_ANGLE,
    TARGET_SPEED,
)


@pytest.fixture(scope="module")
def model() -> TwoTrackModel:
    return TwoTrackModel(VEHICLE)


def test_a_batch_of_one_is_the_single_run(model: TwoTrackModel) -> None:
    run = Run(SinePassing(duration=2.0), SimulationSettings(seed=5))
    (batched,) = simulate_many(model, [run], RATIO)
    single = simulate(model, run.maneuver, RATIO, run.settings)
    assert batched.equals(single)  # every column, bitwise


def test_batched_runs_agree_with_their_single_runs(model: TwoTrackModel) -> None:
    runs = [
        Run(StepSteer(speed=40 / 3.6, amplitude=math.radians(60.0), duration=2.0)),
        Run(SinePassing(duration=1.5), SimulationSettings(seed=1)),
        Run(StepSteer(speed=120 / 3.6, amplitude=math.radians(15.0), duration=2.0),
            SimulationSettings(seed=2, steer_noise_std=1e-3)),
    ]  # fmt: skip
    batched = simulate_many(model, runs, RATIO)
    for run, member in zip(runs, batched, strict=True):
        single = simulate(model, run.maneuver, RATIO, run.settings)
        assert list(member.columns) == list(single.columns) and len(member) == len(single)
        for column in CONTROL_COLUMNS:  # independent of the step sequence: identical
            np.testing.assert_array_equal(member[column], single[column])
        # the states: equal to within the integration error (the accuracy targets)
        yaw_rate = np.degrees(np.abs(member[signal_names.YAW_RATE] - single[signal_names.YAW_RATE]))
        sideslip = np.degrees(np.abs(member[signal_names.SIDESLIP] - single[signal_names.SIDESLIP]))
        assert np.max(yaw_rate) < 2e-4 and np.max(sideslip) < 5e-5
        np.testing.assert_allclose(
            member[signal_names.SPEED], single[signal_names.SPEED], rtol=1e-7
        )
    assert np.max(np.degrees(np.abs(batched[0][signal_names.YAW_RATE]))) > 10.0  # a real manoeuvre


def test_a_closed_loop_run_can_share_a_batch(model: TwoTrackModel) -> None:
    lane_change = DoubleLaneChange(
        wheelbase=VEHICLE.wheelbase,
        steering_ratio=RATIO,
        vehicle_width=VEHICLE.require_body().width,
    )
    runs = [Run(lane_change), Run(SinePassing(duration=3.0))]
    batched = simulate_many(model, runs, RATIO)
    single = simulate(model, lane_change, RATIO, runs[0].settings)
    yaw_rate = np.degrees(np.abs(batched[0][signal_names.YAW_RATE] - single[signal_names.YAW_RATE]))
    assert np.max(yaw_rate) < 2e-4
    assert np.max(np.abs(batched[0][POSITION_Y] - single[POSITION_Y])) < 1e-4


@pytest.mark.parametrize("method", sorted(PER_RUN_METHODS))
def test_error_norm_is_the_worst_of_the_runs_own_norms(method: str) -> None:
    # three runs of four states; the per-run norm must be scipy's norm of each run alone
    rng = np.random.default_rng(9)
    scipy_class = {"RK23": RK23, "RK45": RK45, "DOP853": DOP853}[method]
    stacked = PER_RUN_METHODS[method](lambda t, y: -y, 0.0, np.ones(12), 1.0)
    alone = scipy_class(lambda t, y: -y, 0.0, np.ones(4), 1.0)
    stacked.runs = 3
    K = rng.normal(size=(stacked.n_stages + 1, 12))
    scale = rng.uniform(0.5, 2.0, 12)
    per_run = [
        alone._estimate_error_norm(K[:, 4 * i : 4 * i + 4], 0.01, scale[4 * i : 4 * i + 4])
        for i in range(3)
    ]
    assert stacked._estimate_error_norm(K, 0.01, scale) == pytest.approx(max(per_run), rel=1e-13)
    stacked.runs = 1  # one run: scipy's own norm, bitwise
    assert stacked._estimate_error_norm(K, 0.01, scale) == scipy_class._estimate_error_norm(
        stacked, K, 0.01, scale
    )


def test_batches_it_cannot_run_are_refused(model: TwoTrackModel) -> None:
    runs = [Run(SinePassing(duration=1.0)), Run(SinePassing(duration=1.0), SimulationSettings(50))]
    with pytest.raises(ConfigError, match="share one sample rate"):
        simulate_many(model, runs, RATIO)
    with pytest.raises(ConfigError, match="is discrete"):
        simulate_many(DiscreteLinearSingleTrack(VEHICLE.single_track()), runs[:1], RATIO)
    radau = TwoTrackModel(VEHICLE, solver=SolverSettings("Radau"))
    with pytest.raises(ConfigError, match="Radau"):
        simulate_many(radau, runs[:1], RATIO)
    assert simulate_many(model, [], RATIO) == []


def test_the_runner_batched_gives_the_numbers_run_by_run():
    """run_suite(batched=True): the linear truth (restarted per sample, never batched) and
    every observer give exactly the numbers of the run-by-run path; the batched 7-DOF
    truths differ from their single runs within the integration tolerance, so their scores
    agree to the solver's level."""
    from truthsim.pipeline.runner import run_suite
    from truthsim.pipeline.suite import suite_from_mapping

    suite = suite_from_mapping(
        {
            "vehicle": "paper-sedan",
            "seeds": [1, 2],
            "observers": ["adaptive-ekf", "fixed-ekf"],
            "cases": [
                {"name": "lin", "truth": "linear-single-track",
                 "maneuver": {"type": "sine-passing", "duration_s": 2}},
                {"name": "seven-a", "truth": "two-track-7dof",
                 "maneuver": {"type": "step-steer", "speed_kph": 60,
                              "steering_wheel_angle_deg": 40, "duration_s": 2}},
                {"name": "seven-b", "truth": "two-track-7dof",
                 "maneuver": {"type": "sine-passing", "speed_kph": 90, "duration_s": 2}},
            ],
        },
        Path("batch-test.yaml"),
    )  # fmt: skip
    single = run_suite(suite).results_frame().drop(columns="us_per_step")
    batched = run_suite(suite, batched=True).results_frame().drop(columns="us_per_step")
    assert list(single.columns) == list(batched.columns)
    linear = single["truth"] == "linear-single-track"
    pd.testing.assert_frame_equal(single[linear], batched[linear])
    seven = ~linear
    assert seven.sum() == 8
    for column in ("beta_rmse_deg", "yaw_rate_rmse_deg_s", "cf_final_error_pct"):
        np.testing.assert_allclose(
            batched.loc[seven, column], single.loc[seven, column], rtol=2e-3, atol=1e-6
        )
    assert not np.array_equal(batched.loc[seven, "beta_rmse_deg"],
                              single.loc[seven, "beta_rmse_deg"])  # really batched  # fmt: skip
