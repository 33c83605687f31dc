"""Cost of one step of the built-in EKFs against filterpy's ExtendedKalmanFilter, and in a batch.

Per filter (adaptive-ekf, fixed-ekf, adaptive-ekf-zoh, dugoff-ekf, track-ekf), both sides run
the same model on the same simulated log (sine passing, 80 km/h, 10 s, 1001 samples), from the same
prior: the filter's own ``transition`` gives f, F and Qd and its ``measurement`` h and H;
filterpy does its own predict (``F P Fᵀ + Q``) and Joseph-form update. The estimates are
checked to agree (so the two really run the same filter), and ours are checked against our
Python loop (``run(log, reference=True)``). Then each filter is timed ``--repeats`` times,
interleaved, and the fastest pass of each is kept.

"ours" is the loop of ``observer.run(log)`` (its ``seconds_per_step``: the compiled kernel),
as filterpy's time is its loop; ``run()`` per step, with the log checks and the allocation of
the outputs, is printed beside it, and so is our Python loop. The result is a ratio, filterpy
µs/step over ours, which is stable across machines where absolute times are not.
Targets: ratio ≥ 20 for adaptive-ekf, fixed-ekf, adaptive-ekf-zoh and track-ekf; ≥ 10 for
dugoff-ekf. track-ekf runs with its excitation band opened to every |a_y| (settings below),
so that its update holds no state (filterpy has no Schmidt update); its prediction, with the
projection and the gated random walks, is its
:meth:`~observers.estimators.track_ekf.TrackEKF.prediction`.

UKF: ``ukf`` (:mod:`observers.estimators.adaptive_ukf`) against filterpy's UnscentedKalmanFilter on
the
same model and log: filterpy's ``fx`` and ``hx`` are our filter's f and h, its Q our Qd at the
mean, its sigma points MerweScaledSigmaPoints with our α, β, κ; after filterpy's predict the
sigma points are redrawn from (x⁻, P⁻), as our cycle does (observers.ukf), so that both run
the same filter; the estimates are checked to agree, and ours against our Python loop. Target:
ratio ≥ 10.

Batch: :func:`observers.estimators.many_logs.run_many` runs adaptive-ekf over ``--logs`` logs (the
same
truth, a different sensor-noise seed and front-stiffness prior per log), best of
``--batch-repeats``. Throughput = observer steps / wall time of the whole ``run_many`` call,
from the logs (DataFrames) to the ObserverRuns; the kernel's own rate (the parallel loop alone)
is printed beside it, and the process's CPU time per step (both threads). The target,
≥ 5 M observer steps per second, applies to the default outputs; the same batch with
``keep_covariances=False`` is printed for information. This is an absolute number: on a
machine shared with other jobs it measures what the cores were free to give.

The kernels compile (or load from numba's cache) in a warm-up call before anything is timed.

    pip install '.[bench]' && python benchmarks/observer_step.py

Exits with status 1 when the filters disagree or a target is missed.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
import time

import numpy as np
import pandas as pd
from _figures import Figure, at_least, report
from filterpy.kalman import ExtendedKalmanFilter as FilterpyEKF
from filterpy.kalman import MerweScaledSigmaPoints
from filterpy.kalman import UnscentedKalmanFilter as FilterpyUKF

from observers.ekf import ExtendedKalmanFilter
from observers.estimators.adaptive_ekf import AdaptiveEKF
from observers.estimators.adaptive_ekf_zoh import AdaptiveEKFZOH
from observers.estimators.adaptive_ukf import AdaptiveUKF
from observers.estimators.dugoff_ekf import DugoffEKF
from observers.estimators.fixed_ekf import FixedStiffnessEKF
from observers.estimators.many_logs import run_many
from observers.estimators.track_ekf import TrackEKF, TrackEKFSettings
from observers.logs.tables import log_signals
from truthsim.models.single_track import LinearSingleTrack
from truthsim.pipeline.runner import build_maneuver
from truthsim.pipeline.sensors import SensorSettings, measure
from truthsim.pipeline.simulate import SimulationSettings, simulate
from truthsim.vehicle import load_vehicle

#: filter -> filterpy µs/step over ours must reach this
RATIO_TARGETS = {
    AdaptiveEKF: 20.0,
    FixedStiffnessEKF: 20.0,
    AdaptiveEKFZOH: 20.0,
    DugoffEKF: 10.0,
    TrackEKF: 20.0,
}
#: ukf: filterpy's UnscentedKalmanFilter µs/step over ours must reach this
UKF_RATIO_TARGET = 10.0
#: settings per filter (default: the filter's defaults): track-ekf adapts at every |a_y|
SETTINGS = {TrackEKF: TrackEKFSettings(stiffness_excitation_band=(0.0, 1000.0))}


def make_filter(observer_class: type, vehicle) -> ExtendedKalmanFilter:  # noqa: ANN001
    return observer_class(vehicle, SETTINGS.get(observer_class))


#: observer steps per second of run_many for adaptive-ekf
BATCH_TARGET = 5e6
#: largest difference allowed, relative to each state's largest magnitude over the log
AGREEMENT = 1e-9


class ModelEKF(FilterpyEKF):
    """filterpy's EKF with one of our filters' model: ``predict_x`` (filterpy's hook for a
    nonlinear f) takes f, F and Qd from the filter's ``transition``; filterpy's ``predict``
    then does P = F P Fᵀ + Q, and its ``update`` the Joseph form with our h, H and R."""

    def __init__(self, model: ExtendedKalmanFilter) -> None:
        size = len(model.state_names)
        super().__init__(dim_x=size, dim_z=2)
        model.reset()
        self.model = model
        self.x = model.initial_state().reshape(size, 1)
        self.P = model.initial_covariance()
        self.R = model.measurement_covariance()
        self.transition_input = (0.0, 1.0, 0.0)  # (steer [rad], speed [m/s], Δt [s])
        self.previous_lateral_acceleration = 0.0  # the last measured a_y [m/s²] (track-ekf)
        self._predicted_measurement = np.zeros((2, 1))

    def predict_x(self, u=0) -> None:
        steer_angle, speed, time_step = self.transition_input
        if isinstance(self.model, TrackEKF):
            x_next, self.F, self.Q = self.model.prediction(
                self.x[:, 0], steer_angle, speed, time_step, self.previous_lateral_acceleration
            )
        else:
            x_next, self.F, self.Q = self.model.transition(
                self.x[:, 0], steer_angle, speed, time_step
            )
        self.x = x_next.reshape(-1, 1)

    def measurement_jacobian(self, x: np.ndarray, steer_angle: float, speed: float) -> np.ndarray:
        """H for filterpy's update; keeps h for :meth:`predicted_measurement` (one call)."""
        h, H = self.model.measurement(x[:, 0], steer_angle, speed)
        self._predicted_measurement = h.reshape(2, 1)
        return H

    def predicted_measurement(self, x: np.ndarray, steer_angle: float, speed: float) -> np.ndarray:
        return self._predicted_measurement


def run_filterpy(model: ExtendedKalmanFilter, rows: list[list[float]]) -> tuple[np.ndarray, float]:
    """The cycle of observers.ekf (no sample of this log is below the minimum speed) with
    filterpy doing the linear algebra: (states, seconds per step of the loop)."""
    ekf = ModelEKF(model)
    states = np.empty((len(rows), len(model.state_names)))
    previous = None
    start = time.perf_counter()
    for k, (t, steer, speed, yaw_rate, lateral) in enumerate(rows):
        if previous is not None:
            ekf.transition_input = (previous[1], previous[2], t - previous[0])
            ekf.predict()
        previous = (t, steer, speed)
        ekf.previous_lateral_acceleration = lateral
        ekf.update(
            np.array([[yaw_rate], [lateral]]),
            ekf.measurement_jacobian,
            ekf.predicted_measurement,
            args=(steer, speed),
            hx_args=(steer, speed),
        )
        states[k] = ekf.x[:, 0]
    return states, (time.perf_counter() - start) / len(rows)


def scaled_difference(states: np.ndarray, reference: np.ndarray) -> float:
    """max |states − reference| over each reference state's largest magnitude."""
    return float(np.max(np.abs(states - reference) / np.max(np.abs(reference), axis=0)))


def paper_sine_truth() -> tuple[pd.DataFrame, object]:
    vehicle = load_vehicle("paper-sedan")
    maneuver = build_maneuver({"type": "sine-passing"}, vehicle, None)
    plant = LinearSingleTrack(vehicle.single_track())
    truth = simulate(plant, maneuver, vehicle.steering_ratio, SimulationSettings(seed=1))
    return truth, vehicle.single_track()


def compare_with_filterpy(log: pd.DataFrame, vehicle, repeats: int) -> bool:
    """The per-filter table; True if every filter agrees and meets its ratio target."""
    rows = log_signals(log).tolist()
    ok = True
    best = {}
    for observer_class in RATIO_TARGETS:
        observer = make_filter(observer_class, vehicle)
        compiled_run = observer.run(log)  # warm-up: compiles or loads the kernel
        python_run = observer.run(log, reference=True)
        filterpy_states, _ = run_filterpy(make_filter(observer_class, vehicle), rows)
        versus_filterpy = scaled_difference(compiled_run.states, filterpy_states)
        versus_python = scaled_difference(compiled_run.states, python_run.states)
        print(
            f"{observer_class.name:17s} agreement: vs filterpy {versus_filterpy:.1e}, "
            f"vs our Python loop {versus_python:.1e} (max scaled state difference)"
        )
        if max(versus_filterpy, versus_python) > AGREEMENT:
            print(f"  the filters disagree (limit {AGREEMENT:.0e})")
            ok = False
        best[observer_class] = dict.fromkeys(("ours", "run", "filterpy", "python"), math.inf)
    for _ in range(repeats):
        for observer_class in RATIO_TARGETS:
            times = best[observer_class]
            observer = make_filter(observer_class, vehicle)
            start = time.perf_counter()
            run = observer.run(log)
            times["run"] = min(times["run"], (time.perf_counter() - start) / len(rows))
            times["ours"] = min(times["ours"], run.seconds_per_step)
            times["filterpy"] = min(times["filterpy"], run_filterpy(observer, rows)[1])
            python = observer.run(log, reference=True).seconds_per_step
            times["python"] = min(times["python"], python)
    print()
    print(
        f"{'µs/step':17s} {'ours':>7s} {'filterpy':>9s} {'ratio':>7s} {'target':>7s}"
        f"   {'run()':>7s} {'Python loop':>11s}"
    )
    for observer_class, target in RATIO_TARGETS.items():
        times = best[observer_class]
        ratio = times["filterpy"] / times["ours"]
        verdict = "met" if ratio >= target else "MISSED"
        ok = ok and ratio >= target
        FIGURES.append(at_least(f"{observer_class.name} per step vs filterpy's EKF", ratio, "x",
                                target))  # fmt: skip
        print(
            f"{observer_class.name:17s} {1e6 * times['ours']:7.2f} "
            f"{1e6 * times['filterpy']:9.1f} {ratio:7.1f} {'≥ ' + format(target, 'g'):>7s} "
            f"{verdict:6s} {1e6 * times['run']:5.2f} {1e6 * times['python']:11.1f}"
        )
    return ok


def run_filterpy_ukf(model: AdaptiveUKF, rows: list[list[float]]) -> tuple[np.ndarray, float]:
    """The cycle of observers.ukf (no sample of this log is below the minimum speed) with
    filterpy's UnscentedKalmanFilter doing the unscented transform on our model's f and h:
    (states, seconds per step of the loop)."""
    model.reset()
    size = len(model.state_names)
    s = model.settings
    points = MerweScaledSigmaPoints(
        size, alpha=s.unscented_alpha, beta=s.unscented_beta, kappa=s.unscented_kappa
    )

    def fx(x: np.ndarray, dt: float, steer_angle: float, speed: float) -> np.ndarray:
        return model.transition(x, steer_angle, speed, dt, 0.0)[0]

    def hx(x: np.ndarray, steer_angle: float, speed: float) -> np.ndarray:
        return model.measurement(x, steer_angle, speed)

    ukf = FilterpyUKF(size, 2, model.nominal_time_step, hx, fx, points)
    ukf.x, ukf.P, ukf.R = model.initial_state(), model.initial_covariance(), model._R
    states = np.empty((len(rows), size))
    previous = None
    start = time.perf_counter()
    for k, (t, steer, speed, yaw_rate, lateral) in enumerate(rows):
        if previous is not None:
            dt, steer_before, speed_before = t - previous[0], previous[1], previous[2]
            ukf.Q = model.transition(ukf.x, steer_before, speed_before, dt, 0.0)[1]  # Qd
            ukf.predict(dt=dt, steer_angle=steer_before, speed=speed_before)
            ukf.sigmas_f = points.sigma_points(ukf.x, ukf.P)  # redrawn, as observers.ukf
        else:
            ukf.sigmas_f = points.sigma_points(ukf.x, ukf.P)  # the prior: update only
        previous = (t, steer, speed)
        ukf.update(np.array([yaw_rate, lateral]), steer_angle=steer, speed=speed)
        states[k] = ukf.x
    return states, (time.perf_counter() - start) / len(rows)


def compare_ukf_with_filterpy(log: pd.DataFrame, vehicle, repeats: int) -> bool:
    """The ukf row; True if it agrees with filterpy and meets its ratio target."""
    rows = log_signals(log).tolist()
    observer = AdaptiveUKF(vehicle)
    compiled_run = observer.run(log)  # warm-up: compiles or loads the kernel
    python_run = observer.run(log, reference=True)
    filterpy_states, _ = run_filterpy_ukf(AdaptiveUKF(vehicle), rows)
    versus_filterpy = scaled_difference(compiled_run.states, filterpy_states)
    versus_python = scaled_difference(compiled_run.states, python_run.states)
    print(
        f"\n{'ukf':17s} agreement: vs filterpy {versus_filterpy:.1e}, "
        f"vs our Python loop {versus_python:.1e} (max scaled state difference)"
    )
    ok = max(versus_filterpy, versus_python) <= AGREEMENT
    if not ok:
        print(f"  the filters disagree (limit {AGREEMENT:.0e})")
    times = dict.fromkeys(("ours", "run", "filterpy", "python"), math.inf)
    for _ in range(repeats):
        start = time.perf_counter()
        run = observer.run(log)
        times["run"] = min(times["run"], (time.perf_counter() - start) / len(rows))
        times["ours"] = min(times["ours"], run.seconds_per_step)
        times["filterpy"] = min(times["filterpy"], run_filterpy_ukf(observer, rows)[1])
        python = observer.run(log, reference=True).seconds_per_step
        times["python"] = min(times["python"], python)
    ratio = times["filterpy"] / times["ours"]
    met = ratio >= UKF_RATIO_TARGET
    FIGURES.append(at_least("ukf per step vs filterpy's UKF", ratio, "x", UKF_RATIO_TARGET))
    print(
        f"{'µs/step':17s} {'ours':>7s} {'filterpy':>9s} {'ratio':>7s} {'target':>7s}"
        f"   {'run()':>7s} {'Python loop':>11s}"
    )
    print(
        f"{'ukf':17s} {1e6 * times['ours']:7.2f} {1e6 * times['filterpy']:9.1f} {ratio:7.1f} "
        f"{'≥ ' + format(UKF_RATIO_TARGET, 'g'):>7s} {'met' if met else 'MISSED':6s} "
        f"{1e6 * times['run']:5.2f} {1e6 * times['python']:11.1f}"
    )
    return ok and met


#: the figures of this run, for run_all.py (``--json``)
FIGURES: list[Figure] = []


def batch_throughput(truth: pd.DataFrame, vehicle, logs: int, repeats: int) -> bool:
    """run_many over ``logs`` logs; True if the throughput target is met (with the default
    outputs; ``keep_covariances=False`` is timed too and printed for information)."""
    sensor_logs = [measure(truth, SensorSettings(), seed=100 + i) for i in range(logs)]
    vehicles = [
        dataclasses.replace(
            vehicle,
            cornering_stiffness_front=vehicle.cornering_stiffness_front * (0.8 + 0.4 * i / logs),
        )
        for i in range(logs)
    ]
    steps = sum(len(log) for log in sensor_logs)
    run_many(AdaptiveEKF, vehicles[:2], None, sensor_logs[:2])  # warm-up: compiles or loads
    print()
    throughput = {}
    for keep_covariances in (True, False):
        best_wall = best_kernel = best_cpu = math.inf
        for _ in range(repeats):
            start, cpu_start = time.perf_counter(), time.process_time()
            runs = run_many(
                AdaptiveEKF, vehicles, None, sensor_logs, keep_covariances=keep_covariances
            )
            best_wall = min(best_wall, time.perf_counter() - start)
            best_cpu = min(best_cpu, time.process_time() - cpu_start)
            best_kernel = min(best_kernel, runs[0].seconds_per_step * steps)
            del runs  # free the outputs (0.4 GB) before the next pass
        throughput[keep_covariances] = steps / best_wall
        label = "" if keep_covariances else ", keep_covariances=False"
        print(
            f"run_many adaptive-ekf{label}, {logs} logs, {steps} steps: "
            f"{steps / best_wall / 1e6:.2f} M steps/s; the parallel loop alone "
            f"{steps / best_kernel / 1e6:.2f} M steps/s; CPU time {1e9 * best_cpu / steps:.0f} ns "
            "per step"
        )
    met = throughput[True] >= BATCH_TARGET
    FIGURES.append(at_least(f"run_many adaptive-ekf over {logs} logs (all outputs)",
                            throughput[True], "steps/s", BATCH_TARGET))  # fmt: skip
    FIGURES.append(Figure(f"run_many adaptive-ekf over {logs} logs, keep_covariances=False",
                          throughput[False], "steps/s", "(info)", True))  # fmt: skip
    print(
        f"batch throughput {throughput[True] / 1e6:.2f} M steps/s, target ≥ "
        f"{BATCH_TARGET / 1e6:g} M: {'met' if met else 'MISSED'}"
    )
    return met


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7, help="timed passes per filter")
    parser.add_argument("--logs", type=int, default=1000, help="logs in the batch")
    parser.add_argument("--batch-repeats", type=int, default=3, help="timed batch passes")
    parser.add_argument("--json", help="also write the figures to this JSON file")
    args = parser.parse_args(argv)

    truth, vehicle = paper_sine_truth()
    log = measure(truth, SensorSettings(), seed=2)
    filters_ok = compare_with_filterpy(log, vehicle, args.repeats)
    filters_ok = compare_ukf_with_filterpy(log, vehicle, args.repeats) and filters_ok
    batch_ok = batch_throughput(truth, vehicle, args.logs, args.batch_repeats)
    report("observers (benchmarks/observer_step.py)", FIGURES, args.json)
    return 0 if filters_ok and batch_ok else 1


if __name__ == "__main__":
    sys.exit(main())
