"""The Python API: the data path of the CLI as functions for a notebook or a script.

    manoeuvre -> truth model -> sensors -> observer -> metrics (-> report)
    simulate     simulate      measure    run_observer  score     run_suite, run_study

    a measurement file (a real car's log) -> checks -> observer -> metrics, NIS report
                                             check_log  estimate

Every function takes names (a truth model, an observer, a built-in vehicle or suite) or the
objects themselves, and returns DataFrames or frozen dataclasses. The functions are thin:
they validate, call the pipeline in :mod:`truthsim.pipeline` and return its results.
The functions for a measurement file are written in :mod:`truthsim.api_logs`, the argument
checks in :mod:`truthsim.api_arguments`; all are exposed here.

Arguments are checked at the boundary, as the command line checks its options: an argument
of a wrong type is a ``TypeError`` naming the function, the argument and what it accepts
(``simulate: maneuver = None: expected a manoeuvre type name (str), a spec mapping or a
maneuvers.Maneuver``); a value of the right type that is wrong is a ``ConfigError`` (a
``ValueError``) as on the command line — seeds are integers >= 0 and distinct, a string of
observers is one name.
"""

from __future__ import annotations

import math
import numbers
import warnings
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import pandas as pd

from maneuvers import Maneuver
from observers.base import ObserverRun
from observers.estimators import rts
from observers.installed import get_observer
from observers.logs.tables import read_log, truth_columns
from observers.model import SingleTrackParameters
from observers.truth_free.divergence import DivergenceError, find_divergence
from truthsim.api_arguments import (
    PATH_TYPES,
    check_flag,
    check_frame,
    check_number,
    check_path_or_none,
    check_vehicle,
    describe,
    name_list,
    require,
    seed_list,
    seed_of,
    vehicle_of,
)
from truthsim.api_logs import (
    calibrate,
    check_log,
    estimate,
    replay,
    train,
    transfer,
    tune,
)
from truthsim.core.signal_names import (
    LATERAL_ACCELERATION,
    SPEED,
    STEER_ANGLE,
    TIME,
    TRUE_PREFIX,
    YAW_RATE,
)
from truthsim.errors import ConfigError
from truthsim.models.base import STEER_ANGLE_COMMAND
from truthsim.models.registry import make_truth_model
from truthsim.pipeline.budget import check_size, suite_size
from truthsim.pipeline.metrics import MetricSettings
from truthsim.pipeline.metrics import score as score_run
from truthsim.pipeline.runner import BenchResult, build_maneuver
from truthsim.pipeline.runner import run_suite as run_loaded_suite
from truthsim.pipeline.sensors import measure as measure_truth
from truthsim.pipeline.sensors import scoring_reference as reference_of
from truthsim.pipeline.sensors import sensor_settings_for, sensor_settings_from_mapping
from truthsim.pipeline.simulate import SimulationResult, SimulationSettings
from truthsim.pipeline.simulate import simulate_with_outcome as simulate_truth
from truthsim.pipeline.suite import (
    Suite,
    checked_body_disturbance,
    load_suite,
    road_bank_from,
    sampling_warnings,
    suite_from_mapping,
)
from truthsim.sensor_settings import SensorSettings
from truthsim.study.design import Study, load_study, study_from_mapping
from truthsim.study.execute import StudyResult
from truthsim.study.execute import run_study as run_loaded_study
from truthsim.vehicle import VehicleParameters, load_vehicle

#: the public API (also the names of :mod:`truthsim`); the functions for a measurement file
#: live in :mod:`truthsim.api_logs`
__all__ = [
    "calibrate",
    "check_log",
    "estimate",
    "load_suite",
    "load_vehicle",
    "measure",
    "replay",
    "run_observer",
    "run_study",
    "run_suite",
    "score",
    "scoring_reference",
    "simulate",
    "simulate_with_outcome",
    "train",
    "transfer",
    "tune",
]


def simulate(
    maneuver: str | Mapping[str, Any] | Maneuver,
    *,
    vehicle: VehicleParameters | str | Path = "paper-sedan",
    truth: str = "linear-single-track",
    seed: int | tuple[int, ...] = 1,
    sample_rate_hz: float = 100.0,
    steer_noise_std_deg: float = 0.03,
    base_dir: str | Path | None = None,
    road_friction: float = 1.0,
    road_bank_angle_deg: float | None = None,
    road_bank_trace: str | Path | None = None,
    body_disturbance: Mapping[str, float] | None = None,
    **maneuver_keys: Any,
) -> pd.DataFrame:
    """Drive a manoeuvre on a truth model; the ground truth at ``sample_rate_hz`` (up to the
    loss of control, if the vehicle lost it: :func:`simulate_with_outcome` also says how the
    run ended).

    maneuver: a type name (``"sine-passing"``) whose keys are given as keyword arguments
    (``speed_kph=80``), a spec mapping as in a suite file, or a :class:`maneuvers.Maneuver`;
    vehicle: a built-in name, a vehicle file or a VehicleParameters; truth: a registered truth
    model (``truthsim truth-models``); seed of the steer process noise, whose standard
    deviation is ``steer_noise_std_deg`` at the road wheel [deg] (docs/models/truth-models.md);
    base_dir: folder
    a steering trace's relative file is read from; road_friction: the road's grip relative to
    the tyre data (> 0; the 7-DOF truth scales its tyres' λμx, λμy, a linear truth takes only
    1); road_bank_angle_deg (a constant) or road_bank_trace (a CSV file of ``t [s]`` and
    ``road_bank_angle [deg]``, relative to base_dir): the road's bank, positive with the road's
    right side lower (the 7-DOF truth only; its frame then has ``road_bank_angle [rad]``);
    body_disturbance: the 7-DOF truth's unmodelled lateral force and yaw moment, a mapping
    as a suite's ``body_disturbance`` (``lateral_force_std_n``, ``lateral_force_time_s``,
    ``yaw_moment_std_n_m``, ``yaw_moment_time_s``; :mod:`truthsim.pipeline.body_disturbance`),
    None for none. Columns: the truth model's declared columns, then the steering-wheel angle, the
    commanded road-wheel angle and the target speed (:mod:`truthsim.models.base`).
    """
    return _simulate(
        "simulate", maneuver, vehicle=vehicle, truth=truth, seed=seed,
        sample_rate_hz=sample_rate_hz, steer_noise_std_deg=steer_noise_std_deg,
        base_dir=base_dir, road_friction=road_friction, road_bank_angle_deg=road_bank_angle_deg,
        road_bank_trace=road_bank_trace, body_disturbance=body_disturbance, **maneuver_keys,
    ).truth  # fmt: skip


def simulate_with_outcome(
    maneuver: str | Mapping[str, Any] | Maneuver,
    *,
    vehicle: VehicleParameters | str | Path = "paper-sedan",
    truth: str = "linear-single-track",
    seed: int | tuple[int, ...] = 1,
    sample_rate_hz: float = 100.0,
    steer_noise_std_deg: float = 0.03,
    base_dir: str | Path | None = None,
    road_friction: float = 1.0,
    road_bank_angle_deg: float | None = None,
    road_bank_trace: str | Path | None = None,
    body_disturbance: Mapping[str, float] | None = None,
    **maneuver_keys: Any,
) -> SimulationResult:
    """As :func:`simulate`, returning the truth with the run's outcome
    (:class:`~truthsim.pipeline.simulate.SimulationResult`: ``.truth``, ``.outcome``;
    ``str(result.outcome)`` is ``completed`` or ``lost control at t = 4.21 s: ...``)."""
    return _simulate(
        "simulate_with_outcome",
        maneuver,
        vehicle=vehicle,
        truth=truth,
        seed=seed,
        sample_rate_hz=sample_rate_hz,
        steer_noise_std_deg=steer_noise_std_deg,
        base_dir=base_dir,
        road_friction=road_friction,
        road_bank_angle_deg=road_bank_angle_deg,
        road_bank_trace=road_bank_trace,
        body_disturbance=body_disturbance,
        **maneuver_keys,
    )


def _simulate(
    function: str,
    maneuver: Any,
    *,
    vehicle: Any,
    truth: Any,
    seed: Any,
    sample_rate_hz: Any,
    steer_noise_std_deg: Any,
    base_dir: Any,
    road_friction: Any,
    road_bank_angle_deg: Any,
    road_bank_trace: Any,
    body_disturbance: Any,
    **maneuver_keys: Any,
) -> SimulationResult:
    require(
        function,
        "maneuver",
        maneuver,
        (str, Mapping, Maneuver),
        "a manoeuvre type name (str), a spec mapping or a maneuvers.Maneuver",
    )
    check_vehicle(function, vehicle)
    require(function, "truth", truth, (str,), "a truth model name (str)")
    seed = seed_of(function, seed)
    for argument, value in (
        ("sample_rate_hz", sample_rate_hz),
        ("steer_noise_std_deg", steer_noise_std_deg),
        ("road_friction", road_friction),
    ):
        check_number(function, argument, value)
    check_path_or_none(function, "base_dir", base_dir)
    car = vehicle_of(vehicle)
    if isinstance(maneuver, Maneuver):
        if maneuver_keys:
            raise ConfigError(
                f"simulate: manoeuvre keys {sorted(maneuver_keys)} given with a Maneuver "
                "object; give a type name or a spec mapping instead"
            )
        built = maneuver
    else:
        spec = {"type": maneuver} if isinstance(maneuver, str) else dict(maneuver)
        spec.update(maneuver_keys)
        built = build_maneuver(spec, car, Path(base_dir) if base_dir else Path.cwd())
    disturbance = checked_body_disturbance(body_disturbance, f"{function}: body_disturbance")
    settings = SimulationSettings(
        sample_rate=sample_rate_hz,
        steer_noise_std=math.radians(steer_noise_std_deg),
        seed=seed,
        body_disturbance=disturbance,
    )
    bank_dir = Path(base_dir) if base_dir else Path.cwd()
    road_bank = road_bank_from(road_bank_angle_deg, road_bank_trace, "simulate", bank_dir)
    truth_model = make_truth_model(truth, car, road_friction, road_bank)
    return simulate_truth(truth_model, built, car.steering_ratio, settings)


def _sensor_settings(
    vehicle: VehicleParameters | str | Path | None, sensor_keys: Mapping[str, float]
) -> SensorSettings:
    """The vehicle's ``sensors`` section (none without a vehicle) under ``sensor_keys``."""
    if vehicle is None:
        return sensor_settings_from_mapping(sensor_keys)
    return sensor_settings_for(vehicle_of(vehicle), sensor_keys)


def measure(
    truth: pd.DataFrame,
    *,
    seed: int | tuple[int, ...] = 1,
    vehicle: VehicleParameters | str | Path | None = None,
    **sensor_keys: float,
) -> pd.DataFrame:
    """Sample the virtual sensors (docs/models/sensors.md) from a truth frame: a log in the format
    of
    :mod:`observers.logs.tables`. sensor_keys: those of a suite's ``sensors`` mapping
    (``gyro_noise_std_deg_s=1.0``, ``accelerometer_noise_std_m_s2=0.5``, ``gyro_bias_deg_s``,
    ``accelerometer_bias_m_s2``, ``steer_angle_noise_std_deg``, ``speed_noise_std_m_s``,
    ``steer_angle_offset_deg``, ``accelerometer_position_x_m``, ``gyro_latency_s``, ...:
    :data:`truthsim.sensor_settings.SENSOR_KEYS`, ``docs/models/sensor-errors.md``), over the
    ``sensors:`` section of ``vehicle`` when one is given."""
    truth = check_frame("measure", "truth", truth, "the truth DataFrame of simulate()")
    seed = seed_of("measure", seed)
    steer = (STEER_ANGLE_COMMAND,) if STEER_ANGLE_COMMAND in truth else (STEER_ANGLE,)
    needed = (TIME, *steer, SPEED, YAW_RATE, LATERAL_ACCELERATION)
    missing = [c for c in needed if c not in truth.columns]
    if missing:
        raise ConfigError(
            f"measure: truth has no column(s) {', '.join(repr(c) for c in missing)}; expected "
            f"a truth frame of simulate() with {', '.join(repr(c) for c in needed)}"
        )
    return measure_truth(truth, _sensor_settings(vehicle, sensor_keys), seed=seed)


def scoring_reference(
    truth: pd.DataFrame,
    *,
    seed: int | tuple[int, ...] = 1,
    vehicle: VehicleParameters | str | Path | None = None,
    **sensor_keys: float,
) -> pd.DataFrame:
    """The truth to score observers against (:func:`score`), as the suites do: ``truth``
    itself, or with ``sideslip_reference_bias_deg`` / ``sideslip_reference_noise_std_deg``
    (keys as :func:`measure`'s, over the vehicle's ``sensors:`` section) a copy whose sideslip
    carries that INS-like error (:func:`truthsim.pipeline.sensors.scoring_reference`); give
    the same seed as to :func:`measure`."""
    return reference_of(truth, _sensor_settings(vehicle, sensor_keys), seed)


def run_observer(
    name: str,
    log: pd.DataFrame,
    vehicle: VehicleParameters | SingleTrackParameters | str | Path = "paper-sedan",
    *,
    truth_model: str | None = None,
    smooth: bool = False,
    **settings: Any,
) -> ObserverRun:
    """Run the registered observer ``name`` on a log (:mod:`observers.logs.tables` format).

    vehicle: what the observer is told — a built-in name, a vehicle file, VehicleParameters
    (its nominal axle stiffness) or SingleTrackParameters as they are; truth_model: tell it
    that truth model's reference stiffness instead, as the benchmark does (e.g. the 7-DOF
    truth's "actual" axle stiffness). settings: the observer's settings
    (``initial_stiffness_fraction=0.7``); smooth: the offline RTS smoother over the whole
    log instead of the causal filter (:func:`observers.estimators.rts.smooth`, EKF-type observers
    only).
    Returns the frozen :class:`ObserverRun` (``.to_frame()`` for a DataFrame of estimates and
    3σ bounds). log: a DataFrame, or the path of a CSV/Parquet file in that format (read
    strictly by :func:`observers.logs.tables.read_log`; a foreign log goes through
    :func:`estimate`).
    """
    require("run_observer", "name", name, (str,), "a registered observer name (str)")
    if isinstance(log, PATH_TYPES):
        log = read_log(log)
    require(
        "run_observer",
        "log",
        log,
        (pd.DataFrame,),
        "a log DataFrame (observers.logs.tables format) or the path of such a CSV/Parquet file",
    )
    check_vehicle("run_observer", vehicle, single_track=True)
    if truth_model is not None:
        require("run_observer", "truth_model", truth_model, (str,), "a truth model name or None")
    check_flag("run_observer", "smooth", smooth)
    if isinstance(vehicle, SingleTrackParameters):
        if truth_model is not None:
            raise ConfigError("run_observer: truth_model needs the full vehicle, not its "
                              "single-track parameters")  # fmt: skip
        parameters = vehicle
    elif truth_model is not None:
        parameters = make_truth_model(truth_model, vehicle_of(vehicle)).observer_parameters()
    else:
        parameters = vehicle_of(vehicle).single_track()
    observer = get_observer(name).from_settings(parameters, settings)
    return rts.smooth(observer, log) if smooth else observer.run(log)


def score(
    run: ObserverRun,
    truth: pd.DataFrame,
    *,
    truth_model: str | None = None,
    adaptation_window_s: float = 1.0,
    vehicle: VehicleParameters | SingleTrackParameters | str | Path | None = None,
) -> pd.Series:
    """The metrics of one observer run (:data:`truthsim.pipeline.metrics.METRICS`, those of
    kind ``"observer"``), by name; NaN where a metric does not apply. A run that diverged
    (:func:`observers.truth_free.divergence.find_divergence`; with ``vehicle``, the observer's
    vehicle,
    its stiffness is judged against that vehicle's nominal one too) is not scored: a
    :class:`~observers.truth_free.divergence.DivergenceError` says where and why.

    truth: the truth frame of :func:`simulate`, or a log whose truth columns carry the
    observer's state names or the ``true_`` prefix (as ``truthsim simulate`` writes);
    truth_model: the truth model's name, for the scores against its declared signals (the
    secant stiffness of the 7-DOF truth).
    """
    if isinstance(run, pd.DataFrame):
        raise TypeError(
            f"score: run = {describe(run)}: expected the ObserverRun of run_observer() itself, "
            "not its .to_frame()"
        )
    require("score", "run", run, (ObserverRun,), "the ObserverRun of run_observer()")
    truth = check_frame(
        "score", "truth", truth, "the truth DataFrame of simulate() or a log with true_ columns"
    )
    if truth_model is not None:
        require("score", "truth_model", truth_model, (str,), "a truth model name or None")
    check_number("score", "adaptation_window_s", adaptation_window_s)
    parameters = None
    if isinstance(vehicle, SingleTrackParameters):
        parameters = vehicle
    elif vehicle is not None:
        check_vehicle("score", vehicle, single_track=True)
        parameters = vehicle_of(vehicle).single_track()
    divergence = find_divergence(run, parameters)
    if divergence is not None:
        raise DivergenceError(run.observer, divergence)
    if len(truth) != run.time.size:
        raise ConfigError(f"score: the truth has {len(truth)} rows, the run {run.time.size}")
    if any(c.startswith(TRUE_PREFIX) for c in truth.columns):  # a log with truth columns
        names = tuple(c.removeprefix(TRUE_PREFIX) for c in truth.columns)
        columns = truth_columns(truth, names)
    else:  # a truth frame: every column is truth
        columns = {c: truth[c].to_numpy() for c in truth.columns}
    signals = None
    if truth_model is not None:
        from truthsim.models.registry import get_truth_model

        signals = get_truth_model(truth_model).signals
    settings = MetricSettings(adaptation_window=adaptation_window_s)
    return pd.Series(score_run(run, columns, settings, signals), name=run.observer)


def run_suite(
    suite: str | Path | Mapping[str, Any] | Suite,
    *,
    seeds: Sequence[int] | None = None,
    observers: Sequence[str] | None = None,
    out: str | Path | None = None,
    figures: bool = True,
    force: bool = False,
    batched: bool = False,
    yes: bool = False,
) -> BenchResult:
    """Run a benchmark suite: a built-in name, a suite file, a mapping in the suite-file
    format (relative paths from the working directory) or a loaded :class:`Suite`.

    seeds, observers: override the suite's seeds, keep only these observers (label or name);
    batched: evaluate the runs together (:func:`truthsim.pipeline.runner.run_suite`);
    out: write the report there (results.csv, results.md, time series, figures unless
    ``figures=False``), replacing the folder a previous run wrote (a folder truthsim did not
    write only with ``force=True``). Returns the :class:`BenchResult` (``.results_frame()``: the
    results.csv table). seeds: an integer >= 0 or a list of distinct ones; observers: one
    name (a string) or a list of them. yes: run a suite over the size limits
    (:mod:`truthsim.pipeline.budget`), as ``truthsim bench --yes``.
    """
    require(
        "run_suite",
        "suite",
        suite,
        (*PATH_TYPES, Mapping, Suite),
        "a built-in suite name, a suite file, a mapping in that format or a Suite",
    )
    seeds = seed_list("run_suite", seeds)
    observers = name_list("run_suite", "observers", observers)
    check_path_or_none("run_suite", "out", out)
    for argument, value in (
        ("figures", figures), ("force", force), ("batched", batched), ("yes", yes)
    ):
        check_flag("run_suite", argument, value)
    if isinstance(suite, Mapping):
        loaded = suite_from_mapping(suite, Path.cwd() / "suite.yaml")
    elif isinstance(suite, Suite):
        loaded = suite
    else:
        loaded = load_suite(suite)
    for warning in sampling_warnings(loaded.sample_rate, loaded.observers, f"suite {loaded.name}"):
        warnings.warn(warning, UserWarning, stacklevel=2)
    chosen_seeds = seeds if seeds is not None else loaded.seeds
    check_size(
        suite_size(loaded, chosen_seeds), yes=yes, flag="yes=True",
        what=f"suite {loaded.name!r} ({len(loaded.cases)} cases × {len(chosen_seeds)} seeds)",
    )  # fmt: skip
    if out is None:
        return run_loaded_suite(loaded, seeds=seeds, observers=observers, batched=batched)
    from truthsim.output.files import output_folder
    from truthsim.output.report import write_report
    from truthsim.pipeline.inputs import suite_inputs

    inputs = suite_inputs(loaded, source=suite)
    with output_folder(Path(out), kind="bench", force=force, inputs=inputs) as staging:
        result = run_loaded_suite(loaded, seeds=seeds, observers=observers, batched=batched)
        write_report(result, staging, figures=figures)
    return result


def run_study(
    study: str | Path | Mapping[str, Any] | Study,
    *,
    out: str | Path | None = None,
    workers: int | None = None,
    dask: str | None = None,
    restart: bool = False,
    figures: bool = True,
    force: bool = False,
    yes: bool = False,
) -> StudyResult:
    """Run a regime study: a built-in name, a study file, a mapping in the study-file format
    (relative paths from the working directory) or a loaded :class:`Study`
    (:mod:`truthsim.study`).

    workers: local worker processes (default every core, and at most that many, with a
    warning; 1 runs in this process — more need the ``if __name__ == "__main__":`` guard in a
    script); dask: ``"local"`` (a LocalCluster) or a scheduler address ``tcp://HOST:PORT``.
    out: the study folder — its run store keeps every finished point, so calling again
    resumes (``restart=True`` discards the stored runs), and the report (results.csv/.parquet,
    consistency.csv, breakdown.csv, study.md, figures unless ``figures=False``) is written
    there; a folder truthsim did not write only with ``force=True``, which deletes none of its
    files (docs/reference/output-folders-and-stores.md). yes: run a study over the size limits
    (:mod:`truthsim.pipeline.budget`). Without ``out`` nothing is kept or written. Returns the
    :class:`StudyResult` (``.results``, ``.consistency``: DataFrames). Ctrl-C raises
    :class:`~truthsim.study.execute.StudyInterrupted` (a KeyboardInterrupt) saying how many
    points are stored.
    """
    require(
        "run_study",
        "study",
        study,
        (*PATH_TYPES, Mapping, Study),
        "a built-in study name, a study file, a mapping in that format or a Study",
    )
    check_path_or_none("run_study", "out", out)
    if workers is not None:
        require(
            "run_study",
            "workers",
            workers,
            (numbers.Integral,),
            "a whole number of worker processes >= 1 or None",
        )
    if dask is not None:
        require(
            "run_study",
            "dask",
            dask,
            (str,),
            "'local' or a scheduler address such as 'tcp://host:8786' (str), or None",
        )
    for argument, value in (("restart", restart), ("figures", figures), ("force", force)):
        check_flag("run_study", argument, value)
    if isinstance(study, Mapping):
        loaded = study_from_mapping(study, Path.cwd() / "study.yaml")
    elif isinstance(study, Study):
        loaded = study
    else:
        loaded = load_study(study)
    for warning in sampling_warnings(loaded.sample_rate, loaded.observers, f"study {loaded.name}"):
        warnings.warn(warning, UserWarning, stacklevel=2)

    def note(message: str) -> None:
        warnings.warn(message, stacklevel=3)

    if out is None:
        return run_loaded_study(loaded, workers=workers, dask=dask, yes=yes, note=note)
    from truthsim.study.design import find_study
    from truthsim.study.report_files import write_report

    source = [find_study(study)] if isinstance(study, (str, Path)) else []
    result = run_loaded_study(
        loaded, Path(out), workers=workers, dask=dask, restart=restart, force=force, yes=yes,
        note=note, inputs=source,
    )  # fmt: skip
    write_report(result, Path(out), figures=figures, force=force)
    return result
