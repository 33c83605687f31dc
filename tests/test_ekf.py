"""The EKF family: Jacobians, the linear-KF limit, observability, convergence, robustness."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from observers.base import ObserverSettingsError
from observers.estimators.adaptive_ekf import AdaptiveEKF
from observers.estimators.fixed_ekf import FixedStiffnessEKF
from observers.installed import UnknownObserverError, get_observer, observer_names
from observers.logs.tables import LogError
from tests.conftest import PAPER_VEHICLE, SineSteer
from truthsim.core import signal_names
from truthsim.models.single_track import DiscreteLinearSingleTrack, LinearSingleTrack
from truthsim.pipeline.sensors import SensorSettings, measure
from truthsim.pipeline.simulate import SimulationSettings, simulate

STATES = [
    np.array([0.01, 0.1, 0.02, -0.3, 1.1e5, 1.5e5]),
    np.array([-0.03, -0.4, 0.1, 0.8, 0.8e5, 1.2e5]),
    np.array([0.0, 0.0, 0.0, 0.0, 1.17e5, 1.43e5]),
]


@pytest.mark.parametrize("x", STATES)
@pytest.mark.parametrize("steer, speed", [(0.02, 22.2), (-0.05, 13.9), (0.0, 30.0)])
def test_adaptive_jacobian_matches_central_differences(x, steer, speed):
    observer = AdaptiveEKF(PAPER_VEHICLE)
    _, F, _ = observer.transition(x, steer, speed, 0.01)
    numeric = np.empty((6, 6))
    for j in range(6):
        h = 1e-6 * max(1.0, abs(x[j]))
        plus, minus = x.copy(), x.copy()
        plus[j] += h
        minus[j] -= h
        numeric[:, j] = (
            observer.transition(plus, steer, speed, 0.01)[0]
            - observer.transition(minus, steer, speed, 0.01)[0]
        ) / (2 * h)
    np.testing.assert_allclose(F, numeric, rtol=1e-6, atol=1e-9)
    # the structure docs/models/observers.md prescribes: Euler rows, zero columns 3-4 in rows 3-4,
    # identity
    np.testing.assert_array_equal(F[0], [1, 0, 0.01, 0, 0, 0])
    np.testing.assert_array_equal(F[1], [0, 1, 0, 0.01, 0, 0])
    np.testing.assert_array_equal(F[2:4, 2:4], np.zeros((2, 2)))
    np.testing.assert_array_equal(F[4:, :], np.eye(6)[4:, :])


def test_measurement_jacobian_is_exact():
    observer = AdaptiveEKF(PAPER_VEHICLE)
    x = STATES[0]
    h, H = observer.measurement(x, 0.01, 20.0)
    np.testing.assert_allclose(h, [x[1], 20.0 * (x[2] + x[1])])
    np.testing.assert_array_equal(H, [[0, 1, 0, 0, 0, 0], [0, 20, 20, 0, 0, 0]])


def test_process_noise_follows_spec():
    """Qd = Δt Bx Q Bxᵀ with Bx[3,1] = CF/(M u), Bx[4,1] = a CF/I (docs/models/observers.md)."""
    observer = AdaptiveEKF(PAPER_VEHICLE)
    x = STATES[0]
    u, dt = 20.0, 0.01
    _, _, Qd = observer.transition(x, 0.01, u, dt)
    Bx = np.zeros((6, 3))
    Bx[2, 0] = x[4] / (PAPER_VEHICLE.mass * u)
    Bx[3, 0] = PAPER_VEHICLE.cg_to_front_axle * x[4] / PAPER_VEHICLE.yaw_inertia
    Bx[4, 1] = Bx[5, 2] = 1.0
    Q = np.diag([math.radians(0.3) ** 2, 500.0**2, 500.0**2])
    np.testing.assert_allclose(Qd, dt * Bx @ Q @ Bx.T, rtol=1e-14)


def _kalman_reference(observer, log):
    """A plain linear Kalman filter (textbook covariance form) on the same linear model."""
    x = observer.initial_state().copy()
    P = observer.initial_covariance().copy()
    R = observer.measurement_covariance()
    out = []
    previous = None
    for row in log.itertuples(index=False):
        t, steer, speed, yaw_rate, lateral = row
        if previous is not None:
            x_pred, F, Qd = observer.transition(x, previous[0], previous[1], 0.01)
            # linear model: x_pred must equal F x + G δ with G = ∂f/∂δ
            x = x_pred
            P = F @ P @ F.T + Qd
        previous = (steer, speed)
        _, H = observer.measurement(x, steer, speed)
        S = H @ P @ H.T + R
        K = P @ H.T @ np.linalg.inv(S)
        x = x + K @ (np.array([yaw_rate, lateral]) - H @ x)
        P = (np.eye(x.size) - K @ H) @ P
        out.append(x.copy())
    return np.array(out)


def test_fixed_stiffness_ekf_equals_linear_kalman_filter():
    """With the stiffness known the model is linear: the EKF is the Kalman filter (1e-12)."""
    truth = simulate(
        LinearSingleTrack(PAPER_VEHICLE), SineSteer(duration=3.0), 20.0, SimulationSettings(seed=3)
    )
    log = measure(truth, SensorSettings(), seed=4)
    observer = FixedStiffnessEKF.from_settings(PAPER_VEHICLE, {"stiffness_fraction": 1.0})
    run = observer.run(log)
    reference = _kalman_reference(observer, log[list(signal_names.LOG_COLUMNS)])
    scale = np.max(np.abs(reference), axis=0)
    np.testing.assert_allclose(run.states / scale, reference / scale, rtol=0, atol=1e-12)
    # and the model really is linear: f(x) = F x + G δ
    x = reference[100]
    f, F, _ = observer.transition(x, 0.01, 22.0, 0.01)
    f0, _, _ = observer.transition(np.zeros(4), 0.01, 22.0, 0.01)
    np.testing.assert_allclose(f, F @ x + f0, rtol=1e-12, atol=1e-15)


def _observability_rank(observer, x, steer, speed) -> int:
    """Rank of the local observability matrix O = [dh; dh∘F; ...] of the discrete model.

    For the discrete map x_{k+1} = f(x_k) the Lie derivatives L_f^i h are h∘f^i, and their
    gradients come from central differences of the composed functions.
    """
    n = x.size

    def composed(i, state):
        for _ in range(i):
            state = observer.transition(state, steer, speed, 0.01)[0]
        return observer.measurement(state, steer, speed)[0]

    scale = np.array([1e-2, 1e-2, 1e-2, 1e-1, 1e5, 1e5])
    rows = []
    for i in range(n):
        gradient = np.empty((2, n))
        for j in range(n):
            h = 1e-6 * scale[j]
            plus, minus = x.copy(), x.copy()
            plus[j] += h
            minus[j] -= h
            gradient[:, j] = (composed(i, plus) - composed(i, minus)) / (2 * h)
        rows.append(gradient * scale)  # columns scaled to comparable units
    matrix = np.vstack(rows)
    singular = np.linalg.svd(matrix, compute_uv=False)
    return int(np.sum(singular > 1e-9 * singular[0]))


def test_observability_rank_six_on_sine_and_deficient_straight():
    observer = AdaptiveEKF(PAPER_VEHICLE)
    truth = simulate(LinearSingleTrack(PAPER_VEHICLE), SineSteer(duration=2.0), 20.0)
    k = 60  # mid-manoeuvre, vehicle turning
    x = np.array(
        [
            truth[signal_names.SIDESLIP][k],
            truth[signal_names.YAW_RATE][k],
            truth[signal_names.SIDESLIP_RATE][k],
            truth[signal_names.YAW_ACCELERATION][k],
            PAPER_VEHICLE.cornering_stiffness_front,
            PAPER_VEHICLE.cornering_stiffness_rear,
        ]
    )
    assert (
        _observability_rank(observer, x, float(truth[signal_names.STEER_ANGLE][k]), 80 / 3.6) == 6
    )
    straight = np.array([0, 0, 0, 0, 117240.0, 142720.0])
    assert _observability_rank(observer, straight, 0.0, 80 / 3.6) < 6


def _sine_log(plant_class, seed=1):
    truth = simulate(plant_class(PAPER_VEHICLE), SineSteer(), 20.0, SimulationSettings(seed=seed))
    return truth, measure(truth, SensorSettings(), seed=seed + 100)


def _beta_rmse_deg(run, truth):
    window = run.time >= 1.0
    error = run.states[window, 0] - truth[signal_names.SIDESLIP].to_numpy()[window]
    return math.degrees(math.sqrt(np.mean(error**2)))


@pytest.mark.parametrize("plant_class", [LinearSingleTrack, DiscreteLinearSingleTrack])
def test_adaptive_ekf_converges_on_sine_passing(plant_class):
    """docs/results/paper.md: started 30 % low it converges; β RMSE ≤ 1/3 of the fixed EKF's (20 %
    low)."""
    truth, log = _sine_log(plant_class)
    adaptive = AdaptiveEKF(PAPER_VEHICLE).run(log)
    fixed = FixedStiffnessEKF(PAPER_VEHICLE).run(log)
    cf_error = adaptive.states[-1, 4] / PAPER_VEHICLE.cornering_stiffness_front - 1
    cr_error = adaptive.states[-1, 5] / PAPER_VEHICLE.cornering_stiffness_rear - 1
    assert abs(cf_error) < 0.05 and abs(cr_error) < 0.05
    assert _beta_rmse_deg(adaptive, truth) <= _beta_rmse_deg(fixed, truth) / 3


def test_discrete_truth_reaches_the_papers_accuracy():
    """On the observer's own model (docs/results/paper.md) the paper's 0.02 deg β RMSE is
    reachable."""
    truth, log = _sine_log(DiscreteLinearSingleTrack)
    adaptive = AdaptiveEKF(PAPER_VEHICLE).run(log)
    assert _beta_rmse_deg(adaptive, truth) < 0.03
    assert abs(adaptive.states[-1, 4] / PAPER_VEHICLE.cornering_stiffness_front - 1) < 0.01


@pytest.mark.parametrize("seed", [1, 5, 9])
def test_straight_driving_neither_drifts_nor_blows_up(seed):
    """δ = β = r = 0 for 30 s: the stiffness is unobservable (docs/models/observers.md).

    The paper's filter then lets CF, CR wander with the noise (2-50 % over 12 seeds), but
    inside its own uncertainty (at most 0.53 of 3σ); it does take some false confidence from
    the noise (σ falls to 0.49-0.96 of its start over those seeds). It stays finite and
    positive, and β stays at zero.
    """
    n = 3000
    rng = np.random.default_rng(seed)
    log = pd.DataFrame(
        {
            signal_names.TIME: np.arange(n) * 0.01,
            signal_names.STEER_ANGLE: np.zeros(n),
            signal_names.SPEED: np.full(n, 25.0),
            signal_names.YAW_RATE: rng.normal(0, math.radians(1), n),
            signal_names.LATERAL_ACCELERATION: rng.normal(0, 0.5, n),
        }
    )
    run = AdaptiveEKF(PAPER_VEHICLE).run(log)
    assert np.all(np.isfinite(run.states)) and np.all(np.isfinite(run.covariances))
    sigma = run.standard_deviations()
    start = AdaptiveEKF(PAPER_VEHICLE).initial_state()
    for i in (4, 5):
        assert abs(run.states[-1, i] - start[i]) < 2 * sigma[-1, i]
        assert sigma[-1, i] >= 0.4 * sigma[0, i]
        assert np.all(run.states[:, i] > 0)
    assert abs(math.degrees(run.states[-1, 0])) < 0.05


def test_low_speed_holds_the_estimate_without_nan():
    n = 400
    speed = np.where(np.arange(n) < 200, 0.0, 20.0)
    log = pd.DataFrame(
        {
            signal_names.TIME: np.arange(n) * 0.01,
            signal_names.STEER_ANGLE: np.full(n, 0.01),
            signal_names.SPEED: speed,
            signal_names.YAW_RATE: np.zeros(n),
            signal_names.LATERAL_ACCELERATION: np.zeros(n),
        }
    )
    run = AdaptiveEKF(PAPER_VEHICLE).run(log)
    assert np.all(np.isfinite(run.states))
    assert not run.updated[:200].any() and run.updated[200:].all()
    np.testing.assert_array_equal(run.states[199], AdaptiveEKF(PAPER_VEHICLE).initial_state())
    assert np.isnan(run.normalised_innovation_squared()[:200]).all()


def test_covariance_stays_symmetric_positive_definite():
    _, log = _sine_log(LinearSingleTrack)
    run = AdaptiveEKF(PAPER_VEHICLE).run(log)
    np.testing.assert_array_equal(run.covariances, np.swapaxes(run.covariances, 1, 2))
    # states span 1e-4 rad to 1e5 N/rad: test definiteness on the correlation matrices
    sigma = run.standard_deviations()
    correlation = run.covariances / (sigma[:, :, None] * sigma[:, None, :])
    assert np.all(np.linalg.eigvalsh(correlation) > 1e-9)


def test_same_log_same_estimates():
    _, log = _sine_log(LinearSingleTrack)
    first = AdaptiveEKF(PAPER_VEHICLE).run(log)
    second = AdaptiveEKF(PAPER_VEHICLE).run(log)
    np.testing.assert_array_equal(first.states, second.states)


def test_registry_lists_builtins_and_rejects_unknown():
    assert {"adaptive-ekf", "fixed-ekf"} <= set(observer_names())
    assert get_observer("adaptive-ekf") is AdaptiveEKF
    with pytest.raises(UnknownObserverError, match="did you mean 'adaptive-ekf'"):
        get_observer("adaptive-ekv")


def test_settings_errors_name_the_setting():
    with pytest.raises(ObserverSettingsError, match="initial_stiffness_fractoin.*did you mean"):
        AdaptiveEKF.from_settings(PAPER_VEHICLE, {"initial_stiffness_fractoin": 0.7})
    with pytest.raises(ObserverSettingsError, match="stiffness_fraction = -0.8"):
        FixedStiffnessEKF.from_settings(PAPER_VEHICLE, {"stiffness_fraction": -0.8})
    with pytest.raises(ObserverSettingsError, match="initial_std"):
        AdaptiveEKF.from_settings(PAPER_VEHICLE, {"initial_std": [1, 2]})


def test_step_by_step_equals_run_and_rejects_bad_samples():
    from observers.base import Sample

    _, log = _sine_log(LinearSingleTrack)
    observer = AdaptiveEKF(PAPER_VEHICLE)
    whole = observer.run(log, reference=True)  # the Python loop (run() is compiled otherwise)
    observer.reset()
    rows = log[list(signal_names.LOG_COLUMNS)].itertuples(index=False)
    stepped = np.array([observer.step(Sample(*row)).state for row in rows])
    np.testing.assert_array_equal(stepped, whole.states)
    with pytest.raises(ValueError, match="non-finite"):
        observer.step(Sample(99.0, math.nan, 20.0, 0.0, 0.0))
    with pytest.raises(ValueError, match="does not follow"):
        observer.step(Sample(1.0, 0.0, 20.0, 0.0, 0.0))


@pytest.mark.parametrize("observer_class", [AdaptiveEKF, FixedStiffnessEKF])
@pytest.mark.parametrize("reference", [False, True])
def test_samples_without_a_measurement_are_predicted_to(observer_class, reference):
    """Observer.run(measured=...): at an unmeasured sample the filter predicts with the last
    input and does not update; its estimate there is f(x⁺) of the previous sample."""
    truth = simulate(
        LinearSingleTrack(PAPER_VEHICLE), SineSteer(), 20.0, SimulationSettings(seed=2)
    )
    log = measure(truth, SensorSettings(), seed=3)
    measured = np.ones(len(log), dtype=bool)
    measured[200:205] = False
    gapped = log.copy()
    gapped.loc[200:204, [signal_names.YAW_RATE, signal_names.LATERAL_ACCELERATION]] = np.nan
    observer = observer_class(PAPER_VEHICLE)
    run = observer.run(gapped, measured=measured, reference=reference)
    assert not run.updated[200:205].any() and run.updated[205]
    assert np.isnan(run.innovations[200:205]).all()
    full = observer.run(log, reference=reference)
    np.testing.assert_array_equal(run.states[:200], full.states[:200])
    signals = log[list(signal_names.LOG_COLUMNS)].to_numpy()
    x = run.states[199]
    for k in range(200, 205):  # pure predictions, with the previous sample's input
        x, _, _ = observer.transition(x, signals[k - 1, 1], signals[k - 1, 2], 0.01)
        np.testing.assert_allclose(run.states[k], x, rtol=1e-12, atol=1e-15)
    assert not np.allclose(run.states[205], full.states[205])  # the gap changed something
    with pytest.raises(LogError, match="not a finite number"):
        observer.run(gapped)  # NaN without the mask is still an error
