"""The installed ``truthsim`` script end to end, determinism, and each bad-input error."""

from __future__ import annotations

import math
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from tests.cli_runner import run_truthsim
from truthsim.core.signal_names import (
    LATERAL_ACCELERATION,
    LOG_COLUMNS,
    SPEED,
    STEER_ANGLE,
    TIME,
    YAW_RATE,
)
from truthsim.pipeline.metrics import RESULT_COLUMNS
from truthsim.pipeline.runner import run_suite
from truthsim.pipeline.suite import load_suite

SHORT_SUITE = """\
name: short
description: two short cases for the tests
truth: linear-single-track
vehicle: paper-sedan
seeds: [3]
observers:
  - name: adaptive-ekf
    settings: {initial_stiffness_fraction: 0.7}
  - name: fixed-ekf
cases:
  - name: sine
    maneuver: {type: sine-passing, duration_s: 4}
    paper: {adaptive-ekf: {beta_rmse_deg: 0.02}}
  - name: step
    truth: linear-single-track-discrete
    maneuver: {type: step-steer, speed_kph: 80, steering_wheel_angle_deg: 30, duration_s: 3}
"""

PUBLISHED_COLUMNS = [
    "suite", "case", "observer", "seed", "beta_rmse_deg", "yaw_rate_rmse_deg_s",
    "beta_mean_rel_error_pct", "yaw_rate_mean_rel_error_pct", "cf_mean_rel_error_pct",
    "cr_mean_rel_error_pct", "cf_final_error_pct", "cr_final_error_pct", "cf_settling_time_s",
    "cr_settling_time_s", "mahalanobis_outlier_share", "nis_outlier_share", "us_per_step",
]  # fmt: skip
#: the columns added after the published ones (issues #3, #10, #8, #18), in the order they
#: were added
ADDED_COLUMNS = [
    "truth", "observer_type", "peak_lateral_acceleration_g", "cone_hits",
    "cf_mean_rel_error_vs_secant_pct", "cr_mean_rel_error_vs_secant_pct", "truth_warnings",
    "road_friction", "peak_friction_utilisation", "peak_lateral_acceleration_per_friction",
    "outcome", "observer_status", "divergence",
]  # fmt: skip


def installed_script(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    """Run the installed console script (falls back to the module when not on PATH)."""
    script = shutil.which("truthsim")
    command = [script] if script else [sys.executable, "-m", "truthsim.cli"]
    return subprocess.run(
        command + list(args), cwd=cwd, capture_output=True, text=True, timeout=600
    )


def truthsim(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    """The command line in this process (tests/cli_runner.py): what the script would do."""
    return run_truthsim(*args, cwd=cwd)


@pytest.fixture
def short_suite(tmp_path: Path) -> Path:
    path = tmp_path / "short.yaml"
    path.write_text(SHORT_SUITE)
    return path


@pytest.mark.slow
def test_bench_end_to_end_through_the_installed_script(tmp_path, short_suite):
    out = tmp_path / "report"
    done = installed_script("bench", "--suite", str(short_suite), "--out", str(out), cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert "[2/2] step" in done.stderr  # progress
    assert "adaptive-ekf" in done.stdout and "β RMSE" in done.stdout  # console table
    results = pd.read_csv(out / "results.csv")
    assert list(results.columns) == PUBLISHED_COLUMNS + ADDED_COLUMNS
    assert list(RESULT_COLUMNS[: len(PUBLISHED_COLUMNS + ADDED_COLUMNS)]) == (
        PUBLISHED_COLUMNS + ADDED_COLUMNS
    )
    assert len(results) == 4
    adaptive = results[(results.case == "sine") & (results.observer == "adaptive-ekf")].iloc[0]
    fixed = results[(results.case == "sine") & (results.observer == "fixed-ekf")].iloc[0]
    assert adaptive.beta_rmse_deg < fixed.beta_rmse_deg / 3
    assert math.isnan(fixed.cf_final_error_pct)  # empty for the fixed-stiffness filter
    markdown = (out / "results.md").read_text()
    assert "Beside the paper" in markdown and "| sine | adaptive-ekf | beta_rmse_deg |" in markdown
    series = out / "timeseries" / "sine" / "seed-3"
    estimates = pd.read_csv(series / "adaptive-ekf.csv")
    assert len(estimates) == 401 and "cornering_stiffness_front_upper_3sigma [N/rad]" in estimates
    assert any(p.suffix == ".png" for p in (out / "figures").iterdir())


def test_same_seed_gives_byte_identical_results_except_timing(tmp_path, short_suite):
    suite = load_suite(short_suite)
    first = run_suite(suite).results_frame().drop(columns="us_per_step")
    second = run_suite(suite).results_frame().drop(columns="us_per_step")
    assert first.to_csv(index=False) == second.to_csv(index=False)
    other = run_suite(suite, seeds=[4]).results_frame()
    assert not np.allclose(first.beta_rmse_deg, other.beta_rmse_deg)


def test_observers_lists_builtins(tmp_path):
    done = truthsim("observers", cwd=tmp_path)
    assert done.returncode == 0
    for name in ("adaptive-ekf", "fixed-ekf", "dugoff-ekf"):
        assert name in done.stdout


def test_simulate_then_estimate_round_trip(tmp_path):
    log_file = tmp_path / "run.csv"
    done = truthsim(
        "simulate", "--maneuver", "sine-passing", "-p", "duration_s=5", "--seed", "2",
        "--out", str(log_file), cwd=tmp_path,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    log = pd.read_csv(log_file)
    assert list(log.columns[:5]) == list(LOG_COLUMNS)
    assert "true_sideslip [rad]" in log and len(log) == 501
    done = truthsim(
        "estimate", "--log", str(log_file), "--vehicle", "paper-sedan",
        "--observer", "adaptive-ekf", "--out", str(tmp_path / "est"), cwd=tmp_path,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    assert "truth columns scored: sideslip [rad]" in done.stdout
    estimates = pd.read_csv(tmp_path / "est" / "adaptive-ekf.csv")
    assert len(estimates) == len(log)
    for name in ("sideslip [rad]", "yaw_rate [rad/s]", "cornering_stiffness_front [N/rad]"):
        assert name in estimates
    assert "sideslip_lower_3sigma [rad]" in estimates
    rmse = float(done.stdout.split("beta_rmse_deg = ")[1].split()[0])
    assert rmse < 0.2


def _write_log(path: Path, edit=None) -> Path:
    n = 50
    frame = pd.DataFrame(
        {
            TIME: np.arange(n) * 0.01,
            STEER_ANGLE: np.full(n, 0.01),
            SPEED: np.full(n, 20.0),
            YAW_RATE: np.zeros(n),
            LATERAL_ACCELERATION: np.zeros(n),
        }
    )
    if edit is not None:
        edit(frame)
    frame.to_csv(path, index=False)
    return path


@pytest.mark.parametrize(
    "edit, message",
    [
        (lambda f: f.pop(SPEED), r"missing column\(s\) 'speed \[m/s\]'"),
        (lambda f: f.__setitem__(YAW_RATE, f[YAW_RATE].astype(object).where(
            f.index != 7, "high")),
         r"column 'yaw_rate \[rad/s\]', row 7 \(line 9 of the file\): value 'high' is not a"),
        (lambda f: f.__setitem__(TIME, f[TIME].where(f.index != 9, 0.05)),
         r"column 't \[s\]', row 9 \(line 11 of the file\): time 0.05 does not increase"),
    ],
)  # fmt: skip
def test_estimate_rejects_a_bad_log_and_writes_nothing(tmp_path, edit, message):
    log_file = _write_log(tmp_path / "bad.csv", edit=edit)
    out = tmp_path / "est"
    done = truthsim(
        "estimate", "--log", str(log_file), "--vehicle", "paper-sedan",
        "--observer", "adaptive-ekf", "--out", str(out), cwd=tmp_path,
    )  # fmt: skip
    assert done.returncode == 2
    assert "Traceback" not in done.stderr
    assert re.search(message, done.stderr), done.stderr
    assert not out.exists()


@pytest.mark.parametrize(
    "args, message",
    [
        (["estimate", "--log", "LOG", "--vehicle", "paper-sedna", "--observer", "adaptive-ekf"],
         "did you mean 'paper-sedan'"),
        (["estimate", "--log", "LOG", "--vehicle", "paper-sedan", "--observer", "adaptive"],
         "no observer named 'adaptive'"),
        (["estimate", "--log", "LOG", "--vehicle", "paper-sedan", "--observer", "adaptive-ekf",
          "--set", "sigma=3"], "unknown setting 'sigma'"),
        (["bench", "--suite", "paper-linaer"], "did you mean 'paper-linear'"),
        (["simulate", "--maneuver", "sine-pasing", "--out", "x.csv"], "sine-pasing"),
    ],
)  # fmt: skip
def test_cli_errors_are_one_clear_line(tmp_path, args, message):
    log_file = _write_log(tmp_path / "ok.csv")
    args = [str(log_file) if a == "LOG" else a for a in args]
    done = truthsim(*args, cwd=tmp_path)
    assert done.returncode == 2, done.stderr
    assert message in done.stderr and "Traceback" not in done.stderr


def test_bad_suite_names_the_field(tmp_path, short_suite):
    broken = tmp_path / "broken.yaml"
    broken.write_text(SHORT_SUITE.replace("seeds: [3]", "seeds: [3]\nseedz: [1]"))
    done = truthsim("bench", "--suite", str(broken), cwd=tmp_path)
    assert done.returncode == 2
    assert "unknown key 'seedz'" in done.stderr and "did you mean 'seeds'" in done.stderr
    broken.write_text(SHORT_SUITE.replace("truth: linear-single-track-discrete", "truth: nope"))
    done = truthsim("bench", "--suite", str(broken), cwd=tmp_path)
    assert "cases[1].truth = 'nope'" in done.stderr


def test_simulate_parquet_output_or_a_clear_error(tmp_path):
    """Parquet needs the optional pyarrow: with it a log round-trips, without it one line."""
    out = tmp_path / "run.parquet"
    done = truthsim(
        "simulate", "--maneuver", "step-steer", "-p", "speed_kph=80",
        "-p", "steering_wheel_angle_deg=30", "-p", "duration_s=2", "--out", str(out),
        cwd=tmp_path,
    )  # fmt: skip
    try:
        import pyarrow  # noqa: F401
    except ImportError:
        assert done.returncode == 2 and "pip install 'truthsim[parquet]'" in done.stderr
        assert not out.exists()
    else:
        assert done.returncode == 0, done.stderr
        log = pd.read_parquet(out)
        assert len(log) == 201 and list(log.columns[:5]) == list(LOG_COLUMNS)


def test_simulate_a_closed_loop_manoeuvre_on_the_7dof_truth(tmp_path):
    out = tmp_path / "dlc.csv"
    done = truthsim(
        "simulate", "--truth", "two-track-7dof", "--maneuver", "double-lane-change",
        "--out", str(out), cwd=tmp_path,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    log = pd.read_csv(out)
    lateral = log["true_position_y [m]"]
    assert 3.3 < lateral.max() < 3.9  # the ISO 3888-1 offset lane, centre at about 3.6 m
    loads = log[[f"true_vertical_load_{w} [N]" for w in ("fl", "fr", "rl", "rr")]].sum(axis=1)
    np.testing.assert_allclose(loads, 1400 * 9.81, rtol=1e-9)


def test_understeer_command_reproduces_the_linear_closed_form(tmp_path):
    """K = M/L (b/CF − a/CR) (Gillespie Eq. 6-15) = 0.1123 deg/g for the Table 1 car."""
    done = truthsim("understeer", "--truth", "linear-single-track", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    measured = float(done.stdout.split(": ")[1].split(" deg/g")[0])
    closed_form = 1400 / 2.26 * (1.04 / 117240 - 1.22 / 142720) * math.degrees(1) * 9.81
    assert measured == pytest.approx(closed_form, rel=0.01)
