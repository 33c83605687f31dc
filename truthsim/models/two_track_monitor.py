"""The 7-DOF two-track truth's loss-of-control monitor (docs/models/truth-models.md): when a
run stops because the car has left the model's range. The axle slip angles are those of the
right-hand side (:func:`truthsim.models.two_track_kernel.axle_slip_angles`, the equations of
:mod:`truthsim.models.two_track_equations` compiled).
"""

from __future__ import annotations

import math

import numpy as np

from truthsim.models.base import ControlInput, TruthModel
from truthsim.models.two_track_kernel import axle_slip_angles
from truthsim.models.two_track_parameters import (
    LATERAL_VELOCITY,
    LONGITUDINAL_VELOCITY,
    WHEELS,
    YAW_RATE,
)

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


def loss_of_control(model: TruthModel, state: np.ndarray, control: ControlInput) -> str | None:
    """Why the car at ``state`` is out of control or out of the model's range, or None.

    The first that holds of (this module's constants): |β| > :data:`SIDESLIP_LIMIT_DEG` (15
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
    if model._peak_slip_angles is not None:
        front_slip, rear_slip = axle_slip_angles(
            vx, vy, yaw_rate, float(control.steer_angle), model._vehicle_record
        )
        for axle, axle_slip, peak in (
            ("front", front_slip, model._peak_slip_angles[0]),
            ("rear", rear_slip, model._peak_slip_angles[1]),
        ):
            if abs(axle_slip) > AXLE_SLIDE_LIMIT * peak:
                return (
                    f"{axle} axle sliding: slip angle {math.degrees(axle_slip):.1f} deg, "
                    f"beyond {AXLE_SLIDE_LIMIT:g} x its tyres' peak-force slip angle "
                    f"{math.degrees(peak):.1f} deg"
                )
    reference = max(abs(vx), model.low_speed_limit)
    for i in range(4):
        wheel_slip = (float(state[3 + i]) * model.parameters.wheel_radius - vx) / reference
        if abs(wheel_slip) > WHEEL_SLIP_LIMIT:
            kind = "spinning up" if wheel_slip > 0 else "locking"
            return (
                f"wheel {WHEELS[i].upper()} {kind}: |slip ratio| > {WHEEL_SLIP_LIMIT:g} "
                f"({wheel_slip:.2f})"
            )
    return None
