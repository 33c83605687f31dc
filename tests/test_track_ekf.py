"""track-ekf (observers/estimators/track_ekf.py): its model's Jacobians, limits, gating and the
real log."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from observers.base import ObserverSettingsError
from observers.estimators.track_ekf import (
    TrackEKF,
    TrackEKFSettings,
    algebraic_axle_force,
    tanh_axle_force,
)
from observers.kernels.track import TrackState
from tests.real_log import HALF_SPLIT, STANFORD_TRACK_CAR, read_real_log, sideslip_rmse_deg
from truthsim.core import signal_names

#: a state at the limit: β 3 deg, r 0.5 rad/s, CF, CR near nominal, μ 1.4, offsets
STATE_AT_THE_LIMIT = np.array([0.05, 0.5, 65000.0, 110000.0, 1.4, 0.07, 0.0003])


def _observer(**settings) -> TrackEKF:
    return TrackEKF(STANFORD_TRACK_CAR, TrackEKFSettings(**settings))


def _finite_difference_jacobian(function, x: np.ndarray) -> np.ndarray:
    steps = 1e-6 * np.maximum(np.abs(x), 1e-3)
    columns = []
    for j, step in enumerate(steps):
        up, down = x.copy(), x.copy()
        up[j] += step
        down[j] -= step
        columns.append((function(up) - function(down)) / (2 * step))
    return np.column_stack(columns)


@pytest.mark.parametrize(
    "tyre_model, roll_gradient",
    [("algebraic", 0.0), ("tanh", 0.0), ("linear", 0.0), ("algebraic", 1.0)],
)
def test_transition_and_measurement_jacobians_match_finite_differences(tyre_model, roll_gradient):
    observer = _observer(tyre_model=tyre_model, roll_gradient_deg_per_g=roll_gradient)
    steer, speed, dt = 0.06, 25.0, 0.01
    x_next, F, _ = observer.transition(STATE_AT_THE_LIMIT, steer, speed, dt)
    numeric = _finite_difference_jacobian(
        lambda x: observer.transition(x, steer, speed, dt)[0], STATE_AT_THE_LIMIT
    )
    scale = np.abs(STATE_AT_THE_LIMIT)  # compare relative to the state's size
    np.testing.assert_allclose(F * scale, numeric * scale, rtol=1e-6, atol=1e-9)
    _, H = observer.measurement(STATE_AT_THE_LIMIT, steer, speed)
    numeric_h = _finite_difference_jacobian(
        lambda x: observer.measurement(x, steer, speed)[0], STATE_AT_THE_LIMIT
    )
    np.testing.assert_allclose(H * scale, numeric_h * scale, rtol=1e-6, atol=1e-9)


@pytest.mark.parametrize(
    "curve, limit_tolerance", [(tanh_axle_force, 1e-4), (algebraic_axle_force, 0.02)]
)
def test_axle_curves_are_linear_at_small_slip_and_saturate_at_mu_fz(curve, limit_tolerance):
    """Slope C at zero slip (the paper's linear axle), limit μ Fz: tanh(5.8) = 1 − 2e-5,
    5.8/√(1 + 5.8²) = 1 − 0.015."""
    stiffness, mu, load = 70000.0, 1.4, 4300.0
    small = curve(1e-4, stiffness, mu, load)
    assert small[0] == pytest.approx(-stiffness * 1e-4, rel=1e-6)
    assert small[1] == pytest.approx(-stiffness, rel=1e-5)  # 1 − O(s²)
    large = curve(0.5, stiffness, mu, load)
    assert large[0] == pytest.approx(-mu * load, rel=limit_tolerance)
    assert abs(large[1]) < 0.01 * stiffness  # hardly any slope left at the limit
    assert curve(-0.5, stiffness, mu, load)[0] == pytest.approx(-large[0])  # odd in α


def test_straight_driving_holds_stiffness_and_its_sigma():
    """|a_y| below the excitation band: CF, CR and their σ stay exactly at the prior
    (docs/models/observers.md:
    stiffness is unobservable on a straight)."""
    n = 3000  # 30 s at 100 Hz
    rng = np.random.default_rng(7)
    log = pd.DataFrame(
        {
            signal_names.TIME: np.arange(n) * 0.01,
            signal_names.STEER_ANGLE: rng.normal(0.0, 2e-4, n),
            signal_names.SPEED: np.full(n, 40.0),
            signal_names.YAW_RATE: rng.normal(0.0, math.radians(0.5), n),
            signal_names.LATERAL_ACCELERATION: rng.normal(0.0, 0.2, n),
        }
    )
    observer = _observer(initial_stiffness_fraction=0.7)
    run = observer.run(log)
    stiffness = slice(TrackState.STIFFNESS_FRONT, TrackState.STIFFNESS_REAR + 1)
    prior = observer.initial_state()[stiffness]
    prior_sigma = np.sqrt(np.diag(observer.initial_covariance()))[stiffness]
    np.testing.assert_array_equal(run.states[-1, stiffness], prior)
    sigma = run.standard_deviations()[-1, stiffness]
    np.testing.assert_allclose(sigma, prior_sigma, rtol=1e-9)
    assert np.degrees(np.max(np.abs(run.states[:, 0]))) < 0.3  # sideslip stays near zero


@pytest.mark.parametrize(
    "settings, message",
    [
        ({"stiffness_excitation_band": (5.0, 1.0)}, "low < high"),
        ({"tyre_model": "pacejka"}, "tyre_model = 'pacejka'"),
        ({"axle_force_noise_std": -1.0}, "axle_force_noise_std"),
        ({"friction_excitation_fraction": -0.1}, "friction_excitation_fraction"),
        ({"estimate_steer_offset": 1}, "expected true or false"),
        ({"estimate_accelerometer_offset": "maybe"}, "offset = 'maybe': expected true"),
        ({"roll_gradient_deg_per_g": "one"}, "roll_gradient_deg_per_g = 'one'"),
        ({"roll_gradient_deg_per_g": math.inf}, r"inf: expected a number in \[0, 30\] deg/g"),
        ({"initial_std": (1.0, 1.0, 1.0)}, "initial_std = .*expected 2 numbers"),
        ({"friction_coefficient_floor": 2.0}, "friction_coefficient_floor"),
    ],
)
def test_bad_settings_name_the_setting(settings, message):
    with pytest.raises(ObserverSettingsError, match=message):
        TrackEKFSettings(**settings)


#: measured β RMSE [deg] on the real log: (whole after 1 s, first half, second half) per prior
REAL_LOG_RMSE = {0.7: (0.357, 0.310, 0.399), 1.3: (0.356, 0.307, 0.399)}


@pytest.mark.parametrize("prior", sorted(REAL_LOG_RMSE))
def test_real_log_sideslip_rmse_from_either_prior(prior):
    """docs/results/real-log.md target: β RMSE ≤ 0.40 deg on the whole log with the same settings
    from 0.7 or
    1.3 × the published stiffness; settings chosen on the first half, t < 275 s (README).
    Regression to ±0.005 deg; both priors end at the same stiffness."""
    log = read_real_log()
    run = _observer(initial_stiffness_fraction=prior).run(log)
    time, truth = log[signal_names.TIME].to_numpy(), log["true_sideslip [rad]"].to_numpy()
    beta = run.states[:, 0]
    measured = (
        sideslip_rmse_deg(time, beta, truth, time[0] + 1.0, math.inf),
        sideslip_rmse_deg(time, beta, truth, time[0] + 1.0, HALF_SPLIT),
        sideslip_rmse_deg(time, beta, truth, HALF_SPLIT, math.inf),
    )
    np.testing.assert_allclose(measured, REAL_LOG_RMSE[prior], atol=0.005)
    assert measured[0] <= 0.40
    assert np.all(np.isfinite(run.states))
    final_stiffness = run.states[-1, TrackState.STIFFNESS_FRONT : TrackState.STIFFNESS_REAR + 1]
    np.testing.assert_allclose(final_stiffness, (84782.0, 128572.0), rtol=2e-3)


def test_deterministic():
    log = read_real_log().iloc[:3000]
    first = _observer().run(log)
    second = _observer().run(log)
    np.testing.assert_array_equal(first.states, second.states)
    np.testing.assert_array_equal(first.covariances, second.covariances)
