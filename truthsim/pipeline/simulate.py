"""The simulation loop: manoeuvre -> truth model, sampled at a fixed rate
(docs/models/truth-models.md).

At every sample k (100 Hz by default) the loop asks the manoeuvre for the steering-wheel angle
given the vehicle's pose, adds the seeded process noise to the road-wheel angle
(docs/models/truth-models.md),
and integrates the truth model over one sample interval with that input held (zero-order
hold), with scipy's solvers (continuous models: one solver object for the run, re-targeted at
each sample, :mod:`truthsim.pipeline.held_control`) or the model's own map (discrete reference
truth). Solver failure raises :class:`~truthsim.errors.SimulationError` with the solver's
message and the time.

Loss of control: at every sample the loop asks the truth model whether the vehicle is
still in control (:meth:`~truthsim.models.base.TruthModel.loss_of_control`; the 7-DOF truth:
|β| > 15 deg, |r| > 2.5 rad/s, an axle sliding at more than twice its tyres' peak-force slip
angle, a wheel locking or spinning up). At the first sample
where it is not, the run ends there: the truth holds the samples up to and including that
one, all finite, and the :class:`SimulationOutcome` says when and why.
:func:`simulate_with_outcome` returns both (:class:`SimulationResult`); :func:`simulate`
returns the truth frame alone, as it always did.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pandas as pd

from maneuvers.base import Maneuver
from truthsim.core.checks import non_negative, positive
from truthsim.errors import ConfigError, SimulationError
from truthsim.models.base import (
    STEER_ANGLE_COMMAND,
    STEERING_WHEEL_ANGLE,
    TARGET_SPEED,
    ControlInput,
    TruthModel,
)
from truthsim.pipeline.body_disturbance import BodyDisturbance
from truthsim.pipeline.held_control import HeldControlIntegrator

#: how often [samples] simulate() reports its progress
PROGRESS_SAMPLES = 500


@dataclass(frozen=True)
class SimulationSettings:
    """How the truth is run.

    sample_rate [Hz] of the control and output grid; steer_noise_std [rad]: standard deviation
    of the process noise added to the road-wheel angle, drawn once per sample and held over
    it (docs/models/truth-models.md); seed of the numpy Generator (an int or a tuple of ints);
    body_disturbance: the lateral force and yaw moment of the body disturbance
    (:mod:`truthsim.pipeline.body_disturbance`, drawn from ``seed`` extended by its own
    stream and held over each sample), None (the default) for none.

    Default noise: the observers' Qd = Δt Bx Q Bxᵀ with σ_δ = 0.3 deg (docs/models/observers.md)
    describes a
    per-step steer disturbance of variance Δt σ_δ², i.e. a standard deviation of
    σ_δ √Δt = 0.03 deg at 100 Hz. The default truth draws exactly that, so on the discrete
    reference truth the paper's filter is the exact model, noise statistics included.
    """

    sample_rate: float = 100.0
    steer_noise_std: float = math.radians(0.3) * math.sqrt(0.01)
    seed: int | tuple[int, ...] = 0
    body_disturbance: BodyDisturbance | None = None

    def __post_init__(self) -> None:
        positive("sample_rate", self.sample_rate, "Hz", error=ConfigError)
        non_negative("steer_noise_std", self.steer_noise_std, "rad", error=ConfigError)
        if self.body_disturbance is not None and not isinstance(
            self.body_disturbance, BodyDisturbance
        ):
            raise ConfigError(
                f"body_disturbance = {self.body_disturbance!r}: expected a BodyDisturbance or None"
            )


@dataclass(frozen=True)
class SimulationOutcome:
    """How a run ended: completed (the whole manoeuvre), or lost control at ``time`` [s]
    for ``reason`` (the truth model's words, e.g. ``|sideslip| > 15 deg (15.3 deg)``).
    ``str()`` gives ``completed`` or ``lost control at t = 4.21 s: <reason>`` (the
    ``outcome`` column of results.csv)."""

    lost_control: bool = False
    time: float = math.nan
    reason: str = ""

    def __post_init__(self) -> None:
        if self.lost_control and not (math.isfinite(self.time) and self.reason):
            raise ConfigError(
                f"SimulationOutcome: lost control needs a finite time and a reason, got "
                f"time = {self.time!r}, reason = {self.reason!r}"
            )

    @property
    def completed(self) -> bool:
        """True when the run drove the whole manoeuvre."""
        return not self.lost_control

    def __str__(self) -> str:
        if self.completed:
            return "completed"
        return f"lost control at t = {self.time:.2f} s: {self.reason}"


#: the outcome of a run that drove the whole manoeuvre
COMPLETED = SimulationOutcome()


@dataclass(frozen=True)
class SimulationResult:
    """A run's ground truth (the frame :func:`simulate` returns; up to the loss of control
    when the run lost it) and its :class:`SimulationOutcome`."""

    truth: pd.DataFrame
    outcome: SimulationOutcome = COMPLETED


def simulate(
    truth_model: TruthModel,
    maneuver: Maneuver,
    steering_ratio: float,
    settings: SimulationSettings = SimulationSettings(),
    progress: Callable[[int, int], None] | None = None,
) -> pd.DataFrame:
    """Run ``maneuver`` on ``truth_model``; return the ground truth sampled at ``sample_rate``
    (up to the sample where the vehicle lost control, if it did: :func:`simulate_with_outcome`
    also tells the outcome).

    progress(done, total) is called every :data:`PROGRESS_SAMPLES` samples and at the end.

    Besides the truth model's truth columns, the frame holds the commanded steering-wheel angle
    and road-wheel angle (what a steering-angle sensor would read, without the process
    noise) and the target speed. ``steer_angle [rad]`` is the angle the truth model actually saw.
    """
    return simulate_with_outcome(truth_model, maneuver, steering_ratio, settings, progress).truth


def simulate_with_outcome(
    truth_model: TruthModel,
    maneuver: Maneuver,
    steering_ratio: float,
    settings: SimulationSettings = SimulationSettings(),
    progress: Callable[[int, int], None] | None = None,
) -> SimulationResult:
    """As :func:`simulate`, with the run's :class:`SimulationOutcome`: the truth up to and
    including the first sample at which the truth model reports a loss of control
    (module docstring), or of the whole manoeuvre."""
    step = 1.0 / settings.sample_rate
    time, steer_noise = sample_grid(maneuver, settings)
    n_samples = time.size
    disturbance = body_disturbance_samples(truth_model, time, settings)
    force, moment = disturbance if disturbance is not None else (np.zeros(n_samples),) * 2

    maneuver.reset()
    state = truth_model.initial_state(maneuver.initial_speed)
    integrator = None if truth_model.discrete else model_integrator(truth_model)
    states = np.empty((n_samples, state.size))
    steering_wheel = np.empty(n_samples)
    target_speed = np.empty(n_samples)
    outcome = COMPLETED
    for k in range(n_samples):
        t = time[k]
        target_speed[k] = maneuver.target_speed(t)
        _check_target_speed(truth_model, t, target_speed[k])
        steering_wheel[k] = maneuver.steering_wheel_angle(truth_model.pose(t, state))
        control = held_input(
            steering_wheel[k], steering_ratio, steer_noise[k], target_speed[k], force[k], moment[k]
        )
        state = truth_model.start_interval(state, control)
        states[k] = state
        reason = truth_model.loss_of_control(t, state, control) if k > 0 else None
        if reason is not None:
            outcome = SimulationOutcome(lost_control=True, time=float(t), reason=reason)
            break
        if k < n_samples - 1:
            state = _advance(truth_model, integrator, t, time[k + 1], state, control, step)
        if progress and (k % PROGRESS_SAMPLES == 0 or k == n_samples - 1):
            progress(k + 1, n_samples)

    kept = slice(0, k + 1)
    truth = truth_frame(
        truth_model, time[kept], states[kept], steering_wheel[kept], steering_ratio,
        steer_noise[kept], target_speed[kept],
        None if disturbance is None else (force[kept], moment[kept]),
    )  # fmt: skip
    return SimulationResult(truth, outcome)


def sample_grid(maneuver: Maneuver, settings: SimulationSettings) -> tuple[np.ndarray, np.ndarray]:
    """The sample times [s] of a run and its seeded steer noise [rad], one draw per sample."""
    n_samples = int(round(maneuver.duration * settings.sample_rate)) + 1
    time = np.arange(n_samples) * (1.0 / settings.sample_rate)
    rng = np.random.default_rng(settings.seed)
    return time, rng.normal(0.0, settings.steer_noise_std, n_samples)


def body_disturbance_samples(
    truth_model: TruthModel, time: np.ndarray, settings: SimulationSettings
) -> tuple[np.ndarray, np.ndarray] | None:
    """The body disturbance of one run, (F_d [N], M_d [N m]) at the samples ``time`` [s]
    (:meth:`~truthsim.pipeline.body_disturbance.BodyDisturbance.draw` from the run's seed),
    or None when ``settings`` has none; ConfigError when ``truth_model`` cannot take one."""
    if settings.body_disturbance is None:
        return None
    truth_model.check_body_disturbance()
    return settings.body_disturbance.draw(time, settings.seed)


def held_input(
    steering_wheel_angle: float,
    steering_ratio: float,
    steer_noise: float,
    target_speed: float,
    lateral_force_disturbance: float = 0.0,
    yaw_moment_disturbance: float = 0.0,
) -> ControlInput:
    """The control held over one interval: road-wheel angle = steering-wheel angle / ratio
    plus the process noise [rad]; target speed [m/s]; the body disturbance's lateral force
    F_d [N] and yaw moment M_d [N m] (0: none)."""
    return ControlInput(
        steer_angle=steering_wheel_angle / steering_ratio + steer_noise,
        target_speed=target_speed,
        lateral_force_disturbance=float(lateral_force_disturbance),
        yaw_moment_disturbance=float(yaw_moment_disturbance),
    )


def truth_frame(
    truth_model: TruthModel,
    time: np.ndarray,
    states: np.ndarray,
    steering_wheel: np.ndarray,
    steering_ratio: float,
    steer_noise: np.ndarray,
    target_speed: np.ndarray,
    body_disturbance: tuple[np.ndarray, np.ndarray] | None = None,
) -> pd.DataFrame:
    """The model's truth at the samples (checked against its declared columns) plus the
    command and target-speed columns; ``body_disturbance`` (F_d [N], M_d [N m]) per sample
    when the run had one (its a_y and ṙ include them)."""
    command = steering_wheel / steering_ratio
    if body_disturbance is None:
        truth = truth_model.truth(time, states, command + steer_noise, target_speed)
    else:
        truth = truth_model.truth(
            time, states, command + steer_noise, target_speed, body_disturbance=body_disturbance
        )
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


def model_integrator(truth_model: TruthModel) -> HeldControlIntegrator:
    """The integrator of one run of a continuous truth model, with the model's solver settings."""
    return HeldControlIntegrator(truth_model.derivatives, truth_model.solver, truth_model.name)


def _check_target_speed(truth_model: TruthModel, time: float, target_speed: float) -> None:
    """SimulationError when the target speed falls below the model's minimum
    (:attr:`~truthsim.models.base.TruthModel.min_target_speed`)."""
    limit = truth_model.min_target_speed
    if limit is not None and not target_speed >= limit:
        raise SimulationError(
            f"{truth_model.name}: the target speed is {target_speed:.2f} m/s at t = {time:.2f} s, "
            f"below the {limit:g} m/s this model stands for (its equations divide by the "
            "speed): end the manoeuvre before the car stops, or use two-track-7dof"
        )


def _advance(
    truth_model: TruthModel,
    integrator: HeldControlIntegrator | None,
    time: float,
    end_time: float,
    state: np.ndarray,
    control: ControlInput,
    step: float,
) -> np.ndarray:
    if integrator is None:
        new_state = truth_model.advance(state, control, step)
    elif truth_model.solver.restart_each_sample:
        # a new solver per interval integrates t_k -> t_k + Δt, as the loop always did; a
        # re-targeted one must end exactly where the next interval starts, t_{k+1}
        new_state = integrator.advance(time, state, control, time + step)
    else:
        new_state = integrator.advance(time, state, control, end_time)
    if not np.all(np.isfinite(new_state)):
        raise SimulationError(
            f"{truth_model.name}: the state became non-finite after t = {time:.3f} s "
            f"(steer {control.steer_angle:.4f} rad, target speed {control.target_speed:.2f} m/s)"
        )
    return new_state
