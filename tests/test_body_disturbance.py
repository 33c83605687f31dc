"""The twin's unmodelled body disturbance (docs/guide/twin.md, "--body-disturbance"): a lateral
force F_d at the CG and a yaw moment M_d in the 7-DOF body equations
(:func:`truthsim.models.two_track_equations.body_rates`), drawn as two Gauss-Markov processes
in a replay (:func:`truthsim.twin.replay.body_disturbance_of`) and estimated from the
calibration residuals (:func:`truthsim.twin.residual_models.body_disturbance_estimate`)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from truthsim.core import signal_names
from truthsim.errors import ConfigError
from truthsim.models.base import ControlInput
from truthsim.models.two_track import TwoTrackModel
from truthsim.pipeline.body_disturbance import BODY_DISTURBANCE_STREAM
from truthsim.pipeline.held_control import HeldControlIntegrator
from truthsim.pipeline.sensors import gauss_markov
from truthsim.twin.calibrate import Twin
from truthsim.twin.replay import body_disturbance_of, sensor_errors_of
from truthsim.twin.residual_models import (
    LinearAxles,
    body_disturbance_estimate,
    body_disturbance_series,
)
from truthsim.vehicle import load_vehicle, vehicle_from_mapping

from .replay_inputs import constant_speed_inputs

VEHICLE = load_vehicle("paper-sedan")
FORCE = 300.0  # F_d [N]
MOMENT = 400.0  # M_d [N m]


def _with_disturbance(**fields: float):
    two_track = dataclasses.replace(VEHICLE.require_two_track(), **fields)
    return dataclasses.replace(VEHICLE, two_track=two_track)


def _cornering_state(model: TwoTrackModel) -> np.ndarray:
    state = model.initial_state(20.0)
    state[1], state[2], state[12] = -0.3, 0.25, 5.0  # v_y [m/s], r [rad/s], a_y,load [m/s^2]
    return state


def test_the_disturbance_adds_f_over_m_and_m_over_iz_both_ways() -> None:
    """At a cornering state the disturbance adds exactly F_d / M to v̇_y and to the truth's
    a_y, and M_d / I_z to ṙ, in the compiled right-hand side and in the numpy one, and
    nothing else (the loads follow a_y through their lag state, not instantly)."""
    model = TwoTrackModel(VEHICLE)
    state = _cornering_state(model)
    plain = ControlInput(0.03, 20.0)
    disturbed = ControlInput(0.03, 20.0, lateral_force_disturbance=FORCE,
                             yaw_moment_disturbance=MOMENT)  # fmt: skip
    expected = np.zeros(state.size)
    expected[1] = FORCE / VEHICLE.mass
    expected[2] = MOMENT / VEHICLE.yaw_inertia
    expected[12] = FORCE / VEHICLE.mass / model.load_transfer_time_constant
    for rates in (model.derivatives, model.reference_derivatives):
        change = rates(0.0, state, disturbed) - rates(0.0, state, plain)
        np.testing.assert_allclose(change, expected, rtol=1e-9, atol=1e-9)
    compiled = model.derivatives(0.0, state, disturbed)
    reference = model.reference_derivatives(0.0, state, disturbed)
    np.testing.assert_allclose(compiled, reference, rtol=1e-12, atol=1e-9)
    frame = model.truth(np.zeros(1), state[None, :], np.array([0.03]), np.array([20.0]),
                        body_disturbance=(np.array([FORCE]), np.array([MOMENT])))  # fmt: skip
    plain_frame = model.truth(np.zeros(1), state[None, :], np.array([0.03]), np.array([20.0]))
    column = signal_names.LATERAL_ACCELERATION
    change = frame[column].iloc[0] - plain_frame[column].iloc[0]
    assert change == pytest.approx(FORCE / VEHICLE.mass, rel=1e-9)


def test_steady_state_balances_the_forces_and_matches_the_linear_gain() -> None:
    """Straight ahead at 20 m/s with a constant F_d = 300 N and M_d = 400 N m, after 4 s:
    Σ F_y,i + F_d = M u r and Σ M_z,i + M_d = 0 (the body equations at v̇_y = ṙ = 0, to
    0.5 N and 0.5 N m), and the yaw rate is the linear single-track's
    r = u (F_d K / M + M_d (C_f + C_r) / (L C_f C_r)) / (L + K u²) (the gain behind
    body_disturbance_series; within 5 %: the tyre files' ply-steer shifts, module docstring
    of two_track)."""
    model = TwoTrackModel(VEHICLE)
    speed = 20.0
    state = model.initial_state(speed)
    control = ControlInput(0.0, speed, lateral_force_disturbance=FORCE,
                           yaw_moment_disturbance=MOMENT)  # fmt: skip
    state = HeldControlIntegrator(model.derivatives, model.solver, model.name).advance(
        0.0, state, control, 4.0)  # fmt: skip
    _, wheels = model._rates(state, 0.0, speed, lateral_force_disturbance=FORCE,
                             yaw_moment_disturbance=MOMENT)  # fmt: skip
    vx, r = state[0], state[2]
    wheel_x = np.array([VEHICLE.cg_to_front_axle] * 2 + [-VEHICLE.cg_to_rear_axle] * 2)
    front_track, rear_track = VEHICLE.two_track.track_front, VEHICLE.two_track.track_rear
    wheel_y = 0.5 * np.array([front_track, -front_track, rear_track, -rear_track])
    tyre_lateral = float(np.sum(wheels.body_force_y))
    tyre_moment = float(np.sum(wheel_x * wheels.body_force_y - wheel_y * wheels.body_force_x))
    assert tyre_lateral + FORCE == pytest.approx(VEHICLE.mass * vx * r, abs=0.5)
    assert tyre_moment + MOMENT == pytest.approx(0.0, abs=0.5)
    axles = LinearAxles.of(Twin(VEHICLE, sensor_errors_of(VEHICLE)).model())
    k, length = axles.understeer_gradient, axles.wheelbase
    linear = speed * (
        FORCE * k / VEHICLE.mass
        + MOMENT * (axles.front + axles.rear) / (length * axles.front * axles.rear)
    ) / (length + k * speed**2)
    assert r == pytest.approx(linear, rel=0.05)


def test_the_draw_is_seeded_gauss_markov_with_its_std_and_time_and_off_by_default() -> None:
    """None without a disturbance; with one, the two processes from the Generator
    (seed, 4), the force's draws first, and on a long draw (2000 s) each has its σ (within
    5 %) and its correlation time from the lag-one autocorrelation, τ = −Δt / ln ρ(Δt)
    (within 5 %); the two are uncorrelated (|ρ| < 0.05)."""
    time = np.arange(200_000) * 0.01
    assert body_disturbance_of(VEHICLE, time, 1) is None
    vehicle = _with_disturbance(
        replay_lateral_force_disturbance_std_n=400.0, replay_lateral_force_disturbance_time_s=1.2,
        replay_yaw_moment_disturbance_std_n_m=300.0, replay_yaw_moment_disturbance_time_s=0.5,
    )  # fmt: skip
    force, moment = body_disturbance_of(vehicle, time, 7)
    rng = np.random.default_rng((7, BODY_DISTURBANCE_STREAM))
    force_draws = rng.standard_normal(time.size)
    np.testing.assert_array_equal(force, gauss_markov(time, 400.0, 1.2, force_draws))
    for process, std, tau in ((force, 400.0, 1.2), (moment, 300.0, 0.5)):
        assert np.std(process) == pytest.approx(std, rel=0.05)
        lag_one = np.corrcoef(process[:-1], process[1:])[0, 1]
        assert -0.01 / math.log(lag_one) == pytest.approx(tau, rel=0.05)
    assert abs(np.corrcoef(force, moment)[0, 1]) < 0.05


def test_the_series_inverts_the_steady_yaw_gain_and_the_kinematic_a_y() -> None:
    """The closed forms: a yaw-rate residual e_r and an a_y residual e_a = u e_r + F / M
    give back M_e = e_r L C_f C_r (L + K u²) / (u (C_f + C_r)) and F_e = F; NaN at 5 m/s."""
    axles = LinearAxles(mass=1500.0, cg_to_front_axle=1.2, cg_to_rear_axle=1.5,
                        front=80_000.0, rear=100_000.0)  # fmt: skip
    speed = np.array([25.0, 10.0, 5.0])
    moment = np.array([400.0, -250.0, 100.0])
    force = np.array([200.0, 50.0, 10.0])
    k = 1500.0 * (1.5 / 80_000.0 - 1.2 / 100_000.0) / 2.7
    yaw_rate = moment * speed * 180_000.0 / (2.7 * 80_000.0 * 100_000.0 * (2.7 + k * speed**2))
    lateral_acceleration = speed * yaw_rate + force / 1500.0
    got_force, got_moment = body_disturbance_series(axles, speed, yaw_rate, lateral_acceleration)
    np.testing.assert_allclose(got_moment[:2], moment[:2], rtol=1e-12)
    np.testing.assert_allclose(got_force[:2], force[:2], rtol=1e-9)
    assert np.isnan(got_force[2]) and np.isnan(got_moment[2])


def test_the_estimate_recovers_sigma_and_tau_from_a_synthetic_residual() -> None:
    """Residuals that are the linear single-track's quasi-static response to a Gauss-Markov
    moment (σ 350 N m, τ 1 s) plus a Gauss-Markov force's direct share F / M of a_y
    (σ 400 N, τ 1.5 s) at 25 m/s on the paper sedan: the estimate recovers each σ and τ
    within 10 % (the 0.21 s moving average takes a few % off σ)."""
    twin = Twin(VEHICLE, sensor_errors_of(VEHICLE))
    axles = LinearAxles.of(twin.model())
    n, speed = 60_000, 25.0
    time = np.arange(n) * 0.01
    moment = gauss_markov(time, 350.0, 1.0, np.random.default_rng(5).standard_normal(n))
    force = gauss_markov(time, 400.0, 1.5, np.random.default_rng(6).standard_normal(n))
    length, k = axles.wheelbase, axles.understeer_gradient
    yaw_rate = moment * speed * (axles.front + axles.rear) / (
        length * axles.front * axles.rear * (length + k * speed**2))  # fmt: skip
    lateral_acceleration = speed * yaw_rate + force / VEHICLE.mass
    inputs = constant_speed_inputs(time, speed)
    (force_std, force_tau), (moment_std, moment_tau) = body_disturbance_estimate(
        twin.model(), inputs, yaw_rate, lateral_acceleration)  # fmt: skip
    assert force_std == pytest.approx(400.0, rel=0.1)
    assert force_tau == pytest.approx(1.5, rel=0.1)
    assert moment_std == pytest.approx(350.0, rel=0.1)
    assert moment_tau == pytest.approx(1.0, rel=0.1)


@pytest.mark.parametrize(
    ("fields", "message"),
    [
        ({"replay_lateral_force_disturbance_std_n": -1.0},
         "two_track.replay_lateral_force_disturbance_std_n = -1.0: expected a number >= 0"),
        ({"replay_yaw_moment_disturbance_std_n_m": 300.0},
         "two_track.replay_yaw_moment_disturbance_time_s = 0.0: expected a correlation time > 0 "
         "s with replay_yaw_moment_disturbance_std_n_m > 0"),
        ({"replay_lateral_force_disturbance_std_n": 300.0,
          "replay_lateral_force_disturbance_time_s": "1 s"},
         "two_track.replay_lateral_force_disturbance_time_s = '1 s': expected a number"),
        ({"replay_yaw_moment_disturbance_time_s": math.inf},
         "two_track.replay_yaw_moment_disturbance_time_s = inf"),
    ],
)  # fmt: skip
def test_the_vehicle_file_checks_the_disturbance_fields(fields: dict, message: str) -> None:
    data = dataclasses.asdict(VEHICLE)
    data.pop("sources")
    two_track = data["two_track"]
    two_track.update({key: str(two_track[key]) for key in ("tyre_front", "tyre_rear")})
    two_track.update(fields)
    with pytest.raises(ConfigError, match=message.replace("(", r"\(")):
        vehicle_from_mapping(data)


def test_linear_axles_refuse_a_non_positive_stiffness() -> None:
    with pytest.raises(ConfigError, match="front = 0.0: expected"):
        LinearAxles(mass=1500.0, cg_to_front_axle=1.2, cg_to_rear_axle=1.5, front=0.0,
                    rear=100_000.0)  # fmt: skip
