"""The realistic sensor errors and the road bank / body roll of the 7-DOF truth (issue #14
part 3), each against its closed form: steer offset, latency (a sine's phase), bias random
walk (variance σ² t over many seeds), accelerometer lever arm (x ṙ − y r²), gravity share
g sin(φ + θ), the INS-like sideslip reference; the bank in the lateral equation (numpy and
compiled alike, a batch of one bitwise the single run) and the steady state on a banked road
against the linear single-track closed form; the keys at the edge (vehicle file, suite,
case, CLI, API) and their one-line errors; and that the defaults keep every old log."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

import truthsim
from maneuvers import SinePassing, StepSteer
from truthsim.cli import main
from truthsim.core.signal_names import (
    LATERAL_ACCELERATION,
    SIDESLIP,
    SPEED,
    STEER_ANGLE,
    TIME,
    YAW_ACCELERATION,
    YAW_RATE,
)
from truthsim.errors import ConfigError
from truthsim.models.base import ROAD_BANK_ANGLE, ROLL_ANGLE, ControlInput, RoadBank
from truthsim.models.registry import make_truth_model
from truthsim.models.two_track import N_STATES, TwoTrackModel
from truthsim.pipeline.batch import Run, simulate_many
from truthsim.pipeline.sensors import (
    EXACT_SIDESLIP,
    SENSOR_KEYS,
    SensorSettings,
    measure,
    scoring_reference,
    sensor_settings_for,
    sensor_settings_from_mapping,
)
from truthsim.pipeline.simulate import SimulationSettings, simulate
from truthsim.pipeline.suite import suite_from_mapping
from truthsim.vehicle import BUILTIN_DIR, GRAVITY, load_vehicle, vehicle_from_mapping

from .test_two_track_kernel import RATE_FLOOR, RELATIVE, random_states

VEHICLE = load_vehicle("paper-sedan")
RATIO = VEHICLE.steering_ratio
QUIET = SensorSettings(gyro_noise_std=0.0, accelerometer_noise_std=0.0)


def synthetic_truth(
    duration: float = 10.0, rate: float = 100.0, omega: float = 2.0
) -> pd.DataFrame:
    """A truth frame with known signals: r = A sin ωt (ṙ its derivative), a_y = 3 cos ωt,
    δ = 0.02 sin ωt, v = 20 + t, β = 0.01 sin ωt."""
    time = np.arange(int(round(duration * rate)) + 1) / rate
    amplitude = 0.3
    return pd.DataFrame(
        {
            TIME: time,
            SIDESLIP: 0.01 * np.sin(omega * time),
            YAW_RATE: amplitude * np.sin(omega * time),
            LATERAL_ACCELERATION: 3.0 * np.cos(omega * time),
            YAW_ACCELERATION: amplitude * omega * np.cos(omega * time),
            STEER_ANGLE: 0.02 * np.sin(omega * time),
            SPEED: 20.0 + time,
        }
    )


# ---------------------------------------------------------------- the defaults keep old logs


def test_without_the_new_errors_the_log_is_the_old_model_bit_for_bit():
    truth = synthetic_truth()
    settings = SensorSettings(
        gyro_bias=0.01, accelerometer_bias=0.2, steer_angle_noise_std=1e-3, speed_noise_std=0.1
    )
    log = measure(truth, settings, seed=(3, 4, 1))
    # the model as it was: four draws in this order, then signal + bias + noise
    rng = np.random.default_rng((3, 4, 1))
    n = len(truth)
    gyro, acc, steer, speed = (rng.normal(0.0, s, n) for s in (
        settings.gyro_noise_std, settings.accelerometer_noise_std,
        settings.steer_angle_noise_std, settings.speed_noise_std,
    ))  # fmt: skip
    np.testing.assert_array_equal(
        log[STEER_ANGLE], truth[STEER_ANGLE] + steer
    )
    np.testing.assert_array_equal(log[SPEED], truth[SPEED] + speed)
    np.testing.assert_array_equal(
        log[YAW_RATE], truth[YAW_RATE] + 0.01 + gyro
    )
    np.testing.assert_array_equal(
        log[LATERAL_ACCELERATION], truth[LATERAL_ACCELERATION] + 0.2 + acc
    )
    assert scoring_reference(truth, settings, (3, 4, 1)) is truth


def test_every_error_on_is_deterministic_for_a_seed():
    settings = sensor_settings_from_mapping({key: 0.05 for key in SENSOR_KEYS})
    truth = synthetic_truth()
    first, again, other = (measure(truth, settings, seed=s) for s in (5, 5, 6))
    assert first.equals(again)
    assert not np.array_equal(first[YAW_RATE], other[YAW_RATE])
    np.testing.assert_array_equal(
        scoring_reference(truth, settings, 5)[SIDESLIP],
        scoring_reference(truth, settings, 5)[SIDESLIP],
    )


# ---------------------------------------------------------------- each error, its closed form


def test_steer_offset_is_added_to_the_commanded_angle():
    truth = synthetic_truth()
    log = measure(truth, SensorSettings(steer_angle_offset=math.radians(0.4)), seed=1)
    np.testing.assert_allclose(
        log[STEER_ANGLE] - truth[STEER_ANGLE],
        math.radians(0.4),
        rtol=0,
        atol=1e-15,
    )


def test_braking_offset_shifts_the_steer_reading_by_the_deceleration():
    """k_b = −0.04 deg per m/s²: the reading is δ + k_b max(−a_x, 0) to round-off, with a_x
    the truth's longitudinal_acceleration (a sine of ±6 m/s²: the shift only while braking),
    after gain and offset; replay's inverse gives δ back; a truth without the column (a
    constant-speed linear truth) reads δ unchanged."""
    from truthsim.models.two_track_truth import LONGITUDINAL_ACCELERATION
    from truthsim.pipeline.sensors import steer_angle_from_reading

    truth = synthetic_truth()
    longitudinal = 6.0 * np.sin(0.7 * truth[TIME].to_numpy())
    braking = truth.assign(**{LONGITUDINAL_ACCELERATION: longitudinal})
    k_b = math.radians(-0.04)
    settings = SensorSettings(steer_angle_braking_offset=k_b, steer_angle_gain=1.1,
                              steer_angle_offset=math.radians(0.2))  # fmt: skip
    log = measure(braking, settings, seed=1)
    expected = (1.1 * truth[STEER_ANGLE] + math.radians(0.2)
                + k_b * np.maximum(-longitudinal, 0.0))  # fmt: skip
    np.testing.assert_allclose(log[STEER_ANGLE], expected, rtol=0, atol=1e-15)
    shift = log[STEER_ANGLE] - (1.1 * truth[STEER_ANGLE] + math.radians(0.2))
    assert shift[longitudinal > 0].abs().max() < 1e-15
    assert math.degrees(shift.min()) == pytest.approx(-0.04 * 6.0, rel=1e-3)
    back = steer_angle_from_reading(log[STEER_ANGLE].to_numpy(), longitudinal, 1.1,
                                    math.radians(0.2), k_b)  # fmt: skip
    np.testing.assert_allclose(back, truth[STEER_ANGLE], rtol=0, atol=1e-15)
    constant_speed = measure(truth, settings, seed=1)
    unshifted = 1.1 * truth[STEER_ANGLE] + math.radians(0.2)
    np.testing.assert_allclose(constant_speed[STEER_ANGLE], unshifted, rtol=0, atol=1e-15)
    key = "steer_angle_braking_offset_deg_per_m_s2"
    assert sensor_settings_from_mapping({key: -0.04}).steer_angle_braking_offset == k_b


def test_latency_shifts_a_sine_by_omega_times_the_latency():
    omega = 2.0
    truth = synthetic_truth(omega=omega)
    time = truth[TIME].to_numpy()
    on_grid = measure(truth, SensorSettings(gyro_noise_std=0.0, gyro_latency=0.05), seed=1)
    late = time >= 0.05
    np.testing.assert_allclose(  # 5 samples: exact on the grid
        on_grid[YAW_RATE][late], 0.3 * np.sin(omega * (time[late] - 0.05)), atol=1e-14
    )
    assert np.all(
        on_grid[YAW_RATE][~late] == truth[YAW_RATE].iloc[0]
    )  # held
    # off the grid: linear interpolation, within A ω² Δt² / 8 of the shifted sine
    latency = 0.0137
    log = measure(truth, SensorSettings(gyro_noise_std=0.0, gyro_latency=latency), seed=1)
    late = time >= latency
    error = log[YAW_RATE][late] - 0.3 * np.sin(omega * (time[late] - latency))
    assert np.max(np.abs(error)) <= 0.3 * omega**2 * 0.01**2 / 8 + 1e-15
    # the phase of the sine measured by least squares on sin, cos: ω τ
    design = np.column_stack([np.sin(omega * time[late]), np.cos(omega * time[late])])
    (a, b), *_ = np.linalg.lstsq(design, log[YAW_RATE][late].to_numpy(), rcond=None)
    assert math.atan2(-b, a) == pytest.approx(omega * latency, rel=1e-4)
    # every channel has its own latency
    each = SensorSettings(
        gyro_noise_std=0.0, accelerometer_noise_std=0.0, steer_angle_latency=0.02,
        speed_latency=0.03, accelerometer_latency=0.04,
    )  # fmt: skip
    log = measure(truth, each, seed=1)
    for column, lag in (
        (STEER_ANGLE, 2), (SPEED, 3), (LATERAL_ACCELERATION, 4), (YAW_RATE, 0),
    ):  # fmt: skip
        np.testing.assert_allclose(
            log[column].to_numpy()[lag:], truth[column].to_numpy()[: len(truth) - lag], atol=1e-12
        )


def test_bias_random_walk_variance_grows_as_sigma_squared_t():
    truth = synthetic_truth(duration=20.0, rate=50.0)
    time = truth[TIME].to_numpy()
    density_gyro = math.radians(0.05)  # rad/s/√s
    settings = SensorSettings(
        gyro_noise_std=0.0, accelerometer_noise_std=0.0, gyro_bias=0.002,
        accelerometer_bias=-0.1, gyro_bias_random_walk=density_gyro,
        accelerometer_bias_random_walk=0.02,
    )  # fmt: skip
    seeds = 600
    gyro = np.empty((seeds, time.size))
    acc = np.empty((seeds, time.size))
    for seed in range(seeds):
        log = measure(truth, settings, seed=seed)
        gyro[seed] = log[YAW_RATE] - truth[YAW_RATE]
        acc[seed] = (
            log[LATERAL_ACCELERATION] - truth[LATERAL_ACCELERATION]
        )
    assert np.all(gyro[:, 0] == pytest.approx(0.002)) and np.all(acc[:, 0] == pytest.approx(-0.1))
    # sample variance of 600 draws: relative standard error √(2/599) = 5.8 %; 4 σ bands
    for errors, density, constant in ((gyro, density_gyro, 0.002), (acc, 0.02, -0.1)):
        for k in (time.size // 4, time.size // 2, time.size - 1):
            assert np.var(errors[:, k], ddof=1) == pytest.approx(density**2 * time[k], rel=0.24)
            standard_error = density * math.sqrt(time[k] / seeds)
            assert abs(np.mean(errors[:, k]) - constant) < 4 * standard_error
    # independent increments: the walk over [T/2, T] is uncorrelated with the walk up to T/2
    half = time.size // 2
    correlation = np.corrcoef(gyro[:, half] - 0.002, gyro[:, -1] - gyro[:, half])[0, 1]
    assert abs(correlation) < 4 / math.sqrt(seeds)


def test_gauss_markov_error_has_its_variance_and_autocorrelation():
    """The Gauss-Markov error's exact discretisation: variance σ² from the first sample on
    and autocorrelation exp(−Δt/τ) at lags τ/2, τ, 2τ (one long realisation: 10⁵ samples,
    about 670 correlation times; tolerance several standard errors)."""
    from truthsim.pipeline.sensors import gauss_markov

    time = np.arange(100_000) * 0.01
    std, tau = 0.3, 1.5
    process = gauss_markov(time, std, tau, np.random.default_rng(3).standard_normal(time.size))
    assert np.var(process) == pytest.approx(std**2, rel=0.12)
    for lag_s in (0.75, 1.5, 3.0):
        lag = int(round(lag_s / 0.01))
        correlation = np.mean(process[:-lag] * process[lag:]) / np.var(process)
        assert correlation == pytest.approx(math.exp(-lag_s / tau), abs=0.06)
    # the first sample is already stationary (σ ξ_0), and σ = 0 gives zeros
    starts = [gauss_markov(time[:3], std, tau, np.random.default_rng(s).standard_normal(3))[0]
              for s in range(2000)]  # fmt: skip
    assert np.std(starts) == pytest.approx(std, rel=0.08)
    assert not np.any(gauss_markov(time, 0.0, tau, np.ones(time.size)))


def test_markov_errors_come_after_every_other_draw():
    """measure with the Gauss-Markov errors on: the log without them plus exactly the
    processes of the draws that follow the random-walk steps (gyro's first)."""
    from truthsim.pipeline.sensors import gauss_markov

    truth = synthetic_truth()
    time = truth[TIME].to_numpy()
    plain = SensorSettings(gyro_bias=0.01)
    coloured = SensorSettings(gyro_bias=0.01, gyro_error_markov_std=0.02,
                              gyro_error_markov_time=0.8, accelerometer_error_markov_std=0.3,
                              accelerometer_error_markov_time=2.0)  # fmt: skip
    base, log = measure(truth, plain, seed=9), measure(truth, coloured, seed=9)
    rng = np.random.default_rng(9)
    n = len(truth)
    for _ in range(4):
        rng.normal(0.0, 1.0, n)
    rng.standard_normal(n - 1), rng.standard_normal(n - 1)
    gyro_error = gauss_markov(time, 0.02, 0.8, rng.standard_normal(n))
    accelerometer_error = gauss_markov(time, 0.3, 2.0, rng.standard_normal(n))
    np.testing.assert_allclose(log[YAW_RATE] - base[YAW_RATE], gyro_error, atol=1e-12)
    np.testing.assert_allclose(log[LATERAL_ACCELERATION] - base[LATERAL_ACCELERATION],
                               accelerometer_error, atol=1e-12)  # fmt: skip
    np.testing.assert_array_equal(log[STEER_ANGLE], base[STEER_ANGLE])


def test_lever_arm_adds_x_times_yaw_acceleration_and_minus_y_times_yaw_rate_squared():
    truth = synthetic_truth()
    yaw_rate, yaw_acceleration = truth[YAW_RATE], truth[YAW_ACCELERATION]
    settings = SensorSettings(
        gyro_noise_std=0.0, accelerometer_noise_std=0.0, accelerometer_position_x=1.2,
        accelerometer_position_y=-0.4,
    )  # fmt: skip
    log = measure(truth, settings, seed=1)
    expected = truth[LATERAL_ACCELERATION] + 1.2 * yaw_acceleration + 0.4 * yaw_rate**2
    np.testing.assert_allclose(log[LATERAL_ACCELERATION], expected, rtol=0, atol=1e-14)
    # without a yaw_acceleration column: central differences of r, error ≤ x A ω³ Δt² / 6
    # inside (one-sided at the two ends: ≤ x A ω² Δt / 2)
    bare = truth.drop(columns=[YAW_ACCELERATION])
    log = measure(bare, settings, seed=1)
    error = np.abs(log[LATERAL_ACCELERATION] - expected).to_numpy()
    assert np.max(error[1:-1]) <= 1.2 * 0.3 * 2.0**3 * 0.01**2 / 6 * 1.01
    assert np.max(error[[0, -1]]) <= 1.2 * 0.3 * 2.0**2 * 0.01 / 2 * 1.01


def test_roll_and_bank_add_their_gravity_share():
    truth = synthetic_truth()
    roll = 0.04 * np.cos(2.0 * truth[TIME])
    bank = math.radians(-3.0)
    tilted = truth.assign(**{ROLL_ANGLE: roll, ROAD_BANK_ANGLE: bank})
    log = measure(tilted, QUIET, seed=1)
    np.testing.assert_allclose(
        log[LATERAL_ACCELERATION] - truth[LATERAL_ACCELERATION],
        GRAVITY * np.sin(roll + bank), rtol=0, atol=1e-14,
    )  # fmt: skip
    # the figure: about 0.17 m/s² per degree of roll
    assert GRAVITY * math.sin(math.radians(1.0)) == pytest.approx(0.171, abs=1e-3)


def test_sideslip_reference_error_leaves_the_truth_and_the_sensor_draws_alone():
    truth = synthetic_truth(duration=100.0)
    settings = sensor_settings_from_mapping(
        {"sideslip_reference_bias_deg": 0.15, "sideslip_reference_noise_std_deg": 0.1}
    )
    reference = scoring_reference(truth, settings, (7, 1))
    error = np.degrees(reference[SIDESLIP] - truth[SIDESLIP])
    assert error.mean() == pytest.approx(0.15, abs=4 * 0.1 / math.sqrt(len(truth)))
    assert error.std() == pytest.approx(0.1, rel=0.05)
    assert truth[SIDESLIP].equals(
        synthetic_truth(duration=100.0)[SIDESLIP]
    )
    assert reference.drop(columns=[SIDESLIP]).equals(
        truth.drop(columns=[SIDESLIP])
    )
    assert measure(truth, settings, (7, 1)).equals(measure(truth, SensorSettings(), (7, 1)))
    # its own stream: not the gyro's noise
    gyro_noise = measure(truth, SensorSettings(gyro_noise_std=1.0), (7, 1))[YAW_RATE]
    assert abs(np.corrcoef(gyro_noise - truth[YAW_RATE], error)[0, 1]) < 0.05


# ---------------------------------------------------------------- keys at the edge


def test_every_key_maps_to_its_field_in_si_units():
    settings = sensor_settings_from_mapping({key: 2.0 for key in SENSOR_KEYS})
    for key, (name, _) in SENSOR_KEYS.items():
        expected = math.radians(2.0) if "_deg" in key else 2.0
        assert getattr(settings, name) == pytest.approx(expected), key
    # the 17 of issue #14, steer_angle_gain, the two channels' Gauss-Markov std and time,
    # the steer reading's braking offset
    assert len(SENSOR_KEYS) == 23


@pytest.mark.parametrize(
    "mapping, message",
    [
        (
            {"gyro_latency": 0.01},
            r"unknown key sensors.gyro_latency \(did you mean 'gyro_latency_s'",
        ),
        ({"gyro_latency_s": -0.01}, r"sensors.gyro_latency_s = -0.01: expected a number >= 0"),
        ({"accelerometer_position_x_m": "front"}, r"sensors.accelerometer_position_x_m = 'front'"),
        ({"gyro_bias_random_walk_deg_s_per_sqrt_s": -1}, r"random_walk_deg_s_per_sqrt_s = -1"),
        ({"steer_angle_offset_deg": float("nan")}, r"steer_angle_offset_deg = nan"),
        ({"gyro_error_markov_std_deg_s": 0.5}, r"gyro_error_markov_time = 0.0: expected a "
         r"correlation time > 0 s"),
        ({"accelerometer_error_markov_time_s": -1},
         r"markov_time_s = -1.0: expected a number >= 0"),
    ],
)
def test_bad_sensor_keys_are_one_line_naming_the_key(mapping, message):
    with pytest.raises(ConfigError, match=message) as caught:
        sensor_settings_from_mapping(mapping)
    assert "\n" not in str(caught.value)


def test_vehicle_file_section_then_suite_then_case(tmp_path):
    text = (BUILTIN_DIR / "paper-sedan.yaml").read_text()
    path = tmp_path / "car.yaml"
    path.write_text(text + "\nsensors: {gyro_latency_s: 0.02, steer_angle_offset_deg: 0.5}\n")
    car = load_vehicle(path)
    assert car.sensors == {"gyro_latency_s": 0.02, "steer_angle_offset_deg": 0.5}
    merged = sensor_settings_for(car, {"gyro_latency_s": 0.03}, {"steer_angle_offset_deg": 0.1})
    assert merged.gyro_latency == 0.03
    assert merged.steer_angle_offset == pytest.approx(math.radians(0.1))
    assert sensor_settings_for(car).gyro_latency == 0.02
    assert sensor_settings_for(VEHICLE) == SensorSettings()
    path.write_text(text + "\nsensors: {gyro_latncy_s: 0.02}\n")
    with pytest.raises(ConfigError, match=r"car.yaml: unknown key sensors.gyro_latncy_s"):
        load_vehicle(path)


def _suite(case: dict, truth: str = "two-track-7dof") -> dict:
    return {
        "vehicle": "paper-sedan", "truth": truth, "seeds": [1], "observers": ["fixed-ekf"],
        "cases": [{"name": "c", "maneuver": {"type": "step-steer", "speed_kph": 50}, **case}],
    }  # fmt: skip


def test_suite_cases_take_sensors_and_a_road_bank(tmp_path):
    suite = suite_from_mapping(
        _suite({"sensors": {"gyro_latency_s": 0.01}, "road_bank_angle_deg": 2.0}),
        tmp_path / "s.yaml",
    )
    assert suite.cases[0].sensors == {"gyro_latency_s": 0.01}
    assert suite.cases[0].road_bank == RoadBank.constant(math.radians(2.0))
    trace = tmp_path / "bank.csv"
    trace.write_text("t [s],road_bank_angle [deg]\n0,0\n2,3\n")
    suite = suite_from_mapping(_suite({"road_bank_trace": "bank.csv"}), tmp_path / "s.yaml")
    assert suite.cases[0].road_bank.at(1.0) == pytest.approx(math.radians(1.5))


@pytest.mark.parametrize(
    "case, truth, message",
    [
        ({"road_bank_angle_deg": 2.0}, "linear-single-track", "takes no road bank"),
        ({"road_bank_angle_deg": 50.0}, "two-track-7dof", "within ±45 deg"),
        ({"road_bank_angle_deg": 1, "road_bank_trace": "b.csv"}, "two-track-7dof", "both given"),
        ({"road_bank_trace": "missing.csv"}, "two-track-7dof", "road_bank_trace = .*no such file"),
        ({"sensors": {"gyro_lag_s": 1}}, "two-track-7dof", r"unknown key cases\[0\] \(c\).sensors"),
        ({"road_bank_angle": 2.0}, "two-track-7dof", "did you mean 'road_bank_angle_deg'"),
    ],
)
def test_bad_case_keys_are_one_clear_line(tmp_path, case, truth, message):
    with pytest.raises(ConfigError, match=message) as caught:
        suite_from_mapping(_suite(case, truth), tmp_path / "s.yaml")
    assert "\n" not in str(caught.value)


@pytest.mark.parametrize(
    "text, message",
    [
        ("time,bank\n0,1\n", "expected the columns 't \\[s\\]' and 'road_bank_angle \\[deg\\]'"),
        ("t [s],road_bank_angle [deg]\n0,1\n0,2\n", "must increase strictly \\(row 1"),
        ("t [s],road_bank_angle [deg]\n0,x\n", "every value must be a finite number"),
    ],
)
def test_bad_bank_traces_name_the_file(tmp_path, text, message):
    path = tmp_path / "bank.csv"
    path.write_text(text)
    with pytest.raises(ConfigError, match=message):
        RoadBank.from_csv(path)


def test_roll_gradient_is_an_optional_non_negative_number():
    data = {**_vehicle_mapping(), "two_track": {**_vehicle_mapping()["two_track"]}}
    data["two_track"]["roll_gradient_deg_per_g"] = -2.0
    with pytest.raises(ConfigError, match="roll_gradient_deg_per_g = -2.0"):
        vehicle_from_mapping(data, base_dir=BUILTIN_DIR)
    data["two_track"]["roll_gradient_deg_per_g"] = 4
    car = vehicle_from_mapping(data, base_dir=BUILTIN_DIR)
    assert car.two_track.roll_gradient_deg_per_g == 4.0
    assert VEHICLE.two_track.roll_gradient_deg_per_g is None


def _vehicle_mapping() -> dict:
    from truthsim.config import read_yaml

    return read_yaml(BUILTIN_DIR / "paper-sedan.yaml")


# ---------------------------------------------------------------- the 7-DOF truth


def _with_roll_gradient(gradient: float):
    data = _vehicle_mapping()
    data["two_track"]["roll_gradient_deg_per_g"] = gradient
    return vehicle_from_mapping(data, base_dir=BUILTIN_DIR)


def test_bank_adds_minus_g_sin_theta_to_the_lateral_equation_numpy_and_compiled():
    bank = math.radians(4.0)
    flat = TwoTrackModel(VEHICLE)
    banked = TwoTrackModel(VEHICLE, road_bank=RoadBank.constant(bank))
    states, controls = random_states(np.random.default_rng(11), 200)
    for state, control in zip(states, controls, strict=True):
        reference = banked.reference_derivatives(0.0, state, control)
        expected = flat.reference_derivatives(0.0, state, control)
        expected[1] -= GRAVITY * math.sin(bank)
        np.testing.assert_array_equal(np.delete(reference, 1), np.delete(expected, 1))
        assert reference[1] == pytest.approx(expected[1], rel=1e-14, abs=1e-12)
        compiled = banked.derivatives(0.0, state, control)
        np.testing.assert_array_less(
            np.abs(compiled - reference), RELATIVE * (np.abs(reference) + RATE_FLOOR)
        )
    assert N_STATES == states.shape[1]


def test_a_bank_trace_is_read_at_the_time_of_the_right_hand_side():
    trace = RoadBank((0.0, 10.0), (0.0, math.radians(5.0)))
    model = TwoTrackModel(VEHICLE, road_bank=trace)
    assert model.bank_lateral_gravity(4.0) == pytest.approx(GRAVITY * math.sin(math.radians(2.0)))
    assert model.bank_lateral_gravity(-1.0) == 0.0
    assert model.bank_lateral_gravity(20.0) == pytest.approx(GRAVITY * math.sin(math.radians(5)))
    state = model.initial_state(20.0)
    control = ControlInput(0.0, 20.0)
    difference = model.derivatives(4.0, state, control) - TwoTrackModel(VEHICLE).derivatives(
        4.0, state, control
    )
    assert difference[1] == pytest.approx(-GRAVITY * math.sin(math.radians(2.0)), rel=1e-12)


@pytest.fixture(scope="module")
def banked_straight_run():
    """20 m/s, zero steer, on a road banked 3 deg (right side lower), roll gradient 5 deg/g."""
    car = _with_roll_gradient(5.0)
    model = make_truth_model("two-track-7dof", car, road_bank=RoadBank.constant(math.radians(3)))
    maneuver = StepSteer(speed=20.0, amplitude=0.0, duration=8.0)
    truth = simulate(model, maneuver, RATIO, SimulationSettings(steer_noise_std=0.0))
    return car, model, truth


def test_steady_state_on_a_bank_with_zero_steer_matches_the_closed_form(banked_straight_run):
    car, model, truth = banked_straight_run
    bank = math.radians(3.0)
    last = truth.iloc[-1]
    speed = last[SPEED]
    # steady: v̇_y = ṙ = 0, the tyres carry f_y = v_x r + g sin θ and no yaw moment
    assert abs(last[YAW_ACCELERATION]) < 1e-6
    lateral_forces = sum(last[f"lateral_force_{w} [N]"] for w in ("fl", "fr", "rl", "rr"))
    specific_force = last[LATERAL_ACCELERATION] + GRAVITY * math.sin(bank)
    assert lateral_forces == pytest.approx(car.mass * specific_force, rel=1e-6)
    assert last[LATERAL_ACCELERATION] == pytest.approx(
        speed * last[YAW_RATE], rel=1e-6
    )
    # the linear single-track closed form with the static axle stiffness C_f, C_r:
    # K = M (b/C_f − a/C_r) / L, r = −K v g sin θ / (L + K v²), f_y = g sin θ L / (L + K v²)
    front, rear = model.static_cornering_stiffness()
    a, b, length = car.cg_to_front_axle, car.cg_to_rear_axle, car.wheelbase
    gradient = car.mass * (b / front - a / rear) / length
    yaw_rate = -gradient * speed * GRAVITY * math.sin(bank) / (length + gradient * speed**2)
    force = GRAVITY * math.sin(bank) * length / (length + gradient * speed**2)
    assert gradient > 0 and yaw_rate < 0  # an understeering car turns down the slope
    assert last[YAW_RATE] == pytest.approx(yaw_rate, rel=0.01)  # measured: 0.2 %
    assert specific_force == pytest.approx(force, rel=0.002)  # measured: 0.03 %
    # the columns: bank and roll φ = K f_y / g (right side down for f_y > 0)
    assert np.all(truth[ROAD_BANK_ANGLE] == bank)
    assert last[ROLL_ANGLE] == pytest.approx(math.radians(5.0) * specific_force / GRAVITY)
    assert last[ROLL_ANGLE] > 0
    # what a body-fixed accelerometer reads: a_y + g sin(φ + θ)
    log = measure(truth, QUIET, seed=1)
    assert log[LATERAL_ACCELERATION].iloc[-1] == pytest.approx(
        last[LATERAL_ACCELERATION] + GRAVITY * math.sin(last[ROLL_ANGLE] + bank),
        rel=1e-12,
    )
    # the loads followed the specific force, not the kinematic a_y
    loop = truth["load_transfer_lateral_acceleration_lag [m/s^2]"].iloc[-1]
    assert abs(loop) < 1e-6


def test_a_flat_road_and_no_roll_gradient_add_no_column():
    assert TwoTrackModel(VEHICLE).signals.columns == TwoTrackModel.signals.columns
    banked = TwoTrackModel(VEHICLE, road_bank=RoadBank.constant(0.01))
    rolled = TwoTrackModel(_with_roll_gradient(4.0))
    assert banked.signals.columns[-1] == ROAD_BANK_ANGLE
    assert rolled.signals.columns[-1] == ROLL_ANGLE
    assert ROLL_ANGLE not in banked.signals.columns


def test_a_banked_batch_of_one_is_the_single_run():
    model = TwoTrackModel(VEHICLE, road_bank=RoadBank((0.0, 1.5), (0.0, math.radians(4.0))))
    run = Run(SinePassing(duration=1.5), SimulationSettings(seed=5))
    (batched,) = simulate_many(model, [run], RATIO)
    single = simulate(model, run.maneuver, RATIO, run.settings)
    assert batched.equals(single)
    flat = simulate(TwoTrackModel(VEHICLE), run.maneuver, RATIO, run.settings)
    assert single[YAW_RATE].iloc[-1] != flat[YAW_RATE].iloc[-1]


def test_other_truth_models_refuse_a_bank():
    with pytest.raises(ConfigError, match="takes no road bank"):
        make_truth_model("linear-single-track", VEHICLE, road_bank=RoadBank.constant(0.01))


# ---------------------------------------------------------------- CLI and API


def test_simulate_cli_takes_sensors_and_bank_and_writes_the_reference(tmp_path, capsys):
    out = tmp_path / "log.csv"
    code = main([
        "simulate", "--maneuver", "step-steer", "-p", "speed_kph=50", "-p", "duration_s=2",
        "-p", "steering_wheel_angle_deg=30",
        "--truth", "two-track-7dof", "--road-bank-angle-deg", "2", "--seed", "3",
        "--sensor", "sideslip_reference_bias_deg=0.2", "--sensor", "gyro_noise_std_deg_s=0",
        "--sensor", "accelerometer_noise_std_m_s2=0", "--out", str(out), "--quiet",
    ])  # fmt: skip
    assert code == 0
    log = pd.read_csv(out)
    truth = truthsim.simulate(
        "step-steer", truth="two-track-7dof", speed_kph=50, duration_s=2, seed=3,
        steering_wheel_angle_deg=30,
        road_bank_angle_deg=2.0,
    )  # fmt: skip
    np.testing.assert_allclose(
        log["true_" + SIDESLIP],
        truth[SIDESLIP] + math.radians(0.2),
        atol=1e-12,
    )
    np.testing.assert_allclose(log["true_" + ROAD_BANK_ANGLE], math.radians(2.0))
    np.testing.assert_allclose(  # no roll gradient: only the bank's share
        log[LATERAL_ACCELERATION],
        truth[LATERAL_ACCELERATION] + GRAVITY * math.sin(math.radians(2.0)), atol=1e-9,
    )  # fmt: skip
    api_log = truthsim.measure(
        truth, seed=(3, 1), gyro_noise_std_deg_s=0, accelerometer_noise_std_m_s2=0
    )
    np.testing.assert_allclose(
        log[YAW_RATE], api_log[YAW_RATE], atol=1e-12
    )
    reference = truthsim.scoring_reference(truth, seed=(3, 1), sideslip_reference_bias_deg=0.2)
    np.testing.assert_allclose(
        log["true_" + SIDESLIP], reference[SIDESLIP], atol=1e-12
    )
    np.testing.assert_allclose(log[EXACT_SIDESLIP], truth[SIDESLIP], atol=1e-12)


def test_simulate_cli_bad_sensor_key_is_one_line(tmp_path, capsys):
    code = main([
        "simulate", "--maneuver", "step-steer", "-p", "steering_wheel_angle_deg=30",
        "-p", "speed_kph=50", "--sensor", "gyro_latency=0.1",
        "--out", str(tmp_path / "x.csv"), "--quiet",
    ])  # fmt: skip
    assert code != 0
    error = capsys.readouterr().err.strip()
    assert error.startswith("truthsim simulate: error:") and "gyro_latency_s" in error
    assert "\n" not in error and not (tmp_path / "x.csv").exists()


def test_a_bank_trace_reaches_the_truth_column_and_the_accelerometer(tmp_path):
    trace = tmp_path / "bank.csv"
    trace.write_text("t [s],road_bank_angle [deg]\n0,0\n1,4\n")
    truth = truthsim.simulate(
        "step-steer", truth="two-track-7dof", speed_kph=50, steering_wheel_angle_deg=0,
        duration_s=1.5, road_bank_trace="bank.csv", base_dir=tmp_path, steer_noise_std_deg=0,
    )  # fmt: skip
    time = truth[TIME].to_numpy()
    expected = np.radians(np.minimum(4.0 * time, 4.0))
    np.testing.assert_allclose(truth[ROAD_BANK_ANGLE], expected, atol=1e-15)
    log = measure(truth, QUIET, seed=1)
    np.testing.assert_allclose(
        log[LATERAL_ACCELERATION] - truth[LATERAL_ACCELERATION],
        GRAVITY * np.sin(expected), atol=1e-12,
    )  # fmt: skip
    assert truth[SIDESLIP].iloc[-1] < 0  # the car slides down the slope, to the right


def test_simulate_cli_refuses_a_bank_on_a_linear_truth(tmp_path, capsys):
    code = main([
        "simulate", "--maneuver", "step-steer", "-p", "speed_kph=50",
        "-p", "steering_wheel_angle_deg=30", "--road-bank-angle-deg", "2",
        "--out", str(tmp_path / "x.csv"), "--quiet",
    ])  # fmt: skip
    error = capsys.readouterr().err.strip()
    assert code != 0 and "takes no road bank" in error and "\n" not in error
    assert not (tmp_path / "x.csv").exists()


def test_a_vehicle_with_sensors_stays_hashable_and_compares_by_them(tmp_path):
    path = tmp_path / "car.yaml"
    path.write_text(
        (BUILTIN_DIR / "paper-sedan.yaml").read_text() + "\nsensors: {gyro_latency_s: 0.02}\n"
    )
    car = load_vehicle(path)
    assert hash(car) == hash(load_vehicle(path)) and hash(VEHICLE) is not None
    assert car != VEHICLE.__class__(**{**VEHICLE.__dict__, "name": car.name})


def test_suite_scores_against_the_reference_and_its_time_series_say_so(tmp_path):
    bias = 0.3
    suite = {
        "vehicle": "paper-sedan", "truth": "linear-single-track", "seeds": [1],
        "observers": ["fixed-ekf"],
        "cases": [
            {"name": "plain", "maneuver": {"type": "sine-passing", "speed_kph": 80}},
            {"name": "ins", "maneuver": {"type": "sine-passing", "speed_kph": 80},
             "sensors": {"sideslip_reference_bias_deg": bias}},
        ],
    }  # fmt: skip
    result = truthsim.run_suite(suite, out=tmp_path / "out", figures=False)
    plain, ins = result.case_runs
    assert plain.reference is None and ins.reference is not None
    series = pd.read_csv(tmp_path / "out/timeseries/ins/seed-1/log_and_truth.csv")
    np.testing.assert_allclose(
        series["true_" + SIDESLIP] - series[EXACT_SIDESLIP],
        math.radians(bias),
        atol=1e-12,
    )
    np.testing.assert_allclose(series[EXACT_SIDESLIP], ins.truth[SIDESLIP], atol=1e-15)
    plain_series = pd.read_csv(tmp_path / "out/timeseries/plain/seed-1/log_and_truth.csv")
    assert EXACT_SIDESLIP not in plain_series
    run = ins.runs["fixed-ekf"]
    scored = truthsim.score(run, ins.reference)["beta_rmse_deg"]
    assert ins.metrics["fixed-ekf"]["beta_rmse_deg"] == pytest.approx(scored, rel=1e-12)
    assert scored != pytest.approx(truthsim.score(run, ins.truth)["beta_rmse_deg"], rel=1e-3)


def test_roll_from_the_roll_stiffness_is_the_moment_balance_about_the_ground():
    data = _vehicle_mapping()
    data["two_track"]["roll_stiffness"] = 80000.0
    car = vehicle_from_mapping(data, base_dir=BUILTIN_DIR)
    mass, height = car.mass, car.two_track.cg_height
    # K_φ φ = M h (f_y + g φ)  ->  φ / f_y = M h / (K_φ − M g h)
    expected = mass * height / (80000.0 - mass * GRAVITY * height)
    assert car.roll_gradient() == pytest.approx(expected, rel=1e-15)
    assert math.degrees(car.roll_gradient() * GRAVITY) == pytest.approx(5.97, abs=0.01)  # deg/g
    model = TwoTrackModel(car)
    state = model.initial_state(25.0)
    state[1], state[2], state[12] = -0.3, 0.3, 7.0
    truth = model.truth(np.zeros(1), state[None, :], np.array([0.02]), np.array([25.0]))
    phi, force = truth[ROLL_ANGLE].iloc[0], truth[LATERAL_ACCELERATION].iloc[0]
    assert 80000.0 * phi == pytest.approx(mass * height * (force + GRAVITY * phi), rel=1e-12)
    data["two_track"]["roll_stiffness"] = 7000.0  # below M g h = 7554 N m/rad
    with pytest.raises(ConfigError, match=r"roll_stiffness = 7000 N m/rad: expected more than"):
        vehicle_from_mapping(data, base_dir=BUILTIN_DIR)
    data["two_track"]["roll_gradient_deg_per_g"] = 5.0
    with pytest.raises(ConfigError, match="roll_gradient_deg_per_g and roll_stiffness both"):
        vehicle_from_mapping(data, base_dir=BUILTIN_DIR)
    assert VEHICLE.roll_gradient() is None
