"""Many runs of one truth model integrated together: :func:`simulate_many` (issue #6).

A parameter or regime study runs the same 7-DOF vehicle through many (manoeuvre, seed)
cases. Run one at a time, each run pays scipy's per-step Python work for its 13 states;
here the runs' states are stacked into one vector and integrated by one scipy solver, so
that work is shared and the right-hand side of all runs is one compiled call
(:meth:`truthsim.models.two_track_kernel.TwoTrackKernel.rates_many`).

What is the same as a single run, and what is not:

* the sample grid, the seeded steer-noise draws and, for open-loop manoeuvres, the
  controls (steering-wheel angle, road-wheel angle, target speed) are computed by the same
  functions as :func:`truthsim.pipeline.simulate.simulate` and are bitwise equal to the
  single run's;
* a batch of one run gives bitwise the numbers of :func:`~truthsim.pipeline.simulate.simulate`;
* in a batch of several runs the states differ from the single runs' at the level of the
  integration error, not more. One solver has one step size: every run in the batch is
  stepped with the steps that the most demanding run needs, so its step sequence, and
  with it its integration error, depends on the other members of the batch. The error
  control stays per run: a step is accepted only when each run's own error estimate
  (scipy's, with the method's tolerances, over that run's states) is within tolerance
  (:class:`PerRunDOP853` and the RK23 / RK45 counterparts), so no run is integrated less
  accurately than it would be alone. Identical numbers for several runs would need a step
  sequence per run, i.e. a solver object per run — which keeps exactly the per-step Python
  work that batching removes: the runs one after the other are that design
  (``benchmarks/truth_speed.py`` times both).

Loss of control: as in :func:`~truthsim.pipeline.simulate.simulate`, each run is asked at every
sample (:meth:`~truthsim.models.base.TruthModel.loss_of_control`); a run that lost control ends
at that sample, with its outcome (:func:`simulate_many_with_outcome`), and the others go on
with a new solver, as when a shorter run ends: their numbers stay within the integration
tolerance of their single runs.

Closed-loop manoeuvres (lane changes) work too, with the driver asked run by run at each
sample; their controls then follow the batch's states and differ from the single run's as
the states do.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy.integrate import DOP853, RK23, RK45, OdeSolver

from maneuvers.base import Maneuver, VehiclePose
from maneuvers.open_loop import RampSteer, SinePassing, SteeringTrace, StepSteer
from truthsim.errors import ConfigError, SimulationError
from truthsim.models.base import ControlInput, SolverSettings, TruthModel
from truthsim.pipeline.held_control import RETARGETED_METHODS, HeldControlIntegrator
from truthsim.pipeline.simulate import (
    COMPLETED,
    SimulationOutcome,
    SimulationResult,
    SimulationSettings,
    body_disturbance_samples,
    held_input,
    sample_grid,
    truth_frame,
)

#: manoeuvres whose steering and target speed depend on time only (maneuvers.open_loop)
OPEN_LOOP_MANEUVERS = (SinePassing, StepSteer, RampSteer, SteeringTrace)


@dataclass(frozen=True)
class Run:
    """One member of a batch: a manoeuvre and the settings (sample rate, noise, seed)."""

    maneuver: Maneuver
    settings: SimulationSettings = SimulationSettings()

    def __post_init__(self) -> None:
        if not isinstance(self.maneuver, Maneuver):
            raise ConfigError(f"Run.maneuver = {self.maneuver!r}: expected a Maneuver")
        if not isinstance(self.settings, SimulationSettings):
            raise ConfigError(f"Run.settings = {self.settings!r}: expected SimulationSettings")


@dataclass(frozen=True)
class StackedControl:
    """The controls held over one interval by the runs of a batch: steer_angle [rad],
    target_speed [m/s] and the body disturbance's lateral_force_disturbance F_d [N] and
    yaw_moment_disturbance M_d [N m] (:class:`~truthsim.models.base.ControlInput`), one
    entry per run."""

    steer_angle: np.ndarray
    target_speed: np.ndarray
    lateral_force_disturbance: np.ndarray
    yaw_moment_disturbance: np.ndarray


class _PerRunRMSNorm:
    """Error norm of a stacked state for RK23 / RK45: the largest of the runs' own RMS norms
    of scipy's error estimate (scipy's own norm when there is one run).

    ``runs`` runs of equal size are stacked in the state vector.
    """

    runs: int = 1

    def _estimate_error_norm(self, K, h, scale):
        if self.runs == 1:
            return super()._estimate_error_norm(K, h, scale)
        scaled = (self._estimate_error(K, h) / scale).reshape(self.runs, -1)
        return float(np.sqrt(np.max(np.mean(scaled * scaled, axis=1))))


class PerRunRK23(_PerRunRMSNorm, RK23):
    """scipy's RK23 with the error norm taken per run."""


class PerRunRK45(_PerRunRMSNorm, RK45):
    """scipy's RK45 with the error norm taken per run."""


class PerRunDOP853(DOP853):
    """scipy's DOP853 with its error norm taken per run.

    DOP853's norm combines the 5th- and 3rd-order error estimates e5, e3 (scaled by
    atol + rtol |y|) over the n states (Hairer, Nørsett & Wanner, *Solving Ordinary
    Differential Equations I*, 2nd ed., §II.10)::

        err = |h| Σe5² / sqrt(n (Σe5² + 0.01 Σe3²))

    here with the sums over each run's states and n the states per run (scipy's own norm
    when there is one run).
    """

    runs: int = 1

    def _estimate_error_norm(self, K, h, scale):
        if self.runs == 1:
            return super()._estimate_error_norm(K, h, scale)
        fifth = (np.dot(K.T, self.E5) / scale).reshape(self.runs, -1)
        third = (np.dot(K.T, self.E3) / scale).reshape(self.runs, -1)
        fifth_squares = np.sum(fifth * fifth, axis=1)
        third_squares = np.sum(third * third, axis=1)
        denominator = fifth_squares + 0.01 * third_squares
        denominator = np.where(denominator > 0.0, denominator, 1.0)  # 0 error: norm 0
        norms = np.abs(h) * fifth_squares / np.sqrt(denominator * fifth.shape[1])
        return float(np.max(norms))


PER_RUN_METHODS: dict[str, type[OdeSolver]] = {
    "RK23": PerRunRK23,
    "RK45": PerRunRK45,
    "DOP853": PerRunDOP853,
}
for _method in RETARGETED_METHODS.values():  # the override must hit a method scipy has
    if not hasattr(_method, "_estimate_error_norm"):
        raise ImportError(f"scipy's {_method.__name__} has no _estimate_error_norm to override")


def _per_run_solver(runs: int) -> Callable[..., OdeSolver]:
    def make_solver(fun, time, state, end_time, settings: SolverSettings) -> OdeSolver:
        solver = PER_RUN_METHODS[settings.method](
            fun, time, state, end_time, rtol=settings.rtol, atol=settings.atol,
            max_step=settings.max_step,
        )  # fmt: skip
        solver.runs = runs
        return solver

    return make_solver


def _stacked_derivatives(truth_model: TruthModel, state_size: int):
    """dx/dt of stacked states (runs × state_size, flattened) with a StackedControl."""
    kernel = getattr(truth_model, "kernel", None)  # TwoTrackModel's compiled right-hand side
    if kernel is not None:

        def compiled(time: float, states: np.ndarray, control: StackedControl) -> np.ndarray:
            stacked = states.reshape(-1, state_size)
            gravity = truth_model.bank_lateral_gravity(time)  # the runs share one road
            return kernel.rates_many(
                stacked, control.steer_angle, control.target_speed, bank_lateral_gravity=gravity,
                lateral_force_disturbances=control.lateral_force_disturbance,
                yaw_moment_disturbances=control.yaw_moment_disturbance,
            ).ravel()  # fmt: skip

        return compiled

    def run_by_run(time: float, states: np.ndarray, control: StackedControl) -> np.ndarray:
        stacked = states.reshape(-1, state_size)
        rates = [
            truth_model.derivatives(
                time, state, ControlInput(float(steer), float(target),
                                          lateral_force_disturbance=float(force),
                                          yaw_moment_disturbance=float(moment)),
            )  # fmt: skip
            for state, steer, target, force, moment in zip(
                stacked, control.steer_angle, control.target_speed,
                control.lateral_force_disturbance, control.yaw_moment_disturbance, strict=True,
            )  # fmt: skip
        ]
        return np.concatenate(rates)

    return run_by_run


def can_batch(truth_model: TruthModel) -> bool:
    """Whether :func:`simulate_many` takes runs of ``truth_model``: continuous, one of
    :data:`PER_RUN_METHODS`, one solver per run (not restarted at each sample)."""
    solver = truth_model.solver
    return (
        not truth_model.discrete
        and solver.method in PER_RUN_METHODS
        and not solver.restart_each_sample
    )


def simulate_many(
    truth_model: TruthModel, runs: Sequence[Run], steering_ratio: float
) -> list[pd.DataFrame]:
    """Run every :class:`Run` on ``truth_model`` together; return their ground truths, in order,
    each the frame :func:`truthsim.pipeline.simulate.simulate` returns for it (up to the loss
    of control, for a run that lost it: :func:`simulate_many_with_outcome` tells which).

    All runs share the truth_model and the sample rate (their durations, manoeuvres, noise and
    seeds may differ); the truth_model must be continuous with an explicit Runge-Kutta method
    (RK23, RK45, DOP853). See the module docstring for how the numbers compare with
    single runs.
    """
    return [
        result.truth for result in simulate_many_with_outcome(truth_model, runs, steering_ratio)
    ]


def simulate_many_with_outcome(
    truth_model: TruthModel, runs: Sequence[Run], steering_ratio: float
) -> list[SimulationResult]:
    """As :func:`simulate_many`, each run's truth with its outcome
    (:class:`~truthsim.pipeline.simulate.SimulationResult`), in order."""
    runs = list(runs)
    if not runs:
        return []
    solver = truth_model.solver
    if not can_batch(truth_model):
        kind = "discrete" if truth_model.discrete else solver.method
        if solver.restart_each_sample:
            kind += ", restarted at each sample"
        raise ConfigError(
            f"simulate_many: truth model {truth_model.name!r} must be continuous and use one of "
            f"{', '.join(PER_RUN_METHODS)} with one solver per run (it is {kind}); run it "
            "with simulate()"
        )
    rates = {run.settings.sample_rate for run in runs}
    if len(rates) != 1:
        raise ConfigError(f"simulate_many: the runs must share one sample rate, got {rates}")
    grids = [sample_grid(run.maneuver, run.settings) for run in runs]
    lengths = np.array([time.size for time, _ in grids])
    time = max((grid[0] for grid in grids), key=len)  # every run's grid is its beginning
    count, longest = len(runs), int(lengths.max())

    for run in runs:
        run.maneuver.reset()
    state = np.stack([truth_model.initial_state(run.maneuver.initial_speed) for run in runs])
    state_size = state.shape[1]
    history = np.full((longest, count, state_size), np.nan)
    steering_wheel = np.full((longest, count), np.nan)
    target_speed = np.full((longest, count), np.nan)
    steer_angle = np.full((longest, count), np.nan)
    disturbances = [
        body_disturbance_samples(truth_model, grid_time, run.settings)
        for run, (grid_time, _) in zip(runs, grids, strict=True)
    ]
    lateral_force = np.zeros((longest, count))
    yaw_moment = np.zeros((longest, count))
    for i, disturbance in enumerate(disturbances):
        if disturbance is not None:
            lateral_force[: lengths[i], i], yaw_moment[: lengths[i], i] = disturbance
    open_loop = [isinstance(run.maneuver, OPEN_LOOP_MANEUVERS) for run in runs]
    for i, run in enumerate(runs):
        if open_loop[i]:  # time only: the controls of all samples up front
            _, noise = grids[i]
            for k in range(lengths[i]):
                _controls_at(
                    run.maneuver, k, time[k], None, i, noise, steering_ratio,
                    steering_wheel, target_speed, steer_angle, lateral_force, yaw_moment,
                )  # fmt: skip
    resets_state = type(truth_model).start_interval is not TruthModel.start_interval

    active = np.arange(count)
    outcomes = [COMPLETED] * count
    integrator = None
    for k in range(longest):
        t = time[k]
        for i in active:
            if not open_loop[i] or resets_state:
                control = _controls_at(
                    runs[i].maneuver, k, t, truth_model.pose(t, state[i]), i, grids[i][1],
                    steering_ratio, steering_wheel, target_speed, steer_angle, lateral_force,
                    yaw_moment,
                )  # fmt: skip
                state[i] = truth_model.start_interval(state[i], control)
        history[k, active] = state[active]
        if k > 0:  # as simulate: is each run still in control at this sample?
            for i in active:
                control = ControlInput(
                    float(steer_angle[k, i]), float(target_speed[k, i]),
                    lateral_force_disturbance=float(lateral_force[k, i]),
                    yaw_moment_disturbance=float(yaw_moment[k, i]),
                )  # fmt: skip
                reason = truth_model.loss_of_control(t, state[i], control)
                if reason is not None:  # the run ends at this sample
                    outcomes[i] = SimulationOutcome(True, float(t), reason)
                    lengths[i] = k + 1
        going_on = active[lengths[active] > k + 1]
        if going_on.size == 0:
            break
        if going_on.size != active.size:  # some runs ended: a new solver for the others
            integrator = None
            active = going_on
        if integrator is None:
            integrator = HeldControlIntegrator(
                _stacked_derivatives(truth_model, state_size), truth_model.solver, truth_model.name,
                make_solver=_per_run_solver(active.size),
            )  # fmt: skip
        control = StackedControl(
            steer_angle[k, active], target_speed[k, active], lateral_force[k, active],
            yaw_moment[k, active],
        )  # fmt: skip
        stacked = integrator.advance(t, state[active].ravel(), control, time[k + 1])
        state[active] = stacked.reshape(active.size, state_size)
        finite = np.all(np.isfinite(state[active]), axis=1)
        if not np.all(finite):
            bad = int(active[np.flatnonzero(~finite)[0]])
            raise SimulationError(
                f"{truth_model.name}: run {bad} of the batch became non-finite after t = {t:.3f} s "
                f"(steer {steer_angle[k, bad]:.4f} rad, target speed "
                f"{target_speed[k, bad]:.2f} m/s)"
            )

    results = []
    for i in range(count):
        samples = slice(0, lengths[i])
        truth = truth_frame(
            truth_model,
            grids[i][0][samples],
            np.ascontiguousarray(history[samples, i]),
            np.ascontiguousarray(steering_wheel[samples, i]),
            steering_ratio,
            grids[i][1][samples],
            np.ascontiguousarray(target_speed[samples, i]),
            None if disturbances[i] is None else (
                np.ascontiguousarray(lateral_force[samples, i]),
                np.ascontiguousarray(yaw_moment[samples, i]),
            ),
        )  # fmt: skip
        results.append(SimulationResult(truth, outcomes[i]))
    return results


def _controls_at(
    maneuver: Maneuver,
    k: int,
    time: float,
    pose: VehiclePose | None,
    run: int,
    noise: np.ndarray,
    steering_ratio: float,
    steering_wheel: np.ndarray,
    target_speed: np.ndarray,
    steer_angle: np.ndarray,
    lateral_force: np.ndarray,
    yaw_moment: np.ndarray,
):
    """Ask run ``run``'s manoeuvre for sample ``k`` (as simulate does) and store the
    steering-wheel angle, target speed and held road-wheel angle; return the control (with
    the run's body disturbance at ``k`` from ``lateral_force``, ``yaw_moment``).
    ``pose`` None: an open-loop manoeuvre, which reads only the time."""
    if pose is None:
        pose = VehiclePose(time=time, x=0.0, y=0.0, yaw=0.0, speed=0.0)
    target_speed[k, run] = maneuver.target_speed(time)
    steering_wheel[k, run] = maneuver.steering_wheel_angle(pose)
    control = held_input(
        steering_wheel[k, run], steering_ratio, noise[k], target_speed[k, run],
        lateral_force[k, run], yaw_moment[k, run],
    )  # fmt: skip
    steer_angle[k, run] = control.steer_angle
    return control
