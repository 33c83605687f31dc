"""``innovation-likelihood --horizon-s H`` (truthsim/tuning/study.py, docs/guide/tuning.md
"Tuning without truth"): on a linear Gaussian state-space model the objective is the exact
negative log-density of the measurements H apart, given the unscored ones before them, which
is written out here in batch form (one joint Gaussian of all the decimated measurements); a
horizon of one sample is the plain innovation likelihood; the decimation keeps every h-th
measurement and a restart's; bad input is one line; a tuning is reproducible for a seed."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pandas as pd
import pytest

from observers.ekf import ExtendedKalmanFilter
from observers.logs.resample import PREDICTED, REINITIALISED
from tests.conftest import PAPER_VEHICLE
from truthsim.core import signal_names
from truthsim.errors import ConfigError
from truthsim.pipeline.metrics import MetricSettings
from truthsim.tuning.data import TuningCase, updates_every
from truthsim.tuning.objectives import innovation_likelihood

# --- a linear Gaussian model: x_k = A x_{k-1} + b δ_{k-1} + w, y_k = C x_k + v ------------
TIME_STEP = 0.01
A = np.array([[0.995, 0.01, 0.0], [-0.02, 0.99, 0.003], [0.001, 0.0, 0.998]])
B = np.array([0.0, 0.04, 0.01])
G = np.array([[0.03, 0.0], [0.01, 0.05], [0.0, 0.02]])
Q = G @ G.T
C = np.array([[1.0, 0.4, 0.0], [0.2, 0.0, 1.5]])
R = np.array([[0.04, 0.01], [0.01, 0.09]])
X0 = np.array([0.5, -1.0, 2.0])
P0 = np.array([[1.0, 0.2, 0.0], [0.2, 2.0, -0.3], [0.0, -0.3, 0.5]])


class LinearKalmanFilter(ExtendedKalmanFilter):
    """The linear model above through the EKF cycle (observers.ekf; the Python loop)."""

    name = "linear-kalman"
    state_names = ("p [-]", "q [-]", "s [-]")

    def initial_state(self) -> np.ndarray:
        return X0

    def initial_covariance(self) -> np.ndarray:
        return P0

    def measurement_covariance(self) -> np.ndarray:
        return R

    def transition(self, x, steer_angle, speed, time_step):
        return A @ x + B * steer_angle, A, Q

    def measurement(self, x, steer_angle, speed):
        return C @ x, C


def simulated_case(n: int = 400, seed: int = 7) -> TuningCase:
    """n samples of the model at 0.01 s, 20 m/s, a sine steer, from x_0 ~ N(X0, P0)."""
    rng = np.random.default_rng(seed)
    time = TIME_STEP * np.arange(n)
    steer = 0.1 * np.sin(2.0 * time)
    x = rng.multivariate_normal(X0, P0)
    measurements = []
    for k in range(n):
        if k:
            x = A @ x + B * steer[k - 1] + rng.multivariate_normal(np.zeros(3), Q)
        measurements.append(C @ x + rng.multivariate_normal(np.zeros(2), R))
    z = np.array(measurements)
    log = pd.DataFrame({
        signal_names.TIME: time, signal_names.STEER_ANGLE: steer,
        signal_names.SPEED: np.full(n, 20.0),
        signal_names.YAW_RATE: z[:, 0], signal_names.LATERAL_ACCELERATION: z[:, 1],
    })  # fmt: skip
    return TuningCase("linear", PAPER_VEHICLE, {}, log=log)


def batch_negative_log_density(case: TuningCase, samples: np.ndarray) -> tuple[float, int]:
    """(log det Σ + (y − μ)ᵀ Σ⁻¹ (y − μ), len(y)/2) of the measurements at ``samples``
    stacked in one vector y ~ N(μ, Σ): the model's joint Gaussian, written out
    (Cov(x_i, x_j) = A^i P0 A^jᵀ + Σ_{l=1}^{min(i,j)} A^{i-l} Q A^{j-l}ᵀ)."""
    steer = case.log[signal_names.STEER_ANGLE].to_numpy()
    z = case.log[[signal_names.YAW_RATE, signal_names.LATERAL_ACCELERATION]].to_numpy()
    last = int(samples.max())
    means, powers = [X0], [np.eye(3)]
    for k in range(1, last + 1):
        means.append(A @ means[-1] + B * steer[k - 1])
        powers.append(A @ powers[-1])
    # Cov(x_i, x_j) for i <= j is Cov(x_i, x_i) A^{j-i}ᵀ
    variances = [P0]
    for _ in range(last):
        variances.append(A @ variances[-1] @ A.T + Q)
    variances, powers = np.array(variances), np.array(powers)
    low = np.minimum.outer(samples, samples)
    high = np.maximum.outer(samples, samples)
    cross = np.einsum("abij,abkj->abik", variances[low], powers[high - low])  # x_low, x_high
    upper = (samples[:, None] <= samples[None, :])[..., None, None]
    blocks = np.where(upper, cross, np.swapaxes(cross, -1, -2))  # Cov(x_i, x_j)
    covariance = np.einsum("pi,abij,qj->apbq", C, blocks, C).reshape(2 * len(samples), -1)
    covariance += np.kron(np.eye(len(samples)), R)
    mean = np.einsum("pi,ai->ap", C, np.array(means)[samples]).reshape(-1)
    residual = z[samples].reshape(-1) - mean
    _, log_det = np.linalg.slogdet(covariance)
    return float(log_det + residual @ np.linalg.solve(covariance, residual)), len(samples)


@pytest.mark.parametrize("every, phase", [(1, 0), (5, 0), (25, 0), (25, 12), (40, 30)])
def test_the_horizon_likelihood_is_the_exact_density_of_the_decimated_measurements(every, phase):
    case = simulated_case(n=200)
    scored_case = updates_every(case, every, phase)
    run = scored_case.run(LinearKalmanFilter(PAPER_VEHICLE))
    settings = MetricSettings()
    value = innovation_likelihood(run, {}, settings)
    # the updated samples are exactly every `every`-th from `phase` (sample 0 is the prior's)
    np.testing.assert_array_equal(np.flatnonzero(run.updated), np.arange(phase, 200, every))
    # the objective scores the updates from 1 s on, given the ones before:
    # -2 log p(y_scored | y_earlier) = [joint of all] − [joint of the earlier]
    updates = np.arange(phase, 200, every)
    earlier = updates[updates * TIME_STEP < settings.adaptation_window - 1e-9]
    total, count = batch_negative_log_density(case, updates)
    before, early = batch_negative_log_density(case, earlier) if len(earlier) else (0.0, 0)
    expected = (total - before) / (count - early)
    assert value == pytest.approx(expected, rel=1e-9, abs=1e-9)


@pytest.mark.slow  # a fresh process loads fixed-ekf's compiled kernel: seconds
def test_a_horizon_of_one_sample_is_the_plain_innovation_likelihood():
    from truthsim.tuning.horizon import horizon_cases
    from truthsim.tuning.study import _Job, evaluate

    case = simulated_case(n=300)
    assert horizon_cases(case, TIME_STEP) == [case]

    def job(horizon_s):  # fixed-ekf (compiled) at its defaults on the simulated log
        return _Job("fixed-ekf", (), {}, "innovation-likelihood", (case,), 1.0, 0, 1, "",
                    horizon_s=horizon_s)  # fmt: skip

    value, failure, _ = evaluate(job(None), {})
    assert not failure and math.isfinite(value)
    assert evaluate(job(TIME_STEP), {}) == (value, "", {"linear": value})
    # a longer horizon scores other runs: another value
    assert evaluate(job(0.2), {})[0] != value


def test_horizon_cases_spread_their_first_updates_over_one_horizon():
    from truthsim.tuning.horizon import HORIZON_PHASES, horizon_cases

    case = simulated_case(n=300)
    cases = horizon_cases(case, 0.4)  # h = 40 samples
    assert len(cases) == HORIZON_PHASES == 4
    firsts = [int(np.flatnonzero(c.measured)[0]) for c in cases]
    assert firsts == [0, 10, 20, 30]
    assert all(np.all(np.diff(np.flatnonzero(c.measured)) == 40) for c in cases)
    assert len(horizon_cases(case, 0.02)) == 2  # h = 2: phases 0 and 1 only


def test_decimating_a_prepared_log_keeps_a_restart_and_the_gaps():
    case = simulated_case(n=60)

    @dataclasses.dataclass(frozen=True)
    class Prepared:  # the two fields updates_every reads of a PreparedLog
        gap_marks: np.ndarray
        time_step: float = TIME_STEP

    marks = np.zeros(60, dtype=int)
    marks[13] = REINITIALISED
    marks[20:23] = PREDICTED
    prepared_case = dataclasses.replace(case, log=None, prepared=Prepared(marks))
    decimated = updates_every(prepared_case, 10, 0).prepared.gap_marks
    measured = np.flatnonzero(decimated != PREDICTED)
    assert list(measured) == [0, 10, 13, 30, 40, 50]  # 20 is in a gap; 13 restarts
    assert decimated[13] == REINITIALISED and marks[11] == 0  # the input is not changed


@pytest.mark.parametrize(
    "horizon, objective, message",
    [
        (1.0, "beta-rmse", "--horizon-s: applies to --objective innovation-likelihood"),
        (0.0, "innovation-likelihood", r"--horizon-s 0.0: expected a number of seconds in \(0"),
        (11.0, "innovation-likelihood", r"in \(0, 10\]"),
        (math.nan, "innovation-likelihood", "--horizon-s nan"),
    ],
)
def test_a_bad_horizon_is_one_line(horizon, objective, message):
    from truthsim.tuning.horizon import check_horizon

    with pytest.raises(ConfigError, match=message):
        check_horizon(horizon, objective)


def test_every_horizon_run_and_block_needs_a_sample_to_score():
    """400 samples at 0.01 s, adaptation window 1 s: samples 100-399 can be scored (300).
    A horizon of 2 s gives each of its four runs at least one (phases 0, 50, 100, 150: the
    samples 200, 250, 100 and 300, 150 and 350); one of 3.5 s leaves the run from sample 87
    none (87 < 100, 437 is past the end)."""
    from truthsim.tuning.horizon import check_scored_samples

    case = simulated_case(n=400)
    check_scored_samples([case], 300, None, 1.0)
    check_scored_samples([case], 1, 2.0, 1.0)
    with pytest.raises(ConfigError, match=r"^--blocks 301: linear has 300 sample\(s\) to score "
                       r".*fewer than the 301 blocks .*expected at most 300 blocks or a longer"):
        check_scored_samples([case], 301, None, 1.0)
    with pytest.raises(ConfigError, match=r"^--horizon-s 2: linear, an update every 200 "
                       r"samples from sample 0 has 1 sample\(s\) .*fewer than the 2 blocks"):
        check_scored_samples([case], 2, 2.0, 1.0)
    with pytest.raises(ConfigError, match=r"^--horizon-s 3\.5: linear, an update every 350 "
                       r"samples from sample 87 has 0 sample\(s\) to score .*: every trial "
                       r"would fail; expected a shorter horizon or a longer span$"):
        check_scored_samples([case], 1, 3.5, 1.0)
    with pytest.raises(ConfigError, match=r"^--from-s/--to-s: linear has 0 sample"):
        check_scored_samples([case], 1, None, 4.0)


def test_updates_every_refuses_a_phase_outside_the_horizon():
    with pytest.raises(ValueError, match="0 <= phase < every"):
        updates_every(simulated_case(n=20), 5, 5)


@pytest.mark.slow
def test_a_horizon_tuning_is_reproducible_for_a_seed_and_its_folder_remembers_it(tmp_path):
    import truthsim
    from observers.logs.tables import with_truth
    from truthsim.tuning import score_settings, tune

    truth = truthsim.simulate("sine-passing", speed_kph=80, seed=1)
    path = tmp_path / "log.csv"
    with_truth(truthsim.measure(truth, seed=1), truth).to_csv(path, index=False)
    options = {"objective": "innovation-likelihood", "trials": 4, "seed": 2,
               "vehicle": "paper-sedan", "horizon_s": 0.5}  # fmt: skip
    first = tune("fixed-ekf", path, out=tmp_path / "a", **options)
    again = tune("fixed-ekf", path, out=tmp_path / "b", **options)
    columns = ["trial", "state", "objective"]
    pd.testing.assert_frame_equal(first.frame()[columns], again.frame()[columns])
    assert first.best.value <= first.default_value
    # the best trial's value is what score_settings gives for its settings at that horizon
    value = score_settings("fixed-ekf", path, vehicle="paper-sedan", settings=first.best_settings,
                           objective="innovation-likelihood", horizon_s=0.5)  # fmt: skip
    assert value == pytest.approx(first.best.value, rel=1e-9)
    plain = score_settings("fixed-ekf", path, vehicle="paper-sedan", settings=first.best_settings,
                           objective="innovation-likelihood")  # fmt: skip
    assert plain != pytest.approx(value)
    header = (tmp_path / "a" / "best-settings.yaml").read_text()
    assert "horizon 0.5 s" in header
    # another horizon is another tuning
    with pytest.raises(ConfigError, match="horizon_s"):
        tune("fixed-ekf", path, out=tmp_path / "a", **{**options, "horizon_s": 1.0})
