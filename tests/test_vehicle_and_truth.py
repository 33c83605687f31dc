"""Vehicle parameters, the linear truths, sensors and the simulation loop."""

from __future__ import annotations

import math

import numpy as np
import pytest

from observers.model import steady_state_yaw_rate_gain
from tests.conftest import PAPER_VEHICLE, SineSteer
from truthsim.core.signal_names import (
    LATERAL_ACCELERATION,
    LOG_COLUMNS,
    SIDESLIP,
    SIDESLIP_RATE,
    SPEED,
    YAW_RATE,
)
from truthsim.errors import ConfigError, SimulationError
from truthsim.models.base import SolverSettings
from truthsim.models.single_track import DiscreteLinearSingleTrack, LinearSingleTrack
from truthsim.pipeline.sensors import SensorSettings, measure
from truthsim.pipeline.simulate import SimulationSettings, simulate
from truthsim.vehicle import load_vehicle, vehicle_from_file

PAPER_YAML = """\
name: test-car
mass: 1400.0
yaw_inertia: 1776.32
cg_to_front_axle: 1.22
cg_to_rear_axle: 1.04
cornering_stiffness_front: 117240.0
cornering_stiffness_rear: 142720.0
steering_ratio: 20.0
"""


def test_builtin_paper_sedan_has_table_1_values():
    vehicle = load_vehicle("paper-sedan")
    assert (vehicle.mass, vehicle.cg_to_front_axle, vehicle.cg_to_rear_axle) == (1400, 1.22, 1.04)
    assert vehicle.yaw_inertia == pytest.approx(1400 * 1.22 * 1.04, rel=1e-12)
    assert (vehicle.cornering_stiffness_front, vehicle.cornering_stiffness_rear) == (
        117240,
        142720,
    )
    assert vehicle.steering_ratio == 20
    assert sum(vehicle.static_axle_loads()) == pytest.approx(1400 * 9.81, rel=1e-12)
    assert vehicle.two_track is not None and vehicle.two_track.tyre_front.is_file()
    assert "cg_height" in vehicle.sources


@pytest.mark.parametrize(
    "edit, message",
    [
        (lambda s: s + "masss: 3\n", r"unknown key vehicle.masss \(did you mean 'mass'\?\)"),
        (lambda s: s.replace("yaw_inertia: 1776.32\n", ""), "missing key vehicle.yaw_inertia"),
        (
            lambda s: s.replace("mass: 1400.0", "mass: -1400.0"),
            "mass = -1400.0: expected a positive",
        ),
        (lambda s: s.replace("cg_to_rear_axle: 1.04", "cg_to_rear_axle: 0"), "cg_to_rear_axle = 0"),
        (lambda s: s.replace("yaw_inertia: 1776.32", "yaw_inertia: big"), "yaw_inertia = 'big'"),
        (lambda s: s + "two_track: {cg_height: 0.5}\n", "missing key two_track.track_front"),
    ],
)
def test_bad_vehicle_files_name_the_field_and_the_file(tmp_path, edit, message):
    path = tmp_path / "car.yaml"
    path.write_text(edit(PAPER_YAML))
    with pytest.raises(ConfigError, match=message) as info:
        vehicle_from_file(path)
    assert str(path) in str(info.value)


def test_unknown_vehicle_name_lists_builtins():
    with pytest.raises(ConfigError, match="did you mean 'paper-sedan'"):
        load_vehicle("paper-sedna")


@pytest.mark.parametrize("speed_kph", [40.0, 80.0, 120.0])
def test_linear_truth_steady_state_yaw_gain(speed_kph):
    """r/δ → u/(L + K u²) (Gillespie Eq. 6-15) for a held steer, no process noise."""
    from maneuvers.base import Maneuver

    speed = speed_kph / 3.6
    steer = math.radians(1.0)

    class HeldSteer(Maneuver):
        duration, initial_speed, kind = 6.0, speed, "held"

        def target_speed(self, time):
            return speed

        def steering_wheel_angle(self, pose):
            return 20.0 * steer

    truth = simulate(
        LinearSingleTrack(PAPER_VEHICLE), HeldSteer(), 20.0, SimulationSettings(steer_noise_std=0)
    )
    gain = truth[YAW_RATE].iloc[-1] / steer
    expected = steady_state_yaw_rate_gain(speed, PAPER_VEHICLE)
    assert gain == pytest.approx(expected, rel=1e-6)
    # and a_y = u r at steady state
    assert truth[LATERAL_ACCELERATION].iloc[-1] == pytest.approx(
        speed * truth[YAW_RATE].iloc[-1], rel=1e-6
    )


def test_discrete_truth_is_the_observers_euler_model():
    truth = simulate(DiscreteLinearSingleTrack(PAPER_VEHICLE), SineSteer(duration=1.0), 20.0)
    beta, rate = (
        truth[SIDESLIP].to_numpy(),
        truth[SIDESLIP_RATE].to_numpy(),
    )
    np.testing.assert_allclose(beta[1:], beta[:-1] + 0.01 * rate[:-1], rtol=0, atol=1e-15)
    np.testing.assert_allclose(
        truth[LATERAL_ACCELERATION], truth[SPEED] * (rate + truth[YAW_RATE]),
        rtol=1e-12,
    )  # fmt: skip


def test_continuous_and_discrete_truths_differ_by_the_euler_error():
    """The known floor (docs/models/observers.md): about 0.1 deg of β between the two on the sine
    manoeuvre."""
    settings = SimulationSettings(steer_noise_std=0.0)
    continuous = simulate(LinearSingleTrack(PAPER_VEHICLE), SineSteer(), 20.0, settings)
    discrete = simulate(DiscreteLinearSingleTrack(PAPER_VEHICLE), SineSteer(), 20.0, settings)
    difference = np.degrees(
        np.max(np.abs(continuous[SIDESLIP] - discrete[SIDESLIP]))
    )
    assert 0.03 < difference < 0.3


def test_same_seed_same_truth_and_sensors_other_seed_differs():
    def run(seed):
        truth = simulate(
            LinearSingleTrack(PAPER_VEHICLE), SineSteer(duration=2.0), 20.0,
            SimulationSettings(seed=seed),
        )  # fmt: skip
        return truth, measure(truth, SensorSettings(), seed=seed)

    (t1, l1), (t2, l2), (_, l3) = run(7), run(7), run(8)
    assert t1.equals(t2) and l1.equals(l2)
    assert not np.array_equal(l1[YAW_RATE], l3[YAW_RATE])


def test_sensor_noise_has_the_requested_statistics():
    truth = simulate(LinearSingleTrack(PAPER_VEHICLE), SineSteer(duration=25.0), 20.0)
    settings = SensorSettings(gyro_bias=math.radians(0.5))
    log = measure(truth, settings, seed=11)
    gyro_error = log[YAW_RATE] - truth[YAW_RATE]
    assert math.degrees(gyro_error.mean()) == pytest.approx(0.5, abs=0.05)
    assert math.degrees(gyro_error.std()) == pytest.approx(1.0, rel=0.05)
    acc_error = log[LATERAL_ACCELERATION] - truth[LATERAL_ACCELERATION]
    assert acc_error.std() == pytest.approx(0.5, rel=0.05)
    assert list(log.columns) == list(LOG_COLUMNS)


def test_solver_failure_surfaces_with_the_solver_message():
    class Failing(LinearSingleTrack):
        solver = SolverSettings(method="RK45", rtol=1e-8, atol=1e-10)

        def derivatives(self, time, state, control):
            if time > 0.05:
                return np.full(state.size, np.nan)
            return super().derivatives(time, state, control)

    with pytest.raises(SimulationError, match=r"RK45 failed between t = 0.05"):
        simulate(Failing(PAPER_VEHICLE), SineSteer(duration=1.0), 20.0)


def test_implicit_solver_failure_is_a_simulation_error_too():
    class Failing(LinearSingleTrack):
        solver = SolverSettings(method="BDF", rtol=1e-6, atol=1e-9)

        def derivatives(self, time, state, control):
            return np.full(state.size, np.nan)

    with pytest.raises(SimulationError, match=r"solve_ivp \(BDF\)"):
        simulate(Failing(PAPER_VEHICLE), SineSteer(duration=1.0), 20.0)


@pytest.mark.parametrize(
    "kwargs, message",
    [({"method": "Euler"}, "solver method = 'Euler'"), ({"max_step": 0.0}, "max_step = 0.0")],
)
def test_bad_solver_settings_are_rejected(kwargs, message):
    with pytest.raises(ConfigError, match=message):
        SolverSettings(**kwargs)
