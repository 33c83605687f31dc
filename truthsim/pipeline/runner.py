"""The benchmark runner: suite -> (truth, sensors, observers, metrics) for every case and seed.

For each case and seed the truth model drives the manoeuvre, the sensors sample it, every
observer of the suite runs on the resulting log, and each run is scored against the truth
(:mod:`observers.metrics`). Random streams: the truth's process noise and the sensors have
their own seeded Generators, derived from (seed, CRC-32 of the case name), so a case's data do
not change when other cases are added or the observers change.
"""

from __future__ import annotations

import zlib
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

import maneuvers
from observers import log as cols
from observers.base import ObserverRun
from observers.metrics import METRIC_NAMES, MetricSettings, score
from observers.model import SingleTrackParameters
from observers.registry import get_observer
from truthsim.errors import ConfigError
from truthsim.models.base import POSITION_X, POSITION_Y, YAW_ANGLE
from truthsim.models.registry import make_truth_model
from truthsim.pipeline.sensors import measure, sensor_settings_from_mapping
from truthsim.pipeline.simulate import SimulationSettings, simulate
from truthsim.pipeline.suite import Case, Suite
from truthsim.vehicle import GRAVITY, VehicleParameters, load_vehicle

#: the published columns of results.csv, in order (new columns go after these)
RESULT_KEY_COLUMNS = ("suite", "case", "observer", "seed")
RESULT_COLUMNS = RESULT_KEY_COLUMNS + METRIC_NAMES
#: further columns, after the published ones
EXTRA_COLUMNS = (
    "truth",
    "observer_type",
    "peak_lateral_acceleration_g",
    "cone_hits",
    "cf_mean_rel_error_vs_secant_pct",
    "cr_mean_rel_error_vs_secant_pct",
)
#: the instantaneous (secant) axle stiffness a truth may carry (7-DOF, SPEC §3b), and the
#: static reference it replaces in the *_vs_secant_pct scores
SECANT_STIFFNESS = {
    cols.CORNERING_STIFFNESS_FRONT: "cornering_stiffness_front_secant [N/rad]",
    cols.CORNERING_STIFFNESS_REAR: "cornering_stiffness_rear_secant [N/rad]",
}


@dataclass
class CaseRun:
    """Everything one (case, seed) produced."""

    case: Case
    seed: int
    truth: pd.DataFrame
    log: pd.DataFrame
    runs: dict[str, ObserverRun]
    metrics: dict[str, dict[str, float]]
    cone_hits: float
    maneuver: maneuvers.Maneuver


@dataclass
class BenchResult:
    suite: Suite
    vehicle: VehicleParameters
    case_runs: list[CaseRun]

    def results_frame(self) -> pd.DataFrame:
        """One row per (case, observer, seed); columns RESULT_COLUMNS then EXTRA_COLUMNS."""
        labels = {o.label: o.name for o in self.suite.observers}
        rows = []
        for case_run in self.case_runs:
            peak = float(np.max(np.abs(case_run.truth[cols.LATERAL_ACCELERATION]))) / GRAVITY
            for label, metrics in case_run.metrics.items():
                row = {
                    "suite": self.suite.name,
                    "case": case_run.case.name,
                    "observer": label,
                    "seed": case_run.seed,
                    **{name: metrics[name] for name in METRIC_NAMES},
                    "truth": case_run.case.truth,
                    "observer_type": labels[label],
                    "peak_lateral_acceleration_g": peak,
                    "cone_hits": case_run.cone_hits,
                    "cf_mean_rel_error_vs_secant_pct": metrics["cf_vs_secant"],
                    "cr_mean_rel_error_vs_secant_pct": metrics["cr_vs_secant"],
                }
                rows.append(row)
        return pd.DataFrame(rows, columns=list(RESULT_COLUMNS + EXTRA_COLUMNS))


def case_seeds(seed: int, case_name: str) -> tuple[tuple[int, ...], tuple[int, ...]]:
    """(truth process-noise seed, sensor seed) for one case, see the module docstring."""
    tag = zlib.crc32(case_name.encode())
    return (seed, tag, 0), (seed, tag, 1)


def run_suite(
    suite: Suite,
    *,
    seeds: Sequence[int] | None = None,
    observers: Sequence[str] | None = None,
    progress: Callable[[str], None] | None = None,
) -> BenchResult:
    """Run every case of ``suite`` for every seed; ``observers`` filters by label or name."""
    entries = suite.observers
    if observers:
        known = {o.label for o in entries} | {o.name for o in entries}
        unknown = [name for name in observers if name not in known]
        if unknown:
            raise ConfigError(
                f"--observer {', '.join(unknown)}: not in suite {suite.name!r}; "
                f"it has {', '.join(o.label for o in entries)}"
            )
        entries = tuple(o for o in entries if o.label in observers or o.name in observers)
    observer_classes = {o.label: get_observer(o.name) for o in entries}
    vehicle = load_vehicle(_vehicle_reference(suite))
    seeds = tuple(seeds) if seeds else suite.seeds
    sensor_settings = sensor_settings_from_mapping(suite.sensors)
    metric_settings = MetricSettings(adaptation_window=suite.adaptation_window)

    case_runs = []
    total = len(suite.cases) * len(seeds)
    for case in suite.cases:
        for seed in seeds:
            if progress:
                progress(f"[{len(case_runs) + 1}/{total}] {case.name} (seed {seed}, {case.truth})")
            truth_seed, sensor_seed = case_seeds(seed, case.name)
            maneuver, truth = simulate_case(suite, case, vehicle, truth_seed)
            log = measure(truth, sensor_settings, seed=sensor_seed)
            observer_vehicle = observer_parameters(vehicle, truth)
            truth_by_state = {c: truth[c].to_numpy() for c in truth.columns}
            runs, metrics = {}, {}
            for entry in entries:
                observer = observer_classes[entry.label].from_settings(
                    observer_vehicle, entry.settings
                )
                runs[entry.label] = observer.run(log)
                metrics[entry.label] = score(runs[entry.label], truth_by_state, metric_settings)
                metrics[entry.label].update(
                    secant_scores(runs[entry.label], truth_by_state, metric_settings)
                )
            case_runs.append(
                CaseRun(case, seed, truth, log, runs, metrics, cone_hits(maneuver, truth, vehicle),
                        maneuver)
            )  # fmt: skip
    return BenchResult(suite, vehicle, case_runs)


def secant_scores(
    run: ObserverRun, truth: dict[str, np.ndarray], settings: MetricSettings
) -> dict[str, float]:
    """Mean relative stiffness errors against the truth's instantaneous secant stiffness
    (keys cf_vs_secant, cr_vs_secant; NaN when the truth has no such column)."""
    if not all(column in truth for column in SECANT_STIFFNESS.values()):
        return {"cf_vs_secant": float("nan"), "cr_vs_secant": float("nan")}
    secant_truth = dict(truth)
    for static, secant in SECANT_STIFFNESS.items():
        secant_truth[static] = truth[secant]
    scores = score(run, secant_truth, settings)
    return {
        "cf_vs_secant": scores["cf_mean_rel_error_pct"],
        "cr_vs_secant": scores["cr_mean_rel_error_pct"],
    }


def simulate_case(
    suite: Suite, case: Case, vehicle: VehicleParameters, seed: tuple[int, ...]
) -> tuple[maneuvers.Maneuver, pd.DataFrame]:
    """Build the case's manoeuvre and truth model and simulate it."""
    maneuver = build_maneuver(case.maneuver, vehicle, suite.base_dir, where=f"case {case.name}")
    plant = make_truth_model(case.truth, vehicle)
    settings = SimulationSettings(
        sample_rate=suite.sample_rate, steer_noise_std=suite.steer_noise_std, seed=seed
    )
    return maneuver, simulate(plant, maneuver, vehicle.steering_ratio, settings)


def build_maneuver(
    spec: dict, vehicle: VehicleParameters, base_dir: Path | None, where: str = "maneuver"
) -> maneuvers.Maneuver:
    """A manoeuvre from its spec mapping, with the vehicle's geometry for closed-loop ones
    (a lane change needs the vehicle's ``body`` width for its cone layout)."""
    width = None
    if spec.get("type") == "double-lane-change":
        width = vehicle.require_body().width
    try:
        return maneuvers.from_spec(
            spec,
            wheelbase=vehicle.wheelbase,
            steering_ratio=vehicle.steering_ratio,
            vehicle_width=width,
            base_dir=base_dir,
        )
    except ValueError as exc:
        raise ConfigError(f"{where}: {exc}") from None


def observer_parameters(vehicle: VehicleParameters, truth: pd.DataFrame) -> SingleTrackParameters:
    """The vehicle as an observer sees it, nominal stiffness = the truth's reference value."""
    front = float(truth[cols.CORNERING_STIFFNESS_FRONT].iloc[0])
    rear = float(truth[cols.CORNERING_STIFFNESS_REAR].iloc[0])
    return vehicle.with_cornering_stiffness(front, rear).single_track()


def cone_hits(
    maneuver: maneuvers.Maneuver, truth: pd.DataFrame, vehicle: VehicleParameters
) -> float:
    """Cones hit on a course with cones, NaN on a manoeuvre without."""
    layout = getattr(maneuver, "cones", None)
    if layout is None or vehicle.body is None:
        return float("nan")
    body = vehicle.body
    hits = maneuvers.count_cone_hits(
        layout,
        truth[POSITION_X].to_numpy(),
        truth[POSITION_Y].to_numpy(),
        truth[YAW_ANGLE].to_numpy(),
        vehicle_width=body.width,
        vehicle_length=body.length,
        cg_to_front=body.cg_to_front_bumper,
    )
    return float(hits.count)


def _vehicle_reference(suite: Suite) -> str:
    """A vehicle name, or a path made relative to the suite file."""
    from truthsim.vehicle import builtin_vehicles

    if suite.vehicle in builtin_vehicles():
        return suite.vehicle
    return str((suite.base_dir / suite.vehicle).resolve())
