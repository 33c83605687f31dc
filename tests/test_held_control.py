"""One scipy solver per run, re-targeted at each sample (truthsim.pipeline.held_control)."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from maneuvers import SinePassing, StepSteer
from maneuvers.base import VehiclePose
from truthsim.core import signal_names
from truthsim.errors import SimulationError
from truthsim.models.base import (
    COMMON_TRUTH_COLUMNS,
    ControlInput,
    SolverSettings,
    TruthModel,
    TruthSignals,
)
from truthsim.models.two_track import TwoTrackModel
from truthsim.pipeline.held_control import RETARGETED_METHODS, HeldControlIntegrator
from truthsim.pipeline.simulate import STEERING_WHEEL_ANGLE, SimulationSettings, simulate
from truthsim.vehicle import load_vehicle

VEHICLE = load_vehicle("paper-sedan")


class HeldInputIntegrator(TruthModel):
    """x₀' = steer angle, x₁' = −x₁ + target speed; the target speed also resets x₂ at
    each interval start (as the linear truths set their speed there)."""

    name = "held-input"
    signals = TruthSignals(columns=COMMON_TRUTH_COLUMNS + ("x0", "x1", "x2"))

    def __init__(self, method: str) -> None:
        self.solver = SolverSettings(method=method, rtol=1e-8, atol=1e-10)

    @classmethod
    def from_vehicle(cls, vehicle, road_friction=1.0):
        cls.check_road_friction(road_friction)
        return cls("RK45")

    def observer_parameters(self):
        return VEHICLE.single_track()

    def initial_state(self, speed: float) -> np.ndarray:
        return np.array([0.0, 0.0, speed])

    def start_interval(self, state: np.ndarray, control: ControlInput) -> np.ndarray:
        state = state.copy()
        state[2] = control.target_speed
        return state

    def derivatives(self, time: float, state: np.ndarray, control: ControlInput) -> np.ndarray:
        return np.array([control.steer_angle, control.target_speed - state[1], 0.0])

    def pose(self, time: float, state: np.ndarray) -> VehiclePose:
        return VehiclePose(time=time, x=0.0, y=0.0, yaw=0.0, speed=float(state[2]))

    def truth(self, time, states, steer_angle, target_speed) -> pd.DataFrame:
        frame = pd.DataFrame({name: np.zeros(time.size) for name in COMMON_TRUTH_COLUMNS})
        frame[signal_names.TIME] = time
        for i, name in enumerate(("x0", "x1", "x2")):
            frame[name] = states[:, i]
        return frame


@pytest.mark.parametrize("method", sorted(RETARGETED_METHODS))
def test_each_interval_integrates_its_own_held_control(method: str) -> None:
    # x₀ is the running sum of the held steer angles × Δt: exact for any Runge-Kutta step,
    # but only if the cached first stage is recomputed with the new control at each sample
    # (a stale first-same-as-last stage would carry the previous control into the step)
    plant = HeldInputIntegrator(method)
    steering = StepSteer(speed=1.0, amplitude=2.0, ramp_time=0.0, start_time=0.05, duration=0.3)
    settings = SimulationSettings(steer_noise_std=0.01, seed=3)
    truth = simulate(plant, steering, 1.0, settings)
    noise = np.random.default_rng(3).normal(0.0, 0.01, 31)
    time = np.arange(31) * 0.01
    steer = truth[STEERING_WHEEL_ANGLE].to_numpy() + noise
    assert set(truth[STEERING_WHEEL_ANGLE]) == {0.0, 2.0}
    expected = np.concatenate([[0.0], np.cumsum(steer[:-1]) * 0.01])
    np.testing.assert_allclose(truth["x0"], expected, rtol=0, atol=1e-13)
    # x₁ relaxes towards the target; the state reset at each interval start is kept
    np.testing.assert_allclose(truth["x1"], 1.0 - np.exp(-time), rtol=0, atol=1e-8)
    np.testing.assert_array_equal(truth["x2"], 1.0)


def test_one_solver_object_serves_the_whole_run() -> None:
    plant = HeldInputIntegrator("RK45")
    integrator = HeldControlIntegrator(plant.derivatives, plant.solver, plant.name)
    state = plant.initial_state(1.0)
    state = integrator.advance(0.0, state, ControlInput(1.0, 1.0), 0.01)
    solver = integrator.solver
    state = integrator.advance(0.01, state, ControlInput(-1.0, 1.0), 0.02)
    assert integrator.solver is solver and solver.t == 0.02
    assert state[0] == pytest.approx(0.0, abs=1e-15)
    # an interval that does not start where the last one ended gets a new solver
    integrator.advance(0.5, state, ControlInput(1.0, 1.0), 0.51)
    assert integrator.solver is not solver


def test_retargeted_run_matches_one_solve_ivp_call_per_interval() -> None:
    # the same truth as the former loop (a fresh solve_ivp per 10 ms) within the
    # integration error: DOP853 rtol 1e-3 re-targeted against RK45 rtol 1e-10 fresh (Radau at
    # rtol 1e-9 gives the same reference to 3e-12 deg/s and took 10x as long)
    maneuver = SinePassing(duration=1.5)
    fast = simulate(TwoTrackModel(VEHICLE), maneuver, VEHICLE.steering_ratio)
    tight = TwoTrackModel(VEHICLE, solver=SolverSettings("RK45", rtol=1e-10, atol=1e-12))
    reference = simulate(tight, maneuver, VEHICLE.steering_ratio)
    yaw_rate_error = np.degrees(
        np.abs(fast[signal_names.YAW_RATE] - reference[signal_names.YAW_RATE])
    )
    sideslip_error = np.degrees(
        np.abs(fast[signal_names.SIDESLIP] - reference[signal_names.SIDESLIP])
    )
    assert np.max(np.degrees(np.abs(reference[signal_names.YAW_RATE]))) > 15.0
    assert np.max(yaw_rate_error) < 2e-4  # deg/s
    assert np.max(sideslip_error) < 5e-5  # deg


def test_solver_failure_names_method_and_interval() -> None:
    class Failing(HeldInputIntegrator):
        def derivatives(self, time, state, control):
            return (
                np.full(3, math.nan) if time > 0.015 else super().derivatives(time, state, control)
            )

    with pytest.raises(SimulationError, match=r"scipy RK23 failed between t = 0.010 s and 0.020"):
        simulate(Failing("RK23"), StepSteer(speed=1.0, amplitude=1.0, duration=1.0), 1.0)
