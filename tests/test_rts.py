"""The RTS smoother (observers/estimators/rts.py): a batch least-squares closed form on a linear
model,
covariances below the filter's, the real log, errors and the CLI flag."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd
import pytest

from observers.base import Estimate, Observer
from observers.ekf import ExtendedKalmanFilter
from observers.estimators.rts import SmoothingError, smooth
from observers.estimators.track_ekf import TrackEKF, TrackEKFSettings
from tests.conftest import PAPER_VEHICLE
from tests.real_log import STANFORD_TRACK_CAR, read_real_log, sideslip_rmse_deg
from tests.test_cli import truthsim
from truthsim.core import signal_names

DT = 0.01
TRANSITION = np.array([[1.0, DT], [-0.2 * DT, 1.0 - 0.5 * DT]])  # a damped oscillator
PROCESS_NOISE = np.diag([1e-4, 4e-4])
MEASUREMENT_NOISE = np.diag([0.05**2, 0.2**2])
PRIOR_COVARIANCE = np.diag([1.0, 0.5])


@dataclass(frozen=True)
class _NoSettings:
    pass


class LinearTestFilter(ExtendedKalmanFilter):
    """x_k = A x_{k−1} + w, z = x + v (yaw rate reads x0, lateral acceleration x1): the EKF
    cycle on a linear model is the Kalman filter."""

    name = "linear-test"
    state_names = ("x0 [-]", "x1 [-]")
    Settings = _NoSettings

    def initial_state(self) -> np.ndarray:
        return np.zeros(2)

    def initial_covariance(self) -> np.ndarray:
        return PRIOR_COVARIANCE

    def measurement_covariance(self) -> np.ndarray:
        return MEASUREMENT_NOISE

    def transition(self, x, steer_angle, speed, time_step):
        return TRANSITION @ x, TRANSITION, PROCESS_NOISE

    def measurement(self, x, steer_angle, speed):
        return x.copy(), np.eye(2)


def _linear_log(n: int = 200) -> tuple[pd.DataFrame, np.ndarray]:
    rng = np.random.default_rng(11)
    x = np.array([0.8, -0.3])
    truth, measured = [], []
    for _ in range(n):
        truth.append(x)
        measured.append(x + rng.multivariate_normal(np.zeros(2), MEASUREMENT_NOISE))
        x = TRANSITION @ x + rng.multivariate_normal(np.zeros(2), PROCESS_NOISE)
    measured = np.array(measured)
    log = pd.DataFrame(
        {
            signal_names.TIME: np.arange(n) * DT,
            signal_names.STEER_ANGLE: np.zeros(n),
            signal_names.SPEED: np.full(n, 20.0),
            signal_names.YAW_RATE: measured[:, 0],
            signal_names.LATERAL_ACCELERATION: measured[:, 1],
        }
    )
    return log, np.array(truth)


def _batch_least_squares(log: pd.DataFrame) -> tuple[np.ndarray, np.ndarray]:
    """Minimise the joint negative log-likelihood of all states at once (prior, dynamics,
    measurements): the information matrix Λ and x̂ = Λ⁻¹ η; the smoother must give x̂ and
    the diagonal blocks of Λ⁻¹."""
    z = log[[signal_names.YAW_RATE, signal_names.LATERAL_ACCELERATION]].to_numpy()
    n, m = z.shape[0], 2
    information = np.zeros((n * m, n * m))
    vector = np.zeros(n * m)
    q_inv, r_inv = np.linalg.inv(PROCESS_NOISE), np.linalg.inv(MEASUREMENT_NOISE)
    information[:m, :m] += np.linalg.inv(PRIOR_COVARIANCE)
    for k in range(n):
        block = slice(k * m, (k + 1) * m)
        information[block, block] += r_inv
        vector[block] += r_inv @ z[k]
        if k > 0:
            prev = slice((k - 1) * m, k * m)
            information[block, block] += q_inv
            information[prev, prev] += TRANSITION.T @ q_inv @ TRANSITION
            information[block, prev] -= q_inv @ TRANSITION
            information[prev, block] -= TRANSITION.T @ q_inv
    covariance = np.linalg.inv(information)
    states = (covariance @ vector).reshape(n, m)
    blocks = np.array([covariance[k * m : (k + 1) * m, k * m : (k + 1) * m] for k in range(n)])
    return states, blocks


def test_smoother_equals_batch_least_squares_on_a_linear_model():
    log, truth = _linear_log()
    observer = LinearTestFilter(PAPER_VEHICLE)
    smoothed = smooth(observer, log)
    states, covariances = _batch_least_squares(log)
    np.testing.assert_allclose(smoothed.states, states, atol=1e-10)
    np.testing.assert_allclose(smoothed.covariances, covariances, atol=1e-12)
    filtered = observer.run(log)
    # smoother covariances never exceed the filter's (P⁺ − Pˢ positive semi-definite)
    gaps = np.linalg.eigvalsh(filtered.covariances - smoothed.covariances)
    assert gaps.min() > -1e-14
    # and it is closer to the truth: measured RMSE of x0, filter vs smoother
    filter_error = np.sqrt(np.mean((filtered.states - truth) ** 2))
    smoother_error = np.sqrt(np.mean((smoothed.states - truth) ** 2))
    assert smoother_error < 0.8 * filter_error


def test_observer_that_is_not_an_ekf_cannot_be_smoothed():
    class Constant(Observer):
        name = "constant"
        state_names = ("sideslip [rad]",)
        Settings = _NoSettings

        def _reset_estimate(self) -> None:
            pass

        def _step(self, sample, time_step) -> Estimate:
            nan = np.full(2, np.nan)
            return Estimate(np.zeros(1), np.eye(1), nan, np.full((2, 2), np.nan), False)

    with pytest.raises(SmoothingError, match="constant: cannot be smoothed"):
        smooth(Constant(PAPER_VEHICLE), _linear_log(10)[0])


def test_smoothing_leaves_the_observer_as_it_was():
    log, _ = _linear_log(50)
    observer = LinearTestFilter(PAPER_VEHICLE)
    smooth(observer, log)
    assert observer.prediction_record is None and not observer.record_predictions
    fresh = LinearTestFilter(PAPER_VEHICLE).run(log)
    np.testing.assert_array_equal(observer.run(log).states, fresh.states)


@pytest.mark.slow
@pytest.mark.parametrize("prior, expected", [(0.7, 0.248), (1.3, 0.248)])
def test_smoothed_track_ekf_on_the_real_log(prior, expected):
    """The smoothed β RMSE (after 1 s) is below the causal filter's 0.357 / 0.356 deg."""
    log = read_real_log()
    observer = TrackEKF(STANFORD_TRACK_CAR, TrackEKFSettings(initial_stiffness_fraction=prior))
    run = smooth(observer, log)
    time, truth = log[signal_names.TIME].to_numpy(), log["true_sideslip [rad]"].to_numpy()
    rmse = sideslip_rmse_deg(time, run.states[:, 0], truth, time[0] + 1.0, math.inf)
    assert rmse == pytest.approx(expected, abs=0.005)
    sigma_filter = observer.run(log).standard_deviations()[:, 0]
    assert np.all(run.standard_deviations()[:, 0] <= sigma_filter * (1 + 1e-9))


def test_estimate_smooth_flag_writes_the_smoothed_run(tmp_path):
    log = read_real_log().iloc[:500]
    log_file = tmp_path / "log.csv"
    log.to_csv(log_file, index=False)
    outputs = {}
    for flag in ([], ["--smooth"]):
        out = tmp_path / ("smoothed" if flag else "filtered")
        done = truthsim(
            "estimate", "--log", str(log_file), "--vehicle", "stanford-track-car",
            "--observer", "track-ekf", "--out", str(out), "--quiet", *flag, cwd=tmp_path,
        )  # fmt: skip
        assert done.returncode == 0, done.stderr
        outputs[bool(flag)] = pd.read_csv(out / "track-ekf.csv")
    filtered, smoothed = outputs[False], outputs[True]
    # the last sample is the filter's, earlier ones differ and have narrower 3σ bounds
    beta, upper = signal_names.SIDESLIP, "sideslip_upper_3sigma [rad]"
    assert smoothed[beta].iloc[-1] == pytest.approx(filtered[beta].iloc[-1], rel=1e-9)
    assert np.max(np.abs(smoothed[beta] - filtered[beta])) > 1e-4
    assert np.all(smoothed[upper] - smoothed[beta] <= filtered[upper] - filtered[beta] + 1e-12)


@pytest.mark.slow
def test_a_schmidt_gate_with_an_upper_limit_is_smoothed_with_posterior_bounds():
    """CF, CR held by a Schmidt gate above 5 m/s² as well as below 1 m/s²: the plain RTS
    refused this run ("backward pass is unstable at sample"); the consider-parameter pass
    (observers/estimators/rts.py, (C1)) smooths it with every smoothed variance at most the
    filter's."""
    log = read_real_log()
    observer = TrackEKF(STANFORD_TRACK_CAR, TrackEKFSettings(stiffness_excitation_band=(1.0, 5.0)))
    smoothed = smooth(observer, log)
    filtered = observer.run(log)
    variance, filtered_variance = (
        np.diagonal(r.covariances, axis1=1, axis2=2) for r in (smoothed, filtered)
    )
    assert np.all(np.isfinite(smoothed.states))
    assert np.all(variance <= filtered_variance * (1 + 1e-6) + 1e-300)


@pytest.mark.slow
def test_smoothing_the_paper_filter_on_the_real_log():
    """Any EKF can be smoothed: adaptive-ekf (0.7 × published) 0.837 deg causal, 0.500 smoothed."""
    from observers.estimators.adaptive_ekf import AdaptiveEKF

    log = read_real_log()
    time, truth = log[signal_names.TIME].to_numpy(), log["true_sideslip [rad]"].to_numpy()
    observer = AdaptiveEKF(STANFORD_TRACK_CAR)
    causal = sideslip_rmse_deg(time, observer.run(log).states[:, 0], truth, time[0] + 1, math.inf)
    smoothed = smooth(observer, log).states[:, 0]
    assert causal == pytest.approx(0.837, abs=0.005)
    assert sideslip_rmse_deg(time, smoothed, truth, time[0] + 1, math.inf) == pytest.approx(
        0.500, abs=0.005
    )


def test_prediction_record_grows_and_keeps_every_sample():
    from observers.ekf import PredictionRecord

    record = PredictionRecord(2, capacity=2)
    for k in range(5):
        record.append(np.full((2, 2), k), np.full(2, k), np.full((2, 2), -k))
    assert len(record) == 5
    np.testing.assert_array_equal(record.states[:5, 0], np.arange(5))
    np.testing.assert_array_equal(record.covariances[:5, 1, 1], -np.arange(5))
    np.testing.assert_array_equal(record.jacobians[:5, 0, 1], np.arange(5))


def test_api_run_observer_smooth_equals_the_smoother():
    import truthsim

    log = read_real_log().iloc[:800]
    via_api = truthsim.run_observer("track-ekf", log, "stanford-track-car", smooth=True)
    direct = smooth(TrackEKF(STANFORD_TRACK_CAR), log)
    np.testing.assert_array_equal(via_api.states, direct.states)
    causal = truthsim.run_observer("track-ekf", log, "stanford-track-car")
    assert not np.array_equal(causal.states, direct.states)


def test_the_compiled_backward_pass_agrees_with_the_numpy_reference():
    """rts_backward_pass_compiled (Cholesky, loops) against rts_backward_pass (LU, numpy) on
    a track-ekf run with Schmidt holds (its declined information) on the real log's start."""
    from observers.estimators.rts import rts_backward_pass, rts_backward_pass_compiled
    from tests.real_log import STANFORD_TRACK_CAR, read_real_log

    log = read_real_log().iloc[:1500].reset_index(drop=True)
    observer = TrackEKF(STANFORD_TRACK_CAR)
    observer.record_predictions, observer.prediction_capacity = True, len(log)
    run = observer.run(log)
    record = observer.prediction_record
    assert np.any(record.declined != 0.0)  # the considered-parameter branch is exercised
    arguments = (run.states, run.covariances, record.jacobians, record.states,
                 record.covariances)  # fmt: skip
    states, covariances = rts_backward_pass_compiled(
        *arguments, declined_information=record.declined
    )
    reference_states, reference = rts_backward_pass(
        *arguments, declined_information=record.declined
    )
    scale = np.max(np.abs(reference_states), axis=0)
    assert np.max(np.abs(states - reference_states) / scale) < 1e-9
    sigma = np.sqrt(np.max(np.diagonal(reference, axis1=1, axis2=2), axis=0))
    assert np.max(np.abs(covariances - reference) / np.outer(sigma, sigma)) < 1e-9
