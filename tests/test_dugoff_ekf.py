"""Tests of the Dugoff-tyre EKF (observers/estimators/dugoff_ekf.py, docs/models/observers.md)."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from observers.base import ObserverSettingsError
from observers.estimators.adaptive_ekf import AdaptiveEKF
from observers.estimators.dugoff_ekf import GRAVITY, DugoffEKF, DugoffEKFSettings
from observers.installed import get_observer
from observers.model import single_track_derivatives
from tests.conftest import PAPER_VEHICLE as PAPER_CAR  # Reina & Messina 2019, Table 1
from truthsim.core import signal_names
from tyres.dugoff import dugoff_lateral_force

TIME_STEP = 0.01  # s, 100 Hz sensors
SPEED = 22.0  # m/s
GYRO_NOISE = math.radians(1.0)  # rad/s
ACCELEROMETER_NOISE = 0.5  # m/s²


def sine_log(
    axle_forces=None,
    steer_amplitude_deg: float = 2.0,
    duration: float = 10.0,
    seed: int = 1,
    substeps: int = 10,
) -> pd.DataFrame:
    """A synthetic log of a sine steer (road wheel, wavelength 33 m as docs/guide/simulate.md) at 22
    m/s.

    The truth is integrated with explicit Euler steps of TIME_STEP / substeps. With
    axle_forces None it is the linear single-track model (single_track_derivatives);
    otherwise axle_forces(sideslip, yaw_rate, steer) -> (FyF, FyR) [N] drives the same
    single-track body. Sensors: seeded white noise σ 1 deg/s and 0.5 m/s².
    """
    v = PAPER_CAR
    a, b = v.cg_to_front_axle, v.cg_to_rear_axle
    frequency = 2.0 * math.pi * SPEED / 33.0  # rad/s
    amplitude = math.radians(steer_amplitude_deg)

    def derivatives(sideslip: float, yaw_rate: float, steer: float) -> tuple[float, float]:
        if axle_forces is None:
            return single_track_derivatives(
                sideslip,
                yaw_rate,
                steer,
                SPEED,
                v.cornering_stiffness_front,
                v.cornering_stiffness_rear,
                v,
            )
        front, rear = axle_forces(sideslip, yaw_rate, steer)
        return (front + rear) / (v.mass * SPEED) - yaw_rate, (a * front - b * rear) / v.yaw_inertia

    n = int(round(duration / TIME_STEP)) + 1
    time = np.arange(n) * TIME_STEP
    sideslip = np.empty(n)
    yaw_rate = np.empty(n)
    lateral_acceleration = np.empty(n)
    steer = amplitude * np.sin(frequency * time)
    beta = r = 0.0
    h = TIME_STEP / substeps
    for k in range(n):
        beta_dot, _ = derivatives(beta, r, steer[k])
        sideslip[k], yaw_rate[k] = beta, r
        lateral_acceleration[k] = SPEED * (beta_dot + r)
        for j in range(substeps):
            beta_dot, r_dot = derivatives(
                beta, r, amplitude * math.sin(frequency * (time[k] + j * h))
            )
            beta, r = beta + h * beta_dot, r + h * r_dot
    rng = np.random.default_rng(seed)
    return pd.DataFrame(
        {
            signal_names.TIME: time,
            signal_names.STEER_ANGLE: steer,
            signal_names.SPEED: np.full(n, SPEED),
            signal_names.YAW_RATE: yaw_rate + rng.normal(0.0, GYRO_NOISE, n),
            signal_names.LATERAL_ACCELERATION: lateral_acceleration
            + rng.normal(0.0, ACCELEROMETER_NOISE, n),
            signal_names.SIDESLIP: sideslip,
        }
    )


def sideslip_rmse_deg(run, log: pd.DataFrame, after: float = 1.0) -> float:
    """β RMSE [deg] after the adaptation window (docs/guide/suites.md)."""
    window = run.time > after
    error = run.states[window, 0] - log[signal_names.SIDESLIP].to_numpy()[window]
    return math.degrees(math.sqrt(np.mean(error**2)))


@pytest.fixture(scope="module")
def linear_log() -> pd.DataFrame:
    return sine_log()


def axle_loads() -> tuple[float, float]:
    v = PAPER_CAR
    weight = v.mass * GRAVITY
    return weight * v.cg_to_rear_axle / v.wheelbase, weight * v.cg_to_front_axle / v.wheelbase


def dugoff_lambda(x: np.ndarray, steer: float, speed: float) -> tuple[float, float]:
    """Dugoff's λ = μ Fz / (2 C |tan α|) of each axle at state x (λ < 1: sliding)."""
    a, b = PAPER_CAR.cg_to_front_axle, PAPER_CAR.cg_to_rear_axle
    beta, r, cf, cr, mu = x[0], x[1], x[4], x[5], x[6]
    front_load, rear_load = axle_loads()
    alpha_front = beta + a * r / speed - steer
    alpha_rear = beta - b * r / speed
    return (
        mu * front_load / (2.0 * cf * abs(math.tan(alpha_front))),
        mu * rear_load / (2.0 * cr * abs(math.tan(alpha_rear))),
    )


# (state [β, r, β̇, ṙ, CF, CR, μ], steer δ [rad], speed u [m/s])
JACOBIAN_CASES = {
    "small slip": ([0.002, 0.05, 0.01, 0.1, 110e3, 140e3, 1.0], 0.01, 22.0),
    "front saturated": ([-0.01, 0.3, 0.02, -0.5, 93.8e3, 114.2e3, 1.0], 0.06, 22.0),
    "both saturated, low mu": ([0.03, -0.4, -0.05, 0.8, 100e3, 120e3, 0.5], -0.05, 22.0),
    "opposite slip, slow": ([0.05, 0.5, 0.1, 0.2, 80e3, 160e3, 0.3], 0.1, 8.0),
}


@pytest.mark.parametrize("case", JACOBIAN_CASES)
def test_transition_jacobian_matches_central_differences(case: str) -> None:
    state, steer, speed = JACOBIAN_CASES[case]
    x = np.array(state)
    lambdas = dugoff_lambda(x, steer, speed)
    # keep away from the λ = 1 kink (Dugoff is C1, not C2, there)
    assert all(abs(value - 1.0) > 0.05 for value in lambdas), lambdas
    if case == "small slip":
        assert min(lambdas) > 1.0
    elif case == "front saturated":
        assert lambdas[0] < 1.0 < lambdas[1]
    else:
        assert max(lambdas) < 1.0

    observer = DugoffEKF(PAPER_CAR)
    _, F, _ = observer.transition(x, steer, speed, TIME_STEP)
    steps = 1e-6 * np.maximum(np.abs(x), [1e-3, 1e-3, 1e-3, 1e-3, 1e3, 1e3, 1e-3])
    finite_differences = np.empty((7, 7))
    for j in range(7):
        dx = np.zeros(7)
        dx[j] = steps[j]
        f_plus, _, _ = observer.transition(x + dx, steer, speed, TIME_STEP)
        f_minus, _, _ = observer.transition(x - dx, steer, speed, TIME_STEP)
        finite_differences[:, j] = (f_plus - f_minus) / (2.0 * steps[j])
    for j, name in enumerate(DugoffEKF.state_names):
        scale = float(np.abs(finite_differences[:, j]).max())
        np.testing.assert_allclose(
            F[:, j], finite_differences[:, j], rtol=1e-6, atol=1e-8 * scale, err_msg=name
        )
    if case != "small slip":
        assert F[2, 6] != 0.0 and F[3, 6] != 0.0  # μ is felt once a tyre slides


def test_reduces_to_adaptive_ekf_at_small_slip() -> None:
    """μ large, slip angles ~1e-5 rad: f, F and Qd equal the paper's filter (tan α ≈ α)."""
    dugoff = DugoffEKF(PAPER_CAR)
    adaptive = AdaptiveEKF(PAPER_CAR)
    paper_state = np.array([1e-5, 2e-4, 3e-5, -4e-5, 100e3, 150e3])
    x = np.append(paper_state, 1e3)
    steer = 3e-5
    f_dugoff, F_dugoff, Qd_dugoff = dugoff.transition(x, steer, SPEED, TIME_STEP)
    f_paper, F_paper, Qd_paper = adaptive.transition(paper_state, steer, SPEED, TIME_STEP)
    np.testing.assert_allclose(f_dugoff[:6], f_paper, rtol=0.0, atol=1e-9)
    np.testing.assert_allclose(f_dugoff[:6], f_paper, rtol=1e-8)
    assert f_dugoff[6] == 1e3
    np.testing.assert_allclose(F_dugoff[:6, :6], F_paper, rtol=1e-9, atol=1e-15)
    np.testing.assert_array_equal(F_dugoff[:6, 6], 0.0)  # no friction sensitivity
    np.testing.assert_allclose(Qd_dugoff[:6, :6], Qd_paper, rtol=1e-9, atol=1e-18)


def test_adhesion_branch_is_the_linear_model_with_tan_slip() -> None:
    """μ large, slip 2-3 deg: D1-D2 equal the paper's f3, f4 plus exactly the tan α − α terms.

    This pins the ISO sign (Fy = −C tan α) and the slip-angle definitions αF, αR.
    """
    v = PAPER_CAR
    a, b = v.cg_to_front_axle, v.cg_to_rear_axle
    beta, r, cf, cr, steer = 0.03, 0.3, 100e3, 150e3, 0.09
    x = np.array([beta, r, 0.0, 0.0, cf, cr, 100.0])
    f, _, _ = DugoffEKF(v).transition(x, steer, SPEED, TIME_STEP)
    alpha_front = beta + a * r / SPEED - steer
    alpha_rear = beta - b * r / SPEED
    assert abs(alpha_front) > math.radians(2.0) and abs(alpha_rear) > math.radians(0.5)
    beta_dot, r_dot = single_track_derivatives(beta, r, steer, SPEED, cf, cr, v)
    front_excess = -cf * (math.tan(alpha_front) - alpha_front)  # Dugoff − linear force [N]
    rear_excess = -cr * (math.tan(alpha_rear) - alpha_rear)
    assert f[2] == pytest.approx(
        beta_dot + (front_excess + rear_excess) / (v.mass * SPEED), abs=1e-12
    )
    assert f[3] == pytest.approx(
        r_dot + (a * front_excess - b * rear_excess) / v.yaw_inertia, abs=1e-12
    )


def test_positivity_guard_projects_parameters() -> None:
    settings = DugoffEKFSettings()
    observer = DugoffEKF(PAPER_CAR, settings)
    x = np.array([0.02, 0.3, 0.0, 0.0, -5e3, 1e3, -0.2])
    f, F, Qd = observer.transition(x, 0.05, SPEED, TIME_STEP)
    assert np.all(np.isfinite(f)) and np.all(np.isfinite(F)) and np.all(np.isfinite(Qd))
    assert f[4] == settings.stiffness_floor_fraction * PAPER_CAR.cornering_stiffness_front
    assert f[5] == settings.stiffness_floor_fraction * PAPER_CAR.cornering_stiffness_rear
    assert f[6] == settings.friction_coefficient_floor
    np.testing.assert_array_equal(F[4:, 4:], np.eye(3))  # covariance kept (module docstring)


def test_converges_on_linear_truth(linear_log: pd.DataFrame) -> None:
    observer = DugoffEKF(PAPER_CAR)
    run = observer.run(linear_log)
    cf, cr = run.states[-1, 4:6]
    assert run.states[0, 4] == pytest.approx(0.7 * PAPER_CAR.cornering_stiffness_front, rel=0.05)
    assert abs(cf / PAPER_CAR.cornering_stiffness_front - 1.0) < 0.10
    assert abs(cr / PAPER_CAR.cornering_stiffness_rear - 1.0) < 0.10
    assert sideslip_rmse_deg(run, linear_log) < 0.3
    assert np.all(np.isfinite(run.states)) and np.all(run.updated)


def test_estimates_friction_on_dugoff_truth() -> None:
    """Model-matched check: truth with Dugoff axles, μ = 0.6 (a_y up to ~0.63 g).

    The filter must find μ and beat the linear-tyre adaptive EKF on β.
    """
    v = PAPER_CAR
    a, b = v.cg_to_front_axle, v.cg_to_rear_axle
    loads = np.array(axle_loads())
    stiffness = np.array([v.cornering_stiffness_front, v.cornering_stiffness_rear])

    def axle_forces(sideslip: float, yaw_rate: float, steer: float) -> tuple[float, float]:
        slip = np.array([sideslip + a * yaw_rate / SPEED - steer, sideslip - b * yaw_rate / SPEED])
        front, rear = dugoff_lateral_force(slip, loads, stiffness, 0.6).force.tolist()
        return front, rear

    log = sine_log(axle_forces=axle_forces, duration=15.0, seed=2, substeps=5)
    assert np.abs(log[signal_names.LATERAL_ACCELERATION]).max() > 0.5 * GRAVITY
    dugoff = DugoffEKF(v).run(log)
    adaptive = AdaptiveEKF(v).run(log)
    assert dugoff.states[-1, 6] == pytest.approx(0.6, abs=0.05)
    assert abs(dugoff.states[-1, 5] / v.cornering_stiffness_rear - 1.0) < 0.10
    assert abs(dugoff.states[-1, 4] / v.cornering_stiffness_front - 1.0) < 0.15
    assert sideslip_rmse_deg(dugoff, log) < 0.5 * sideslip_rmse_deg(adaptive, log)


def test_registry_finds_it() -> None:
    observer_class = get_observer("dugoff-ekf")
    assert observer_class is DugoffEKF
    assert observer_class.name == "dugoff-ekf"
    assert observer_class.state_names[-1] == signal_names.FRICTION_COEFFICIENT
    assert len(observer_class.state_names) == 7


def test_from_settings_rejects_unknown_key_with_hint() -> None:
    with pytest.raises(ObserverSettingsError, match="did you mean 'friction_noise_std'"):
        DugoffEKF.from_settings(PAPER_CAR, {"friction_noise_sdt": 0.01})
    built = DugoffEKF.from_settings(
        PAPER_CAR, {"initial_friction_coefficient": 0.8, "initial_std": [1, 1, 1, 1]}
    )
    assert built.x[6] == 0.8


@pytest.mark.parametrize(
    ("settings", "message"),
    [
        ({"friction_noise_std": -0.1}, "friction_noise_std = -0.1"),
        ({"initial_friction_std": 0.0}, "initial_friction_std = 0.0"),
        ({"initial_std": [1, 1, 1]}, r"initial_std = \[1, 1, 1\]: expected a list of 4 numbers"),
        ({"friction_coefficient_floor": 1.2}, "friction_coefficient_floor = 1.2"),
        ({"stiffness_floor_fraction": 0.8}, "stiffness_floor_fraction = 0.8"),
    ],
)
def test_settings_validation_names_the_field(settings: dict, message: str) -> None:
    with pytest.raises(ObserverSettingsError, match=message):
        DugoffEKF.from_settings(PAPER_CAR, settings)


def test_low_speed_rows_do_not_produce_nan() -> None:
    n = 300
    time = np.arange(n) * TIME_STEP
    speed = np.where((time < 1.0) | (time >= 2.0), 0.5, SPEED)
    log = pd.DataFrame(
        {
            signal_names.TIME: time,
            signal_names.STEER_ANGLE: np.full(n, 0.05),
            signal_names.SPEED: speed,
            signal_names.YAW_RATE: np.full(n, 0.3),
            signal_names.LATERAL_ACCELERATION: np.full(n, 2.0),
        }
    )
    run = DugoffEKF(PAPER_CAR).run(log)
    assert np.all(np.isfinite(run.states)) and np.all(np.isfinite(run.covariances))
    np.testing.assert_array_equal(run.updated, speed >= DugoffEKF.min_speed)
    slow = speed < DugoffEKF.min_speed
    assert np.all(np.isnan(run.innovations[slow]))
    np.testing.assert_array_equal(run.states[99], run.states[0])  # held below min_speed
