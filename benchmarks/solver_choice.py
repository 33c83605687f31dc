"""Which scipy method and tolerances for the 7-DOF two-track truth (docs/models/truth-models.md)?

The wheel-spin modes of :class:`truthsim.models.two_track.TwoTrackModel` are stiff (Jacobian
eigenvalues down to about −450 1/s at 80 km/h, growing as 1/speed), the body modes are slow
(−1 … −10 1/s). This script drives the sine "passing" manoeuvre of docs/guide/simulate.md (80 km/h,
60 deg at the steering wheel, 10 s; peak lateral acceleration about 0.7 g, so the tyres are
well into their nonlinear range) — or, with ``--maneuver``, the ISO 3888-1 lane change at
40 km/h or the 100 km/h overtaking — through :func:`truthsim.pipeline.simulate.simulate`, the same
loop as every run (one solver per run, re-targeted at each 10 ms sample,
:mod:`truthsim.pipeline.held_control`; the default seeded steer noise), with each method and
relative tolerance (absolute tolerance rtol / 100), and prints, against a tight reference
run (Radau, rtol 1e-10, atol 1e-12, one solve_ivp call per sample):

* the largest error over the 100 Hz samples of the yaw rate r [deg/s], the sideslip
  β [deg] and the speed v_x [m/s];
* the number of right-hand-side evaluations and the wall time, best of ``--repeats``
  passes over all settings (interleaved, so a busy machine slows every setting alike).

A setting is acceptable when its errors sit far below what an observer resolves (the gyro
noise is 1 deg/s, the paper's best β RMSE 0.02 deg): r within 2e-4 deg/s, β within
5e-5 deg, v_x within 1e-4 m/s (issue #6). The chosen default is the fastest acceptable
setting on all three manoeuvres.

    python benchmarks/solver_choice.py                 # one manoeuvre, about 2 minutes
    python benchmarks/solver_choice.py --methods DOP853 RK23 --rtols 1e-3 3e-4 \
        --maneuver double-lane-change
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

from maneuvers import DoubleLaneChange, Maneuver, Overtaking, SinePassing
from truthsim.core import signal_names
from truthsim.models.base import SolverSettings
from truthsim.models.two_track import TwoTrackModel
from truthsim.pipeline.simulate import SimulationSettings, simulate
from truthsim.vehicle import VehicleParameters, load_vehicle

METHODS = ("RK45", "RK23", "DOP853", "LSODA", "Radau", "BDF")
RTOLS = (1e-3, 3e-4, 1e-4, 1e-5, 1e-6)
REFERENCE = SolverSettings(method="Radau", rtol=1e-10, atol=1e-12)
#: acceptance: largest error in r [deg/s], β [deg], v_x [m/s]
TOLERATED = {"yaw_rate": 2e-4, "sideslip": 5e-5, "speed": 1e-4}


class _CountingModel(TwoTrackModel):
    """TwoTrackModel that counts its right-hand-side evaluations."""

    evaluations = 0

    def derivatives(self, time, state, control):
        self.evaluations += 1
        return super().derivatives(time, state, control)


def make_maneuver(kind: str, duration: float, vehicle: VehicleParameters) -> Maneuver:
    """The manoeuvre to integrate: the sine (default) or, for cross-checks, a closed-loop one
    (their own length; ``duration`` applies to the sine only)."""
    if kind == "sine-passing":
        return SinePassing(duration=duration)
    closed_loop = {"double-lane-change": DoubleLaneChange, "overtaking": Overtaking}[kind]
    options = {"wheelbase": vehicle.wheelbase, "steering_ratio": vehicle.steering_ratio}
    if kind == "double-lane-change":
        options["vehicle_width"] = vehicle.require_body().width
    return closed_loop(**options)


def run(
    solver: SolverSettings, maneuver_kind: str, duration: float
) -> tuple[dict[str, np.ndarray], int, float]:
    """Signals (r [deg/s], β [deg], v_x [m/s]), evaluations and wall time [s] of one run."""
    vehicle = load_vehicle("paper-sedan")
    model = _CountingModel(vehicle, solver=solver)
    maneuver = make_maneuver(maneuver_kind, duration, vehicle)
    start = time.perf_counter()
    truth = simulate(model, maneuver, vehicle.steering_ratio, SimulationSettings())
    elapsed = time.perf_counter() - start
    signals = {
        "yaw_rate": np.degrees(truth[signal_names.YAW_RATE].to_numpy()),
        "sideslip": np.degrees(truth[signal_names.SIDESLIP].to_numpy()),
        "speed": truth[signal_names.SPEED].to_numpy(),
    }
    return signals, model.evaluations, elapsed


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--methods", nargs="+", default=list(METHODS))
    parser.add_argument("--rtols", nargs="+", type=float, default=list(RTOLS))
    parser.add_argument("--duration", type=float, default=10.0, help="sine length [s]")
    parser.add_argument(
        "--maneuver",
        default="sine-passing",
        choices=["sine-passing", "double-lane-change", "overtaking"],
    )
    parser.add_argument("--repeats", type=int, default=3, help="timed passes (best kept)")
    parser.add_argument("--reference-method", default=REFERENCE.method)
    parser.add_argument("--reference-rtol", type=float, default=REFERENCE.rtol)
    args = parser.parse_args()

    reference_solver = SolverSettings(
        method=args.reference_method, rtol=args.reference_rtol, atol=args.reference_rtol / 100
    )
    print(f"manoeuvre: {args.maneuver}; reference: {reference_solver}")
    reference, ref_evaluations, ref_time = run(reference_solver, args.maneuver, args.duration)
    print(f"  {ref_evaluations} evaluations, {ref_time:.1f} s")
    print(
        f"  peak |r| {np.max(np.abs(reference['yaw_rate'])):.2f} deg/s, "
        f"peak |beta| {np.max(np.abs(reference['sideslip'])):.3f} deg"
    )
    header = (
        f"{'method':>7} {'rtol':>7} {'atol':>7} {'max|dr| deg/s':>14} {'max|dbeta| deg':>15} "
        f"{'max|dvx| m/s':>13} {'evals':>8} {'wall s':>7}  ok"
    )
    solvers = [
        SolverSettings(method=method, rtol=rtol, atol=rtol / 100.0)
        for method in args.methods
        for rtol in args.rtols
    ]
    measured: dict[SolverSettings, tuple[dict[str, float], int, float]] = {}
    failed: set[SolverSettings] = set()
    for _ in range(args.repeats):  # interleaved: every setting once per pass
        for solver in solvers:
            if solver in failed:
                continue
            try:
                signals, evaluations, elapsed = run(solver, args.maneuver, args.duration)
            except Exception as exc:  # noqa: BLE001 - a failing setting is a result too
                print(f"{solver.method:>7} {solver.rtol:7.0e} {solver.atol:7.0e}  failed: {exc}")
                failed.add(solver)
                continue
            errors = {
                name: float(np.max(np.abs(signals[name] - reference[name]))) for name in TOLERATED
            }
            best = measured.get(solver, (errors, evaluations, math.inf))[2]
            measured[solver] = (errors, evaluations, min(best, elapsed))
    print(header)
    results = []
    for solver, (errors, evaluations, elapsed) in measured.items():
        ok = all(errors[name] <= TOLERATED[name] for name in TOLERATED)
        results.append((elapsed, solver, errors, evaluations, ok))
        print(
            f"{solver.method:>7} {solver.rtol:7.0e} {solver.atol:7.0e} {errors['yaw_rate']:14.2e} "
            f"{errors['sideslip']:15.2e} {errors['speed']:13.2e} {evaluations:8d} "
            f"{elapsed:7.3f}  {'yes' if ok else 'no'}",
            flush=True,
        )
    acceptable = [item for item in results if item[4]]
    if not acceptable:
        print("no setting met the accuracy targets", TOLERATED)
        return
    elapsed, solver, errors, evaluations, _ = min(acceptable, key=lambda item: item[0])
    print(
        f"chosen (fastest acceptable): {solver}: {elapsed:.3f} s, {evaluations} evaluations "
        f"for the manoeuvre; errors r {errors['yaw_rate']:.1e} deg/s, "
        f"beta {errors['sideslip']:.1e} deg, vx {errors['speed']:.1e} m/s"
    )
    print(f"current default: {TwoTrackModel.solver}")
    per_evaluation = elapsed / evaluations * 1e6 if evaluations else math.nan
    print(f"cost per right-hand-side evaluation, incl. solver overhead: {per_evaluation:.0f} us")


if __name__ == "__main__":
    main()
