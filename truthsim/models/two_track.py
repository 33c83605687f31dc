"""The 7-DOF two-track truth model with Magic Formula tyres (docs/models/truth-models.md).

Degrees of freedom: longitudinal, lateral and yaw motion of the body, and the spin of each of
the four wheels. The earth-frame position and heading are integrated alongside for path
following and plots. Roll and pitch are not degrees of freedom; the wheel loads follow the
accelerations by quasi-static load transfer. Axes and signs: ISO 8855 (x forward, y left,
z up, yaw rate positive turning left, steer positive left); tyre slips and forces: ISO /
TYDEX-W as in :mod:`tyres.base`.

State vector (index: meaning [unit])::

    0  longitudinal_velocity  v_x, body axes, at the CG            [m/s]
    1  lateral_velocity       v_y, body axes, at the CG            [m/s]
    2  yaw_rate               r                                    [rad/s]
    3-6 wheel spin rates      ω_FL, ω_FR, ω_RL, ω_RR               [rad/s]
    7  position_x             X of the CG, earth frame             [m]
    8  position_y             Y of the CG, earth frame             [m]
    9  yaw_angle              ψ                                    [rad]
    10 speed_error_integral   ∫(v_target − v_x) dt, speed hold     [m]
    11 load_transfer_longitudinal_acceleration  a_x seen by the loads [m/s^2]
    12 load_transfer_lateral_acceleration       a_y seen by the loads [m/s^2]

Equations of motion (body axes; Gillespie, *Fundamentals of Vehicle Dynamics*, ch. 6;
Pacejka, *Tyre and Vehicle Dynamics*, 2nd ed., §1.3)::

    M (v̇_x − v_y r) = Σ F_x,i − F_drag
    M (v̇_y + v_x r) = Σ F_y,i + F_d
    I_z ṙ          = Σ (x_i F_y,i − y_i F_x,i) + M_d
    I_w,i ω̇_i      = T_i − R_e F_x,wheel,i − M_roll,i
    Ẋ = v_x cos ψ − v_y sin ψ,   Ẏ = v_x sin ψ + v_y cos ψ,   ψ̇ = r

with F_d, M_d an external body disturbance, 0 by default (:mod:`truthsim.pipeline.body_disturbance`,
:func:`~truthsim.models.two_track_equations.body_rates`), F_x,i, F_y,i the tyre forces
rotated from wheel to body axes by the wheel's steer angle, wheel centres at
x_i = (a, a, −b, −b), y_i = (t_f/2, −t_f/2, t_r/2, −t_r/2) and R_e the effective rolling
radius (``two_track.wheel_radius``). Tyre aligning moments, camber, roll steer and compliance
steer are not modelled.

Quasi-static load transfer (Gillespie ch. 2 and 7; Milliken & Milliken, *Race Car Vehicle
Dynamics*, ch. 18). With no roll-centre heights in the vehicle data, the whole lateral
transfer is taken as elastic (through the springs and anti-roll bars) and split between the
axles by the front share of the roll stiffness::

    F_z,i = F_z,static,i ∓ ΔF_z,long / 2 ∓ ΔF_z,lat,axle
    ΔF_z,long = M a_x h / L                          (axle total, front loses, rear gains)
    ΔF_z,lat,front = M a_y h s_f / t_f,   ΔF_z,lat,rear = M a_y h (1 − s_f) / t_r
                                                     (per wheel, the outer wheel gains)

so Σ F_z = M g exactly and the roll moment M a_y h is carried as Σ ΔF_z,lat,axle t_axle.
If an axle's inner wheel would go below zero load (wheel lift), that axle's transfer is
capped at its wheel load and the rest of the roll moment moves to the other axle (and
likewise, longitudinally, an axle cannot go below zero): Σ F_z = M g still holds.

The algebraic loop (loads depend on the accelerations, which depend on the tyre forces,
which depend on the loads) is resolved by *lagging* the accelerations the loads see through
a fast first-order filter, states 11 and 12::

    τ ȧ_x,load = (a_x − a_x,load),   τ ȧ_y,load = (a_y − a_y,load)
    a_x = v̇_x − v_y r,               a_y = v̇_y + v_x r

with τ = ``load_transfer_time_constant`` (5 ms by default). The right-hand side is then an
explicit function of the state (one tyre evaluation per call, no iteration), in steady state
the loads are exactly the quasi-static ones, and the lag stands in for the body's roll and
pitch response, which is far faster than the manoeuvres (a 5 ms lag is 1.2 deg of phase at
0.67 Hz, the sine manoeuvre's frequency). ``loop_residual`` in :meth:`TwoTrackModel.truth`
reports how far the lagged accelerations are from the actual ones.

Slips, drive, brakes and motion resistance: the module docstring of
:mod:`truthsim.models.two_track_equations`, where those equations are written.

Road friction (``road_friction``, μ > 0, default 1): both tyres' Magic Formula peak-friction
factors λμx, λμy (LMUX, LMUY) are multiplied by μ
(:meth:`tyres.magic_formula.MagicFormulaTyre.with_friction_scaling`): μx, μy, hence Dx, Dy,
the vertical shifts SVx, SVy and the κ-induced side force SVyk scale with it; Kxκ and Kyα,
and so the "actual" cornering stiffness, do not (B = K / (C D) grows as 1/μ). The compiled
kernel reads the scaled coefficients. The friction utilisation columns are relative to the
scaled peak. Loss of control: :meth:`TwoTrackModel.loss_of_control` (the criteria and the
values on the built-in suites are at :data:`SIDESLIP_LIMIT_DEG` and below).

Body roll and road bank (both off by default; docs page ``docs/models/sensor-errors.md``).
Angles about the x axis in the ISO 8855 sense: positive right side down. A road banked by θ
(:class:`~truthsim.models.base.RoadBank`, constant or a trace over time; positive: the road's
right side lower) adds the gravity component along the road's y axis to the lateral
equation, and nothing else::

    M (v̇_y + v_x r) = Σ F_y,i − M g sin θ

(the wheel loads keep M g: the cos θ of the normal load, 1 − cos 5 deg = 0.4 %, is not
modelled). The loads follow the lateral *specific* force f_y = Σ F_y,i / M = a_y + g sin θ,
as before (gravity acts at the CG and has no moment about it), and the truth frame gains the
column ``road_bank_angle [rad]``. With ``two_track.roll_gradient_deg_per_g`` = K in the
vehicle file the body rolls quasi-statically (Gillespie ch. 7, the roll gradient dφ/da_y)::

    φ = K f_y / g       (K in rad per g; a left turn, f_y > 0, rolls the body right side down)

written as the column ``roll_angle [rad]``, the body's roll relative to the road. Instead of
K the vehicle file may give the total roll stiffness K_φ (``two_track.roll_stiffness``,
N m/rad); then K = M g h / (K_φ − M g h) rad per g, from K_φ φ = M h (f_y + g φ) about a
roll axis at the ground — the same assumption as the load transfer above, which takes the
whole lateral transfer as elastic (:meth:`truthsim.vehicle.VehicleParameters.roll_gradient`).
The roll is an output for the sensors (a body-fixed accelerometer reads g sin(φ + θ) of gravity,
:mod:`truthsim.pipeline.sensors`): the loads already carry the whole roll moment M f_y h, and
camber and roll steer are not modelled, so the roll changes no force.

Solver: DOP853, rtol 1e-3, atol 1e-5 by default, chosen with ``benchmarks/solver_choice.py``
(numbers at :data:`DEFAULT_SOLVER`).

Worth knowing when scoring against the "actual" stiffness (static Kyα,
docs/models/truth-models.md): the paper tyre files carry the chrono sedan tyre's ply-steer /
conicity shifts (SHy, SVy). The mirrored left and right offsets cancel at equal loads, but not
under load transfer, which adds a side force proportional to a_y: at small steer the
effective axle stiffness is about 2.5 % above the static Kyα sum, the yaw rate is within
0.6 % and the sideslip about 5 % off the linear single-track model with the static stiffness
(with SHy = SVy = 0 both agree within 0.02 %; tests/test_two_track.py).
"""

from __future__ import annotations

import dataclasses
import math
from types import SimpleNamespace

import numpy as np
import pandas as pd
from scipy.optimize import brentq

from maneuvers.base import VehiclePose
from observers.model import SingleTrackParameters
from truthsim.core.checks import non_negative, positive
from truthsim.errors import ConfigError
from truthsim.models import two_track_equations as equations
from truthsim.models.base import (
    ROAD_BANK_ANGLE,
    ROLL_ANGLE,
    ControlInput,
    RoadBank,
    SolverSettings,
    TruthModel,
    checked_road_friction,
)
from truthsim.models.two_track_kernel import VEHICLE_DTYPE, TwoTrackKernel
from truthsim.models.two_track_monitor import (  # noqa: F401 - the limits, importable here too
    AXLE_SLIDE_LIMIT,
    SIDESLIP_LIMIT_DEG,
    WHEEL_SLIP_LIMIT,
    YAW_RATE_LIMIT,
    loss_of_control,
)
from truthsim.models.two_track_parameters import (  # noqa: F401 - the state layout too
    _FRONT_WHEELS,
    _REAR_DRIVE_SPLIT,
    _WHEEL_SIDE,
    DEFAULT_SOLVER,
    DEFAULT_SPEED_HOLD,
    LATERAL_VELOCITY,
    LOAD_LATERAL_ACCELERATION,
    LOAD_LONGITUDINAL_ACCELERATION,
    LONGITUDINAL_VELOCITY,
    N_STATES,
    PARAMETER_FIELDS,
    POSITION_X_INDEX,
    POSITION_Y_INDEX,
    SPEED_ERROR_INTEGRAL,
    STATE_NAMES,
    WHEEL_SPEEDS,
    WHEELS,
    YAW_ANGLE_INDEX,
    YAW_RATE,
    SpeedHoldGains,
    parameter_values,
    tyre_on_road,
)
from truthsim.models.two_track_truth import (  # noqa: F401 - the columns, importable here too
    CORNERING_STIFFNESS_FRONT_SECANT,
    CORNERING_STIFFNESS_FRONT_TANGENT,
    CORNERING_STIFFNESS_REAR_SECANT,
    CORNERING_STIFFNESS_REAR_TANGENT,
    DRIVE_TORQUE,
    LATERAL_VELOCITY_COLUMN,
    LONGITUDINAL_ACCELERATION,
    LOOP_RESIDUAL,
    PER_WHEEL_COLUMNS,
    SLIP_ANGLE_FRONT,
    SLIP_ANGLE_REAR,
    TRUTH_SIGNALS,
    WheelStates,
    truth_frame,
)
from truthsim.vehicle import GRAVITY, VehicleParameters
from tyres.base import TyreModel
from tyres.linear_range import peak_lateral_force
from tyres.magic_formula import MagicFormulaTyre


class TwoTrackModel(TruthModel):
    """7-DOF two-track vehicle with Magic Formula tyres, docs/models/truth-models.md (module
    docstring).

    vehicle: the vehicle, with a ``two_track`` section. tyre_front, tyre_rear: the tyre
    models of one front and one rear wheel, as the left-hand tyre (right-hand wheels mirror
    it); ``None`` builds :class:`tyres.magic_formula.MagicFormulaTyre` with combined slip
    from the vehicle's ``two_track.tyre_front`` / ``tyre_rear`` .tir files at construction.
    speed_hold: PI gains. rolling_resistance_coefficient f_r [-], drag_area C_d A [m^2],
    air_density ρ [kg/m^3]: motion resistance, none by default. low_speed_limit v_low [m/s]:
    slip regularisation speed. load_transfer_time_constant τ [s]: lag of the accelerations
    the wheel loads see. ackermann_fraction [-]: 0 parallel steer (default), 1 full
    Ackermann geometry about the control's steer angle. solver: solve_ivp settings.
    road_bank: the road's bank (None: flat; module docstring, "Body roll and road bank"); the
    vehicle's ``two_track.roll_gradient_deg_per_g`` switches the body roll on.
    """

    name = "two-track-7dof"
    description = "7-DOF two-track model, Magic Formula tyres, quasi-static load transfer"
    signals = TRUTH_SIGNALS
    has_road_friction = True
    has_road_bank = True
    has_body_disturbance = True
    #: DOP853, rtol 1e-3, atol 1e-5: see the benchmark numbers at DEFAULT_SOLVER
    solver = DEFAULT_SOLVER
    #: the compiled right-hand side this model declares: built with ``compiled_rates.of(model)``
    #: from :meth:`kernel_parameters` and the tyres' records (Magic Formula tyres only)
    compiled_rates = TwoTrackKernel

    def __init__(
        self,
        vehicle: VehicleParameters,
        *,
        tyre_front: TyreModel | None = None,
        tyre_rear: TyreModel | None = None,
        speed_hold: SpeedHoldGains = DEFAULT_SPEED_HOLD,
        rolling_resistance_coefficient: float = 0.0,
        drag_area: float = 0.0,
        air_density: float = 1.2,
        low_speed_limit: float = 1.0,
        load_transfer_time_constant: float = 0.005,
        ackermann_fraction: float = 0.0,
        solver: SolverSettings = DEFAULT_SOLVER,
        road_friction: float = 1.0,
        brake_by_load: bool = False,
        road_bank: RoadBank | None = None,
    ) -> None:
        if not isinstance(vehicle, VehicleParameters):
            raise ConfigError(f"vehicle = {vehicle!r}: expected VehicleParameters")
        data = vehicle.require_two_track()
        non_negative(
            "rolling_resistance_coefficient", rolling_resistance_coefficient, error=ConfigError
        )
        non_negative("drag_area", drag_area, error=ConfigError)
        positive("air_density", air_density, error=ConfigError)
        positive("low_speed_limit", low_speed_limit, error=ConfigError)
        positive("load_transfer_time_constant", load_transfer_time_constant, error=ConfigError)
        if not (isinstance(ackermann_fraction, (int, float)) and 0.0 <= ackermann_fraction <= 1.0):
            raise ConfigError(
                f"ackermann_fraction = {ackermann_fraction!r}: expected a number from 0 "
                "(parallel steer) to 1 (full Ackermann)"
            )
        if not isinstance(brake_by_load, bool):
            raise ConfigError(f"brake_by_load = {brake_by_load!r}: expected True or False")
        if not isinstance(speed_hold, SpeedHoldGains):
            raise ConfigError(f"speed_hold = {speed_hold!r}: expected SpeedHoldGains")
        if not isinstance(solver, SolverSettings):
            raise ConfigError(f"solver = {solver!r}: expected SolverSettings")
        if road_bank is not None and not isinstance(road_bank, RoadBank):
            raise ConfigError(f"road_bank = {road_bank!r}: expected a RoadBank or None")
        if tyre_front is None or tyre_rear is None:
            if tyre_front is None:
                tyre_front = MagicFormulaTyre.from_tir(data.tyre_front)
            if tyre_rear is None:
                tyre_rear = MagicFormulaTyre.from_tir(data.tyre_rear)
        for label, tyre in (("tyre_front", tyre_front), ("tyre_rear", tyre_rear)):
            if not isinstance(tyre, TyreModel):
                raise ConfigError(f"{label} = {tyre!r}: expected a tyres.base.TyreModel")
        road_friction = checked_road_friction(road_friction, f"{self.name}: road_friction")
        if road_friction != 1.0:
            tyre_front, tyre_rear = (
                tyre_on_road(tyre, road_friction, label)
                for label, tyre in (("tyre_front", tyre_front), ("tyre_rear", tyre_rear))
            )

        self.vehicle = vehicle
        self.tyre_front = tyre_front
        self.tyre_rear = tyre_rear
        self.speed_hold = speed_hold
        self.rolling_resistance_coefficient = float(rolling_resistance_coefficient)
        self.drag_area = float(drag_area)
        self.air_density = float(air_density)
        self.low_speed_limit = float(low_speed_limit)
        self.load_transfer_time_constant = float(load_transfer_time_constant)
        self.ackermann_fraction = float(ackermann_fraction)
        self.brake_by_load = brake_by_load
        self.solver = solver
        self.road_friction = road_friction
        self.road_bank = road_bank
        #: K [rad per m/s^2 of lateral specific force], None: no body roll
        self.roll_gradient = vehicle.roll_gradient()
        extra = (ROLL_ANGLE,) * (self.roll_gradient is not None) + (ROAD_BANK_ANGLE,) * (
            road_bank is not None
        )
        if extra:  # the frame's columns: the class's, then roll and bank (module docstring)
            self.signals = dataclasses.replace(TRUTH_SIGNALS, columns=TRUTH_SIGNALS.columns + extra)

        #: the parameter record the right-hand side reads, Python and compiled
        #: (:mod:`truthsim.models.two_track_equations`; fields :data:`PARAMETER_FIELDS`)
        self.parameters = SimpleNamespace(**parameter_values(self))
        p = self.parameters
        #: per-wheel geometry, FL, FR, RL, RR: the numpy right-hand side's (n, 4) arrays
        self._wheel_x = np.array(
            [p.cg_to_front_axle, p.cg_to_front_axle, -p.cg_to_rear_axle, -p.cg_to_rear_axle]
        )
        self._wheel_y = 0.5 * np.array([p.track_front, -p.track_front, p.track_rear, -p.track_rear])
        self._wheel_inertia = np.array([p.wheel_inertia_front] * 2 + [p.wheel_inertia_rear] * 2)
        #: the compiled right-hand side (truthsim.models.two_track_kernel) for Magic Formula tyres;
        #: None for other tyre models, which use the numpy one
        self.kernel = self.compiled_rates.of(self) if self.has_compiled_rates() else None
        self._vehicle_record = self.kernel_parameters()
        #: slip angle [rad] of the front and rear tyres' peak lateral force at the static wheel
        #: load (loss_of_control); None for tyre models other than the Magic Formula
        self._peak_slip_angles = None
        if isinstance(tyre_front, MagicFormulaTyre) and isinstance(tyre_rear, MagicFormulaTyre):
            front_axle, rear_axle = vehicle.static_axle_loads()
            self._peak_slip_angles = (
                peak_lateral_force(tyre_front, 0.5 * front_axle).slip_angle,
                peak_lateral_force(tyre_rear, 0.5 * rear_axle).slip_angle,
            )

    # ---------------------------------------------------------------- the compiled right-hand side
    def has_compiled_rates(self) -> bool:
        """True when both tyres are :class:`MagicFormulaTyre` itself (the compiled kernel's tyre
        model, :mod:`truthsim.models.two_track_kernel`; a subclass may compute its forces
        otherwise, so it keeps the numpy right-hand side)."""
        return (
            type(self.tyre_front) is MagicFormulaTyre and type(self.tyre_rear) is MagicFormulaTyre
        )

    def kernel_parameters(self) -> np.ndarray:
        """The model's parameter record (:attr:`parameters`) as a one-element record array of
        :data:`~truthsim.models.two_track_kernel.VEHICLE_DTYPE`, what the compiled
        right-hand side reads."""
        record = np.zeros(1, dtype=VEHICLE_DTYPE)
        for name in PARAMETER_FIELDS:
            record[name] = getattr(self.parameters, name)
        return record

    # ---------------------------------------------------------------- TruthModel interface

    @classmethod
    def from_vehicle(
        cls,
        vehicle: VehicleParameters,
        road_friction: float = 1.0,
        road_bank: RoadBank | None = None,
    ) -> TwoTrackModel:
        """The model of ``vehicle`` (which needs a ``two_track`` section), default options, on
        a road of relative friction ``road_friction`` (1: the tyre files' grip) and bank
        ``road_bank`` (None: flat)."""
        return cls(vehicle, road_friction=road_friction, road_bank=road_bank)

    def axle_tyres(self) -> tuple[TyreModel, TyreModel]:
        """The front and rear tyre (as the left-hand wheel), with the road friction."""
        return self.tyre_front, self.tyre_rear

    def observer_parameters(self) -> SingleTrackParameters:
        """The vehicle's single-track data with the "actual" axle stiffness
        (docs/models/truth-models.md)."""
        front, rear = self.static_cornering_stiffness()
        return self.vehicle.with_cornering_stiffness(front, rear).single_track()

    def initial_state(self, speed: float) -> np.ndarray:
        """Straight running at ``speed`` [m/s]: v_y = r = 0, position 0, accelerations 0, and
        each wheel spinning at the free-rolling (or driven) equilibrium where its tyre force
        balances the torques on it, so the run starts without a wheel-spin transient."""
        if not (isinstance(speed, (int, float)) and math.isfinite(speed)):
            raise ConfigError(f"speed = {speed!r}: expected a finite number [m/s]")
        state = np.zeros(N_STATES)
        state[LONGITUDINAL_VELOCITY] = speed
        loads = self.vertical_loads(0.0, 0.0, speed)
        radius = self.parameters.wheel_radius
        reference_speed = float(equations.regularised_speed(np.array(speed), self.low_speed_limit))
        rolling = (
            self.rolling_resistance_coefficient * loads * math.tanh(speed / self.low_speed_limit)
        )
        drive = np.zeros(4)
        drive[2:] = 0.5 * (float(np.sum(rolling)) + equations.drag_force(self.parameters, speed))
        required_force = drive - rolling  # F_x,wheel = (T − M_roll) / R_e at ω̇ = 0
        for i in range(4):
            tyre = self.tyre_front if i < 2 else self.tyre_rear

            def force_error(slip_ratio: float, i: int = i, tyre: TyreModel = tyre) -> float:
                fx, _ = tyre.forces(loads[i], 0.0, slip_ratio)
                return float(fx) - required_force[i]

            slip_ratio = brentq(force_error, -0.5, 0.5, xtol=1e-15, rtol=1e-14)
            state[3 + i] = (speed + slip_ratio * reference_speed) / radius
        return state

    def derivatives(self, time: float, state: np.ndarray, control: ControlInput) -> np.ndarray:
        """dx/dt of the state vector (module docstring), control held: steer_angle [rad]
        (road-wheel angle of a parallel-steer front axle) and target_speed [m/s]. Computed by
        the compiled kernel for Magic Formula tyres, else by :meth:`reference_derivatives`."""
        gravity = self.bank_lateral_gravity(time)
        if self.kernel is not None and np.ndim(state) == 1:
            return self.kernel.rates(
                state,
                control.steer_angle,
                control.target_speed,
                bank_lateral_gravity=gravity,
                steer_angle_difference=control.steer_angle_difference,
                lateral_force_disturbance=control.lateral_force_disturbance,
                yaw_moment_disturbance=control.yaw_moment_disturbance,
            )
        return self.reference_derivatives(time, state, control)

    def reference_derivatives(
        self, time: float, state: np.ndarray, control: ControlInput
    ) -> np.ndarray:
        """dx/dt from the numpy right-hand side: the reference the kernel is tested against."""
        gravity = self.bank_lateral_gravity(time)
        return self._rates(
            state,
            control.steer_angle,
            control.target_speed,
            bank_lateral_gravity=gravity,
            steer_angle_difference=control.steer_angle_difference,
            lateral_force_disturbance=control.lateral_force_disturbance,
            yaw_moment_disturbance=control.yaw_moment_disturbance,
        )[0]

    def bank_lateral_gravity(self, time: float | np.ndarray) -> float | np.ndarray:
        """g sin θ(t) [m/s^2]: the gravity component along the road's y axis that pulls the
        car to the right on a road banked by θ (module docstring); 0.0 on a flat road."""
        if self.road_bank is None:
            return 0.0
        return GRAVITY * np.sin(self.road_bank.at(time))

    def pose(self, time: float, state: np.ndarray) -> VehiclePose:
        vx, vy = float(state[LONGITUDINAL_VELOCITY]), float(state[LATERAL_VELOCITY])
        return VehiclePose(
            time=time,
            x=float(state[POSITION_X_INDEX]),
            y=float(state[POSITION_Y_INDEX]),
            yaw=float(state[YAW_ANGLE_INDEX]),
            speed=vx,
            yaw_rate=float(state[YAW_RATE]),
            sideslip=math.atan2(vy, vx),
        )

    def truth(
        self,
        time: np.ndarray,
        states: np.ndarray,
        steer_angle: np.ndarray,
        target_speed: np.ndarray,
        steer_angle_difference: np.ndarray | None = None,
        body_disturbance: tuple[np.ndarray, np.ndarray] | None = None,
    ) -> pd.DataFrame:
        """Ground truth at the samples (controls held from each sample: right-continuous);
        ``steer_angle_difference``: δ_FL − δ_FR [rad] per sample (:class:`ControlInput`),
        None for none; ``body_disturbance``: (F_d [N], M_d [N m]) per sample
        (:class:`ControlInput`), None for none. The columns:
        :func:`truthsim.models.two_track_truth.truth_frame`."""
        return truth_frame(
            self, time, states, steer_angle, target_speed, steer_angle_difference,
            body_disturbance,
        )  # fmt: skip

    def loss_of_control(self, time: float, state: np.ndarray, control: ControlInput) -> str | None:
        """Why the car at ``state`` is out of control or out of the model's range, or None:
        :func:`truthsim.models.two_track_monitor.loss_of_control` (the criteria)."""
        return loss_of_control(self, state, control)

    # ---------------------------------------------------------------- model pieces

    def static_cornering_stiffness(self) -> tuple[float, float]:
        """The "actual" axle cornering stiffness [N/rad], front and rear: the sum of the two
        tyres' |Kyα| at the static wheel load M g b / (2L), M g a / (2L)
        (docs/models/truth-models.md)."""
        front_axle, rear_axle = self.vehicle.static_axle_loads()
        front = 2.0 * float(self.tyre_front.cornering_stiffness(0.5 * front_axle))
        rear = 2.0 * float(self.tyre_rear.cornering_stiffness(0.5 * rear_axle))
        return front, rear

    def vertical_loads(
        self,
        longitudinal_acceleration: float | np.ndarray,
        lateral_acceleration: float | np.ndarray,
        longitudinal_velocity: float | np.ndarray = 0.0,
    ) -> np.ndarray:
        """Wheel loads F_z [N], last axis FL, FR, RL, RR, from quasi-static load transfer at
        the body accelerations a_x, a_y [m/s^2] and the downforce at v_x [m/s] (module
        docstring, with the wheel-lift caps;
        :func:`~truthsim.models.two_track_equations.wheel_loads`). Σ F_z = M g + ½ ρ C_z A v_x²
        for any accelerations (M g without a downforce area)."""
        ax = np.asarray(longitudinal_acceleration, dtype=float)
        ay = np.asarray(lateral_acceleration, dtype=float)
        vx = np.asarray(longitudinal_velocity, dtype=float)
        return np.stack(equations.wheel_loads(self.parameters, ax, ay, vx), axis=-1)

    def wheel_steer_angles(self, steer_angle: float | np.ndarray) -> np.ndarray:
        """Road-wheel angles [rad], last axis FL, FR, RL, RR (rears 0), for the control's
        steer angle δ. Parallel steer: both fronts at δ. With Ackermann fraction p the inner
        wheel turns more: tan δ_in,out = L tan δ / (L ∓ p (t_f/2) tan δ) (Gillespie §6;
        :func:`~truthsim.models.two_track_equations.road_wheel_angles`)."""
        delta = np.asarray(steer_angle, dtype=float)
        if self.ackermann_fraction == 0.0:
            return delta[..., None] * _FRONT_WHEELS
        left, right = equations.road_wheel_angles(self.parameters, delta)
        zero = np.zeros_like(delta)
        return np.stack([left, right, zero, zero], axis=-1)

    def tyre_forces(
        self, vertical_load: np.ndarray, slip_angle: np.ndarray, slip_ratio: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Tyre forces (F_x, F_y) [N] in wheel axes, last axis FL, FR, RL, RR; right-hand
        tyres are the file's tyre mirrored (module docstring)."""
        side = _WHEEL_SIDE
        fx_front, fy_front = self.tyre_front.forces(
            vertical_load[..., :2], side[:2] * slip_angle[..., :2], slip_ratio[..., :2]
        )
        fx_rear, fy_rear = self.tyre_rear.forces(
            vertical_load[..., 2:], side[2:] * slip_angle[..., 2:], slip_ratio[..., 2:]
        )
        fx = np.concatenate([fx_front, fx_rear], axis=-1)
        fy = side * np.concatenate([fy_front, fy_rear], axis=-1)
        return fx, fy

    def _rates(
        self,
        state: np.ndarray,
        steer_angle: float | np.ndarray,
        target_speed: float | np.ndarray,
        bank_lateral_gravity: float | np.ndarray = 0.0,
        steer_angle_difference: float | np.ndarray = 0.0,
        lateral_force_disturbance: float | np.ndarray = 0.0,
        yaw_moment_disturbance: float | np.ndarray = 0.0,
    ) -> tuple[np.ndarray, WheelStates]:
        """State derivative (shape of ``state``) and the wheel quantities behind it.

        ``state`` is (13,) or (n, 13); steer_angle and target_speed are scalars or (n,);
        bank_lateral_gravity g sin θ [m/s^2] a scalar or (n, 1) (:meth:`bank_lateral_gravity`);
        steer_angle_difference (δ_FL − δ_FR [rad], half added to each front wheel) a scalar
        or (n,); lateral_force_disturbance F_d [N] and yaw_moment_disturbance M_d [N m] (the
        body disturbance, :func:`~truthsim.models.two_track_equations.body_rates`) scalars
        or (n,).
        Every per-wheel array has a last axis of 4 (FL, FR, RL, RR).
        """
        p = self.parameters
        vx = state[..., LONGITUDINAL_VELOCITY : LONGITUDINAL_VELOCITY + 1]
        vy = state[..., LATERAL_VELOCITY : LATERAL_VELOCITY + 1]
        yaw_rate = state[..., YAW_RATE : YAW_RATE + 1]
        wheel_speed = state[..., WHEEL_SPEEDS]
        load_ax = state[..., LOAD_LONGITUDINAL_ACCELERATION : LOAD_LONGITUDINAL_ACCELERATION + 1]
        load_ay = state[..., LOAD_LATERAL_ACCELERATION : LOAD_LATERAL_ACCELERATION + 1]

        # the equations of two_track_equations on (n, 4) per-wheel arrays; sums over the wheels
        vertical_load = self.vertical_loads(load_ax[..., 0], load_ay[..., 0], vx[..., 0])
        steer = self.wheel_steer_angles(steer_angle)
        if np.any(steer_angle_difference != 0.0):
            half = 0.5 * np.asarray(steer_angle_difference, dtype=float)[..., None]
            steer = steer + half * np.array([1.0, -1.0, 0.0, 0.0])
        cos_steer, sin_steer, slip_angle, slip_ratio = equations.wheel_slips(
            vx, vy, yaw_rate, wheel_speed, steer, self._wheel_x, self._wheel_y, p.wheel_radius,
            p.low_speed_limit,
        )  # fmt: skip
        fx_wheel, fy_wheel = self.tyre_forces(vertical_load, slip_angle, slip_ratio)
        body_fx, body_fy = equations.body_forces(cos_steer, sin_steer, fx_wheel, fy_wheel)

        drag = equations.drag_force(p, vx)
        if p.rolling_resistance_coefficient > 0.0:
            rolling_moment = equations.rolling_resistance_moment(p, vertical_load, wheel_speed)
            rolling_force = np.sum(rolling_moment, axis=-1, keepdims=True) / p.wheel_radius
        else:
            rolling_moment = rolling_force = 0.0
        target = np.asarray(target_speed, dtype=float)[..., None]
        acceleration, integral_rate = equations.speed_hold(
            p, target, vx, state[..., SPEED_ERROR_INTEGRAL : SPEED_ERROR_INTEGRAL + 1]
        )
        axle_torque = equations.axle_torque(p, acceleration, rolling_force, drag)
        drive_torque = equations.drive_torque(
            p, axle_torque, vertical_load, _REAR_DRIVE_SPLIT, equations.total_vertical_load(p, vx)
        )
        wheel_acceleration = equations.wheel_spin_acceleration(
            p, drive_torque, fx_wheel, rolling_moment, self._wheel_inertia
        )
        yaw_moment = np.sum(equations.yaw_moment(self._wheel_x, self._wheel_y, body_fx, body_fy),
                            axis=-1, keepdims=True)  # fmt: skip
        body = equations.body_rates(
            p, np.sum(body_fx, axis=-1, keepdims=True), np.sum(body_fy, axis=-1, keepdims=True),
            yaw_moment, drag, vx, vy, yaw_rate, state[..., YAW_ANGLE_INDEX : YAW_ANGLE_INDEX + 1],
            integral_rate, load_ax, load_ay, bank_lateral_gravity,
            np.asarray(lateral_force_disturbance, dtype=float)[..., None],
            np.asarray(yaw_moment_disturbance, dtype=float)[..., None],
        )  # fmt: skip
        rates = np.concatenate([*body[:3], wheel_acceleration, *body[3:9]], axis=-1)
        wheels = WheelStates(
            vertical_load=vertical_load, steer_angle=steer, slip_angle=slip_angle,
            slip_ratio=slip_ratio, longitudinal_force=fx_wheel, lateral_force=fy_wheel,
            body_force_x=body_fx, body_force_y=body_fy, drive_torque=drive_torque,
        )  # fmt: skip
        return rates, wheels
