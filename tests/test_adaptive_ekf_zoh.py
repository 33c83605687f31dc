"""adaptive-ekf-zoh: exact ZOH transition, Jacobians, no-lag tracking, convergence, consistency."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
from scipy.integrate import solve_ivp
from scipy.linalg import expm

from observers.estimators.adaptive_ekf import AdaptiveEKF
from observers.estimators.adaptive_ekf_zoh import AdaptiveEKFZOH
from observers.installed import describe_observers, get_observer
from observers.model import single_track_derivatives
from observers.zoh import phi1_2x2, system_matrix
from tests.conftest import PAPER_VEHICLE, SineSteer
from truthsim.core import signal_names
from truthsim.models.single_track import LinearSingleTrack
from truthsim.pipeline.metrics import mahalanobis_cutoff, mahalanobis_distance
from truthsim.pipeline.sensors import SensorSettings, measure
from truthsim.pipeline.simulate import SimulationSettings, simulate

V = PAPER_VEHICLE
DT = 0.01
#: typical magnitudes of β [rad], r [rad/s], CF, CR [N/rad]: finite-difference steps, units
SCALE = np.array([1e-2, 1e-1, 1e5, 1e5])


def _phi1_reference(z: np.ndarray) -> np.ndarray:
    """φ1(Z) from scipy's expm of the block matrix [[Z, I], [0, 0]] (its top-right block)."""
    block = np.zeros((4, 4))
    block[:2, :2] = z
    block[:2, 2:] = np.eye(2)
    return expm(block)[:2, 2:]


@pytest.mark.parametrize(
    "z",
    [
        np.zeros((2, 2)),
        np.array([[0.2, 1.0], [0.0, 0.2]]),  # repeated eigenvalue, defective
        np.array([[-0.3, 0.0], [0.0, -0.3]]),  # repeated, diagonal
        np.array([[0.0, 2.0], [-2.0, 0.0]]),  # purely imaginary eigenvalues, needs scaling
        np.array([[-0.084, -0.0099], [0.030, -0.083]]),  # paper car, 80 km/h, Δt = 0.01 s
        np.array([[-6.2, -1.3], [2.6, -5.5]]),  # several squarings
        np.array([[1.0, 1e-9], [0.0, 1.0 + 1e-9]]),  # nearly repeated
    ],
)
def test_phi1_matches_expm(z):
    np.testing.assert_allclose(
        np.reshape(phi1_2x2(*z.ravel().tolist()), (2, 2)), _phi1_reference(z), rtol=1e-13, atol=0
    )


def test_phi1_matches_expm_on_random_matrices():
    """Up to ‖Z‖ ≈ 6 (three squarings; the paper car at 3 m/s with Δt = 0.01 s is ≈ 0.6)."""
    rng = np.random.default_rng(7)
    for scale, tolerance in ((1e-4, 1e-14), (0.05, 1e-14), (0.3, 1e-13), (2.0, 1e-12)):
        for _ in range(50):
            z = rng.normal(size=(2, 2)) * scale
            reference = _phi1_reference(z)
            mine = np.reshape(phi1_2x2(*z.ravel().tolist()), (2, 2))
            assert np.max(np.abs(mine - reference)) < tolerance * np.max(np.abs(reference))


# (β, r, steer, speed, CF, CR, Δt)
CASES = [
    (0.01, 0.1, 0.02, 22.2, 1.1e5, 1.5e5, DT),
    (-0.03, -0.4, -0.05, 13.9, 0.8e5, 1.2e5, DT),
    (0.0, 0.0, 0.01, 30.0, 1.17e5, 1.43e5, DT),
    (0.02, 0.3, 0.04, 3.5, 1.0e5, 1.3e5, 0.05),  # low speed, long step: squarings
]


@pytest.mark.parametrize("beta, r, steer, speed, cf, cr, dt", CASES)
def test_transition_is_the_exact_held_input_solution(beta, r, steer, speed, cf, cr, dt):
    """(β, r) after one step equal a tight solve_ivp of the continuous model (δ, u held)."""
    x_next, _, _ = AdaptiveEKFZOH(V).transition(np.array([beta, r, cf, cr]), steer, speed, dt)

    def rhs(_t, z):
        return single_track_derivatives(z[0], z[1], steer, speed, cf, cr, V)

    solution = solve_ivp(rhs, (0.0, dt), [beta, r], method="DOP853", rtol=1e-13, atol=1e-16)
    np.testing.assert_allclose(x_next[:2], solution.y[:, -1], rtol=1e-10, atol=1e-14)
    np.testing.assert_array_equal(x_next[2:], [cf, cr])


def _central_differences(function, x: np.ndarray, relative_step: float = 1e-6) -> np.ndarray:
    columns = []
    for j in range(x.size):
        h = relative_step * SCALE[j]
        plus, minus = x.copy(), x.copy()
        plus[j] += h
        minus[j] -= h
        columns.append((function(plus) - function(minus)) / (2 * h))
    return np.column_stack(columns)


@pytest.mark.parametrize("beta, r, steer, speed, cf, cr, dt", CASES)
def test_transition_jacobian_matches_central_differences(beta, r, steer, speed, cf, cr, dt):
    """F by complex step (∂/∂CF, ∂/∂CR) and e^{AΔt} (∂/∂z) against central differences."""
    observer = AdaptiveEKFZOH(V)
    x = np.array([beta, r, cf, cr])
    _, F, _ = observer.transition(x, steer, speed, dt)
    numeric = _central_differences(lambda y: observer.transition(y, steer, speed, dt)[0], x)
    np.testing.assert_allclose(F * SCALE, numeric * SCALE, rtol=1e-7, atol=1e-12)
    a = np.reshape(system_matrix(cf, cr, speed, V), (2, 2))
    np.testing.assert_allclose(F[:2, :2], expm(a * dt), rtol=1e-13, atol=1e-16)
    np.testing.assert_array_equal(F[2:], np.eye(4)[2:])


@pytest.mark.parametrize("beta, r, steer, speed, cf, cr, dt", CASES)
def test_measurement_uses_the_current_steer_and_its_jacobian_is_exact(
    beta, r, steer, speed, cf, cr, dt
):
    observer = AdaptiveEKFZOH(V)
    x = np.array([beta, r, cf, cr])
    h, H = observer.measurement(x, steer, speed)
    beta_dot, _ = single_track_derivatives(beta, r, steer, speed, cf, cr, V)
    np.testing.assert_allclose(h, [r, speed * (beta_dot + r)], rtol=1e-15)
    numeric = _central_differences(lambda y: observer.measurement(y, steer, speed)[0], x)
    np.testing.assert_allclose(H * SCALE, numeric * SCALE, rtol=1e-7, atol=1e-12)


def test_process_noise_uses_the_input_column_of_the_discrete_model():
    """Qd = Δt Bx Q Bxᵀ with Bx's steer column ∂f/∂δ (= Ψ b) and identity on CF, CR."""
    observer = AdaptiveEKFZOH(V)
    x, steer, speed = np.array([0.01, 0.1, 1.1e5, 1.5e5]), 0.02, 20.0
    _, _, Qd = observer.transition(x, steer, speed, DT)
    h = 1e-6
    steer_column = (
        observer.transition(x, steer + h, speed, DT)[0]
        - observer.transition(x, steer - h, speed, DT)[0]
    ) / (2 * h)
    Bx = np.zeros((4, 3))
    Bx[:, 0] = steer_column
    Bx[2, 1] = Bx[3, 2] = 1.0
    Q = np.diag([math.radians(0.3) ** 2, 500.0**2, 500.0**2])
    np.testing.assert_allclose(Qd, DT * Bx @ Q @ Bx.T, rtol=1e-7, atol=1e-30)


class _SineSteerVaryingSpeed(SineSteer):
    """The sine passing manoeuvre with a target speed that changes every sample."""

    def target_speed(self, time: float) -> float:
        return self.initial_speed * (1.0 + 0.1 * math.sin(0.7 * time))


def test_known_stiffness_tracks_a_noiseless_continuous_truth_exactly():
    """No lag: with the true stiffness held (almost) fixed, on a noiseless continuous truth with
    a changing speed, the prediction is the truth to its integration error. adaptive-ekf's
    Euler lag shows in its innovations on the same log."""
    truth = simulate(
        LinearSingleTrack(V),
        _SineSteerVaryingSpeed(duration=5.0),
        20.0,
        SimulationSettings(steer_noise_std=0.0, seed=0),
    )
    log = measure(truth, SensorSettings(gyro_noise_std=0.0, accelerometer_noise_std=0.0), seed=0)
    known = {
        "initial_stiffness_fraction": 1.0,
        "initial_stiffness_std_fraction": 1e-9,
        "stiffness_noise_std": 1e-9,
    }
    run = AdaptiveEKFZOH.from_settings(V, known).run(log)
    paper = AdaptiveEKF.from_settings(V, known).run(log)
    for i, name in enumerate((signal_names.SIDESLIP, signal_names.YAW_RATE)):
        scale = np.max(np.abs(truth[name]))
        assert np.max(np.abs(run.states[:, i] - truth[name])) < 1e-7 * scale, name
    assert np.max(np.abs(run.innovations[:, 0])) < 1e-8  # rad/s
    assert np.max(np.abs(run.innovations[:, 1])) < 1e-6  # m/s²
    assert np.max(np.abs(paper.innovations[:, 1])) > 0.05  # the Euler lag
    np.testing.assert_allclose(run.states[-1, 2:], [117240.0, 142720.0], rtol=1e-12)


def _beta_rmse_deg(run, truth) -> float:
    window = run.time >= 1.0
    error = run.states[window, 0] - truth[signal_names.SIDESLIP].to_numpy()[window]
    return math.degrees(math.sqrt(np.mean(error**2)))


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_converges_on_the_continuous_truth_without_the_euler_floor(seed):
    """docs/results/paper.md sine passing, linear continuous truth, started 30 % low: CF, CR within
    1.5 %; the
    β RMSE after 1 s well below adaptive-ekf's on the same log (measured: about 0.01 deg against
    0.09 deg); consistent (NIS, 4-d Mahalanobis distance)."""
    truth = simulate(LinearSingleTrack(V), SineSteer(), 20.0, SimulationSettings(seed=seed))
    log = measure(truth, SensorSettings(), seed=seed + 100)
    zoh = AdaptiveEKFZOH(V).run(log)
    paper = AdaptiveEKF(V).run(log)
    final = zoh.states[-1, 2:] / [V.cornering_stiffness_front, V.cornering_stiffness_rear] - 1
    assert np.all(np.abs(final) < 0.015), final
    ours, theirs = _beta_rmse_deg(zoh, truth), _beta_rmse_deg(paper, truth)
    assert ours < 0.02 and ours < theirs / 4, (ours, theirs)
    assert 1.5 < np.nanmean(zoh.normalised_innovation_squared()[100:]) < 2.5
    distance, dimension = mahalanobis_distance(
        zoh, {n: truth[n].to_numpy() for n in zoh.state_names}
    )
    assert dimension == 4
    assert np.mean(distance[zoh.time >= 1.0] > mahalanobis_cutoff(dimension)) < 0.02


def test_straight_driving_neither_drifts_nor_blows_up():
    """δ = β = r = 0: stiffness unobservable. β stays put, P stays finite and does not grow, and
    the stiffness moves only within its own uncertainty (it random-walks: over 30 s adaptive-ekf
    and this filter drift by a few to tens of % on such logs, depending on the seed)."""
    n = 3000
    rng = np.random.default_rng(5)
    log = pd.DataFrame(
        {
            signal_names.TIME: np.arange(n) * DT,
            signal_names.STEER_ANGLE: np.zeros(n),
            signal_names.SPEED: np.full(n, 25.0),
            signal_names.YAW_RATE: rng.normal(0, math.radians(1), n),
            signal_names.LATERAL_ACCELERATION: rng.normal(0, 0.5, n),
        }
    )
    run = AdaptiveEKFZOH(V).run(log)
    assert np.all(np.isfinite(run.states)) and np.all(np.isfinite(run.covariances))
    assert abs(math.degrees(run.states[-1, 0])) < 0.1
    prior = AdaptiveEKFZOH(V)
    sigma = run.standard_deviations()[-1, 2:]
    assert np.all(sigma < np.sqrt(np.diag(prior.P)[2:]))
    assert np.all(np.abs(run.states[-1, 2:] - prior.x[2:]) < 3 * sigma)


def test_low_speed_holds_the_estimate_without_nan():
    n = 400
    log = pd.DataFrame(
        {
            signal_names.TIME: np.arange(n) * DT,
            signal_names.STEER_ANGLE: np.full(n, 0.01),
            signal_names.SPEED: np.where(np.arange(n) < 200, 0.0, 20.0),
            signal_names.YAW_RATE: np.zeros(n),
            signal_names.LATERAL_ACCELERATION: np.zeros(n),
        }
    )
    run = AdaptiveEKFZOH(V).run(log)
    assert np.all(np.isfinite(run.states))
    assert not run.updated[:200].any() and run.updated[200:].all()
    np.testing.assert_array_equal(run.states[199], AdaptiveEKFZOH(V).initial_state())


def test_registered_with_the_papers_settings():
    assert get_observer("adaptive-ekf-zoh") is AdaptiveEKFZOH
    assert dict(describe_observers())["adaptive-ekf-zoh"] == AdaptiveEKFZOH.description
    assert AdaptiveEKFZOH.Settings is AdaptiveEKF.Settings
    observer = AdaptiveEKFZOH.from_settings(V, {"initial_stiffness_fraction": 0.65})
    np.testing.assert_allclose(observer.x[2:], 0.65 * np.array([117240.0, 142720.0]))
