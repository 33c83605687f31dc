"""Compiled right-hand side of the 7-DOF two-track truth (docs/models/truth-models.md).

The same equations as :meth:`truthsim.models.two_track.TwoTrackModel._rates` — which stays the
reference, and the tests compare the two to 1e-12 — written for one state vector with
plain floats so that numba compiles them (``@njit(cache=True)``, no fastmath): quasi-static
loads from the lagged accelerations with the wheel-lift caps, parallel or Ackermann steer,
regularised ISO slips, the four Magic Formula tyres (combined slip; right-hand tyres the
mirrored left-hand one) from :mod:`tyres.magic_formula_kernel`, motion resistance when
configured, aerodynamic downforce when configured, the speed-hold PI controller, and the
rigid-body, wheel-spin, position and filter equations. The equations, symbols and units are
those of the :mod:`truthsim.models.two_track` module docstring (Gillespie, *Fundamentals of
Vehicle Dynamics*, ch. 2, 6, 7; Pacejka, *Tyre and Vehicle Dynamics*, §1.3).

The model's numbers come from the :class:`~truthsim.models.two_track.TwoTrackModel` itself
(its ``kernel_record()``, the record it declares) and the tyre coefficients from its two
:class:`~tyres.magic_formula.MagicFormulaTyre` objects (:func:`coefficient_record`), so
each number has one home. The kernel needs Magic Formula tyres; for any other
:class:`~tyres.base.TyreModel` the model keeps its numpy right-hand side.

State layout: as :mod:`truthsim.models.two_track` (13 states).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numba import njit

from tyres.magic_formula import MagicFormulaTyre
from tyres.magic_formula_kernel import coefficient_record, magic_formula_forces

N_STATES = 13

#: every number of the model the right-hand side needs (SI units as in TwoTrackModel)
VEHICLE_DTYPE = np.dtype(
    [
        (name, np.float64)
        for name in (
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
            "downforce_gain",  # ½ ρ C_z A [N s^2/m^2]: aerodynamic downforce per v_x²
            "downforce_front_share",  # s_aero [-]: the front axle's share of the downforce
        )
    ]
)


class CompiledTruthModel(Protocol):
    """What the kernel reads of a truth model (:class:`truthsim.models.two_track.TwoTrackModel`
    declares it): its numbers as a :data:`VEHICLE_DTYPE` record and its two tyres."""

    tyre_front: MagicFormulaTyre
    tyre_rear: MagicFormulaTyre

    def kernel_record(self) -> np.ndarray: ...

    def has_compiled_rates(self) -> bool: ...


@dataclass(frozen=True)
class TwoTrackKernel:
    """The compiled right-hand side bound to one model's numbers.

    vehicle: the model's ``kernel_record()``; tyre_front, tyre_rear:
    :func:`~tyres.magic_formula_kernel.coefficient_record` of its two tyres.
    """

    vehicle: np.ndarray
    tyre_front: np.ndarray
    tyre_rear: np.ndarray

    @classmethod
    def of(cls, model: CompiledTruthModel) -> TwoTrackKernel:
        """The kernel of ``model`` (whose tyres must be Magic Formula tyres)."""
        if not model.has_compiled_rates():
            raise TypeError(
                f"the compiled two-track right-hand side needs MagicFormulaTyre tyres, got "
                f"{model.tyre_front!r} and {model.tyre_rear!r}"
            )
        return cls(
            model.kernel_record(),
            coefficient_record(model.tyre_front),
            coefficient_record(model.tyre_rear),
        )

    def rates(
        self,
        state: np.ndarray,
        steer_angle: float,
        target_speed: float,
        bank_lateral_gravity: float = 0.0,
        steer_angle_difference: float = 0.0,
    ) -> np.ndarray:
        """dx/dt (13,) of one state (13,); steer_angle [rad], target_speed [m/s],
        bank_lateral_gravity g sin θ [m/s^2] of the road's bank (0: flat),
        steer_angle_difference δ_FL − δ_FR [rad] added to the steer geometry's."""
        return two_track_rates(
            state, float(steer_angle), float(target_speed), self.vehicle, self.tyre_front,
            self.tyre_rear, float(steer_angle_difference), float(bank_lateral_gravity),
        )  # fmt: skip

    def rates_many(
        self,
        states: np.ndarray,
        steer_angles: np.ndarray,
        target_speeds: np.ndarray,
        bank_lateral_gravity: float = 0.0,
    ) -> np.ndarray:
        """dx/dt (n, 13) of n states (n, 13), each with its own steer angle [rad] and
        target speed [m/s] (n,), all on a road of bank_lateral_gravity g sin θ [m/s^2]."""
        return two_track_rates_many(
            np.asarray(states, dtype=float), np.asarray(steer_angles, dtype=float),
            np.asarray(target_speeds, dtype=float), self.vehicle, self.tyre_front,
            self.tyre_rear, float(bank_lateral_gravity),
        )  # fmt: skip


@njit(cache=True)
def _clip(value, low, high):
    """min(max(value, low), high), as numpy's minimum(maximum(…)) (a NaN stays NaN)."""
    if value < low:
        value = low
    if value > high:
        value = high
    return value


@njit(cache=True)
def _rates_into(
    out, state, steer_angle, target_speed, p, tyre_front, tyre_rear, difference, bank_gravity
):
    """Write dx/dt of ``state`` into ``out`` (both (13,)); p: a VEHICLE_DTYPE record,
    tyre_front/tyre_rear: COEFFICIENT_DTYPE records; difference: δ_FL − δ_FR [rad] added
    to the steer geometry's (half to each front wheel); bank_gravity: g sin θ [m/s^2] of the
    road's bank. Equations: truthsim.models.two_track."""
    vx = state[0]
    vy = state[1]
    yaw_rate = state[2]
    yaw_angle = state[9]
    speed_error_integral = state[10]
    load_ax = state[11]
    load_ay = state[12]
    radius = p.wheel_radius
    mass = p.mass

    # wheel loads from the lagged accelerations, with the wheel-lift caps
    weight = p.weight
    static_front = p.static_front_axle_load
    if p.downforce_gain > 0.0:  # aerodynamic downforce on the axles (two_track module docstring)
        downforce = p.downforce_gain * vx * vx
        weight = weight + downforce
        static_front = static_front + p.downforce_front_share * downforce
    front_axle = _clip(static_front - p.pitch_transfer_gain * load_ax, 0.0, weight)
    front_wheel = 0.5 * front_axle
    rear_wheel = 0.5 * (weight - front_axle)
    roll_moment = p.roll_moment_gain * load_ay
    track_f = p.track_front
    track_r = p.track_rear
    front_transfer = roll_moment * p.front_roll_share / track_f
    rear_transfer = roll_moment * (1.0 - p.front_roll_share) / track_r
    front_capped = _clip(front_transfer, -front_wheel, front_wheel)
    rear_transfer = rear_transfer + (front_transfer - front_capped) * track_f / track_r
    rear_capped = _clip(rear_transfer, -rear_wheel, rear_wheel)
    front_transfer = front_capped + (rear_transfer - rear_capped) * track_r / track_f
    front_transfer = _clip(front_transfer, -front_wheel, front_wheel)
    loads = (
        front_wheel - front_transfer,
        front_wheel + front_transfer,
        rear_wheel - rear_capped,
        rear_wheel + rear_capped,
    )

    # road-wheel angles: parallel steer, or Ackermann (Gillespie §6)
    if p.ackermann_fraction == 0.0:
        steer_left = steer_angle
        steer_right = steer_angle
    else:
        length = p.wheelbase
        offset = p.ackermann_fraction * 0.5 * track_f * math.tan(steer_angle)
        tan_delta = math.tan(steer_angle)
        steer_left = math.atan2(length * tan_delta, length - offset)
        steer_right = math.atan2(length * tan_delta, length + offset)
    if difference != 0.0:
        steer_left += 0.5 * difference
        steer_right -= 0.5 * difference
    steers = (steer_left, steer_right, 0.0, 0.0)
    wheel_x = (p.cg_to_front_axle, p.cg_to_front_axle, -p.cg_to_rear_axle, -p.cg_to_rear_axle)
    wheel_y = (0.5 * track_f, -0.5 * track_f, 0.5 * track_r, -0.5 * track_r)
    inertia = (
        p.wheel_inertia_front,
        p.wheel_inertia_front,
        p.wheel_inertia_rear,
        p.wheel_inertia_rear,
    )

    # motion resistance (zero unless configured)
    if p.drag_area > 0.0:
        drag = 0.5 * p.air_density * p.drag_area * vx * abs(vx)
    else:
        drag = 0.0
    v_low = p.low_speed_limit
    rolling_moment = np.zeros(4)
    rolling_force = 0.0
    if p.rolling_resistance_coefficient > 0.0:
        total = 0.0
        for i in range(4):
            rolling_moment[i] = (
                p.rolling_resistance_coefficient * loads[i] * radius
                * math.tanh(state[3 + i] * radius / v_low)
            )  # fmt: skip
            total += rolling_moment[i]
        rolling_force = total / radius

    # speed hold: PI with soft saturation and back-calculation anti-windup
    k_p = p.speed_hold_proportional
    a_max = p.speed_hold_max_acceleration
    speed_error = target_speed - vx
    command = k_p * speed_error + p.speed_hold_integral * speed_error_integral
    acceleration = a_max * math.tanh(command / a_max)
    integral_rate = speed_error + (acceleration - command) / k_p
    axle_torque = radius * (mass * acceleration + rolling_force + drag)

    # per wheel: slips, tyre forces, body forces, spin acceleration
    sum_fx = 0.0
    sum_fy = 0.0
    yaw_moment = 0.0
    for i in range(4):
        cos_steer = math.cos(steers[i])
        sin_steer = math.sin(steers[i])
        centre_vx = vx - yaw_rate * wheel_y[i]
        centre_vy = vy + yaw_rate * wheel_x[i]
        wheel_vx = cos_steer * centre_vx + sin_steer * centre_vy
        wheel_vy = -sin_steer * centre_vx + cos_steer * centre_vy
        speed = abs(wheel_vx)  # regularised reference speed V_ref
        if speed >= v_low:
            reference_speed = speed
        else:
            reference_speed = 0.5 * v_low + 0.5 * speed * speed / v_low
        slip_angle = math.atan(wheel_vy / reference_speed)
        slip_ratio = (state[3 + i] * radius - wheel_vx) / reference_speed
        if i % 2 == 0:  # left-hand tyre: the file's tyre
            tyre = tyre_front if i < 2 else tyre_rear
            fx, fy = magic_formula_forces(tyre, loads[i], slip_angle, slip_ratio, 0.0)
        else:  # right-hand tyre: mirrored, F_y,right(α, κ) = −F_y,file(−α, κ)
            tyre = tyre_front if i < 2 else tyre_rear
            fx, fy = magic_formula_forces(tyre, loads[i], -slip_angle, slip_ratio, 0.0)
            fy = -fy
        body_fx = cos_steer * fx - sin_steer * fy
        body_fy = sin_steer * fx + cos_steer * fy
        sum_fx += body_fx
        sum_fy += body_fy
        yaw_moment += wheel_x[i] * body_fy - wheel_y[i] * body_fx
        if axle_torque < 0.0 and p.brake_by_load > 0.0:  # braking, split by the wheel loads
            drive_torque = axle_torque * loads[i] / weight
        else:  # rear-wheel drive, equal split
            drive_torque = 0.5 * axle_torque if i >= 2 else 0.0
        out[3 + i] = (drive_torque - radius * fx - rolling_moment[i]) / inertia[i]

    # rigid body in body axes, position, controller, load filters
    longitudinal_acceleration = (sum_fx - drag) / mass
    lateral_acceleration = sum_fy / mass
    lag = p.load_transfer_time_constant
    out[0] = longitudinal_acceleration + vy * yaw_rate  # v̇_x
    out[1] = lateral_acceleration - bank_gravity - vx * yaw_rate  # v̇_y
    out[2] = yaw_moment / p.yaw_inertia  # ṙ
    out[7] = vx * math.cos(yaw_angle) - vy * math.sin(yaw_angle)  # Ẋ
    out[8] = vx * math.sin(yaw_angle) + vy * math.cos(yaw_angle)  # Ẏ
    out[9] = yaw_rate  # ψ̇
    out[10] = integral_rate  # ż
    out[11] = (longitudinal_acceleration - load_ax) / lag  # ȧ_x,load
    out[12] = (lateral_acceleration - load_ay) / lag  # ȧ_y,load


@njit(cache=True)
def two_track_rates(
    state, steer_angle, target_speed, vehicle, tyre_front, tyre_rear, difference, bank_gravity
):
    """dx/dt (13,) of one state (13,): vehicle a VEHICLE_DTYPE record array, tyre_front and
    tyre_rear COEFFICIENT_DTYPE record arrays (one element each); difference δ_FL − δ_FR
    [rad]; bank_gravity g sin θ [m/s^2]."""
    out = np.empty(N_STATES)
    _rates_into(
        out, state, steer_angle, target_speed, vehicle[0], tyre_front[0], tyre_rear[0],
        difference, bank_gravity,
    )  # fmt: skip
    return out


@njit(cache=True)
def two_track_rates_many(
    states, steer_angles, target_speeds, vehicle, tyre_front, tyre_rear, bank_gravity
):
    """dx/dt (n, 13) of n states (n, 13) with their own controls (n,) each, one road bank
    (bank_gravity g sin θ [m/s^2])."""
    n = states.shape[0]
    out = np.empty((n, N_STATES))
    p = vehicle[0]
    front = tyre_front[0]
    rear = tyre_rear[0]
    for k in range(n):
        _rates_into(
            out[k], states[k], steer_angles[k], target_speeds[k], p, front, rear, 0.0, bank_gravity
        )
    return out


@njit(cache=True)
def integrate_held_controls(
    state, steer_angles, steer_differences, target_speeds, sample_interval, substeps,
    vehicle, tyre_front, tyre_rear,
):  # fmt: skip
    """States (n, 13) at n samples ``sample_interval`` [s] apart from ``state`` (13,) at the
    first, and their rates dx/dt (n, 13) with the sample's controls (right-continuous, as
    the truth frame's), each sample's controls (road-wheel angle, δ_FL − δ_FR [rad],
    target speed [m/s]) held over its interval, by the classical fixed-step Runge-Kutta
    method (RK4) with ``substeps`` steps per interval. The calibration's fast path
    (:mod:`truthsim.twin.calibrate`): no error control; the step must stay inside RK4's
    stability region for the wheel-spin modes (|h λ| < 2.78; λ to about −500 1/s at
    20 m/s, so h ≤ 2.5 ms). Rows after a non-finite state are NaN."""
    n = steer_angles.shape[0]
    states = np.full((n, N_STATES), np.nan)
    rates = np.full((n, N_STATES), np.nan)
    x = state.copy()
    h = sample_interval / substeps
    p = vehicle[0]
    front = tyre_front[0]
    rear = tyre_rear[0]
    k1 = np.empty(N_STATES)
    k2 = np.empty(N_STATES)
    k3 = np.empty(N_STATES)
    k4 = np.empty(N_STATES)
    stage = np.empty(N_STATES)
    for k in range(n):
        states[k] = x
        steer = steer_angles[k]
        difference = steer_differences[k]
        target = target_speeds[k]
        _rates_into(k1, x, steer, target, p, front, rear, difference, 0.0)
        rates[k] = k1
        if k == n - 1:
            break
        for step in range(substeps):
            if step > 0:
                _rates_into(k1, x, steer, target, p, front, rear, difference, 0.0)
            for j in range(N_STATES):
                stage[j] = x[j] + 0.5 * h * k1[j]
            _rates_into(k2, stage, steer, target, p, front, rear, difference, 0.0)
            for j in range(N_STATES):
                stage[j] = x[j] + 0.5 * h * k2[j]
            _rates_into(k3, stage, steer, target, p, front, rear, difference, 0.0)
            for j in range(N_STATES):
                stage[j] = x[j] + h * k3[j]
            _rates_into(k4, stage, steer, target, p, front, rear, difference, 0.0)
            for j in range(N_STATES):
                x[j] += h * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]) / 6.0
        finite = True
        for j in range(N_STATES):
            if not math.isfinite(x[j]):
                finite = False
        if not finite:
            break
    return states, rates
