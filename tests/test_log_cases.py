"""Real logs as suite cases (truthsim/pipeline/log_cases.py, docs/guide/suites.md): parsing,
paths relative to the suite file, what is scored, labels, and a run next to a manoeuvre."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from truthsim.errors import ConfigError
from truthsim.pipeline.metrics import RESULT_COLUMNS
from truthsim.pipeline.suite import LOG_TRUTH, load_suite, suite_from_mapping

MAP = """\
time: {channel: time, unit: s}
signals:
  steer_angle: {channel: delta, unit: rad}
  speed: {channel: vx, unit: m/s}
  yaw_rate: {channel: gyro, unit: rad/s}
  lateral_acceleration: {channel: ay, unit: m/s^2}
truth:
  sideslip: {channel: beta, unit: rad}
  yaw_rate: {channel: gyro, unit: rad/s}   # the gyro itself: not a truth
"""


def write_log(folder: Path, duration: float = 8.0) -> Path:
    """A weaving drive at 20 m/s on a car of wheelbase 2.5 m (paper-sedan's geometry does
    not matter: the log case names its vehicle)."""
    t = np.arange(0.0, duration, 0.01)
    steer = 0.02 * np.sin(0.8 * t)
    r = 20.0 * steer / 2.5
    frame = pd.DataFrame({
        "time": t, "delta": steer, "vx": np.full(t.size, 20.0), "gyro": r, "ay": 20.0 * r,
        "beta": 0.5 * steer,
    })  # fmt: skip
    path = folder / "data" / "drive.csv"
    path.parent.mkdir(parents=True, exist_ok=True)
    frame.to_csv(path, index=False)
    (folder / "data" / "drive.channels.yaml").write_text(MAP)
    return path


def suite_mapping(**log_case) -> dict:
    case = {"name": "drive", "log": "data/drive.csv", "channels": "data/drive.channels.yaml",
            **log_case}  # fmt: skip
    return {
        "vehicle": "paper-sedan", "truth": "linear-single-track", "seeds": [3],
        "observers": ["fixed-ekf", {"name": "fixed-ekf", "label": "fixed-ekf-stiff",
                                    "settings": {"stiffness_fraction": 1.2}}],
        "cases": [
            {"name": "step", "maneuver": {"type": "step-steer", "speed_kph": 60,
                                          "steering_wheel_angle_deg": 10, "duration_s": 2}},
            case,
        ],
    }  # fmt: skip


def test_a_log_case_resolves_its_paths_against_the_suite_file(tmp_path):
    write_log(tmp_path)
    suite = suite_from_mapping(suite_mapping(from_s=1.0, to_s=6.0), tmp_path / "s.yaml")
    case = suite.cases[1]
    assert case.truth == LOG_TRUTH and case.maneuver == {}
    assert case.log.path == tmp_path / "data" / "drive.csv"
    assert case.log.channels == tmp_path / "data" / "drive.channels.yaml"
    assert case.log.vehicle == "paper-sedan"  # the suite's, when the case names none
    assert (case.log.from_s, case.log.to_s) == (1.0, 6.0)


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        ({"maneuver": {"type": "step-steer"}}, "'maneuver' does not apply to a log case"),
        ({"road_friction": 0.5}, "'road_friction' does not apply to a log case"),
        ({"log": "data/missing.csv"}, "cases[1] (drive).log = 'data/missing.csv': no such file"),
        ({"from_s": 3.0, "to_s": 3.5}, "expected a span of at least 1 s"),
        ({"to_s": "late"}, "to_s"),
    ],
)
def test_log_case_errors_are_one_line(tmp_path, extra, message):
    write_log(tmp_path)
    with pytest.raises(ConfigError) as caught:
        suite_from_mapping(suite_mapping(**extra), tmp_path / "s.yaml")
    assert message in str(caught.value) and "\n" not in str(caught.value)


def test_log_keys_on_a_manoeuvre_case_are_refused(tmp_path):
    mapping = suite_mapping()
    mapping["cases"][0]["from_s"] = 1.0
    with pytest.raises(ConfigError, match="'from_s' belongs to a log case"):
        suite_from_mapping(mapping, tmp_path / "s.yaml")


def test_duplicate_labels_are_refused(tmp_path):
    write_log(tmp_path)
    mapping = suite_mapping()
    mapping["observers"][1]["label"] = "fixed-ekf"
    with pytest.raises(ConfigError, match="labels must be unique"):
        suite_from_mapping(mapping, tmp_path / "s.yaml")


@pytest.mark.slow  # the compiled filter's first call in a process: about 10 s
def test_a_log_case_runs_beside_a_manoeuvre_and_scores_only_true_truths(tmp_path):
    from truthsim.pipeline.runner import run_suite

    write_log(tmp_path)
    suite = suite_from_mapping(suite_mapping(from_s=1.0, to_s=7.0), tmp_path / "s.yaml")
    result = run_suite(suite)
    results = result.results_frame()
    assert list(results.columns) == list(RESULT_COLUMNS)  # no new column
    assert list(results["case"]) == ["step", "step", "drive", "drive"]
    assert list(results["observer"]) == ["fixed-ekf", "fixed-ekf-stiff"] * 2
    drive = results[results["case"] == "drive"].set_index("observer")
    assert (drive["truth"] == "log").all() and (drive["seed"] == 3).all()
    assert drive["beta_rmse_deg"].notna().all()
    # the map's yaw_rate "truth" is the gyro channel: not scored
    assert drive["yaw_rate_rmse_deg_s"].isna().all()
    # the two labels of one observer ran with their own settings
    assert drive.loc["fixed-ekf", "beta_rmse_deg"] != drive.loc["fixed-ekf-stiff", "beta_rmse_deg"]
    assert drive["peak_lateral_acceleration_g"].iloc[0] == pytest.approx(
        20 * 20 * 0.02 / 2.5 / 9.81, rel=1e-3
    )
    assert math.isnan(drive["road_friction"].iloc[0])
    run = result.case_runs[-1].runs["fixed-ekf"]
    assert run.time[0] == pytest.approx(1.0) and run.time[-1] == pytest.approx(7.0)


def test_the_leaderboard_suite_loads_with_its_log_cases_and_model():
    suite = load_suite("leaderboard")
    logs = [case for case in suite.cases if case.log is not None]
    assert [case.name for case in logs] == ["real-log-first-half", "real-log-second-half"]
    assert logs[0].log.to_s == 274.99 and logs[1].log.from_s == 275.0
    assert all(case.log.path.is_file() for case in logs)
    model = dict((o.label, o) for o in suite.observers)["learned-sideslip-sim"].settings["model"]
    assert Path(model).is_file() and Path(model).stat().st_size < 2_000_000
    # the file unpickles with today's module paths (a moved module breaks a shipped model)
    pytest.importorskip("sklearn")
    from observers.estimators.learned_sideslip import load_model

    loaded = load_model(model)
    assert "twin.csv" in loaded.metadata["command"]


def test_real_log_prefix_names_the_shipped_log_in_a_checkout_and_an_installed_copy(
    tmp_path, monkeypatch
):
    from truthsim.pipeline import suite as suite_module

    shipped = suite_module._shipped_file("real-log:data/stanford_track_20140222_part1.csv")
    assert shipped == suite_module.SOURCE_REAL_LOG / "data" / "stanford_track_20140222_part1.csv"
    assert shipped.is_file() and suite_module._shipped_file("data/x.csv") is None
    installed = tmp_path / "real_log"
    (installed / "data").mkdir(parents=True)
    (installed / "data" / "log.csv").write_text("t [s]\n")
    monkeypatch.setattr(suite_module, "PACKAGED_REAL_LOG", installed)
    assert suite_module._shipped_file("real-log:data/log.csv") == installed / "data" / "log.csv"
    suite = tmp_path / "suite.yaml"
    suite.write_text(
        "name: s\nvehicle: paper-sedan\nseeds: [1]\nobservers: [fixed-ekf]\ncases:\n"
        "  - {name: drive, log: 'real-log:data/nothing.csv', vehicle: stanford-track-car}\n"
    )
    with pytest.raises(ConfigError, match=r"cases\[0\] \(drive\)\.log = 'real-log:data/nothing"):
        load_suite(suite)
