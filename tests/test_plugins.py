"""Third-party observers and truth models show up through their entry-point groups, without
code changes here."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

from maneuvers import SinePassing
from truthsim.errors import SimulationError
from truthsim.models.single_track import LinearSingleTrack
from truthsim.pipeline.simulate import simulate
from truthsim.vehicle import load_vehicle

PLUGIN_MODULE = '''
from dataclasses import dataclass, replace

from observers.estimators.fixed_ekf import FixedEKFSettings, FixedStiffnessEKF
from truthsim.models.base import COMMON_TRUTH_COLUMNS, TruthSignals
from truthsim.models.single_track import LinearSingleTrack


@dataclass(frozen=True)
class ExactSettings(FixedEKFSettings):
    stiffness_fraction: float = 1.0


class ExactStiffnessEKF(FixedStiffnessEKF):
    """A plug-in: the fixed-stiffness EKF told the true stiffness."""

    name = "exact-stiffness-ekf"
    description = "plug-in test observer: fixed EKF with the nominal stiffness"
    Settings = ExactSettings


class StiffTyreTruth(LinearSingleTrack):
    """A plug-in truth: the linear model on tyres 25 % stiffer than the vehicle file says,
    with its lateral velocity as a further truth column."""

    name = "stiff-tyre-linear"
    description = "plug-in test truth: linear single-track, tyres 25 % stiffer"
    signals = TruthSignals(columns=COMMON_TRUTH_COLUMNS + ("lateral_velocity [m/s]",))

    @classmethod
    def from_vehicle(cls, vehicle, road_friction=1.0):
        cls.check_road_friction(road_friction)
        params = vehicle.single_track()
        return cls(replace(
            params,
            cornering_stiffness_front=1.25 * params.cornering_stiffness_front,
            cornering_stiffness_rear=1.25 * params.cornering_stiffness_rear,
        ))

    def truth(self, time, states, steer_angle, target_speed):
        frame = super().truth(time, states, steer_angle, target_speed)
        frame["lateral_velocity [m/s]"] = frame["speed [m/s]"] * frame["sideslip [rad]"]
        return frame
'''


def install_fake_plugin(root: Path) -> None:
    """What ``pip install`` of a package declaring the entry points leaves on sys.path."""
    (root / "my_truthsim_plugin.py").write_text(PLUGIN_MODULE)
    info = root / "my_truthsim_plugin-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text(
        "Metadata-Version: 2.1\nName: my-truthsim-plugin\nVersion: 0.1\n"
    )
    (info / "entry_points.txt").write_text(
        "[truthsim.observers]\nexact-stiffness-ekf = my_truthsim_plugin:ExactStiffnessEKF\n\n"
        "[truthsim.truth_models]\nstiff-tyre-linear = my_truthsim_plugin:StiffTyreTruth\n"
    )


@pytest.fixture
def plugin_env(tmp_path) -> dict[str, str]:
    plugin_root = tmp_path / "site"
    plugin_root.mkdir()
    install_fake_plugin(plugin_root)
    return dict(os.environ, PYTHONPATH=str(plugin_root))


def _truthsim(env: dict[str, str], cwd: Path, *args: str) -> subprocess.CompletedProcess:
    command = [sys.executable, "-m", "truthsim.cli", *args]
    return subprocess.run(command, env=env, capture_output=True, text=True, cwd=cwd)


def test_a_plugin_observer_is_listed_and_runs_in_a_suite(tmp_path, plugin_env):
    suite = tmp_path / "plugin.yaml"
    suite.write_text(
        "truth: linear-single-track\nvehicle: paper-sedan\nseeds: [1]\n"
        "observers: [exact-stiffness-ekf, fixed-ekf]\n"
        "cases:\n  - name: sine\n    maneuver: {type: sine-passing, duration_s: 3}\n"
    )
    listed = _truthsim(plugin_env, tmp_path, "observers")
    assert listed.returncode == 0, listed.stderr
    assert "exact-stiffness-ekf  plug-in test observer" in listed.stdout
    out = tmp_path / "report"
    bench = _truthsim(plugin_env, tmp_path, "bench", "--suite", str(suite), "--out", str(out),
                      "--no-figures")  # fmt: skip
    assert bench.returncode == 0, bench.stderr
    results = pd.read_csv(out / "results.csv").set_index("observer")
    # told the true stiffness, it beats the paper's 20 %-low fixed filter by far
    assert (
        results.loc["exact-stiffness-ekf", "beta_rmse_deg"]
        < 0.3 * results.loc["fixed-ekf", "beta_rmse_deg"]
    )


def test_a_plugin_truth_model_is_listed_and_runs_in_a_suite(tmp_path, plugin_env):
    listed = _truthsim(plugin_env, tmp_path, "truth-models")
    assert listed.returncode == 0, listed.stderr
    assert "stiff-tyre-linear" in listed.stdout and "plug-in test truth" in listed.stdout
    assert "two-track-7dof" in listed.stdout  # the built-ins through the same group
    suite = tmp_path / "plugin-truth.yaml"
    suite.write_text(
        "vehicle: paper-sedan\nseeds: [1]\n"
        "observers:\n  - {name: fixed-ekf, label: told, settings: {stiffness_fraction: 1.0}}\n"
        "cases:\n"
        "  - {name: stiff, truth: stiff-tyre-linear, maneuver: {type: sine-passing}}\n"
        "  - {name: file, truth: linear-single-track, maneuver: {type: sine-passing}}\n"
    )
    out = tmp_path / "report"
    bench = _truthsim(plugin_env, tmp_path, "bench", "--suite", str(suite), "--out", str(out),
                      "--no-figures")  # fmt: skip
    assert bench.returncode == 0, bench.stderr
    results = pd.read_csv(out / "results.csv").set_index("case")
    assert results.loc["stiff", "truth"] == "stiff-tyre-linear"
    # the observers are told the plug-in's own reference stiffness (observer_parameters):
    # a fixed EKF at 100 % of it tracks the stiffer car as well as it tracks the file's car
    assert results.loc["stiff", "beta_rmse_deg"] < 1.5 * results.loc["file", "beta_rmse_deg"]
    series = pd.read_csv(out / "timeseries" / "stiff" / "seed-1" / "log_and_truth.csv")
    truth_stiffness = series["true_cornering_stiffness_front [N/rad]"]
    assert truth_stiffness.iloc[0] == pytest.approx(1.25 * 117240.0)
    velocity = series["true_lateral_velocity [m/s]"]  # the declared extra column
    assert velocity.to_numpy() == pytest.approx(
        (series["true_speed [m/s]"] * series["true_sideslip [rad]"]).to_numpy()
    )


def test_a_truth_frame_that_does_not_match_its_declaration_is_an_error():
    class Undeclared(LinearSingleTrack):
        name = "undeclared"

        def truth(self, time, states, steer_angle, target_speed):
            frame = super().truth(time, states, steer_angle, target_speed)
            frame["surprise [-]"] = 0.0
            return frame

    model = Undeclared(load_vehicle("paper-sedan").single_track())
    with pytest.raises(SimulationError, match=r"'undeclared'.*surprise.*TruthModel.signals"):
        simulate(model, SinePassing(duration=0.1), 20.0)
