"""Hardening round 3 (issue #18, parts 3, 5 and 6): no silent choice in the YAML files and
the seeds, one number loader for every YAML, dead channels and coarse sampling found before
an estimate, a steering trace above the truth's Nyquist frequency reported, clear lines for
the misleading cases (date-times, reversing, adaptive-ekf-zoh, MDF4), and the Python API's
argument checks at the boundary. The rules: ``docs/reference/input-checks.md``."""

from __future__ import annotations

import gc
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import truthsim
from maneuvers import SteeringTrace
from observers.base import ObserverSettingsError
from observers.installed import get_observer
from observers.logs.channels import ChannelMapError, channel_map_from_mapping, load_channel_map
from observers.logs.plausibility import OK, WARNING, PlausibilityError
from observers.logs.sources import read_source
from observers.logs.tables import LogError
from tests.cli_runner import run_truthsim
from truthsim import cli, cli_commands
from truthsim.config import read_yaml
from truthsim.core.signal_names import LATERAL_ACCELERATION, SPEED, STEER_ANGLE, TIME, YAW_RATE
from truthsim.core.yaml_files import parse_yaml
from truthsim.errors import ConfigError
from truthsim.pipeline.suite import ObserverEntry, load_suite, parse_seeds, sampling_warnings
from truthsim.pipeline.truth_checks import aliasing_warning, share_above
from truthsim.study.design import load_study
from truthsim.vehicle import load_vehicle

ROOT = Path(__file__).resolve().parents[1]
VEHICLE_FILE = ROOT / "truthsim" / "vehicles" / "paper-sedan.yaml"

SUITE = """\
name: dup
truth: linear-single-track
vehicle: paper-sedan
seeds: [1]
observers: [fixed-ekf]
observers: [adaptive-ekf]
cases:
  - name: sine
    maneuver: {type: sine-passing, duration_s: 1.5}
"""
STUDY = """\
name: dup
truth: linear-single-track
vehicle: paper-sedan
maneuver: {type: sine-passing, duration_s: 2}
observers: [fixed-ekf]
seeds: 1
factors:
  speed_kph: [40, 80]
  steering_wheel_angle_deg: [20]
  speed_kph: [120]
"""
MAP = """\
time: {channel: t, unit: s}
signals:
  steer_angle: {channel: delta, unit: rad}
  speed: {channel: vx, unit: m/s}
  yaw_rate: {channel: yawRate, unit: rad/s}
  lateral_acceleration: {channel: ayCG, unit: m/s^2}
  speed: {channel: vy, unit: m/s}
"""


def _vehicle_with_two_masses() -> str:
    lines = VEHICLE_FILE.read_text().splitlines()
    mass = next(i for i, line in enumerate(lines) if line.startswith("mass:"))
    return "\n".join([*lines[: mass + 1], "mass: 2800.0", *lines[mass + 1 :]]) + "\n"


# ------------------------------------------------------------------------ YAML: duplicates


@pytest.mark.parametrize(
    ("name", "text", "load", "key", "lines"),
    [
        ("suite.yaml", SUITE, load_suite, "observers", (5, 6)),
        ("study.yaml", STUDY, load_study, "speed_kph", (8, 10)),
        ("car.yaml", None, load_vehicle, "mass", None),
        ("map.yaml", MAP, load_channel_map, "speed", (4, 7)),
        ("maneuver.yaml", "type: sine-passing\nspeed_kph: 80\nspeed_kph: 40\n", read_yaml,
         "speed_kph", (2, 3)),
    ],
)  # fmt: skip
def test_a_key_given_twice_names_the_key_and_both_lines(tmp_path, name, text, load, key, lines):
    if text is None:  # the built-in vehicle file with a second mass below the first
        text = _vehicle_with_two_masses()
        first = 1 + text.splitlines().index("mass: 1400.0                        # kg")
        lines = (first, first + 1)
    path = tmp_path / name
    path.write_text(text)
    with pytest.raises(ValueError) as caught:
        load(path)
    message = str(caught.value)
    assert f"duplicate key {key!r} (line {lines[0]} and line {lines[1]})" in message
    assert str(path) in message
    assert isinstance(caught.value, ChannelMapError if name == "map.yaml" else ConfigError)


def test_a_command_line_value_with_a_key_twice_is_refused_too():
    expected = r"--set x=\{a: 1, a: 2\}: duplicate key 'a' \(line 1, columns 2 and 8\)"
    with pytest.raises(ConfigError, match=expected):
        cli_commands._parse_assignments(["x={a: 1, a: 2}"], "--set")


def test_a_merge_key_may_be_overridden_as_yaml_intends():
    data = parse_yaml("base: &b {a: 1, b: 2}\nx: {<<: *b, a: 3}\n", "t")
    assert data["x"] == {"a": 3, "b": 2}


def test_nested_duplicates_are_found_and_distinct_keys_pass():
    with pytest.raises(ValueError, match=r"duplicate key 'k' \(line 3 and line 4\)"):
        parse_yaml("top:\n  inner:\n    k: 1\n    k: 2\n", "t")
    assert parse_yaml("a: 1\nb: {a: 2}\n", "t") == {"a": 1, "b": {"a": 2}}


# ------------------------------------------------------------------------ YAML: numbers


@pytest.mark.parametrize(
    ("text", "value"),
    [("1e1", 10.0), ("1.0e1", 10.0), ("1e-300", 1e-300), ("8e1", 80.0), ("-2.5E+3", -2500.0),
     ("1_000.5", 1000.5), ("7e-1", 0.7)],
)  # fmt: skip
def test_every_yaml_reads_python_float_syntax_as_numbers(tmp_path, text, value):
    assert parse_yaml(f"x: {text}\n", "t") == {"x": value}
    path = tmp_path / "map.yaml"
    path.write_text(MAP.replace("  speed: {channel: vy, unit: m/s}\n", "").replace(
        "unit: rad}", f"unit: rad, steering_ratio: {text}}}"))  # fmt: skip
    if value > 0:
        steer = load_channel_map(path).signals[0]
        assert steer.steering_ratio == value
        assert steer.factor == pytest.approx(1.0 / value)
    else:
        with pytest.raises(ChannelMapError, match="expected a positive number"):
            load_channel_map(path)


@pytest.mark.parametrize("text", [".inf", "-.inf", ".nan", ".NaN", "inf", "nan"])
def test_a_non_finite_steering_ratio_is_refused(tmp_path, text):
    path = tmp_path / "map.yaml"
    path.write_text(MAP.replace("  speed: {channel: vy, unit: m/s}\n", "").replace(
        "unit: rad}", f"unit: rad, steering_ratio: {text}}}"))  # fmt: skip
    with pytest.raises(ChannelMapError, match="signals.steer_angle: steering_ratio = "):
        load_channel_map(path)


@pytest.mark.parametrize("text", [".inf", ".nan"])
def test_a_non_finite_number_in_a_suite_or_vehicle_is_refused(tmp_path, text):
    suite = tmp_path / "suite.yaml"
    suite.write_text(SUITE.replace("observers: [adaptive-ekf]\n", "") + f"sample_rate_hz: {text}\n")
    with pytest.raises(ConfigError, match="sample_rate_hz"):
        load_suite(suite)
    car = tmp_path / "car.yaml"
    car.write_text(VEHICLE_FILE.read_text().replace("mass: 1400.0", f"mass: {text}"))
    with pytest.raises(ConfigError, match="mass"):
        load_vehicle(car)


# ------------------------------------------------------------------------ seeds


@pytest.mark.parametrize("seeds", [[1, 1], [3, 1, 3], [0, 2, 2, 5]])
def test_a_seed_given_twice_is_refused(tmp_path, seeds):
    repeated = sorted({s for s in seeds if seeds.count(s) > 1})
    with pytest.raises(ConfigError, match=f"seed\\(s\\) {repeated[0]}.* more than once"):
        parse_seeds(seeds)
    suite = tmp_path / "suite.yaml"
    suite.write_text(SUITE.replace("observers: [adaptive-ekf]\n", "").replace(
        "seeds: [1]", f"seeds: {seeds}"))  # fmt: skip
    with pytest.raises(ConfigError, match="more than once"):
        load_suite(suite)
    study = tmp_path / "study.yaml"
    study.write_text(STUDY.replace("  speed_kph: [120]\n", "").replace(
        "seeds: 1", f"seeds: {seeds}"))  # fmt: skip
    with pytest.raises(ConfigError, match="more than once"):
        load_study(study)
    with pytest.raises(ConfigError, match="run_suite: seeds = .*more than once"):
        truthsim.run_suite("paper-linear", seeds=seeds)


@pytest.mark.parametrize(
    "argv",
    [["--seed", "1", "--seed", "1"], ["--seed", "1", "1"], ["--seed", "2", "3", "--seed", "2"]],
)
def test_the_command_line_refuses_a_repeated_seed_before_any_run(tmp_path, capsys, argv):
    code = cli.main(["bench", "--out", str(tmp_path / "out"), *argv])
    assert code == 2
    assert "--seed = [" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_repeated_seed_flags_are_all_kept():
    args = cli.build_parser().parse_args(["bench", "--seed", "1", "--seed", "2", "3"])
    assert args.seed == [1, 2, 3]


# ------------------------------------------------------------------------ logs


@pytest.fixture(scope="module")
def drive(tmp_path_factory) -> pd.DataFrame:
    """20 s of sine passing at 80 km/h on the linear truth, through the virtual sensors."""
    truth = truthsim.simulate("sine-passing", duration_s=20.0)
    return truthsim.measure(truth, seed=3)


def _write(frame: pd.DataFrame, folder: Path, name: str = "log.csv") -> Path:
    path = folder / name
    frame.to_csv(path, index=False)
    return path


def _findings(path: Path, check: str) -> list:
    return [f for f in truthsim.check_log(path, "fixed-ekf") if f.check == check]


@pytest.mark.parametrize(
    "column", [STEER_ANGLE, YAW_RATE, LATERAL_ACCELERATION]
)
@pytest.mark.parametrize("value", [0.0, 0.3])
def test_a_channel_exactly_constant_while_driving_is_an_error(tmp_path, drive, column, value):
    dead = drive.copy()
    dead[column] = value
    with pytest.raises(PlausibilityError) as caught:
        truthsim.check_log(_write(dead, tmp_path), "fixed-ekf")
    failing = [f for f in caught.value.findings if f.check == "live channel"]
    assert [f.column for f in failing] == [column]
    assert f"exactly {value:g} in every sample" in failing[0].message
    assert "in every sample of the 20 s driven (up to 22" in failing[0].message


def test_all_three_dead_at_speed_are_three_errors(tmp_path, drive):
    dead = drive.copy()
    dead[[STEER_ANGLE, YAW_RATE, LATERAL_ACCELERATION]] = 0.0
    with pytest.raises(PlausibilityError, match="3 plausibility check"):
        truthsim.check_log(_write(dead, tmp_path), "fixed-ekf")


@pytest.mark.parametrize(
    ("columns", "seconds", "level"),
    [((YAW_RATE,), 6.0, WARNING),
     ((YAW_RATE, LATERAL_ACCELERATION), 8.0, WARNING),  # a frozen inertial unit
     ((STEER_ANGLE,), 7.0, WARNING),
     ((STEER_ANGLE,), 4.0, OK)],
)  # fmt: skip
def test_a_channel_stuck_for_seconds_is_a_warning(tmp_path, drive, columns, seconds, level):
    stuck = drive.copy()
    held = (stuck[TIME] >= 5.0) & (stuck[TIME] <= 5.0 + seconds)
    stuck.loc[held, list(columns)] = 0.0
    found = {f.column: f for f in _findings(_write(stuck, tmp_path), "live channel")}
    for column in columns:
        assert found[column].level == level
        if level == WARNING:
            message = found[column].message
            assert f"stuck at exactly 0 for {seconds:.4g} s from t = 5.000 s" in message


def test_a_live_simulated_log_passes_and_constant_speed_is_no_finding(tmp_path, drive):
    assert drive[SPEED].nunique() == 1  # the linear truth holds its speed exactly
    found = _findings(_write(drive, tmp_path), "live channel")
    assert [f.level for f in found] == [OK, OK, OK]
    assert all("longest exactly repeated value 0 s" in f.message for f in found)


@pytest.mark.slow
def test_the_track_log_keeps_its_channels_live():
    log = ROOT / "examples" / "real-log" / "data" / "stanford_track_20140222_part1.csv"
    channels = ROOT / "examples" / "real-log" / "stanford-track.channels.yaml"
    findings = truthsim.check_log(log, "fixed-ekf", "stanford-track-car", channels=channels)
    live = [f for f in findings if f.check == "live channel"]
    assert [f.level for f in live] == [OK, OK, OK]


def test_a_reversing_log_is_not_blamed_on_a_speed_unit(tmp_path, drive):
    reversing = drive.copy()
    reversing[SPEED] = np.linspace(10.0, -10.0, len(drive))
    with pytest.raises(PlausibilityError) as caught:
        truthsim.check_log(_write(reversing, tmp_path), "fixed-ekf")
    message = str(caught.value)
    assert "the speed is negative (reversing) in 4" in message
    assert "of the samples, down to -10 m/s" in message
    assert "km/h" not in message
    findings = truthsim.check_log(_write(drive, tmp_path, "forward.csv"), "fixed-ekf")
    assert all(f.level == OK for f in findings if f.check == "speed sign")


def test_the_speed_sign_warning_says_reversing(tmp_path, drive):
    backwards = drive.copy()
    backwards.loc[backwards[TIME] > 18.0, SPEED] = -2.0
    (finding,) = _findings(_write(backwards, tmp_path), "speed sign")
    assert finding.level == WARNING
    assert "negative speed, the car reverses there" in finding.message


@pytest.mark.parametrize("stamp", ["149.99", "0", "1.5e9"])
def test_datetime_unit_on_numbers_says_not_date_times(tmp_path, stamp):
    start = float(stamp)
    frame = pd.DataFrame({"t": start + np.arange(5) * 0.01, "d": 0.0, "u": 20.0, "r": 0.0,
                          "a": 0.0})  # fmt: skip
    path = _write(frame, tmp_path)
    channel_map = channel_map_from_mapping({
        "time": {"channel": "t", "unit": "datetime"},
        "signals": {"steer_angle": {"channel": "d"}, "speed": {"channel": "u"},
                    "yaw_rate": {"channel": "r"}, "lateral_acceleration": {"channel": "a"}},
    })  # fmt: skip
    with pytest.raises(LogError) as caught:
        read_source(path, channel_map)
    message = str(caught.value)
    assert f"column 't' holds numbers (first {start:.10g}), not date-times" in message
    assert "unit: s}" in message
    assert "does not increase" not in message


# ------------------------------------------------------------------------ observers' names


@pytest.mark.parametrize(
    ("settings", "fragment"),
    [({"steer_noise_std_deg": -1}, "adaptive-ekf-zoh: steer_noise_std_deg = -1"),
     ({"initial_std": [1, 1, 1, -1]}, "adaptive-ekf-zoh: initial_std[3] = -1"),
     ({"initial_std": [1, 2]}, "adaptive-ekf-zoh: initial_std = [1, 2]"),
     ({"stiffnes_noise_std": 1}, "adaptive-ekf-zoh: unknown setting 'stiffnes_noise_std'")],
)  # fmt: skip
def test_adaptive_ekf_zoh_setting_errors_name_adaptive_ekf_zoh(settings, fragment):
    parameters = load_vehicle("paper-sedan").single_track()
    with pytest.raises(ObserverSettingsError) as caught:
        get_observer("adaptive-ekf-zoh").from_settings(parameters, settings)
    assert str(caught.value).startswith(fragment)
    with pytest.raises(ObserverSettingsError, match="^adaptive-ekf: "):
        get_observer("adaptive-ekf").from_settings(parameters, settings)


# ------------------------------------------------------------------------ MDF4


def _mdf(path: Path, second_group_copy: bool = False) -> Path:
    asammdf = pytest.importorskip("asammdf")
    time = np.arange(0.0, 5.0, 0.01)
    speed = np.full_like(time, 20.0)
    yaw_rate = 0.2 * np.sin(time)
    signals = [
        asammdf.Signal(2.7 * yaw_rate / speed, time, name="steer_angle", unit="rad"),
        asammdf.Signal(speed, time, name="speed", unit="m/s"),
        asammdf.Signal(yaw_rate, time, name="yaw_rate", unit="rad/s"),
        asammdf.Signal(speed * yaw_rate, time, name="lateral_acceleration", unit="m/s^2"),
    ]
    mdf = asammdf.MDF(version="4.10")
    mdf.append(signals)
    if second_group_copy:
        mdf.append([asammdf.Signal(yaw_rate, time, name="yaw_rate", unit="rad/s")])
    mdf.save(path, overwrite=True)
    mdf.close()
    return path


def test_an_mdf4_channel_in_two_groups_is_one_clear_line(tmp_path):
    path = _mdf(tmp_path / "dup.mf4", second_group_copy=True)
    with pytest.raises(LogError) as caught:
        read_source(path)
    assert type(caught.value) is LogError  # not asammdf's MdfException
    assert "channel 'yaw_rate' occurs 2 times (channel group(s) 0, 1)" in str(caught.value)
    assert read_source(_mdf(tmp_path / "one.mf4")).signals[2].channel == "yaw_rate"


@pytest.mark.parametrize("kept", [0.005, 0.1, 0.5, 0.9, 0.99])
def test_a_truncated_mdf4_gives_one_line_and_no_del_report(tmp_path, kept):
    whole = _mdf(tmp_path / "whole.mf4").read_bytes()
    path = tmp_path / "cut.mf4"
    path.write_bytes(whole[: int(kept * len(whole))])
    reports = []
    previous = sys.unraisablehook
    sys.unraisablehook = reports.append
    try:
        with pytest.raises(LogError, match="cut.mf4: cannot be read as MDF4"):
            read_source(path)
        gc.collect()
    finally:
        sys.unraisablehook = previous
    assert reports == []  # asammdf's "Exception ignored in MDF4.__del__" did not happen


# ------------------------------------------------------------------------ sampling


@pytest.mark.parametrize(
    ("rate", "warned"), [(1.0, True), (10.0, True), (19.0, True), (20.0, False), (100.0, False)]
)
def test_a_suite_or_study_sampled_far_coarser_than_its_observers_warns(rate, warned):
    observers = [ObserverEntry("fixed-ekf", "fixed"), ObserverEntry("adaptive-ekf", "ad")]
    found = sampling_warnings(rate, observers, "study s")
    assert bool(found) is warned
    if warned:
        (line,) = found
        assert line.startswith(f"study s: sample_rate_hz = {rate:g}: a sample every")
        assert "0.01 s time step of fixed, ad" in line and "at least 20 Hz" in line


def test_run_study_warns_on_a_coarse_sample_rate(tmp_path, monkeypatch):
    study = STUDY.replace("  speed_kph: [120]\n", "").replace(
        "seeds: 1", "seeds: 1\nsample_rate_hz: 1"
    )
    path = tmp_path / "study.yaml"
    path.write_text(study)

    def not_run(*args, **kwargs):
        raise RuntimeError("the study would run here")

    monkeypatch.setattr(truthsim.api, "run_loaded_study", not_run)
    with pytest.warns(UserWarning, match="study dup: sample_rate_hz = 1: a sample every 1 s"):
        with pytest.raises(RuntimeError, match="would run here"):  # warned before the run
            truthsim.run_study(path)


@pytest.mark.parametrize(
    ("frequency", "interval", "sample_rate", "warned"),
    [(100.0, 0.001, 100.0, True),   # a 1 kHz trace of a 100 Hz vibration: aliased to nothing
     (80.0, 0.001, 100.0, True),
     (0.5, 0.001, 100.0, False),    # a driver's steering, finely recorded
     (30.0, 0.001, 100.0, False),   # below the 50 Hz Nyquist frequency
     (100.0, 0.001, 1000.0, False),  # the truth sampled at 1 kHz resolves it
     (0.5, 0.01, 100.0, False)],    # a trace on the truth's own grid
)  # fmt: skip
def test_a_steering_trace_above_the_nyquist_frequency_warns(
    frequency, interval, sample_rate, warned
):
    time = np.arange(0.0, 10.0, interval)
    angle = math.radians(10.0) * np.sin(2 * math.pi * frequency * time)
    trace = SteeringTrace(time=time, angle=angle, speed=np.full_like(time, 20.0), source="x.csv")
    warning = aliasing_warning(trace, 1.0 / sample_rate)
    assert (warning is not None) is warned
    if warned:
        assert warning.startswith("steering trace x.csv: 100 % of its variance is above")
        assert f"{sample_rate / 2:g} Hz, the Nyquist frequency" in warning


def test_the_share_above_a_frequency_is_the_power_share():
    time = np.arange(0.0, 10.0, 0.001)  # whole periods of both sines
    values = np.sin(2 * math.pi * 1.0 * time) + 0.5 * np.sin(2 * math.pi * 200.0 * time)
    assert share_above(time, values, 50.0) == pytest.approx(0.25 / 1.25, rel=1e-3)
    assert share_above(time, values, 600.0) == 0.0


def test_simulate_prints_the_trace_warning(tmp_path, capsys):
    time = np.arange(0.0, 2.0, 0.001)
    pd.DataFrame({"t [s]": time, "steering_wheel_angle [rad]": 0.1 * np.sin(2 * np.pi * 100 * time),
                  "speed [m/s]": 20.0}).to_csv(tmp_path / "trace.csv", index=False)  # fmt: skip
    (tmp_path / "m.yaml").write_text("type: steering-trace\nfile: trace.csv\n")
    code = cli.main(["simulate", "--maneuver", str(tmp_path / "m.yaml"), "--quiet",
                     "--out", str(tmp_path / "s.csv")])  # fmt: skip
    assert code == 0
    assert "warning: steering trace" in capsys.readouterr().err


# ------------------------------------------------------------------------ the API


@pytest.fixture(scope="module")
def pieces():
    truth = truthsim.simulate("sine-passing", duration_s=1.5)
    log = truthsim.measure(truth)
    run = truthsim.run_observer("fixed-ekf", log)
    return truth, log, run


API_CASES = [
    ("simulate(None)", lambda p: truthsim.simulate(None), TypeError,
     "simulate: maneuver = None: expected a manoeuvre type name"),
    ("simulate(123)", lambda p: truthsim.simulate(123), TypeError, "simulate: maneuver = 123"),
    ("simulate(seed='a')", lambda p: truthsim.simulate("sine-passing", seed="a"), TypeError,
     "simulate: seed = 'a': expected an integer >= 0"),
    ("simulate(seed=-1)", lambda p: truthsim.simulate("sine-passing", seed=-1), ConfigError,
     "simulate: seed = -1: expected an integer >= 0"),
    ("simulate(seed=1.5)", lambda p: truthsim.simulate("sine-passing", seed=1.5), TypeError,
     "simulate: seed = 1.5"),
    ("simulate(vehicle=1)", lambda p: truthsim.simulate("sine-passing", vehicle=1), TypeError,
     "simulate: vehicle = 1: expected a built-in vehicle name"),
    ("simulate(truth=None)", lambda p: truthsim.simulate("sine-passing", truth=None), TypeError,
     "simulate: truth = None: expected a truth model name"),
    ("simulate(sample_rate_hz='x')",
     lambda p: truthsim.simulate("sine-passing", sample_rate_hz="x"), TypeError,
     "simulate: sample_rate_hz = 'x': expected a number"),
    ("simulate_with_outcome(None)", lambda p: truthsim.simulate_with_outcome(None), TypeError,
     "simulate_with_outcome: maneuver = None"),
    ("measure(None)", lambda p: truthsim.measure(None), TypeError,
     "measure: truth = None: expected the truth DataFrame of simulate()"),
    ("measure('truth.csv')", lambda p: truthsim.measure("truth.csv"), TypeError,
     "measure: truth = 'truth.csv': expected the truth DataFrame of simulate(), not a path"),
    ("measure(DataFrame())", lambda p: truthsim.measure(pd.DataFrame()), ConfigError,
     "measure: truth has no column(s) 't [s]'"),
    ("measure(seed='a')", lambda p: truthsim.measure(p[0], seed="a"), TypeError,
     "measure: seed = 'a'"),
    ("run_observer(name, None)", lambda p: truthsim.run_observer("fixed-ekf", None), TypeError,
     "run_observer: log = None: expected a log DataFrame"),
    ("run_observer(name, 'log.csv')", lambda p: truthsim.run_observer("fixed-ekf", "log.csv"),
     LogError, "log.csv: no such file"),
    ("run_observer(None, log)", lambda p: truthsim.run_observer(None, p[1]), TypeError,
     "run_observer: name = None"),
    ("run_observer(smooth='yes')", lambda p: truthsim.run_observer("fixed-ekf", p[1], smooth="y"),
     TypeError, "run_observer: smooth = 'y': expected True or False"),
    ("score(None, truth)", lambda p: truthsim.score(None, p[0]), TypeError,
     "score: run = None: expected the ObserverRun of run_observer()"),
    ("score(run.to_frame(), truth)", lambda p: truthsim.score(p[2].to_frame(), p[0]), TypeError,
     "score: run = a DataFrame of 151 rows: expected the ObserverRun of run_observer() itself, "
     "not its .to_frame()"),
    ("score(run, None)", lambda p: truthsim.score(p[2], None), TypeError, "score: truth = None"),
    ("score(run, 'truth.csv')", lambda p: truthsim.score(p[2], "truth.csv"), TypeError,
     "score: truth = 'truth.csv'"),
    ("estimate(DataFrame)", lambda p: truthsim.estimate(p[1], "fixed-ekf", "paper-sedan"),
     TypeError, "estimate: log = a DataFrame of 151 rows: expected the path of a measurement"),
    ("check_log(DataFrame)", lambda p: truthsim.check_log(p[1], "fixed-ekf"), TypeError,
     "check_log: log = a DataFrame of 151 rows"),
    ("check_log(None)", lambda p: truthsim.check_log(None), TypeError, "check_log: log = None"),
    ("estimate(out=123)",
     lambda p: truthsim.estimate("x.csv", "fixed-ekf", "paper-sedan", out=123), TypeError,
     "estimate: out = 123: expected a path (str or pathlib.Path) or None"),
    ("estimate(channels=[])",
     lambda p: truthsim.estimate("x.csv", "fixed-ekf", "paper-sedan", channels=[]), TypeError,
     "estimate: channels = []: expected a channel-map file"),
    ("check_log(channels=3)", lambda p: truthsim.check_log("x.csv", channels=3), TypeError,
     "check_log: channels = 3"),
    ("estimate(observer=None)", lambda p: truthsim.estimate("x.csv", None, "paper-sedan"),
     TypeError, "estimate: observer = None"),
    ("run_study(dask=123)", lambda p: truthsim.run_study("regimes", dask=123), TypeError,
     "run_study: dask = 123: expected 'local' or a scheduler address"),
    ("run_study(workers='2')", lambda p: truthsim.run_study("regimes", workers="2"), TypeError,
     "run_study: workers = '2'"),
    ("run_study(out=123)", lambda p: truthsim.run_study("regimes", out=123), TypeError,
     "run_study: out = 123"),
    ("run_study(None)", lambda p: truthsim.run_study(None), TypeError, "run_study: study = None"),
    ("run_suite(seeds='12')", lambda p: truthsim.run_suite("paper-linear", seeds="12"),
     TypeError, "run_suite: seeds = '12': expected an integer >= 0 or a list"),
    ("run_suite(seeds=[-1])", lambda p: truthsim.run_suite("paper-linear", seeds=[-1]),
     ConfigError, "run_suite: seeds = [-1]: expected a list of non-negative integers"),
    ("run_suite(seeds=[1, 'a'])", lambda p: truthsim.run_suite("paper-linear", seeds=[1, "a"]),
     TypeError, "run_suite: seeds = [1, 'a']"),
    ("run_suite(seeds=1.0)", lambda p: truthsim.run_suite("paper-linear", seeds=1.0), TypeError,
     "run_suite: seeds = 1.0"),
    ("run_suite(observers='nope-ekf')",
     lambda p: truthsim.run_suite("paper-linear", observers="nope-ekf"), ConfigError,
     "--observer nope-ekf: not in suite 'paper-linear'"),
    ("run_suite(observers=[1])", lambda p: truthsim.run_suite("paper-linear", observers=[1]),
     TypeError, "run_suite: observers = [1]: expected a name (str) or a list of names"),
    ("run_suite(observers=[])", lambda p: truthsim.run_suite("paper-linear", observers=[]),
     ConfigError, "run_suite: observers = []"),
    ("run_suite(out=123)", lambda p: truthsim.run_suite("paper-linear", out=123), TypeError,
     "run_suite: out = 123"),
    ("run_suite(None)", lambda p: truthsim.run_suite(None), TypeError, "run_suite: suite = None"),
    ("run_suite(figures='no')", lambda p: truthsim.run_suite("paper-linear", figures="no"),
     TypeError, "run_suite: figures = 'no': expected True or False"),
]  # fmt: skip


@pytest.mark.parametrize(
    ("call", "error", "fragment"), [case[1:] for case in API_CASES], ids=[c[0] for c in API_CASES]
)
def test_the_api_names_the_argument_it_refuses(pieces, call, error, fragment):
    with pytest.raises(error) as caught:
        call(pieces)
    assert type(caught.value) is error
    assert fragment in str(caught.value)


def test_one_observer_as_a_string_runs_that_observer():
    suite = {
        "name": "one", "truth": "linear-single-track", "vehicle": "paper-sedan", "seeds": [2],
        "observers": ["fixed-ekf", "adaptive-ekf"],
        "cases": [{"name": "sine", "maneuver": {"type": "sine-passing", "duration_s": 1.5}}],
    }  # fmt: skip
    as_string = truthsim.run_suite(suite, observers="fixed-ekf").results_frame()
    as_list = truthsim.run_suite(suite, observers=["fixed-ekf"], seeds=2).results_frame()
    assert list(as_string["observer"]) == ["fixed-ekf"]
    assert list(as_string["seed"]) == [2] and as_string["seed"].dtype.kind == "i"
    pd.testing.assert_frame_equal(as_string.drop(columns="us_per_step"),
                                  as_list.drop(columns="us_per_step"))  # fmt: skip


def test_run_observer_reads_a_log_file_as_the_same_frame(tmp_path, pieces):
    truth, log, run = pieces
    path = _write(log, tmp_path)
    from_file = truthsim.run_observer("fixed-ekf", path)
    np.testing.assert_allclose(from_file.states, run.states, rtol=1e-9)


# ------------------------------------------------------------------------ through the script


def _script(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    """The command line in this process (tests/cli_runner.py)."""
    return run_truthsim(*args, cwd=cwd)


def _cli_case(folder: Path, case: str) -> tuple[list[str], str]:
    """The files of one command-line case in ``folder`` and its expected fragment."""
    log = folder / "log.csv"
    time = np.arange(0.0, 3.0, 0.01)
    pd.DataFrame({"t": time, "delta": 0.01, "vx": 20.0, "yawRate": 0.07, "ayCG": 1.4,
                  "vy": 0.1}).to_csv(log, index=False)  # fmt: skip
    estimate = ["estimate", "--log", "log.csv", "--vehicle", "paper-sedan", "--observer",
                "fixed-ekf", "--out", "out", "--no-figures", "--quiet"]  # fmt: skip
    good_map = MAP.replace("  speed: {channel: vy, unit: m/s}\n", "")
    if case == "map with a key twice":
        (folder / "map.yaml").write_text(MAP)
        return [*estimate, "--channels", "map.yaml"], "duplicate key 'speed' (line 4 and line 7)"
    if case == "steering_ratio .inf":
        (folder / "map.yaml").write_text(
            good_map.replace("unit: rad}", "unit: rad, steering_ratio: .inf}")
        )
        return [*estimate, "--channels", "map.yaml"], "steering_ratio = inf: expected a finite"
    if case == "datetime on numbers":
        (folder / "map.yaml").write_text(good_map.replace("unit: s}", "unit: datetime}"))
        return [*estimate, "--channels", "map.yaml"], "column 't' holds numbers (first 0), not"
    if case == "truncated mdf4":
        whole = _mdf(folder / "whole.mf4").read_bytes()
        (folder / "log.mf4").write_bytes(whole[: len(whole) // 2])
        return [*estimate[:2], "log.mf4", *estimate[3:]], "cannot be read as MDF4"
    if case == "mdf4 channel in two groups":
        _mdf(folder / "log.mf4", second_group_copy=True)
        return [*estimate[:2], "log.mf4", *estimate[3:]], "channel 'yaw_rate' occurs 2 times"
    if case == "suite with a key twice":
        (folder / "suite.yaml").write_text(SUITE)
        return ["bench", "--suite", "suite.yaml", "--out", "out"], "duplicate key 'observers'"
    if case == "study with seeds [1, 1]":
        (folder / "study.yaml").write_text(STUDY.replace("  speed_kph: [120]\n", "").replace(
            "seeds: 1", "seeds: [1, 1]"))  # fmt: skip
        return ["study", "study.yaml", "--out", "out", "--workers", "1"], "more than once"
    raise AssertionError(case)


@pytest.mark.slow
@pytest.mark.parametrize(
    "case",
    ["map with a key twice", "steering_ratio .inf", "datetime on numbers", "truncated mdf4",
     "mdf4 channel in two groups", "suite with a key twice", "study with seeds [1, 1]"],
)  # fmt: skip
def test_the_script_gives_one_line_and_writes_nothing(tmp_path, case):
    argv, fragment = _cli_case(tmp_path, case)
    done = _script(*argv, cwd=tmp_path)
    assert done.returncode == 2, (done.stdout, done.stderr)
    assert "Traceback" not in done.stderr and "Exception ignored" not in done.stderr
    lines = [line for line in done.stderr.splitlines() if line.strip()]
    assert len(lines) == 1, done.stderr
    assert ": error: " in lines[0] and fragment in lines[0], lines[0]
    assert not (tmp_path / "out").exists()
