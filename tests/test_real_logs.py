"""Real logs (issue #9): channel maps and units, MDF4, resampling and gaps, plausibility
checks, the no-truth report. Each check fires on a log made wrong on purpose and stays
silent on a clean simulated log and on the real track log in examples/real-log/data/."""

from __future__ import annotations

import math
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import truthsim
from observers.estimators.adaptive_ekf import AdaptiveEKF
from observers.logs.channels import ChannelMapError, channel_map_from_mapping
from observers.logs.plausibility import ERROR, OK, WARNING, PlausibilityError
from observers.logs.resample import GAP, PREDICTED, REINITIALISED
from observers.logs.tables import LogError
from observers.truth_free.consistency import nis_band, window_mean
from tests.cli_runner import run_truthsim
from truthsim.core.signal_names import (
    LATERAL_ACCELERATION,
    SIDESLIP,
    SPEED,
    STEER_ANGLE,
    TIME,
    YAW_RATE,
)
from truthsim.vehicle import load_vehicle

ROOT = Path(__file__).resolve().parents[1]
REAL_LOG = ROOT / "examples" / "real-log" / "data" / "stanford_track_20140222_part1.csv"
REAL_MAP = ROOT / "examples" / "real-log" / "stanford-track.channels.yaml"

#: a foreign log's names and units, the way a test department's logger writes them
FOREIGN_MAP = {
    "time": {"channel": "time_ms", "unit": "ms"},
    "signals": {
        "steer_angle": {"channel": "SW_pos_obd", "unit": "deg", "steering_ratio": 16.0},
        "speed": {"channel": "speedo_obd", "unit": "km/h"},
        "yaw_rate": {"channel": "yawRate", "unit": "deg/s", "sign": -1},
        "lateral_acceleration": {"channel": "ayCG", "unit": "g"},
    },
    "truth": {"sideslip": {"channel": "beta", "unit": "deg"}},
}




def _write(frame: pd.DataFrame, folder: Path, name: str = "wrong.csv") -> Path:
    path = folder / name
    frame.to_csv(path, index=False)
    return path


def _levels(findings, level):
    return [f for f in findings if f.level == level]


# --------------------------------------------------------------------- channel maps, units


def test_a_foreign_log_through_its_map_gives_the_numbers_of_our_own(tmp_path, clean_log):
    """Channel names, units (deg, deg/s, km/h, g, steering-wheel degrees, ms) and a flipped
    sign, undone by the map: the estimates equal those on our own format to the last digits."""
    log = pd.read_csv(clean_log)
    foreign = pd.DataFrame({
        "time_ms": 1000 * log[TIME],
        "SW_pos_obd": 16.0 * np.degrees(log[STEER_ANGLE]),
        "speedo_obd": 3.6 * log[SPEED],
        "yawRate": -np.degrees(log[YAW_RATE]),
        "ayCG": log[LATERAL_ACCELERATION] / 9.80665,
        "beta": np.degrees(log["true_sideslip [rad]"]),
    })  # fmt: skip
    path = _write(foreign, tmp_path, "foreign.csv")
    mapped = truthsim.estimate(path, "adaptive-ekf", "paper-sedan", channels=FOREIGN_MAP)
    own = truthsim.estimate(clean_log, "adaptive-ekf", "paper-sedan")
    assert not mapped.prepared.resampled  # a steady 10 ms interval is used as it is
    assert _levels(mapped.findings, ERROR) == _levels(mapped.findings, WARNING) == []
    np.testing.assert_allclose(mapped.run.states, own.run.states, rtol=1e-9, atol=1e-12)
    assert mapped.metrics["beta_rmse_deg"] == pytest.approx(own.metrics["beta_rmse_deg"], 1e-9)
    assert own.metrics["beta_rmse_deg"] < 0.2


def test_our_own_log_gives_exactly_the_numbers_it_gave_before(clean_log):
    """The log in our format, steady: no resampling, bitwise the run_observer numbers."""
    log = pd.read_csv(clean_log)
    result = truthsim.estimate(clean_log, "adaptive-ekf", "paper-sedan")
    run = truthsim.run_observer("adaptive-ekf", log, "paper-sedan")
    np.testing.assert_array_equal(result.run.states, run.states)
    assert np.all(result.prepared.gap_marks == 0)


@pytest.mark.parametrize(
    ("edit", "fragment"),
    [
        (lambda m: m["signals"]["speed"].update(unit="kmh"), "unit 'kmh' (did you mean 'km/h'?)"),
        (lambda m: m["signals"].pop("yaw_rate"), "signals: missing yaw_rate"),
        (lambda m: m["signals"]["speed"].update(sign=2), "sign = 2: expected 1 or -1"),
        (lambda m: m["signals"]["speed"].update(steering_ratio=15), "applies only to steer_angle"),
        (lambda m: m["signals"]["steer_angle"].update(steering_ratio=0),
         "steering_ratio = 0: expected a positive number"),
        (lambda m: m["time"].update(unit="min"), "time unit 'min'"),
        (lambda m: m["signals"].update(yawrate={"channel": "x"}),
         "unknown signal 'yawrate' (did you mean 'yaw_rate'?)"),
    ],
)  # fmt: skip
def test_a_bad_channel_map_names_the_entry(edit, fragment):
    import copy

    bad = copy.deepcopy(FOREIGN_MAP)
    edit(bad)
    with pytest.raises(ChannelMapError, match=re.escape(fragment)):
        channel_map_from_mapping(bad)


def test_a_map_naming_a_channel_the_file_lacks_says_which(tmp_path, clean_log):
    bad = {**FOREIGN_MAP, "time": {"channel": TIME, "unit": "s"}}
    with pytest.raises(ChannelMapError, match=r"no channel 'SW_pos_obd'.*the file has t \[s\]"):
        truthsim.check_log(clean_log, channels=bad)


def test_date_time_stamps_are_seconds_since_the_first(tmp_path, clean_log):
    log = pd.read_csv(clean_log)
    stamps = pd.Timestamp("2014-02-22 10:00") + pd.to_timedelta(log[TIME], unit="s")
    frame = log.assign(**{TIME: stamps.dt.strftime("%Y-%m-%d %H:%M:%S.%f")})
    path = _write(frame, tmp_path)
    channels = {
        "time": {"channel": TIME, "unit": "datetime"},
        "signals": {name: {"channel": column, "unit": column.split("[")[1].rstrip("]")}
                    for name, column in (("steer_angle", STEER_ANGLE), ("speed", SPEED),
                                         ("yaw_rate", YAW_RATE),
                                         ("lateral_acceleration", LATERAL_ACCELERATION))},
    }  # fmt: skip
    result = truthsim.estimate(path, "fixed-ekf", "paper-sedan", channels=channels)
    np.testing.assert_allclose(
        result.run.time, log[TIME] - log[TIME][0], atol=1e-6
    )
    with pytest.raises(LogError, match=r"date-times need time: \{channel: t \[s\], unit: datetime"):
        truthsim.check_log(path)  # without the map: the hint


# --------------------------------------------------------------------- the checks


def _wrong(log: pd.DataFrame, column: str, change) -> pd.DataFrame:
    return log.assign(**{column: change(log[column].to_numpy(copy=True))})


def _nan_run(values: np.ndarray, start: int, length: int) -> np.ndarray:
    values = values.astype(float)
    values[start : start + length] = np.nan
    return values


#: (wrong log, the check that must fire, its level, a fragment of the message)
WRONG_LOGS = {
    "yaw rate in deg/s": (YAW_RATE, np.degrees, "yaw_rate range", ERROR, "deg/s"),
    "steer angle in deg": (STEER_ANGLE, np.degrees, "steer_angle range", ERROR, "degrees"),
    "speed in km/h": (SPEED, lambda v: 3.6 * v, "a_y against u·r", ERROR, "km/h"),
    "speed far above 120 m/s": (SPEED, lambda v: 7 * v, "speed range", ERROR, "120 m/s"),
    "a_y sign flipped": (LATERAL_ACCELERATION, np.negative, "a_y against u·r", ERROR,
                         "opposite signs"),
    "a_y in g": (LATERAL_ACCELERATION, lambda v: v / 9.80665, "a_y against u·r", ERROR,
                 "lateral acceleration in g"),
    "a_y beyond 3 g": (LATERAL_ACCELERATION, lambda v: v + 40.0, "lateral_acceleration "
                       "range", ERROR, "below 29.4 m/s^2"),
    "steer sign flipped": (STEER_ANGLE, np.negative, "steer sign", ERROR,
                           "turns against the yaw rate"),
    "steering-wheel angle": (STEER_ANGLE, lambda v: 16 * v, "steering-wheel angle", ERROR,
                             "steering_ratio"),
    "negative speed": (SPEED, np.negative, "speed sign", ERROR, "is negative"),
    "below the minimum speed throughout": (SPEED, lambda v: np.full_like(v, 2.0),
                                           "minimum speed", ERROR, "hold its prior"),
    "below the minimum speed mostly": (SPEED, lambda v: np.where(np.arange(v.size) < 700,
                                       2.0, v), "minimum speed", WARNING, "69.9 %"),
    "time in ms": (TIME, lambda v: 1000 * v, "sample interval", ERROR, "looks like ms"),
    "time in µs": (TIME, lambda v: 1e6 * v, "sample interval", ERROR, "looks like us"),
    "time in ns": (TIME, lambda v: 1e9 * v, "sample interval", ERROR, "looks like ns"),
    "100 s sample interval": (TIME, lambda v: 10000 * v, "sample interval", ERROR,
                              "median sample interval 100 s"),
    "NaN run": (YAW_RATE, lambda v: _nan_run(v, 300, 40), "missing samples", WARNING,
                "40 missing (NaN or empty) sample(s)"),
    "partly-NaN truth": ("true_sideslip [rad]", lambda v: _nan_run(v, 500, 450), "truth",
                         WARNING, "NaN; the metrics score the other"),
}  # fmt: skip


def _findings(path: Path, strict: bool = False, channels=None, observer: str = "adaptive-ekf"):
    """Every finding, also those of the truth check (which needs the run)."""
    try:
        return list(truthsim.estimate(path, observer, "paper-sedan", channels=channels,
                                      strict=strict).findings)  # fmt: skip
    except PlausibilityError as error:
        return list(error.findings)


@pytest.mark.parametrize("name", list(WRONG_LOGS))
def test_each_check_fires_on_a_log_made_wrong_on_purpose(tmp_path, clean_log, name):
    column, change, check, level, fragment = WRONG_LOGS[name]
    path = _write(_wrong(pd.read_csv(clean_log), column, change), tmp_path)
    fired = [f for f in _findings(path) if f.check == check and f.level == level]
    assert fired, f"{name}: no {level} from {check!r}"
    assert fragment in fired[0].message, fired[0].message
    if level == ERROR:  # the estimate does not run: nothing to write
        with pytest.raises(PlausibilityError, match=re.escape(fragment)):
            truthsim.estimate(path, "adaptive-ekf", "paper-sedan", out=tmp_path / "est")
        assert not (tmp_path / "est").exists()
    else:  # a warning runs, --strict refuses it
        with pytest.raises(PlausibilityError, match="--strict"):
            truthsim.estimate(path, "adaptive-ekf", "paper-sedan", strict=True)


def test_the_checks_stay_silent_on_a_clean_simulated_log(clean_log):
    findings = _findings(clean_log, strict=True)
    assert [f for f in findings if f.level != OK] == []
    checks = {f.check for f in findings}
    assert {"speed sign", "a_y against u·r", "steering-wheel angle", "sample interval",
            "truth", "steer sign", "minimum speed"} <= checks  # fmt: skip


def test_the_checks_stay_silent_on_the_real_log_with_the_shipped_map():
    findings = truthsim.check_log(REAL_LOG, "adaptive-ekf", "stanford-track-car",
                                  channels=REAL_MAP, strict=True)  # fmt: skip
    assert [f for f in findings if f.level != OK] == []
    kinematic = next(f for f in findings if f.check == "a_y against u·r")
    assert "slope a_y/(u·r) = 0.992" in kinematic.message


def test_partly_nan_truth_is_scored_on_the_rest_and_says_how_much(tmp_path, clean_log):
    log = pd.read_csv(clean_log)
    half = _wrong(log, "true_sideslip [rad]", lambda v: _nan_run(v, 500, 501))
    result = truthsim.estimate(_write(half, tmp_path), "adaptive-ekf", "paper-sedan")
    full = truthsim.estimate(clean_log, "adaptive-ekf", "paper-sedan")
    valid, scored = result.scored_samples[SIDESLIP]
    assert (valid, scored) == (500, 400)  # rows 0-499 valid, the first 1 s not scored
    assert math.isfinite(result.metrics["beta_rmse_deg"])
    assert result.metrics["beta_rmse_deg"] != full.metrics["beta_rmse_deg"]


# --------------------------------------------------------------------- gaps, resampling


def test_short_gaps_are_predicted_through_and_long_ones_re_initialise(tmp_path, clean_log):
    log = pd.read_csv(clean_log)
    short = np.arange(300, 305)  # 5 samples: a 0.06 s interval
    long = np.arange(600, 650)  # 0.51 s
    gapped = log.drop(index=np.concatenate([short, long])).reset_index(drop=True)
    result = truthsim.estimate(_write(gapped, tmp_path), "adaptive-ekf", "paper-sedan")
    marks, time = result.prepared.gap_marks, result.run.time
    assert result.prepared.resampled
    assert [g.kind for g in result.prepared.gaps] == ["predicted", "re-initialised"]
    # the short gap's grid points are predicted to, one 0.01 s step at a time, not updated
    assert time[marks == PREDICTED] == pytest.approx([3.00, 3.01, 3.02, 3.03, 3.04])
    assert not result.run.updated[marks == PREDICTED].any()
    assert result.run.updated[np.flatnonzero(time > 3.045)[0]]
    assert time[marks == REINITIALISED] == pytest.approx([6.50])
    assert not np.any((time > 5.995) & (time < 6.495))  # nothing inside the long gap
    # the Python reference loop and the compiled kernel predict through it alike
    observer = AdaptiveEKF(load_vehicle("paper-sedan").single_track())
    part = slice(0, int(np.flatnonzero(marks == REINITIALISED)[0]))
    signals, measured = result.prepared.signals()[part], result.prepared.measured[part]
    compiled = observer.run(signals, measured=measured)
    reference = observer.run(signals, measured=measured, reference=True)
    np.testing.assert_allclose(compiled.states, reference.states, rtol=1e-10, atol=1e-13)
    # a 0.05 s gap costs little: after it, β is within 0.01 deg of the run without the gap
    full = truthsim.estimate(clean_log, "adaptive-ekf", "paper-sedan")
    after = (time > 3.045) & (time < 3.5)
    without = np.isin(np.round(full.run.time, 6), np.round(time[after], 6))
    beta = list(result.run.state_names).index(SIDESLIP)
    difference = result.run.states[after, beta] - full.run.states[without, beta]
    assert np.degrees(np.max(np.abs(difference))) < 0.01
    # after the long gap the observer starts again from its prior
    first = int(np.flatnonzero(marks == REINITIALISED)[0])
    again = truthsim.run_observer("adaptive-ekf", result.prepared.frame.iloc[first:],
                                  "paper-sedan")  # fmt: skip
    np.testing.assert_allclose(result.run.states[first:], again.states, rtol=1e-12, atol=1e-15)
    gap_finding = next(f for f in result.findings if f.check == "gaps")
    assert gap_finding.level == WARNING and "1 gap(s) predicted through" in gap_finding.message


def test_jitter_is_resampled_onto_the_observer_grid(tmp_path, clean_log):
    log = pd.read_csv(clean_log)
    rng = np.random.default_rng(3)
    jittered = log.assign(
        **{TIME: log[TIME] + rng.uniform(-2e-3, 2e-3, len(log))}
    )
    result = truthsim.estimate(_write(jittered, tmp_path), "adaptive-ekf", "paper-sedan")
    steps = np.diff(result.run.time)
    assert result.prepared.resampled and np.allclose(steps, 0.01)
    clean = truthsim.estimate(clean_log, "adaptive-ekf", "paper-sedan")
    assert result.metrics["beta_rmse_deg"] == pytest.approx(clean.metrics["beta_rmse_deg"], 0.2)


def test_the_estimates_csv_keeps_its_columns_and_appends_the_gap_mark(tmp_path, clean_log):
    truthsim.estimate(clean_log, "fixed-ekf", "paper-sedan", out=tmp_path / "est", figures=False)
    columns = pd.read_csv(tmp_path / "est" / "fixed-ekf.csv", nrows=0).columns.tolist()
    run = truthsim.run_observer("fixed-ekf", pd.read_csv(clean_log), "paper-sedan")
    assert columns == [*run.columns(), GAP]


# --------------------------------------------------------------------- MDF4


def _write_mdf(path: Path, log: pd.DataFrame, names: dict[str, tuple[str, str, float]]) -> None:
    """Each signal at its own rate (every k-th sample of the 100 Hz log), with a unit."""
    asammdf = pytest.importorskip("asammdf")
    mdf = asammdf.MDF(version="4.10")
    time = log[TIME].to_numpy()
    for column, (name, unit, factor, every) in names.items():
        rows = slice(0, None, every)
        mdf.append([asammdf.Signal(factor * log[column].to_numpy()[rows], time[rows], name=name,
                                   unit=unit)])  # fmt: skip
    mdf.save(path, overwrite=True)
    mdf.close()


def test_an_mdf4_file_at_mixed_rates_with_our_names_needs_no_map(tmp_path, clean_log):
    log = pd.read_csv(clean_log)
    path = tmp_path / "log.mf4"
    _write_mdf(path, log, {
        STEER_ANGLE: ("steer_angle", "rad", 1.0, 2),  # 50 Hz
        SPEED: ("speed", "km/h", 3.6, 10),  # 10 Hz, in km/h: converted by its unit
        YAW_RATE: ("yaw_rate", "rad/s", 1.0, 1),  # 100 Hz
        LATERAL_ACCELERATION: ("lateral_acceleration", "m/s^2", 1.0, 1),
        "true_sideslip [rad]": ("true_sideslip", "rad", 1.0, 1),
    })  # fmt: skip
    result = truthsim.estimate(path, "adaptive-ekf", "paper-sedan")
    clean = truthsim.estimate(clean_log, "adaptive-ekf", "paper-sedan")
    assert result.prepared.resampled and not result.prepared.gaps
    assert result.prepared.intervals[SPEED] == pytest.approx(0.1)
    assert np.allclose(np.diff(result.run.time), 0.01)
    assert abs(result.metrics["beta_rmse_deg"] - clean.metrics["beta_rmse_deg"]) < 0.02
    assert SIDESLIP in result.scored_samples


def test_an_mdf4_file_with_foreign_names_reads_through_a_map(tmp_path, clean_log):
    log = pd.read_csv(clean_log)
    path = tmp_path / "drive.mf4"
    _write_mdf(path, log, {
        STEER_ANGLE: ("SW_pos_obd", "deg", 16 * 180 / math.pi, 1),
        SPEED: ("speedo_obd", "km/h", 3.6, 5),
        YAW_RATE: ("yawRate", "deg/s", -180 / math.pi, 1),
        LATERAL_ACCELERATION: ("ayCG", "g", 1 / 9.80665, 1),
    })  # fmt: skip
    channels = {key: value for key, value in FOREIGN_MAP.items() if key == "signals"}
    result = truthsim.estimate(path, "fixed-ekf", "paper-sedan", channels=channels)
    clean = truthsim.run_observer("fixed-ekf", log, "paper-sedan")
    assert result.prepared.resampled
    # the same estimates wherever the 20 Hz speed interpolates to the 100 Hz one
    beta = result.run.states[:, 0]
    assert np.max(np.abs(beta - clean.states[: beta.size, 0])) < math.radians(0.05)


def test_a_missing_asammdf_names_the_extra(tmp_path, monkeypatch):
    for name in [m for m in sys.modules if m == "asammdf" or m.startswith("asammdf.")]:
        monkeypatch.setitem(sys.modules, name, None)  # import asammdf... raises ImportError
    monkeypatch.setitem(sys.modules, "asammdf", None)
    (tmp_path / "log.mf4").write_bytes(b"MDF     4.10")
    done = _truthsim("estimate", "--log", "log.mf4", "--vehicle", "paper-sedan", "--observer",
                     "fixed-ekf", cwd=tmp_path)  # fmt: skip
    assert done.returncode == 2, done.stderr
    assert "reading MDF4 needs asammdf: pip install 'truthsim[mdf]'" in done.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["log.mf4"]


# --------------------------------------------------------------------- no truth: NIS


def test_the_nis_band_is_the_chi_square_quantiles_of_the_window_mean():
    low, high = nis_band(2, 1)
    assert (low, high) == pytest.approx((0.0506356, 7.3777589), rel=1e-6)
    low, high = nis_band(2, 100)
    assert low < 2.0 < high and high - low == pytest.approx(0.78, abs=0.01)
    values = np.array([1.0, np.nan, 3.0, 5.0, np.nan, np.nan])
    assert window_mean(values, 3)[2] == pytest.approx(4.0)  # (3 + 5) / 2 over one NaN
    assert np.isnan(window_mean(values, 3)[5])


def test_a_consistent_filter_stays_inside_the_band_on_its_own_model(clean_log):
    """On the linear truth with the paper's noise the NIS follows χ²(2): about 95 % inside."""
    result = truthsim.estimate(clean_log, "adaptive-ekf", "paper-sedan")
    c = result.consistency
    assert 0.85 < c.share_in_band <= 1.0
    assert sum(s.duration for s in c.segments) < 1.5


def test_the_real_log_report_without_truth(tmp_path):
    """The real log with the shipped map but no truth: the report shows NIS with its band,
    the excitation shares and the inconsistent segments; nothing is scored."""
    import yaml

    channels = yaml.safe_load(REAL_MAP.read_text())
    channels.pop("truth")
    out = tmp_path / "est"
    result = truthsim.estimate(REAL_LOG, "adaptive-ekf", "stanford-track-car",
                               channels=channels, out=out)  # fmt: skip
    assert result.scored_samples == {} and math.isnan(result.metrics["beta_rmse_deg"])
    c = result.consistency
    assert 0.5 < c.excitation["front"] < 0.9 and 0.5 < c.excitation["rear"] < 0.9
    assert c.segments and c.share_window_above > 0.5  # linear tyres at 1.7 g do not fit
    report = (out / "adaptive-ekf_consistency.md").read_text()
    assert "inside [1.63, 2.41]" in report and "| front |" in report
    assert (out / "adaptive-ekf_nis.png").read_bytes()[:4] == b"\x89PNG"
    assert "0 error(s), 0 warning(s)" in (out / "checks.md").read_text()


# --------------------------------------------------------------------- the script


def _truthsim(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    """The command line in this process (tests/cli_runner.py)."""
    return run_truthsim(*args, cwd=cwd)


def test_the_script_refuses_a_wrong_log_in_one_line_and_writes_nothing(tmp_path, clean_log):
    path = _write(_wrong(pd.read_csv(clean_log), LATERAL_ACCELERATION, np.negative),
                  tmp_path)  # fmt: skip
    done = _truthsim("estimate", "--log", str(path), "--vehicle", "paper-sedan", "--observer",
                     "fixed-ekf", "--out", "est", "--quiet", cwd=tmp_path)  # fmt: skip
    assert done.returncode == 2 and "Traceback" not in done.stderr
    assert done.stderr.strip().count("\n") == 0, done.stderr
    assert "error: lateral_acceleration [m/s^2]: slope a_y/(u·r) = -0.798" in done.stderr
    assert "a_y and u·r have opposite signs" in done.stderr
    assert not (tmp_path / "est").exists()


def test_the_script_with_a_map_strict_and_a_nan_run(tmp_path, clean_log):
    log = _wrong(pd.read_csv(clean_log), YAW_RATE, lambda v: _nan_run(v, 300, 3))
    path = _write(log, tmp_path)
    base = ["estimate", "--log", str(path), "--vehicle", "paper-sedan", "--observer",
            "fixed-ekf", "--no-figures", "--quiet"]  # fmt: skip
    done = _truthsim(*base, "--strict", "--out", "strict", cwd=tmp_path)
    assert done.returncode == 2 and "--strict" in done.stderr
    assert not (tmp_path / "strict").exists()
    done = _truthsim(*base, "--out", "est", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert "warning: yaw_rate [rad/s]: 3 missing" in done.stderr
    estimates = pd.read_csv(tmp_path / "est" / "fixed-ekf.csv")
    # the 3 missing samples are predicted to (marked 1), none is dropped
    assert estimates[GAP].tolist().count(PREDICTED) == 3 and len(estimates) == len(log)
    assert sorted(p.name for p in (tmp_path / "est").iterdir()) == [
        ".truthsim-output", "checks.md", "fixed-ekf.csv", "fixed-ekf_consistency.md",
        "fixed-ekf_metrics.txt",
    ]  # fmt: skip
    assert "2 warning(s)" in (tmp_path / "est" / "checks.md").read_text()  # NaN run, gap


@pytest.mark.slow
def test_the_script_on_the_real_log_with_the_shipped_map(tmp_path):
    done = _truthsim("estimate", "--log", str(REAL_LOG), "--channels", str(REAL_MAP),
                     "--vehicle", "stanford-track-car", "--observer", "adaptive-ekf",
                     "--out", "est", "--quiet", cwd=tmp_path)  # fmt: skip
    assert done.returncode == 0, done.stderr
    assert "truth columns scored: sideslip [rad] (24901 of 25001 samples)" in done.stdout
    rmse = float(done.stdout.split("beta_rmse_deg = ")[1].split()[0])
    assert rmse == pytest.approx(0.837, abs=0.005)  # docs/results/real-log.md: 0.84 deg


def test_mdf4_channels_that_do_not_overlap_in_time_are_one_line(tmp_path, clean_log):
    log = pd.read_csv(clean_log)
    path = tmp_path / "apart.mf4"
    early, late = log.iloc[:400], log.iloc[500:].reset_index(drop=True)
    _write_mdf(path, early, {
        STEER_ANGLE: ("steer_angle", "rad", 1.0, 1),
        SPEED: ("speed", "m/s", 1.0, 1),
        YAW_RATE: ("yaw_rate", "rad/s", 1.0, 1),
    })  # fmt: skip
    asammdf = pytest.importorskip("asammdf")
    with asammdf.MDF(path) as mdf:
        mdf.append([asammdf.Signal(late[LATERAL_ACCELERATION].to_numpy(),
                                   late[TIME].to_numpy(), name="lateral_acceleration",
                                   unit="m/s^2")])  # fmt: skip
        mdf.save(path, overwrite=True)
    with pytest.raises(LogError, match="do not overlap in time"):
        truthsim.check_log(path)
