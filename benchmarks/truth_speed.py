"""How fast and how exact is the 7-DOF truth (issue #6)?

Four measurements, every time a ratio or an error measured in this one process (absolute
times depend on the machine and its load; the timed passes are interleaved and the best
of ``--repeats`` is kept):

1. Speed against CommonRoad's multi-body model (``commonroad-vehicle-models``,
   ``vehiclemodels.vehicle_dynamics_mb``, 29 states, pure Python) with its published
   parameter set of vehicle 2 (BMW 320i), on the sine passing (80 km/h, 60 deg, 10 s) and
   the ISO 3888-1 double lane change (40 km/h, 14.4 s). What each side does:

   * ours: the whole :func:`truthsim.pipeline.simulate.simulate` call of ``two-track-7dof`` on
     ``paper-sedan`` with the default seeded steer noise — initial equilibrium, the 100 Hz
     loop (manoeuvre or path-following driver at every sample, one scipy solver
     re-targeted at each sample, compiled right-hand side) and the truth columns;
   * CommonRoad: one ``solve_ivp`` call, RK45, rtol 1e-6, atol 1e-8, max_step 0.01 s,
     over the same duration, from ``init_mb`` at the manoeuvre's initial speed. Its
     inputs replay our run: the steering-angle rate, constant over each 10 ms sample,
     takes its front-wheel angle (a state) linearly from our road-wheel angle at one sample
     to the next (our steer noise included), and the acceleration input is a
     proportional speed hold, 4 /s × (our target speed − v_x) (our speed-hold gain).
     The model's own input limits apply (steering rate ±0.4 rad/s).

   Each manoeuvre is run three ways: with our default seeded steer noise (replayed to
   CommonRoad, whose steering-rate input then jumps at every sample); without noise; and
   without noise with the steering rate given to CommonRoad smoothly (interpolated
   linearly between central differences at our samples), the kindest input for its one
   solve_ivp call. Target: CommonRoad time / ours ≥ 5 with the replayed input (four
   rows); the smooth-input rows are printed for scale. Also timed: our former engine
   (before issue #6) on the sine.
2. Accuracy of ours (sine, lane change, and the 100 km/h overtaking) against the same run
   integrated by Radau at rtol 1e-10, atol 1e-12: max |Δr| ≤ 2e-4 deg/s and
   max |Δβ| ≤ 5e-5 deg over the 100 Hz samples.
3. Batched runs: ``--batch-size`` (100) open-loop 7-DOF runs — sine passings and step
   steers at 40 … 120 km/h with different amplitudes and seeds, 10 s each — through
   :func:`truthsim.pipeline.batch.simulate_many` against the same runs one
   :func:`~truthsim.pipeline.simulate.simulate` call after the other. Target: throughput ratio
   ≥ 20. Also printed: how far the batched runs are from their single runs (integration
   tolerance) and that their noise draws and controls are bitwise equal.
4. Cold compile time of the numba kernels (a fresh cache folder, in a subprocess) and the
   start-up with the cache filled.

    pip install '.[bench]' && python benchmarks/truth_speed.py
    python benchmarks/truth_speed.py --skip-accuracy --batch-size 20   # quicker
    python benchmarks/truth_speed.py --profile                          # cProfile of ours

Exits with status 1 when a target is missed.
"""

from __future__ import annotations

import argparse
import cProfile
import io
import math
import os
import pstats
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable

import numpy as np
import pandas as pd
from _figures import Figure, at_least, at_most, report
from scipy.integrate import solve_ivp
from vehiclemodels.init_mb import init_mb
from vehiclemodels.parameters_vehicle2 import parameters_vehicle2
from vehiclemodels.vehicle_dynamics_mb import vehicle_dynamics_mb

from maneuvers import SinePassing, StepSteer
from truthsim.core import signal_names
from truthsim.models.base import SolverSettings
from truthsim.models.two_track import TwoTrackModel
from truthsim.pipeline.batch import Run, simulate_many
from truthsim.pipeline.runner import build_maneuver
from truthsim.pipeline.simulate import (
    STEER_ANGLE_COMMAND,
    TARGET_SPEED,
    SimulationSettings,
    held_input,
    sample_grid,
    simulate,
    truth_frame,
)
from truthsim.vehicle import load_vehicle

SPEED_TARGET = 5.0  # CommonRoad time / ours
BATCH_TARGET = 20.0  # throughput, batched / single
ACCURACY_TARGETS = {"yaw_rate": 2e-4, "sideslip": 5e-5}  # deg/s, deg
REFERENCE = SolverSettings(method="Radau", rtol=1e-10, atol=1e-12)
MANEUVERS = {
    "sine 80 km/h": {"type": "sine-passing"},
    "ISO 3888-1 lane change 40 km/h": {
        "type": "double-lane-change",
        "standard": "iso3888-1",
        "speed_kph": 40,
    },
    "overtaking 100 km/h": {"type": "overtaking", "speed_kph": 100},
}
#: CommonRoad's speed hold [1/s]: the proportional gain of ours (SpeedHoldGains)
COMMONROAD_SPEED_GAIN = 4.0

VEHICLE = load_vehicle("paper-sedan")


def run_ours(spec: dict, solver: SolverSettings | None = None, noise: bool = True) -> pd.DataFrame:
    """Our truth of one manoeuvre, with the default seeded steer noise or without noise."""
    model = TwoTrackModel(VEHICLE) if solver is None else TwoTrackModel(VEHICLE, solver=solver)
    maneuver = build_maneuver(spec, VEHICLE, None)
    settings = SimulationSettings() if noise else SimulationSettings(steer_noise_std=0.0)
    return simulate(model, maneuver, VEHICLE.steering_ratio, settings)


def run_former(spec: dict) -> pd.DataFrame:
    """Our truth the way it was run before issue #6: the numpy right-hand side, RK23 at
    rtol 1e-3, atol 1e-5, and a new solve_ivp call for every 10 ms sample."""
    model = TwoTrackModel(VEHICLE, solver=SolverSettings("RK23", rtol=1e-3, atol=1e-5))
    maneuver = build_maneuver(spec, VEHICLE, None)
    settings = SimulationSettings()
    time_grid, noise = sample_grid(maneuver, settings)
    maneuver.reset()
    state = model.initial_state(maneuver.initial_speed)
    states = np.empty((time_grid.size, state.size))
    steering_wheel, target_speed = np.empty(time_grid.size), np.empty(time_grid.size)
    ratio = VEHICLE.steering_ratio
    for k, t in enumerate(time_grid):
        target_speed[k] = maneuver.target_speed(t)
        steering_wheel[k] = maneuver.steering_wheel_angle(model.pose(t, state))
        control = held_input(steering_wheel[k], ratio, noise[k], target_speed[k])
        states[k] = state
        if k < time_grid.size - 1:
            solution = solve_ivp(
                model.reference_derivatives, (t, t + 0.01), state, method="RK23",
                rtol=1e-3, atol=1e-5, args=(control,),
            )  # fmt: skip
            state = solution.y[:, -1]
    return truth_frame(model, time_grid, states, steering_wheel, ratio, noise, target_speed)


def run_commonroad(truth: pd.DataFrame, smooth: bool) -> tuple[dict[str, float], int]:
    """CommonRoad's multi-body model over our run's duration with our inputs replayed
    (module docstring); returns a few of its results (for a sanity check) and the number
    of right-hand-side evaluations. smooth: the steering rate interpolated linearly between
    central differences at the samples (the front-wheel angle then has a continuous slope)
    instead of constant over each sample."""
    parameters = parameters_vehicle2()
    time_grid = truth[signal_names.TIME].to_numpy()
    wheel_angle = truth[signal_names.STEER_ANGLE].to_numpy()
    interval = float(time_grid[1] - time_grid[0])
    if smooth:
        steer_rate = np.gradient(wheel_angle, time_grid).tolist()
    else:
        steer_rate = (np.diff(wheel_angle) / interval).tolist()
    target_speed = truth[TARGET_SPEED].to_numpy().tolist()
    last = len(steer_rate) - 1
    evaluations = 0

    def rates(t: float, x: np.ndarray) -> list[float]:
        nonlocal evaluations
        evaluations += 1
        position = t / interval
        k = min(int(position), last)
        rate = steer_rate[k]
        if smooth and k < last:
            rate += (position - k) * (steer_rate[k + 1] - rate)
        state = x.tolist()  # Python floats (and a copy: the model edits its argument)
        inputs = [rate, COMMONROAD_SPEED_GAIN * (target_speed[k] - state[3])]
        return vehicle_dynamics_mb(state, inputs, parameters)

    speed = float(truth[signal_names.SPEED].iloc[0])
    start = init_mb([0.0, 0.0, float(wheel_angle[0]), speed, 0.0, 0.0, 0.0], parameters)
    solution = solve_ivp(
        rates,
        (time_grid[0], time_grid[-1]),
        start,
        method="RK45",
        rtol=1e-6,
        atol=1e-8,
        max_step=0.01,
    )
    if not solution.success:
        raise RuntimeError(f"CommonRoad's model failed: {solution.message}")
    wheel_angle_cr = np.interp(time_grid, solution.t, solution.y[2])
    summary = {
        "peak |r| [deg/s]": math.degrees(np.max(np.abs(solution.y[5]))),
        "final v_x [m/s]": float(solution.y[3, -1]),
        "max |δ_CR − δ_ours| [deg]": math.degrees(np.max(np.abs(wheel_angle_cr - wheel_angle))),
    }
    return summary, evaluations


def best_times(tasks: dict[str, Callable[[], object]], repeats: int) -> dict[str, float]:
    """Best wall time [s] of each task over ``repeats`` interleaved passes."""
    best = dict.fromkeys(tasks, math.inf)
    for _ in range(repeats):
        for name, task in tasks.items():
            start = time.perf_counter()
            task()
            best[name] = min(best[name], time.perf_counter() - start)
    return best


#: the figures of this run, for run_all.py (``--json``)
FIGURES: list[Figure] = []


def speed_against_commonroad(repeats: int) -> bool:
    print("1. speed: our 7-DOF truth vs CommonRoad's multi-body model (vehicle 2, RK45)")
    print(
        f"   {'manoeuvre, CommonRoad input':52s} {'ours [s]':>9} {'CommonRoad [s]':>15} "
        f"{'ratio':>7} {'target':>7}  CommonRoad: peak |r|, final v_x, max |δ_CR − δ_ours|"
    )
    met = True
    for label, noise, smooth in (
        ("sine 80 km/h", True, False),
        ("sine 80 km/h", False, False),
        ("sine 80 km/h", False, True),
        ("ISO 3888-1 lane change 40 km/h", True, False),
        ("ISO 3888-1 lane change 40 km/h", False, False),
        ("ISO 3888-1 lane change 40 km/h", False, True),
    ):
        spec = MANEUVERS[label]
        truth = run_ours(spec, noise=noise)
        summary, evaluations = run_commonroad(truth, smooth)
        times = best_times(
            {
                "ours": lambda spec=spec, noise=noise: run_ours(spec, noise=noise),
                "cr": lambda truth=truth, smooth=smooth: run_commonroad(truth, smooth),
            },
            repeats,
        )
        variant = ("steer noise" if noise else "no noise") + (", smooth input" if smooth else "")
        ratio = times["cr"] / times["ours"]
        if not smooth:  # the replayed input is the comparison; the smooth one is for scale
            met &= ratio >= SPEED_TARGET
        target = "(info)" if smooth else ">= " + format(SPEED_TARGET, "g")
        values = ", ".join(f"{value:.3g}" for value in summary.values())
        print(
            f"   {label + ', ' + variant:52s} {times['ours']:9.3f} {times['cr']:15.3f} "
            f"{ratio:7.1f} {target:>7}  {values} ({evaluations} evaluations)"
        )
        name = f"7-DOF truth vs CommonRoad multi-body, {label}, {variant}"
        if smooth:
            FIGURES.append(Figure(name + " (for scale)", ratio, "x", "(info)", True))
        else:
            FIGURES.append(at_least(name, ratio, "x", SPEED_TARGET))
    spec = MANEUVERS["sine 80 km/h"]
    times = best_times(
        {"ours": lambda: run_ours(spec), "former": lambda: run_former(spec)}, max(1, repeats // 2)
    )
    speed_up = times["former"] / times["ours"]
    FIGURES.append(Figure("7-DOF truth vs the former engine (sine)", speed_up, "x", "(info)", True))
    print(
        f"   former engine on the sine with noise (numpy right-hand side, RK23 rtol 1e-3, one "
        f"solve_ivp call per sample): {times['former']:.2f} s, {speed_up:.1f} x ours"
    )
    return met


def accuracy() -> bool:
    print(
        f"2. accuracy against {REFERENCE.method} rtol {REFERENCE.rtol:g}, atol {REFERENCE.atol:g}"
    )
    default = TwoTrackModel.solver
    print(f"   default solver: {default.method} rtol {default.rtol:g} atol {default.atol:g}")
    print(f"   {'manoeuvre':32s} {'max|dr| deg/s':>14} {'max|dbeta| deg':>15}  within 2e-4, 5e-5")
    met = True
    for label, spec in MANEUVERS.items():
        ours, reference = run_ours(spec), run_ours(spec, REFERENCE)
        errors = {
            name: float(np.max(np.degrees(np.abs(ours[column] - reference[column]))))
            for name, column in (
                ("yaw_rate", signal_names.YAW_RATE),
                ("sideslip", signal_names.SIDESLIP),
            )
        }
        ok = all(errors[name] <= ACCURACY_TARGETS[name] for name in errors)
        met &= ok
        FIGURES.append(
            at_most(
                f"{label}: max |Δr| against Radau rtol 1e-10",
                errors["yaw_rate"],
                "deg/s",
                ACCURACY_TARGETS["yaw_rate"],
            )
        )
        FIGURES.append(at_most(f"{label}: max |Δβ| against Radau rtol 1e-10",
                               errors["sideslip"], "deg",
                               ACCURACY_TARGETS["sideslip"]))  # fmt: skip
        print(
            f"   {label:32s} {errors['yaw_rate']:14.2e} {errors['sideslip']:15.2e}  "
            f"{'yes' if ok else 'NO'}"
        )
    return met


def batch_runs(size: int) -> list[Run]:
    """Open-loop runs of a regime study: sine passings and step steers, 40 … 120 km/h."""
    speeds = np.array([40.0, 60.0, 80.0, 100.0, 120.0]) / 3.6
    runs = []
    for i in range(size):
        speed = float(speeds[i % speeds.size])
        settings = SimulationSettings(seed=i)
        if i % 2 == 0:
            amplitude = math.radians(20.0 + 10.0 * (i % 5))
            runs.append(Run(SinePassing(speed=speed, amplitude=amplitude), settings))
        else:
            amplitude = math.radians(10.0 + 10.0 * (i % 4))
            runs.append(Run(StepSteer(speed=speed, amplitude=amplitude), settings))
    return runs


def batched_against_single(size: int, repeats: int) -> bool:
    print(f"3. batched runs: {size} open-loop runs (sine / step steer, 40-120 km/h, 10 s)")
    model = TwoTrackModel(VEHICLE)
    runs = batch_runs(size)
    ratio = VEHICLE.steering_ratio

    def one_by_one() -> list[pd.DataFrame]:
        return [simulate(model, run.maneuver, ratio, run.settings) for run in runs]

    def together() -> list[pd.DataFrame]:
        return simulate_many(model, runs, ratio)

    singles, batched = one_by_one(), together()
    yaw_rate = sideslip = 0.0
    same_controls = True
    for single, member in zip(singles, batched, strict=True):
        yaw_rate = max(
            yaw_rate,
            np.max(
                np.degrees(np.abs(single[signal_names.YAW_RATE] - member[signal_names.YAW_RATE]))
            ),
        )
        sideslip = max(
            sideslip,
            np.max(
                np.degrees(np.abs(single[signal_names.SIDESLIP] - member[signal_names.SIDESLIP]))
            ),
        )
        for column in (STEER_ANGLE_COMMAND, signal_names.STEER_ANGLE, TARGET_SPEED):
            same_controls &= bool(np.array_equal(single[column], member[column]))
    times = best_times({"single": one_by_one, "batched": together}, repeats)
    throughput = times["single"] / times["batched"]
    print(
        f"   {size} single runs {times['single']:.2f} s, batched {times['batched']:.2f} s: "
        f"throughput ratio {throughput:.1f} (target >= {BATCH_TARGET:g}: "
        f"{'met' if throughput >= BATCH_TARGET else 'MISSED'})"
    )
    print(
        f"   batched vs single: max |dr| {yaw_rate:.2e} deg/s, max |dbeta| {sideslip:.2e} deg; "
        f"steer noise and controls bitwise equal: {'yes' if same_controls else 'NO'}"
    )
    FIGURES.append(at_least(f"batch of {size} 7-DOF runs: throughput vs {size} single runs",
                            throughput, "x", BATCH_TARGET))  # fmt: skip
    FIGURES.append(at_most("batched vs single: max |Δr|", yaw_rate, "deg/s",
                           ACCURACY_TARGETS["yaw_rate"]))  # fmt: skip
    return throughput >= BATCH_TARGET and same_controls


COMPILE_PROBE = """
import time
start = time.perf_counter()
from truthsim.models.base import ControlInput
from truthsim.models.two_track import TwoTrackModel
from truthsim.vehicle import load_vehicle
imported = time.perf_counter()
model = TwoTrackModel(load_vehicle("paper-sedan"))
state = model.initial_state(20.0)
model.derivatives(0.0, state, ControlInput(0.01, 20.0))
model.kernel.rates_many(state[None, :], [0.01], [20.0])
print(imported - start, time.perf_counter() - imported)
"""


def compile_time() -> None:
    print("4. numba kernels: first call in a new process (import, then model + first calls)")
    with tempfile.TemporaryDirectory() as cache:
        environment = dict(os.environ, NUMBA_CACHE_DIR=cache)
        for label in ("cold (empty cache)", "warm (cache filled)"):
            output = subprocess.run(
                [sys.executable, "-c", COMPILE_PROBE],
                env=environment,
                capture_output=True,
                text=True,
                check=True,
            ).stdout.split()
            imported, first_call = (float(value) for value in output)
            if label.startswith("cold"):
                FIGURES.append(Figure("7-DOF kernels: first calls with an empty numba cache",
                                      first_call, "s", "(info)", True))  # fmt: skip
            print(
                f"   {label:20s} import {imported:.2f} s, model and first calls {first_call:.2f} s"
            )


def profile() -> None:
    run_ours(MANEUVERS["sine 80 km/h"])
    profiler = cProfile.Profile()
    profiler.enable()
    run_ours(MANEUVERS["sine 80 km/h"])
    profiler.disable()
    text = io.StringIO()
    pstats.Stats(profiler, stream=text).sort_stats("tottime").print_stats(20)
    print(text.getvalue())


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5, help="timed passes (best kept)")
    parser.add_argument("--batch-size", type=int, default=100)
    parser.add_argument("--batch-repeats", type=int, default=3)
    parser.add_argument("--skip-accuracy", action="store_true", help="skip the Radau references")
    parser.add_argument("--profile", action="store_true", help="only profile our sine run")
    parser.add_argument("--json", help="also write the figures to this JSON file")
    args = parser.parse_args(argv)
    if args.profile:
        profile()
        return 0
    met = speed_against_commonroad(args.repeats)
    if not args.skip_accuracy:
        met &= accuracy()
    met &= batched_against_single(args.batch_size, args.batch_repeats)
    compile_time()
    print("all targets met" if met else "a target was MISSED")
    report("7-DOF truth (benchmarks/truth_speed.py)", FIGURES, args.json)
    return 0 if met else 1


if __name__ == "__main__":
    sys.exit(main())
