"""The truth-model interface: what the simulation loop drives and what the runner, the metrics
and the figures may ask a truth model (docs/models/truth-models.md).

A truth model is a continuous-time ODE ``dx/dt = f(t, x, control)`` that the loop in
:mod:`truthsim.pipeline.simulate` integrates with scipy's adaptive solvers over each sample interval
(one solver object per run, re-targeted at each sample, :mod:`truthsim.pipeline.held_control`),
holding the control constant (zero-order hold), or — for the discrete reference truth — a map
``x_{k+1} = F(x_k, control_k)``. After the run, the model turns the sampled states into the
ground-truth DataFrame. Its column names are shared: the observers' state names (``"sideslip
[rad]"`` …, :mod:`observers.logs.tables`) so metrics match estimate to truth by name, the pose and
input
columns below (every truth frame has them), and the model's own further columns, which it declares
in :attr:`TruthModel.signals`.

Truth models are registered through the entry-point group ``truthsim.truth_models``
(:mod:`truthsim.models.registry`), the built-ins as well as third-party ones.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, ClassVar

import numpy as np
import pandas as pd

from maneuvers.base import VehiclePose
from observers.model import SingleTrackParameters
from truthsim.core import signal_names
from truthsim.core.checks import positive
from truthsim.errors import ConfigError

if TYPE_CHECKING:
    from truthsim.vehicle import VehicleParameters
    from tyres.base import TyreModel

#: earth-frame position and heading columns every truth model writes (for drivers and plots)
POSITION_X = "position_x [m]"
POSITION_Y = "position_y [m]"
YAW_ANGLE = "yaw_angle [rad]"
#: input columns the simulation loop adds to every truth frame (after the model's columns)
STEERING_WHEEL_ANGLE = "steering_wheel_angle [rad]"
STEER_ANGLE_COMMAND = "steer_angle_command [rad]"
TARGET_SPEED = "target_speed [m/s]"
#: body roll relative to the road [rad], ISO 8855 (positive: right side down), written by a
#: truth model with body roll (the 7-DOF truth with a roll gradient)
ROLL_ANGLE = "roll_angle [rad]"
#: the road's bank (cross slope) under the car [rad], ISO 8855 roll sense (positive: the
#: road's right side lower), written by a truth model driven on a banked road
ROAD_BANK_ANGLE = "road_bank_angle [rad]"
#: the columns of every truth frame: the core truth, the pose, then the loop's inputs
COMMON_TRUTH_COLUMNS = signal_names.CORE_TRUTH_COLUMNS + (POSITION_X, POSITION_Y, YAW_ANGLE)


def checked_road_friction(value: object, where: str = "road_friction") -> float:
    """``value`` as a float, the road's grip relative to the tyre data (1 = as measured): the
    one check of a road friction wherever one comes in (the CLI, a suite file, the API, a
    truth model's constructor). ConfigError naming ``where`` and the value unless it is a
    finite number > 0."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(
            f"{where} = {value!r}: expected a number > 0 (the road's grip relative to the "
            "tyre data, 1 = as measured)"
        )
    if not (math.isfinite(value) and value > 0.0):
        raise ConfigError(
            f"{where} = {value!r}: expected a finite number > 0 (the road's grip relative to "
            "the tyre data, 1 = as measured)"
        )
    return float(value)


@dataclass(frozen=True)
class AxleSignals:
    """Column names of one axle's tyre-level truth (a model with tyres declares them).

    slip_angle: mean slip angle of the axle's wheels [rad]; secant_stiffness:
    −ΣF_y / α of the axle [N/rad]; tangent_stiffness: −∂ΣF_y/∂α [N/rad];
    wheel_slip_angles, wheel_lateral_forces: per wheel of the axle [rad], [N];
    reference_stiffness: the observer-state column it is the instantaneous value of
    (``cornering_stiffness_front [N/rad]`` or ``…_rear``).
    """

    reference_stiffness: str
    slip_angle: str
    secant_stiffness: str
    tangent_stiffness: str
    wheel_slip_angles: tuple[str, ...]
    wheel_lateral_forces: tuple[str, ...]


@dataclass(frozen=True)
class TruthSignals:
    """The columns of a truth model's truth frame, declared by the model.

    columns: every column :meth:`TruthModel.truth` returns, in order; it must hold the
    :data:`COMMON_TRUTH_COLUMNS`. axles: ``"front"`` and ``"rear"`` -> :class:`AxleSignals`
    for a model with tyre-level truth, empty otherwise; every column an axle names must be
    among ``columns``. friction_utilisation: the per-wheel friction-utilisation columns
    (force over the road's peak friction force, [-]) of a model with friction-limited tyres,
    empty otherwise; the runner's ``peak_friction_utilisation`` is their largest value.
    """

    columns: tuple[str, ...] = COMMON_TRUTH_COLUMNS
    axles: Mapping[str, AxleSignals] = field(default_factory=dict)
    friction_utilisation: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        missing = [c for c in COMMON_TRUTH_COLUMNS if c not in self.columns]
        if missing:
            raise ConfigError(f"TruthSignals.columns lacks the common column(s) {missing}")
        missing = [c for c in self.friction_utilisation if c not in self.columns]
        if missing:
            raise ConfigError(
                f"TruthSignals.friction_utilisation names column(s) {missing} that are not in "
                "its columns"
            )
        for axle, signals in self.axles.items():
            named = (
                signals.reference_stiffness,
                signals.slip_angle,
                signals.secant_stiffness,
                signals.tangent_stiffness,
                *signals.wheel_slip_angles,
                *signals.wheel_lateral_forces,
            )
            missing = [c for c in named if c not in self.columns]
            if missing:
                raise ConfigError(
                    f"TruthSignals.axles[{axle!r}] names column(s) {missing} that are not in "
                    "its columns"
                )

    def secant_stiffness(self, state_name: str) -> str | None:
        """The instantaneous secant-stiffness column of the axle whose reference stiffness is
        ``state_name``; None when the model has no tyre-level truth."""
        for signals in self.axles.values():
            if signals.reference_stiffness == state_name:
                return signals.secant_stiffness
        return None


@dataclass(frozen=True)
class ControlInput:
    """What the truth model receives during one control interval.

    steer_angle: road-wheel angle actually applied [rad] (command plus process noise);
    target_speed: set point of the speed-hold controller [m/s]; steer_angle_difference:
    δ_FL − δ_FR [rad], a measured difference of the front wheels' angles that a truth model
    with two front wheels adds to its steer geometry (half to each wheel; 0 by default, only
    :mod:`truthsim.twin.replay` sets it); lateral_force_disturbance F_d [N] at the CG and
    yaw_moment_disturbance M_d [N m]: an external body disturbance the 7-DOF truth adds to
    its body equations (:func:`truthsim.models.two_track_equations.body_rates`; 0 by
    default, only a calibrated twin's replay sets them).
    """

    steer_angle: float
    target_speed: float
    steer_angle_difference: float = 0.0
    lateral_force_disturbance: float = 0.0
    yaw_moment_disturbance: float = 0.0


#: the columns of a road-bank trace file (:meth:`RoadBank.from_csv`)
BANK_TRACE_TIME = "t [s]"
BANK_TRACE_ANGLE = "road_bank_angle [deg]"


@dataclass(frozen=True)
class RoadBank:
    """The road's bank (cross slope) under the car over time, ISO 8855 roll sense (positive:
    the road's right side lower, so gravity pulls the car to the right).

    time [s], angle [rad]: the trace's points, times strictly increasing; the bank is linear
    between them and held before the first and after the last (one point: a constant bank).
    """

    time: tuple[float, ...]
    angle: tuple[float, ...]

    def __post_init__(self) -> None:
        if len(self.time) != len(self.angle) or not self.time:
            raise ConfigError(
                f"RoadBank: expected as many times as angles, at least one, got "
                f"{len(self.time)} and {len(self.angle)}"
            )
        for name, values in (("time", self.time), ("angle", self.angle)):
            if not all(
                isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
                for v in values
            ):
                raise ConfigError(f"RoadBank.{name} = {values!r}: expected finite numbers")
            object.__setattr__(self, name, tuple(float(v) for v in values))
        if any(b <= a for a, b in zip(self.time, self.time[1:], strict=False)):
            raise ConfigError("RoadBank.time: expected strictly increasing times")
        if any(abs(a) >= 0.5 * math.pi for a in self.angle):
            raise ConfigError("RoadBank.angle: expected angles within ±90 deg")

    @classmethod
    def constant(cls, angle: float, where: str = "road bank angle") -> RoadBank:
        """A constant bank of ``angle`` [rad] (|angle| < 45 deg: no road is steeper)."""
        if isinstance(angle, bool) or not isinstance(angle, (int, float)):
            raise ConfigError(f"{where} = {angle!r}: expected a number")
        if not (math.isfinite(angle) and abs(angle) < math.radians(45.0)):
            raise ConfigError(
                f"{where} = {math.degrees(angle):g} deg: expected a finite bank within ±45 deg"
            )
        return cls((0.0,), (float(angle),))

    @classmethod
    def from_csv(cls, path: str | Path, where: str = "road bank trace") -> RoadBank:
        """A bank trace from a CSV file with the columns ``t [s]`` and
        ``road_bank_angle [deg]`` (times strictly increasing, banks within ±45 deg)."""
        path = Path(path)
        if not path.is_file():
            raise ConfigError(f"{where} = {str(path)!r}: no such file")
        try:
            frame = pd.read_csv(path)
        except (ValueError, OSError) as exc:
            raise ConfigError(f"{where} = {str(path)!r}: not a readable CSV file ({exc})") from None
        missing = [c for c in (BANK_TRACE_TIME, BANK_TRACE_ANGLE) if c not in frame.columns]
        if missing or frame.empty:
            raise ConfigError(
                f"{where} = {str(path)!r}: expected the columns {BANK_TRACE_TIME!r} and "
                f"{BANK_TRACE_ANGLE!r} and at least one row, got {list(frame.columns)}"
            )
        time = pd.to_numeric(frame[BANK_TRACE_TIME], errors="coerce").to_numpy(dtype=float)
        degrees = pd.to_numeric(frame[BANK_TRACE_ANGLE], errors="coerce").to_numpy(dtype=float)
        if not (np.all(np.isfinite(time)) and np.all(np.isfinite(degrees))):
            raise ConfigError(f"{where} = {str(path)!r}: every value must be a finite number")
        if np.any(np.diff(time) <= 0.0):
            row = int(np.flatnonzero(np.diff(time) <= 0.0)[0]) + 1
            raise ConfigError(
                f"{where} = {str(path)!r}: {BANK_TRACE_TIME!r} must increase strictly "
                f"(row {row}: {time[row]:g} after {time[row - 1]:g})"
            )
        if np.any(np.abs(degrees) >= 45.0):
            raise ConfigError(f"{where} = {str(path)!r}: expected banks within ±45 deg")
        return cls(tuple(float(t) for t in time), tuple(math.radians(d) for d in degrees))

    @property
    def is_constant(self) -> bool:
        """True for a single-point (constant) bank."""
        return len(self.angle) == 1

    def at(self, time: float | np.ndarray) -> float | np.ndarray:
        """The bank angle [rad] at ``time`` [s] (linear between points, the ends held)."""
        if self.is_constant:
            value = self.angle[0]
            return value if np.ndim(time) == 0 else np.full(np.shape(time), value)
        result = np.interp(time, self.time, self.angle)
        return float(result) if np.ndim(time) == 0 else result


SOLVE_IVP_METHODS = ("RK45", "RK23", "DOP853", "Radau", "BDF", "LSODA")


@dataclass(frozen=True)
class SolverSettings:
    """scipy method and tolerances (see benchmarks/ for how they were chosen); max_step [s];
    restart_each_sample (below)."""

    method: str = "RK45"
    rtol: float = 1e-6
    atol: float = 1e-9
    max_step: float = np.inf
    #: a new solver (``solve_ivp``) for every sample interval instead of one re-targeted
    #: solver per run (:mod:`truthsim.pipeline.held_control`)
    restart_each_sample: bool = False

    def __post_init__(self) -> None:
        if self.method not in SOLVE_IVP_METHODS:
            raise ConfigError(
                f"solver method = {self.method!r}: expected one of {', '.join(SOLVE_IVP_METHODS)}"
            )
        for name in ("rtol", "atol"):
            positive(f"solver {name}", getattr(self, name), error=ConfigError)
        if not (isinstance(self.max_step, (int, float)) and self.max_step > 0):
            raise ConfigError(
                f"solver max_step = {self.max_step!r}: expected a positive number [s] or inf"
            )


class TruthModel(ABC):
    """A truth model of the vehicle (module docstring).

    A subclass sets ``name``, ``description`` and ``signals``, builds itself from a vehicle in
    :meth:`from_vehicle`, says what the observers are told in :meth:`observer_parameters`,
    and supplies the dynamics: :meth:`initial_state`, :meth:`derivatives` (or, if
    ``discrete``, :meth:`advance`), :meth:`pose` and :meth:`truth`.
    """

    #: identifier used in suite files, e.g. ``"linear-single-track"`` (the entry-point name)
    name: ClassVar[str] = ""
    #: one-line description shown by ``truthsim truth-models``
    description: ClassVar[str] = ""
    #: True for a model stepped by :meth:`advance` (discrete map) instead of an ODE solver
    discrete: ClassVar[bool] = False
    #: the columns of the truth frame (see :class:`TruthSignals`)
    signals: ClassVar[TruthSignals] = TruthSignals()
    #: the largest |a_y| [m/s^2] the model stands for (a linear-tyre model: 1 g); a run
    #: beyond it is reported (:mod:`truthsim.pipeline.truth_checks`); None: no such limit
    max_lateral_acceleration: ClassVar[float | None] = None
    #: the lowest target speed [m/s] the model stands for (a model that drives at the target
    #: speed and divides by it: the single-track ones); below it the run stops with a clear
    #: error instead of grinding through a stiff ODE. None: any speed
    min_target_speed: ClassVar[float | None] = None
    #: True for a model whose tyres have a friction limit it can scale, so that its
    #: :meth:`from_vehicle` builds it on a road of any relative friction ``road_friction``
    #: > 0 (1 = the tyre data's grip). False (the default, and the linear single-track
    #: truths): :meth:`check_road_friction` refuses anything but 1
    has_road_friction: ClassVar[bool] = False
    #: True for a model that can drive on a banked road: its :meth:`from_vehicle` then takes
    #: a keyword ``road_bank`` (a :class:`RoadBank`), passed on by
    #: :func:`truthsim.models.registry.make_truth_model`, and its truth frame carries
    #: :data:`ROAD_BANK_ANGLE`. False (the default): the model refuses a bank
    has_road_bank: ClassVar[bool] = False
    #: True for a model whose body equations take the body disturbance, a lateral force
    #: F_d [N] and a yaw moment M_d [N m] held over each sample (:class:`ControlInput`;
    #: :mod:`truthsim.pipeline.body_disturbance`), and whose :meth:`truth` takes them as
    #: ``body_disturbance``. False (the default): :meth:`check_body_disturbance` refuses one
    has_body_disturbance: ClassVar[bool] = False
    solver: SolverSettings = SolverSettings()

    @classmethod
    def from_vehicle(cls, vehicle: VehicleParameters, road_friction: float = 1.0) -> TruthModel:
        """The model of ``vehicle`` with its default options (what a suite case gets) on a road
        of relative friction ``road_friction`` (1: the tyre data's grip; the caller has
        checked the number, :func:`checked_road_friction`).

        The default: :meth:`check_road_friction` (anything but 1 refused unless the class
        declares :attr:`has_road_friction`), then ``cls(vehicle)``. A model built otherwise
        overrides it, with this signature, and calls :meth:`check_road_friction` first."""
        cls.check_road_friction(road_friction)
        return cls(vehicle)  # type: ignore[call-arg]

    @classmethod
    def check_road_friction(cls, road_friction: float) -> None:
        """ConfigError naming the model unless it can drive on a road of relative friction
        ``road_friction``: every model on 1, a model that declares :attr:`has_road_friction`
        on any. The one place the question "can this truth scale friction" is answered."""
        if road_friction != 1.0 and not cls.has_road_friction:
            raise ConfigError(
                f"road_friction = {road_friction:g}: truth model {cls.name!r} has no tyre "
                "friction limit to scale; use a truth with friction-limited tyres "
                "(two-track-7dof) or road_friction 1"
            )

    @classmethod
    def check_body_disturbance(cls) -> None:
        """ConfigError naming the model unless it declares :attr:`has_body_disturbance`."""
        if not cls.has_body_disturbance:
            raise ConfigError(
                f"body_disturbance: truth model {cls.name!r} has no body equations to take a "
                "lateral force and yaw moment; use two-track-7dof or leave body_disturbance out"
            )

    @abstractmethod
    def observer_parameters(self) -> SingleTrackParameters:
        """The vehicle as the observers are told it: its single-track parameters, with the
        nominal axle cornering stiffness set to this model's reference stiffness — the value
        its truth columns ``cornering_stiffness_front/rear [N/rad]`` carry and stiffness
        estimates are scored against (docs/models/truth-models.md)."""

    @abstractmethod
    def initial_state(self, speed: float) -> np.ndarray:
        """State at t = 0 driving straight at ``speed`` [m/s]."""

    def start_interval(self, state: np.ndarray, control: ControlInput) -> np.ndarray:
        """State to integrate from when ``control`` starts; models whose speed is an input
        (the linear truths) set it here. The default changes nothing."""
        return state

    def derivatives(self, time: float, state: np.ndarray, control: ControlInput) -> np.ndarray:
        """Time derivative of the state (continuous models)."""
        raise NotImplementedError(f"truth model {self.name!r} is discrete: use advance()")

    def advance(self, state: np.ndarray, control: ControlInput, step: float) -> np.ndarray:
        """State one control interval later (discrete models)."""
        raise NotImplementedError(f"truth model {self.name!r} is continuous: use derivatives()")

    def axle_tyres(self) -> tuple[TyreModel, TyreModel] | None:
        """The tyre models of one front and one rear wheel, for what reads the tyres' own
        curves (a study's steering amplitude and regime bands, :mod:`truthsim.study`), or None
        for a model without tyre models (the default: the linear truths)."""
        return None

    def loss_of_control(self, time: float, state: np.ndarray, control: ControlInput) -> str | None:
        """Why the vehicle at ``state`` (time [s], the control held from it) has lost control
        or left the model's range, in a few words, or None while it is in control. The
        simulation loop asks at every sample and ends the run at the first answer
        (:mod:`truthsim.pipeline.simulate`). The default: never (linear models have no limit)."""
        return None

    @abstractmethod
    def pose(self, time: float, state: np.ndarray) -> VehiclePose:
        """Position, heading and speed a driver model sees."""

    @abstractmethod
    def truth(
        self,
        time: np.ndarray,
        states: np.ndarray,
        steer_angle: np.ndarray,
        target_speed: np.ndarray,
    ) -> pd.DataFrame:
        """Ground-truth columns at the sample times: exactly ``signals.columns``, in order.

        ``states`` is (n, n_states), the state at each sample; ``steer_angle`` and
        ``target_speed`` are the controls held from each sample to the next.
        """
