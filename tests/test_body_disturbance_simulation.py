"""The body disturbance in every 7-DOF simulation (:mod:`truthsim.pipeline.body_disturbance`):
``simulate``, suites (``body_disturbance:``), studies and batches; the replay's draw is the
same function (docs/guide/twin.md)."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import maneuvers
from truthsim.core import signal_names
from truthsim.errors import ConfigError
from truthsim.models.registry import make_truth_model
from truthsim.pipeline.batch import Run, simulate_many
from truthsim.pipeline.body_disturbance import BodyDisturbance
from truthsim.pipeline.runner import case_seeds, simulate_case
from truthsim.pipeline.simulate import SimulationSettings, simulate
from truthsim.pipeline.suite import checked_body_disturbance, suite_from_mapping
from truthsim.study.design import load_study, study_from_mapping
from truthsim.twin.replay import body_disturbance_of
from truthsim.twin.residual_models import LinearAxles
from truthsim.vehicle import load_vehicle

VEHICLE = load_vehicle("paper-sedan")
DISTURBANCE = BodyDisturbance(
    lateral_force_std_n=400.0, lateral_force_time_s=1.2,
    yaw_moment_std_n_m=300.0, yaw_moment_time_s=0.5,
)  # fmt: skip
MAPPING = {"lateral_force_std_n": 400.0, "lateral_force_time_s": 1.2,
           "yaw_moment_std_n_m": 300.0, "yaw_moment_time_s": 0.5}  # fmt: skip
#: the fingerprint of the shipped regimes-stanford study (its design and the shipped twin's
#: vehicle file, recalibrated with the steer reading's braking offset, the rear tyres'
#: longitudinal slip stiffness and the truth's yaw inertia); the body disturbance
#: option must leave it as it is (a study store's earlier runs resume unchanged)
REGIMES_STANFORD_FINGERPRINT = "8878a2553d466d64"


def _step(duration_s: float = 2.0, angle_deg: float = 20.0) -> maneuvers.Maneuver:
    return maneuvers.from_spec(
        {"type": "step-steer", "speed_kph": 72, "steering_wheel_angle_deg": angle_deg,
         "duration_s": duration_s},
        wheelbase=VEHICLE.wheelbase, steering_ratio=VEHICLE.steering_ratio,
    )  # fmt: skip


def _run(settings: SimulationSettings, maneuver: maneuvers.Maneuver | None = None) -> pd.DataFrame:
    model = make_truth_model("two-track-7dof", VEHICLE)
    return simulate(model, maneuver or _step(), VEHICLE.steering_ratio, settings)


def test_the_simulation_draws_what_the_replay_draws_for_the_same_seed() -> None:
    """A simulation of integer seed s draws the replay's processes of seed s: the vehicle
    file's replay_* fields with the same four values give bitwise the same F_d and M_d."""
    time = np.arange(500) * 0.01
    two_track = dataclasses.replace(
        VEHICLE.require_two_track(),
        replay_lateral_force_disturbance_std_n=400.0, replay_lateral_force_disturbance_time_s=1.2,
        replay_yaw_moment_disturbance_std_n_m=300.0, replay_yaw_moment_disturbance_time_s=0.5,
    )  # fmt: skip
    twin = dataclasses.replace(VEHICLE, two_track=two_track)
    assert BodyDisturbance.of_vehicle(twin) == DISTURBANCE
    for drawn, replayed in zip(DISTURBANCE.draw(time, 7), body_disturbance_of(twin, time, 7),
                               strict=True):  # fmt: skip
        np.testing.assert_array_equal(drawn, replayed)


def test_a_nearly_constant_disturbance_gives_the_steady_yaw_response_in_simulate() -> None:
    """Straight ahead at 20 m/s with correlation times of 1e12 s (F_d, M_d constant at their
    first draw to 1e-4 of σ), after 4 s: the yaw rate is the linear single-track's
    r = u (F_d K / M + M_d (C_f + C_r) / (L C_f C_r)) / (L + K u²) (the closed form of
    tests/test_body_disturbance.py, within 5 %); without the disturbance it stays near 0."""
    constant = BodyDisturbance(400.0, 1e12, 300.0, 1e12)
    settings = SimulationSettings(steer_noise_std=0.0, seed=9, body_disturbance=constant)
    truth = _run(settings, _step(duration_s=4.0, angle_deg=0.0))
    force, moment = constant.draw(truth[signal_names.TIME].to_numpy(), 9)
    assert np.ptp(force) < 1e-4 * 400.0 and np.ptp(moment) < 1e-4 * 300.0
    axles = LinearAxles.of(make_truth_model("two-track-7dof", VEHICLE))
    k, length, speed = axles.understeer_gradient, axles.wheelbase, 20.0
    linear = speed * (
        force[0] * k / VEHICLE.mass
        + moment[0] * (axles.front + axles.rear) / (length * axles.front * axles.rear)
    ) / (length + k * speed**2)
    yaw_rate = truth[signal_names.YAW_RATE].to_numpy()
    assert yaw_rate[-1] == pytest.approx(linear, rel=0.05)
    assert abs(linear) > 2e-3  # rad/s: 0.15 deg/s
    undisturbed = _run(dataclasses.replace(settings, body_disturbance=None),
                       _step(duration_s=4.0, angle_deg=0.0))  # fmt: skip
    assert abs(undisturbed[signal_names.YAW_RATE].to_numpy()[-1]) < 0.05 * abs(linear)


def test_the_disturbed_run_is_reproducible_and_leaves_the_other_streams_alone() -> None:
    """Same seed, same truth (bitwise); another seed, another truth; the steer noise (the
    truth's steer angle) is the undisturbed run's, and the sensor noise on the truth too."""
    settings = SimulationSettings(seed=(3, 11, 0), body_disturbance=DISTURBANCE)
    first, again = _run(settings), _run(settings)
    pd.testing.assert_frame_equal(first, again, check_exact=True)
    other = _run(dataclasses.replace(settings, seed=(4, 11, 0)))
    assert not np.allclose(first[signal_names.YAW_RATE], other[signal_names.YAW_RATE])
    plain = _run(dataclasses.replace(settings, body_disturbance=None))
    np.testing.assert_array_equal(first[signal_names.STEER_ANGLE], plain[signal_names.STEER_ANGLE])
    assert np.max(np.abs(first[signal_names.YAW_RATE] - plain[signal_names.YAW_RATE])) > 1e-3
    from truthsim.pipeline.sensors import measure, sensor_settings_for

    sensors = sensor_settings_for(VEHICLE)
    noise = [measure(truth, sensors, seed=(3, 11, 1))[signal_names.YAW_RATE]
             - truth[signal_names.YAW_RATE] for truth in (first, plain)]  # fmt: skip
    np.testing.assert_allclose(noise[0], noise[1], atol=1e-12)


def test_off_is_the_undisturbed_run_bitwise() -> None:
    """A disturbance of σ = 0 (drawn: zeros, held, passed to the truth) gives bitwise the run
    without one, single and batched; a batch of one disturbed run is the single run."""
    plain = _run(SimulationSettings(seed=2))
    zero = _run(SimulationSettings(seed=2, body_disturbance=BodyDisturbance()))
    pd.testing.assert_frame_equal(plain, zero, check_exact=True)
    model = make_truth_model("two-track-7dof", VEHICLE)
    (batched,) = simulate_many(
        model, [Run(_step(), SimulationSettings(seed=2, body_disturbance=BodyDisturbance()))],
        VEHICLE.steering_ratio,
    )  # fmt: skip
    pd.testing.assert_frame_equal(plain, batched, check_exact=True)
    disturbed = SimulationSettings(seed=2, body_disturbance=DISTURBANCE)
    (one,) = simulate_many(model, [Run(_step(), disturbed)], VEHICLE.steering_ratio)
    pd.testing.assert_frame_equal(_run(disturbed), one, check_exact=True)
    assert checked_body_disturbance(None) is None
    assert checked_body_disturbance({"yaw_moment_time_s": 1.0}) is None  # both σ 0: off


def test_a_batch_of_disturbed_runs_agrees_with_their_single_runs() -> None:
    """Two disturbed seeds in one batch: each within the integration tolerance of its
    single run (the batch's shared step sequence, truthsim.pipeline.batch)."""
    model = make_truth_model("two-track-7dof", VEHICLE)
    settings = [SimulationSettings(seed=s, body_disturbance=DISTURBANCE) for s in (1, 2)]
    batch = simulate_many(model, [Run(_step(), s) for s in settings], VEHICLE.steering_ratio)
    for truth, run_settings in zip(batch, settings, strict=True):
        single = _run(run_settings)
        np.testing.assert_allclose(truth[signal_names.YAW_RATE], single[signal_names.YAW_RATE],
                                   atol=1e-6)  # fmt: skip


@pytest.mark.parametrize(
    ("data", "message"),
    [
        ({"lateral_force_std_n": -1.0},
         "body_disturbance.lateral_force_std_n = -1.0: expected a number >= 0 [N]"),
        ({"yaw_moment_std_n_m": 300.0},
         "body_disturbance.yaw_moment_time_s = 0.0: expected a correlation time > 0 s with "
         "yaw_moment_std_n_m > 0"),
        ({"lateral_force_std_n": 300.0, "lateral_force_time_s": "1 s"},
         "body_disturbance.lateral_force_time_s = '1 s': expected a number >= 0 [s]"),
        ({"yaw_moment_time": 1.0},
         "unknown key 'yaw_moment_time' in body_disturbance (did you mean 'yaw_moment_time_s'?)"),
        ([400.0, 1.2], "body_disturbance must be a mapping, got list"),
    ],
)  # fmt: skip
def test_bad_values_are_one_line_errors_naming_the_field(data: object, message: str) -> None:
    with pytest.raises(ConfigError) as error:
        checked_body_disturbance(data)
    assert str(error.value).startswith(message)
    assert "\n" not in str(error.value)


def test_a_linear_truth_refuses_it_in_simulate_a_suite_and_a_study() -> None:
    model = make_truth_model("linear-single-track", VEHICLE)
    with pytest.raises(ConfigError, match="truth model 'linear-single-track' has no body"):
        simulate(model, _step(), VEHICLE.steering_ratio,
                 SimulationSettings(body_disturbance=DISTURBANCE))  # fmt: skip
    suite = {"vehicle": "paper-sedan", "truth": "linear-single-track", "seeds": [1],
             "observers": ["fixed-ekf"], "body_disturbance": MAPPING,
             "cases": [{"name": "step", "maneuver": {"type": "step-steer"}}]}  # fmt: skip
    with pytest.raises(ConfigError, match=r"^case step: body_disturbance: truth model "):
        suite_from_mapping(suite, Path("s.yaml"))
    study = {"truth": "linear-single-track", "vehicle": "paper-sedan",
             "maneuver": {"type": "step-steer"}, "observers": ["fixed-ekf"],
             "factors": {"speed_kph": [60]}, "body_disturbance": MAPPING}  # fmt: skip
    with pytest.raises(ConfigError, match=r"^the study: body_disturbance: truth model "):
        study_from_mapping(study)


def test_a_suite_case_runs_with_the_suites_disturbance() -> None:
    """A suite's body_disturbance reaches its cases' truth: simulate_case equals simulate
    with the case's truth seed and the disturbance."""
    spec = {"type": "step-steer", "speed_kph": 72, "steering_wheel_angle_deg": 20,
            "duration_s": 2.0}  # fmt: skip
    suite = suite_from_mapping(
        {"vehicle": "paper-sedan", "truth": "two-track-7dof", "seeds": [1],
         "observers": ["fixed-ekf"], "body_disturbance": MAPPING,
         "cases": [{"name": "step", "maneuver": spec}]}, Path("s.yaml"),
    )  # fmt: skip
    assert suite.body_disturbance == DISTURBANCE
    case = suite.cases[0]
    seed = case_seeds(1, case.name)[0]
    _, _, result = simulate_case(suite, case, VEHICLE, seed)
    expected = _run(SimulationSettings(steer_noise_std=suite.steer_noise_std, seed=seed,
                                       body_disturbance=DISTURBANCE))  # fmt: skip
    pd.testing.assert_frame_equal(result.truth, expected, check_exact=True)


def test_the_shipped_disturbed_study_loads_and_the_undisturbed_one_is_unchanged() -> None:
    disturbed = load_study("regimes-stanford-disturbed")
    plain = load_study("regimes-stanford")
    assert disturbed.body_disturbance == BodyDisturbance(393.35256, 0.35677, 273.62274, 0.66588)
    assert plain.body_disturbance is None
    assert plain.fingerprint() == REGIMES_STANFORD_FINGERPRINT
    assert disturbed.points() == plain.points()
    undisturbed = dataclasses.replace(
        disturbed, name=plain.name, description=plain.description, body_disturbance=None
    )
    assert undisturbed.fingerprint() == plain.fingerprint()
    from truthsim.study.report_files import _body_disturbance_sentence

    assert _body_disturbance_sentence(plain) == ""  # study.md as before
    assert "lateral force σ 393.353 N, τ 0.35677 s" in _body_disturbance_sentence(disturbed)


def test_the_api_takes_the_suite_mapping() -> None:
    """truthsim.simulate(..., body_disturbance=MAPPING) is the pipeline's run with that
    disturbance; a bad mapping is a one-line error naming the function."""
    import truthsim

    spec = {"speed_kph": 72, "steering_wheel_angle_deg": 20, "duration_s": 2.0}
    truth = truthsim.simulate("step-steer", truth="two-track-7dof", seed=4,
                              body_disturbance=MAPPING, **spec)  # fmt: skip
    expected = _run(SimulationSettings(seed=4, body_disturbance=DISTURBANCE))
    pd.testing.assert_frame_equal(truth, expected, check_exact=True)
    with pytest.raises(ConfigError, match=r"^simulate: body_disturbance\.yaw_moment_time_s = 0"):
        truthsim.simulate("step-steer", truth="two-track-7dof",
                          body_disturbance={"yaw_moment_std_n_m": 1.0}, **spec)  # fmt: skip
