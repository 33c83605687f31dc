"""Declared search spaces, the tuning objectives against hand computations, and ``truthsim
tune`` on a 10-s simulated log: reproducibility for a seed, resume, failed trials, the errors
(docs/guide/tuning.md). The tests that run trials are slow-marked (a tuning imports optuna,
SQLAlchemy and matplotlib and writes a figure: seconds, whatever the trial count)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import truthsim
from observers.base import (
    ObserverRun,
    ObserverSettingsError,
    check_setting_bounds,
    search_space,
    setting,
    settings_with,
)
from observers.installed import get_observer
from observers.logs.tables import with_truth
from observers.truth_free.divergence import Divergence
from truthsim.cli import held_settings, main
from truthsim.config import read_settings_file
from truthsim.core import signal_names
from truthsim.errors import ConfigError
from truthsim.pipeline.metrics import MetricSettings
from truthsim.pipeline.suite import suite_from_mapping
from truthsim.tuning import score_settings, tune
from truthsim.tuning.data import TuningCase, measured_noise_settings
from truthsim.tuning.objectives import (
    OBJECTIVES,
    beta_rmse,
    block_masks,
    block_score,
    get_objective,
    innovation_likelihood,
    mean_plus_spread,
    nis_consistency,
    worst_regret,
)
from truthsim.tuning.space import settings_table, settings_yaml
from truthsim.vehicle import load_vehicle

pytest.importorskip("optuna")

BUILT_IN = ("adaptive-ekf", "fixed-ekf", "adaptive-ekf-zoh", "dugoff-ekf", "track-ekf")


# ------------------------------------------------------------------ search spaces


@dataclass(frozen=True)
class PluginSettings:
    """A plug-in's settings: one tuned number, one tuned tuple, one held number."""

    noise_std: float = setting(0.5, 1e-4, 50.0, "m/s^2", tune=(0.01, 5.0), scale="log")
    prior_std: tuple[float, float] = setting((1.0, 2.0), 1e-4, 180.0, "deg", tune=True)
    stiffness_fraction: float = setting(0.7, 0.1, 5.0)

    def __post_init__(self) -> None:
        check_setting_bounds(self, "plugin")


def test_a_plugin_declares_its_search_space_with_setting_alone():
    space = {d.name: d for d in search_space(PluginSettings)}
    assert list(space) == ["noise_std", "prior_std[0]", "prior_std[1]"]
    assert (space["noise_std"].low, space["noise_std"].high, space["noise_std"].scale) == (
        0.01, 5.0, "log",
    )  # fmt: skip
    # tune=True: the whole declared bounds, linear by default
    assert (space["prior_std[1]"].low, space["prior_std[1]"].high) == (1e-4, 180.0)
    assert space["prior_std[1]"].default == 2.0 and space["prior_std[1]"].index == 1
    mapping = settings_with(PluginSettings, {"prior_std[1]": 3.0, "noise_std": 0.2})
    assert mapping == {"prior_std": [1.0, 3.0], "noise_std": 0.2}


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"tune": (1e-5, 5.0), "scale": "log"}, "not inside the bounds"),
        ({"tune": (0.6, 5.0)}, "outside its tuning range"),
        ({"tune": (0.0, 5.0), "scale": "log"}, "needs low > 0"),
        ({"scale": "log"}, "without tune"),
        ({"tune": (0.01, 5.0), "scale": "cubic"}, "expected one of"),
    ],
)
def test_a_tuning_range_is_checked_where_it_is_declared(kwargs, message):
    with pytest.raises(ValueError, match=message):
        setting(0.5, 1e-4, 50.0, **kwargs)


@pytest.mark.parametrize("name", BUILT_IN)
def test_every_built_in_declares_log_scaled_noise_and_prior_ranges(name):
    settings_type = get_observer(name).Settings
    space = search_space(settings_type)
    names = {d.field for d in space}
    assert {"gyro_noise_std_deg_s", "accelerometer_noise_std"} <= names
    # vehicle parameters, prior means and floors are not tuned
    assert not any("fraction" in n and "std" not in n for n in names)
    assert not any("floor" in n or "initial_friction_coefficient" == n for n in names)
    defaults = settings_type()
    for d in space:
        assert d.scale == "log" and 0 < d.low < d.default < d.high
        assert getattr(defaults, d.field) == d.default
        settings_type(**{d.field: d.low})  # the ends of a range are accepted settings
        settings_type(**{d.field: d.high})


def test_settings_table_lists_bounds_and_tuning_ranges():
    text = settings_table(get_observer("fixed-ekf"))
    line = next(row for row in text.splitlines() if row.startswith("gyro_noise_std_deg_s"))
    assert line.split() == ["gyro_noise_std_deg_s", "1", "[0.0001,", "100]", "deg/s",
                            "[0.01,", "10]", "log"]  # fmt: skip
    fraction = next(row for row in text.splitlines() if row.startswith("stiffness_fraction"))
    assert fraction.split()[-2:] == ["-", "-"]
    assert "3 tunable setting(s)" in text


def test_observers_settings_command_prints_the_table(capsys):
    assert main(["observers", "--settings", "dugoff-ekf"]) == 0
    assert "friction_noise_std" in capsys.readouterr().out


# ------------------------------------------------------------------ objectives


def _run(time, innovations, covariances, sideslip, updated=None) -> ObserverRun:
    n = len(time)
    return ObserverRun(
        observer="test",
        state_names=(signal_names.SIDESLIP, signal_names.YAW_RATE),
        time=np.asarray(time, float),
        states=np.column_stack([sideslip, np.zeros(n)]),
        covariances=np.repeat(np.eye(2)[None], n, axis=0),
        innovations=np.asarray(innovations, float),
        innovation_covariances=np.asarray(covariances, float),
        updated=np.ones(n, bool) if updated is None else np.asarray(updated),
        seconds_per_step=0.0,
    )


def test_objectives_against_a_hand_computation():
    # samples at t = 0, 0.5 (inside the 1-s adaptation window: not scored), 1, 1.5, 2 (the
    # last not updated: not scored)
    time = [0.0, 0.5, 1.0, 1.5, 2.0]
    innovations = [[9, 9], [9, 9], [1.0, 1.0], [2.0, 0.0], [9, 9]]
    covariances = [np.eye(2)] * 2 + [np.diag([2.0, 0.5]), 4 * np.eye(2), np.eye(2)]
    sideslip = np.radians([5.0, 5.0, 1.0, -2.0, 5.0])
    run = _run(time, innovations, covariances, sideslip, [True, True, True, True, False])
    truth = {signal_names.SIDESLIP: np.zeros(5)}
    settings = MetricSettings()
    # update 1: log det = log(2 · 0.5) = 0, NIS = 1/2 + 1/0.5 = 2.5;
    # update 2: log det = log 16, NIS = 4/4 = 1
    assert innovation_likelihood(run, truth, settings) == pytest.approx(
        (2.5 + math.log(16.0) + 1.0) / 2
    )
    assert nis_consistency(run, truth, settings) == pytest.approx(abs(math.log(1.75 / 2)))
    assert beta_rmse(run, truth, settings) == pytest.approx(math.sqrt((1 + 4) / 2))


def test_blocks_cut_the_scored_samples_into_contiguous_equal_parts():
    # 11 samples at 0.25 s: the first four (t < 1 s) are not scored, the last is not updated
    time = np.arange(11) * 0.25
    updated = np.ones(11, bool)
    updated[-1] = False
    sideslip = np.radians([9, 9, 9, 9, 1.0, 1.0, 2.0, 2.0, 3.0, 4.0, 9])
    run = _run(time, np.ones((11, 2)), [np.eye(2)] * 11, sideslip, updated)
    truth = {signal_names.SIDESLIP: np.zeros(11)}
    masks = block_masks(run, truth, MetricSettings(), 3)
    # scored samples 4..9 (six): blocks of two, in time order
    assert [np.flatnonzero(m).tolist() for m in masks] == [[4, 5], [6, 7], [8, 9]]
    per_block = [beta_rmse(run, truth, MetricSettings(), m) for m in masks]
    assert per_block == pytest.approx([1.0, 2.0, math.sqrt((9 + 16) / 2)])
    goal = OBJECTIVES["beta-rmse"]
    # one block: the plain objective, exactly
    whole = beta_rmse(run, truth, MetricSettings())
    assert block_score(goal, run, truth, MetricSettings()) == whole
    # mean + population std of the three
    expected = np.mean(per_block) + np.std(per_block)
    assert block_score(goal, run, truth, MetricSettings(), 3) == pytest.approx(expected)
    # worst regret against a baseline: the largest per-block loss
    baseline = np.array([2.0, 1.5, 4.0])
    assert block_score(goal, run, truth, MetricSettings(), 3, baseline) == pytest.approx(0.5)


def test_mean_plus_spread_and_worst_regret_by_hand():
    assert mean_plus_spread([1.0, 2.0, 3.0]) == pytest.approx(2.0 + math.sqrt(2.0 / 3.0))
    assert mean_plus_spread([0.4, 0.4]) == 0.4  # no spread: the mean
    assert math.isnan(mean_plus_spread([1.0, math.nan]))
    # the defaults against themselves score 0; better in every block: negative
    assert worst_regret([1.0, 2.0], [1.0, 2.0]) == 0.0
    assert worst_regret([0.5, 1.5], [1.0, 2.0]) == pytest.approx(-0.5)
    # better in one block, worse in the other: the loss counts
    assert worst_regret([0.1, 2.3], [1.0, 2.0]) == pytest.approx(0.3)
    # a block where the defaults failed is left out; none left: the mean
    assert worst_regret([0.1, 2.3], [math.nan, 2.0]) == pytest.approx(0.3)
    assert worst_regret([1.0, 3.0], [math.nan, math.nan]) == 2.0
    assert math.isnan(worst_regret([math.nan, 1.0], [1.0, 1.0]))


def test_measured_noise_is_each_channel_minus_its_moving_average():
    # white noise of known σ on a slow sine: the 21-sample moving average keeps the sine,
    # the residual's RMS is σ·sqrt(1 − 1/21) (the average holds 1/21 of each sample's noise)
    rng = np.random.default_rng(4)
    n = 20000
    t = np.arange(n) * 0.01
    slow = 0.05 * np.sin(0.2 * t)
    frame = pd.DataFrame({
        signal_names.TIME: t, signal_names.STEER_ANGLE: slow, signal_names.SPEED: np.full(n, 20.0),
        signal_names.YAW_RATE: slow + rng.normal(0, math.radians(0.4), n),
        signal_names.LATERAL_ACCELERATION: slow + rng.normal(0, 1.1, n),
    })  # fmt: skip
    case = TuningCase("c", load_vehicle("paper-sedan").single_track(), {}, log=frame)
    measured = measured_noise_settings(get_observer("adaptive-ekf"), [case], {})
    shrink = math.sqrt(1 - 1 / 21)
    assert set(measured) == {"gyro_noise_std_deg_s", "accelerometer_noise_std"}
    assert measured["gyro_noise_std_deg_s"] == pytest.approx(0.4 * shrink, rel=0.02)
    assert measured["accelerometer_noise_std"] == pytest.approx(1.1 * shrink, rel=0.02)
    # a held setting stays the user's
    adaptive = get_observer("adaptive-ekf")
    held = measured_noise_settings(adaptive, [case], {"gyro_noise_std_deg_s": 1.0})
    assert set(held) == {"accelerometer_noise_std"}


@pytest.mark.parametrize(
    "options, message",
    [
        ({"blocks": 0}, r"--blocks 0: expected an integer in \[1, 100\]"),
        ({"trials": True}, r"^--trials True: expected an integer$"),
        ({"blocks": True}, r"^--blocks True: expected an integer$"),
        ({"seed": False}, r"^--seed False: expected an integer$"),
        ({"blocks": 3, "block_score": "worst"}, "--block-score 'worst': expected one of"),
    ],
)
def test_bad_counts_and_block_options_are_one_line_before_anything_is_read(
    options, message, tmp_path
):
    with pytest.raises(ConfigError, match=message):
        tune("fixed-ekf", tmp_path / "no-log.csv", out=tmp_path / "out", **options)
    assert not (tmp_path / "out").exists()


def test_unknown_objective_suggests_the_near_one():
    with pytest.raises(ConfigError, match=r"'beta-rmes'.*did you mean 'beta-rmse'"):
        get_objective("beta-rmes")


# ------------------------------------------------------------------ tune on a short log


@pytest.fixture(scope="module")
def short_log(tmp_path_factory) -> Path:
    """10 s of the paper's sine passing at 80 km/h (linear truth) with its truth."""
    truth = truthsim.simulate("sine-passing", speed_kph=80, seed=1)
    log = with_truth(truthsim.measure(truth, seed=1), truth)
    path = tmp_path_factory.mktemp("tune-log") / "log.csv"
    log.to_csv(path, index=False)
    return path


@pytest.fixture(scope="module")
def log_without_truth(short_log) -> Path:
    frame = pd.read_csv(short_log)
    path = short_log.with_name("no-truth.csv")
    frame[list(signal_names.LOG_COLUMNS)].to_csv(path, index=False)
    return path


def _tune(log: Path, out: Path, trials: int, **kwargs) -> truthsim.tuning.TuneResult:
    kwargs.setdefault("objective", "beta-rmse")
    return tune("fixed-ekf", log, out=out, trials=trials, seed=3, vehicle="paper-sedan",
                **kwargs)  # fmt: skip


def _history(result) -> pd.DataFrame:
    return result.frame().drop(columns=["seconds"])


@pytest.mark.slow
def test_tune_is_reproducible_for_a_seed_and_resumes_to_the_same_trials(short_log, tmp_path):
    first = _tune(short_log, tmp_path / "a", 6)
    again = _tune(short_log, tmp_path / "b", 6)
    pd.testing.assert_frame_equal(_history(first), _history(again))
    # trial 0 is the defaults; the best is never worse than them
    assert first.trials[0].params == {
        "steer_noise_std_deg": 0.3, "gyro_noise_std_deg_s": 1.0, "accelerometer_noise_std": 0.5,
    }  # fmt: skip
    assert first.best.value <= first.default_value
    # resume: 3 trials, then the same command with 6 continues to the same 6
    _tune(short_log, tmp_path / "c", 3)
    resumed = _tune(short_log, tmp_path / "c", 6)
    pd.testing.assert_frame_equal(_history(resumed), _history(first))
    # the outputs: the best settings reproduce the best trial's objective
    settings = read_settings_file(tmp_path / "a" / "best-settings.yaml")
    assert set(settings) == set(first.best.params)
    value = score_settings("fixed-ekf", short_log, vehicle="paper-sedan", settings=settings)
    assert value == pytest.approx(first.best.value, rel=1e-6)
    trials = pd.read_csv(tmp_path / "a" / "trials.csv")
    assert list(trials.columns[:6]) == [
        "trial", "state", "objective", "best_so_far", "seconds", "failure",
    ]  # fmt: skip
    assert len(trials) == 6 and (tmp_path / "a" / "objective.png").stat().st_size > 1000


@pytest.mark.slow
def test_worst_regret_tuning_starts_at_zero_with_the_defaults_and_is_reproducible(
    short_log, tmp_path
):
    options = {"blocks": 3, "block_score": "worst-regret"}
    first = _tune(short_log, tmp_path / "r1", 5, **options)
    again = _tune(short_log, tmp_path / "r2", 5, **options)
    pd.testing.assert_frame_equal(_history(first), _history(again))
    # trial 0 is the defaults, which lose nothing against themselves: exactly 0
    assert first.trials[0].params["gyro_noise_std_deg_s"] == 1.0
    assert first.default_value == 0.0 and first.best.value <= 0.0
    # the folder remembers the method: another block score is another tuning
    with pytest.raises(ConfigError, match="blocks"):
        _tune(short_log, tmp_path / "r1", 5, blocks=3)
    # measured noise: the gyro and accelerometer settings are held, and written
    held = _tune(short_log, tmp_path / "m", 2, measured_noise=True)
    assert set(held.trials[0].params) == {"steer_noise_std_deg"}
    assert {"gyro_noise_std_deg_s", "accelerometer_noise_std"} <= set(held.best_settings)


@pytest.mark.slow
def test_a_truth_free_objective_runs_on_a_log_without_truth(log_without_truth, tmp_path):
    result = _tune(log_without_truth, tmp_path / "t", 3, objective="innovation-likelihood")
    assert result.best is not None and math.isfinite(result.best.value)


@pytest.mark.slow
def test_a_diverged_trial_is_recorded_failed(short_log, tmp_path, monkeypatch):
    import truthsim.tuning.study as study

    calls = []

    def every_other(run, vehicle):
        calls.append(1)
        return Divergence(10, 0.1, "test rule") if len(calls) % 2 == 0 else None

    monkeypatch.setattr(study, "find_divergence", every_other)
    result = _tune(short_log, tmp_path / "f", 4)
    states = [t.state for t in result.trials]
    assert states == ["ok", "failed", "ok", "failed"]
    assert "diverged" in result.trials[1].failure and math.isnan(result.trials[1].value)
    assert pd.read_csv(tmp_path / "f" / "trials.csv").state.tolist() == states


@pytest.mark.slow
def test_parallel_workers_run_exactly_the_trials_asked_for(short_log, tmp_path):
    result = _tune(short_log, tmp_path / "w", 5, workers=2)
    assert [t.number for t in result.trials] == [0, 1, 2, 3, 4]
    assert result.trials[0].params["gyro_noise_std_deg_s"] == 1.0  # the defaults first
    assert all(t.state == "failed" or math.isfinite(t.value) for t in result.trials)


@pytest.mark.slow
def test_a_folder_of_another_tuning_is_refused(short_log, tmp_path):
    _tune(short_log, tmp_path / "x", 2)
    with pytest.raises(ConfigError, match="holds a tuning with objective 'beta-rmse'"):
        _tune(short_log, tmp_path / "x", 2, objective="nis-consistency")


def test_a_folder_another_tune_is_running_in_is_refused(short_log, tmp_path):
    import fcntl

    folder = tmp_path / "busy"
    folder.mkdir()
    with open(folder / "tune.db", "ab") as handle:
        fcntl.flock(handle, fcntl.LOCK_EX)
        with pytest.raises(ConfigError, match="another truthsim tune is running in it"):
            _tune(short_log, folder, 2, force=True)


# ------------------------------------------------------------------ bad input: one line


def _cli(args, capsys) -> tuple[int, str]:
    status = main(args)
    return status, capsys.readouterr().err.strip()


def test_bad_input_is_one_line_and_writes_nothing(short_log, log_without_truth, tmp_path, capsys):
    out = tmp_path / "out"
    base = ["tune", "fixed-ekf", "--vehicle", "paper-sedan", "--trials", "2", "--quiet"]
    cases = [
        (["--on", str(short_log), "--set", "gyro_noise_std_deg_s=1e9"],
         "gyro_noise_std_deg_s = 1000000000.0: expected a number in [0.0001, 100] deg/s"),
        (["--on", str(short_log), "--objective", "innovation-likelihod"],
         "did you mean 'innovation-likelihood'"),
        (["--on", str(log_without_truth)], "needs a sideslip truth channel"),
        (["--on", str(short_log), "--from-s", "0", "--to-s", "1.5", "--blocks", "100"],
         "--blocks 100: log.csv t=0-1.5 s has 51 sample(s) to score (measured, 1 s or more "
         "after its start), fewer than the 100 blocks (one each): every trial would fail; "
         "expected at most 51 blocks or a longer span"),
        (["--on", str(short_log), "--from-s", "0", "--to-s", "3", "--objective",
          "innovation-likelihood", "--horizon-s", "5"],
         "--horizon-s 5: log.csv t=0-3 s, an update every 500 samples from sample 0 has 0 "
         "sample(s) to score"),
    ]  # fmt: skip
    for extra, message in cases:
        status, err = _cli([*base, *extra, "--out", str(out)], capsys)
        assert status == 2 and message in err and len(err.splitlines()) == 1, err
        assert not out.exists()
    # an input inside --out: refused, the folder left as it was
    before = sorted(p.name for p in short_log.parent.iterdir())
    status, err = _cli([*base, "--on", str(short_log), "--out", str(short_log.parent)], capsys)
    assert status == 2 and "an input of this run" in err and len(err.splitlines()) == 1
    assert sorted(p.name for p in short_log.parent.iterdir()) == before
    status, err = _cli([*base, "--on", str(short_log), "--out", str(short_log)], capsys)
    assert status == 2 and "is a file" in err


def test_missing_optuna_names_the_extra(monkeypatch):
    import builtins

    import truthsim.tuning.study as study

    real_import = builtins.__import__

    def no_optuna(name, *args, **kwargs):
        if name == "optuna":
            raise ImportError("no optuna")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_optuna)
    with pytest.raises(ConfigError, match=r"pip install 'truthsim\[tune\]'"):
        study.require_optuna()


# ------------------------------------------------------------------ settings files


def test_settings_files_for_estimate_and_suites(tmp_path):
    path = tmp_path / "tuned.yaml"
    path.write_text(settings_yaml({"gyro_noise_std_deg_s": 1e-2, "initial_std": (1.0, 2.0)},
                                  ["a header"]))  # fmt: skip
    assert read_settings_file(path) == {"gyro_noise_std_deg_s": 0.01, "initial_std": [1.0, 2.0]}
    # estimate --settings FILE --set KEY=VALUE: --set wins
    assert held_settings(str(path), ["gyro_noise_std_deg_s=0.5"])["gyro_noise_std_deg_s"] == 0.5
    suite = suite_from_mapping(
        {
            "vehicle": "paper-sedan", "seeds": [1], "truth": "linear-single-track",
            "observers": [{"name": "fixed-ekf", "settings": "tuned.yaml"},
                          {"name": "adaptive-ekf", "settings": {"steer_noise_std_deg": 0.2}}],
            "cases": [{"name": "c", "maneuver": {"type": "sine-passing"}}],
        },
        tmp_path / "suite.yaml",
    )  # fmt: skip
    entry = suite.observers[0]
    assert entry.settings == {"gyro_noise_std_deg_s": 0.01, "initial_std": [1.0, 2.0]}
    assert entry.settings_file == tmp_path / "tuned.yaml"
    assert suite.observers[1].settings == {"steer_noise_std_deg": 0.2}
    with pytest.raises(ConfigError, match=r"observers\[0\].settings .*missing.yaml: no such"):
        suite_from_mapping(
            {
                "vehicle": "paper-sedan", "seeds": [1], "truth": "linear-single-track",
                "observers": [{"name": "fixed-ekf", "settings": "missing.yaml"}],
                "cases": [{"name": "c", "maneuver": {"type": "sine-passing"}}],
            },
            tmp_path / "suite.yaml",
        )  # fmt: skip


def test_a_setting_outside_its_bounds_from_a_file_is_refused(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text("accelerometer_noise_std: -1\n")
    with pytest.raises(ObserverSettingsError, match="accelerometer_noise_std = -1"):
        get_observer("fixed-ekf").from_settings(
            truthsim.load_vehicle("paper-sedan").single_track(), read_settings_file(path)
        )


def test_the_committed_tuned_files_are_settings_of_their_observers():
    folder = Path(__file__).resolve().parents[1] / "benchmarks" / "suites" / "tuned"
    files = sorted(folder.glob("*.yaml"))
    assert files
    vehicle = truthsim.load_vehicle("stanford-track-car").single_track()
    for path in files:
        observer, objective = path.name.removesuffix(".yaml").rsplit(".", 1)
        text = path.read_text()
        assert "FIRST HALF" in text and f"--objective {objective}" in text, path.name
        assert "--from-s 149.99 --to-s 274.99" in text, path.name  # the leaderboard's half
        method = {"beta-rmse": "--blocks 5 --block-score worst-regret",
                  "innovation-likelihood": "--horizon-s 3"}[objective]  # fmt: skip
        assert method in text, path.name
        get_observer(observer).from_settings(vehicle, read_settings_file(path))
    tuned = {path.name.split(".")[0] for path in files}
    assert tuned == {*BUILT_IN, "ukf", "track-ukf"} and len(files) == 2 * len(tuned)


@pytest.mark.slow
def test_on_a_suite_a_trial_is_the_mean_over_its_runs(tmp_path):
    suite = tmp_path / "tiny.yaml"
    suite.write_text(
        "name: tiny\ntruth: linear-single-track\nvehicle: paper-sedan\nseeds: [1, 2]\n"
        "observers: [fixed-ekf]\ncases:\n  - name: sine\n"
        "    maneuver: {type: sine-passing, speed_kph: 80}\n"
    )
    result = tune("fixed-ekf", suite, out=tmp_path / "out", trials=2, seed=1)
    import optuna

    study = optuna.load_study(study_name="truthsim-tune",
                              storage=f"sqlite:///{tmp_path / 'out' / 'tune.db'}")  # fmt: skip
    for trial, stored in zip(result.trials, study.trials, strict=True):
        per_run = [v for k, v in stored.user_attrs.items() if k.startswith("case: ")]
        assert len(per_run) == 2  # (sine, seed 1) and (sine, seed 2)
        assert trial.value == pytest.approx(np.mean(per_run))


def test_on_a_suite_a_log_case_is_its_span_scored_against_its_truth(short_log, tmp_path):
    suite = tmp_path / "mixed.yaml"
    suite.write_text(
        "name: mixed\ntruth: linear-single-track\nvehicle: paper-sedan\nseeds: [1]\n"
        "observers: [fixed-ekf]\ncases:\n  - name: sine\n"
        "    maneuver: {type: sine-passing, speed_kph: 80, duration_s: 4}\n"
        f"  - {{name: drive, log: {short_log}, vehicle: paper-sedan, from_s: 2, to_s: 8}}\n"
    )
    result = tune("fixed-ekf", suite, out=tmp_path / "out", trials=2, seed=1)
    import optuna

    study = optuna.load_study(study_name="truthsim-tune",
                              storage=f"sqlite:///{tmp_path / 'out' / 'tune.db'}")  # fmt: skip
    names = sorted(k for k in study.trials[0].user_attrs if k.startswith("case: "))
    assert len(names) == 2 and any("drive (log.csv t=2-8 s)" in n for n in names), names
    for trial, stored in zip(result.trials, study.trials, strict=True):
        per_run = [v for k, v in stored.user_attrs.items() if k.startswith("case: ")]
        assert trial.value == pytest.approx(np.mean(per_run))
