"""learned-sideslip: causal features, the model file and its checks, train -> estimate, the
metrics without a covariance; log cases in suites (docs/guide/learned-observer.md, suites.md)."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from observers.base import ObserverSettingsError, Sample
from observers.estimators.learned_sideslip import (
    FEATURES,
    MODEL_FORMAT,
    LearnedSideslip,
    load_model,
    window_features,
)
from observers.model import SingleTrackParameters
from observers.truth_free.consistency import consistency
from truthsim.core import signal_names
from truthsim.errors import ConfigError
from truthsim.pipeline.metrics import score
from truthsim.study.training import LabelledRun, TrainingData, fit, mirrored, write_model

joblib = pytest.importorskip("joblib")
pytest.importorskip("sklearn")

VEHICLE = SingleTrackParameters(
    mass=1000.0, yaw_inertia=1500.0, cg_to_front_axle=1.2, cg_to_rear_axle=1.3,
    cornering_stiffness_front=60000.0, cornering_stiffness_rear=70000.0,
)  # fmt: skip
RATE = 100.0


def synthetic_signals(duration: float = 20.0, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """(n, 5) signals t, δ, u, r, a_y of a weaving drive and its sideslip: a kinematic
    single-track car, β = b r/u − k a_y (a linear steady-state law)."""
    rng = np.random.default_rng(seed)
    t = np.arange(0.0, duration, 1.0 / RATE)
    u = 20.0 + 2.0 * np.sin(0.1 * t)
    steer = 0.03 * np.sin(0.7 * t) + 0.01 * np.sin(2.1 * t + rng.uniform(0, 6))
    r = u * steer / VEHICLE.wheelbase
    a_y = u * r
    beta = VEHICLE.cg_to_rear_axle * r / u - 0.004 * a_y
    return np.column_stack([t, steer, u, r, a_y]), beta


@pytest.fixture(scope="module")
def model_file(tmp_path_factory) -> str:
    runs = []
    for seed in range(3):
        signals, beta = synthetic_signals(duration=8.0, seed=seed)
        runs.append(LabelledRun(f"run {seed}", signals, beta, VEHICLE.wheelbase, RATE))
    model = fit(TrainingData(tuple(runs), "three synthetic weaving runs"), window_s=1.0)
    return str(write_model(model, tmp_path_factory.mktemp("model") / "model.joblib"))


def frame_of(signals: np.ndarray, beta: np.ndarray | None = None) -> pd.DataFrame:
    frame = pd.DataFrame(signals, columns=list(signal_names.LOG_COLUMNS))
    if beta is not None:
        frame[signal_names.TRUE_PREFIX + signal_names.SIDESLIP] = beta
    return frame


# ------------------------------------------------------------------------- feature maths


def test_features_are_the_kinematic_quantities_and_exact_window_statistics():
    n = 300
    t = np.arange(n) / RATE
    steer = 0.01 + 0.02 * t  # a ramp: its least-squares slope is 0.02 rad/s exactly
    speed = np.full(n, 25.0)
    yaw_rate = np.full(n, 0.2)
    lateral = np.full(n, 4.0)
    x = window_features(np.column_stack([steer, speed, yaw_rate, lateral]), 2.5, 1.0, RATE)
    assert x.shape == (n, len(FEATURES))
    column = {name: x[:, i] for i, name in enumerate(FEATURES)}
    assert np.allclose(column["curvature"], 0.2 / 25.0)
    assert np.allclose(column["kinematic_sideslip_rate"], 4.0 / 25.0 - 0.2)  # a_y/u − r
    assert np.allclose(column["lateral_acceleration_minus_centripetal"], 4.0 - 25.0 * 0.2)
    assert np.allclose(column["slip_angle_difference"], steer - 2.5 * 0.2 / 25.0)
    assert np.allclose(column["lateral_acceleration_cubed"], 4.0**3 / 9.81**2)
    assert np.allclose(column["slope_long_steer_angle"][100:], 0.02)
    assert np.allclose(column["slope_short_steer_angle"][20:], 0.02)
    assert np.allclose(column["mean_long_yaw_rate"], 0.2)
    # the mean over the last second of a ramp is its value half a window (0.495 s) back
    assert column["mean_long_steer_angle"][200] == pytest.approx(0.01 + 0.02 * (2.0 - 0.495))


def test_features_are_causal():
    signals, _ = synthetic_signals()
    before = window_features(signals[:, 1:5], 2.5, 1.0, RATE)
    changed = signals.copy()
    changed[1000:, 1:5] *= -3.0  # everything from sample 1000 on
    after = window_features(changed[:, 1:5], 2.5, 1.0, RATE)
    assert np.array_equal(before[:1000], after[:1000])
    assert not np.allclose(before[1000:], after[1000:])


def test_mirrored_run_negates_steer_yaw_rate_lateral_acceleration_and_sideslip():
    signals, beta = synthetic_signals(duration=2.0)
    run = mirrored(LabelledRun("a", signals, beta, 2.5, RATE))
    assert np.array_equal(run.signals[:, [0, 2]], signals[:, [0, 2]])  # time and speed kept
    assert np.array_equal(run.signals[:, [1, 3, 4]], -signals[:, [1, 3, 4]])
    assert np.array_equal(run.sideslip, -beta)


# ------------------------------------------------------------------------- the observer


def test_estimates_are_causal(model_file):
    signals, beta = synthetic_signals(seed=7)
    observer = LearnedSideslip.from_settings(VEHICLE, {"model": model_file})
    run = observer.run(frame_of(signals))
    changed = signals.copy()
    changed[1200:, 1:5] *= 2.0
    later = observer.run(frame_of(changed))
    assert np.array_equal(run.states[:1200], later.states[:1200])
    assert not np.allclose(run.states[1200:], later.states[1200:])
    # it learned the law: well inside the 1 deg sideslip amplitude on an unseen drive
    error = math.degrees(np.sqrt(np.mean((run.states[100:, 0] - beta[100:]) ** 2)))
    assert error < 0.1


@pytest.mark.slow  # one regressor call per sample: seconds
def test_step_by_step_equals_the_whole_log(model_file):
    signals, _ = synthetic_signals(duration=2.0, seed=7)
    observer = LearnedSideslip.from_settings(VEHICLE, {"model": model_file})
    run = observer.run(frame_of(signals))
    observer.reset()
    stepped = [observer.step(Sample(*row)).state[0] for row in signals[:150]]
    assert np.allclose(stepped, run.states[:150, 0], atol=1e-12)  # before and after 1 window


def test_no_covariance_leaves_the_metrics_that_need_one_empty(model_file):
    signals, beta = synthetic_signals(seed=5)
    observer = LearnedSideslip.from_settings(VEHICLE, {"model": model_file})
    run = observer.run(frame_of(signals))
    metrics = score(run, {signal_names.SIDESLIP: beta})
    assert metrics["beta_rmse_deg"] < 0.1
    for name in ("mahalanobis_outlier_share", "nis_outlier_share", "yaw_rate_rmse_deg_s",
                 "cf_mean_rel_error_pct"):  # fmt: skip
        assert math.isnan(metrics[name]), name
    summary = consistency(run, signals, VEHICLE)
    assert math.isnan(summary.share_in_band) and summary.segments == ()
    assert np.all(np.isnan(summary.nis))
    assert 0.0 < summary.excitation["front"] <= 1.0  # slip angles from the measured r


def test_below_min_speed_the_estimate_is_zero_and_not_updated(model_file):
    signals, _ = synthetic_signals(duration=3.0)
    signals[:50, 2] = 1.0
    run = LearnedSideslip.from_settings(VEHICLE, {"model": model_file}).run(frame_of(signals))
    assert not run.updated[:50].any() and run.updated[50:].all()
    assert np.all(run.states[:50] == 0.0)


# ------------------------------------------------------------------------- model file checks


def one_line_error(settings: dict) -> str:
    with pytest.raises(ObserverSettingsError) as caught:
        LearnedSideslip.from_settings(VEHICLE, settings)
    message = str(caught.value)
    assert "\n" not in message and message.startswith("learned-sideslip: ")
    return message


def test_model_file_errors_are_one_line(model_file, tmp_path):
    assert "set model=FILE" in one_line_error({})
    assert "no such file" in one_line_error({"model": str(tmp_path / "missing.joblib")})
    assert one_line_error({"model": str(tmp_path)}) == (
        f"learned-sideslip: model = {str(tmp_path)!r}: a folder; expected a model file "
        "(.joblib) written by truthsim train"
    )
    text = tmp_path / "notes.joblib"
    text.write_text("not a model\n")
    assert "not a model file" in one_line_error({"model": str(text)})
    other = tmp_path / "other.joblib"
    joblib.dump({"format": "something else"}, other)
    assert "not a model file" in one_line_error({"model": str(other)})
    content = joblib.load(model_file)
    content["metadata"]["signals"] = ["steering_wheel_angle [rad]", "speed [m/s]"]
    joblib.dump(content, other)
    assert "trained for the signals steering_wheel_angle" in one_line_error({"model": str(other)})
    content = joblib.load(model_file)
    content["metadata"]["features"] = content["metadata"]["features"][:5]
    joblib.dump(content, other)
    assert "other features" in one_line_error({"model": str(other)})


def test_a_log_of_another_sample_rate_is_refused(model_file):
    signals, _ = synthetic_signals(duration=3.0)
    observer = LearnedSideslip.from_settings(VEHICLE, {"model": model_file})
    with pytest.raises(ObserverSettingsError, match="trained at 100 Hz; this log is sampled at 50"):
        observer.run(frame_of(signals[::2]))


def test_the_model_carries_its_metadata(model_file):
    model = load_model(model_file)
    meta = model.metadata
    assert meta["signals"][0] == signal_names.STEER_ANGLE and meta["sample_rate_hz"] == RATE
    assert meta["window_s"] == 1.0 and meta["training_data"] == "three synthetic weaving runs"
    assert meta["truthsim_version"] and "ResidualBoosting" in meta["regressor"]
    assert joblib.load(model_file)["format"] == MODEL_FORMAT


def test_write_model_refuses_another_suffix(model_file, tmp_path):
    with pytest.raises(ConfigError, match="expected a .joblib file name"):
        write_model(load_model(model_file), tmp_path / "model.pkl")
    assert not list(tmp_path.iterdir())


# ------------------------------------------------------------------------- train -> estimate


def test_train_on_a_log_then_estimate_on_it(tmp_path):
    from truthsim import api

    signals, beta = synthetic_signals(duration=20.0, seed=3)
    log = tmp_path / "drive.csv"
    frame_of(signals, beta).to_csv(log, index=False)
    vehicle = tmp_path / "car.yaml"
    vehicle.write_text(
        "name: car\nmass: 1000\nyaw_inertia: 1500\ncg_to_front_axle: 1.2\n"
        "cg_to_rear_axle: 1.3\ncornering_stiffness_front: 60000\n"
        "cornering_stiffness_rear: 70000\nsteering_ratio: 15\n"
    )
    out = tmp_path / "model.joblib"
    model = api.train(str(log), out, vehicle=str(vehicle), from_s=0.0, to_s=10.0, window_s=1.0)
    assert "0-10 s" in model.metadata["training_data"]
    result = api.estimate(str(log), "learned-sideslip", str(vehicle), model=str(out))
    assert result.metrics["beta_rmse_deg"] < 0.15
    assert math.isnan(result.metrics["nis_outlier_share"])


def test_train_refuses_a_log_without_sideslip_and_writes_nothing(tmp_path):
    from truthsim import api

    signals, _ = synthetic_signals(duration=5.0)
    log = tmp_path / "drive.csv"
    frame_of(signals).to_csv(log, index=False)
    with pytest.raises(ConfigError, match="no sideslip truth channel"):
        api.train(str(log), tmp_path / "m.joblib", vehicle="paper-sedan")
    assert not (tmp_path / "m.joblib").exists()
    with pytest.raises(ConfigError, match="needs --vehicle"):
        api.train(str(log), tmp_path / "m.joblib")
    signals, beta = synthetic_signals(duration=5.0)
    frame_of(signals, beta).to_csv(log, index=False)
    with pytest.raises(ConfigError, match="from_s = -10: outside the log's span 0-4.99 s"):
        api.train(str(log), tmp_path / "m.joblib", vehicle="paper-sedan", from_s=-10.0)
    assert not (tmp_path / "m.joblib").exists()


def test_estimate_cli_with_a_bad_model_is_one_line_and_writes_nothing(tmp_path, capsys):
    from truthsim.cli import main

    signals, _ = synthetic_signals(duration=3.0)
    log = tmp_path / "drive.csv"
    frame_of(signals).to_csv(log, index=False)
    bad = tmp_path / "bad.joblib"
    bad.write_text("x")
    out = tmp_path / "out"
    status = main(["estimate", "--log", str(log), "--vehicle", "paper-sedan", "--observer",
                   "learned-sideslip", "--set", f"model={bad}", "--out", str(out)])  # fmt: skip
    error = capsys.readouterr().err.strip()
    assert status == 2 and "\n" not in error
    assert error.startswith("truthsim estimate: error: learned-sideslip: model = ")
    assert not out.exists()


def test_the_estimate_report_says_there_is_no_nis(model_file, tmp_path):
    from truthsim import api

    signals, beta = synthetic_signals(duration=4.0)
    log = tmp_path / "drive.csv"
    frame_of(signals, beta).to_csv(log, index=False)
    vehicle = VEHICLE
    api.estimate(str(log), "learned-sideslip", vehicle, model=model_file, out=tmp_path / "est")
    report = (tmp_path / "est" / "learned-sideslip_consistency.md").read_text()
    assert "makes no measurement update" in report
    assert (tmp_path / "est" / "learned-sideslip_nis.png").stat().st_size > 0


def test_train_cli_errors_are_one_line_and_write_nothing(tmp_path, capsys):
    from truthsim.cli import main

    signals, _ = synthetic_signals(duration=3.0)
    log = tmp_path / "drive.csv"
    frame_of(signals).to_csv(log, index=False)
    out = tmp_path / "model.joblib"
    for arguments, message in (
        (["--data", str(log), "--vehicle", "paper-sedan"], "no sideslip truth channel"),
        (["--data", "no-such-suite"], "not a log file, a built-in suite or study"),
        (["--data", "paper-linear", "--from-s", "1"], "--from-s: only for a log"),
    ):
        status = main(["train", *arguments, "--out", str(out)])
        error = capsys.readouterr().err.strip()
        assert status == 2 and "\n" not in error and message in error, error
    status = main(["train", "--data", "paper-linear", "--out", str(tmp_path / "model.pkl")])
    assert status == 2 and "expected a .joblib file name" in capsys.readouterr().err
    assert not list(tmp_path.glob("model*"))
    folder = tmp_path / "model.joblib"  # found before the suite is simulated, not after
    folder.mkdir()
    status = main(["train", "--data", "paper-linear", "--out", str(folder)])
    error = capsys.readouterr().err.strip()
    assert status == 2 and error.endswith(f"--out {folder}: is a folder; expected a .joblib "
                                          "file name"), error  # fmt: skip
    assert list(folder.iterdir()) == []
