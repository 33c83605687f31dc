"""Divergence (observers/truth_free/divergence.py), the settings' physical bounds
(observers.base.setting)
and the consider-parameter smoother (observers/estimators/rts.py): issue 18, parts 4 and 8."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pandas as pd
import pytest

import truthsim
from observers.base import ObserverRun, ObserverSettingsError, setting_bounds
from observers.estimators.rts import rts_backward_pass, smooth
from observers.installed import get_observer
from observers.truth_free.divergence import (
    NIS_FACTOR,
    NIS_WINDOW,
    DivergenceError,
    find_divergence,
)
from tests.conftest import PAPER_VEHICLE
from tests.real_log import CHANNEL_MAP, REAL_LOG, STANFORD_TRACK_CAR, read_real_log
from tests.test_cli import truthsim as run_cli
from truthsim.core import signal_names

EKFS = ("adaptive-ekf", "fixed-ekf", "adaptive-ekf-zoh", "dugoff-ekf", "track-ekf")
COMPILED_EKFS = ("adaptive-ekf", "fixed-ekf", "adaptive-ekf-zoh", "dugoff-ekf")
#: each EKF's stiffness setting (fixed-ekf's is the fixed value, the others' the prior)
STIFFNESS_SETTING = {name: "initial_stiffness_fraction" for name in EKFS} | {
    "fixed-ekf": "stiffness_fraction"
}


@pytest.fixture(scope="module")
def sine_log() -> pd.DataFrame:
    return truthsim.measure(truthsim.simulate("sine-passing", speed_kph=80, seed=1), seed=1)


# --- settings: physical bounds, one line naming the setting, its value and the range --------
BAD_VALUES = [
    ("gyro_noise_std_deg_s", 1e300),
    ("gyro_noise_std_deg_s", 1e-300),
    ("accelerometer_noise_std", 1e-300),
    ("accelerometer_noise_std", 1e300),
    ("gyro_noise_std_deg_s", math.nan),
    ("accelerometer_noise_std", math.inf),
    ("stiffness", 1e9),
    ("stiffness", 1e-9),
]


@pytest.mark.parametrize("name", EKFS)
@pytest.mark.parametrize(("key", "value"), BAD_VALUES)
def test_settings_outside_their_physical_bounds_are_one_line(name, key, value):
    key = STIFFNESS_SETTING[name] if key == "stiffness" else key
    with pytest.raises(ObserverSettingsError) as caught:
        get_observer(name).from_settings(PAPER_VEHICLE, {key: value})
    message = str(caught.value)
    assert message.startswith(f"{name}: {key} = {value!r}: expected a number in [")
    assert "\n" not in message


@pytest.mark.parametrize("name", ("adaptive-ekf", "adaptive-ekf-zoh", "dugoff-ekf", "track-ekf"))
def test_an_absurd_stiffness_random_walk_is_refused(name):
    with pytest.raises(
        ObserverSettingsError,
        match=r"stiffness_noise_std = 1000000000000.0: expected a number in \[1e-09, 1e\+07\]",
    ):
        get_observer(name).from_settings(PAPER_VEHICLE, {"stiffness_noise_std": 1e12})


@pytest.mark.parametrize("name", EKFS)
def test_every_number_setting_declares_bounds_that_hold_its_default(name):
    settings_type = get_observer(name).Settings
    bounds = setting_bounds(settings_type)
    for field in dataclasses.fields(settings_type):
        default = field.default
        if isinstance(default, bool) or isinstance(default, str):
            continue
        assert field.name in bounds, f"{name}: {field.name} has no declared bounds"
        for value in default if isinstance(default, tuple) else (default,):
            assert bounds[field.name].low <= value <= bounds[field.name].high


@pytest.mark.slow
@pytest.mark.parametrize(
    ("setting", "value"),
    [("gyro_noise_std_deg_s", "1e300"), ("gyro_noise_std_deg_s", "1e-300"),
     ("accelerometer_noise_std", "1e-300"), ("stiffness", "1e9")],
)  # fmt: skip
@pytest.mark.parametrize("name", EKFS)
def test_cli_refuses_bad_settings_in_one_line(tmp_path, sine_log, name, setting, value):
    log = tmp_path / "log.csv"
    sine_log.to_csv(log, index=False)
    setting = STIFFNESS_SETTING[name] if setting == "stiffness" else setting
    done = run_cli(
        "estimate", "--log", str(log), "--vehicle", "paper-sedan", "--observer", name,
        "--set", f"{setting}={value}", "--out", str(tmp_path / "out"), cwd=tmp_path,
    )  # fmt: skip
    assert done.returncode == 2
    assert done.stderr.count("\n") == 1 and "Traceback" not in done.stderr
    assert f"{setting} = " in done.stderr and "expected a number in [" in done.stderr
    assert not (tmp_path / "out").exists()


# --- the rules on synthetic runs -------------------------------------------------------------
def _run(n: int = 1000, dt: float = 0.01, **changes) -> ObserverRun:
    """A consistent-looking 4-state run (β, r, CF, CR) of ``n`` samples to break by hand."""
    names = (signal_names.SIDESLIP, signal_names.YAW_RATE, signal_names.CORNERING_STIFFNESS_FRONT,
             signal_names.CORNERING_STIFFNESS_REAR)  # fmt: skip
    states = np.tile([0.01, 0.1, PAPER_VEHICLE.cornering_stiffness_front,
                      PAPER_VEHICLE.cornering_stiffness_rear], (n, 1))  # fmt: skip
    covariances = np.tile(np.diag([1e-6, 1e-5, 1e8, 1e8]), (n, 1, 1))
    innovations = np.tile([0.01, 0.1], (n, 1))  # NIS = 2 with S below
    innovation_covariances = np.tile(np.diag([1e-4, 1e-2]), (n, 1, 1))
    run = ObserverRun("test", names, np.arange(n) * dt, states, covariances, innovations,
                      innovation_covariances, np.ones(n, dtype=bool), 1e-6)  # fmt: skip
    return dataclasses.replace(run, **changes) if changes else run


def _broken(edit) -> ObserverRun:
    run = _run()
    run = dataclasses.replace(
        run,
        states=run.states.copy(),
        covariances=run.covariances.copy(),
        innovations=run.innovations.copy(),
    )
    edit(run)
    return run


def _set(array_name, index, value):
    def edit(run):
        getattr(run, array_name)[index] = value

    return edit


def _nis_burst(start: int, samples: int, scale: float):
    def edit(run):
        run.innovations[start : start + samples] *= scale

    return edit


def _not_definite(run):
    run.covariances[600, 0, 1] = run.covariances[600, 1, 0] = 2 * math.sqrt(1e-6 * 1e-5)


def _held_row(run):
    run.covariances[650:, 0, 0] = 0.0  # zero variance, but a covariance with r
    run.covariances[650:, 0, 1] = run.covariances[650:, 1, 0] = 1e-9


def _nan_covariance(run):
    run.covariances[320, 2, 3] = np.nan


#: the NIS threshold of rule 4 for p = 2 at 100 Hz: 1000 × χ²(1000, 0.975)/500
_THRESHOLD = NIS_FACTOR * 2.179


@pytest.mark.parametrize(
    ("edit", "sample", "fragment"),
    [
        (_set("states", (300, 0), np.nan), 300, "sideslip [rad] is nan"),
        (_set("states", (310, 2), np.inf), 310, "not finite"),
        (_set("states", (200, 0), 1.6), 200, "|β| < 90 deg"),
        (_set("states", (200, 0), -1.6), 200, "|β| < 90 deg"),
        (_set("states", (250, 2), -1.0), 250, "0 < CF < 10"),
        (_set("states", (250, 3), 0.0), 250, "0 < CR < 10"),
        (_set("states", (260, 3), 11 * PAPER_VEHICLE.cornering_stiffness_rear), 260, "0 < CR"),
        (_nan_covariance, 320, "non-finite entry"),
        (_set("covariances", (400, 1, 1), -1e-9), 400, "negative variance"),
        (_not_definite, 600, "not positive definite"),
        (_held_row, 650, "zero variance has non-zero covariances"),
        # innovations 50 times too large from sample 400 on: NIS 5000; the 5-s mean passes
        # the threshold 2179 once 218 of the window's 500 samples are such: at 400 + 217
        (_nis_burst(400, 600, 50.0), 400 + 217, "mean NIS"),
    ],
)
def test_each_rule_reports_its_first_sample(edit, sample, fragment):
    divergence = find_divergence(_broken(edit), PAPER_VEHICLE)
    assert divergence is not None
    assert divergence.sample == sample, divergence
    assert divergence.time == pytest.approx(sample * 0.01)
    assert fragment in divergence.reason


@pytest.mark.parametrize(
    ("edit", "why"),
    [
        (lambda run: None, "a consistent run"),
        (_set("states", (200, 0), 1.5), "|β| = 86 deg is inside"),
        (_set("states", (250, 2), 9.9 * PAPER_VEHICLE.cornering_stiffness_front), "9.9 ×"),
        # 5-s mean NIS of 2 × 25² = 1250 < 2179: inconsistent, not diverged
        (_nis_burst(0, 1000, 25.0), "far above the band but below the threshold"),
        # NIS 2 × 100² for 0.5 s: its 5-s mean is (50 × 2e4 + 450 × 2)/500 = 2002 < 2179
        (_nis_burst(300, 50, 100.0), "a half-second burst"),
    ],
)
def test_what_is_not_divergence(edit, why):
    assert find_divergence(_broken(edit), PAPER_VEHICLE) is None, why


def test_a_run_without_covariances_is_judged_without_them():
    run = _run()
    run = dataclasses.replace(run, covariances=np.full_like(run.covariances, np.nan))
    assert find_divergence(run, PAPER_VEHICLE) is None


def test_a_log_shorter_than_the_nis_window_has_no_nis_rule():
    run = _run(n=int(NIS_WINDOW / 0.01) - 1)
    run = dataclasses.replace(run, innovations=run.innovations * 1e3)
    assert find_divergence(run, PAPER_VEHICLE) is None
    from observers.truth_free.consistency import nis_band

    assert NIS_FACTOR * nis_band(2, 500)[1] == pytest.approx(_THRESHOLD, rel=1e-3)


# --- rule 3: the compiled screen passes only what the numpy rule passes -------------------
def _covariance_cases(seed: int, rows: int = 400, m: int = 5) -> np.ndarray:
    """Random covariances (n, m, m) with broken rows of every kind of rule 3, and rows too
    close to call (a correlation of 1 − 1e-12, a smallest eigenvalue at m² ε)."""
    rng = np.random.default_rng(seed)
    factors = rng.normal(size=(rows, m, m)) * rng.uniform(1e-4, 1e4, size=(rows, 1, m))
    P = factors @ factors.transpose(0, 2, 1)
    kinds = rng.integers(0, 9, size=rows)
    for k in np.flatnonzero(kinds == 1):
        P[k, rng.integers(m), rng.integers(m)] = rng.choice([np.nan, np.inf, -np.inf])
    for k in np.flatnonzero(kinds == 2):
        P[k, 1, 1] = -1e-12
    for k in np.flatnonzero(kinds == 3):  # a held state: zero row and column
        P[k, 2, :] = P[k, :, 2] = 0.0
    for k in np.flatnonzero(kinds == 4):  # held, but a covariance left
        P[k, 2, :] = P[k, :, 2] = 0.0
        P[k, 2, 3] = P[k, 3, 2] = 1e-20
    for k in np.flatnonzero(kinds == 5):  # two states almost perfectly correlated
        P[k, 1, :] = P[k, 0, :] * (1 + 1e-12)
        P[k, :, 1] = P[k, 1, :]
        P[k, 1, 1] = P[k, 0, 0] * (1 + 1e-12) ** 2
    for k in np.flatnonzero(kinds == 6):  # the smallest eigenvalue near m² ε, either side
        values, vectors = np.linalg.eigh(P[k])
        values[0] = values[-1] * m * m * np.finfo(float).eps * rng.uniform(0.5, 2.0)
        P[k] = (vectors * values) @ vectors.T
    for k in np.flatnonzero(kinds == 7):  # indefinite
        P[k, 0, 1] = P[k, 1, 0] = 3 * math.sqrt(P[k, 0, 0] * P[k, 1, 1])
    return P


@pytest.mark.parametrize("seed", range(6))
def test_the_compiled_covariance_screen_judges_as_the_numpy_rule(seed, monkeypatch):
    from observers.truth_free import divergence
    from observers.truth_free.covariance_screen import PIVOT_MARGIN, first_doubtful_row

    P = _covariance_cases(seed)
    shift = 25 * np.finfo(float).eps
    screened = [first_doubtful_row(P[k : k + 1], shift, PIVOT_MARGIN) < 0 for k in range(len(P))]
    numpy_passes = [divergence._bad_covariance_in(P[k : k + 1], 5) is None for k in range(len(P))]
    for k in range(len(P)):  # a row the screen passes, the numpy rule passes
        assert numpy_passes[k] or not screened[k], k
    assert 0.2 * len(P) < sum(screened) < 0.8 * len(P)  # both paths are taken
    monkeypatch.setattr(divergence, "_CHUNK", 16)  # blocks of 16 rows: many blocks
    for start in (0, 37, 150, 399):  # whole runs: the same first sample and reason
        covariances = P[start:].copy()
        n = len(covariances)
        run = ObserverRun(
            "test", tuple(f"x{i}" for i in range(5)), np.arange(n) * 0.01, np.zeros((n, 5)),
            covariances, np.zeros((n, 0)), np.zeros((n, 0, 0)), np.zeros(n, dtype=bool), 0.0,
        )  # fmt: skip
        expected = None
        for block in range(0, n, 16):
            found = divergence._bad_covariance_in(covariances[block : block + 16], 5)
            if found is not None:
                expected = (block + found[0], found[1])
                break
        assert divergence._bad_covariance(run) == expected


def test_the_covariance_screen_passes_a_filters_run_whole(sine_log):
    from observers.truth_free.covariance_screen import PIVOT_MARGIN, first_doubtful_row

    run = get_observer("track-ekf").from_settings(PAPER_VEHICLE, {}).run(sine_log)
    m = len(run.state_names)
    assert first_doubtful_row(run.covariances, m * m * np.finfo(float).eps, PIVOT_MARGIN) == -1


# --- the compiled and the Python loops detect the same ---------------------------------------
@pytest.mark.parametrize("name", COMPILED_EKFS)
@pytest.mark.parametrize(
    "settings",
    [
        {"accelerometer_noise_std": 1e-4, "gyro_noise_std_deg_s": 1e-4},
        {"stiffness": 5.0, "steer_noise_std_deg": 30.0},
        {"stiffness_noise_std": 1e7},
    ],
)
def test_compiled_and_python_loops_detect_the_same(sine_log, name, settings):
    settings = {
        (STIFFNESS_SETTING[name] if k == "stiffness" else k): v for k, v in settings.items()
    }
    if name == "fixed-ekf" and "stiffness_noise_std" in settings:
        pytest.skip("fixed-ekf has no stiffness random walk")
    observer = get_observer(name).from_settings(PAPER_VEHICLE, settings)
    compiled = find_divergence(observer.run(sine_log), PAPER_VEHICLE)
    python = find_divergence(observer.run(sine_log, reference=True), PAPER_VEHICLE)
    assert compiled == python


def test_the_python_loop_turns_an_overflow_into_nan_rows(sine_log):
    """An arithmetic failure inside a step (here an overflow) is NaN from that sample on, as
    the compiled loop's IEEE arithmetic gives, and is reported as a divergence."""
    observer = get_observer("fixed-ekf").from_settings(PAPER_VEHICLE, {})

    def overflow(x, steer_angle, speed, time_step, _original=observer.transition):
        if observer._overflow_at == 0:
            raise OverflowError("(34, 'Numerical result out of range')")
        observer._overflow_at -= 1
        return _original(x, steer_angle, speed, time_step)

    observer._overflow_at = 100
    observer.transition = overflow
    run = observer.run(sine_log, reference=True)
    assert np.all(np.isfinite(run.states[:101])) and np.all(np.isnan(run.states[101:]))
    assert not run.updated[101:].any()
    divergence = find_divergence(run, PAPER_VEHICLE)
    assert divergence is not None and divergence.sample == 101


# --- estimate: exit status 3, nothing written -------------------------------------------------
@pytest.mark.slow
@pytest.mark.parametrize(
    ("name", "settings"),
    [
        ("adaptive-ekf", "stiffness_noise_std=1e7"),
        ("dugoff-ekf", "stiffness_noise_std=1e7"),
        ("adaptive-ekf-zoh", "stiffness_noise_std=1e7"),
        ("fixed-ekf", "accelerometer_noise_std=1e-4"),
        ("track-ekf", "accelerometer_noise_std=1e-4"),
    ],
)
def test_estimate_exits_3_and_writes_nothing_when_the_filter_diverges(
    tmp_path, sine_log, name, settings
):
    log = tmp_path / "log.csv"
    sine_log.to_csv(log, index=False)
    out = tmp_path / "out"
    done = run_cli(
        "estimate", "--log", str(log), "--vehicle", "paper-sedan", "--observer", name,
        "--set", settings, "--set", "gyro_noise_std_deg_s=1e-4", "--out", str(out), "--quiet",
        cwd=tmp_path,
    )  # fmt: skip
    assert done.returncode == 3, done.stderr
    assert done.stderr.startswith(f"truthsim estimate: error: {name} diverged at sample ")
    assert done.stderr.count("\n") == 1 and "nothing scored or written" in done.stderr
    assert not out.exists() and done.stdout == ""


def test_the_api_estimate_raises_and_the_smoother_refuses_a_diverged_filter(tmp_path, sine_log):
    log = tmp_path / "log.csv"
    sine_log.to_csv(log, index=False)
    for smoothed in (False, True):
        with pytest.raises(DivergenceError, match="cornering_stiffness"):
            truthsim.estimate(log, "adaptive-ekf", "paper-sedan", smooth=smoothed,
                              stiffness_noise_std=1e7)  # fmt: skip


def test_the_api_score_refuses_a_diverged_run_with_or_without_the_vehicle():
    """score() judges a run before scoring it: the stiffness's sign and the other rules with
    no vehicle; with the vehicle, the stiffness's bounds relative to its nominal one too."""
    truth = truthsim.simulate("sine-passing", speed_kph=80, seed=1)
    log = truthsim.measure(truth, seed=1)
    run = truthsim.run_observer("adaptive-ekf", log, "paper-sedan", stiffness_noise_std=1e7)
    for vehicle in (None, "paper-sedan", PAPER_VEHICLE):
        with pytest.raises(DivergenceError, match="cornering_stiffness"):
            truthsim.score(run, truth, vehicle=vehicle)
    calm = truthsim.run_observer("adaptive-ekf", log, "paper-sedan")
    scores = truthsim.score(calm, truth, vehicle="paper-sedan")
    assert 0.0 < scores["beta_rmse_deg"] < 0.5


# --- suites: a row marked diverged, its metrics empty -----------------------------------------
DIVERGING_SUITE = """
name: diverging
description: one observer set to diverge beside one that does not
truth: linear-single-track
vehicle: paper-sedan
seeds: [1, 2]
sample_rate_hz: 100
observers:
  - name: adaptive-ekf
  - name: adaptive-ekf
    label: wild
    settings: {stiffness_noise_std: 1.0e+7}
cases:
  - name: sine
    maneuver: {type: sine-passing, speed_kph: 80, duration_s: 6}
"""


@pytest.mark.slow
def test_a_suite_marks_a_diverged_row_and_leaves_its_metrics_empty(tmp_path):
    suite = tmp_path / "diverging.yaml"
    suite.write_text(DIVERGING_SUITE)
    done = run_cli("bench", "--suite", str(suite), "--out", str(tmp_path / "out"),
                   "--no-figures", "--quiet", cwd=tmp_path)  # fmt: skip
    assert done.returncode == 0, done.stderr
    results = pd.read_csv(tmp_path / "out" / "results.csv", keep_default_na=False)
    assert list(results.columns[-2:]) == ["observer_status", "divergence"]
    wild = results[results["observer"] == "wild"]
    calm = results[results["observer"] == "adaptive-ekf"]
    assert set(wild["observer_status"]) == {"diverged"}
    assert all(text.startswith("diverged at sample ") for text in wild["divergence"])
    assert set(calm["observer_status"]) == {"ok"} and set(calm["divergence"]) == {""}
    assert (wild["beta_rmse_deg"] == "").all() and (wild["us_per_step"] == "").all()
    assert (wild["truth"] == "linear-single-track").all()  # the case values stay
    assert (calm["beta_rmse_deg"] != "").all()
    assert "`wild` diverged at sample" in (tmp_path / "out" / "results.md").read_text()
    assert "wild diverged at sample" in done.stderr


def test_a_study_marks_a_diverged_run_and_leaves_it_out_of_the_consistency_summary():
    from truthsim.study import study_from_mapping
    from truthsim.study.run import run_point

    study = study_from_mapping({
        "name": "wild", "truth": "linear-single-track", "vehicle": "paper-sedan",
        "maneuver": {"type": "sine-passing", "duration_s": 6}, "seeds": 2,
        "observers": ["adaptive-ekf", {"name": "adaptive-ekf", "label": "wild",
                                       "settings": {"stiffness_noise_std": 1e7}}],
        "factors": {"speed_kph": [80]},
    })  # fmt: skip
    result = run_point(study, study.points()[0])
    rows = {(row["observer"], row["seed"]): row for row in result.rows}
    for seed in (1, 2):
        wild, calm = rows[("wild", seed)], rows[("adaptive-ekf", seed)]
        assert wild["status"] == wild["observer_status"] == "diverged"
        assert wild["reason"] == wild["divergence"]
        assert wild["reason"].startswith("diverged at sample ")
        assert math.isnan(wild["beta_rmse_deg"]) and wild["truth"] == "linear-single-track"
        assert calm["status"] == "ok" and math.isfinite(calm["beta_rmse_deg"])
    assert [entry["observer"] for entry in result.consistency] == ["adaptive-ekf"]


# --- no false alarm on the built-in data ------------------------------------------------------
@pytest.mark.slow
@pytest.mark.parametrize("name", EKFS)
def test_no_divergence_on_the_real_log_at_default_settings(name):
    result = truthsim.estimate(REAL_LOG, name, "stanford-track-car", channels=CHANNEL_MAP)
    assert np.isfinite(result.metrics["beta_rmse_deg"])


@pytest.mark.slow
@pytest.mark.parametrize("suite", ("paper-linear", "paper-linear-discrete", "paper-7dof",
                                   "tyre-regimes"))  # fmt: skip
def test_no_divergence_on_any_built_in_suite(suite):
    from truthsim.pipeline.runner import run_suite
    from truthsim.pipeline.suite import load_suite

    result = run_suite(load_suite(suite))
    statuses = {
        (run.case.name, run.seed, label): values["observer_status"]
        for run in result.case_runs
        for label, values in run.metrics.items()
    }
    assert set(statuses.values()) == {"ok"}, statuses


# --- the consider-parameter smoother ----------------------------------------------------------
def _schmidt_example(n: int = 300, seed: int = 3, held: bool = True):
    """A linear 2-state model x = [s, c] (c a constant parameter the measurement of s sees)
    filtered with c held (Schmidt) on every second sample (``held``): what the smoother
    gets."""
    rng = np.random.default_rng(seed)
    F = np.array([[0.95, 0.05], [0.0, 1.0]])
    Q = np.diag([1e-3, 1e-5])
    H = np.array([[1.0, 1.0]])
    R = np.array([[0.05]])
    x, P = np.zeros(2), np.diag([1.0, 1.0])
    truth = np.array([0.3, -0.5])
    out = {k: [] for k in ("x", "P", "F", "xp", "Pp", "D")}
    for k in range(n):
        if k:
            truth = F @ truth + rng.multivariate_normal(np.zeros(2), Q)
            x, P = F @ x, F @ P @ F.T + Q
        out["F"].append(F if k else np.eye(2))
        out["xp"].append(x)
        out["Pp"].append(P)
        z = H @ truth + rng.normal(0.0, math.sqrt(R[0, 0]))
        S = H @ P @ H.T + R
        K = P @ H.T @ np.linalg.inv(S)
        D = np.zeros((2, 2))
        if held and k % 2:
            D[1, 1] = (K[1] @ S @ K[1].T).item()
            K[1] = 0.0
        x = x + K @ (z - H @ x)
        I_KH = np.eye(2) - K @ H
        P = I_KH @ P @ I_KH.T + K @ R @ K.T
        out["x"].append(x)
        out["P"].append(P)
        out["D"].append(D)
    return {k: np.array(v) for k, v in out.items()}


def test_consider_smoother_covariances_are_below_the_filters_where_plain_rts_is_not():
    run = _schmidt_example()
    args = (run["x"], run["P"], run["F"], run["xp"], run["Pp"])
    plain = _plain_rts(*args)
    _, considered = rts_backward_pass(*args, declined_information=run["D"])
    excess_plain = np.max(np.linalg.eigvalsh(plain - run["P"]))
    excess_considered = np.max(np.linalg.eigvalsh(considered - run["P"]))
    assert excess_plain > 1e-6  # the plain RTS goes above the Schmidt filter's covariance
    assert excess_considered <= 1e-12  # (C1): Pˢ ≤ P⁺ as matrices, at every sample
    assert np.min(np.linalg.eigvalsh(considered)) >= -1e-15  # and a covariance


def _plain_rts(x, P, F, xp, Pp):
    """The plain RTS recursion without any check (what the smoother did before (C1))."""
    xs, Ps = x.copy(), P.copy()
    for k in range(len(x) - 2, -1, -1):
        G = P[k] @ F[k + 1].T @ np.linalg.inv(Pp[k + 1])
        xs[k] = x[k] + G @ (xs[k + 1] - xp[k + 1])
        Ps[k] = P[k] + G @ (Ps[k + 1] - Pp[k + 1]) @ G.T
    return Ps


def test_without_held_states_the_consider_smoother_is_the_plain_one():
    run = _schmidt_example(held=False)
    args = (run["x"], run["P"], run["F"], run["xp"], run["Pp"])
    states, covariances = rts_backward_pass(*args, declined_information=np.zeros_like(run["D"]))
    reference_states, reference = rts_backward_pass(*args)
    np.testing.assert_array_equal(states, reference_states)
    np.testing.assert_array_equal(covariances, reference)


def _suite_logs(suite: str) -> list[tuple[str, pd.DataFrame, object]]:
    from truthsim.pipeline.runner import run_suite
    from truthsim.pipeline.suite import load_suite

    result = run_suite(load_suite(suite), observers=["fixed-ekf"])  # the logs only
    return [(f"{run.case.name}/{run.seed}", run.log, run.truth_model.observer_parameters())
            for run in result.case_runs]  # fmt: skip


@pytest.mark.slow
@pytest.mark.parametrize("suite", ("paper-linear", "paper-linear-discrete", "paper-7dof",
                                   "tyre-regimes"))  # fmt: skip
@pytest.mark.parametrize("name", EKFS)
def test_every_ekf_smooths_every_built_in_suite_log(suite, name):
    for where, log, vehicle in _suite_logs(suite):
        observer = get_observer(name).from_settings(vehicle, {})
        smoothed = smooth(observer, log)
        filtered = observer.run(log, reference=True)
        assert np.all(np.isfinite(smoothed.states)), where
        variance, filtered_variance = (np.diagonal(r.covariances, axis1=1, axis2=2)
                                       for r in (smoothed, filtered))  # fmt: skip
        assert np.all(variance <= filtered_variance * (1 + 1e-6) + 1e-300), where


@pytest.mark.slow
@pytest.mark.parametrize(
    ("maneuver", "keys", "seed"),
    [("double-lane-change", {}, 1), ("double-lane-change", {}, 2),
     ("overtaking", {"speed_kph": 100}, 1)],
)  # fmt: skip
def test_track_ekf_smooths_the_paper_manoeuvres_on_the_7dof_truth(maneuver, keys, seed):
    """The cases the plain RTS refused ("smoothed variance 2.65e-07 above the filter's"): now
    smoothed, every smoothed variance at most the filter's, the last sample the filter's."""
    truth = truthsim.simulate(maneuver, truth="two-track-7dof", seed=seed, **keys)
    log = truthsim.measure(truth, seed=seed)
    vehicle = truthsim.load_vehicle("paper-sedan").single_track()  # as truthsim estimate
    observer = get_observer("track-ekf").from_settings(vehicle, {})
    smoothed = smooth(observer, log)
    filtered = observer.run(log)
    variance, filtered_variance = (
        np.diagonal(r.covariances, axis1=1, axis2=2) for r in (smoothed, filtered)
    )
    assert np.all(np.isfinite(smoothed.states))
    assert np.all(variance <= filtered_variance * (1 + 1e-6) + 1e-300)
    assert np.any(variance < 0.9 * filtered_variance)  # and it did smooth
    np.testing.assert_allclose(smoothed.states[-1], filtered.states[-1], rtol=1e-9)


@pytest.mark.slow
@pytest.mark.parametrize("name", EKFS)
def test_every_ekf_smooths_the_real_log(name):
    log = read_real_log()
    observer = get_observer(name).from_settings(STANFORD_TRACK_CAR, {})
    smoothed = smooth(observer, log)
    assert np.all(np.isfinite(smoothed.states))
    if name == "track-ekf":  # 0.2487 deg with the plain RTS; (C1) measured 0.2458 deg
        result = truthsim.estimate(
            REAL_LOG, name, "stanford-track-car", channels=CHANNEL_MAP, smooth=True
        )
        assert result.metrics["beta_rmse_deg"] == pytest.approx(REAL_LOG_SMOOTHED_RMSE, abs=5e-4)


#: track-ekf smoothed β RMSE on the whole real log with (C1) [deg] (measured)
REAL_LOG_SMOOTHED_RMSE = 0.2458
