"""The unscented Kalman filters (observers.ukf, observers.estimators.adaptive_ukf,
observers.estimators.track_ukf).

On a linear model the unscented transform is exact, so the UKF is the Kalman filter: its
estimates and covariances equal those of a Kalman filter written out here, to round-off,
for any α, β, κ, through every rule of the cycle (first sample update-only, held below the
minimum speed, predicted only without a measurement). The compiled loop equals the Python
loop; a run is deterministic; the settings' bounds are enforced.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pandas as pd
import pytest

from observers.base import ObserverRun, ObserverSettingsError
from observers.estimators.adaptive_ekf import AdaptiveEKF
from observers.estimators.adaptive_ukf import AdaptiveUKF
from observers.estimators.track_ekf import TrackEKF
from observers.estimators.track_ukf import TrackUKF
from observers.kernels.track import TrackState
from observers.logs.tables import log_signals
from observers.model import single_track_derivatives
from observers.truth_free.divergence import find_divergence
from observers.ukf import (
    UnscentedKalmanFilter,
    UnscentedSettings,
    UnscentedWeights,
    covariance_square_root,
    sigma_points,
)
from tests.conftest import PAPER_VEHICLE
from truthsim.core import signal_names

# --- a linear model and the Kalman filter it must equal --------------------------------------
#: x = [p, q, s]: f(x) = A(u, Δt) x + B(Δt) δ, h = C x; constants chosen dense and coupled
G = np.array([[0.3, 0.0], [0.1, 0.5], [0.0, 0.2]])
C = np.array([[1.0, 0.4, 0.0], [0.2, 0.0, 1.5]])
R = np.array([[0.04, 0.01], [0.01, 0.09]])
X0 = np.array([0.5, -1.0, 2.0])
P0 = np.array([[1.0, 0.2, 0.0], [0.2, 2.0, -0.3], [0.0, -0.3, 0.5]])


def transition_matrix(speed: float, time_step: float) -> np.ndarray:
    return np.eye(3) + time_step * np.array(
        [[-0.5, 1.0, 0.0], [-2.0 / speed, -0.8, 0.3], [0.1, 0.0, -0.2 * speed]]
    )


def input_column(time_step: float) -> np.ndarray:
    return time_step * np.array([0.0, 4.0, 1.0])


@dataclasses.dataclass(frozen=True)
class LinearSettings(UnscentedSettings):
    pass


class LinearUKF(UnscentedKalmanFilter):
    name = "linear-ukf"
    state_names = ("p [-]", "q [-]", "s [-]")
    Settings = LinearSettings
    compiled_model = "tests.ukf_linear_kernel:LINEAR_UKF"

    def initial_state(self) -> np.ndarray:
        return X0

    def initial_covariance(self) -> np.ndarray:
        return P0

    def measurement_covariance(self) -> np.ndarray:
        return R

    def transition(self, x, steer_angle, speed, time_step, previous_lateral_acceleration):
        x_next = transition_matrix(speed, time_step) @ x + input_column(time_step) * steer_angle
        return x_next, time_step * G @ G.T

    def measurement(self, x, steer_angle, speed):
        return C @ x


def kalman_filter(signals: np.ndarray, min_speed: float = 3.0, nominal_time_step: float = 0.01):
    """The linear Kalman filter with the cycle's rules (observers.ekf): (states, covariances,
    innovations, innovation covariances) per sample."""
    x, P = X0.copy(), P0.copy()
    last_input = None
    out = []
    for k, (t, steer, speed, z1, z2) in enumerate(signals):
        dt = nominal_time_step if k == 0 else t - signals[k - 1, 0]
        if speed < min_speed:
            out.append((x, P, np.full(2, np.nan), np.full((2, 2), np.nan)))
            continue
        if last_input is not None:
            A = transition_matrix(last_input[1], dt)
            x = A @ x + input_column(dt) * last_input[0]
            P = A @ P @ A.T + dt * G @ G.T
        last_input = (steer, speed)
        if math.isnan(z1):
            out.append((x, P, np.full(2, np.nan), np.full((2, 2), np.nan)))
            continue
        innovation = np.array([z1, z2]) - C @ x
        S = C @ P @ C.T + R
        K = P @ C.T @ np.linalg.inv(S)
        x = x + K @ innovation
        P = (np.eye(3) - K @ C) @ P
        out.append((x, 0.5 * (P + P.T), innovation, S))
    return tuple(np.array(column) for column in zip(*out, strict=True))


def linear_log(n: int = 150, seed: int = 4) -> pd.DataFrame:
    """A log with uneven time steps, a stretch below the minimum speed (rows 50-59) and
    samples without a measurement (rows 100-104: NaN)."""
    rng = np.random.default_rng(seed)
    time = np.cumsum(rng.uniform(0.005, 0.015, n))
    speed = 20.0 + 5.0 * np.sin(time)
    speed[50:60] = 1.0
    log = pd.DataFrame(
        {
            signal_names.TIME: time,
            signal_names.STEER_ANGLE: 0.05 * np.sin(3.0 * time),
            signal_names.SPEED: speed,
            signal_names.YAW_RATE: rng.normal(0.0, 0.3, n),
            signal_names.LATERAL_ACCELERATION: rng.normal(0.0, 1.0, n),
        }
    )
    return log


MEASURED = np.ones(150, dtype=bool)
MEASURED[100:105] = False


def _expected(log: pd.DataFrame) -> tuple[np.ndarray, ...]:
    signals = np.array(log[list(signal_names.LOG_COLUMNS)].to_numpy(dtype=float))
    signals[~MEASURED, 3:] = np.nan
    return kalman_filter(signals)


@pytest.mark.parametrize(
    "alpha, beta, kappa",
    [(1.0, 2.0, 0.0), (0.5, 2.0, 1.0), (1e-3, 2.0, 0.0), (0.8, 0.0, 3.0)],
)
def test_on_a_linear_model_the_ukf_is_the_kalman_filter(alpha, beta, kappa):
    log = linear_log()
    states, covariances, innovations, innovation_covariances = _expected(log)
    ukf = LinearUKF(PAPER_VEHICLE, LinearSettings(alpha, beta, kappa))
    run = ukf.run(log, reference=True, measured=MEASURED)
    # round-off grows as 1/α² (W_0 ≈ 1 − m/α² for small α)
    tolerance = 1e-12 / min(alpha, 0.1) ** 2
    np.testing.assert_allclose(run.states, states, rtol=0, atol=tolerance)
    np.testing.assert_allclose(run.covariances, covariances, rtol=0, atol=tolerance)
    np.testing.assert_allclose(run.innovations, innovations, rtol=0, atol=tolerance)
    np.testing.assert_allclose(
        run.innovation_covariances, innovation_covariances, rtol=0, atol=tolerance
    )
    assert not run.updated[50:60].any() and not run.updated[100:105].any()
    assert run.updated[:50].all() and run.updated[60:100].all() and run.updated[105:].all()


# --- the compiled cycle on the linear model (tests/ukf_linear_kernel.py) -----------------
@pytest.mark.slow  # a fresh process loads (or compiles) the kernel: a few seconds
def test_the_compiled_cycle_on_the_linear_model_is_the_kalman_filter():
    log = linear_log()
    states, covariances, _, innovation_covariances = _expected(log)
    ukf = LinearUKF(PAPER_VEHICLE)
    assert ukf.compiled() is not None
    run = ukf.run(log, measured=MEASURED)
    np.testing.assert_allclose(run.states, states, rtol=0, atol=1e-12)
    np.testing.assert_allclose(run.covariances, covariances, rtol=0, atol=1e-12)
    np.testing.assert_allclose(run.innovation_covariances, innovation_covariances, atol=1e-12)
    reference = LinearUKF(PAPER_VEHICLE).run(log, reference=True, measured=MEASURED)
    np.testing.assert_array_equal(run.updated, reference.updated)


# --- the unscented transform ------------------------------------------------------------------
def test_weights_are_van_der_merwes_and_the_sigma_points_carry_mean_and_covariance():
    w = UnscentedWeights(3, 0.5, 2.0, 1.0)
    lam = 0.25 * 4.0 - 3.0  # λ = α² (m + κ) − m
    assert w.scale == pytest.approx(math.sqrt(3.0 + lam))
    assert w.mean[0] == pytest.approx(lam / (3.0 + lam))
    assert w.covariance[0] == pytest.approx(lam / (3.0 + lam) + 1.0 - 0.25 + 2.0)
    np.testing.assert_allclose(w.mean[1:], 1.0 / (2.0 * (3.0 + lam)))
    assert w.mean.sum() == pytest.approx(1.0)
    points = sigma_points(X0, P0, w)
    np.testing.assert_allclose(w.mean @ points, X0, atol=1e-14)
    deviations = points - X0
    np.testing.assert_allclose((w.covariance[:, None] * deviations).T @ deviations, P0, atol=1e-14)


def test_a_held_state_does_not_spread_and_an_indefinite_covariance_is_refused():
    P = np.diag([1.0, 0.0, 4.0])
    P[0, 2] = P[2, 0] = 0.5
    L = covariance_square_root(P)
    np.testing.assert_allclose(L @ L.T, P, atol=1e-15)
    assert not L[:, 1].any()
    with pytest.raises(np.linalg.LinAlgError):
        covariance_square_root(np.array([[1.0, 2.0], [2.0, 1.0]]))
    with pytest.raises(np.linalg.LinAlgError):
        covariance_square_root(np.array([[0.0, 0.1], [0.1, 1.0]]))


# --- ukf: adaptive-ekf's model ------------------------------------------------------------------
def _sensor_log(duration: float = 3.0, seed: int = 2, steer_deg: float = 3.0) -> pd.DataFrame:
    """A log of a sine steer at 80 km/h on the linear single-track model (Euler, 10 substeps
    per 0.01 s sample) with sensor noise, and the true sideslip; written out here so the test
    needs no simulator."""
    rng = np.random.default_rng(seed)
    time = np.arange(0.0, duration, 0.01)
    speed = 80.0 / 3.6
    steer = math.radians(steer_deg) * np.sin(2.0 * math.pi * 0.6 * time)
    beta = r = 0.0
    truth = np.empty((time.size, 3))
    for k, delta in enumerate(steer):
        for _ in range(10):
            beta_dot, r_dot = single_track_derivatives(
                beta, r, delta, speed, PAPER_VEHICLE.cornering_stiffness_front,
                PAPER_VEHICLE.cornering_stiffness_rear, PAPER_VEHICLE,
            )  # fmt: skip
            beta, r = beta + 0.001 * beta_dot, r + 0.001 * r_dot
        truth[k] = beta, r, speed * (beta_dot + r)
    return pd.DataFrame(
        {
            signal_names.TIME: time,
            signal_names.STEER_ANGLE: steer,
            signal_names.SPEED: np.full(time.size, speed),
            signal_names.YAW_RATE: truth[:, 1] + rng.normal(0.0, math.radians(0.5), time.size),
            signal_names.LATERAL_ACCELERATION: truth[:, 2] + rng.normal(0.0, 0.3, time.size),
            signal_names.SIDESLIP: truth[:, 0],
        }
    )


@pytest.fixture(scope="module")
def sine_log() -> pd.DataFrame:
    return _sensor_log(duration=2.0)


def _scaled_difference(a: np.ndarray, b: np.ndarray) -> float:
    """max |a − b| over each quantity's scale in b: a state's (or innovation's) largest
    magnitude over the run; for a covariance entry (i, j) √(max P_ii · max P_jj) (NaN rows,
    where no update was made, compared as zeros)."""
    a, b = np.nan_to_num(a), np.nan_to_num(b)
    if b.ndim == 3:
        spread = np.sqrt(np.max(np.abs(np.diagonal(b, axis1=1, axis2=2)), axis=0))
        scale = spread[:, None] * spread[None, :]
    else:
        scale = np.max(np.abs(b), axis=0)
    return float(np.max(np.abs(a - b) / np.where(scale > 0, scale, 1.0)))


def _assert_same_run(fast: ObserverRun, reference: ObserverRun) -> None:
    """The compiled run equals the Python one to 1e-9 of each quantity's scale."""
    for name in ("states", "covariances", "innovations", "innovation_covariances"):
        a, b = getattr(fast, name), getattr(reference, name)
        np.testing.assert_array_equal(np.isfinite(a), np.isfinite(b))
        assert _scaled_difference(a, b) < 1e-9, name
    np.testing.assert_array_equal(fast.updated, reference.updated)


def test_ukf_compiled_equals_python_and_is_deterministic(sine_log):
    log = sine_log.copy()
    log.loc[100:119, signal_names.SPEED] = 2.0  # held below the minimum speed
    measured = np.ones(len(log), dtype=bool)
    measured[150:160] = False
    ukf = AdaptiveUKF(PAPER_VEHICLE)
    fast = ukf.run(log, measured=measured)
    reference = ukf.run(log, reference=True, measured=measured)
    _assert_same_run(fast, reference)
    again = AdaptiveUKF(PAPER_VEHICLE).run(log, measured=measured)
    np.testing.assert_array_equal(again.states, fast.states)
    np.testing.assert_array_equal(again.covariances, fast.covariances)


@pytest.mark.slow
def test_ukf_tracks_sideslip_and_stays_consistent(sine_log):
    """On the linear truth the UKF and the EKF of the same model estimate β alike (within
    a tenth of a degree of each other), the covariance stays positive definite (its
    correlation matrix) and the run is not diverged."""
    ukf = AdaptiveUKF(PAPER_VEHICLE).run(sine_log)
    ekf = AdaptiveEKF(PAPER_VEHICLE).run(sine_log)
    beta = sine_log[signal_names.SIDESLIP].to_numpy()
    scored = slice(100, None)
    ukf_rmse = math.degrees(np.sqrt(np.mean((ukf.states[scored, 0] - beta[scored]) ** 2)))
    ekf_rmse = math.degrees(np.sqrt(np.mean((ekf.states[scored, 0] - beta[scored]) ** 2)))
    assert ukf_rmse < 0.5 and abs(ukf_rmse - ekf_rmse) < 0.1
    assert find_divergence(ukf, PAPER_VEHICLE) is None
    spread = np.sqrt(np.diagonal(ukf.covariances, axis1=1, axis2=2))
    correlation = ukf.covariances / spread[:, :, None] / spread[:, None, :]
    assert np.all(np.linalg.eigvalsh(correlation) > 1e-6)


def test_a_failed_factorisation_mid_run_is_a_divergence(sine_log):
    """A covariance that stops being positive definite ends the estimate: NaN from that
    sample on (the Python loop, as Observer.run leaves an arithmetic failure), and the run is
    judged diverged."""

    class BrokenNoise(AdaptiveUKF):
        def transition(self, x, steer_angle, speed, time_step, previous_lateral_acceleration):
            x_next, Qd = super().transition(x, steer_angle, speed, time_step, 0.0)
            if self._previous_time > 1.0:
                Qd[0, 0] = -1.0  # no covariance can absorb this
            return x_next, Qd

    run = BrokenNoise(PAPER_VEHICLE).run(sine_log)
    first_nan = int(np.argmax(np.isnan(run.states[:, 0])))
    assert np.isnan(run.states[first_nan:]).all() and not run.updated[first_nan:].any()
    assert np.isfinite(run.states[:first_nan]).all() and 1.0 < run.time[first_nan] < 1.03
    divergence = find_divergence(run, PAPER_VEHICLE)
    assert divergence is not None and divergence.sample <= first_nan


def test_an_indefinite_covariance_ends_both_loops_alike(monkeypatch):
    monkeypatch.setitem(globals(), "P0", np.array([[1.0, 2.0, 0], [2.0, 1.0, 0], [0, 0, 1.0]]))
    log = linear_log()
    fast = LinearUKF(PAPER_VEHICLE).run(log)
    reference = LinearUKF(PAPER_VEHICLE).run(log, reference=True)
    for run in (fast, reference):
        assert np.isnan(run.states).all() and not run.updated.any()
        assert find_divergence(run, None).sample == 0


def test_ukf_settings_are_adaptive_ekfs_plus_the_transforms_with_bounds():
    ekf_fields = [f.name for f in dataclasses.fields(AdaptiveEKF.Settings)]
    ukf_fields = [f.name for f in dataclasses.fields(AdaptiveUKF.Settings)]
    assert ukf_fields == ekf_fields + ["unscented_alpha", "unscented_beta", "unscented_kappa"]
    defaults = AdaptiveUKF.Settings()
    for name in ekf_fields:
        assert getattr(defaults, name) == getattr(AdaptiveEKF.Settings(), name)
    for key, value in [("unscented_alpha", 0.0), ("unscented_alpha", 1.5),
                       ("unscented_beta", -1.0), ("unscented_kappa", -2.0),
                       ("gyro_noise_std_deg_s", 0.0)]:  # fmt: skip
        with pytest.raises(ObserverSettingsError, match=f"^ukf: {key} = "):
            AdaptiveUKF.from_settings(PAPER_VEHICLE, {key: value})
    with pytest.raises(ObserverSettingsError, match="unknown setting 'alpha'"):
        AdaptiveUKF.from_settings(PAPER_VEHICLE, {"alpha": 0.5})


def test_a_subclass_that_changes_the_model_runs_the_python_loop():
    class Changed(AdaptiveUKF):
        def measurement(self, x, steer_angle, speed):
            return super().measurement(x, steer_angle, speed)

    assert AdaptiveUKF(PAPER_VEHICLE).compiled() is not None
    assert Changed(PAPER_VEHICLE).compiled() is None


# --- track-ukf: track-ekf's model -------------------------------------------------------------
@pytest.fixture(scope="module")
def cornering_log() -> pd.DataFrame:
    """A sine steer of 3 deg at 80 km/h: |a_y| up to about 8 m/s², through the stiffness
    excitation band's lower edge (1 m/s²) at every zero crossing."""
    return _sensor_log(duration=2.0, seed=5, steer_deg=3.0)


@pytest.mark.parametrize(
    "settings",
    [
        {},
        {"tyre_model": "linear", "estimate_accelerometer_offset": False,
         "estimate_steer_offset": False},
        {"tyre_model": "tanh", "unscented_alpha": 0.5, "unscented_kappa": 1.0},
    ],
)  # fmt: skip
def test_track_ukf_compiled_equals_python(cornering_log, settings):
    log = cornering_log.copy()
    log.loc[60:69, signal_names.SPEED] = 2.0
    measured = np.ones(len(log), dtype=bool)
    measured[150:155] = False
    ukf = TrackUKF.from_settings(PAPER_VEHICLE, settings)
    fast = ukf.run(log, measured=measured)
    reference = ukf.run(log, reference=True, measured=measured)
    _assert_same_run(fast, reference)
    assert find_divergence(fast, PAPER_VEHICLE) is None


def test_track_ukf_holds_what_its_settings_and_its_gating_hold(cornering_log):
    """With the linear axle and no offsets, μ and the offsets keep their prior exactly, with
    zero variance (their sigma points do not spread); CF, CR keep estimate and variance over
    a step whose last and current measured |a_y| are below the excitation band."""
    settings = {"tyre_model": "linear", "estimate_accelerometer_offset": False,
                "estimate_steer_offset": False}  # fmt: skip
    run = TrackUKF.from_settings(PAPER_VEHICLE, settings).run(cornering_log)
    for index in (TrackState.FRICTION, TrackState.ACCELEROMETER_OFFSET, TrackState.STEER_OFFSET):
        assert np.all(run.states[:, index] == run.states[0, index])
        assert not run.covariances[:, index, :].any()
    run = TrackUKF(PAPER_VEHICLE).run(cornering_log)
    quiet = np.abs(cornering_log[signal_names.LATERAL_ACCELERATION].to_numpy()) < 1.0
    steps = np.flatnonzero(quiet[1:] & quiet[:-1]) + 1
    assert steps.size > 5
    front = TrackState.STIFFNESS_FRONT
    np.testing.assert_allclose(run.states[steps, front], run.states[steps - 1, front], rtol=1e-9)
    np.testing.assert_allclose(
        run.covariances[steps, front, front], run.covariances[steps - 1, front, front], rtol=1e-9
    )
    moving = np.abs(np.diff(run.states[:, front])) > 1.0  # [N/rad]: adapted while excited
    assert moving.sum() > 50


def test_track_ukf_settings_are_track_ekfs_plus_the_transforms():
    assert [f.name for f in dataclasses.fields(TrackUKF.Settings)] == [
        f.name for f in dataclasses.fields(TrackEKF.Settings)
    ] + ["unscented_alpha", "unscented_beta", "unscented_kappa"]
    with pytest.raises(ObserverSettingsError, match="^track-ukf: unscented_alpha = 2"):
        TrackUKF.Settings(unscented_alpha=2.0)
    with pytest.raises(ObserverSettingsError, match="^track-ukf: stiffness_excitation_band"):
        TrackUKF.Settings(stiffness_excitation_band=(5.0, 1.0))
    with pytest.raises(ObserverSettingsError, match="^track-ukf: tyre_model"):
        TrackUKF.from_settings(PAPER_VEHICLE, {"tyre_model": "magic"})


def test_both_are_registered_observers_with_stiffness_states():
    from observers.installed import get_observer

    assert get_observer("ukf") is AdaptiveUKF
    assert get_observer("track-ukf") is TrackUKF
    for cls in (AdaptiveUKF, TrackUKF):
        assert signal_names.CORNERING_STIFFNESS_FRONT in cls.state_names
        assert signal_names.SIDESLIP == cls.state_names[0]


def test_ukf_equals_filterpys_unscented_filter_on_the_same_model(sine_log):
    """An independent implementation of the same filter: filterpy's UnscentedKalmanFilter
    with our f, h, Qd and α, β, κ, its sigma points redrawn after the prediction as ours are
    (observers.ukf); the estimates and covariances agree to round-off."""
    kalman = pytest.importorskip("filterpy.kalman")
    log = sine_log.iloc[:100]
    ours = AdaptiveUKF(PAPER_VEHICLE)
    run = ours.run(log)
    ours.reset()
    points = kalman.MerweScaledSigmaPoints(6, alpha=1.0, beta=2.0, kappa=0.0)
    theirs = kalman.UnscentedKalmanFilter(
        6, 2, 0.01,
        lambda x, steer, speed: ours.measurement(x, steer, speed),
        lambda x, dt, steer, speed: ours.transition(x, steer, speed, dt, 0.0)[0],
        points,
    )  # fmt: skip
    theirs.x, theirs.P, theirs.R = ours.initial_state(), ours.initial_covariance(), ours._R
    signals = log_signals(log)
    states, covariances = [], []
    for k, (t, steer, speed, yaw_rate, lateral) in enumerate(signals):
        if k > 0:
            dt, (_, steer_before, speed_before) = t - signals[k - 1, 0], signals[k - 1, :3]
            theirs.Q = ours.transition(theirs.x, steer_before, speed_before, dt, 0.0)[1]
            theirs.predict(dt=dt, steer=steer_before, speed=speed_before)
        theirs.sigmas_f = points.sigma_points(theirs.x, theirs.P)
        theirs.update(np.array([yaw_rate, lateral]), steer=steer, speed=speed)
        states.append(theirs.x.copy())
        covariances.append(theirs.P.copy())
    assert _scaled_difference(run.states, np.array(states)) < 1e-9
    assert _scaled_difference(run.covariances, np.array(covariances)) < 1e-9


# --- end to end ----------------------------------------------------------------------------------
def test_the_api_runs_ukf_with_settings_and_refuses_one_out_of_bounds(sine_log):
    import truthsim

    run = truthsim.run_observer("ukf", sine_log, PAPER_VEHICLE, unscented_alpha=0.5)
    assert run.observer == "ukf" and run.states.shape == (len(sine_log), 6)
    with pytest.raises(ObserverSettingsError, match="ukf: unscented_kappa = -1"):
        truthsim.run_observer("ukf", sine_log, PAPER_VEHICLE, unscented_kappa=-1)


@pytest.mark.slow
@pytest.mark.parametrize(
    "observer, beta_rmse_deg", [("ukf", 0.843), ("track-ukf", 0.353)]
)  # measured 0.843335 and 0.352692 (docs/models/ukf.md)
def test_the_script_estimates_the_real_log(tmp_path, observer, beta_rmse_deg):
    import shutil
    import subprocess
    import sys

    from tests.real_log import CHANNEL_MAP, REAL_LOG

    script = shutil.which("truthsim")
    command = [script] if script else [sys.executable, "-m", "truthsim.cli"]
    done = subprocess.run(
        command + ["estimate", "--log", str(REAL_LOG), "--channels", str(CHANNEL_MAP),
                   "--vehicle", "stanford-track-car", "--observer", observer, "--out", "est",
                   "--quiet", "--no-figures"],
        cwd=tmp_path, capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    measured = float(done.stdout.split("beta_rmse_deg = ")[1].split()[0])
    assert measured == pytest.approx(beta_rmse_deg, abs=0.002)
    assert (tmp_path / "est" / f"{observer}.csv").is_file()
