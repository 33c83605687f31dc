"""The simulation loop: manoeuvre -> plant, sampled at a fixed rate (SPEC §3).

At every sample k (100 Hz by default) the loop asks the manoeuvre for the steering-wheel angle
given the vehicle's pose, adds the seeded process noise to the road-wheel angle (SPEC §3a),
and integrates the plant over one sample interval with that input held (zero-order hold),
with scipy's solvers (continuous plants: one solver object for the run, re-targeted at
each sample, :mod:`truthsim.held_control`) or the plant's own map (discrete reference
truth). Solver failure raises :class:`~truthsim.errors.SimulationError` with the solver's
message and the time.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd

from maneuvers.base import Maneuver
from truthsim.errors import ConfigError, SimulationError
from truthsim.held_control import HeldControlIntegrator
from truthsim.plant import ControlInput, Plant


@dataclass(frozen=True)
class SimulationSettings:
    """How the truth is run.

    sample_rate [Hz] of the control and output grid; steer_noise_std [rad]: standard deviation
    of the process noise added to the road-wheel angle, drawn once per sample and held over
    it (SPEC §3a); seed of the numpy Generator (an int or a tuple of ints).

    Default noise: the observers' Qd = Δt Bx Q Bxᵀ with σ_δ = 0.3 deg (SPEC §2) describes a
    per-step steer disturbance of variance Δt σ_δ², i.e. a standard deviation of
    σ_δ √Δt = 0.03 deg at 100 Hz. The default truth draws exactly that, so on the discrete
    reference truth the paper's filter is the exact model, noise statistics included.
    """

    sample_rate: float = 100.0
    steer_noise_std: float = math.radians(0.3) * math.sqrt(0.01)
    seed: int | tuple[int, ...] = 0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.sample_rate) and self.sample_rate > 0):
            raise ConfigError(f"sample_rate = {self.sample_rate!r}: expected a positive number")
        if not (math.isfinite(self.steer_noise_std) and self.steer_noise_std >= 0):
            raise ConfigError(f"steer_noise_std = {self.steer_noise_std!r}: expected a number >= 0")


STEERING_WHEEL_ANGLE = "steering_wheel_angle [rad]"
STEER_ANGLE_COMMAND = "steer_angle_command [rad]"
TARGET_SPEED = "target_speed [m/s]"


def simulate(
    plant: Plant,
    maneuver: Maneuver,
    steering_ratio: float,
    settings: SimulationSettings = SimulationSettings(),
) -> pd.DataFrame:
    """Run ``maneuver`` on ``plant``; return the ground truth sampled at ``sample_rate``.

    Besides the plant's truth columns, the frame holds the commanded steering-wheel angle
    and road-wheel angle (what a steering-angle sensor would read, without the process
    noise) and the target speed. ``steer_angle [rad]`` is the angle the plant actually saw.
    """
    step = 1.0 / settings.sample_rate
    time, steer_noise = sample_grid(maneuver, settings)
    n_samples = time.size

    maneuver.reset()
    state = plant.initial_state(maneuver.initial_speed)
    integrator = None if plant.discrete else plant_integrator(plant)
    states = np.empty((n_samples, state.size))
    steering_wheel = np.empty(n_samples)
    target_speed = np.empty(n_samples)
    for k in range(n_samples):
        t = time[k]
        target_speed[k] = maneuver.target_speed(t)
        steering_wheel[k] = maneuver.steering_wheel_angle(plant.pose(t, state))
        control = held_control(steering_wheel[k], steering_ratio, steer_noise[k], target_speed[k])
        state = plant.start_interval(state, control)
        states[k] = state
        if k < n_samples - 1:
            state = _advance(plant, integrator, t, time[k + 1], state, control, step)

    return truth_frame(
        plant, time, states, steering_wheel, steering_ratio, steer_noise, target_speed
    )


def sample_grid(maneuver: Maneuver, settings: SimulationSettings) -> tuple[np.ndarray, np.ndarray]:
    """The sample times [s] of a run and its seeded steer noise [rad], one draw per sample."""
    n_samples = int(round(maneuver.duration * settings.sample_rate)) + 1
    time = np.arange(n_samples) * (1.0 / settings.sample_rate)
    rng = np.random.default_rng(settings.seed)
    return time, rng.normal(0.0, settings.steer_noise_std, n_samples)


def held_control(
    steering_wheel_angle: float, steering_ratio: float, steer_noise: float, target_speed: float
) -> ControlInput:
    """The control held over one interval: road-wheel angle = steering-wheel angle / ratio
    plus the process noise [rad]; target speed [m/s]."""
    return ControlInput(
        steer_angle=steering_wheel_angle / steering_ratio + steer_noise,
        target_speed=target_speed,
    )


def truth_frame(
    plant: Plant,
    time: np.ndarray,
    states: np.ndarray,
    steering_wheel: np.ndarray,
    steering_ratio: float,
    steer_noise: np.ndarray,
    target_speed: np.ndarray,
) -> pd.DataFrame:
    """The plant's truth at the samples plus the command and target-speed columns."""
    command = steering_wheel / steering_ratio
    truth = plant.truth(time, states, command + steer_noise, target_speed)
    truth[STEERING_WHEEL_ANGLE] = steering_wheel
    truth[STEER_ANGLE_COMMAND] = command
    truth[TARGET_SPEED] = target_speed
    return truth


def plant_integrator(plant: Plant) -> HeldControlIntegrator:
    """The integrator of one run of a continuous plant, with the plant's solver settings."""
    return HeldControlIntegrator(plant.derivatives, plant.solver, plant.name)


def _advance(
    plant: Plant,
    integrator: HeldControlIntegrator | None,
    time: float,
    end_time: float,
    state: np.ndarray,
    control: ControlInput,
    step: float,
) -> np.ndarray:
    if integrator is None:
        new_state = plant.advance(state, control, step)
    else:
        new_state = integrator.advance(time, state, control, end_time)
    if not np.all(np.isfinite(new_state)):
        raise SimulationError(
            f"{plant.name}: the state became non-finite after t = {time:.3f} s "
            f"(steer {control.steer_angle:.4f} rad, target speed {control.target_speed:.2f} m/s)"
        )
    return new_state
