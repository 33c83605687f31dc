"""Compiled right-hand side of the 7-DOF two-track truth (docs/models/truth-models.md).

The equations are written once, in :mod:`truthsim.models.two_track_equations` (and the tyre's
in :mod:`tyres.magic_formula_equations`); :class:`~truthsim.models.two_track.TwoTrackModel`
calls them on numpy arrays for its reference right-hand side and its truth frame. This module
registers them with numba (``register_jitable``) and compiles them, one wheel at a time on
plain floats (``@njit(cache=True)``, no fastmath), into the right-hand side for one state
(:func:`two_track_rates`), many (:func:`two_track_rates_many`), the calibration's fixed-step
integration (:func:`integrate_held_controls`) and the loss-of-control monitor's axle slip
angles (:func:`axle_slip_angles`). The right-hand tyres are the mirrored left-hand one.

A model declares this kernel (``TwoTrackModel.compiled_rates = TwoTrackKernel``) and hands it
its public parameter record, ``kernel_parameters()`` (:data:`VEHICLE_DTYPE`), and its two
Magic Formula tyres' (:func:`~tyres.magic_formula_kernel.coefficient_record`). The kernel
needs Magic Formula tyres; for any other :class:`~tyres.base.TyreModel` the model keeps its
numpy right-hand side (the same equations, the tyre model's own forces).

State layout: as :mod:`truthsim.models.two_track` (13 states).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

import numpy as np
from numba import njit
from numba.extending import overload, register_jitable

from observers.kernels.cycle import drop_stale_cache
from truthsim.models import two_track_equations as equations
from truthsim.models.two_track_parameters import PARAMETER_FIELDS
from tyres import magic_formula_equations as magic_formula
from tyres import magic_formula_kernel
from tyres.magic_formula import MagicFormulaTyre
from tyres.magic_formula_kernel import coefficient_record

N_STATES = 13

#: the model's parameter record for compiled code: the fields of
#: :data:`truthsim.models.two_track_parameters.PARAMETER_FIELDS`, every one a float64
VEHICLE_DTYPE = np.dtype([(name, np.float64) for name in PARAMETER_FIELDS])

for _function in (
    equations.clip,
    equations.downforce,
    equations.total_vertical_load,
    equations.wheel_loads,
    equations.road_wheel_angles,
    equations.regularised_speed,
    equations.wheel_slips,
    equations.body_forces,
    equations.rolling_resistance_moment,
    equations.drag_force,
    equations.axle_torque,
    equations.speed_hold,
    equations.drive_torque,
    equations.yaw_moment,
    equations.wheel_spin_acceleration,
    equations.body_rates,
):
    register_jitable(_function)


@overload(equations.select)
def _select(condition, if_true, if_false):  # noqa: ANN001, ANN202 - numba's overload protocol
    """equations.select on floats: an if-else (numpy's where on arrays in Python)."""

    def implementation(condition, if_true, if_false):  # noqa: ANN001, ANN202
        return if_true if condition else if_false

    return implementation


class CompiledTruthModel(Protocol):
    """What the kernel reads of a truth model (:class:`truthsim.models.two_track.TwoTrackModel`
    declares it): its parameter record as a :data:`VEHICLE_DTYPE` record array
    (``kernel_parameters()``) and its two tyres' parameter records."""

    tyre_front: MagicFormulaTyre
    tyre_rear: MagicFormulaTyre

    def kernel_parameters(self) -> np.ndarray: ...

    def has_compiled_rates(self) -> bool: ...


@dataclass(frozen=True)
class TwoTrackKernel:
    """The compiled right-hand side bound to one model's numbers.

    vehicle: the model's ``kernel_parameters()``; tyre_front, tyre_rear:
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
            model.kernel_parameters(),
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
        lateral_force_disturbance: float = 0.0,
        yaw_moment_disturbance: float = 0.0,
    ) -> np.ndarray:
        """dx/dt (13,) of one state (13,); steer_angle [rad], target_speed [m/s],
        bank_lateral_gravity g sin θ [m/s^2] of the road's bank (0: flat),
        steer_angle_difference δ_FL − δ_FR [rad] added to the steer geometry's,
        lateral_force_disturbance F_d [N] at the CG and yaw_moment_disturbance M_d [N m]
        (:func:`~truthsim.models.two_track_equations.body_rates`)."""
        return two_track_rates(
            state, float(steer_angle), float(target_speed), self.vehicle, self.tyre_front,
            self.tyre_rear, float(steer_angle_difference), float(bank_lateral_gravity),
            float(lateral_force_disturbance), float(yaw_moment_disturbance),
        )  # fmt: skip

    def rates_many(
        self,
        states: np.ndarray,
        steer_angles: np.ndarray,
        target_speeds: np.ndarray,
        bank_lateral_gravity: float = 0.0,
        lateral_force_disturbances: np.ndarray | None = None,
        yaw_moment_disturbances: np.ndarray | None = None,
    ) -> np.ndarray:
        """dx/dt (n, 13) of n states (n, 13), each with its own steer angle [rad] and
        target speed [m/s] (n,), all on a road of bank_lateral_gravity g sin θ [m/s^2];
        lateral_force_disturbances F_d [N] and yaw_moment_disturbances M_d [N m] (n,) each
        run's body disturbance (None: zeros)."""
        n = np.shape(states)[0]
        force = np.zeros(n) if lateral_force_disturbances is None else lateral_force_disturbances
        moment = np.zeros(n) if yaw_moment_disturbances is None else yaw_moment_disturbances
        return two_track_rates_many(
            np.asarray(states, dtype=float), np.asarray(steer_angles, dtype=float),
            np.asarray(target_speeds, dtype=float), self.vehicle, self.tyre_front,
            self.tyre_rear, float(bank_lateral_gravity), np.asarray(force, dtype=float),
            np.asarray(moment, dtype=float),
        )  # fmt: skip


@njit(cache=True)
def _rates_into(
    out, state, steer_angle, target_speed, p, tyre_front, tyre_rear, difference, bank_gravity,
    lateral_force, moment,
):  # fmt: skip
    """Write dx/dt of ``state`` into ``out`` (both (13,)); p: a VEHICLE_DTYPE record,
    tyre_front/tyre_rear: COEFFICIENT_DTYPE records; difference: δ_FL − δ_FR [rad] added
    to the steer geometry's (half to each front wheel); bank_gravity: g sin θ [m/s^2] of the
    road's bank; lateral_force F_d [N] at the CG, moment M_d [N m]: the body disturbance
    (:func:`~truthsim.models.two_track_equations.body_rates`). The equations:
    :mod:`truthsim.models.two_track_equations`, wheel by wheel."""
    vx = state[0]
    vy = state[1]
    yaw_rate = state[2]
    loads = equations.wheel_loads(p, state[11], state[12], vx)
    total_load = equations.total_vertical_load(p, vx)
    steer_left, steer_right = equations.road_wheel_angles(p, steer_angle)
    if difference != 0.0:
        steer_left += 0.5 * difference
        steer_right -= 0.5 * difference
    steers = (steer_left, steer_right, 0.0, 0.0)
    wheel_x = (p.cg_to_front_axle, p.cg_to_front_axle, -p.cg_to_rear_axle, -p.cg_to_rear_axle)
    wheel_y = (0.5 * p.track_front, -0.5 * p.track_front, 0.5 * p.track_rear, -0.5 * p.track_rear)
    inertia = (
        p.wheel_inertia_front, p.wheel_inertia_front, p.wheel_inertia_rear, p.wheel_inertia_rear
    )  # fmt: skip
    drive_share = (0.0, 0.0, 0.5, 0.5)  # rear-wheel drive, split equally

    drag = equations.drag_force(p, vx)
    rolling_moment = np.zeros(4)
    rolling_force = 0.0
    if p.rolling_resistance_coefficient > 0.0:
        total = 0.0
        for i in range(4):
            rolling_moment[i] = equations.rolling_resistance_moment(p, loads[i], state[3 + i])
            total += rolling_moment[i]
        rolling_force = total / p.wheel_radius
    acceleration, integral_rate = equations.speed_hold(p, target_speed, vx, state[10])
    torque = equations.axle_torque(p, acceleration, rolling_force, drag)

    sum_fx = 0.0
    sum_fy = 0.0
    yaw_moment = 0.0
    for i in range(4):
        cos_steer, sin_steer, slip_angle, slip_ratio = equations.wheel_slips(
            vx, vy, yaw_rate, state[3 + i], steers[i], wheel_x[i], wheel_y[i], p.wheel_radius,
            p.low_speed_limit,
        )  # fmt: skip
        tyre = tyre_front if i < 2 else tyre_rear
        if i % 2 == 0:  # left-hand tyre: the file's tyre
            fx, fy = magic_formula.forces(tyre, loads[i], slip_angle, slip_ratio, 0.0)
        else:  # right-hand tyre: mirrored, F_y,right(α, κ) = −F_y,file(−α, κ)
            fx, fy = magic_formula.forces(tyre, loads[i], -slip_angle, slip_ratio, 0.0)
            fy = -fy
        body_fx, body_fy = equations.body_forces(cos_steer, sin_steer, fx, fy)
        sum_fx += body_fx
        sum_fy += body_fy
        yaw_moment += equations.yaw_moment(wheel_x[i], wheel_y[i], body_fx, body_fy)
        wheel_torque = equations.drive_torque(p, torque, loads[i], drive_share[i], total_load)
        out[3 + i] = equations.wheel_spin_acceleration(
            p, wheel_torque, fx, rolling_moment[i], inertia[i]
        )
    rates = equations.body_rates(
        p, sum_fx, sum_fy, yaw_moment, drag, vx, vy, yaw_rate, state[9], integral_rate,
        state[11], state[12], bank_gravity, lateral_force, moment,
    )  # fmt: skip
    out[0] = rates[0]
    out[1] = rates[1]
    out[2] = rates[2]
    for j in range(6):
        out[7 + j] = rates[3 + j]


@njit(cache=True)
def axle_slip_angles(vx, vy, yaw_rate, steer_angle, vehicle):
    """(front, rear) axle slip angles [rad], each the mean of its two wheels' ISO slip
    angles, at body velocities v_x, v_y [m/s] and yaw rate r [rad/s] with ``steer_angle``
    [rad] held (the loss-of-control monitor's; the slips of :func:`_rates_into`)."""
    p = vehicle[0]
    steer_left, steer_right = equations.road_wheel_angles(p, steer_angle)
    steers = (steer_left, steer_right, 0.0, 0.0)
    wheel_x = (p.cg_to_front_axle, p.cg_to_front_axle, -p.cg_to_rear_axle, -p.cg_to_rear_axle)
    wheel_y = (0.5 * p.track_front, -0.5 * p.track_front, 0.5 * p.track_rear, -0.5 * p.track_rear)
    slip = np.empty(4)
    for i in range(4):
        slip[i] = equations.wheel_slips(
            vx, vy, yaw_rate, 0.0, steers[i], wheel_x[i], wheel_y[i], p.wheel_radius,
            p.low_speed_limit,
        )[2]  # fmt: skip
    return 0.5 * (slip[0] + slip[1]), 0.5 * (slip[2] + slip[3])


@njit(cache=True)
def two_track_rates(
    state, steer_angle, target_speed, vehicle, tyre_front, tyre_rear, difference, bank_gravity,
    lateral_force, moment,
):  # fmt: skip
    """dx/dt (13,) of one state (13,): vehicle a VEHICLE_DTYPE record array, tyre_front and
    tyre_rear COEFFICIENT_DTYPE record arrays (one element each); difference δ_FL − δ_FR
    [rad]; bank_gravity g sin θ [m/s^2]; lateral_force F_d [N], moment M_d [N m] (the body
    disturbance)."""
    out = np.empty(N_STATES)
    _rates_into(
        out, state, steer_angle, target_speed, vehicle[0], tyre_front[0], tyre_rear[0],
        difference, bank_gravity, lateral_force, moment,
    )  # fmt: skip
    return out


@njit(cache=True)
def two_track_rates_many(
    states, steer_angles, target_speeds, vehicle, tyre_front, tyre_rear, bank_gravity,
    lateral_forces, moments,
):  # fmt: skip
    """dx/dt (n, 13) of n states (n, 13) with their own controls (n,) each, one road bank
    (bank_gravity g sin θ [m/s^2]); lateral_forces F_d [N], moments M_d [N m] (n,) the runs'
    body disturbances."""
    n = states.shape[0]
    out = np.empty((n, N_STATES))
    p = vehicle[0]
    front = tyre_front[0]
    rear = tyre_rear[0]
    for k in range(n):
        _rates_into(
            out[k], states[k], steer_angles[k], target_speeds[k], p, front, rear, 0.0,
            bank_gravity, lateral_forces[k], moments[k],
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
        _rates_into(k1, x, steer, target, p, front, rear, difference, 0.0, 0.0, 0.0)
        rates[k] = k1
        if k == n - 1:
            break
        for step in range(substeps):
            if step > 0:
                _rates_into(k1, x, steer, target, p, front, rear, difference, 0.0, 0.0, 0.0)
            for j in range(N_STATES):
                stage[j] = x[j] + 0.5 * h * k1[j]
            _rates_into(k2, stage, steer, target, p, front, rear, difference, 0.0, 0.0, 0.0)
            for j in range(N_STATES):
                stage[j] = x[j] + 0.5 * h * k2[j]
            _rates_into(k3, stage, steer, target, p, front, rear, difference, 0.0, 0.0, 0.0)
            for j in range(N_STATES):
                stage[j] = x[j] + h * k3[j]
            _rates_into(k4, stage, steer, target, p, front, rear, difference, 0.0, 0.0, 0.0)
            for j in range(N_STATES):
                x[j] += h * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]) / 6.0
        finite = True
        for j in range(N_STATES):
            if not math.isfinite(x[j]):
                finite = False
        if not finite:
            break
    return states, rates


#: the files whose functions numba compiles into these kernels (numba itself notices an edit
#: of this file only)
KERNEL_SOURCES = (
    Path(__file__), Path(equations.__file__), Path(magic_formula.__file__),
    Path(magic_formula_kernel.__file__),
)  # fmt: skip
drop_stale_cache(Path(two_track_rates.stats.cache_path), KERNEL_SOURCES, "two_track_kernel")
