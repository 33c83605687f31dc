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
    M (v̇_y + v_x r) = Σ F_y,i
    I_z ṙ          = Σ (x_i F_y,i − y_i F_x,i)
    I_w,i ω̇_i      = T_i − R_e F_x,wheel,i − M_roll,i
    Ẋ = v_x cos ψ − v_y sin ψ,   Ẏ = v_x sin ψ + v_y cos ψ,   ψ̇ = r

with F_x,i, F_y,i the tyre forces rotated from wheel to body axes by the wheel's steer angle,
wheel centres at x_i = (a, a, −b, −b), y_i = (t_f/2, −t_f/2, t_r/2, −t_r/2) and R_e the
effective rolling radius (``two_track.wheel_radius``). Tyre aligning moments, camber, roll
steer and compliance steer are not modelled.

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

Slips (ISO, :mod:`tyres.base`): with the wheel-centre velocity (V_x, V_y) in wheel axes,
α = atan(V_y / V_ref) and κ = (ω R_e − V_x) / V_ref, V_ref = regularised |V_x|::

    V_ref = |V_x|                              for |V_x| ≥ v_low
    V_ref = v_low / 2 + V_x² / (2 v_low)       for |V_x| < v_low

(continuous with a continuous slope at v_low, never below v_low / 2: the idea of MF-Tyre's
VXLOW; v_low = ``low_speed_limit``, 1 m/s by default). Above v_low the slips are exact; below
it they stay finite at standstill, so low speed neither gives NaN nor blows up. Tyres on the
right-hand side are the left-hand tyre of the .tir file mirrored (MF-Tyre's TYRESIDE rule):
F_y,right(α, κ) = −F_y,file(−α, κ), F_x,right(α, κ) = F_x,file(−α, κ), so the car is exactly
left/right symmetric although the file has ply-steer and conicity shifts (SHy, SVy).

Drive: rear-wheel drive. A speed-hold PI controller on the body speed v_x asks for an
acceleration, softly saturated, and the drive torque is split equally between the rear
wheels (it may be negative: rear-wheel braking)::

    e = v_target − v_x,   a_cmd = k_p e + k_i z,   a = a_max tanh(a_cmd / a_max)
    ż = e + (a − a_cmd) / k_p                       (back-calculation anti-windup)
    T_RL = T_RR = R_e (M a + F_roll + F_drag) / 2   (resistances fed forward)

With ``brake_by_load`` (off by default) a negative torque T = R_e (M a + …) < 0 is a brake
torque on all four wheels in proportion to their loads, T_i = T F_z,i / (M g): the ideal
brake distribution, every wheel at the same share of its grip, as a driver at the limit
braking with a balanced (or ABS-controlled) system does (the replay of a real car's
braking, :mod:`truthsim.twin`; rear-wheel braking alone locks the rear of a car that
brakes at 1 g).
Measured front-wheel angles: a control's ``steer_angle_difference`` δ_FL − δ_FR is added
half to each front wheel, on top of the parallel or Ackermann geometry.

Motion resistance is zero unless configured: rolling resistance moment
M_roll,i = f_r F_z,i R_e tanh(ω_i R_e / v_low) and aerodynamic drag
F_drag = ½ ρ C_d A v_x |v_x| acting at the CG (no lift, no pitch moment).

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

Worth knowing when scoring against the "actual" stiffness (static Kyα, docs/models/truth-models.md):
the
paper tyre files carry the chrono sedan tyre's ply-steer / conicity shifts (SHy, SVy). The
mirrored left and right offsets cancel at equal loads, but not under load transfer, which
adds a side force proportional to a_y: at small steer the effective axle stiffness is about
2.5 % above the static Kyα sum, the yaw rate is within 0.6 % and the sideslip about 5 %
off the linear single-track model with the static stiffness (with SHy = SVy = 0 both agree
within 0.02 %; tests/test_two_track.py).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy.optimize import brentq

from maneuvers.base import VehiclePose
from observers.model import SingleTrackParameters
from truthsim.core import signal_names
from truthsim.core.checks import non_negative, positive
from truthsim.errors import ConfigError
from truthsim.models.base import (
    POSITION_X,
    POSITION_Y,
    ROAD_BANK_ANGLE,
    ROLL_ANGLE,
    YAW_ANGLE,
    AxleSignals,
    ControlInput,
    RoadBank,
    SolverSettings,
    TruthModel,
    TruthSignals,
)
from truthsim.models.two_track_kernel import VEHICLE_DTYPE, TwoTrackKernel
from truthsim.vehicle import GRAVITY, VehicleParameters
from tyres.base import TyreModel
from tyres.linear_range import peak_lateral_force
from tyres.magic_formula import MagicFormulaTyre

# ---------------------------------------------------------------- state layout (0-based)
LONGITUDINAL_VELOCITY = 0
LATERAL_VELOCITY = 1
YAW_RATE = 2
WHEEL_SPEEDS = slice(3, 7)  # FL, FR, RL, RR
POSITION_X_INDEX = 7
POSITION_Y_INDEX = 8
YAW_ANGLE_INDEX = 9
SPEED_ERROR_INTEGRAL = 10
LOAD_LONGITUDINAL_ACCELERATION = 11
LOAD_LATERAL_ACCELERATION = 12
N_STATES = 13
STATE_NAMES = (
    "longitudinal_velocity [m/s]",
    "lateral_velocity [m/s]",
    "yaw_rate [rad/s]",
    "wheel_speed_fl [rad/s]",
    "wheel_speed_fr [rad/s]",
    "wheel_speed_rl [rad/s]",
    "wheel_speed_rr [rad/s]",
    "position_x [m]",
    "position_y [m]",
    "yaw_angle [rad]",
    "speed_error_integral [m]",
    "load_transfer_longitudinal_acceleration [m/s^2]",
    "load_transfer_lateral_acceleration [m/s^2]",
)
#: wheel order of every per-wheel array and the suffix of the per-wheel truth columns
WHEELS = ("fl", "fr", "rl", "rr")
#: +1 for a left-hand wheel, −1 for a right-hand one (mirrors the tyre, module docstring)
_WHEEL_SIDE = np.array([1.0, -1.0, 1.0, -1.0])
#: 1 for a steered (front) wheel, 0 for a rear wheel
_FRONT_WHEELS = np.array([1.0, 1.0, 0.0, 0.0])
#: share of the drive torque at each wheel: rear-wheel drive, split equally
_REAR_DRIVE_SPLIT = np.array([0.0, 0.0, 0.5, 0.5])

# ---------------------------------------------------------------- truth columns
LONGITUDINAL_ACCELERATION = "longitudinal_acceleration [m/s^2]"
LATERAL_VELOCITY_COLUMN = "lateral_velocity [m/s]"
DRIVE_TORQUE = "drive_torque [N m]"
LOOP_RESIDUAL = "load_transfer_lateral_acceleration_lag [m/s^2]"
CORNERING_STIFFNESS_FRONT_SECANT = "cornering_stiffness_front_secant [N/rad]"
CORNERING_STIFFNESS_FRONT_TANGENT = "cornering_stiffness_front_tangent [N/rad]"
CORNERING_STIFFNESS_REAR_SECANT = "cornering_stiffness_rear_secant [N/rad]"
CORNERING_STIFFNESS_REAR_TANGENT = "cornering_stiffness_rear_tangent [N/rad]"
SLIP_ANGLE_FRONT = "slip_angle_front [rad]"
SLIP_ANGLE_REAR = "slip_angle_rear [rad]"
PER_WHEEL_COLUMNS = (
    "vertical_load_{} [N]",
    "slip_angle_{} [rad]",
    "slip_ratio_{} [-]",
    "longitudinal_force_{} [N]",
    "lateral_force_{} [N]",
    "friction_utilisation_{} [-]",
    "wheel_speed_{} [rad/s]",
)

AXLE_COLUMNS = {
    # axle: (slip angle, secant, tangent) columns
    "front": (
        SLIP_ANGLE_FRONT,
        CORNERING_STIFFNESS_FRONT_SECANT,
        CORNERING_STIFFNESS_FRONT_TANGENT,
    ),
    "rear": (SLIP_ANGLE_REAR, CORNERING_STIFFNESS_REAR_SECANT, CORNERING_STIFFNESS_REAR_TANGENT),
}
#: the truth frame of :meth:`TwoTrackModel.truth`, column by column (see its docstring)
TRUTH_SIGNALS = TruthSignals(
    columns=(
        *signal_names.CORE_TRUTH_COLUMNS,
        LONGITUDINAL_ACCELERATION,
        POSITION_X,
        POSITION_Y,
        YAW_ANGLE,
        LATERAL_VELOCITY_COLUMN,
        DRIVE_TORQUE,
        LOOP_RESIDUAL,
        *(template.format(wheel) for template in PER_WHEEL_COLUMNS for wheel in WHEELS),
        *(column for axle in AXLE_COLUMNS.values() for column in axle),
    ),
    axles={
        axle: AxleSignals(
            reference_stiffness=reference,
            slip_angle=slip,
            secant_stiffness=secant,
            tangent_stiffness=tangent,
            wheel_slip_angles=tuple(f"slip_angle_{w} [rad]" for w in wheels),
            wheel_lateral_forces=tuple(f"lateral_force_{w} [N]" for w in wheels),
        )
        for axle, reference, wheels, (slip, secant, tangent) in (
            ("front", signal_names.CORNERING_STIFFNESS_FRONT, WHEELS[:2], AXLE_COLUMNS["front"]),
            ("rear", signal_names.CORNERING_STIFFNESS_REAR, WHEELS[2:], AXLE_COLUMNS["rear"]),
        )
    },
    friction_utilisation=tuple(f"friction_utilisation_{wheel} [-]" for wheel in WHEELS),
)

#: below this axle slip angle [rad] the secant stiffness (0/0 at α = 0) is replaced by the
#: tangent stiffness
SECANT_SLIP_ANGLE_GUARD = 1e-3
#: slip-angle step [rad] of the central difference that gives the tangent stiffness
TANGENT_SLIP_ANGLE_STEP = 1e-5

# Solver, chosen with benchmarks/solver_choice.py (issue #6): the loop of truthsim.pipeline.simulate
# (one scipy solver per run, re-targeted at each 10 ms sample, truthsim.pipeline.held_control) on
# the sine manoeuvre of docs/guide/simulate.md (80 km/h, 60 deg, 10 s, 0.73 g), the ISO 3888-1 lane
# change (40
# km/h) and the overtaking (100 km/h), errors against Radau rtol 1e-10. Targets: r within 2e-4
# deg/s, β within 5e-5 deg, v_x within 1e-4 m/s. DOP853 at rtol 1e-3, atol 1e-5 was the fastest
# setting within them on all three: max error r 2.9e-5 deg/s, β 5.8e-8 deg (sine, 16 277
# right-hand-side evaluations); r 7.6e-5, β 2.6e-7 (lane change, 28 465); r 3.9e-7, β 3.7e-10
# (overtaking, 13 129). The wheel-spin modes (eigenvalues to about −450 1/s at 80 km/h, ∝ 1/speed)
# bound an explicit step by stability, not by the tolerance; DOP853's larger stability region covers
# a 10 ms interval in one or two steps, where RK23 needs three or more. RK23 misses r at rtol 1e-3
# (2.6e-4 sine, 4.8e-4 lane change) and 3e-4 (2.1e-4 lane change) and took 1.4-1.5x the time at
# 1e-4; RK45 rtol 1e-3 passes at 1.1-1.5x the time.
# The implicit methods (one solve_ivp call per sample) pay more per step than they save
# (Radau rtol 1e-3: about 6x the time on the sine) or miss the targets (BDF and LSODA down to
# rtol 1e-5). The former setting, RK23 rtol 1e-3 with one solve_ivp call per sample, gave
# r 2.3e-4 deg/s on the sine.
DEFAULT_SOLVER = SolverSettings(method="DOP853", rtol=1e-3, atol=1e-5)

# Loss of control (TwoTrackModel.loss_of_control): a run stops at the first sample where one of
# these holds. On the built-in suites (paper-7dof, tyre-regimes up to 0.95 g) the largest values
# are |β| 2.3 deg, |r| 0.51 rad/s and |κ| 0.02, far inside. A speed criterion (v_x far below
# the target) is not one of them: a launch from standstill starts there; a car that scrubs
# its speed away slides an axle or spins first, which the others catch.
#: |sideslip β| [deg] beyond which the car is spinning out: a car in control stays within
#: about 10 deg even on a skid pad at the limit; 15 deg leaves room and is well before the spin
SIDESLIP_LIMIT_DEG = 15.0
#: |yaw rate| [rad/s] beyond which the yaw motion is a spin, not a turn (143 deg/s)
YAW_RATE_LIMIT = 2.5
#: an axle's slip angle beyond this multiple of its tyres' peak-force slip angle [-] (at the
#: static wheel load): the axle slides (on the built-in suites at most 0.8, the front axle in
#: tyre-regimes' 0.95 g step; μ = 0.35 with a step that asks for 0.9 g: 2.8, both axles)
AXLE_SLIDE_LIMIT = 2.0
#: |slip ratio κ| [-] of a wheel (ω R_e − v_x) / max(|v_x|, v_low), body speed as the
#: reference: a wheel locking or spinning up (the tyres' peak Fx is at |κ| ≈ 0.1)
WHEEL_SLIP_LIMIT = 0.5


@dataclass(frozen=True)
class SpeedHoldGains:
    """Gains of the speed-hold PI controller (module docstring for the law).

    proportional [1/s] (k_p), integral [1/s^2] (k_i): with the tyres' slip dynamics much
    faster, the speed loop is s² + k_p s + k_i = 0; the defaults k_p = 4 /s, k_i = 4 /s²
    put both poles at −2 rad/s (critically damped, 2 rad/s bandwidth), which keeps the
    speed within a few hundredths of a m/s of the target in the docs/guide/simulate.md manoeuvres.
    max_acceleration [m/s^2] (a_max): soft limit of the commanded acceleration, ±0.3 g.
    """

    proportional: float = 4.0
    integral: float = 4.0
    max_acceleration: float = 3.0

    def __post_init__(self) -> None:
        for name in ("proportional", "integral", "max_acceleration"):
            positive(f"SpeedHoldGains.{name}", getattr(self, name), error=ConfigError)


@dataclass(frozen=True)
class WheelStates:
    """Per-wheel quantities at one instant or many; every array has a last axis of 4 wheels
    (FL, FR, RL, RR).

    vertical_load [N]; steer_angle (road-wheel) [rad]; slip_angle [rad]; slip_ratio [-];
    longitudinal_force, lateral_force [N] in wheel axes; body_force_x, body_force_y [N] the
    same forces in body axes; drive_torque [N m] at each wheel.
    """

    vertical_load: np.ndarray
    steer_angle: np.ndarray
    slip_angle: np.ndarray
    slip_ratio: np.ndarray
    longitudinal_force: np.ndarray
    lateral_force: np.ndarray
    body_force_x: np.ndarray
    body_force_y: np.ndarray
    drive_torque: np.ndarray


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
    #: DOP853, rtol 1e-3, atol 1e-5: see the benchmark numbers at DEFAULT_SOLVER
    solver = DEFAULT_SOLVER

    def __init__(
        self,
        vehicle: VehicleParameters,
        *,
        tyre_front: TyreModel | None = None,
        tyre_rear: TyreModel | None = None,
        speed_hold: SpeedHoldGains = SpeedHoldGains(),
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
        road_friction = _checked_road_friction(road_friction, self.name)
        if road_friction != 1.0:
            tyre_front, tyre_rear = (
                _on_road(tyre, road_friction, label)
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

        a, b = vehicle.cg_to_front_axle, vehicle.cg_to_rear_axle
        self._wheel_x = np.array([a, a, -b, -b])
        self._wheel_y = 0.5 * np.array(
            [data.track_front, -data.track_front, data.track_rear, -data.track_rear]
        )
        self._wheel_x_list = [float(x) for x in self._wheel_x]
        self._wheel_y_list = [float(y) for y in self._wheel_y]
        self._wheel_inertia = np.array(
            [data.wheel_inertia_front] * 2 + [data.wheel_inertia_rear] * 2
        )
        self._wheel_radius = data.wheel_radius
        self._weight = vehicle.mass * GRAVITY
        front_axle_load, _ = vehicle.static_axle_loads()
        self._static_front_axle_load = front_axle_load
        # load transfer per unit acceleration [N per m/s^2] (module docstring)
        self._pitch_transfer_gain = vehicle.mass * data.cg_height / vehicle.wheelbase
        self._roll_moment_gain = vehicle.mass * data.cg_height
        self._front_roll_share = data.roll_stiffness_front_share
        self._track_front = data.track_front
        self._track_rear = data.track_rear
        #: the compiled right-hand side (truthsim.models.two_track_kernel) for Magic Formula tyres;
        #: None for other tyre models, which use the numpy one
        self.kernel = TwoTrackKernel.of(self) if self.has_compiled_rates() else None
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

    def kernel_record(self) -> np.ndarray:
        """The model's numbers as a one-element record array of
        :data:`~truthsim.models.two_track_kernel.VEHICLE_DTYPE`, the parameter record the
        compiled right-hand side reads."""

        vehicle = self.vehicle
        data = vehicle.require_two_track()
        values = {
            "mass": vehicle.mass,
            "yaw_inertia": vehicle.yaw_inertia,
            "wheelbase": vehicle.wheelbase,
            "cg_to_front_axle": self._wheel_x[0],
            "cg_to_rear_axle": -self._wheel_x[2],
            "track_front": self._track_front,
            "track_rear": self._track_rear,
            "wheel_radius": self._wheel_radius,
            "wheel_inertia_front": data.wheel_inertia_front,
            "wheel_inertia_rear": data.wheel_inertia_rear,
            "weight": self._weight,
            "static_front_axle_load": self._static_front_axle_load,
            "pitch_transfer_gain": self._pitch_transfer_gain,
            "roll_moment_gain": self._roll_moment_gain,
            "front_roll_share": self._front_roll_share,
            "low_speed_limit": self.low_speed_limit,
            "load_transfer_time_constant": self.load_transfer_time_constant,
            "speed_hold_proportional": self.speed_hold.proportional,
            "speed_hold_integral": self.speed_hold.integral,
            "speed_hold_max_acceleration": self.speed_hold.max_acceleration,
            "rolling_resistance_coefficient": self.rolling_resistance_coefficient,
            "drag_area": self.drag_area,
            "air_density": self.air_density,
            "ackermann_fraction": self.ackermann_fraction,
            "brake_by_load": 1.0 if self.brake_by_load else 0.0,
        }
        record = np.zeros(1, dtype=VEHICLE_DTYPE)
        for name, value in values.items():
            record[name] = value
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
        loads = self.vertical_loads(0.0, 0.0)
        radius = self._wheel_radius
        reference_speed = float(_regularised_speed(np.array(speed), self.low_speed_limit))
        rolling = (
            self.rolling_resistance_coefficient * loads * math.tanh(speed / self.low_speed_limit)
        )
        drive = np.zeros(4)
        drive[2:] = 0.5 * (float(np.sum(rolling)) + self._drag_force(speed))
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
            )
        return self._rates(
            state,
            control.steer_angle,
            control.target_speed,
            bank_lateral_gravity=gravity,
            steer_angle_difference=control.steer_angle_difference,
        )[0]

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
    ) -> pd.DataFrame:
        """Ground truth at the samples (controls held from each sample: right-continuous);
        ``steer_angle_difference``: δ_FL − δ_FR [rad] per sample (:class:`ControlInput`),
        None for none.

        Core columns (:data:`truthsim.core.signal_names.CORE_TRUTH_COLUMNS`): sideslip β =
        atan2(v_y, v_x)
        (= atan(v_y/v_x) when driving forward); yaw_rate; lateral_acceleration
        a_y = v̇_y + v_x r; sideslip_rate β̇ = (v_x v̇_y − v_y v̇_x) / max(v_x² + v_y², v_low²);
        yaw_acceleration ṙ; steer_angle = mean road-wheel angle of the front wheels;
        speed = v_x; cornering_stiffness_front/rear = the "actual" axle stiffness, sum of
        the two tyres' |Kyα| at static load (constant).

        Further columns: longitudinal_acceleration a_x = v̇_x − v_y r, position_x/_y,
        yaw_angle, lateral_velocity, drive_torque (both rear wheels), the lag of the loads'
        lateral acceleration behind the actual one (``LOOP_RESIDUAL``; at a sample it also
        holds the jump of a_y caused by the new steer input, which the loads follow within
        a few τ), the axle slip angles
        (mean of the axle's two wheels), and per wheel (_fl, _fr, _rl, _rr): vertical_load,
        slip_angle, slip_ratio, longitudinal_force and lateral_force (wheel axes),
        friction_utilisation √(F_x² + F_y²) / (μ_peak F_z) with μ_peak the tyre's peak
        lateral friction coefficient at that load (Magic Formula μ_y = D_y / F_z, Pacejka
        eq. 4.E23, with the road friction's λμy: relative to the scaled peak; NaN for a tyre
        model without a peak; 0 for a lifted wheel), wheel_speed.

        Effective axle cornering stiffness over time, front and rear:
        ``_secant`` = −(F_y,left + F_y,right) / α_axle (α_axle the mean slip angle of the
        axle, lateral forces in wheel axes); it is 0/0 at α = 0 and ill-conditioned near it
        (under load transfer the left and right ply-steer / conicity shifts SHy, SVy no
        longer cancel, so the axle force at α_axle = 0 is not exactly 0: on the paper sine
        manoeuvre the secant is off the tangent by up to 46 % at |α| ≈ 5e-4 rad and 26 %
        at 1e-3 … 3e-3 rad), so
        for |α_axle| < 1e-3 rad it takes the tangent value; ``_tangent`` =
        −∂(F_y,left + F_y,right)/∂α at the current loads and slip ratios, by a central
        difference of ±1e-5 rad on both wheels' slip angles.
        """
        states = np.asarray(states, dtype=float)
        steer_angle = np.asarray(steer_angle, dtype=float)
        target_speed = np.asarray(target_speed, dtype=float)
        difference = 0.0 if steer_angle_difference is None else np.asarray(
            steer_angle_difference, dtype=float)  # fmt: skip
        time = np.asarray(time, dtype=float)
        bank_gravity = self.bank_lateral_gravity(time)
        if self.road_bank is None:
            rates, wheels = self._rates(
                states, steer_angle, target_speed, steer_angle_difference=difference
            )
        else:
            rates, wheels = self._rates(
                states,
                steer_angle,
                target_speed,
                bank_lateral_gravity=bank_gravity[:, None],
                steer_angle_difference=difference,
            )
        vx, vy = states[:, LONGITUDINAL_VELOCITY], states[:, LATERAL_VELOCITY]
        r = states[:, YAW_RATE]
        vx_dot, vy_dot = rates[:, LONGITUDINAL_VELOCITY], rates[:, LATERAL_VELOCITY]
        lateral_acceleration = vy_dot + vx * r
        # what the loads follow: the lateral specific force Σ F_y / M = a_y + g sin θ
        specific_force = (
            lateral_acceleration if self.road_bank is None else lateral_acceleration + bank_gravity
        )
        speed_squared = np.maximum(vx * vx + vy * vy, self.low_speed_limit**2)
        static_front, static_rear = self.static_cornering_stiffness()
        n = time.size

        columns: dict[str, np.ndarray] = {
            signal_names.TIME: np.asarray(time, dtype=float),
            signal_names.SIDESLIP: np.arctan2(vy, vx),
            signal_names.YAW_RATE: r,
            signal_names.LATERAL_ACCELERATION: lateral_acceleration,
            signal_names.SIDESLIP_RATE: (vx * vy_dot - vy * vx_dot) / speed_squared,
            signal_names.YAW_ACCELERATION: rates[:, YAW_RATE],
            signal_names.STEER_ANGLE: np.mean(wheels.steer_angle[:, :2], axis=1),
            signal_names.SPEED: vx,
            signal_names.CORNERING_STIFFNESS_FRONT: np.full(n, static_front),
            signal_names.CORNERING_STIFFNESS_REAR: np.full(n, static_rear),
            LONGITUDINAL_ACCELERATION: vx_dot - vy * r,
            POSITION_X: states[:, POSITION_X_INDEX],
            POSITION_Y: states[:, POSITION_Y_INDEX],
            YAW_ANGLE: states[:, YAW_ANGLE_INDEX],
            LATERAL_VELOCITY_COLUMN: vy,
            DRIVE_TORQUE: np.sum(wheels.drive_torque, axis=1),
            LOOP_RESIDUAL: states[:, LOAD_LATERAL_ACCELERATION] - specific_force,
        }
        utilisation = self._friction_utilisation(wheels)
        per_wheel = (
            wheels.vertical_load,
            wheels.slip_angle,
            wheels.slip_ratio,
            wheels.longitudinal_force,
            wheels.lateral_force,
            utilisation,
            states[:, WHEEL_SPEEDS],
        )
        for template, values in zip(PER_WHEEL_COLUMNS, per_wheel, strict=True):
            for i, wheel in enumerate(WHEELS):
                columns[template.format(wheel)] = values[:, i]

        tangent = self._tangent_cornering_stiffness(wheels)
        for axle, wheel_pair, secant_name, tangent_name, slip_name in (
            ("front", slice(0, 2), CORNERING_STIFFNESS_FRONT_SECANT,
             CORNERING_STIFFNESS_FRONT_TANGENT, SLIP_ANGLE_FRONT),
            ("rear", slice(2, 4), CORNERING_STIFFNESS_REAR_SECANT,
             CORNERING_STIFFNESS_REAR_TANGENT, SLIP_ANGLE_REAR),
        ):  # fmt: skip
            axle_slip = np.mean(wheels.slip_angle[:, wheel_pair], axis=1)
            axle_force = np.sum(wheels.lateral_force[:, wheel_pair], axis=1)
            axle_tangent = tangent[axle]
            small = np.abs(axle_slip) < SECANT_SLIP_ANGLE_GUARD
            safe_slip = np.where(small, 1.0, axle_slip)
            columns[slip_name] = axle_slip
            columns[secant_name] = np.where(small, axle_tangent, -axle_force / safe_slip)
            columns[tangent_name] = axle_tangent
        if self.roll_gradient is not None:
            columns[ROLL_ANGLE] = self.roll_gradient * specific_force
        if self.road_bank is not None:
            columns[ROAD_BANK_ANGLE] = np.asarray(self.road_bank.at(time), dtype=float)
        return pd.DataFrame(columns)

    def loss_of_control(self, time: float, state: np.ndarray, control: ControlInput) -> str | None:
        """Why the car at ``state`` is out of control or out of the model's range, or None.

        The first that holds of (module constants): |β| > :data:`SIDESLIP_LIMIT_DEG` (15
        deg); |r| > :data:`YAW_RATE_LIMIT` (2.5 rad/s); an axle sliding: its slip angle
        (mean of its wheels') beyond :data:`AXLE_SLIDE_LIMIT` (2) times the slip angle of
        its tyre's peak lateral force at the static wheel load (the centred curve of
        :func:`tyres.linear_range.peak_lateral_force`; past the peak more slip gives less
        force: the front sliding is terminal understeer, the rear a spin coming); a wheel's |κ|
        (body speed as the reference, (ω R_e − v_x) / max(|v_x|, v_low)) above
        :data:`WHEEL_SLIP_LIMIT` (0.5). Beyond them the quasi-static loads, the steady-state
        tyres without relaxation and the speed hold stand for no real car, and a spinning
        car soon stiffens the ODE."""
        vx, vy = float(state[LONGITUDINAL_VELOCITY]), float(state[LATERAL_VELOCITY])
        sideslip = math.degrees(math.atan2(vy, vx))
        if abs(sideslip) > SIDESLIP_LIMIT_DEG:
            return f"|sideslip| > {SIDESLIP_LIMIT_DEG:g} deg ({sideslip:.1f} deg)"
        yaw_rate = float(state[YAW_RATE])
        if abs(yaw_rate) > YAW_RATE_LIMIT:
            return f"|yaw rate| > {YAW_RATE_LIMIT:g} rad/s ({yaw_rate:.2f} rad/s)"
        if self._peak_slip_angles is not None:
            slip = self._wheel_slip_angles(vx, vy, yaw_rate, control.steer_angle)
            for axle, axle_slip, peak in (
                ("front", 0.5 * (slip[0] + slip[1]), self._peak_slip_angles[0]),
                ("rear", 0.5 * (slip[2] + slip[3]), self._peak_slip_angles[1]),
            ):
                if abs(axle_slip) > AXLE_SLIDE_LIMIT * peak:
                    return (
                        f"{axle} axle sliding: slip angle {math.degrees(axle_slip):.1f} deg, "
                        f"beyond {AXLE_SLIDE_LIMIT:g} x its tyres' peak-force slip angle "
                        f"{math.degrees(peak):.1f} deg"
                    )
        reference = max(abs(vx), self.low_speed_limit)
        for i in range(4):
            wheel_slip = (float(state[3 + i]) * self._wheel_radius - vx) / reference
            if abs(wheel_slip) > WHEEL_SLIP_LIMIT:
                kind = "spinning up" if wheel_slip > 0 else "locking"
                return (
                    f"wheel {WHEELS[i].upper()} {kind}: |slip ratio| > {WHEEL_SLIP_LIMIT:g} "
                    f"({wheel_slip:.2f})"
                )
        return None

    def _wheel_slip_angles(
        self, vx: float, vy: float, yaw_rate: float, steer_angle: float
    ) -> list[float]:
        """The four ISO slip angles [rad], FL, FR, RL, RR, at body velocities v_x, v_y [m/s]
        and yaw rate r [rad/s] with ``steer_angle`` held: the equations of :meth:`_rates`
        in plain floats (the loop asks at every sample)."""
        if self.ackermann_fraction == 0.0:
            steers = (steer_angle, steer_angle, 0.0, 0.0)
        else:
            steers = tuple(float(angle) for angle in self.wheel_steer_angles(steer_angle))
        slip = []
        for i in range(4):
            centre_vx = vx - yaw_rate * self._wheel_y_list[i]
            centre_vy = vy + yaw_rate * self._wheel_x_list[i]
            cos_steer, sin_steer = math.cos(steers[i]), math.sin(steers[i])
            wheel_vx = cos_steer * centre_vx + sin_steer * centre_vy
            wheel_vy = -sin_steer * centre_vx + cos_steer * centre_vy
            speed = abs(wheel_vx)
            v_low = self.low_speed_limit
            reference = speed if speed >= v_low else 0.5 * v_low + 0.5 * speed * speed / v_low
            slip.append(math.atan(wheel_vy / reference))
        return slip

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
    ) -> np.ndarray:
        """Wheel loads F_z [N], last axis FL, FR, RL, RR, from quasi-static load transfer at
        the body accelerations a_x, a_y [m/s^2] (module docstring, with the wheel-lift caps).
        Σ F_z = M g for any accelerations."""
        ax = np.asarray(longitudinal_acceleration, dtype=float)
        ay = np.asarray(lateral_acceleration, dtype=float)
        weight = self._weight
        # longitudinal: ΔF_z,long = M a_x h / L leaves the front axle (capped to [0, M g])
        front_axle = np.minimum(
            np.maximum(self._static_front_axle_load - self._pitch_transfer_gain * ax, 0.0),
            weight,
        )
        front_wheel = 0.5 * front_axle
        rear_wheel = 0.5 * (weight - front_axle)
        # lateral: per wheel, the right (outer in a left turn) wheel gains
        roll_moment = self._roll_moment_gain * ay
        track_f, track_r = self._track_front, self._track_rear
        front_transfer = roll_moment * self._front_roll_share / track_f
        rear_transfer = roll_moment * (1.0 - self._front_roll_share) / track_r
        # wheel lift: an axle passes the roll moment it cannot carry to the other axle
        front_capped = np.minimum(np.maximum(front_transfer, -front_wheel), front_wheel)
        rear_transfer = rear_transfer + (front_transfer - front_capped) * track_f / track_r
        rear_capped = np.minimum(np.maximum(rear_transfer, -rear_wheel), rear_wheel)
        front_transfer = front_capped + (rear_transfer - rear_capped) * track_r / track_f
        front_transfer = np.minimum(np.maximum(front_transfer, -front_wheel), front_wheel)
        return np.stack(
            [
                front_wheel - front_transfer,
                front_wheel + front_transfer,
                rear_wheel - rear_capped,
                rear_wheel + rear_capped,
            ],
            axis=-1,
        )

    def wheel_steer_angles(self, steer_angle: float | np.ndarray) -> np.ndarray:
        """Road-wheel angles [rad], last axis FL, FR, RL, RR (rears 0), for the control's
        steer angle δ. Parallel steer: both fronts at δ. With Ackermann fraction p the inner
        wheel turns more: tan δ_in,out = L tan δ / (L ∓ p (t_f/2) tan δ) (Gillespie §6)."""
        delta = np.asarray(steer_angle, dtype=float)
        if self.ackermann_fraction == 0.0:
            return delta[..., None] * _FRONT_WHEELS
        zero = np.zeros_like(delta)
        length = self.vehicle.wheelbase
        offset = self.ackermann_fraction * 0.5 * self._track_front * np.tan(delta)
        tan_delta = np.tan(delta)
        left = np.arctan2(length * tan_delta, length - offset)
        right = np.arctan2(length * tan_delta, length + offset)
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

    def _drag_force(self, speed: float | np.ndarray) -> float | np.ndarray:
        """Aerodynamic drag ½ ρ C_d A v_x |v_x| [N] (positive against forward motion)."""
        return 0.5 * self.air_density * self.drag_area * speed * np.abs(speed)

    def _rates(
        self,
        state: np.ndarray,
        steer_angle: float | np.ndarray,
        target_speed: float | np.ndarray,
        bank_lateral_gravity: float | np.ndarray = 0.0,
        steer_angle_difference: float | np.ndarray = 0.0,
    ) -> tuple[np.ndarray, WheelStates]:
        """State derivative (shape of ``state``) and the wheel quantities behind it.

        ``state`` is (13,) or (n, 13); steer_angle and target_speed are scalars or (n,);
        bank_lateral_gravity g sin θ [m/s^2] a scalar or (n, 1) (:meth:`bank_lateral_gravity`);
        steer_angle_difference (δ_FL − δ_FR [rad], half added to each front wheel) a scalar
        or (n,).
        Every per-wheel array has a last axis of 4 (FL, FR, RL, RR).
        """
        vehicle = self.vehicle
        mass = vehicle.mass
        vx = state[..., LONGITUDINAL_VELOCITY : LONGITUDINAL_VELOCITY + 1]
        vy = state[..., LATERAL_VELOCITY : LATERAL_VELOCITY + 1]
        yaw_rate = state[..., YAW_RATE : YAW_RATE + 1]
        wheel_speed = state[..., WHEEL_SPEEDS]
        yaw_angle = state[..., YAW_ANGLE_INDEX : YAW_ANGLE_INDEX + 1]
        speed_error_integral = state[..., SPEED_ERROR_INTEGRAL : SPEED_ERROR_INTEGRAL + 1]
        load_ax = state[..., LOAD_LONGITUDINAL_ACCELERATION : LOAD_LONGITUDINAL_ACCELERATION + 1]
        load_ay = state[..., LOAD_LATERAL_ACCELERATION : LOAD_LATERAL_ACCELERATION + 1]

        # wheel loads from the lagged accelerations (the algebraic loop, module docstring)
        vertical_load = self.vertical_loads(load_ax[..., 0], load_ay[..., 0])

        # wheel-centre velocity in body axes, then in wheel axes (rotated by the steer angle)
        steer = self.wheel_steer_angles(steer_angle)
        if np.any(steer_angle_difference != 0.0):
            half = 0.5 * np.asarray(steer_angle_difference, dtype=float)[..., None]
            steer = steer + half * np.array([1.0, -1.0, 0.0, 0.0])
        cos_steer, sin_steer = np.cos(steer), np.sin(steer)
        centre_vx = vx - yaw_rate * self._wheel_y
        centre_vy = vy + yaw_rate * self._wheel_x
        wheel_vx = cos_steer * centre_vx + sin_steer * centre_vy
        wheel_vy = -sin_steer * centre_vx + cos_steer * centre_vy

        # ISO slips with the regularised reference speed (module docstring)
        radius = self._wheel_radius
        reference_speed = _regularised_speed(wheel_vx, self.low_speed_limit)
        slip_angle = np.arctan(wheel_vy / reference_speed)
        slip_ratio = (wheel_speed * radius - wheel_vx) / reference_speed
        fx_wheel, fy_wheel = self.tyre_forces(vertical_load, slip_angle, slip_ratio)
        body_fx = cos_steer * fx_wheel - sin_steer * fy_wheel
        body_fy = sin_steer * fx_wheel + cos_steer * fy_wheel

        # motion resistance (zero unless configured)
        if self.drag_area > 0.0:
            drag = self._drag_force(vx)
        else:
            drag = 0.0
        if self.rolling_resistance_coefficient > 0.0:
            rolling_moment = (
                self.rolling_resistance_coefficient * vertical_load * radius
                * np.tanh(wheel_speed * radius / self.low_speed_limit)
            )  # fmt: skip
            rolling_force = np.sum(rolling_moment, axis=-1, keepdims=True) / radius
        else:
            rolling_moment = rolling_force = 0.0

        # speed hold: PI with soft saturation and back-calculation anti-windup
        gains = self.speed_hold
        speed_error = np.asarray(target_speed, dtype=float)[..., None] - vx
        command = gains.proportional * speed_error + gains.integral * speed_error_integral
        acceleration = gains.max_acceleration * np.tanh(command / gains.max_acceleration)
        integral_rate = speed_error + (acceleration - command) / gains.proportional
        axle_torque = radius * (mass * acceleration + rolling_force + drag)
        drive_torque = _REAR_DRIVE_SPLIT * axle_torque
        if self.brake_by_load:  # braking torque on all wheels, by their loads
            brake = axle_torque * vertical_load / self._weight
            drive_torque = np.where(axle_torque < 0.0, brake, drive_torque)

        # rigid body in body axes, wheels, position
        longitudinal_acceleration = (np.sum(body_fx, axis=-1, keepdims=True) - drag) / mass
        lateral_acceleration = np.sum(body_fy, axis=-1, keepdims=True) / mass
        yaw_moment = np.sum(
            self._wheel_x * body_fy - self._wheel_y * body_fx, axis=-1, keepdims=True
        )
        wheel_acceleration = (
            drive_torque - radius * fx_wheel - rolling_moment
        ) / self._wheel_inertia
        cos_yaw, sin_yaw = np.cos(yaw_angle), np.sin(yaw_angle)
        lag = self.load_transfer_time_constant
        rates = np.concatenate(
            [
                longitudinal_acceleration + vy * yaw_rate,  # v̇_x
                lateral_acceleration - bank_lateral_gravity - vx * yaw_rate,  # v̇_y
                yaw_moment / vehicle.yaw_inertia,  # ṙ
                wheel_acceleration,  # ω̇_FL..RR
                vx * cos_yaw - vy * sin_yaw,  # Ẋ
                vx * sin_yaw + vy * cos_yaw,  # Ẏ
                yaw_rate,  # ψ̇
                integral_rate,  # ż
                (longitudinal_acceleration - load_ax) / lag,  # ȧ_x,load
                (lateral_acceleration - load_ay) / lag,  # ȧ_y,load
            ],
            axis=-1,
        )
        wheels = WheelStates(
            vertical_load=vertical_load,
            steer_angle=steer,
            slip_angle=slip_angle,
            slip_ratio=slip_ratio,
            longitudinal_force=fx_wheel,
            lateral_force=fy_wheel,
            body_force_x=body_fx,
            body_force_y=body_fy,
            drive_torque=drive_torque,
        )
        return rates, wheels

    def _friction_utilisation(self, wheels: WheelStates) -> np.ndarray:
        """√(F_x² + F_y²) / (μ_peak F_z) per wheel (see :meth:`truth`)."""
        load = wheels.vertical_load
        peak = np.concatenate(
            [
                _peak_friction(self.tyre_front, load[..., :2]),
                _peak_friction(self.tyre_rear, load[..., 2:]),
            ],
            axis=-1,
        )
        force = np.hypot(wheels.longitudinal_force, wheels.lateral_force)
        capacity = peak * load
        lifted = load <= 0.0
        return np.where(lifted, 0.0, force / np.where(lifted, 1.0, capacity))

    def _tangent_cornering_stiffness(self, wheels: WheelStates) -> dict[str, np.ndarray]:
        """−∂(F_y,left + F_y,right)/∂α per axle [N/rad], central difference on the tyres."""
        step = TANGENT_SLIP_ANGLE_STEP
        _, fy_plus = self.tyre_forces(
            wheels.vertical_load, wheels.slip_angle + step, wheels.slip_ratio
        )
        _, fy_minus = self.tyre_forces(
            wheels.vertical_load, wheels.slip_angle - step, wheels.slip_ratio
        )
        slope = -(fy_plus - fy_minus) / (2.0 * step)
        return {
            "front": np.sum(slope[..., :2], axis=-1),
            "rear": np.sum(slope[..., 2:], axis=-1),
        }


def _regularised_speed(longitudinal_speed: np.ndarray, low_speed_limit: float) -> np.ndarray:
    """The slips' reference speed V_ref [m/s] (module docstring): |V_x| at and above v_low;
    below, v_low/2 + V_x²/(2 v_low), which meets |V_x| with the same slope at v_low."""
    speed = np.abs(longitudinal_speed)
    blended = 0.5 * low_speed_limit + 0.5 * speed * speed / low_speed_limit
    return np.where(speed >= low_speed_limit, speed, blended)


def _peak_friction(tyre: TyreModel, vertical_load: np.ndarray) -> np.ndarray:
    """μ_peak [-] of a tyre at the loads: Magic Formula μ_y = D_y / F_z (Pacejka 4.E23),
    else the tyre's ``friction_coefficient`` attribute (Dugoff), else NaN (no peak)."""
    if hasattr(tyre, "lateral_factors"):
        peak_force = tyre.lateral_factors(vertical_load).peak_factor
        return np.where(vertical_load > 0.0, peak_force / np.maximum(vertical_load, 1e-12), 0.0)
    coefficient = getattr(tyre, "friction_coefficient", None)
    if coefficient is not None:
        return np.broadcast_to(np.asarray(coefficient, dtype=float), vertical_load.shape)
    return np.full(vertical_load.shape, np.nan)


def _checked_road_friction(road_friction: object, model_name: str) -> float:
    """``road_friction`` as a float, or ConfigError unless it is a finite number > 0."""
    if (
        isinstance(road_friction, bool)
        or not isinstance(road_friction, (int, float))
        or not (math.isfinite(road_friction) and road_friction > 0.0)
    ):
        raise ConfigError(
            f"{model_name}: road_friction = {road_friction!r}: expected a finite number > 0 "
            "(1 = the tyre files' grip)"
        )
    return float(road_friction)


def _on_road(tyre: TyreModel, road_friction: float, label: str) -> TyreModel:
    """The tyre on a road of relative friction ``road_friction``: a Magic Formula tyre with
    LMUX and LMUY scaled (:meth:`~tyres.magic_formula.MagicFormulaTyre.with_friction_scaling`);
    ConfigError for another tyre model, whose friction this model cannot scale."""
    scale = getattr(tyre, "with_friction_scaling", None)
    if scale is None:
        raise ConfigError(
            f"{label} = {tyre!r}: road_friction = {road_friction:g} needs a tyre with "
            "with_friction_scaling (tyres.magic_formula.MagicFormulaTyre)"
        )
    return scale(road_friction)
