"""The 7-DOF two-track truth's truth frame: its columns and how they are computed from the
sampled states (docs/models/truth-models.md; the symbols of the :mod:`truthsim.models.two_track`
module docstring).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from truthsim.core import signal_names
from truthsim.models.base import (
    POSITION_X,
    POSITION_Y,
    ROAD_BANK_ANGLE,
    ROLL_ANGLE,
    YAW_ANGLE,
    AxleSignals,
    TruthModel,
    TruthSignals,
)
from truthsim.models.two_track_parameters import (
    LATERAL_VELOCITY,
    LOAD_LATERAL_ACCELERATION,
    LONGITUDINAL_VELOCITY,
    POSITION_X_INDEX,
    POSITION_Y_INDEX,
    WHEEL_SPEEDS,
    WHEELS,
    YAW_ANGLE_INDEX,
    YAW_RATE,
)
from tyres.base import TyreModel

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


def truth_frame(
    model: TruthModel,
    time: np.ndarray,
    states: np.ndarray,
    steer_angle: np.ndarray,
    target_speed: np.ndarray,
    steer_angle_difference: np.ndarray | None = None,
    body_disturbance: tuple[np.ndarray, np.ndarray] | None = None,
) -> pd.DataFrame:
    """Ground truth at the samples (controls held from each sample: right-continuous);
    ``steer_angle_difference``: δ_FL − δ_FR [rad] per sample (:class:`ControlInput`),
    None for none; ``body_disturbance``: the lateral force F_d [N] and yaw moment M_d [N m]
    per sample (:class:`ControlInput`), None for none (a_y and ṙ then include them).

    Core columns (:data:`truthsim.core.signal_names.CORE_TRUTH_COLUMNS`): sideslip
    β = atan2(v_y, v_x)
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
    force, moment = (0.0, 0.0) if body_disturbance is None else body_disturbance
    time = np.asarray(time, dtype=float)
    bank_gravity = model.bank_lateral_gravity(time)
    if model.road_bank is None:
        rates, wheels = model._rates(
            states, steer_angle, target_speed, steer_angle_difference=difference,
            lateral_force_disturbance=force, yaw_moment_disturbance=moment,
        )  # fmt: skip
    else:
        rates, wheels = model._rates(
            states,
            steer_angle,
            target_speed,
            bank_lateral_gravity=bank_gravity[:, None],
            steer_angle_difference=difference,
            lateral_force_disturbance=force,
            yaw_moment_disturbance=moment,
        )
    vx, vy = states[:, LONGITUDINAL_VELOCITY], states[:, LATERAL_VELOCITY]
    r = states[:, YAW_RATE]
    vx_dot, vy_dot = rates[:, LONGITUDINAL_VELOCITY], rates[:, LATERAL_VELOCITY]
    lateral_acceleration = vy_dot + vx * r
    # what the loads follow: the lateral specific force Σ F_y / M = a_y + g sin θ
    specific_force = (
        lateral_acceleration if model.road_bank is None else lateral_acceleration + bank_gravity
    )
    speed_squared = np.maximum(vx * vx + vy * vy, model.low_speed_limit**2)
    static_front, static_rear = model.static_cornering_stiffness()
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
    utilisation = friction_utilisation(model, wheels)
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

    tangent = tangent_cornering_stiffness(model, wheels)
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
    if model.roll_gradient is not None:
        columns[ROLL_ANGLE] = model.roll_gradient * specific_force
    if model.road_bank is not None:
        columns[ROAD_BANK_ANGLE] = np.asarray(model.road_bank.at(time), dtype=float)
    return pd.DataFrame(columns)


def friction_utilisation(model: TruthModel, wheels: WheelStates) -> np.ndarray:
    """√(F_x² + F_y²) / (μ_peak F_z) per wheel (see :meth:`truth`)."""
    load = wheels.vertical_load
    peak = np.concatenate(
        [
            _peak_friction(model.tyre_front, load[..., :2]),
            _peak_friction(model.tyre_rear, load[..., 2:]),
        ],
        axis=-1,
    )
    force = np.hypot(wheels.longitudinal_force, wheels.lateral_force)
    capacity = peak * load
    lifted = load <= 0.0
    return np.where(lifted, 0.0, force / np.where(lifted, 1.0, capacity))


def tangent_cornering_stiffness(model: TruthModel, wheels: WheelStates) -> dict[str, np.ndarray]:
    """−∂(F_y,left + F_y,right)/∂α per axle [N/rad], central difference on the tyres."""
    step = TANGENT_SLIP_ANGLE_STEP
    _, fy_plus = model.tyre_forces(
        wheels.vertical_load, wheels.slip_angle + step, wheels.slip_ratio
    )
    _, fy_minus = model.tyre_forces(
        wheels.vertical_load, wheels.slip_angle - step, wheels.slip_ratio
    )
    slope = -(fy_plus - fy_minus) / (2.0 * step)
    return {
        "front": np.sum(slope[..., :2], axis=-1),
        "rear": np.sum(slope[..., 2:], axis=-1),
    }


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
