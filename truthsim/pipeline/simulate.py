"""The simulation loop: manoeuvre -> truth model, sampled at a fixed rate (SPEC §3).

At every sample k (100 Hz by default) the loop asks the manoeuvre for the steering-wheel angle
given the vehicle's pose, adds the seeded process noise to the road-wheel angle (SPEC §3a),
and integrates the truth model over one sample interval with that input held (zero-order hold),
with ``scipy.integrate.solve_ivp`` (continuous models) or the model's own map (discrete
reference truth). Solver failure raises :class:`~truthsim.errors.SimulationError` with the
solver's message and the time.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy.integrate import solve_ivp

from checks import non_negative, positive
from maneuvers.base import Maneuver
from truthsim.errors import ConfigError, SimulationError
from truthsim.models.base import (
    STEER_ANGLE_COMMAND,
    STEERING_WHEEL_ANGLE,
    TARGET_SPEED,
    ControlInput,
    TruthModel,
)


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
        positive("sample_rate", self.sample_rate, "Hz", error=ConfigError)
        non_negative("steer_noise_std", self.steer_noise_std, "rad", error=ConfigError)


def simulate(
    truth_model: TruthModel,
    maneuver: Maneuver,
    steering_ratio: float,
    settings: SimulationSettings = SimulationSettings(),
) -> pd.DataFrame:
    """Run ``maneuver`` on ``truth_model``; return the ground truth sampled at ``sample_rate``.

    Besides the truth model's truth columns, the frame holds the commanded steering-wheel angle
    and road-wheel angle (what a steering-angle sensor would read, without the process
    noise) and the target speed. ``steer_angle [rad]`` is the angle the truth model actually saw.
    """
    step = 1.0 / settings.sample_rate
    n_samples = int(round(maneuver.duration * settings.sample_rate)) + 1
    time = np.arange(n_samples) * step
    rng = np.random.default_rng(settings.seed)
    steer_noise = rng.normal(0.0, settings.steer_noise_std, n_samples)

    maneuver.reset()
    state = truth_model.initial_state(maneuver.initial_speed)
    states = np.empty((n_samples, state.size))
    steering_wheel = np.empty(n_samples)
    target_speed = np.empty(n_samples)
    for k in range(n_samples):
        t = time[k]
        target_speed[k] = maneuver.target_speed(t)
        steering_wheel[k] = maneuver.steering_wheel_angle(truth_model.pose(t, state))
        control = ControlInput(
            steer_angle=steering_wheel[k] / steering_ratio + steer_noise[k],
            target_speed=target_speed[k],
        )
        state = truth_model.start_interval(state, control)
        states[k] = state
        if k < n_samples - 1:
            state = _advance(truth_model, t, state, control, step)

    command = steering_wheel / steering_ratio
    truth = truth_model.truth(time, states, command + steer_noise, target_speed)
    if tuple(truth.columns) != truth_model.signals.columns:
        raise SimulationError(
            f"truth model {truth_model.name!r}: its truth frame has the columns "
            f"{list(truth.columns)}, but the model declares {list(truth_model.signals.columns)} "
            "(TruthModel.signals)"
        )
    truth[STEERING_WHEEL_ANGLE] = steering_wheel
    truth[STEER_ANGLE_COMMAND] = command
    truth[TARGET_SPEED] = target_speed
    return truth


def _advance(
    truth_model: TruthModel, time: float, state: np.ndarray, control: ControlInput, step: float
) -> np.ndarray:
    if truth_model.discrete:
        new_state = truth_model.advance(state, control, step)
    else:
        solver = truth_model.solver
        try:
            solution = solve_ivp(
                truth_model.derivatives,
                (time, time + step),
                state,
                method=solver.method,
                rtol=solver.rtol,
                atol=solver.atol,
                max_step=solver.max_step,
                args=(control,),
            )
        except (ValueError, ArithmeticError, np.linalg.LinAlgError) as exc:
            # e.g. an implicit method's LU factorisation of a NaN Jacobian
            raise SimulationError(
                f"{truth_model.name}: solve_ivp ({solver.method}) raised between "
                f"t = {time:.3f} s and {time + step:.3f} s: {exc}"
            ) from exc
        if not solution.success:
            raise SimulationError(
                f"{truth_model.name}: solve_ivp ({solver.method}) failed between "
                f"t = {time:.3f} s and {time + step:.3f} s: {solution.message}"
            )
        new_state = solution.y[:, -1]
    if not np.all(np.isfinite(new_state)):
        raise SimulationError(
            f"{truth_model.name}: the state became non-finite after t = {time:.3f} s "
            f"(steer {control.steer_angle:.4f} rad, target speed {control.target_speed:.2f} m/s)"
        )
    return new_state
