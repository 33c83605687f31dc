"""Tests of the maneuvers package: open-loop signals, trace files, ISO 3888 cones, the
closed-loop driver on a kinematic bicycle, and the spec factory."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest

import maneuvers
from maneuvers import (
    DoubleLaneChange,
    DriverSettings,
    ManeuverSpecError,
    Overtaking,
    PathFollowingDriver,
    RampSteer,
    SinePassing,
    SteeringTrace,
    StepSteer,
    VehiclePose,
    count_cone_hits,
    from_spec,
    iso3888_1_layout,
    iso3888_2_layout,
    lateral_deviation,
)
from maneuvers.paths import path_from_points

WHEELBASE = 2.26  # m, the paper's a + b
STEERING_RATIO = 20.0
WIDTH = 1.8  # m
LENGTH = 4.5  # m
CG_TO_FRONT = 2.0  # m
CONTROL_STEP = 0.01  # s, the simulator's control sample


def angle_at(maneuver: maneuvers.Maneuver, time: float) -> float:
    return maneuver.steering_wheel_angle(VehiclePose(time=time, x=0.0, y=0.0, yaw=0.0, speed=1.0))


# --- open loop ---------------------------------------------------------------------------


def test_sine_passing_period_and_amplitude():
    sine = SinePassing()  # 80 km/h, 33 m, 60 deg
    assert sine.period == pytest.approx(33.0 / (80.0 / 3.6))  # 1.485 s
    assert sine.angular_frequency == pytest.approx(2 * math.pi * (80.0 / 3.6) / 33.0)
    times = np.arange(0.0, sine.duration, 0.001)
    angles = np.array([angle_at(sine, t) for t in times])
    assert angles.max() == pytest.approx(math.radians(60.0), rel=1e-5)
    assert angles.min() == pytest.approx(-math.radians(60.0), rel=1e-5)
    # upward zero crossings one period apart
    upward = times[1:][(angles[:-1] < 0.0) & (angles[1:] >= 0.0)]
    assert np.diff(upward) == pytest.approx(sine.period, abs=2e-3)
    assert angle_at(sine, sine.period / 4) == pytest.approx(math.radians(60.0))
    assert sine.initial_speed == sine.target_speed(3.0) == pytest.approx(80.0 / 3.6)
    assert sine.duration == 10.0


def test_step_steer_ramp_and_final_value():
    step = StepSteer(speed=80 / 3.6, amplitude=math.radians(30.0), ramp_time=0.2, start_time=0.5)
    assert angle_at(step, 0.0) == 0.0
    assert angle_at(step, 0.5) == 0.0
    assert angle_at(step, 0.6) == pytest.approx(math.radians(15.0))
    assert angle_at(step, 0.7) == pytest.approx(math.radians(30.0))
    assert angle_at(step, 9.9) == pytest.approx(math.radians(30.0))
    # default ramp: 10-90 % rise time 0.12 s, inside ISO 7401's 0.15 s
    default = StepSteer(speed=20.0, amplitude=1.0)
    times = np.arange(0.0, 2.0, 1e-4)
    angles = np.array([angle_at(default, t) for t in times])
    rise = times[np.argmax(angles >= 0.9)] - times[np.argmax(angles >= 0.1)]
    assert rise == pytest.approx(0.12, abs=1e-3)
    assert default.start_time == 0.5 and default.duration == 10.0


def test_ramp_steer_rises_linearly_from_start():
    ramp = RampSteer(speed=25.0, rate=math.radians(4.0), duration=31.0, start_time=1.0)
    assert angle_at(ramp, 0.5) == 0.0
    assert angle_at(ramp, 11.0) == pytest.approx(math.radians(40.0))
    assert ramp.final_angle == pytest.approx(math.radians(120.0))


@pytest.mark.parametrize(
    ("build", "field", "value"),
    [
        (lambda: SinePassing(speed=-1.0), "SinePassing.speed", "-1.0"),
        (lambda: SinePassing(wavelength=0.0), "SinePassing.wavelength", "0.0"),
        (lambda: SinePassing(duration=-5.0), "SinePassing.duration", "-5.0"),
        (lambda: StepSteer(speed=0.0, amplitude=0.1), "StepSteer.speed", "0.0"),
        (lambda: StepSteer(speed=10.0, amplitude=0.1, duration=0.0), "StepSteer.duration", "0"),
        (lambda: StepSteer(speed=10.0, amplitude=0.1, ramp_time=-0.1), "ramp_time", "-0.1"),
        (lambda: StepSteer(speed=10.0, amplitude=math.nan), "StepSteer.amplitude", "nan"),
        (lambda: RampSteer(speed=-3.0, rate=0.1, duration=10.0), "RampSteer.speed", "-3.0"),
        (lambda: RampSteer(speed=3.0, rate=0.0, duration=10.0), "RampSteer.rate", "0.0"),
        (lambda: RampSteer(speed=3.0, rate=0.1, duration=-1.0), "RampSteer.duration", "-1.0"),
    ],
)
def test_open_loop_constructors_reject_bad_values(build, field, value):
    with pytest.raises(ValueError, match=field) as error:
        build()
    assert value in str(error.value)


def test_step_steer_rejects_a_duration_shorter_than_its_ramp():
    with pytest.raises(ValueError, match="StepSteer.duration must exceed"):
        StepSteer(speed=10.0, amplitude=0.1, start_time=0.5, ramp_time=0.2, duration=0.6)


# --- steering trace ----------------------------------------------------------------------


def write(path: Path, text: str) -> Path:
    path.write_text(text, encoding="utf-8")
    return path


def test_steering_trace_interpolates_linearly(tmp_path):
    csv = write(
        tmp_path / "trace.csv",
        "t [s],steering_wheel_angle [rad],speed [m/s],other\n"
        "10.0,0.0,20.0,x\n"
        "11.0,0.2,22.0,y\n"
        "13.0,-0.2,22.0,z\n",
    )
    trace = SteeringTrace.from_csv(csv)
    assert trace.duration == pytest.approx(3.0)
    assert trace.initial_speed == 20.0
    assert angle_at(trace, 0.5) == pytest.approx(0.1)  # time counts from the first row
    assert angle_at(trace, 2.0) == pytest.approx(0.0)
    assert angle_at(trace, 2.5) == pytest.approx(-0.1)
    assert angle_at(trace, 9.0) == pytest.approx(-0.2)  # last value held
    assert trace.target_speed(0.25) == pytest.approx(20.5)


def test_steering_trace_reads_degrees(tmp_path):
    csv = write(
        tmp_path / "deg.csv",
        "speed [m/s], t [s], steering_wheel_angle [deg]\n15,0,0\n15,1,90\n",
    )
    trace = SteeringTrace.from_csv(csv)
    assert angle_at(trace, 1.0) == pytest.approx(math.pi / 2)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("", "is empty"),
        ("\n\n", "is empty"),
        ("t [s],speed [m/s]\n0,1\n1,1\n", "no column 'steering_wheel_angle \\[rad\\]'"),
        ("t [s],steering_wheel_angle [rad]\n0,0\n1,0\n", "no column 'speed \\[m/s\\]'"),
        ("time,steering_wheel_angle [rad],speed [m/s]\n0,0,1\n1,0,1\n", "no column 't \\[s\\]'"),
        (
            "t [s],steering_wheel_angle [rad],speed [m/s]\n0,0,10\n0.1,nan,10\n0.2,0,10\n",
            "row 3, column 'steering_wheel_angle \\[rad\\]'.*not finite",
        ),
        (
            "t [s],steering_wheel_angle [rad],speed [m/s]\n0,0,10\n0.1,0,10\n0.1,0,10\n",
            "row 4: time 0.1 s does not increase",
        ),
        (
            "t [s],steering_wheel_angle [rad],speed [m/s]\n0,0,10\n0.2,0,10\n0.1,0,10\n",
            "row 4: time 0.1 s does not increase",
        ),
        ("t [s],steering_wheel_angle [rad],speed [m/s]\n0,0,10\n", "needs at least 2"),
        (
            "t [s],steering_wheel_angle [rad],speed [m/s]\n0,0,10\n1,abc,10\n",
            "row 3.*'abc' is not a number",
        ),
        ("t [s],steering_wheel_angle [rad],speed [m/s]\n0,0,10\n1,0,-1\n", "row 3: speed"),
    ],
)
def test_steering_trace_file_errors(tmp_path, text, message):
    csv = write(tmp_path / "bad.csv", text)
    with pytest.raises(ValueError, match=message) as error:
        SteeringTrace.from_csv(csv)
    assert "bad.csv" in str(error.value)


def test_steering_trace_rejects_zero_initial_speed():
    with pytest.raises(ValueError, match="SteeringTrace.speed must be > 0 m/s at the first"):
        SteeringTrace(time=[0.0, 1.0], angle=[0.0, 0.0], speed=[0.0, 5.0])


# --- ISO 3888 cones ----------------------------------------------------------------------


def test_iso3888_1_cone_positions():
    layout = iso3888_1_layout(WIDTH)
    entry, side, exit_ = layout.gates
    w1, w3, w5 = 1.1 * WIDTH + 0.25, 1.2 * WIDTH + 0.25, 1.3 * WIDTH + 0.25
    assert [g.section for g in layout.gates] == [1, 3, 5]
    assert (entry.x_entry, entry.x_exit) == (0.0, 15.0)
    assert (side.x_entry, side.x_exit) == (45.0, 70.0)
    assert (exit_.x_entry, exit_.x_exit) == (95.0, 110.0)
    assert (entry.y_right, entry.y_left) == pytest.approx((-w1 / 2, w1 / 2))  # ±1.115 m
    assert side.width == pytest.approx(w3)
    assert side.y_right - entry.y_right == pytest.approx(3.5)  # the 3.5 m offset
    assert side.y_centre == pytest.approx(3.5 + (w3 - w1) / 2)  # 3.59 m for b = 1.8 m
    assert exit_.width == pytest.approx(w5)
    assert exit_.y_right == pytest.approx(entry.y_right)
    # every cone stands on a lane boundary, cones at both ends of each section, <= 3 m apart
    for gate in layout.gates:
        mine = layout.cone_section == gate.section
        xs, ys = layout.cone_x[mine], layout.cone_y[mine]
        assert set(np.round(ys, 9)) == {round(gate.y_left, 9), round(gate.y_right, 9)}
        left = np.sort(xs[np.isclose(ys, gate.y_left)])
        assert left[0] == gate.x_entry and left[-1] == gate.x_exit
        assert np.diff(left).max() <= 3.0 + 1e-12
    assert layout.cone_count == 2 * (6 + 10 + 6)
    assert layout.centre_line.y == pytest.approx(
        [0, 0, side.y_centre, side.y_centre, exit_.y_centre, exit_.y_centre]
    )


def test_iso3888_2_cone_positions():
    layout = iso3888_2_layout(WIDTH, start_x=5.0)
    entry, side, exit_ = layout.gates
    assert entry.width == pytest.approx(1.1 * WIDTH + 0.25)
    assert layout.x_entry == 5.0 and layout.x_exit == pytest.approx(66.0)  # 61 m
    assert side.x_entry == pytest.approx(5.0 + 25.5) and side.length == pytest.approx(11.0)
    assert side.width == pytest.approx(WIDTH + 1.0)
    assert side.y_right - entry.y_left == pytest.approx(1.0)  # lane edges 1 m apart
    assert exit_.width == pytest.approx(3.0)  # 1.3 b + 0.25 = 2.59 m < 3 m
    assert iso3888_2_layout(2.5).gates[2].width == pytest.approx(1.3 * 2.5 + 0.25)


def test_cone_layout_rejects_bad_width():
    with pytest.raises(ValueError, match=r"vehicle_width = -1.8: expected a positive number \[m\]"):
        iso3888_1_layout(-1.8)


def test_cone_hits_on_straight_lines():
    layout = iso3888_1_layout(WIDTH)
    x = np.arange(-10.0, 120.0, 0.1)
    zero = np.zeros_like(x)
    kwargs = {"vehicle_width": WIDTH, "vehicle_length": LENGTH, "cg_to_front": CG_TO_FRONT}
    # straight on y = 0 through sections 1 and 5 (passing right of section 3): no cone
    clean = count_cone_hits(layout, x, zero, zero, **kwargs)
    assert clean.count == 0
    assert clean.min_clearance == pytest.approx((1.1 * WIDTH + 0.25) / 2 - WIDTH / 2)
    # 0.5 m to the left: the body's left side (y = 1.4 m) sweeps section 1's left cones
    # (y = 1.115 m) but stays inside section 5 (left cones at y = 1.475 m)
    offset = count_cone_hits(layout, x, zero + 0.5, zero, **kwargs)
    section_1_left = np.flatnonzero((layout.cone_section == 1) & (layout.cone_y > 0))
    assert offset.cones == tuple(section_1_left)
    assert offset.count == 6
    assert offset.min_clearance == pytest.approx(-(0.5 + WIDTH / 2 - (1.1 * WIDTH + 0.25) / 2))


def test_cone_hit_footprint_is_the_rotated_rectangle():
    layout = iso3888_2_layout(WIDTH)
    cone = 0  # the first cone: x = 0, y = -w1/2
    cx, cy = layout.cone_x[cone], layout.cone_y[cone]
    kwargs = {"vehicle_width": WIDTH, "vehicle_length": LENGTH, "cg_to_front": CG_TO_FRONT}

    def clearance(x, y, yaw, radius=0.0):
        hits = count_cone_hits(layout, [x], [y], [yaw], cone_radius=radius, **kwargs)
        return hits.min_clearance, cone in hits.cones

    # car heading +x, front bumper 1 cm short of the cone / 1 cm past it
    assert clearance(cx - CG_TO_FRONT - 0.01, cy, 0.0) == (pytest.approx(0.01), False)
    assert clearance(cx - CG_TO_FRONT + 0.01, cy, 0.0)[1]
    # rear bumper (2.5 m behind the CG)
    assert not clearance(cx + 2.51, cy, 0.0)[1]
    assert clearance(cx + 2.49, cy, 0.0)[1]
    # heading +y (yaw 90 deg): the half width now lies along x
    assert not clearance(cx + 0.91, cy - 1.0, math.pi / 2)[1]
    assert clearance(cx + 0.89, cy - 1.0, math.pi / 2)[1]
    # a cone of radius 0.15 m is touched 0.1 m before its centre is
    assert clearance(cx - CG_TO_FRONT - 0.1, cy, 0.0, radius=0.15)[1]


# --- driver on a kinematic bicycle -------------------------------------------------------


def drive_kinematic_bicycle(maneuver: maneuvers.Maneuver) -> np.ndarray:
    """Close the manoeuvre's driver on x' = u cos ψ, y' = u sin ψ, ψ' = u tan(δ) / L,
    δ = steering-wheel angle / ratio, held over each 10 ms control sample (RK4, 4 substeps).

    Returns rows (t, x, y, yaw, steering-wheel angle)."""
    maneuver.reset()
    speed = maneuver.initial_speed
    state = np.zeros(3)
    rows = []
    substep = CONTROL_STEP / 4

    def rate(s, road_wheel):
        return np.array(
            [speed * np.cos(s[2]), speed * np.sin(s[2]), speed * np.tan(road_wheel) / WHEELBASE]
        )

    for k in range(int(round(maneuver.duration / CONTROL_STEP)) + 1):
        time = k * CONTROL_STEP
        pose = VehiclePose(time=time, x=state[0], y=state[1], yaw=state[2], speed=speed)
        steering_wheel = maneuver.steering_wheel_angle(pose)
        rows.append((time, *state, steering_wheel))
        road_wheel = steering_wheel / STEERING_RATIO
        for _ in range(4):
            k1 = rate(state, road_wheel)
            k2 = rate(state + 0.5 * substep * k1, road_wheel)
            k3 = rate(state + 0.5 * substep * k2, road_wheel)
            k4 = rate(state + substep * k3, road_wheel)
            state = state + substep / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return np.array(rows)


def test_driver_follows_iso3888_1_at_40_kph_without_hitting_cones():
    dlc = DoubleLaneChange(vehicle_width=WIDTH, wheelbase=WHEELBASE, steering_ratio=STEERING_RATIO)
    run = drive_kinematic_bicycle(dlc)
    time, x, y, yaw, steering = run.T
    error = lateral_deviation(dlc.reference_path, x, y)
    assert np.abs(error).max() < 0.3
    hits = count_cone_hits(
        dlc.cones, x, y, yaw, vehicle_width=WIDTH, vehicle_length=LENGTH, cg_to_front=CG_TO_FRONT
    )
    assert hits.count == 0
    assert hits.min_clearance > 0.1
    # the car really went through the side lane and came back
    in_side_lane = (x > dlc.cones.gates[1].x_entry) & (x < dlc.cones.gates[1].x_exit)
    assert np.abs(y[in_side_lane] - dlc.cones.gates[1].y_centre).max() < 0.3
    assert x[-1] > dlc.cones.x_exit
    assert np.abs(steering).max() < math.radians(540.0)


def test_driver_completes_overtaking_at_100_kph_back_in_lane():
    overtaking = Overtaking(wheelbase=WHEELBASE, steering_ratio=STEERING_RATIO)
    run = drive_kinematic_bicycle(overtaking)
    time, x, y, yaw, steering = run.T
    error = lateral_deviation(overtaking.reference_path, x, y)
    assert abs(y[-1]) < 0.2 and abs(error[-1]) < 0.2
    assert np.abs(error).max() < 0.3
    # in the passing lane (3.5 m left) during the hold
    passing = (x > 95.0) & (x < 145.0)
    assert np.abs(y[passing] - 3.5).max() < 0.2
    # aggressive: kinematic lateral acceleration u² tan(δ)/L reaches 0.5-0.7 g
    speed = overtaking.initial_speed
    lateral_acceleration = speed**2 * np.tan(steering / STEERING_RATIO) / WHEELBASE
    assert 0.5 * 9.81 < np.abs(lateral_acceleration).max() < 0.75 * 9.81
    # no oscillation in the run-out: the steering settles without reversing again
    run_out = x > 200.0 + 20.0
    assert np.abs(steering[run_out]).max() < math.radians(1.0)
    assert np.abs(error[run_out]).max() < 0.05


def test_driver_saturates_angle_and_rate():
    path = path_from_points(np.linspace(0.0, 200.0, 801), np.full(801, 50.0))  # 50 m to the left
    settings = DriverSettings(
        max_steering_wheel_angle=math.radians(90.0), max_steering_wheel_rate=math.radians(100.0)
    )
    driver = PathFollowingDriver(
        path, wheelbase=WHEELBASE, steering_ratio=STEERING_RATIO, settings=settings
    )
    angles = [
        driver.steering_wheel_angle(VehiclePose(time=k * 0.01, x=0.0, y=0.0, yaw=0.0, speed=10.0))
        for k in range(200)
    ]
    assert np.diff(angles).max() <= math.radians(100.0) * 0.01 + 1e-12
    assert max(angles) == pytest.approx(math.radians(90.0))
    assert driver.command(VehiclePose(time=2.0, x=0.0, y=0.0, yaw=0.0, speed=10.0)) > 1.5
    with pytest.raises(ValueError, match="pose.time went back"):
        driver.steering_wheel_angle(VehiclePose(time=0.5, x=0.0, y=0.0, yaw=0.0, speed=10.0))
    driver.reset()
    assert driver.steering_wheel_angle(VehiclePose(0.5, 0.0, 0.0, 0.0, 10.0)) == 0.0


# --- factory -----------------------------------------------------------------------------

VEHICLE = {"wheelbase": WHEELBASE, "steering_ratio": STEERING_RATIO, "vehicle_width": WIDTH}


def test_from_spec_builds_every_kind(tmp_path):
    sine = from_spec(
        {
            "type": "sine-passing",
            "speed_kph": 80,
            "wavelength_m": 33,
            "amplitude_deg": 60,
            "duration_s": 10,
        },
        **VEHICLE,
    )
    assert sine == SinePassing(
        speed=80 / 3.6, wavelength=33.0, amplitude=math.radians(60), duration=10.0
    )
    step = from_spec(
        {"type": "step-steer", "speed_kph": 50, "steering_wheel_angle_deg": 30, "duration_s": 6},
        **VEHICLE,
    )
    assert step == StepSteer(speed=50 / 3.6, amplitude=math.radians(30), duration=6.0)
    ramp = from_spec({"type": "ramp-steer", "speed_kph": 72, "rate_rad_s": 0.05}, **VEHICLE)
    assert ramp == RampSteer(speed=20.0, rate=0.05, duration=30.0)
    write(tmp_path / "log.csv", "t [s],steering_wheel_angle [deg],speed [m/s]\n0,0,9\n2,10,9\n")
    trace = from_spec({"type": "steering-trace", "file": "log.csv"}, base_dir=tmp_path, **VEHICLE)
    assert isinstance(trace, SteeringTrace) and trace.duration == 2.0
    dlc = from_spec(
        {
            "type": "double-lane-change",
            "standard": "iso3888-2",
            "speed_kph": 40,
            "driver": {"preview_time_s": 1.0, "max_steering_wheel_angle_deg": 450},
        },
        **VEHICLE,
    )
    assert isinstance(dlc, DoubleLaneChange) and dlc.cones.standard == "iso3888-2"
    assert dlc.speed == pytest.approx(40 / 3.6)
    assert dlc.driver.settings.preview_time == 1.0
    assert dlc.driver.settings.max_steering_wheel_angle == pytest.approx(math.radians(450))
    overtaking = from_spec({"type": "overtaking", "speed_kph": 100}, **VEHICLE)
    assert isinstance(overtaking, Overtaking)
    assert overtaking.duration == pytest.approx(280.0 / (100 / 3.6))
    assert set(maneuvers.KINDS) == {
        "sine-passing",
        "step-steer",
        "ramp-steer",
        "steering-trace",
        "double-lane-change",
        "overtaking",
    }
    assert set(maneuvers.KINDS) == set(maneuvers.SPEC_KEYS)


@pytest.mark.parametrize(
    ("spec", "message"),
    [
        ({"type": "moose"}, "unknown manoeuvre type 'moose'; known types: sine-passing, "),
        ({"type": "sine-pasing"}, "did you mean 'sine-passing'"),
        ({"speed_kph": 80}, "no 'type'"),
        (
            {"type": "sine-passing", "speed_kmh": 80},
            "unknown key 'speed_kmh' (did you mean 'speed_kph'?); known keys: speed_kph,",
        ),
        (
            {"type": "step-steer", "speed_kph": 80},
            "missing required key 'steering_wheel_angle_deg'",
        ),
        ({"type": "steering-trace"}, "missing required key 'file'"),
        (
            {"type": "sine-passing", "speed_kph": -80},
            "speed_kph = -80: expected a positive number",
        ),
        ({"type": "sine-passing", "duration_s": "10"}, "duration_s = '10': expected a positive"),
        (
            {"type": "double-lane-change", "standard": "iso3888-3"},
            "standard = 'iso3888-3': expected one of iso3888-1, iso3888-2",
        ),
        (
            {"type": "overtaking", "driver": {"preview_tme_s": 1}},
            "driver: unknown key 'preview_tme_s' (did you mean 'preview_time_s'?)",
        ),
        (
            {
                "type": "step-steer",
                "speed_kph": 80,
                "steering_wheel_angle_deg": 30,
                "duration_s": 0.6,
            },
            "StepSteer.duration must exceed",
        ),
        ({"type": "steering-trace", "file": "missing.csv"}, "does not exist"),
    ],
)
def test_from_spec_errors(spec, message):
    with pytest.raises(ManeuverSpecError, match=re.escape(message)):
        from_spec(spec, **VEHICLE)


def test_from_spec_rejects_bad_vehicle_numbers():
    with pytest.raises(ValueError, match="steering_ratio = .*: expected a positive number"):
        from_spec({"type": "sine-passing"}, wheelbase=2.5, steering_ratio=0.0, vehicle_width=1.8)


def test_factory_needs_the_width_only_for_a_lane_change():
    from maneuvers import from_spec
    from maneuvers.factory import ManeuverSpecError

    sine = from_spec({"type": "sine-passing"}, wheelbase=2.26, steering_ratio=20.0)
    assert sine.initial_speed == pytest.approx(80 / 3.6)
    with pytest.raises(ManeuverSpecError, match="needs the vehicle's width"):
        from_spec({"type": "double-lane-change"}, wheelbase=2.26, steering_ratio=20.0)


def test_a_new_manoeuvre_type_is_one_table_entry(monkeypatch):
    """A manoeuvre class plus one MANEUVER_TYPES entry: from_spec then validates its keys,
    applies the defaults, converts the units and builds it — no other edit."""
    from maneuvers.factory import MANEUVER_TYPES, ManeuverType, SpecKey

    entry = ManeuverType(
        "slow-sine",
        "a sine passing with a longer wavelength",
        (
            SpecKey("speed_kph", "speed", 36.0, to_si=lambda v: v / 3.6),
            SpecKey("amplitude_deg", "amplitude", 10.0, "any", math.radians),
            SpecKey("wavelength_m", "wavelength", 100.0),
        ),
        SinePassing,
    )
    monkeypatch.setitem(MANEUVER_TYPES, "slow-sine", entry)
    built = from_spec({"type": "slow-sine", "amplitude_deg": 20}, **VEHICLE)
    assert built == SinePassing(speed=10.0, amplitude=math.radians(20.0), wavelength=100.0)
    with pytest.raises(ManeuverSpecError, match="unknown key 'wavelenght_m'"):
        from_spec({"type": "slow-sine", "wavelenght_m": 5}, **VEHICLE)
    with pytest.raises(ManeuverSpecError, match="wavelength_m = 0: expected a positive"):
        from_spec({"type": "slow-sine", "wavelength_m": 0}, **VEHICLE)


@pytest.mark.parametrize("kind", sorted(maneuvers.MANEUVER_TYPES))
def test_every_spec_key_fills_an_argument_of_its_builder(kind):
    """The table and the constructors agree: each key names a keyword of the builder."""
    import inspect

    entry = maneuvers.MANEUVER_TYPES[kind]
    parameters = inspect.signature(entry.build).parameters
    for key in entry.keys:
        assert key.argument in parameters, (kind, key.name)
    for name in entry.vehicle:
        assert name in parameters, (kind, name)
