"""The 7-DOF two-track truth's parameters: the speed-hold gains, the solver, and the
parameter record its right-hand side reads (:mod:`truthsim.models.two_track_equations`,
Python and compiled), built from the vehicle and the model's options (the symbols of the
:mod:`truthsim.models.two_track` module docstring).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from truthsim.core.checks import positive
from truthsim.errors import ConfigError
from truthsim.models.base import SolverSettings, TruthModel
from truthsim.vehicle import GRAVITY
from tyres.base import TyreModel

# state layout (0-based): the module docstring of truthsim.models.two_track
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

#: the parameter record's fields, SI units (:attr:`TwoTrackModel.parameters`, and the compiled
#: record :data:`truthsim.models.two_track_kernel.VEHICLE_DTYPE` in this order)
PARAMETER_FIELDS = (
    "mass",  # M [kg]
    "yaw_inertia",  # I_z [kg m^2]
    "wheelbase",  # L [m]
    "cg_to_front_axle",  # a [m]
    "cg_to_rear_axle",  # b [m]
    "track_front",  # t_f [m]
    "track_rear",  # t_r [m]
    "wheel_radius",  # R_e [m]
    "wheel_inertia_front",  # I_w of one front wheel [kg m^2]
    "wheel_inertia_rear",  # I_w of one rear wheel [kg m^2]
    "weight",  # M g [N]
    "static_front_axle_load",  # [N]
    "pitch_transfer_gain",  # M h / L [N per m/s^2]
    "roll_moment_gain",  # M h [N m per m/s^2]
    "front_roll_share",  # s_f [-]
    "low_speed_limit",  # v_low [m/s]
    "load_transfer_time_constant",  # τ [s]
    "speed_hold_proportional",  # k_p [1/s]
    "speed_hold_integral",  # k_i [1/s^2]
    "speed_hold_max_acceleration",  # a_max [m/s^2]
    "rolling_resistance_coefficient",  # f_r [-]
    "drag_area",  # C_d A [m^2]
    "air_density",  # ρ [kg/m^3]
    "ackermann_fraction",  # p [-]
    "brake_by_load",  # 1: a braking (negative) torque split by the wheel loads, 0: rear
    "downforce_gain",  # ½ ρ C_z A [N s^2/m^2]: aerodynamic downforce per v_x² (0: none)
    "downforce_front_share",  # s_aero [-]: the front axle's share of the downforce
)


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


#: the default gains (k_p = k_i = 4, a_max = 3 m/s^2)
DEFAULT_SPEED_HOLD = SpeedHoldGains()


def parameter_values(model: TruthModel) -> dict[str, float]:
    """The parameter record of ``model`` (a TwoTrackModel) as {name: float}, names
    :data:`PARAMETER_FIELDS`:
    from its vehicle (with the ``two_track`` section) and its options."""
    vehicle = model.vehicle
    data = vehicle.require_two_track()
    front_axle_load, _ = vehicle.static_axle_loads()
    values = {
        "mass": vehicle.mass,
        # the truth's own yaw inertia when the two_track section gives one (a twin's)
        "yaw_inertia": vehicle.yaw_inertia if data.yaw_inertia is None else data.yaw_inertia,
        "wheelbase": vehicle.wheelbase,
        "cg_to_front_axle": vehicle.cg_to_front_axle,
        "cg_to_rear_axle": vehicle.cg_to_rear_axle,
        "track_front": data.track_front,
        "track_rear": data.track_rear,
        "wheel_radius": data.wheel_radius,
        "wheel_inertia_front": data.wheel_inertia_front,
        "wheel_inertia_rear": data.wheel_inertia_rear,
        "weight": vehicle.mass * GRAVITY,
        "static_front_axle_load": front_axle_load,
        # load transfer per unit acceleration [N per m/s^2] (module docstring of two_track)
        "pitch_transfer_gain": vehicle.mass * data.cg_height / vehicle.wheelbase,
        "roll_moment_gain": vehicle.mass * data.cg_height,
        "front_roll_share": data.roll_stiffness_front_share,
        "low_speed_limit": model.low_speed_limit,
        "load_transfer_time_constant": model.load_transfer_time_constant,
        "speed_hold_proportional": model.speed_hold.proportional,
        "speed_hold_integral": model.speed_hold.integral,
        "speed_hold_max_acceleration": model.speed_hold.max_acceleration,
        "rolling_resistance_coefficient": model.rolling_resistance_coefficient,
        "drag_area": model.drag_area,
        "air_density": model.air_density,
        "ackermann_fraction": model.ackermann_fraction,
        "brake_by_load": 1.0 if model.brake_by_load else 0.0,
        "downforce_gain": 0.5 * model.air_density * data.downforce_area,
        "downforce_front_share": data.downforce_front_share,
    }
    return {name: float(values[name]) for name in PARAMETER_FIELDS}


def tyre_on_road(tyre: TyreModel, road_friction: float, label: str) -> TyreModel:
    """The tyre on a road of relative friction ``road_friction``
    (:meth:`tyres.base.TyreModel.with_friction_scaling`; a Magic Formula tyre scales LMUX and
    LMUY); ConfigError for a tyre that cannot scale its friction (``scales_friction``)."""
    if not tyre.scales_friction:
        raise ConfigError(
            f"{label} = {tyre!r}: road_friction = {road_friction:g} needs a tyre that can scale "
            "its friction (scales_friction: tyres.magic_formula.MagicFormulaTyre)"
        )
    return tyre.with_friction_scaling(road_friction)
