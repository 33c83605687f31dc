"""Cost of one ``adaptive-ekf`` step against filterpy's ExtendedKalmanFilter, same run.

Both filters run the same model (the paper's Euler transition, Jacobian and Qd from
``AdaptiveEKF.transition``, the same h, H and R) on the same simulated log (sine passing,
80 km/h, 10 s, 1001 samples), started from the same prior; filterpy does its own predict
(``F P Fᵀ + Q``) and Joseph-form update. The estimates are checked to agree (so the two
really run the same filter), then each filter is timed ``--repeats`` times, interleaved, and
the fastest pass of each is kept. The result is a ratio, filterpy µs/step over ours, which is
stable across machines where absolute times are not. Target: ratio > 1 (faster than filterpy).

    pip install '.[bench]' && python benchmarks/observer_step.py

Exits with status 1 when the target is missed.
"""

from __future__ import annotations

import argparse
import math
import sys
import time

import numpy as np
from filterpy.kalman import ExtendedKalmanFilter

from observers import log as cols
from observers.adaptive_ekf import AdaptiveEKF
from truthsim.models.single_track import LinearSingleTrack
from truthsim.pipeline.runner import build_maneuver
from truthsim.pipeline.sensors import SensorSettings, measure
from truthsim.pipeline.simulate import SimulationSettings, simulate
from truthsim.vehicle import load_vehicle


class PaperModelEKF(ExtendedKalmanFilter):
    """filterpy's EKF with the paper's nonlinear transition (filterpy's own is F·x)."""

    def __init__(self, model: AdaptiveEKF) -> None:
        super().__init__(dim_x=6, dim_z=2)
        self.model = model
        self.x = model.initial_state().reshape(6, 1)
        self.P = model.initial_covariance()
        self.R = model.measurement_covariance()

    def predict_with(self, steer_angle: float, speed: float, time_step: float) -> None:
        x_next, self.F, self.Q = self.model.transition(self.x[:, 0], steer_angle, speed, time_step)
        self.x = x_next.reshape(6, 1)
        self.P = self.F @ self.P @ self.F.T + self.Q


def _jacobian(x, speed):
    return np.array([[0.0, 1.0, 0.0, 0.0, 0.0, 0.0], [0.0, speed, speed, 0.0, 0.0, 0.0]])


def _measurement(x, speed):
    return np.array([[x[1, 0]], [speed * (x[2, 0] + x[1, 0])]])


def run_filterpy(model: AdaptiveEKF, rows: list[tuple[float, ...]]) -> tuple[np.ndarray, float]:
    """The same cycle as observers.ekf with filterpy doing the linear algebra."""
    ekf = PaperModelEKF(model)
    states = np.empty((len(rows), 6))
    previous = None
    start = time.perf_counter()
    for k, (t, steer, speed, yaw_rate, lateral) in enumerate(rows):
        if previous is not None:
            ekf.predict_with(previous[1], previous[2], t - previous[0])
        previous = (t, steer, speed)
        ekf.update(
            np.array([[yaw_rate], [lateral]]), _jacobian, _measurement, args=speed, hx_args=speed
        )
        states[k] = ekf.x[:, 0]
    return states, (time.perf_counter() - start) / len(rows)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7)
    args = parser.parse_args(argv)

    vehicle = load_vehicle("paper-sedan")
    maneuver = build_maneuver({"type": "sine-passing"}, vehicle, None)
    truth = simulate(
        LinearSingleTrack(vehicle.single_track()),
        maneuver,
        vehicle.steering_ratio,
        SimulationSettings(seed=1),
    )
    log = measure(truth, SensorSettings(), seed=2)
    rows = list(zip(*(log[c].tolist() for c in cols.LOG_COLUMNS), strict=True))
    ours = AdaptiveEKF(vehicle.single_track())

    reference, _ = run_filterpy(ours, rows)
    estimates = ours.run(log).states
    scale = np.max(np.abs(reference), axis=0)
    disagreement = float(np.max(np.abs(estimates - reference) / scale))
    if disagreement > 1e-9:
        print(f"the two filters disagree (max scaled difference {disagreement:.2e})")
        return 1

    ours_best = filterpy_best = math.inf
    for _ in range(args.repeats):
        ours_best = min(ours_best, ours.run(log).seconds_per_step)
        filterpy_best = min(filterpy_best, run_filterpy(ours, rows)[1])
    ratio = filterpy_best / ours_best
    print(f"same estimates: max scaled difference {disagreement:.1e}")
    print(f"adaptive-ekf   {1e6 * ours_best:7.1f} µs/step")
    print(f"filterpy EKF   {1e6 * filterpy_best:7.1f} µs/step")
    print(f"ratio filterpy/ours = {ratio:.2f}  (target > 1: {'met' if ratio > 1 else 'MISSED'})")
    return 0 if ratio > 1 else 1


if __name__ == "__main__":
    sys.exit(main())
