"""The 7-DOF two-track truth's right-hand side, written once (docs/models/truth-models.md; the
equations, symbols and units of the :mod:`truthsim.models.two_track` module docstring:
Gillespie, *Fundamentals of Vehicle Dynamics*, ch. 2, 6, 7; Pacejka, *Tyre and Vehicle
Dynamics*, §1.3).

Every function is plain Python on numpy's functions and runs two ways:

* from Python on numpy arrays (:class:`~truthsim.models.two_track.TwoTrackModel`'s
  reference right-hand side and its truth frame: a per-wheel argument is an array whose last
  axis holds the four wheels FL, FR, RL, RR, a per-car one has a last axis of 1);
* compiled by numba on plain floats, one wheel at a time
  (:mod:`truthsim.models.two_track_kernel` registers them with ``register_jitable``, and an
  if-else for :func:`select`).

The right-hand side is these pieces in order: wheel loads from the lagged accelerations
(:func:`wheel_loads`), road-wheel angles (:func:`road_wheel_angles`), slips
(:func:`wheel_slips`), the tyre forces (the tyre model's own, :mod:`tyres`), body forces
(:func:`body_forces`), motion resistance (:func:`rolling_resistance_moment`,
:func:`drag_force`), the speed hold (:func:`speed_hold`, :func:`drive_torque`), the wheel
spin (:func:`wheel_spin_acceleration`) and the rigid body (:func:`body_rates`). Only the sums
over the four wheels are the caller's (a numpy sum over the last axis, a loop compiled).
Both ways compute the same operations in the same order; numpy's SIMD arctan, exp, tan and
tanh and the C library's (numba's) may differ in the last bit, so the two agree to about
1e-12 relative, not bitwise (tests/test_two_track_kernel.py).

``p``, the parameter record, has the attributes of
:data:`truthsim.models.two_track_kernel.VEHICLE_DTYPE` (floats; SI units):
:attr:`TwoTrackModel.parameters` in Python, one element of its ``kernel_parameters()``
compiled.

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

Aerodynamic downforce (off by default: ``two_track.downforce_area`` C_z A = 0; Katz, *Race
Car Aerodynamics*, ch. 1; Milliken & Milliken, *Race Car Vehicle Dynamics*, ch. 17)::

    F_z,aero = ½ ρ C_z A v_x²,   front axle s_aero F_z,aero, rear axle (1 − s_aero) F_z,aero

(s_aero = ``two_track.downforce_front_share``) is added to the static axle loads before the
load transfer: the axles carry M g + F_z,aero, the longitudinal and lateral transfer are
unchanged (aero acts at the axles, so it adds no roll moment), the wheel-lift caps apply to
the loaded axles, and the braking split by load divides by the actual Σ F_z. With C_z A = 0
every term adds exactly 0.0, so the results are those of the model without it, bit for bit.
"""

from __future__ import annotations

import numpy as np


def select(condition, if_true, if_false):  # noqa: ANN001, ANN201 - floats or arrays
    """``if_true`` where ``condition`` holds, else ``if_false``: numpy's where on arrays; in
    compiled code an if-else on floats (the overload in two_track_kernel)."""
    return np.where(condition, if_true, if_false)


def clip(value, low, high):  # noqa: ANN001, ANN201
    """min(max(value, low), high) (a NaN stays NaN)."""
    return np.minimum(np.maximum(value, low), high)


def downforce(p, vx):  # noqa: ANN001, ANN201
    """Aerodynamic downforce F_z,aero = ½ ρ C_z A v_x² [N] at the forward speed v_x [m/s]
    (this module's docstring, "Aerodynamic downforce"); exactly 0.0 without a
    downforce area."""
    return p.downforce_gain * vx * vx


def total_vertical_load(p, vx):  # noqa: ANN001, ANN201
    """Σ F_z = M g + F_z,aero [N] at the forward speed v_x [m/s]."""
    return p.weight + downforce(p, vx)


def wheel_loads(p, load_ax, load_ay, vx):  # noqa: ANN001, ANN201
    """(F_z,FL, F_z,FR, F_z,RL, F_z,RR) [N] from quasi-static load transfer at the lagged
    accelerations a_x,load, a_y,load [m/s^2], with the wheel-lift caps, on the static loads
    plus the downforce at v_x [m/s] (module docstrings): Σ F_z = M g + F_z,aero
    for any accelerations (M g without a downforce area)."""
    aero = downforce(p, vx)
    weight = p.weight + aero
    static_front = p.static_front_axle_load + p.downforce_front_share * aero
    # longitudinal: ΔF_z,long = M a_x h / L leaves the front axle (capped to [0, Σ F_z])
    front_axle = clip(static_front - p.pitch_transfer_gain * load_ax, 0.0, weight)
    front_wheel = 0.5 * front_axle
    rear_wheel = 0.5 * (weight - front_axle)
    # lateral: per wheel, the right (outer in a left turn) wheel gains
    roll_moment = p.roll_moment_gain * load_ay
    track_f = p.track_front
    track_r = p.track_rear
    front_transfer = roll_moment * p.front_roll_share / track_f
    rear_transfer = roll_moment * (1.0 - p.front_roll_share) / track_r
    # wheel lift: an axle passes the roll moment it cannot carry to the other axle
    front_capped = clip(front_transfer, -front_wheel, front_wheel)
    rear_transfer = rear_transfer + (front_transfer - front_capped) * track_f / track_r
    rear_capped = clip(rear_transfer, -rear_wheel, rear_wheel)
    front_transfer = front_capped + (rear_transfer - rear_capped) * track_r / track_f
    front_transfer = clip(front_transfer, -front_wheel, front_wheel)
    return (
        front_wheel - front_transfer,
        front_wheel + front_transfer,
        rear_wheel - rear_capped,
        rear_wheel + rear_capped,
    )


def road_wheel_angles(p, steer_angle):  # noqa: ANN001, ANN201
    """(δ_FL, δ_FR) [rad] for the control's steer angle δ: parallel steer (both at δ), or with
    Ackermann fraction p the inner wheel turning more,
    tan δ_in,out = L tan δ / (L ∓ p (t_f/2) tan δ) (Gillespie §6)."""
    if p.ackermann_fraction == 0.0:
        return steer_angle, steer_angle
    length = p.wheelbase
    offset = p.ackermann_fraction * 0.5 * p.track_front * np.tan(steer_angle)
    tan_delta = np.tan(steer_angle)
    left = np.arctan2(length * tan_delta, length - offset)
    right = np.arctan2(length * tan_delta, length + offset)
    return left, right


def regularised_speed(longitudinal_speed, low_speed_limit):  # noqa: ANN001, ANN201
    """The slips' reference speed V_ref [m/s] (module docstring): |V_x| at and
    above v_low; below, v_low/2 + V_x²/(2 v_low), which meets |V_x| with the same slope."""
    speed = np.abs(longitudinal_speed)
    blended = 0.5 * low_speed_limit + 0.5 * speed * speed / low_speed_limit
    return select(speed >= low_speed_limit, speed, blended)


def wheel_slips(  # noqa: ANN201
    vx, vy, yaw_rate, wheel_speed, steer, wheel_x, wheel_y, radius, low_speed_limit  # noqa: ANN001
):  # fmt: skip
    """(cos δ, sin δ, α [rad], κ [-]) of a wheel at (x_i, y_i) [m] from the CG steered by δ
    [rad], spinning at ω [rad/s], for body velocities v_x, v_y [m/s] and yaw rate r [rad/s]:
    the wheel-centre velocity rotated into wheel axes, α = atan(V_y / V_ref),
    κ = (ω R_e − V_x) / V_ref (ISO, :mod:`tyres.base`)."""
    cos_steer = np.cos(steer)
    sin_steer = np.sin(steer)
    centre_vx = vx - yaw_rate * wheel_y
    centre_vy = vy + yaw_rate * wheel_x
    wheel_vx = cos_steer * centre_vx + sin_steer * centre_vy
    wheel_vy = -sin_steer * centre_vx + cos_steer * centre_vy
    reference_speed = regularised_speed(wheel_vx, low_speed_limit)
    slip_angle = np.arctan(wheel_vy / reference_speed)
    slip_ratio = (wheel_speed * radius - wheel_vx) / reference_speed
    return cos_steer, sin_steer, slip_angle, slip_ratio


def body_forces(cos_steer, sin_steer, fx, fy):  # noqa: ANN001, ANN201
    """A wheel's tyre forces F_x, F_y [N] rotated from wheel to body axes by its steer angle."""
    return cos_steer * fx - sin_steer * fy, sin_steer * fx + cos_steer * fy


def rolling_resistance_moment(p, vertical_load, wheel_speed):  # noqa: ANN001, ANN201
    """M_roll,i = f_r F_z,i R_e tanh(ω_i R_e / v_low) [N m]."""
    radius = p.wheel_radius
    return (
        p.rolling_resistance_coefficient * vertical_load * radius
        * np.tanh(wheel_speed * radius / p.low_speed_limit)
    )  # fmt: skip


def drag_force(p, vx):  # noqa: ANN001, ANN201
    """Aerodynamic drag ½ ρ C_d A v_x |v_x| [N] (positive against forward motion); 0.0
    without a drag area."""
    if p.drag_area > 0.0:
        return 0.5 * p.air_density * p.drag_area * vx * np.abs(vx)
    return 0.0


def axle_torque(p, acceleration, rolling_force, drag):  # noqa: ANN001, ANN201
    """T = R_e (M a + F_roll + F_drag) [N m]: the torque that gives the speed hold's
    acceleration a [m/s^2] with the resistances fed forward."""
    return p.wheel_radius * (p.mass * acceleration + rolling_force + drag)


def speed_hold(p, target_speed, vx, speed_error_integral):  # noqa: ANN001, ANN201
    """(a [m/s^2], ż [m/s]) of the speed-hold PI controller with soft saturation and
    back-calculation anti-windup: e = v_target − v_x, a_cmd = k_p e + k_i z,
    a = a_max tanh(a_cmd / a_max), ż = e + (a − a_cmd) / k_p."""
    k_p = p.speed_hold_proportional
    a_max = p.speed_hold_max_acceleration
    speed_error = target_speed - vx
    command = k_p * speed_error + p.speed_hold_integral * speed_error_integral
    acceleration = a_max * np.tanh(command / a_max)
    return acceleration, speed_error + (acceleration - command) / k_p


def drive_torque(p, axle_torque, vertical_load, drive_share, total_load):  # noqa: ANN001, ANN201
    """A wheel's drive torque [N m]: its share (0.5 rear, 0 front: rear-wheel drive) of the
    axle torque T = R_e (M a + F_roll + F_drag); with ``brake_by_load`` a negative T is
    split over all four wheels by their loads, T F_z,i / Σ F_z (``total_load`` Σ F_z [N]:
    :func:`total_vertical_load`)."""
    torque = drive_share * axle_torque
    if p.brake_by_load != 0.0:
        torque = select(axle_torque < 0.0, axle_torque * vertical_load / total_load, torque)
    return torque


def yaw_moment(wheel_x, wheel_y, body_fx, body_fy):  # noqa: ANN001, ANN201
    """A wheel's moment about the CG, x_i F_y,i − y_i F_x,i [N m] (body axes)."""
    return wheel_x * body_fy - wheel_y * body_fx


def wheel_spin_acceleration(p, torque, fx, rolling_moment, wheel_inertia):  # noqa: ANN001, ANN201
    """ω̇_i = (T_i − R_e F_x,i − M_roll,i) / I_w,i [rad/s^2]."""
    return (torque - p.wheel_radius * fx - rolling_moment) / wheel_inertia


def body_rates(  # noqa: ANN201
    p, sum_fx, sum_fy, yaw_moment, drag, vx, vy, yaw_rate, yaw_angle, integral_rate,  # noqa: ANN001
    load_ax, load_ay, bank_gravity, lateral_force_disturbance, yaw_moment_disturbance,  # noqa: ANN001
):  # fmt: skip
    """(v̇_x, v̇_y, ṙ, Ẋ, Ẏ, ψ̇, ż, ȧ_x,load, ȧ_y,load, a_x, a_y): the rigid body in body
    axes from the summed body forces [N] and yaw moment [N m], drag [N], the road's
    bank_gravity g sin θ [m/s^2], the position, the controller and the load filters
    (module docstring of two_track); a_x = (Σ F_x − F_drag) / M and
    a_y = (Σ F_y + F_d) / M [m/s^2] last.

    F_d = ``lateral_force_disturbance`` [N] at the CG and M_d = ``yaw_moment_disturbance``
    [N m] are an external body disturbance (0.0 by default; drawn by
    :mod:`truthsim.pipeline.body_disturbance` for a simulation or a twin's replay)::

        M (v̇_y + v_x r) = Σ F_y,i + F_d,     I_z ṙ = Σ (x_i F_y,i − y_i F_x,i) + M_d

    F_d is a real force, so the accelerometer reads it (a_y includes it) and the loads'
    lateral transfer follows it (a force at the CG's height rolls the body like the tyres'
    do)."""
    mass = p.mass
    longitudinal_acceleration = (sum_fx - drag) / mass
    lateral_acceleration = (sum_fy + lateral_force_disturbance) / mass
    lag = p.load_transfer_time_constant
    return (
        longitudinal_acceleration + vy * yaw_rate,  # v̇_x
        lateral_acceleration - bank_gravity - vx * yaw_rate,  # v̇_y
        (yaw_moment + yaw_moment_disturbance) / p.yaw_inertia,  # ṙ
        vx * np.cos(yaw_angle) - vy * np.sin(yaw_angle),  # Ẋ
        vx * np.sin(yaw_angle) + vy * np.cos(yaw_angle),  # Ẏ
        yaw_rate,  # ψ̇
        integral_rate,  # ż
        (longitudinal_acceleration - load_ax) / lag,  # ȧ_x,load
        (lateral_acceleration - load_ay) / lag,  # ȧ_y,load
        longitudinal_acceleration,
        lateral_acceleration,
    )
