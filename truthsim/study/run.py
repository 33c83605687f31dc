"""One study point: its Monte Carlo runs — truth, sensors, every observer — and their scores.

:func:`run_point` is a plain function of (study, point) and returns plain data, so it runs
the same in this process, in a worker process or on a Dask worker, and a point's numbers do
not depend on where or with what else it ran. Its random streams come from (seed, CRC-32 of
the point's key), as a suite case's come from its name
(:func:`truthsim.pipeline.runner.case_seeds`).

A run that fails — the truth's solver gives up, an observer raises or diverges
(:mod:`observers.truth_free.divergence`: its metrics are then empty and it is left out of the
consistency
summary) — is a row with ``status`` ``failed`` or ``diverged`` and its ``reason``, not the end
of the study; a
truth that lost control (low friction, a spin) is scored on the part before, with its outcome
in the ``outcome`` column.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import time as clock
import zlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from maneuvers import Maneuver
from observers.base import ObserverRun
from observers.estimators.many_logs import run_many
from observers.installed import get_observer
from observers.model import SingleTrackParameters
from observers.truth_free.divergence import find_divergence, status_columns
from truthsim.errors import ConfigError
from truthsim.models.base import TruthModel
from truthsim.models.registry import make_truth_model
from truthsim.pipeline.batch import Run, can_batch, simulate_many_with_outcome
from truthsim.pipeline.metrics import MetricSettings, RunContext, result_values
from truthsim.pipeline.runner import build_maneuver, case_values
from truthsim.pipeline.sensors import (
    SensorSettings,
    measure,
    scoring_reference,
    sensor_settings_for,
)
from truthsim.pipeline.simulate import SimulationResult, SimulationSettings, simulate_with_outcome
from truthsim.pipeline.truth_checks import truth_warnings
from truthsim.study.design import SENSOR_KEY_FACTORS, Point, Study
from truthsim.study.monte_carlo_consistency import monte_carlo_consistency
from truthsim.study.steering import steering_for_lateral_acceleration
from truthsim.vehicle import (
    GRAVITY,
    VehicleParameters,
    builtin_vehicles,
    load_vehicle,
    resolve_tyre_file,
)

#: the columns of a study's results table that identify a row, then the point's status
KEY_COLUMNS = ("study", "point", "observer", "seed")
STATUS_COLUMNS = ("status", "reason")


@dataclass(frozen=True)
class PointResult:
    """What one point produced: ``rows`` (one per observer and seed, the results table's
    columns), ``consistency`` (one per observer: ANEES/ANIS verdicts) and ``series`` (per
    observer label: time [s], ANEES_k, ANIS_k and runs present — the consistency figure),
    and the wall time of the point [s]."""

    index: int
    key: str
    rows: list[dict[str, Any]]
    consistency: list[dict[str, Any]]
    series: dict[str, np.ndarray] = field(default_factory=dict)
    seconds: float = 0.0


def point_seeds(seed: int, point: Point) -> tuple[tuple[int, ...], tuple[int, ...]]:
    """(truth process-noise seed, sensor seed) of one run of ``point``."""
    tag = zlib.crc32(point.key.encode())
    return (seed, tag, 0), (seed, tag, 1)


def point_vehicle(study: Study, point: Point) -> VehicleParameters:
    """The study's vehicle with the point's ``tyres`` (``FILE`` or ``FRONT|REAR``, resolved
    like a vehicle file's tyre names: relative to the study file, then ``tyres/data``)."""
    return _vehicle(study.vehicle, str(study.base_dir), point.value("tyres"))


def point_truth_model(study: Study, point: Point, vehicle: VehicleParameters) -> TruthModel:
    """The study's truth model of ``vehicle`` (:func:`point_vehicle`) on the point's road."""
    road_friction = point.value("road_friction", 1.0)
    return _truth_model(study.truth, study.vehicle, str(study.base_dir), point.value("tyres"),
                        road_friction)  # fmt: skip


# A study builds the same few vehicles and truth models (one per tyre set and road) for
# hundreds of points; each process builds each once (the registries cache their entry
# points). Both are immutable in use: a truth model keeps no state between runs (its state is
# the integrated vector).
@functools.lru_cache(maxsize=64)
def _vehicle(reference: str, base_dir: str, tyres: str | None) -> VehicleParameters:
    if reference not in builtin_vehicles():
        reference = str((Path(base_dir) / reference).resolve())
    vehicle = load_vehicle(reference)
    if tyres is None:
        return vehicle
    front, _, rear = tyres.partition("|")
    data = dataclasses.replace(
        vehicle.require_two_track(),
        tyre_front=resolve_tyre_file(front, Path(base_dir), "factors.tyres"),
        tyre_rear=resolve_tyre_file(rear or front, Path(base_dir), "factors.tyres"),
    )
    return dataclasses.replace(vehicle, two_track=data)


@functools.lru_cache(maxsize=64)
def _truth_model(
    truth: str, reference: str, base_dir: str, tyres: str | None, road_friction: float
) -> TruthModel:
    return make_truth_model(
        truth, _vehicle(reference, base_dir, tyres), road_friction=road_friction
    )


def point_maneuver_spec(
    study: Study, point: Point, truth_model: TruthModel, vehicle: VehicleParameters
) -> dict[str, Any]:
    """The manoeuvre spec of ``point``: its named manoeuvre with the point's speed and
    steering amplitude (a steering-wheel angle, or the one that reaches the target a_y)."""
    spec = dict(study.maneuvers[point.value("maneuver")])
    amplitude_key = (
        "amplitude_deg" if "amplitude_deg" in _spec_keys(spec) else ("steering_wheel_angle_deg")
    )
    speed_kph = point.value("speed_kph")
    if speed_kph is not None:
        spec["speed_kph"] = speed_kph
    if point.value("steering_wheel_angle_deg") is not None:
        spec[amplitude_key] = point.value("steering_wheel_angle_deg")
    target = point.value("target_lateral_acceleration_mu_g")
    if target is not None:
        if "speed_kph" not in spec:
            raise ConfigError(
                f"maneuver {point.value('maneuver')}: target_lateral_acceleration_mu_g needs "
                "a speed_kph (in the manoeuvre or as a factor)"
            )
        road_friction = point.value("road_friction", 1.0)
        amplitude = steering_for_lateral_acceleration(
            truth_model,
            vehicle.steering_ratio,
            float(spec["speed_kph"]) / 3.6,
            target * road_friction * GRAVITY,
        )
        spec[amplitude_key] = math.degrees(amplitude.steering_wheel_angle)
    return spec


def maneuver_duration(study: Study, name: str) -> float:
    """The length [s] of the study's manoeuvre ``name`` at the lowest speed it is driven at
    (a closed-loop course takes longest there); 0 when it cannot be built (the study's own
    check then says why)."""
    spec = dict(study.maneuvers[name])
    speeds = study.factors.get("speed_kph")
    if speeds is not None:
        spec["speed_kph"] = speeds.minimum if hasattr(speeds, "minimum") else min(speeds)
    for key in ("steering_wheel_angle_deg", "amplitude_deg"):  # any amplitude: same length
        if key in _spec_keys(spec):
            spec.setdefault(key, 1.0)
    try:
        vehicle = _vehicle(study.vehicle, str(study.base_dir), None)
        return float(build_maneuver(spec, vehicle, study.base_dir).duration)
    except (ConfigError, ValueError, OSError):
        return 0.0


def _spec_keys(spec: dict[str, Any]) -> set[str]:
    """The keys the spec's manoeuvre type takes."""
    from maneuvers.factory import MANEUVER_TYPES

    kind = MANEUVER_TYPES.get(spec.get("type"))
    return {key.name for key in kind.keys} if kind is not None else set()


def point_sensors(study: Study, point: Point, vehicle: VehicleParameters) -> SensorSettings:
    """The vehicle file's sensors, overridden by the study's and by the point's sensor-key
    factors (:data:`~truthsim.study.design.SENSOR_KEY_FACTORS`), with the point's noise scale
    and biases."""
    factors = {key: point.value(key) for key in SENSOR_KEY_FACTORS if point.value(key) is not None}
    base = sensor_settings_for(vehicle, study.sensors, factors)
    scale = point.value("sensor_noise_scale", 1.0)
    gyro_bias = point.value("gyro_bias_deg_s")
    accelerometer_bias = point.value("accelerometer_bias_m_s2")
    return dataclasses.replace(
        base,
        gyro_noise_std=base.gyro_noise_std * scale,
        accelerometer_noise_std=base.accelerometer_noise_std * scale,
        gyro_bias=base.gyro_bias if gyro_bias is None else math.radians(gyro_bias),
        accelerometer_bias=(
            base.accelerometer_bias if accelerometer_bias is None else accelerometer_bias
        ),
    )


def point_observer_parameters(
    parameters: SingleTrackParameters, point: Point
) -> SingleTrackParameters:
    """The observers' model with the point's mismatch (mass, yaw inertia, CG position as ± %,
    stiffness prior) applied to the truth's own single-track parameters."""
    shift = point.value("cg_position_error_pct", 0.0) / 100.0 * parameters.wheelbase
    if not shift < parameters.cg_to_front_axle or not -shift < parameters.cg_to_rear_axle:
        raise ConfigError(
            f"cg_position_error_pct = {point.value('cg_position_error_pct')}: moves the CG "
            "beyond an axle"
        )
    stiffness = 1.0 + point.value("stiffness_prior_error_pct", 0.0) / 100.0
    return SingleTrackParameters(
        mass=parameters.mass * (1.0 + point.value("mass_error_pct", 0.0) / 100.0),
        yaw_inertia=parameters.yaw_inertia
        * (1.0 + point.value("yaw_inertia_error_pct", 0.0) / 100.0),
        cg_to_front_axle=parameters.cg_to_front_axle - shift,
        cg_to_rear_axle=parameters.cg_to_rear_axle + shift,
        cornering_stiffness_front=parameters.cornering_stiffness_front * stiffness,
        cornering_stiffness_rear=parameters.cornering_stiffness_rear * stiffness,
    )


def check_point(study: Study, point: Point) -> None:
    """Build everything ``point`` needs without running it (a study is checked whole before
    its first run): vehicle, truth model, manoeuvre, sensors, observers with their settings."""
    vehicle = point_vehicle(study, point)
    truth_model = point_truth_model(study, point, vehicle)
    spec = point_maneuver_spec(study, point, truth_model, vehicle)
    build_maneuver(spec, vehicle, study.base_dir, where="maneuver")
    point_sensors(study, point, vehicle)
    parameters = point_observer_parameters(truth_model.observer_parameters(), point)
    for entry in study.observers:
        get_observer(entry.name).from_settings(parameters, entry.settings)


def run_point(study: Study, point: Point) -> PointResult:
    """Every Monte Carlo run of ``point`` (module docstring)."""
    started = clock.perf_counter()
    vehicle = point_vehicle(study, point)
    truth_model = point_truth_model(study, point, vehicle)
    spec = point_maneuver_spec(study, point, truth_model, vehicle)
    maneuver = build_maneuver(spec, vehicle, study.base_dir, where="maneuver")  # for cone hits
    sensors = point_sensors(study, point, vehicle)
    parameters = point_observer_parameters(truth_model.observer_parameters(), point)
    road_friction = point.value("road_friction", 1.0)
    factor_values = {name: value for name, value in point.values}

    simulated, failed = _simulate_seeds(study, point, truth_model, spec, vehicle)
    logs = [measure(s.truth, sensors, seed=point_seeds(seed, point)[1]) for seed, s in simulated]
    references = [
        scoring_reference(s.truth, sensors, point_seeds(seed, point)[1]) for seed, s in simulated
    ]
    truths = [{c: r[c].to_numpy() for c in r.columns} for r in references]
    metric_settings = MetricSettings(adaptation_window=study.adaptation_window)

    rows: list[dict[str, Any]] = []
    consistency: list[dict[str, Any]] = []
    series: dict[str, np.ndarray] = {}
    base = {"study": study.name, "point": point.label}
    for entry in study.observers:
        observer_class = get_observer(entry.name)
        runs: list[ObserverRun | None] = [None] * len(simulated)
        errors: list[str] = [""] * len(simulated)
        if simulated:
            try:
                runs = list(run_many(observer_class, parameters, entry.settings, logs))
            except Exception as exc:  # noqa: BLE001 - recorded per run, see the docstring
                errors = [f"observer: {type(exc).__name__}: {exc}"] * len(simulated)
        for seed in study.seeds:
            if seed in failed:
                rows.append(
                    {**base, "observer": entry.label, "seed": seed, **factor_values,
                     "status": "failed", "reason": failed[seed]}
                )  # fmt: skip
        for i, (seed, simulation) in enumerate(simulated):
            row = {**base, "observer": entry.label, "seed": seed, **factor_values}
            run = runs[i]
            if run is None:
                rows.append({**row, "status": "failed", "reason": errors[i]})
                continue
            divergence = find_divergence(run, parameters)
            if divergence is not None:
                runs[i] = None  # not an estimate: left out of the consistency summary too
            values = {**case_values(
                study.truth, truth_model, simulation, maneuver, vehicle, road_friction,
                truth_warnings(truth_model, simulation.truth, maneuver),
            ), "observer_type": entry.name, **status_columns(divergence)}  # fmt: skip
            context = RunContext(run, truths[i], metric_settings, truth_model.signals, values)
            row.update(status=values["observer_status"], reason=values["divergence"])
            row.update(result_values(context, divergence is not None))
            rows.append(row)
        finished = [(run, truths[i]) for i, run in enumerate(runs) if run is not None]
        if finished:
            result = monte_carlo_consistency(
                [r for r, _ in finished], [t for _, t in finished], study.adaptation_window
            )
            consistency.append(
                {**base, "observer": entry.label, **factor_values, **result.summaries()}
            )
            series[entry.label] = result.series()
    rows.sort(key=lambda row: (_observer_order(study, row["observer"]), row["seed"]))
    return PointResult(
        point.index, point.key, rows, consistency, series, clock.perf_counter() - started
    )


def _simulate_seeds(
    study: Study,
    point: Point,
    truth_model: TruthModel,
    spec: dict[str, Any],
    vehicle: VehicleParameters,
) -> tuple[list[tuple[int, SimulationResult]], dict[int, str]]:
    """The truth of every seed of ``point``: ([(seed, result)], {seed: why it failed}).

    The seeds run as one batch (:func:`~truthsim.pipeline.batch.simulate_many_with_outcome`,
    2.1-2.4 times faster than one by one for the 5 seeds of ``regimes``) when the truth model
    can be batched; the batch is the point's own, so its numbers do not depend on the other
    points or the executor. If the batch fails, each seed runs alone, so that a failure is the
    row of the seed that failed."""
    settings = [
        SimulationSettings(
            sample_rate=study.sample_rate,
            steer_noise_std=study.steer_noise_std,
            seed=point_seeds(seed, point)[0],
            body_disturbance=study.body_disturbance,
        )
        for seed in study.seeds
    ]

    def maneuver() -> Maneuver:  # one per run: a closed-loop driver has state
        return build_maneuver(spec, vehicle, study.base_dir, where="maneuver")

    if can_batch(truth_model) and len(settings) > 1:
        try:
            runs = [Run(maneuver(), s) for s in settings]
            results = simulate_many_with_outcome(truth_model, runs, vehicle.steering_ratio)
        except Exception:  # noqa: BLE001 - every seed is tried alone below
            pass
        else:
            return list(zip(study.seeds, results, strict=True)), {}
    simulated, failed = [], {}
    for seed, run_settings in zip(study.seeds, settings, strict=True):
        try:
            result = simulate_with_outcome(
                truth_model, maneuver(), vehicle.steering_ratio, run_settings
            )
        except Exception as exc:  # noqa: BLE001 - a failed run is a row (module docstring)
            failed[seed] = f"truth: {type(exc).__name__}: {exc}"
            continue
        simulated.append((seed, result))
    return simulated, failed


def _observer_order(study: Study, label: str) -> int:
    return [o.label for o in study.observers].index(label)
