"""The compiled fast path (observers.kernels, observers.estimators.many_logs) against the Python
reference.

The Python loop (``run(log, reference=True)``) is the tested reference; every built-in EKF's
kernel must give the same estimates, covariances and innovations to 1e-9 of each quantity's
scale, on logs that exercise the cycle's rules: the paper's sine passing, step steers, a
stretch below the minimum speed, uneven time steps, and a saturating 7-DOF log.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pandas as pd
import pytest
from numba import njit

from observers.base import Sample
from observers.estimators.adaptive_ekf import AdaptiveEKF, AdaptiveEKFSettings
from observers.estimators.adaptive_ekf_zoh import AdaptiveEKFZOH
from observers.estimators.dugoff_ekf import DugoffEKF
from observers.estimators.fixed_ekf import FixedEKFSettings, FixedStiffnessEKF
from observers.estimators.many_logs import run_many
from observers.estimators.track_ekf import TrackEKF
from observers.kernels import cycle
from observers.logs.tables import LogError, log_signals, truth_columns, validate_log
from tests.test_tyres import DUGOFF_SCALAR_CASES
from truthsim.core import signal_names
from truthsim.models.single_track import LinearSingleTrack
from truthsim.models.two_track import TwoTrackModel
from truthsim.pipeline.metrics import score
from truthsim.pipeline.runner import build_maneuver
from truthsim.pipeline.sensors import SensorSettings, measure
from truthsim.pipeline.simulate import SimulationSettings, simulate
from truthsim.vehicle import load_vehicle
from tyres.dugoff import dugoff_lateral_force, dugoff_lateral_force_scalar

BUILT_IN = (AdaptiveEKF, FixedStiffnessEKF, AdaptiveEKFZOH, DugoffEKF, TrackEKF)
#: agreement of the compiled path with the Python loop, relative to each quantity's scale
TOLERANCE = 1e-9
VEHICLE = load_vehicle("paper-sedan")


def compiled_model_of(observer_class: type) -> object | None:
    """The compiled model an instance of the class runs with (None: the Python loop)."""
    return observer_class(VEHICLE.single_track()).compiled()


def _linear_log(spec: dict, seed: int = 1) -> pd.DataFrame:
    """A sensor log of the linear single-track truth on the manoeuvre ``spec``, with the true
    sideslip and yaw rate as truth columns (observers.logs.tables)."""
    maneuver = build_maneuver(spec, VEHICLE, None)
    plant = LinearSingleTrack(VEHICLE.single_track())
    truth = simulate(plant, maneuver, VEHICLE.steering_ratio, SimulationSettings(seed=seed))
    log = measure(truth, SensorSettings(), seed=seed + 1)
    log[signal_names.SIDESLIP] = truth[signal_names.SIDESLIP].to_numpy()
    log[signal_names.TRUE_PREFIX + signal_names.YAW_RATE] = truth[signal_names.YAW_RATE].to_numpy()
    return log


def _with_slow_stretch(log: pd.DataFrame, first: int, last: int) -> pd.DataFrame:
    """The log with its speed ramped down to 1 m/s and back over rows first..last (the
    measured signals stay as they were: the test is about the minimum-speed rule)."""
    slow = log.copy()
    n = last - first
    profile = np.abs(np.linspace(-1.0, 1.0, n))  # 1 -> 0 -> 1
    speed = slow[signal_names.SPEED].to_numpy().copy()
    speed[first:last] = 1.0 + (speed[first:last] - 1.0) * profile
    slow[signal_names.SPEED] = speed
    return slow


def _logs() -> dict[str, pd.DataFrame]:
    sine = _linear_log({"type": "sine-passing", "duration_s": 6.0})
    step_50 = _linear_log(
        {"type": "step-steer", "speed_kph": 50, "steering_wheel_angle_deg": 30, "duration_s": 5}
    )
    step_100 = _linear_log(
        {"type": "step-steer", "speed_kph": 100, "steering_wheel_angle_deg": 50, "duration_s": 5},
        seed=3,
    )
    slow_middle = _with_slow_stretch(sine, 150, 350)  # below 3 m/s for about 0.8 s
    slow_start = sine.copy()
    slow_start.loc[:49, signal_names.SPEED] = 2.0  # the first 50 samples are held
    uneven = sine.copy()
    rng = np.random.default_rng(5)
    uneven[signal_names.TIME] = uneven[signal_names.TIME] + rng.uniform(-0.004, 0.004, len(uneven))
    uneven.loc[0, signal_names.TIME] = 0.0
    return {
        "sine 80 km/h": sine,
        "step 50 km/h 30 deg": step_50,
        "step 100 km/h 50 deg": step_100,
        "below 3 m/s mid-log": slow_middle,
        "below 3 m/s at start": slow_start,
        "uneven time steps": uneven,
    }


@pytest.fixture(scope="module")
def logs() -> dict[str, pd.DataFrame]:
    return _logs()


@pytest.fixture(scope="module")
def saturating() -> tuple[pd.DataFrame, object]:
    """7-DOF truth, sine passing with 90 deg at the steering wheel (about 0.9 g), and the
    vehicle as an observer sees it (nominal stiffness = the truth's actual axle values)."""
    spec = {"type": "sine-passing", "amplitude_deg": 90.0, "duration_s": 4.0}
    maneuver = build_maneuver(spec, VEHICLE, None)
    settings = SimulationSettings(seed=4)
    model = TwoTrackModel(VEHICLE)
    truth = simulate(model, maneuver, VEHICLE.steering_ratio, settings)
    peak = float(np.max(np.abs(truth[signal_names.LATERAL_ACCELERATION]))) / 9.81
    assert peak > 0.8, peak  # the tyres saturate
    return measure(truth, SensorSettings(), seed=5), model.observer_parameters()


def relative_differences(fast, reference) -> dict[str, float]:
    """Largest |fast − reference| of each output over its scale: a state's largest |value|
    over the log; sqrt(max P_ii · max P_jj) for a covariance entry; likewise for the
    innovations and their covariance (over the updated samples). A zero scale demands
    equality."""
    done = reference.updated

    def scaled(a: np.ndarray, b: np.ndarray, scale: np.ndarray) -> float:
        if a.size == 0:  # no sample updated
            return 0.0
        return float(np.max(np.abs(a - b) / np.maximum(scale, np.finfo(float).tiny)))

    def covariance_scale(p: np.ndarray) -> np.ndarray:
        sigma = np.sqrt(np.max(np.diagonal(p, axis1=1, axis2=2), axis=0, initial=0.0))
        return np.outer(sigma, sigma)

    return {
        "states": scaled(fast.states, reference.states, np.max(np.abs(reference.states), 0)),
        "covariances": scaled(
            fast.covariances, reference.covariances, covariance_scale(reference.covariances)
        ),
        "innovations": scaled(
            fast.innovations[done],
            reference.innovations[done],
            np.max(np.abs(reference.innovations[done]), 0, initial=0.0),
        ),
        "innovation_covariances": scaled(
            fast.innovation_covariances[done],
            reference.innovation_covariances[done],
            covariance_scale(reference.innovation_covariances[done]),
        ),
    }


def assert_runs_agree(fast, reference) -> None:
    np.testing.assert_array_equal(fast.updated, reference.updated)
    np.testing.assert_array_equal(fast.time, reference.time)
    assert fast.state_names == reference.state_names and fast.observer == reference.observer
    held = ~reference.updated
    assert np.isnan(fast.innovations[held]).all()
    assert np.isnan(fast.innovation_covariances[held]).all()
    for name, difference in relative_differences(fast, reference).items():
        assert difference <= TOLERANCE, f"{name}: {difference:.2e}"


@pytest.mark.parametrize("observer_class", BUILT_IN, ids=lambda c: c.name)
def test_compiled_run_equals_the_python_loop(observer_class, logs):
    for name, log in logs.items():
        observer = observer_class(VEHICLE.single_track())
        assert observer.compiled() is not None
        fast = observer.run(log)
        reference = observer.run(log, reference=True)
        assert_runs_agree(fast, reference)
        if name.startswith("below 3 m/s"):
            assert 0 < reference.updated.sum() < len(log), name


@pytest.mark.parametrize("observer_class", BUILT_IN, ids=lambda c: c.name)
def test_compiled_run_equals_the_python_loop_on_a_saturating_7dof_log(observer_class, saturating):
    log, vehicle = saturating
    observer = observer_class(vehicle)
    assert_runs_agree(observer.run(log), observer.run(log, reference=True))


def test_dugoff_filter_saturates_on_the_7dof_log(saturating):
    """The 7-DOF log drives dugoff-ekf's model into its sliding branch (λ < 1), so the
    agreement above covers both Dugoff branches of the kernel."""
    log, vehicle = saturating
    run = DugoffEKF(vehicle).run(log)
    observer = DugoffEKF(vehicle)
    beta, r, cf, mu = run.states[:, 0], run.states[:, 1], run.states[:, 4], run.states[:, 6]
    speed = log[signal_names.SPEED].to_numpy()
    steer = log[signal_names.STEER_ANGLE].to_numpy()
    slip_front = beta + vehicle.cg_to_front_axle * r / speed - steer
    linear_force = cf * np.abs(np.tan(slip_front))
    assert np.any(linear_force > 0.5 * mu * observer.axle_loads[0])  # λ_F < 1 somewhere


def test_run_leaves_the_observer_where_the_python_loop_does(logs):
    log = logs["below 3 m/s mid-log"].iloc[:250]  # ends inside the slow stretch
    fast, reference = AdaptiveEKF(VEHICLE.single_track()), AdaptiveEKF(VEHICLE.single_track())
    fast.run(log)
    reference.run(log, reference=True)
    np.testing.assert_allclose(fast.x, reference.x, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(fast.P, reference.P, rtol=1e-9, atol=1e-20)
    assert fast._previous_time == reference._previous_time
    assert fast._last_input == reference._last_input is not None
    following = Sample(log[signal_names.TIME].iloc[-1] + 0.01, 0.01, 20.0, 0.1, 1.0)
    np.testing.assert_allclose(
        fast.step(following).state, reference.step(following).state, rtol=1e-9, atol=1e-12
    )


def test_run_uses_the_kernel_and_reference_forces_the_python_loop(logs, monkeypatch):
    log = logs["sine 80 km/h"]
    kernel_runs, python_steps = [], []
    run_compiled, step = cycle.CompiledModel.run, FixedStiffnessEKF._step

    def counting_run_compiled(model, observer, signals, **options):
        kernel_runs.append(observer.name)
        return run_compiled(model, observer, signals, **options)

    def counting_step(observer, sample, time_step):
        python_steps.append(sample.time)
        return step(observer, sample, time_step)

    monkeypatch.setattr(cycle.CompiledModel, "run", counting_run_compiled)
    monkeypatch.setattr(FixedStiffnessEKF, "_step", counting_step)  # the class's own: kernel ok
    observer = FixedStiffnessEKF(VEHICLE.single_track())
    observer.run(log)
    assert kernel_runs == ["fixed-ekf"] and python_steps == []
    observer.run(log, reference=True)
    assert kernel_runs == ["fixed-ekf"] and len(python_steps) == len(log)


# --- which observers take the kernel ----------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class ExactSettings(FixedEKFSettings):
    stiffness_fraction: float = 1.0


class ExactStiffnessEKF(FixedStiffnessEKF):
    """As the plug-in of tests/test_plugins.py: only the settings differ."""

    name = "exact-stiffness-ekf"
    Settings = ExactSettings


class StifferModelEKF(AdaptiveEKF):
    """A plug-in that changes the model: its transition scales the predicted yaw rate."""

    name = "stiffer-model-ekf"

    def transition(self, x, steer_angle, speed, time_step):
        x_next, F, Qd = super().transition(x, steer_angle, speed, time_step)
        x_next[1] *= 1.01
        F[1] *= 1.01
        return x_next, F, Qd


class OtherStiffnessEKF(FixedStiffnessEKF):
    name = "other-stiffness-ekf"

    @property
    def cornering_stiffness(self) -> tuple[float, float]:
        return 1e5, 1.5e5


def test_a_subclass_that_changes_only_settings_takes_the_kernel(logs):
    log = logs["sine 80 km/h"]
    assert compiled_model_of(ExactStiffnessEKF) is not None
    observer = ExactStiffnessEKF(VEHICLE.single_track())
    assert_runs_agree(observer.run(log), observer.run(log, reference=True))
    same = FixedStiffnessEKF(VEHICLE.single_track(), FixedEKFSettings(stiffness_fraction=1.0))
    np.testing.assert_array_equal(observer.run(log).states, same.run(log).states)


class SlowerLimitEKF(DugoffEKF):
    """A plug-in with another minimum speed: a number the kernel takes, not a model change."""

    name = "slower-limit-ekf"
    min_speed = 15.0


def test_a_subclass_with_another_minimum_speed_takes_the_kernel(logs):
    assert compiled_model_of(SlowerLimitEKF) is not None
    observer = SlowerLimitEKF(VEHICLE.single_track())
    for log in (logs["below 3 m/s mid-log"], logs["step 50 km/h 30 deg"]):  # 50 km/h < 15 m/s
        fast, reference = observer.run(log), observer.run(log, reference=True)
        assert_runs_agree(fast, reference)
    assert not fast.updated.any()  # every sample held: the prior throughout
    np.testing.assert_array_equal(fast.states, np.tile(observer.initial_state(), (len(log), 1)))
    assert observer._last_input is None


def test_a_subclass_that_changes_the_fixed_stiffness_takes_the_kernel_with_its_record(logs):
    """cornering_stiffness feeds fixed-ekf's parameter record (kernel_parameters), so the
    kernel runs the subclass's stiffness."""
    log = logs["sine 80 km/h"]
    observer = OtherStiffnessEKF(VEHICLE.single_track())
    assert observer.compiled() is not None
    assert observer.kernel_parameters()[-2:].tolist() == [1e5, 1.5e5]
    run = observer.run(log)
    assert_runs_agree(run, observer.run(log, reference=True))
    parent = FixedStiffnessEKF(VEHICLE.single_track())
    assert np.max(np.abs(run.states[:, 1] - parent.run(log).states[:, 1])) > 1e-4


@pytest.mark.parametrize("observer_class", [StifferModelEKF])
def test_a_subclass_that_changes_the_model_runs_the_python_loop(observer_class, logs):
    log = logs["sine 80 km/h"]
    assert observer_class.compiled_model is None  # __init_subclass__
    assert compiled_model_of(observer_class) is None
    observer = observer_class(VEHICLE.single_track())
    run = observer.run(log)
    np.testing.assert_array_equal(run.states, observer.run(log, reference=True).states)
    parent = observer_class.__mro__[1](VEHICLE.single_track())
    assert np.max(np.abs(run.states[:, 1] - parent.run(log).states[:, 1])) > 1e-4


def test_an_instance_with_its_own_model_method_runs_the_python_loop():
    observer = AdaptiveEKF(VEHICLE.single_track())
    observer.measurement = lambda x, steer, speed: AdaptiveEKF.measurement(
        observer, x, steer, speed
    )
    assert observer.compiled() is None
    assert compiled_model_of(AdaptiveEKF) is not None


FIELDS = ("time", "states", "covariances", "innovations", "innovation_covariances", "updated")


# --- many logs at once ------------------------------------------------------------------------
@pytest.mark.parametrize("observer_class", BUILT_IN, ids=lambda c: c.name)
def test_run_many_is_bitwise_each_log_alone(observer_class, logs):
    """Per-log vehicles and settings, logs of different lengths, DataFrames and arrays."""
    chosen = [logs["sine 80 km/h"], logs["below 3 m/s mid-log"], logs["step 50 km/h 30 deg"]]
    chosen = [chosen[0].iloc[:301], chosen[1], log_signals(chosen[2])]
    base = VEHICLE.single_track()
    vehicles = [
        dataclasses.replace(base, cornering_stiffness_front=f * base.cornering_stiffness_front)
        for f in (0.8, 1.0, 1.2)
    ]
    other = {"accelerometer_noise_std": 0.4}  # a setting every built-in EKF has
    settings = [None, other, observer_class.Settings()]
    runs = run_many(observer_class, vehicles, settings, chosen)
    assert len(runs) == 3
    for run, vehicle, setting, log in zip(runs, vehicles, settings, chosen, strict=True):
        observer = (
            observer_class.from_settings(vehicle, setting)
            if isinstance(setting, dict)
            else observer_class(vehicle, setting)
        )
        alone = observer.run(log if isinstance(log, pd.DataFrame) else _frame(log))
        for field in FIELDS:
            assert np.array_equal(getattr(run, field), getattr(alone, field), equal_nan=True)
    assert runs[0].states.shape[0] == 301


def test_run_many_one_vehicle_and_settings_for_all_and_a_plugin_fallback(logs):
    log = logs["step 100 km/h 50 deg"]
    runs = run_many(AdaptiveEKF, VEHICLE.single_track(), AdaptiveEKFSettings(), [log] * 2)
    np.testing.assert_array_equal(runs[0].states, runs[1].states)
    # a class without a kernel runs log by log through its own run()
    plugin_runs = run_many(StifferModelEKF, VEHICLE.single_track(), None, [log])
    expected = StifferModelEKF(VEHICLE.single_track()).run(log)
    np.testing.assert_array_equal(plugin_runs[0].states, expected.states)
    assert run_many(AdaptiveEKF, VEHICLE.single_track(), None, []) == []
    with pytest.raises(ValueError, match="2 vehicles for 1 logs"):
        run_many(AdaptiveEKF, [VEHICLE.single_track()] * 2, None, [log])
    with pytest.raises(LogError, match="log 1: .*time"):
        bad = log.copy()
        bad.loc[5, signal_names.TIME] = bad.loc[4, signal_names.TIME]
        run_many(AdaptiveEKF, VEHICLE.single_track(), None, [log, bad])


def test_run_many_without_covariances_keeps_everything_else(logs):
    log = logs["below 3 m/s mid-log"]
    full, lean = (
        run_many(AdaptiveEKF, VEHICLE.single_track(), None, [log], keep_covariances=keep)[0]
        for keep in (True, False)
    )
    for field in FIELDS:
        if field != "covariances":
            assert np.array_equal(getattr(full, field), getattr(lean, field), equal_nan=True)
    assert lean.covariances.shape == full.covariances.shape
    assert np.isnan(lean.covariances).all() and lean.covariances.strides[0] == 0  # no memory
    assert not lean.covariances.flags.writeable
    truth = truth_columns(log, AdaptiveEKF.state_names)
    assert set(truth) == {signal_names.SIDESLIP, signal_names.YAW_RATE}
    scores = {name: score(run, truth) for name, run in (("full", full), ("lean", lean))}
    assert math.isnan(scores["lean"]["mahalanobis_outlier_share"])
    assert not math.isnan(scores["full"]["mahalanobis_outlier_share"])
    for metric in ("beta_rmse_deg", "nis_outlier_share"):
        assert scores["lean"][metric] == scores["full"][metric]


def _frame(signals: np.ndarray) -> pd.DataFrame:
    return pd.DataFrame(signals, columns=list(signal_names.LOG_COLUMNS))


# --- the pieces -------------------------------------------------------------------------------
def test_log_signals_checks_as_validate_log(logs):
    log = logs["sine 80 km/h"]
    expected = validate_log(log)
    signals = log_signals(log)
    np.testing.assert_array_equal(signals, expected[list(signal_names.LOG_COLUMNS)].to_numpy())
    np.testing.assert_array_equal(log_signals(signals), signals)
    broken = log.copy()
    broken.loc[7, signal_names.YAW_RATE] = math.nan
    with pytest.raises(LogError, match=r"yaw_rate \[rad/s\].*row 7"):
        log_signals(broken)
    with pytest.raises(LogError, match="missing column"):
        log_signals(log.drop(columns=[signal_names.SPEED]))
    with pytest.raises(LogError, match="row 3"):
        backwards = signals.copy()
        backwards[3, 0] = backwards[2, 0]
        log_signals(backwards)
    with pytest.raises(LogError, match=r"\(n, 5\) array"):
        log_signals(signals[:, :4])


@njit
def _compiled_dugoff(alpha, load, stiffness, mu):
    return dugoff_lateral_force_scalar(alpha, load, stiffness, mu)


def test_compiled_scalar_dugoff_agrees_with_the_numpy_model():
    """The scalar Dugoff force as numba compiles it into dugoff-ekf's kernel."""
    reference = dugoff_lateral_force(*np.array(DUGOFF_SCALAR_CASES).T)
    for i, case in enumerate(DUGOFF_SCALAR_CASES):
        expected = [float(field[i]) for field in reference]
        np.testing.assert_allclose(
            _compiled_dugoff(*case), expected, rtol=1e-12, atol=1e-12 * 4000.0
        )


def test_stale_kernel_cache_is_dropped_when_a_source_changes(tmp_path):
    source = tmp_path / "model.py"
    source.write_text("x = 1\n")
    kernel_file = tmp_path / "compiled.adaptive_ekf_log-100.py311.nbi"
    kernel_file.write_text("index")
    other = tmp_path / "model.single_track_derivatives-1.py311.nbi"
    other.write_text("index")
    cycle.drop_stale_cache(tmp_path, (source,), "compiled")
    assert not kernel_file.exists() and other.exists()  # no stamp yet: dropped
    kernel_file.write_text("index")
    cycle.drop_stale_cache(tmp_path, (source,), "compiled")
    assert kernel_file.exists()  # unchanged sources: kept
    source.write_text("x = 2\n")
    cycle.drop_stale_cache(tmp_path, (source,), "compiled")
    assert not kernel_file.exists()  # a changed source: dropped
