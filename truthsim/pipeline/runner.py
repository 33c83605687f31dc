"""The benchmark runner: suite -> (truth, sensors, observers, metrics) for every case and seed.

For each case and seed the truth model drives the manoeuvre, the sensors sample it, every
observer of the suite runs on the resulting log, and each run is scored against the truth
(:mod:`truthsim.pipeline.metrics`). Random streams: the truth's process noise and the sensors
have their own seeded Generators, derived from (seed, CRC-32 of the case name), so a case's
data do not change when other cases are added or the observers change.
"""

from __future__ import annotations

import math
import zlib
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

import maneuvers
from observers.base import Observer, ObserverRun
from observers.estimators.many_logs import run_many
from observers.installed import get_observer
from observers.truth_free.divergence import find_divergence, status_columns
from truthsim.core import signal_names
from truthsim.errors import ConfigError, SimulationError
from truthsim.models.base import POSITION_X, POSITION_Y, YAW_ANGLE, RoadBank, TruthModel
from truthsim.models.registry import make_truth_model
from truthsim.pipeline.batch import Run, can_batch, simulate_many_with_outcome
from truthsim.pipeline.log_cases import run_log_case, validate_log_case
from truthsim.pipeline.metrics import (
    RESULT_COLUMNS,
    MetricSettings,
    RunContext,
    result_values,
)
from truthsim.pipeline.sensors import measure, scoring_reference, sensor_settings_for
from truthsim.pipeline.simulate import (
    COMPLETED,
    SimulationOutcome,
    SimulationResult,
    SimulationSettings,
    simulate_with_outcome,
)
from truthsim.pipeline.suite import Case, ObserverEntry, Suite
from truthsim.pipeline.truth_checks import truth_warnings
from truthsim.vehicle import GRAVITY, VehicleParameters, builtin_vehicles, load_vehicle


@dataclass(frozen=True)
class CaseRun:
    """Everything one (case, seed) produced: the truth model that ran, its truth frame, the
    sensor log, each observer's run and each observer's result row (both by label; a row maps
    result column -> value, :data:`~truthsim.pipeline.metrics.METRICS`), and how the run
    ended (``outcome``; the truth, the log and the scores stop where it lost control).
    ``reference``: the frame the scores are against when the sensors give the sideslip an
    INS-like error (:func:`~truthsim.pipeline.sensors.scoring_reference`), None without one;
    ``truth`` is always the true truth."""

    case: Case
    seed: int
    truth_model: TruthModel
    truth: pd.DataFrame
    log: pd.DataFrame
    runs: dict[str, ObserverRun]
    metrics: dict[str, dict[str, float | str]]
    maneuver: maneuvers.Maneuver
    cone_hits: float = math.nan
    outcome: SimulationOutcome = COMPLETED
    reference: pd.DataFrame | None = None

    @property
    def scoring_reference(self) -> pd.DataFrame:
        """The frame the observers were scored against: ``reference``, else the truth."""
        return self.truth if self.reference is None else self.reference


@dataclass(frozen=True)
class BenchResult:
    """A suite's run: the suite, the vehicle and every (case, seed) in order."""

    suite: Suite
    vehicle: VehicleParameters
    case_runs: list[CaseRun]

    def results_frame(self) -> pd.DataFrame:
        """One row per (case, observer, seed); columns :data:`RESULT_COLUMNS`, in order."""
        rows = [
            {
                "suite": self.suite.name,
                "case": case_run.case.name,
                "observer": label,
                "seed": case_run.seed,
                **metrics,
            }
            for case_run in self.case_runs
            for label, metrics in case_run.metrics.items()
        ]
        return pd.DataFrame(rows, columns=list(RESULT_COLUMNS))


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
    warn: Callable[[str], None] | None = None,
    batched: bool = False,
) -> BenchResult:
    """Run every case of ``suite`` for every seed; ``observers`` filters by label or name.

    progress(label) is called before each (case, seed) — len(cases) × len(seeds) calls, a log
    case (:mod:`truthsim.pipeline.log_cases`) once, its row with the first seed;
    warn(message) for each truth warning (:mod:`truthsim.pipeline.truth_checks`), which also
    goes in results.csv, for each run that lost control (the ``outcome`` column; the
    metrics of such a run are computed on its truth up to the loss of control), and for each
    observer run that diverged (:mod:`observers.truth_free.divergence`; its row's
    ``observer_status`` is
    ``diverged`` and its observer metrics are empty).

    batched: evaluate the (case, seed) runs together — the truths of each truth model that
    can be integrated as a batch in one :func:`~truthsim.pipeline.batch.simulate_many` call,
    each observer over all logs in one :func:`~observers.estimators.many_logs.run_many` call. The
    noise
    draws and the observers' arithmetic are the same as run by run; a batched 7-DOF truth
    differs from its single run within the integration tolerance (one step size for the
    batch, :mod:`truthsim.pipeline.batch`), so the scores do too, at that level.
    """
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
    vehicle = load_vehicle(_vehicle_reference(suite))
    observer_classes = validate_suite(suite, vehicle, entries)
    seeds = tuple(seeds) if seeds else suite.seeds
    jobs = [(case, seed) for case in suite.cases if case.log is None for seed in seeds]
    simulated = _simulate_jobs(suite, vehicle, jobs, batched, progress)
    sensor_settings = {
        case.name: sensor_settings_for(vehicle, suite.sensors, case.sensors)
        for case in suite.cases
        if case.log is None
    }
    logs = [
        measure(result.truth, sensor_settings[case.name], seed=case_seeds(seed, case.name)[1])
        for (case, seed), (_, _, result) in zip(jobs, simulated, strict=True)
    ]
    runs_by_label = {
        entry.label: _observe(observer_classes[entry.label], entry, simulated, logs, batched)
        for entry in entries
    }
    metric_settings = MetricSettings(adaptation_window=suite.adaptation_window)
    case_runs = []
    for index, ((case, seed), (maneuver, truth_model, result)) in enumerate(
        zip(jobs, simulated, strict=True)
    ):
        truth, outcome = result.truth, result.outcome
        reference = scoring_reference(
            truth, sensor_settings[case.name], case_seeds(seed, case.name)[1]
        )
        truth_by_state = {c: reference[c].to_numpy() for c in reference.columns}
        warnings = truth_warnings(truth_model, truth, maneuver)
        for warning in warnings:
            if warn:
                warn(f"case {case.name}, seed {seed}: {warning}")
        if outcome.lost_control and warn:
            warn(f"case {case.name}, seed {seed}: {outcome} (scored up to there)")
        values = case_values(
            case.truth, truth_model, result, maneuver, vehicle, case.road_friction, warnings
        )
        hits = values["cone_hits"]
        runs, metrics = {}, {}
        parameters = truth_model.observer_parameters()
        for entry in entries:
            run = runs_by_label[entry.label][index]
            divergence = find_divergence(run, parameters)
            if divergence is not None and warn:
                warn(f"case {case.name}, seed {seed}: {entry.label} {divergence} (not scored)")
            context = RunContext(
                run,
                truth_by_state,
                metric_settings,
                truth_model.signals,
                {**values, "observer_type": entry.name, **status_columns(divergence)},
            )
            runs[entry.label] = run
            metrics[entry.label] = result_values(context, divergence is not None)
        case_runs.append(
            CaseRun(
                case,
                seed,
                truth_model,
                truth,
                logs[index],
                runs,
                metrics,
                maneuver,
                hits,
                outcome,
                None if reference is truth else reference,
            )  # fmt: skip
        )
    for case in suite.cases:  # a log case runs once: a recorded log has no seed
        if case.log is not None:
            if progress:
                progress(f"{case.name} (log)")
            truth_model, truth, log, runs, metrics, maneuver = run_log_case(
                case, entries, observer_classes, metric_settings, warn
            )
            case_runs.append(CaseRun(
                case, seeds[0], truth_model, truth, log, runs, metrics, maneuver,
            ))  # type: ignore[arg-type]  # fmt: skip
    order = {case.name: i for i, case in enumerate(suite.cases)}
    case_runs.sort(key=lambda case_run: order[case_run.case.name])  # stable: seeds in order
    return BenchResult(suite, vehicle, case_runs)


def _simulate_jobs(
    suite: Suite,
    vehicle: VehicleParameters,
    jobs: list[tuple[Case, int]],
    batched: bool,
    progress: Callable[[str], None] | None,
) -> list[tuple[maneuvers.Maneuver, TruthModel, SimulationResult]]:
    """(manoeuvre, truth model, truth and outcome) of every (case, seed), in order: one by
    one, or (``batched``) the batchable jobs of each (truth model, road friction) in one
    simulate_many call. A solver failure is a SimulationError naming the case(s) and seed(s)."""
    results: list = [None] * len(jobs)
    groups: dict[tuple[str, float, RoadBank | None], list[int]] = {}
    for index, (case, seed) in enumerate(jobs):
        if progress:
            progress(f"{case.name} (seed {seed}, {case.truth})")
        if batched:
            key = (case.truth, case.road_friction, case.road_bank)
            groups.setdefault(key, []).append(index)
        else:
            results[index] = simulate_case(suite, case, vehicle, case_seeds(seed, case.name)[0])
    for (name, road_friction, road_bank), indices in groups.items():
        truth_model = make_truth_model(name, vehicle, road_friction, road_bank)
        members = []
        for index in indices:
            case, seed = jobs[index]
            maneuver = build_maneuver(
                case.maneuver, vehicle, suite.base_dir, where=f"case {case.name}"
            )
            settings = SimulationSettings(
                sample_rate=suite.sample_rate,
                steer_noise_std=suite.steer_noise_std,
                seed=case_seeds(seed, case.name)[0],
                body_disturbance=suite.body_disturbance,
            )
            members.append((index, maneuver, settings))
        where = ", ".join(f"case {jobs[i][0].name} (seed {jobs[i][1]})" for i in indices)
        try:
            if can_batch(truth_model) and len(members) > 1:
                outcomes = simulate_many_with_outcome(
                    truth_model, [Run(m, s) for _, m, s in members], vehicle.steering_ratio
                )
            else:
                outcomes = [
                    simulate_with_outcome(truth_model, m, vehicle.steering_ratio, s)
                    for _, m, s in members
                ]
        except SimulationError as exc:
            raise SimulationError(f"{where}: {exc}") from exc
        for (index, maneuver, _), result in zip(members, outcomes, strict=True):
            results[index] = (maneuver, truth_model, result)
    return results


def _observe(
    observer_class: type[Observer],
    entry: ObserverEntry,
    simulated: list[tuple[maneuvers.Maneuver, TruthModel, SimulationResult]],
    logs: list[pd.DataFrame],
    batched: bool,
) -> list[ObserverRun]:
    """One observer's run on every log, one by one or (``batched``) in one run_many call."""
    parameters = [truth_model.observer_parameters() for _, truth_model, _ in simulated]
    if batched:
        return run_many(observer_class, parameters, entry.settings, logs)
    return [
        observer_class.from_settings(vehicle, entry.settings).run(log)
        for vehicle, log in zip(parameters, logs, strict=True)
    ]


def validate_suite(
    suite: Suite, vehicle: VehicleParameters, entries: Sequence[ObserverEntry]
) -> dict[str, type[Observer]]:
    """Check everything a run will need before the first case runs (so a typo in the last
    case is not found minutes later): each case's manoeuvre and truth model can be built for
    ``vehicle``, each observer is registered and takes its settings with every case's
    observer parameters. Returns the observer classes by label."""
    observer_classes = {o.label: get_observer(o.name) for o in entries}
    for case in suite.cases:
        if case.log is not None:
            validate_log_case(case, entries, observer_classes)
            continue
        build_maneuver(case.maneuver, vehicle, suite.base_dir, where=f"case {case.name}")
        truth_model = make_truth_model(case.truth, vehicle, case.road_friction, case.road_bank)
        sensor_settings_for(vehicle, suite.sensors, case.sensors)
        parameters = truth_model.observer_parameters()
        for entry in entries:
            observer_classes[entry.label].from_settings(parameters, entry.settings)
    return observer_classes


def simulate_case(
    suite: Suite, case: Case, vehicle: VehicleParameters, seed: tuple[int, ...]
) -> tuple[maneuvers.Maneuver, TruthModel, SimulationResult]:
    """Build the case's manoeuvre and truth model (on the case's road friction) and simulate
    it; a solver failure is a SimulationError that names the case and the seed."""
    maneuver = build_maneuver(case.maneuver, vehicle, suite.base_dir, where=f"case {case.name}")
    truth_model = make_truth_model(case.truth, vehicle, case.road_friction, case.road_bank)
    settings = SimulationSettings(
        sample_rate=suite.sample_rate, steer_noise_std=suite.steer_noise_std, seed=seed,
        body_disturbance=suite.body_disturbance,
    )  # fmt: skip
    try:
        result = simulate_with_outcome(truth_model, maneuver, vehicle.steering_ratio, settings)
    except SimulationError as exc:
        raise SimulationError(f"case {case.name} (seed {seed[0]}): {exc}") from exc
    return maneuver, truth_model, result


def build_maneuver(
    spec: dict, vehicle: VehicleParameters, base_dir: Path | None, where: str = "maneuver"
) -> maneuvers.Maneuver:
    """A manoeuvre from its spec mapping, with the vehicle's geometry for closed-loop ones
    (the body width, where the vehicle file has a ``body`` section, for cone layouts)."""
    try:
        return maneuvers.from_spec(
            spec,
            wheelbase=vehicle.wheelbase,
            steering_ratio=vehicle.steering_ratio,
            vehicle_width=vehicle.body.width if vehicle.body is not None else None,
            base_dir=base_dir,
        )
    except ValueError as exc:
        raise ConfigError(f"{where}: {exc}") from None


def case_values(
    truth_name: str,
    truth_model: TruthModel,
    result: SimulationResult,
    maneuver: maneuvers.Maneuver,
    vehicle: VehicleParameters,
    road_friction: float,
    warnings: Sequence[str],
) -> dict[str, float | str]:
    """The ``kind="case"`` result columns of one run (besides ``observer_type``): what the
    truth did, whichever observer watched it (:data:`~truthsim.pipeline.metrics.METRICS`)."""
    truth = result.truth
    peak_g = peak_lateral_acceleration_g(truth)
    return {
        "truth": truth_name,
        "peak_lateral_acceleration_g": peak_g,
        "cone_hits": cone_hits(maneuver, truth, vehicle),
        "truth_warnings": "; ".join(warnings),
        "road_friction": road_friction,
        "peak_friction_utilisation": peak_friction_utilisation(truth_model, truth),
        "peak_lateral_acceleration_per_friction": peak_g / road_friction,
        "outcome": str(result.outcome),
    }


def peak_lateral_acceleration_g(truth: pd.DataFrame) -> float:
    """max |a_y| of a truth frame [g]."""
    return float(np.max(np.abs(truth[signal_names.LATERAL_ACCELERATION]))) / GRAVITY


def peak_friction_utilisation(truth_model: TruthModel, truth: pd.DataFrame) -> float:
    """The largest friction utilisation of any wheel over the run [-], from the truth model's
    declared utilisation columns (:attr:`~truthsim.models.base.TruthSignals.friction_utilisation`;
    the 7-DOF truth: √(F_x² + F_y²) / (μ_peak F_z) with μ_peak of the road-scaled tyre); NaN for a
    model without them."""
    columns = list(truth_model.signals.friction_utilisation)
    if not columns:
        return math.nan
    return float(np.nanmax(truth[columns].to_numpy(dtype=float)))


def cone_hits(
    maneuver: maneuvers.Maneuver, truth: pd.DataFrame, vehicle: VehicleParameters
) -> float:
    """Cones hit on a course with cones, NaN on a manoeuvre without."""
    layout = getattr(maneuver, "cones", None)
    if layout is None or vehicle.body is None:
        return math.nan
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
    if suite.vehicle in builtin_vehicles():
        return suite.vehicle
    return str((suite.base_dir / suite.vehicle).resolve())
