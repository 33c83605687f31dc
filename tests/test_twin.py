"""The twin: replay of a log on the 7-DOF truth, calibration, the trace cost (issue #14, #18)."""

from __future__ import annotations

import dataclasses
import math
import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import truthsim
from maneuvers.base import VehiclePose
from maneuvers.open_loop import SinePassing, SteeringTrace
from observers.logs.tables import with_truth
from truthsim.cli import main
from truthsim.core import signal_names
from truthsim.errors import ConfigError
from truthsim.models.base import STEER_ANGLE_COMMAND
from truthsim.models.two_track import TwoTrackModel
from truthsim.pipeline.sensors import (
    EXACT_SIDESLIP,
    SensorSettings,
    measure,
    sensor_settings_from_mapping,
)
from truthsim.pipeline.simulate import SimulationSettings, simulate
from truthsim.twin.calibrate import Twin, calibrate, fast_truth, parse_fit_names
from truthsim.twin.commands import replay_to_folder
from truthsim.twin.replay import (
    ReplayInputs,
    fit_table,
    read_replay_inputs,
    replay_controls,
    replay_truth,
    twin_log,
)
from truthsim.twin.sensor_errors import SensorErrors, sensor_readings
from truthsim.vehicle import GRAVITY, load_vehicle

from .replay_inputs import constant_speed_inputs

REPO = Path(__file__).resolve().parents[1]
REAL_LOG = REPO / "examples/real-log/data/stanford_track_20140222_part1.csv"
REAL_MAP = REPO / "examples/real-log/stanford-track.channels.yaml"


def _pose(t: float) -> VehiclePose:
    return VehiclePose(t, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0)


def test_trace_lookup_is_bitwise_numpy_interp():
    rng = np.random.default_rng(3)
    time = np.cumsum(rng.uniform(0.001, 0.05, 2000))
    angle, speed = rng.normal(size=2000), rng.uniform(1.0, 30.0, 2000)
    trace = SteeringTrace(time=time, angle=angle, speed=speed)
    queries = np.concatenate([rng.uniform(-1.0, trace.duration + 1.0, 3000), time - time[0]])
    for q in queries:
        assert trace.steering_wheel_angle(_pose(q)) == np.interp(time[0] + q, time, angle)
        assert trace.target_speed(q) == np.interp(time[0] + q, time, speed)


@pytest.fixture(scope="module")
def sedan_log(tmp_path_factory) -> tuple[Path, pd.DataFrame]:
    """A 6 s sine passing on the 7-DOF paper sedan as a log, without noise (process or
    sensor: the replay starts from the log's first yaw rate and a_y)."""
    vehicle = load_vehicle("paper-sedan")
    model = TwoTrackModel(vehicle)
    maneuver = SinePassing(duration=6.0, amplitude=math.radians(40.0))
    truth = simulate(model, maneuver, vehicle.steering_ratio,
                     SimulationSettings(steer_noise_std=0.0))  # fmt: skip
    quiet = SensorSettings(gyro_noise_std=0.0, accelerometer_noise_std=0.0)
    log = with_truth(measure(truth, quiet, seed=1), truth)
    path = tmp_path_factory.mktemp("sedan") / "sine.csv"
    log.to_csv(path, index=False)
    return path, truth


def test_replay_of_a_simulated_log_reproduces_its_truth(sedan_log):
    path, truth = sedan_log
    vehicle = load_vehicle("paper-sedan")
    inputs = read_replay_inputs(path)
    twin = replay_truth(vehicle, inputs)
    error_r = np.degrees(np.abs(twin[signal_names.YAW_RATE] - truth[signal_names.YAW_RATE]))
    error_beta = np.degrees(np.abs(twin[signal_names.SIDESLIP] - truth[signal_names.SIDESLIP]))
    error_ay = np.abs(
        twin[signal_names.LATERAL_ACCELERATION] - truth[signal_names.LATERAL_ACCELERATION]
    )
    # the replay's speed follows the log's speed (feed-forward of its rate) where the
    # simulation held the target: within 0.3 % of the peak yaw rate (about 25 deg/s)
    assert error_r.max() < 0.08  # deg/s
    assert error_beta.max() < 0.02  # deg
    assert error_ay.max() < 0.05  # m/s^2
    assert np.degrees(truth[signal_names.YAW_RATE].abs().max()) > 10.0


@pytest.mark.slow
def test_fast_path_matches_the_adaptive_replay(sedan_log):
    path, _ = sedan_log
    vehicle = load_vehicle("paper-sedan")
    inputs = read_replay_inputs(path)
    adaptive = replay_truth(vehicle, inputs)
    fast = fast_truth(Twin(vehicle, SensorErrors()), inputs)
    assert np.degrees(np.max(np.abs(fast["yaw_rate"] - adaptive[signal_names.YAW_RATE]))) < 1e-3
    ay_error = np.abs(fast["lateral_acceleration"] - adaptive[signal_names.LATERAL_ACCELERATION])
    assert ay_error.max() < 1e-3


def test_sensor_readings_closed_form():
    time = np.arange(0.0, 1.0, 0.01)
    yaw_rate = 0.1 * np.sin(2.0 * time)
    yaw_acceleration = 0.2 * np.cos(2.0 * time)
    lateral = 5.0 * np.sin(2.0 * time)
    errors = SensorErrors(gyro_bias=0.01, accelerometer_bias=-0.2, accelerometer_position_x=1.5,
                          roll_gradient=math.radians(2.0), latency=0.03)  # fmt: skip
    gyro, accelerometer = sensor_readings(time, yaw_rate, lateral, yaw_acceleration, errors)
    k = 50  # t = 0.5 s: reads the signals at 0.47 s (on the grid's interpolation)
    expected_gyro = 0.1 * np.interp(0.47, time, np.sin(2.0 * time)) + 0.01
    assert gyro[k] == pytest.approx(expected_gyro, abs=1e-12)
    roll = math.radians(2.0) * lateral / GRAVITY
    force = lateral + 1.5 * yaw_acceleration + GRAVITY * np.sin(roll)
    assert accelerometer[k] == pytest.approx(np.interp(0.47, time, force) - 0.2, abs=1e-12)
    assert gyro[0] == pytest.approx(0.01)  # the first sample held before the start


def test_lateral_lever_arm_and_steer_gain_closed_form():
    """The accelerometer y_s left of the CG reads − y_s r² (rigid body, docs/models/
    sensor-errors.md); a steer sensor of gain g reads g δ + offset, so the replay drives the
    truth with (δ_meas − offset) / g on both the mean angle and the wheels' difference."""
    time = np.arange(0.0, 1.0, 0.01)
    yaw_rate = 0.4 + 0.1 * time
    errors = SensorErrors(accelerometer_position_y=0.3)
    _, accelerometer = sensor_readings(time, yaw_rate, np.full(time.size, 2.0),
                                       np.zeros(time.size), errors)  # fmt: skip
    assert np.allclose(accelerometer, 2.0 - 0.3 * yaw_rate**2, atol=1e-14)
    n = time.size
    inputs = ReplayInputs(
        time=time, steer_angle=np.full(n, 0.05), steer_angle_difference=np.full(n, 0.004),
        speed=np.full(n, 20.0), speed_rate=np.zeros(n), yaw_rate=np.zeros(n),
        lateral_acceleration=np.zeros(n), sideslip=None, source="test",
    )  # fmt: skip
    model = TwoTrackModel(load_vehicle("paper-sedan"))
    gain = SensorErrors(steer_angle_gain=0.8, steer_angle_offset=0.01)
    steer, difference, _ = replay_controls(model, inputs, gain)
    assert np.allclose(steer, (0.05 - 0.01) / 0.8) and np.allclose(difference, 0.004 / 0.8)
    with pytest.raises(ConfigError, match="steer_angle_gain"):
        SensorErrors(steer_angle_gain=0.0)
    settings = SensorSettings(gyro_noise_std=0.0, accelerometer_noise_std=0.0,
                              steer_angle_gain=1.25, steer_angle_offset=0.002)  # fmt: skip
    truth = truthsim.simulate("sine-passing", speed_kph=60, seed=1)
    command = STEER_ANGLE_COMMAND if STEER_ANGLE_COMMAND in truth else signal_names.STEER_ANGLE
    steer_true = truth[command].to_numpy()
    measured = measure(truth, settings, seed=1)[signal_names.STEER_ANGLE].to_numpy()
    assert np.allclose(measured, 1.25 * steer_true + 0.002, atol=1e-15)
    assert sensor_settings_from_mapping({"steer_angle_gain": 1.25}).steer_angle_gain == 1.25
    with pytest.raises(ConfigError, match="steer_angle_gain"):
        sensor_settings_from_mapping({"steer_angle_gain": -1.0})


def test_twin_log_carries_random_walks_and_the_ins_like_reference():
    """twin.csv: the biases' random walks (Var W(t) = σ² t) and an INS-like error on the
    sideslip it is scored against, the true β kept as exact_sideslip; without them the log
    is what it was (the new draws come after the white noise)."""
    n = 20001
    time = np.arange(n) * 0.01
    truth = pd.DataFrame(
        {
            signal_names.TIME: time,
            signal_names.SPEED: np.full(n, 20.0),
            signal_names.YAW_RATE: np.zeros(n),
            signal_names.LATERAL_ACCELERATION: np.zeros(n),
            signal_names.YAW_ACCELERATION: np.zeros(n),
            signal_names.SIDESLIP: np.full(n, 0.01),
        }
    )
    inputs = ReplayInputs(
        time=time, steer_angle=np.zeros(n), steer_angle_difference=np.zeros(n),
        speed=np.full(n, 20.0), speed_rate=np.zeros(n), yaw_rate=np.zeros(n),
        lateral_acceleration=np.zeros(n), sideslip=None, source="test",
    )  # fmt: skip
    quiet = SensorSettings(gyro_noise_std=0.0, accelerometer_noise_std=0.0)
    plain = twin_log(truth, inputs, SensorErrors(), quiet, seed=4)
    assert np.all(plain[signal_names.YAW_RATE] == 0.0) and EXACT_SIDESLIP not in plain
    walking = dataclasses.replace(quiet, gyro_bias_random_walk=0.002,
                                  accelerometer_bias_random_walk=0.01,
                                  sideslip_reference_bias=math.radians(0.1),
                                  sideslip_reference_noise_std=math.radians(0.05))  # fmt: skip
    logs = [twin_log(truth, inputs, SensorErrors(), walking, seed=s) for s in range(40)]
    end_gyro = np.array([log[signal_names.YAW_RATE].iloc[-1] for log in logs])
    end_accel = np.array([log[signal_names.LATERAL_ACCELERATION].iloc[-1] for log in logs])
    # Var W(200 s) = σ² 200: within the 40 samples' sampling error (±25 % on the std)
    assert np.std(end_gyro) == pytest.approx(0.002 * math.sqrt(200.0), rel=0.3)
    assert np.std(end_accel) == pytest.approx(0.01 * math.sqrt(200.0), rel=0.3)
    reference = logs[0]["true_sideslip [rad]"].to_numpy() - 0.01
    assert reference.mean() == pytest.approx(math.radians(0.1), abs=math.radians(0.003))
    assert reference.std() == pytest.approx(math.radians(0.05), rel=0.03)
    assert np.all(logs[0][EXACT_SIDESLIP] == 0.01)
    again = twin_log(truth, inputs, SensorErrors(), walking, seed=0)
    assert again.equals(logs[0])  # one seed, one log


def test_fit_table_rmse_bias_r2():
    n = 400
    measured_ay = np.concatenate([np.full(100, 1.0), np.full(100, 6.0), np.linspace(8.5, 10, 200)])
    inputs = ReplayInputs(
        time=np.arange(n) * 0.01, steer_angle=np.zeros(n), steer_angle_difference=np.zeros(n),
        speed=np.full(n, 20.0), speed_rate=np.zeros(n), yaw_rate=measured_ay / 20.0,
        lateral_acceleration=measured_ay, sideslip=None, source="test",
    )  # fmt: skip
    twin_ay = measured_ay + 0.3
    table = fit_table(inputs, inputs.yaw_rate, twin_ay, np.zeros(n))
    row = table[(table.signal == "lateral_acceleration [m/s^2]") & (table.band == "all")].iloc[0]
    assert row.rmse == pytest.approx(0.3)
    assert row.bias == pytest.approx(0.3)
    sst = np.sum((measured_ay - measured_ay.mean()) ** 2)
    assert row.r2 == pytest.approx(1.0 - n * 0.09 / sst)
    bands = table[table.signal == "lateral_acceleration [m/s^2]"].set_index("band").samples
    assert (bands["0-4"], bands["4-8"], bands["8+"]) == (100, 100, 200)
    yaw = table[(table.signal == "yaw_rate [deg/s]") & (table.band == "all")].iloc[0]
    assert yaw.rmse == 0.0 and yaw.r2 == 1.0


def _recovered_from_a_twin_made_log(vehicle, inputs, known: dict, seed: int):
    """Readings of the twin with the ``known`` parameters on ``inputs`` (its steer and speed),
    white noise added (0.2 deg/s, 0.1 m/s², Generator ``seed``), fitted back: each value
    within 4 standard errors of its known one. Returns the fit and the twin's truth."""
    twin = Twin(vehicle, SensorErrors()).with_values(known)
    truth = fast_truth(twin, inputs)
    gyro, accelerometer = sensor_readings(inputs.time, truth["yaw_rate"],
                                          truth["lateral_acceleration"],
                                          truth["yaw_acceleration"], twin.errors)  # fmt: skip
    rng = np.random.default_rng(seed)
    n = inputs.time.size
    made = dataclasses.replace(
        inputs, yaw_rate=gyro + rng.normal(0.0, math.radians(0.2), n),
        lateral_acceleration=accelerometer + rng.normal(0.0, 0.1, n), sideslip=None,
        source="synthetic",
    )  # fmt: skip
    result = calibrate(vehicle, made, tuple(known))
    for name, value, error in zip(result.names, result.values, result.standard_errors,
                                  strict=True):  # fmt: skip
        assert error > 0.0
        assert abs(value - known[name]) < 4.0 * error + 1e-9, (name, value, error)
    return result, truth


@pytest.mark.slow
def test_calibrate_recovers_known_parameters(sedan_log):
    """A synthetic log made by the twin itself (known λKyα front, yaw inertia, gyro bias,
    lever arm), with white noise: the fit recovers them within 4 standard errors."""
    path, _ = sedan_log
    known = {"cornering_stiffness_scale_front": 0.8, "yaw_inertia": 2000.0,
             "gyro_bias_deg_s": 0.4, "accelerometer_position_x_m": 0.6}  # fmt: skip
    inputs = read_replay_inputs(path)
    result, _ = _recovered_from_a_twin_made_log(load_vehicle("paper-sedan"), inputs, known, 7)
    assert result.fit["yaw_rate_rmse_deg_s"] < 0.3
    assert result.correlation.shape == (4, 4)
    assert np.allclose(np.diag(result.correlation), 1.0)


def test_calibrate_recovers_a_braking_steer_offset(sedan_log):
    """The sine passing's inputs with a measured deceleration of 4 m/s² from 2 to 4 s (while
    it steers): a log made by the twin with the steer reading's braking offset k_b = −0.1 deg
    per m/s² (the truth steered by δ_meas − k_b · 4 m/s² there: +0.4 deg) and a gyro bias;
    the fit recovers both within 4 standard errors (k_b only because its Jacobian column
    reruns the truth: it changes the steer the truth gets)."""
    path, _ = sedan_log
    vehicle = load_vehicle("paper-sedan")
    base = read_replay_inputs(path)
    speed_rate = np.where((base.time >= 2.0) & (base.time <= 4.0), -4.0, 0.0)
    braking = dataclasses.replace(base, speed_rate=speed_rate)
    known = {"steer_angle_braking_offset_deg_per_m_s2": -0.1, "gyro_bias_deg_s": 0.3}
    twin = Twin(vehicle, SensorErrors()).with_values(known)
    assert twin.errors.steer_angle_braking_offset == pytest.approx(math.radians(-0.1))
    _, truth = _recovered_from_a_twin_made_log(vehicle, braking, known, seed=8)
    plain = fast_truth(Twin(vehicle, SensorErrors()), braking)
    assert np.degrees(np.abs(truth["yaw_rate"] - plain["yaw_rate"]).max()) > 1.0


# ----------------------------------------------------------------------------- bad input


def test_stiffness_from_vehicle_sets_each_axles_published_stiffness(sedan_log):
    """--stiffness-from-vehicle: λKyα per axle so that the 7-DOF axle stiffness at static
    load is the vehicle file's (exactly, and whatever the friction scale); fitting a
    stiffness scale as well is refused."""
    from truthsim.twin.calibrate import stiffness_scales_from_vehicle
    from truthsim.twin.replay import sensor_errors_of

    vehicle = load_vehicle("paper-sedan")
    twin = Twin(vehicle, sensor_errors_of(vehicle))
    front, rear = stiffness_scales_from_vehicle(twin)
    anchored = twin.with_values({"cornering_stiffness_scale_front": front,
                                 "cornering_stiffness_scale_rear": rear,
                                 "friction_scale": 1.3})  # fmt: skip
    stiffness = anchored.model().static_cornering_stiffness()
    assert stiffness[0] == pytest.approx(vehicle.cornering_stiffness_front, rel=1e-9)
    assert stiffness[1] == pytest.approx(vehicle.cornering_stiffness_rear, rel=1e-9)
    inputs = read_replay_inputs(sedan_log[0])
    with pytest.raises(ConfigError, match="stiffness-from-vehicle"):
        calibrate(vehicle, inputs, ("cornering_stiffness_scale", "gyro_bias_deg_s"),
                  stiffness_from_vehicle=True)  # fmt: skip


def test_stiffness_factor_scales_the_vehicles_axle_stiffness(sedan_log):
    """cornering_stiffness_factor_front/_rear with --stiffness-from-vehicle: the axle's
    static cornering stiffness is factor × the vehicle file's (Kyα linear in LKY, Pacejka
    eq. 4.E25), each axle on its own, whatever the friction scale; the factor reads back;
    without the flag it is refused, and so is a stiffness scale with it (naming the factor)."""
    from truthsim.twin.replay import sensor_errors_of

    vehicle = load_vehicle("paper-sedan")
    anchored = Twin(vehicle, sensor_errors_of(vehicle)).anchored_to_vehicle()
    assert anchored.value("cornering_stiffness_factor_front") == pytest.approx(1.0, rel=1e-12)
    twin = anchored.with_values({"cornering_stiffness_factor_front": 1.25,
                                 "cornering_stiffness_factor_rear": 0.8,
                                 "friction_scale": 1.3})  # fmt: skip
    front, rear = twin.model().static_cornering_stiffness()
    assert front == pytest.approx(1.25 * vehicle.cornering_stiffness_front, rel=1e-9)
    assert rear == pytest.approx(0.8 * vehicle.cornering_stiffness_rear, rel=1e-9)
    assert twin.value("cornering_stiffness_factor_rear") == pytest.approx(0.8, rel=1e-12)
    only_front = anchored.with_values({"cornering_stiffness_factor_front": 1.25})
    assert only_front.model().static_cornering_stiffness()[1] == pytest.approx(
        vehicle.cornering_stiffness_rear, rel=1e-9)  # fmt: skip
    inputs = read_replay_inputs(sedan_log[0])
    with pytest.raises(ConfigError, match="needs --stiffness-from-vehicle"):
        calibrate(vehicle, inputs, ("cornering_stiffness_factor_front",))
    with pytest.raises(ConfigError, match="cornering_stiffness_factor_front"):
        calibrate(vehicle, inputs, ("cornering_stiffness_scale_front",),
                  stiffness_from_vehicle=True)  # fmt: skip


@pytest.mark.slow
def test_calibrate_recovers_a_stiffness_factor(sedan_log):
    """A log made by the twin with the front axle 20 % stiffer than the vehicle file's
    stiffness: --stiffness-from-vehicle with the front factor fitted recovers 1.2, and the
    report gives the fitted axle stiffness."""
    from truthsim.twin.calibration_files import report_markdown
    from truthsim.twin.replay import sensor_errors_of

    path, _ = sedan_log
    vehicle = load_vehicle("paper-sedan")
    base = read_replay_inputs(path)
    twin = Twin(vehicle, sensor_errors_of(vehicle)).anchored_to_vehicle().with_values(
        {"cornering_stiffness_factor_front": 1.2})  # fmt: skip
    truth = fast_truth(twin, base)
    gyro, accelerometer = sensor_readings(base.time, truth["yaw_rate"],
                                          truth["lateral_acceleration"],
                                          truth["yaw_acceleration"], twin.errors)  # fmt: skip
    inputs = dataclasses.replace(base, yaw_rate=gyro, lateral_acceleration=accelerometer)
    result = calibrate(vehicle, inputs, ("cornering_stiffness_factor_front",),
                       stiffness_from_vehicle=True)  # fmt: skip
    assert result.values[0] == pytest.approx(1.2, abs=1e-3)
    kilo = result.values[0] * vehicle.cornering_stiffness_front / 1000.0
    report = report_markdown(result, "test")
    assert f"front × {result.values[0]:.5g} fitted" in report
    assert f"{kilo:.1f} kN/rad" in report


def test_markov_error_of_recovers_a_gauss_markov_residual():
    """A residual that is white noise (the channel's, left to the noise level) plus a
    Gauss-Markov process of σ 0.02 rad/s and τ 1.2 s: the coloured-error estimate recovers
    σ and τ within 10 %."""
    from truthsim.pipeline.sensors import gauss_markov
    from truthsim.twin.residual_models import markov_error_of

    rng = np.random.default_rng(11)
    time = np.arange(60_000) * 0.01
    residual = gauss_markov(time, 0.02, 1.2, rng.standard_normal(time.size))
    residual = residual + 0.005 + rng.normal(0.0, 0.01, time.size)
    std, tau = markov_error_of(time, residual)
    assert std == pytest.approx(0.02, rel=0.1)
    assert tau == pytest.approx(1.2, rel=0.1)


def test_steer_disturbance_is_seeded_gauss_markov_and_off_by_default():
    """The twin's replay steer disturbance: None without one (the written log unchanged);
    with one, the Gauss-Markov process of its σ and τ from the Generator (seed, 3); a σ
    without a correlation time is refused in one line."""
    from truthsim.pipeline.sensors import gauss_markov
    from truthsim.twin.replay import steer_disturbance_of

    sedan = load_vehicle("paper-sedan")
    time = np.arange(500) * 0.01
    assert steer_disturbance_of(sedan, time, 1) is None
    two_track = dataclasses.replace(sedan.two_track, replay_steer_disturbance_std_deg=0.2,
                                    replay_steer_disturbance_time_s=0.7)  # fmt: skip
    disturbed = dataclasses.replace(sedan, two_track=two_track)
    expected = gauss_markov(time, math.radians(0.2), 0.7,
                            np.random.default_rng((4, 3)).standard_normal(time.size))  # fmt: skip
    np.testing.assert_array_equal(steer_disturbance_of(disturbed, time, 4), expected)
    with pytest.raises(ConfigError, match="replay_steer_disturbance_time_s = 0.0: expected"):
        dataclasses.replace(sedan.two_track, replay_steer_disturbance_std_deg=0.2)


def test_steer_disturbance_estimate_inverts_the_steady_state_yaw_gain():
    """A yaw-rate residual that is the linear single-track's steady-state response G(u) δ_d
    (Gillespie eqs. 6-15, 6-17) to a Gauss-Markov steer δ_d of σ 0.01 rad, τ 1 s at 25 m/s:
    the estimate recovers σ and τ within 10 %."""
    from truthsim.pipeline.sensors import gauss_markov
    from truthsim.twin.replay import sensor_errors_of
    from truthsim.twin.residual_models import steer_disturbance_estimate

    sedan = load_vehicle("paper-sedan")
    twin = Twin(sedan, sensor_errors_of(sedan))
    front, rear = twin.model().static_cornering_stiffness()
    a, b, length = sedan.cg_to_front_axle, sedan.cg_to_rear_axle, sedan.wheelbase
    understeer = sedan.mass * (b / front - a / rear) / length
    n, speed = 60_000, 25.0
    time = np.arange(n) * 0.01
    steer = gauss_markov(time, 0.01, 1.0, np.random.default_rng(5).standard_normal(n))
    residual = steer * speed / (length + understeer * speed**2)
    inputs = constant_speed_inputs(time, speed)
    std, tau = steer_disturbance_estimate(twin.model(), inputs, residual)
    assert std == pytest.approx(0.01, rel=0.1)
    assert tau == pytest.approx(1.0, rel=0.1)


def test_unknown_parameter_name_has_a_suggestion():
    with pytest.raises(ConfigError, match="cornering_stiffness_scale_front"):
        parse_fit_names("cornering_stiffnes_scale_front")


def test_cli_bad_input_one_line_nothing_written(tmp_path, capsys, sedan_log):
    path, _ = sedan_log
    no_speed = tmp_path / "no_speed.channels.yaml"
    no_speed.write_text(
        "time: {channel: 't [s]', unit: s}\nsignals:\n"
        "  steer_angle: {channel: 'steer_angle [rad]', unit: rad}\n"
        "  yaw_rate: {channel: 'yaw_rate [rad/s]', unit: rad/s}\n"
        "  lateral_acceleration: {channel: 'lateral_acceleration [m/s^2]', unit: m/s^2}\n"
    )
    cases = [
        (["replay", "--log", str(path), "--channels", str(no_speed), "--vehicle", "paper-sedan"],
         "missing speed"),
        (["replay", "--log", str(path), "--vehicle", "paper-sedan", "--from-s", "50"],
         "outside the log's span"),
        (["replay", "--log", str(REAL_LOG), "--channels", str(REAL_MAP), "--vehicle",
          "stanford-track-car-nonexistent"], "no built-in vehicle"),
        (["calibrate", "--log", str(path), "--vehicle", "paper-sedan", "--fit",
          "yaw_inertia,cg_heigth"], "did you mean"),
    ]  # fmt: skip
    for number, (argv, expected) in enumerate(cases):
        out = tmp_path / f"out{number}"
        target = [str(out)] if argv[0] == "replay" else [str(out) + ".yaml"]
        assert main([*argv, "--out", *target]) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and expected in err, err
        assert not out.exists() and not Path(str(out) + ".yaml").exists()


def test_vehicle_without_two_track_is_refused(tmp_path, sedan_log):
    path, _ = sedan_log
    vehicle = load_vehicle("paper-sedan")
    import dataclasses

    plain = dataclasses.replace(vehicle, two_track=None)
    with pytest.raises(ConfigError, match="no 'two_track' section"):
        calibrate(plain, read_replay_inputs(path), ("cg_height",))
    with pytest.raises(ConfigError, match="no 'two_track' section: the 7-DOF truth needs "
                       "cg_height, track widths") as refused:  # fmt: skip
        replay_to_folder(path, plain, tmp_path / "out")
    assert "calibrate" not in str(refused.value)  # calibrate needs the section too
    assert not (tmp_path / "out").exists()


@pytest.mark.slow
def test_replay_writes_a_log_that_estimate_reads(tmp_path, sedan_log):
    path, _ = sedan_log
    out = tmp_path / "replay"
    assert main(["replay", "--log", str(path), "--vehicle", "paper-sedan", "--out", str(out),
                 "--no-figures"]) == 0  # fmt: skip
    twin = pd.read_csv(out / "twin.csv")
    assert list(twin.columns[:5]) == list(signal_names.LOG_COLUMNS)
    assert "true_sideslip [rad]" in twin.columns
    fit = pd.read_csv(out / "fit.csv")
    beta = fit[(fit.signal == "sideslip [deg]") & (fit.band == "all")].iloc[0]
    assert beta.rmse < 0.01
    assert main(["estimate", "--log", str(out / "twin.csv"), "--vehicle", "paper-sedan",
                 "--observer", "fixed-ekf", "--out", str(tmp_path / "est"),
                 "--no-figures", "--quiet"]) == 0  # fmt: skip


def test_spearman_on_known_rankings():
    from truthsim.twin.transfer import spearman

    assert spearman([1, 2, 3, 4, 5], [10, 20, 30, 40, 50]) == pytest.approx(1.0)
    assert spearman([1, 2, 3, 4, 5], [5, 4, 3, 2, 1]) == pytest.approx(-1.0)
    # one swap of neighbours in five: ρ = 1 − 6 Σd² / (n (n² − 1)) = 1 − 12/120 = 0.9
    assert spearman([0.4, 0.8, 0.5, 0.9, 0.6], [1, 4, 2, 5, 3]) == pytest.approx(1.0)
    assert spearman([1, 2, 3, 4, 5], [2, 1, 3, 4, 5]) == pytest.approx(0.9)


@pytest.mark.slow
def test_transfer_on_a_simulated_log(tmp_path, sedan_log):
    """On a simulated log the twin is the truth that made it: β RMSE twin ≈ real."""
    from truthsim.twin.transfer import run_transfer

    path, _ = sedan_log
    result = run_transfer(path, load_vehicle("paper-sedan"), None,
                          observers=["fixed-ekf", "adaptive-ekf"], out=tmp_path / "tr")  # fmt: skip
    assert (tmp_path / "tr" / "transfer.csv").is_file()
    ratio = result.table.ratio_twin_over_real.to_numpy()
    assert np.all((ratio > 0.8) & (ratio < 1.25)), result.table


def test_noise_level_of_white_noise_and_of_a_slow_sine():
    from truthsim.twin.residual_models import noise_level

    rng = np.random.default_rng(5)
    white = rng.normal(0.0, 0.7, 200_000)
    # white noise minus its 21-sample mean: variance σ² (1 − 1/21)
    assert noise_level(white) == pytest.approx(0.7 * math.sqrt(1.0 - 1.0 / 21.0), rel=0.01)
    omega = 2.0 * math.pi * 0.2  # a 0.2 Hz sine at 100 Hz: the moving average's gain on it is
    gain = np.mean(np.cos(omega * 0.01 * np.arange(-10, 11)))  # Σ cos(ω k h) / 21
    slow = np.sin(omega * np.arange(0.0, 60.0, 0.01))
    assert noise_level(slow) == pytest.approx((1.0 - gain) / math.sqrt(2.0), rel=0.01)
    assert noise_level(slow) < 0.003


def test_calibrate_writes_a_vehicle_every_command_reads(tmp_path, sedan_log):
    """A sensor-only fit (no truth run beyond the first): the gyro bias of a synthetic log."""
    from truthsim.twin.commands import calibrate_to_file

    path, _ = sedan_log
    log = pd.read_csv(path)
    log[signal_names.YAW_RATE] += math.radians(0.5)
    biased = tmp_path / "biased.csv"
    log.to_csv(biased, index=False)
    out = tmp_path / "car" / "twin.yaml"
    result = calibrate_to_file(biased, "paper-sedan", "gyro_bias_deg_s", out)
    assert result.values[0] == pytest.approx(0.5, abs=0.02)
    car = load_vehicle(out)
    assert car.sensors["gyro_bias_deg_s"] == pytest.approx(0.5, abs=0.02)
    assert car.two_track.tyre_front == (out.parent / "twin_front.tir").resolve()
    assert (out.parent / "twin.calibration.md").is_file()
    assert TwoTrackModel(car).static_cornering_stiffness() == pytest.approx(
        TwoTrackModel(load_vehicle("paper-sedan")).static_cornering_stiffness()
    )


def test_calibrate_recovers_and_writes_the_rear_longitudinal_stiffness(tmp_path, sedan_log):
    """The sine passing's log with the speed raised at 3 m/s² from 1.5 to 4.5 s (the rear
    wheels drive while the car turns), its yaw rate and a_y made by the twin with the rear
    tyres' λKxκ (LKX) at 0.4: a softer rear needs more slip ratio for its drive force, and
    combined slip takes more of its lateral force. The fit recovers 0.4 within 4 standard
    errors; the written rear tyre file has the fitted LKX, the front file keeps its own."""
    from truthsim.twin.commands import calibrate_to_file

    path, _ = sedan_log
    log = pd.read_csv(path)
    time = log[signal_names.TIME].to_numpy()
    rate = np.where((time >= 1.5) & (time <= 4.5), 3.0, 0.0)
    gained = np.concatenate([[0.0], np.cumsum(0.5 * (rate[1:] + rate[:-1]) * np.diff(time))])
    log[signal_names.SPEED] = log[signal_names.SPEED] + gained
    accelerating = tmp_path / "accelerating.csv"
    log.to_csv(accelerating, index=False)
    vehicle = load_vehicle("paper-sedan")
    inputs = read_replay_inputs(accelerating)
    twin = Twin(vehicle, SensorErrors()).with_values({"longitudinal_stiffness_scale_rear": 0.4})
    truth = fast_truth(twin, inputs)
    plain = fast_truth(Twin(vehicle, SensorErrors()), inputs)
    assert np.degrees(np.abs(truth["yaw_rate"] - plain["yaw_rate"]).max()) > 0.3
    rng = np.random.default_rng(9)
    log[signal_names.YAW_RATE] = truth["yaw_rate"] + rng.normal(0.0, math.radians(0.05), time.size)
    log[signal_names.LATERAL_ACCELERATION] = (truth["lateral_acceleration"]
                                              + rng.normal(0.0, 0.05, time.size))  # fmt: skip
    log.to_csv(accelerating, index=False)
    out = tmp_path / "car" / "twin.yaml"
    result = calibrate_to_file(accelerating, vehicle, "longitudinal_stiffness_scale_rear", out)
    assert abs(result.values[0] - 0.4) < 4.0 * result.standard_errors[0] + 1e-3
    lkx = re.compile(r"^LKX\s*=\s*(\S+)", re.MULTILINE)
    written = float(lkx.search((out.parent / "twin_rear.tir").read_text()).group(1))
    assert written == pytest.approx(result.values[0], rel=1e-5)
    front_base = lkx.search(vehicle.two_track.tyre_front.read_text()).group(1)
    assert lkx.search((out.parent / "twin_front.tir").read_text()).group(1) == front_base
    from tyres.magic_formula import MagicFormulaTyre

    rear = MagicFormulaTyre.from_tir(load_vehicle(out).two_track.tyre_rear)  # as every command
    assert rear.coefficients.LKX == pytest.approx(result.values[0], rel=1e-5)


def test_a_fitted_yaw_inertia_is_the_truths_and_the_observers_keep_the_vehicles(tmp_path,
                                                                                sedan_log):
    """A log made by the twin with I_z = 2000 kg m² (the sedan's file: 1776): calibrate writes
    the fitted value to two_track.yaw_inertia, which the 7-DOF truth uses, and keeps the
    vehicle's yaw_inertia, which the observers' single-track model uses."""
    from truthsim.models.two_track_parameters import parameter_values
    from truthsim.twin.commands import calibrate_to_file

    path, _ = sedan_log
    log = pd.read_csv(path)
    vehicle = load_vehicle("paper-sedan")
    inputs = read_replay_inputs(path)
    truth = fast_truth(Twin(vehicle, SensorErrors()).with_values({"yaw_inertia": 2000.0}), inputs)
    log[signal_names.YAW_RATE] = truth["yaw_rate"]
    log[signal_names.LATERAL_ACCELERATION] = truth["lateral_acceleration"]
    made = tmp_path / "made.csv"
    log.to_csv(made, index=False)
    out = tmp_path / "car" / "twin.yaml"
    result = calibrate_to_file(made, vehicle, "yaw_inertia", out)
    assert result.values[0] == pytest.approx(2000.0, rel=1e-3)
    car = load_vehicle(out)
    assert car.two_track.yaw_inertia == pytest.approx(result.values[0], abs=1e-3)
    assert car.yaw_inertia == vehicle.yaw_inertia
    assert car.single_track().yaw_inertia == vehicle.yaw_inertia
    assert parameter_values(TwoTrackModel(car))["yaw_inertia"] == car.two_track.yaw_inertia
    assert parameter_values(TwoTrackModel(vehicle))["yaw_inertia"] == vehicle.yaw_inertia
    with pytest.raises(ConfigError, match="two_track.yaw_inertia"):
        dataclasses.replace(vehicle.two_track, yaw_inertia=-1.0)


def test_a_twin_that_spins_only_with_its_random_disturbance_says_so(sedan_log):
    """A yaw moment disturbance of 20 kN m spins the sedan's twin; the undisturbed replay (the
    fit's) follows the log, so the error names the seed and the way out instead of saying the
    parameters do not describe the drive."""
    from truthsim.errors import SimulationError
    from truthsim.twin.replay import run_replay

    path, _ = sedan_log
    vehicle = load_vehicle("paper-sedan")
    spinning = dataclasses.replace(vehicle, two_track=dataclasses.replace(
        vehicle.two_track, replay_yaw_moment_disturbance_std_n_m=20000.0,
        replay_yaw_moment_disturbance_time_s=1.0))  # fmt: skip
    with pytest.raises(SimulationError, match=r"the twin lost control at t = .*; with its random "
                       r"disturbance of seed 2; without it the twin follows the drive: try "
                       r"another --seed, or a smaller disturbance$"):  # fmt: skip
        run_replay(path, spinning, seed=2)
    fit = run_replay(path, vehicle, seed=2).fit
    assert fit[fit.band == "all"].rmse.max() < 0.05  # undisturbed: deg/s, m/s^2, deg


BODY_DISTURBANCE_FIELDS = (
    "replay_lateral_force_disturbance_std_n", "replay_lateral_force_disturbance_time_s",
    "replay_yaw_moment_disturbance_std_n_m", "replay_yaw_moment_disturbance_time_s",
)  # fmt: skip


def test_calibrate_body_disturbance_writes_the_fields_a_replay_draws(tmp_path, sedan_log):
    """``body_disturbance=True`` (``--body-disturbance``): the written vehicle carries the four
    ``two_track.replay_*_disturbance_*`` fields of the estimate from the solution's residuals
    (here a coloured yaw-rate error added to the log: σ_M > 0, σ_F > 0); its replay's fit is
    the undisturbed twin's, its written log the disturbed one's (a different yaw rate and
    a_y), and a second seed draws another disturbance; the CLI flag writes the same fields."""
    from truthsim.twin.commands import calibrate_to_file
    from truthsim.twin.replay import run_replay

    path, _ = sedan_log
    log = pd.read_csv(path)
    time = log[signal_names.TIME].to_numpy()
    log[signal_names.YAW_RATE] += 0.5 * math.radians(1.0) * np.sin(2.0 * math.pi * 0.4 * time)
    coloured = tmp_path / "coloured.csv"
    log.to_csv(coloured, index=False)
    out = tmp_path / "car" / "twin.yaml"
    result = calibrate_to_file(coloured, "paper-sedan", "gyro_bias_deg_s", out,
                               body_disturbance=True)  # fmt: skip
    fitted = result.vehicle.two_track
    car = load_vehicle(out)
    for name in BODY_DISTURBANCE_FIELDS:
        assert getattr(fitted, name) > 0.0
        assert getattr(car.two_track, name) == pytest.approx(getattr(fitted, name), abs=1e-5)
    assert "replay_body_disturbance" in car.sources
    plain = dataclasses.replace(car, two_track=dataclasses.replace(
        car.two_track, replay_lateral_force_disturbance_std_n=0.0,
        replay_yaw_moment_disturbance_std_n_m=0.0))  # fmt: skip
    disturbed, undisturbed = run_replay(coloured, car), run_replay(coloured, plain)
    pd.testing.assert_frame_equal(disturbed.fit, undisturbed.fit)
    for column in (signal_names.YAW_RATE, signal_names.LATERAL_ACCELERATION):
        change = disturbed.log[column] - undisturbed.log[column]
        assert np.sqrt(np.mean(change**2)) > 1e-3
    other_seed = run_replay(coloured, car, seed=2)
    assert not np.allclose(other_seed.log[signal_names.YAW_RATE],
                           disturbed.log[signal_names.YAW_RATE])  # fmt: skip
    cli_out = tmp_path / "cli" / "twin.yaml"
    assert main(["calibrate", "--log", str(coloured), "--vehicle", "paper-sedan", "--fit",
                 "gyro_bias_deg_s", "--body-disturbance", "--out", str(cli_out)]) == 0  # fmt: skip
    cli_car = load_vehicle(cli_out)
    for name in BODY_DISTURBANCE_FIELDS:
        assert getattr(cli_car.two_track, name) == getattr(car.two_track, name)


@pytest.mark.slow
def test_cli_calibrate_with_the_vehicles_stiffness_writes_it_into_the_tyre_files(
    tmp_path, sedan_log
):
    """``--stiffness-from-vehicle`` through the CLI: the written tyre files give each axle the
    vehicle's published stiffness (here the paper sedan's own 7-DOF value moved by −20 % /
    +10 %, so the scales are not 1), the report says so, the gyro bias is still fitted."""
    import yaml

    path, _ = sedan_log
    sedan = load_vehicle("paper-sedan")
    front, rear = TwoTrackModel(sedan).static_cornering_stiffness()
    data = yaml.safe_load((REPO / "truthsim/vehicles/paper-sedan.yaml").read_text())
    data["cornering_stiffness_front"], data["cornering_stiffness_rear"] = 0.8 * front, 1.1 * rear
    for key in ("tyre_front", "tyre_rear"):
        data["two_track"][key] = str(getattr(sedan.two_track, key))
    car_file = tmp_path / "sedan.yaml"
    car_file.write_text(yaml.safe_dump(data))
    out = tmp_path / "fit" / "twin.yaml"
    command = ["calibrate", "--log", str(path), "--vehicle", str(car_file), "--fit",
               "gyro_bias_deg_s", "--stiffness-from-vehicle", "--out", str(out)]  # fmt: skip
    assert main(command) == 0
    car = load_vehicle(out)
    stiffness = TwoTrackModel(car).static_cornering_stiffness()
    assert stiffness == pytest.approx((0.8 * front, 1.1 * rear), rel=1e-5)
    assert "not fitted" in (out.parent / "twin.calibration.md").read_text()
    assert "tyre_stiffness" in car.sources


def test_a_fit_at_its_bound_is_refused(tmp_path, sedan_log):
    """A gyro bias of 10 deg/s is beyond the fit's ±5 deg/s: refused, nothing written."""
    from truthsim.twin.commands import calibrate_to_file

    path, _ = sedan_log
    log = pd.read_csv(path)
    log[signal_names.YAW_RATE] += math.radians(10.0)
    biased = tmp_path / "biased.csv"
    log.to_csv(biased, index=False)
    out = tmp_path / "car" / "twin.yaml"
    with pytest.raises(ConfigError, match="gyro_bias_deg_s = .* sits at its bound"):
        calibrate_to_file(biased, "paper-sedan", "gyro_bias_deg_s", out)
    assert not out.parent.exists()


@pytest.mark.slow
def test_shipped_twin_replays_the_real_log():
    """The shipped twin on 25 s of the real log (regression values: r 1.07 deg/s, a_y
    1.16 m/s^2, β 0.26 deg with the steer reading's braking offset, the rear tyres'
    longitudinal slip stiffness and the truth's yaw inertia fitted; without the last 1.20,
    1.18, 0.28; with the braking offset alone 1.54, 1.21, 0.40; with none of them, the steer
    gain 1 and the front stiffness factor fitted, 1.63, 1.26, 0.43; the twin with the
    published stiffness and a fitted steer gain had 1.66, 1.27, 0.45; the first twin, stiff
    tyres fitted freely, had β 1.0 deg over 150-400 s)."""
    from truthsim.twin.replay import run_replay

    result = run_replay(REAL_LOG, load_vehicle("stanford-track-car"), REAL_MAP,
                        from_s=275.0, to_s=300.0)  # fmt: skip
    fit = result.fit[result.fit.band == "all"].set_index("signal").rmse
    assert fit["yaw_rate [deg/s]"] == pytest.approx(1.07, abs=0.03)
    assert fit["lateral_acceleration [m/s^2]"] == pytest.approx(1.16, abs=0.03)
    assert fit["sideslip [deg]"] == pytest.approx(0.26, abs=0.02)
    assert result.inputs.described[0].startswith("steer: each front wheel")


def test_transfer_takes_observers_repeated_or_comma_separated(capsys):
    from truthsim.cli import build_parser

    parser = build_parser()
    base = ["transfer", "--log", "x.csv", "--vehicle", "v", "--out", "o"]
    args = parser.parse_args(base + ["--observer", "fixed-ekf,track-ekf", "--observer", "ukf"])
    assert args.observer == ["fixed-ekf", "track-ekf", "ukf"]
    assert parser.parse_args(base).observer is None
    with pytest.raises(SystemExit):
        parser.parse_args(base + ["--observer", "fixed-ekf,,ukf"])
    assert "expected observer names separated by commas" in capsys.readouterr().err


def test_transfer_seed_reaches_the_replay(monkeypatch, sedan_log):
    """``truthsim transfer --seed N`` draws the twin log with seed N (default 1): the replay
    the transfer runs gets it."""
    import truthsim.twin.transfer as transfer_module

    seeds = []

    def replay(*args, seed=1, **kwargs):
        seeds.append(seed)
        raise ConfigError("stop after the replay")

    monkeypatch.setattr(transfer_module, "run_replay", replay)
    path, _ = sedan_log
    for extra, expected in (([], 1), (["--seed", "5"], 5)):
        command = ["transfer", "--log", str(path), "--vehicle", "paper-sedan",
                   "--observer", "fixed-ekf", "--out", "unused", *extra]  # fmt: skip
        assert main(command) != 0
        assert seeds[-1] == expected


def test_transfer_records_a_diverged_run_and_ranks_the_others(tmp_path):
    """On 151-156 s of the real log adaptive-ekf-zoh's rear stiffness goes negative at
    151.56 s (the divergence rules of ``estimate``): the transfer keeps its row with empty
    real-log scores and the reason, scores the twin run, and ranks the two that finished."""
    out = tmp_path / "transfer"
    command = ["transfer", "--log", str(REAL_LOG), "--channels", str(REAL_MAP),
               "--vehicle", "stanford-track-car", "--from-s", "151", "--to-s", "156",
               "--observer", "adaptive-ekf-zoh,fixed-ekf,track-ekf", "--out", str(out)]  # fmt: skip
    assert main(command) == 0
    table = pd.read_csv(out / "transfer.csv")
    assert list(table.columns[:6]) == [
        "observer", "beta_rmse_real_deg", "beta_rmse_twin_deg", "ratio_twin_over_real",
        "yaw_rate_rmse_real_deg_s", "yaw_rate_rmse_twin_deg_s",
    ]  # fmt: skip
    zoh = table.set_index("observer").loc["adaptive-ekf-zoh"]
    assert math.isnan(zoh.beta_rmse_real_deg) and math.isnan(zoh.ratio_twin_over_real)
    assert zoh.real_run.startswith("diverged at sample 56 (t = 151.56 s)")
    assert "cornering_stiffness_rear" in zoh.real_run
    assert zoh.twin_run == "ok" and zoh.beta_rmse_twin_deg > 0.0
    others = table[table.observer != "adaptive-ekf-zoh"]
    assert (others.real_run == "ok").all() and (others.twin_run == "ok").all()
    assert np.isfinite(others.ratio_twin_over_real).all()
    report = (out / "transfer.md").read_text()
    assert "| adaptive-ekf-zoh | diverged |" in report
    assert "(the 2 observers that finished on both logs)" in report
    assert "adaptive-ekf-zoh on the real log: diverged at sample 56" in report
    assert (out / "transfer.png").stat().st_size > 0


@pytest.mark.parametrize("seed", ["-1", "1.5", "one"])
def test_transfer_refuses_a_seed_that_is_not_an_integer_from_0(tmp_path, capsys, seed):
    """``--seed`` is an integer >= 0 as every other command's: one line, status 2, before the
    log is read (the log named here does not exist) and nothing written."""
    command = ["transfer", "--log", str(tmp_path / "absent.csv"), "--vehicle", "paper-sedan",
               "--out", str(tmp_path / "out"), "--seed", seed]  # fmt: skip
    with pytest.raises(SystemExit) as stopped:
        main(command)
    assert stopped.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert f"argument --seed: {seed!r}: expected an integer >= 0" in err, err
    assert list(tmp_path.iterdir()) == []


def test_api_transfer_refuses_a_negative_or_fractional_seed(tmp_path):
    absent = tmp_path / "absent.csv"
    with pytest.raises(ConfigError, match=r"^transfer: seed = -1: expected an integer >= 0$"):
        truthsim.transfer(absent, "paper-sedan", seed=-1, out=tmp_path / "out")
    with pytest.raises(TypeError, match=r"^transfer: seed = 1\.5: expected an integer >= 0"):
        truthsim.transfer(absent, "paper-sedan", seed=1.5, out=tmp_path / "out")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    "value, message",
    [
        (5.0, r"^--start cg_height=5: outside the fit's bounds 0\.15\.\.0\.8 m; expected a start"),
        (math.nan, r"^--start cg_height = nan: expected a finite number \[m\]$"),
        ("abc", r"^--start cg_height = 'abc': expected a number \[m\]$"),
    ],
)
def test_api_calibrate_names_a_bad_start_value_as_the_start(tmp_path, sedan_log, value, message):
    """A start value outside the fit's bounds, or not a number, is the --start's fault (not
    "the vehicle's value"): ConfigError before any truth run, nothing written."""
    path, _ = sedan_log
    out = tmp_path / "car" / "twin.yaml"
    with pytest.raises(ConfigError, match=message):
        truthsim.calibrate(path, "paper-sedan", "cg_height", out, start={"cg_height": value})
    assert not out.parent.exists()


def test_cli_calibrate_start_outside_its_bounds_is_one_line(tmp_path, capsys, sedan_log):
    path, _ = sedan_log
    out = tmp_path / "car.yaml"
    command = ["calibrate", "--log", str(path), "--vehicle", "paper-sedan", "--fit",
               "cg_height", "--start", "cg_height=5", "--out", str(out)]  # fmt: skip
    assert main(command) == 2
    err = capsys.readouterr().err.strip()
    assert err == ("truthsim calibrate: error: --start cg_height=5: outside the fit's bounds "
                   "0.15..0.8 m; expected a start value inside them")  # fmt: skip
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    "span, message",
    [
        ({"from_s": "1"}, r"^--from-s = '1': expected a number \[s\]$"),
        ({"to_s": math.inf}, r"^--to-s = inf: expected a finite number \[s\]$"),
        ({"from_s": True}, r"^--from-s = True: expected a number \[s\]$"),
    ],
)
def test_api_span_bounds_that_are_not_numbers_are_config_errors(tmp_path, sedan_log, span, message):
    """truthsim.replay / calibrate: a span bound that is not a finite number is the project's
    ConfigError naming the bound (not float()'s ValueError), and nothing is written."""
    path, _ = sedan_log
    with pytest.raises(ConfigError, match=message):
        truthsim.replay(path, "paper-sedan", **span)
    with pytest.raises(ConfigError, match=message):
        truthsim.replay(path, "paper-sedan", out=tmp_path / "replay", **span)
    with pytest.raises(ConfigError, match=message):
        truthsim.calibrate(path, "paper-sedan", "cg_height", tmp_path / "car.yaml", **span)
    assert list(tmp_path.iterdir()) == []


def test_a_gap_inside_the_span_is_refused_and_a_span_beside_it_is_not(tmp_path, sedan_log):
    """Speed missing for 0.5 s (NaN cells): the grid leaves those samples out, so a replay
    across them would integrate over the hole; refused (replay, calibrate) with the gap's
    times, nothing written. A span on one side of the gap is read as before."""
    path, _ = sedan_log
    log = pd.read_csv(path)
    time = log[signal_names.TIME]
    log.loc[(time > 3.0) & (time < 3.5), signal_names.SPEED] = np.nan
    gapped = tmp_path / "gapped.csv"
    log.to_csv(gapped, index=False)
    message = (r"gapped\.csv: no speed \[m/s\] data from t = 3 to 3\.5 s \(0\.50 s\) inside the "
               r"span 0-6 s; a replay needs every sample")  # fmt: skip
    with pytest.raises(ConfigError, match=message):
        truthsim.replay(gapped, "paper-sedan", out=tmp_path / "replay")
    with pytest.raises(ConfigError, match=message.replace("0-6 s", "1-5 s")):
        truthsim.calibrate(gapped, "paper-sedan", "cg_height", tmp_path / "car.yaml",
                           from_s=1.0, to_s=5.0)  # fmt: skip
    assert sorted(p.name for p in tmp_path.iterdir()) == ["gapped.csv"]
    inputs = read_replay_inputs(gapped)  # the grid keeps t <= 2.99 s and t >= 3.5 s
    assert inputs.span(0.5, 3.0).time[-1] == pytest.approx(2.99)
    assert inputs.span(3.5, 6.0).time[0] == pytest.approx(3.5)


def test_a_stop_inside_the_span_is_refused_with_its_time(tmp_path, sedan_log, capsys):
    """A log that slows to 0.5 m/s (a pit lane): the replay's speed hold and brakes would take
    the twin through zero speed into reversing (it then "lost control" at 179 deg of sideslip);
    replay, calibrate and transfer refuse the span up front, naming the time and the flags,
    nothing written; a span that ends before the stop replays."""
    path, _ = sedan_log
    log = pd.read_csv(path)
    time = log[signal_names.TIME]
    log.loc[(time > 4.0) & (time < 4.5), signal_names.SPEED] = 0.5
    stopping = tmp_path / "stopping.csv"
    log.to_csv(stopping, index=False)
    message = (r"stopping\.csv: the speed falls to 1 m/s or below at t = 4\.01 s \(0\.5 m/s\), "
               r"inside the span 0-6 s; a replay follows a moving car \(> 1 m/s\) and cannot "
               r"take it through a stop: end the span before it \(--to-s\) or start it after "
               r"\(--from-s\)$")  # fmt: skip
    with pytest.raises(ConfigError, match=message):
        truthsim.replay(stopping, "paper-sedan", out=tmp_path / "replay")
    with pytest.raises(ConfigError, match=message.replace("--", "--validate-").replace(
            "0-6 s", "3-6 s")):  # fmt: skip
        truthsim.calibrate(stopping, "paper-sedan", "cg_height", tmp_path / "car.yaml",
                           from_s=0.0, to_s=3.0, validate_from_s=3.0)  # fmt: skip
    assert main(["transfer", "--log", str(stopping), "--vehicle", "paper-sedan",
                 "--out", str(tmp_path / "transfer")]) == 2  # fmt: skip
    assert "the speed falls to 1 m/s or below at t = 4.01 s" in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["stopping.csv"]
    inputs = read_replay_inputs(stopping).span(0.0, 4.0)
    assert inputs.speed.min() > 1.0
    with pytest.raises(ConfigError, match=r"the speed at t = 4\.01 s is 0\.50 m/s; a replay "
                                          r"starts from a moving car \(> 1 m/s\): choose --from-s"):
        read_replay_inputs(stopping).span(4.01, 6.0)


@pytest.mark.parametrize(
    "call, message",
    [
        (lambda log, out: truthsim.replay(log, "paper-sedan", out=out, force="no"),
         r"^replay: force = 'no': expected True or False$"),
        (lambda log, out: truthsim.calibrate(log, "paper-sedan", "cg_height", out / "car.yaml",
                                             steer_disturbance="no"),
         r"^calibrate: steer_disturbance = 'no': expected True or False$"),
        (lambda log, out: truthsim.calibrate(log, "paper-sedan", "cg_height", out / "car.yaml",
                                             body_disturbance="no"),
         r"^calibrate: body_disturbance = 'no': expected True or False$"),
        (lambda log, out: truthsim.transfer(log, "paper-sedan", out=out, force=1),
         r"^transfer: force = 1: expected True or False$"),
        (lambda log, out: truthsim.tune("fixed-ekf", log, out=out, measured_noise="no"),
         r"^tune: measured_noise = 'no': expected True or False$"),
    ],
)  # fmt: skip
def test_api_flags_of_the_log_commands_are_true_or_false(tmp_path, call, message):
    """A flag given as "no" would have been truthy: TypeError before the log is read (it does
    not exist here) and nothing written."""
    with pytest.raises(TypeError, match=message):
        call(tmp_path / "absent.csv", tmp_path / "out")
    assert list(tmp_path.iterdir()) == []


def test_transfer_without_a_sideslip_channel_is_refused_before_the_replay(
    tmp_path, capsys, sedan_log
):
    """The real side of a transfer is scored against the log's sideslip: a log (or a map)
    without one gave a table of NaN; now one line before any work, nothing written."""
    path, _ = sedan_log
    frame = pd.read_csv(path)
    plain = tmp_path / "no-truth.csv"
    frame[list(signal_names.LOG_COLUMNS)].to_csv(plain, index=False)
    with pytest.raises(ConfigError, match=r"no-truth\.csv: transfer scores the observers on "
                       r"the real log against its sideslip channel, and it has no "
                       r"'true_sideslip \[rad\]' column"):  # fmt: skip
        truthsim.transfer(plain, "paper-sedan", observers=["fixed-ekf"], out=tmp_path / "out")
    no_truth_map = tmp_path / "map.yaml"
    no_truth_map.write_text(
        "time: {channel: 't [s]', unit: s}\nsignals:\n"
        "  steer_angle: {channel: 'steer_angle [rad]', unit: rad}\n"
        "  speed: {channel: 'speed [m/s]', unit: m/s}\n"
        "  yaw_rate: {channel: 'yaw_rate [rad/s]', unit: rad/s}\n"
        "  lateral_acceleration: {channel: 'lateral_acceleration [m/s^2]', unit: m/s^2}\n"
    )
    command = ["transfer", "--log", str(path), "--channels", str(no_truth_map), "--vehicle",
               "paper-sedan", "--observer", "fixed-ekf", "--out", str(tmp_path / "o")]  # fmt: skip
    assert main(command) == 2
    err = capsys.readouterr().err.strip()
    assert err.endswith("map.yaml maps none (expected an entry truth: sideslip)"), err
    assert len(err.splitlines()) == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == ["map.yaml", "no-truth.csv"]


@pytest.mark.parametrize(
    "validation, message",
    [
        ({"validate_from_s": 50.0}, r"^--validate-from-s 50: outside the log's span 0-6 s "),
        ({"validate_from_s": 4.0, "validate_to_s": 3.5},
         r"^--validate-from-s 4 --validate-to-s 3\.5: the span must be at least 1 s long"),
        ({"validate_to_s": "5"}, r"^--validate-to-s = '5': expected a number \[s\]$"),
    ],
)  # fmt: skip
def test_a_bad_validation_span_names_the_validation_options(tmp_path, sedan_log, validation,
                                                            message):  # fmt: skip
    path, _ = sedan_log
    with pytest.raises(ConfigError, match=message):
        truthsim.calibrate(path, "paper-sedan", "cg_height", tmp_path / "car.yaml", **validation)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("folder", ["car.yaml", "car_rear.tir", "car.calibration.md"])
def test_calibrate_refuses_a_folder_among_its_outputs_before_writing_any(tmp_path, sedan_log,
                                                                         folder):  # fmt: skip
    """The vehicle file, its report and two tyre files are written beside each other: a folder
    at any of those names was found only when its file was written, after the others."""
    path, _ = sedan_log
    (tmp_path / folder).mkdir()
    out = tmp_path / "car.yaml"
    with pytest.raises(ConfigError, match=rf"^--out {re.escape(str(out))}: "
                       rf"{re.escape(str(tmp_path / folder))} is a folder; "
                       r"expected a file name \(calibrate writes car\.yaml, "
                       r"car\.calibration\.md and car_front\.tir, car_rear\.tir\)$"):  # fmt: skip
        truthsim.calibrate(path, "paper-sedan", "cg_height", out)
    assert [p.name for p in tmp_path.iterdir()] == [folder]
    assert list((tmp_path / folder).iterdir()) == []


@pytest.mark.parametrize("command", ["replay", "transfer"])
def test_a_foreign_out_folder_is_refused_before_the_replay_runs(tmp_path, capsys, monkeypatch,
                                                                sedan_log, command):  # fmt: skip
    """--out a non-empty folder truthsim did not write (no --force): one line before the
    replay and the observers run (a transfer of a long span took minutes to say so)."""
    import truthsim.twin.commands as commands_module
    import truthsim.twin.transfer as transfer_module

    def no_replay(*args, **kwargs):
        raise AssertionError("the replay ran before --out was checked")

    monkeypatch.setattr(commands_module, "run_replay", no_replay)
    monkeypatch.setattr(transfer_module, "run_replay", no_replay)
    path, _ = sedan_log
    out = tmp_path / "out"
    out.mkdir()
    (out / "notes.txt").write_text("mine\n")
    argv = [command, "--log", str(path), "--vehicle", "paper-sedan", "--out", str(out)]
    if command == "transfer":
        argv += ["--observer", "fixed-ekf"]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert err == (f"truthsim {command}: error: --out {out}: a non-empty folder that truthsim "
                   "did not write; choose another folder, or pass --force to write into it "
                   "(truthsim deletes no file it did not write)")  # fmt: skip
    assert [p.name for p in out.iterdir()] == ["notes.txt"]


@pytest.mark.parametrize(
    "observers, message",
    [
        (["fixed-ekf", "ukf", "fixed-ekf"], r"^--observer fixed-ekf: named twice \(one row of "),
        (["learned-sideslip"], r"^--observer learned-sideslip: transfer runs each observer on "
                               r"its default settings, which this one cannot run on; leave it"),
    ],
)  # fmt: skip
def test_transfer_refuses_an_observer_twice_or_one_without_defaults(
    tmp_path, monkeypatch, observers, message
):
    """A name twice made two rows and tied ranks in ρ; learned-sideslip (a model file needed,
    which transfer cannot give) failed after the replay. Both before any work now."""
    import truthsim.twin.transfer as transfer_module

    def no_replay(*args, **kwargs):
        raise AssertionError("the replay ran before the observers were checked")

    monkeypatch.setattr(transfer_module, "run_replay", no_replay)
    log = tmp_path / "log.csv"
    log.write_text("t [s],true_sideslip [rad]\n0,0\n")
    with pytest.raises(ConfigError, match=message):
        truthsim.transfer(log, "paper-sedan", observers=observers, out=tmp_path / "out")
    assert [p.name for p in tmp_path.iterdir()] == ["log.csv"]


def test_cli_calibrate_start_named_twice_is_one_line(tmp_path, capsys):
    """The second value silently won; refused as --fit refuses a name twice (before the log,
    absent here, is read)."""
    command = ["calibrate", "--log", str(tmp_path / "absent.csv"), "--vehicle", "paper-sedan",
               "--fit", "cg_height", "--start", "cg_height=0.5,cg_height=0.6",
               "--out", str(tmp_path / "car.yaml")]  # fmt: skip
    assert main(command) == 2
    assert capsys.readouterr().err.strip() == (
        "truthsim calibrate: error: --start: cg_height named twice"
    )
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    "call, message",
    [
        (lambda tmp: truthsim.replay(3, "paper-sedan"),
         r"^replay: log = 3: expected the path of a measurement file"),
        (lambda tmp: truthsim.replay(tmp / "log.csv", "paper-sedan", channels=3),
         r"^replay: channels = 3: expected a channel-map file"),
        (lambda tmp: truthsim.calibrate(tmp / "log.csv", "paper-sedan", 3, tmp / "car.yaml"),
         r"^calibrate: fit = 3: expected a name \(str\) or a list of names$"),
        (lambda tmp: truthsim.calibrate(tmp / "log.csv", "paper-sedan", "cg_height", 3),
         r"^calibrate: out = 3: expected a vehicle file path \(\.yaml\)$"),
        (lambda tmp: truthsim.calibrate(tmp / "log.csv", "paper-sedan", "cg_height",
                                        tmp / "car.yaml", start=[("cg_height", 0.5)]),
         r"^calibrate: start = \[\('cg_height', 0\.5\)\]: expected a mapping of fitted names"),
        (lambda tmp: truthsim.transfer(tmp / "log.csv", 3),
         r"^transfer: vehicle = 3: expected a built-in vehicle name, a vehicle file or a "),
        (lambda tmp: truthsim.transfer(tmp / "log.csv", "paper-sedan", observers=[3]),
         r"^transfer: observers = \[3\]: expected a name \(str\) or a list of names$"),
        (lambda tmp: truthsim.tune("fixed-ekf", 3, out=tmp / "out"),
         r"^tune: on = 3: expected a log file or a suite"),
        (lambda tmp: truthsim.tune("fixed-ekf", tmp / "log.csv", out=tmp / "out",
                                   settings="best-settings.yaml"),
         r"^tune: settings = 'best-settings\.yaml': expected a mapping of setting names"),
        (lambda tmp: truthsim.train(tmp / "log.csv", tmp / "m.joblib", vehicle=3),
         r"^train: vehicle = 3: expected a built-in vehicle name"),
    ],
)  # fmt: skip
def test_api_log_commands_check_their_argument_types(tmp_path, call, message):
    """A wrong type is a TypeError naming the function and the argument, as estimate's
    (truthsim/api_arguments.py), not Python's own ('int' object is not iterable, expected
    str, bytes or os.PathLike object, dictionary update sequence ...); nothing written."""
    with pytest.raises(TypeError, match=message):
        call(tmp_path)
    assert list(tmp_path.iterdir()) == []


def test_one_front_wheel_steer_input_alone_is_refused(tmp_path, sedan_log):
    """A map naming steer_angle_front_left but not _right was replayed on steer_angle with
    the left channel silently unused; refused now, nothing written."""
    path, _ = sedan_log
    half = tmp_path / "half.channels.yaml"
    half.write_text(
        "time: {channel: 't [s]', unit: s}\nsignals:\n"
        "  steer_angle: {channel: 'steer_angle [rad]', unit: rad}\n"
        "  speed: {channel: 'speed [m/s]', unit: m/s}\n"
        "  yaw_rate: {channel: 'yaw_rate [rad/s]', unit: rad/s}\n"
        "  lateral_acceleration: {channel: 'lateral_acceleration [m/s^2]', unit: m/s^2}\n"
        "inputs:\n  steer_angle_front_right: {channel: 'steer_angle [rad]', unit: rad}\n"
    )
    with pytest.raises(ConfigError, match=rf"^{re.escape(str(half))}: inputs: "
                       r"steer_angle_front_right without steer_angle_front_left; map both "
                       r"front wheels' steer angles, or neither"):  # fmt: skip
        truthsim.replay(path, "paper-sedan", channels=half, out=tmp_path / "out")
    assert [p.name for p in tmp_path.iterdir()] == ["half.channels.yaml"]


def test_calibrate_refuses_to_write_over_its_own_input(tmp_path, sedan_log):
    """--out the starting vehicle file, or a name whose tyre file is the start's tyre file:
    the next run of the same command would start from its own result (tyre scales
    compounding). Refused before the log is read, the inputs untouched."""
    import yaml

    path, _ = sedan_log
    sedan = load_vehicle("paper-sedan")
    data = yaml.safe_load((REPO / "truthsim/vehicles/paper-sedan.yaml").read_text())
    (tmp_path / "car_front.tir").write_text(Path(sedan.two_track.tyre_front).read_text())
    (tmp_path / "car_rear.tir").write_text(Path(sedan.two_track.tyre_rear).read_text())
    data["two_track"].update(tyre_front="car_front.tir", tyre_rear="car_rear.tir")
    start = tmp_path / "start.yaml"
    start.write_text(yaml.safe_dump(data))
    before = {p.name: p.read_bytes() for p in tmp_path.iterdir()}
    for out, overwritten in ((start, "start.yaml"), (tmp_path / "car.yaml", "car_front.tir")):
        with pytest.raises(ConfigError, match=rf"^--out {re.escape(str(out))}: calibrate would "
                           rf"write {overwritten} over its own input "):  # fmt: skip
            truthsim.calibrate(path, start, "gyro_bias_deg_s", out)
    assert {p.name: p.read_bytes() for p in tmp_path.iterdir()} == before
    with pytest.raises(ConfigError, match="over its own input"):
        truthsim.calibrate(path, "paper-sedan", "gyro_bias_deg_s",
                           REPO / "truthsim/vehicles/paper-sedan.yaml")  # fmt: skip


def test_replay_seed_sets_the_twin_logs_draws(tmp_path, sedan_log):
    """``truthsim replay --seed N`` (API ``seed=``) draws the twin log's sensor noise with
    seed N, as ``transfer --seed`` does; the truth does not depend on it, the readings do,
    and the default is seed 1."""
    path, _ = sedan_log
    default = truthsim.replay(path, "paper-sedan").log
    assert main(["replay", "--log", str(path), "--vehicle", "paper-sedan", "--seed", "2",
                 "--out", str(tmp_path / "two"), "--no-figures"]) == 0  # fmt: skip
    written = pd.read_csv(tmp_path / "two" / "twin.csv")
    second = truthsim.replay(path, "paper-sedan", seed=2).log
    np.testing.assert_allclose(written[signal_names.YAW_RATE], second[signal_names.YAW_RATE],
                               rtol=1e-9, atol=1e-12)  # fmt: skip
    truth_column = signal_names.TRUE_PREFIX + signal_names.SIDESLIP
    np.testing.assert_array_equal(second[truth_column], default[truth_column])
    assert not np.allclose(second[signal_names.YAW_RATE], default[signal_names.YAW_RATE])
    one = truthsim.replay(path, "paper-sedan", seed=1).log
    np.testing.assert_array_equal(one[signal_names.YAW_RATE], default[signal_names.YAW_RATE])
    with pytest.raises(ConfigError, match=r"^replay: seed = -1: expected an integer >= 0$"):
        truthsim.replay(path, "paper-sedan", seed=-1)
