"""Shared fixtures: the paper vehicle and short simulated logs."""

from __future__ import annotations

import os

# pytest-xdist runs one test process per core; a thread pool inside each of them (OpenMP in
# scikit-learn's gradient boosting, OpenBLAS in numpy) would put several busy threads on every
# core. Measured on the 2-core machine: the learned observer's training fixture took 9.8 s with
# the default threads and 2.1 s with one. Set before numpy or scikit-learn is first imported.
for _threads in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_threads, "1")

import math  # noqa: E402
from pathlib import Path  # noqa: E402

import pytest  # noqa: E402

import truthsim  # noqa: E402
from maneuvers.base import Maneuver, VehiclePose  # noqa: E402
from observers.logs.tables import with_truth  # noqa: E402
from observers.model import SingleTrackParameters  # noqa: E402

PAPER_VEHICLE = SingleTrackParameters(
    mass=1400.0,
    yaw_inertia=1400.0 * 1.22 * 1.04,
    cg_to_front_axle=1.22,
    cg_to_rear_axle=1.04,
    cornering_stiffness_front=117240.0,
    cornering_stiffness_rear=142720.0,
)


class SineSteer(Maneuver):
    """The paper's sine passing manoeuvre, written out here so tests depend on no factory."""

    kind = "test-sine"

    def __init__(self, speed: float = 80 / 3.6, duration: float = 10.0) -> None:
        self._speed, self._duration = speed, duration

    @property
    def duration(self) -> float:
        return self._duration

    @property
    def initial_speed(self) -> float:
        return self._speed

    def target_speed(self, time: float) -> float:
        return self._speed

    def steering_wheel_angle(self, pose: VehiclePose) -> float:
        return math.radians(60.0) * math.sin(2 * math.pi * self._speed / 33.0 * pose.time)


@pytest.fixture
def paper_vehicle() -> SingleTrackParameters:
    return PAPER_VEHICLE


@pytest.fixture(scope="module")
def clean_log(tmp_path_factory) -> Path:
    """A simulated sine-passing log at 80 km/h (linear truth, 10 s, 100 Hz) with its truth."""
    truth = truthsim.simulate("sine-passing", speed_kph=80, seed=1)
    log = with_truth(truthsim.measure(truth, seed=1), truth)
    path = tmp_path_factory.mktemp("clean") / "log.csv"
    log.to_csv(path, index=False)
    return path
