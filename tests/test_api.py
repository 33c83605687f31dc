"""The public Python API (``import truthsim``): the notebook path gives exactly the numbers
the benchmark runner gives, and its functions take names or objects."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

import truthsim
from truthsim.errors import ConfigError
from truthsim.pipeline.metrics import OBSERVER_METRICS, RESULT_COLUMNS
from truthsim.pipeline.runner import case_seeds

SUITE = {
    "name": "api",
    "truth": "linear-single-track",
    "vehicle": "paper-sedan",
    "seeds": [4],
    "observers": [{"name": "adaptive-ekf", "settings": {"initial_stiffness_fraction": 0.7}}],
    "cases": [
        {"name": "sine", "maneuver": {"type": "sine-passing", "speed_kph": 80, "duration_s": 4}}
    ],
}


def test_the_api_is_small_and_lazy():
    assert truthsim.__all__ == [
        "calibrate", "check_log", "estimate", "load_suite", "load_vehicle", "measure",
        "replay", "run_observer", "run_study", "run_suite", "score", "scoring_reference",
        "simulate", "simulate_with_outcome", "train", "transfer", "tune",
    ]  # fmt: skip
    assert dir(truthsim) == sorted(truthsim.__all__)
    with pytest.raises(AttributeError, match="no attribute 'simulat'"):
        truthsim.simulat  # noqa: B018


def test_the_notebook_path_reproduces_the_runner_row(tmp_path):
    result = truthsim.run_suite(SUITE, out=tmp_path / "report", figures=False)
    row = result.results_frame().iloc[0]
    assert list(pd.read_csv(tmp_path / "report" / "results.csv").columns) == list(RESULT_COLUMNS)

    truth_seed, sensor_seed = case_seeds(4, "sine")
    vehicle = truthsim.load_vehicle("paper-sedan")
    truth = truthsim.simulate("sine-passing", vehicle=vehicle, speed_kph=80, duration_s=4,
                              seed=truth_seed)  # fmt: skip
    log = truthsim.measure(truth, seed=sensor_seed, gyro_noise_std_deg_s=1.0)
    run = truthsim.run_observer("adaptive-ekf", log, vehicle, initial_stiffness_fraction=0.7)
    metrics = truthsim.score(run, truth)
    assert list(metrics.index) == [m.name for m in OBSERVER_METRICS]
    for name in metrics.index.drop("us_per_step"):
        assert metrics[name] == pytest.approx(row[name], rel=0, abs=0, nan_ok=True), name
    assert 0.03 < metrics["beta_rmse_deg"] < 0.2  # the paper filter's floor (docs/results/paper.md)


def test_score_reads_a_log_with_true_columns_like_the_truth_frame(tmp_path):
    truth = truthsim.simulate("step-steer", speed_kph=80, steering_wheel_angle_deg=30,
                              duration_s=3)  # fmt: skip
    log = truthsim.measure(truth)
    run = truthsim.run_observer("fixed-ekf", log)
    from observers.logs.tables import with_truth

    from_frame = truthsim.score(run, truth)
    from_log = truthsim.score(run, with_truth(log, truth))
    pd.testing.assert_series_equal(from_frame.drop("us_per_step"), from_log.drop("us_per_step"))
    assert math.isnan(from_frame["cf_final_error_pct"])  # fixed-ekf has no stiffness state


def test_a_truth_model_tells_the_observer_its_reference_stiffness():
    truth = truthsim.simulate("step-steer", truth="two-track-7dof", speed_kph=60,
                              steering_wheel_angle_deg=20, duration_s=2)  # fmt: skip
    log = truthsim.measure(truth)
    told = truthsim.run_observer("adaptive-ekf", log, truth_model="two-track-7dof",
                                 initial_stiffness_fraction=1.0)  # fmt: skip
    # started at 100 % of the 7-DOF truth's actual stiffness (161.1 kN/rad), not the file's
    assert told.states[0, 4] == pytest.approx(truth["cornering_stiffness_front [N/rad]"][0])
    assert truth["cornering_stiffness_front [N/rad]"][0] == pytest.approx(161.1e3, rel=1e-3)
    metrics = truthsim.score(told, truth, truth_model="two-track-7dof")
    assert np.isfinite(metrics["cf_mean_rel_error_vs_secant_pct"])
    assert math.isnan(truthsim.score(told, truth)["cf_mean_rel_error_vs_secant_pct"])


def test_api_errors_name_the_problem():
    with pytest.raises(ConfigError, match="unknown manoeuvre type 'sine-pasing'"):
        truthsim.simulate("sine-pasing")
    with pytest.raises(ConfigError, match="no truth model named 'two-track'"):
        truthsim.simulate("sine-passing", truth="two-track")
    truth = truthsim.simulate("sine-passing", duration_s=1)
    with pytest.raises(ConfigError, match="unknown key sensors.gyro_noise"):
        truthsim.measure(truth, gyro_noise=1.0)


@pytest.mark.slow
def test_the_getting_started_python_example_runs(tmp_path):
    """The API example of the documentation's getting-started page, as written (its report
    goes to a temporary folder)."""
    import re
    from pathlib import Path

    page = (Path(__file__).resolve().parents[1] / "docs" / "getting-started.md").read_text()
    code = re.search(r"```python\n(.*?)```", page, re.S).group(1)
    assert 'out="truthsim-results/paper-linear"' in code
    code = code.replace('out="truthsim-results/paper-linear"', f'out=r"{tmp_path}"')
    namespace: dict = {}
    exec(compile(code, "getting-started.md", "exec"), namespace)  # noqa: S102 - our own docs
    assert namespace["metrics"]["beta_rmse_deg"] == pytest.approx(0.0885, abs=5e-4)
    assert (tmp_path / "results.csv").is_file()
