"""Training data and training for ``learned-sideslip`` (``truthsim train``).

Labelled runs come from a suite (its manoeuvre cases simulated as ``truthsim bench`` does —
truth, then sensors — and its log cases read), a study (each point's runs, as ``truthsim
study`` makes them: a domain-randomised design over road friction, sensor errors, speeds and
amplitudes) or a real log with a sideslip truth channel. The label is the sideslip the
observers would be scored against (:func:`~truthsim.pipeline.sensors.scoring_reference`: the
truth, or its INS-like copy), the inputs the sensor log. Each run becomes the causal window
features of :func:`observers.estimators.learned_sideslip.window_features`; samples below the minimum
speed, without a label, or within the first window (the padded start) are left out; every
simulated run is also learned mirrored (δ, r, a_y, β negated), so left and right turns count
alike (a recorded log is not: its car's asymmetries are its own).

The regressor is :class:`observers.estimators.learned_sideslip.ResidualBoosting`: a ridge regression
on the standardised features plus scikit-learn's ``HistGradientBoostingRegressor`` on its
residual (fixed hyper-parameters :data:`RIDGE_ALPHA`, :data:`BOOSTING_SETTINGS`, seeded). The
linear part carries the single-track physics the features encode and extrapolates with it;
the trees correct the rest within the range they were trained on and cannot run away
outside it; neither needs more than the features (docs/guide/learned-observer.md says why).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from observers.estimators.learned_sideslip import (
    FEATURES,
    MODEL_FORMAT,
    SIGNALS,
    LearnedModel,
    ResidualBoosting,
    require_learn_extra,
    window_features,
    window_samples,
)
from observers.logs.channels import ChannelMap, load_channel_map
from observers.logs.resample import median_interval, prepare_log
from observers.logs.sources import read_source
from truthsim.core import signal_names
from truthsim.errors import ConfigError
from truthsim.output.files import atomic_write
from truthsim.pipeline.log_cases import span_rows
from truthsim.pipeline.sensors import measure, scoring_reference, sensor_settings_for

#: the ridge regression's penalty on the standardised features
RIDGE_ALPHA = 1.0
#: the boosted trees' settings (module docstring)
BOOSTING_SETTINGS = {
    "loss": "squared_error",
    "learning_rate": 0.05,
    "max_iter": 200,
    "max_leaf_nodes": 31,
    "min_samples_leaf": 500,
    "l2_regularization": 1.0,
    "early_stopping": False,
}
#: the causal window's default length [s]
DEFAULT_WINDOW = 2.0
#: samples below this speed are not trained on (the observer's default min_speed) [m/s]
MIN_SPEED = 3.0
#: the log suffixes ``--data`` takes as a log (else a suite or a study)
LOG_SUFFIXES = (".csv", ".gz", ".parquet", ".mf4", ".mdf", ".mcap", ".db3")


@dataclass(frozen=True)
class LabelledRun:
    """One run to learn from: its name, the (n, 5) log signals (t, δ, u, r, a_y) on a
    regular grid, the sideslip label [rad] (NaN where none), the wheelbase [m] of the vehicle
    the observer would be given, the sample rate [Hz], and whether it is also learned mirrored
    (:func:`mirrored`: a simulated run; a recorded log keeps its car's own asymmetries, its
    sensor biases among them, and is not mirrored)."""

    name: str
    signals: np.ndarray
    sideslip: np.ndarray
    wheelbase: float
    sample_rate: float
    mirror: bool = True


@dataclass(frozen=True)
class TrainingData:
    """The labelled runs and a one-line description of where they came from."""

    runs: tuple[LabelledRun, ...]
    description: str

    @property
    def sample_rate(self) -> float:
        return self.runs[0].sample_rate


def log_run(
    path: str | Path,
    channels: ChannelMap | str | Path | None,
    wheelbase: float,
    from_s: float | None = None,
    to_s: float | None = None,
) -> LabelledRun:
    """A real log as a labelled run: read through the map, on its own median sample interval
    (short gaps interpolated, :mod:`observers.logs.resample`), cut to the span; ConfigError when the
    map names no sideslip truth channel."""
    channel_map = (
        load_channel_map(channels) if isinstance(channels, str | Path) else channels
    )
    source = read_source(path, channel_map, (signal_names.SIDESLIP,))
    truth = {channel.column for channel in source.truth}
    column = signal_names.TRUE_PREFIX + signal_names.SIDESLIP
    if column not in truth:
        raise ConfigError(
            f"--data {path}: no sideslip truth channel to learn from (the channel map's "
            "truth: sideslip: entry)"
        )
    prepared = prepare_log(source, median_interval(source.signals[0].time))
    frame = prepared.frame
    time = frame[signal_names.TIME].to_numpy(dtype=float)
    rows = span_rows(time, from_s, to_s, f"--data {path}")
    signals = frame[list(signal_names.LOG_COLUMNS)].to_numpy(dtype=float)[rows]
    rate = round(1.0 / prepared.time_step, 6)
    return LabelledRun(
        Path(path).name, signals, frame[column].to_numpy(dtype=float)[rows], wheelbase, rate,
        mirror=False,
    )


def suite_runs(suite: Any, progress: Callable[[str], None] | None = None) -> list[LabelledRun]:
    """Every (case, seed) of a suite as a labelled run: manoeuvre cases simulated (truth and
    sensors as ``truthsim bench`` makes them), log cases read through their maps."""
    from truthsim.pipeline.runner import case_seeds, simulate_case
    from truthsim.vehicle import load_vehicle

    vehicle = load_vehicle(_suite_vehicle(suite))
    runs = []
    for case in suite.cases:
        if case.log is not None:
            case_vehicle = load_vehicle(case.log.vehicle)
            runs.append(replace(
                log_run(case.log.path, case.log.channels, case_vehicle.wheelbase,
                        case.log.from_s, case.log.to_s),
                name=case.name,
            ))  # fmt: skip
            continue
        settings = sensor_settings_for(vehicle, suite.sensors, case.sensors)
        for seed in suite.seeds:
            if progress:
                progress(f"{case.name} (seed {seed})")
            truth_seed, sensor_seed = case_seeds(seed, case.name)
            _, truth_model, result = simulate_case(suite, case, vehicle, truth_seed)
            log = measure(result.truth, settings, seed=sensor_seed)
            reference = scoring_reference(result.truth, settings, sensor_seed)
            runs.append(LabelledRun(
                f"{case.name}/seed {seed}",
                log[list(signal_names.LOG_COLUMNS)].to_numpy(dtype=float),
                reference[signal_names.SIDESLIP].to_numpy(dtype=float),
                truth_model.observer_parameters().wheelbase,
                suite.sample_rate,
            ))  # fmt: skip
    return runs


def study_runs(study: Any, progress: Callable[[str], None] | None = None) -> list[LabelledRun]:
    """Every run of every point of a study as a labelled run (the truths and sensor logs of
    :func:`truthsim.study.run.run_point`, with its seeds); a point whose truth fails is
    skipped."""
    from truthsim.pipeline.runner import build_maneuver  # noqa: F401 - (study.run needs it)
    from truthsim.study.run import (
        _simulate_seeds,
        point_maneuver_spec,
        point_seeds,
        point_sensors,
        point_truth_model,
        point_vehicle,
    )

    runs = []
    points = study.points()
    for point in points:
        if progress:
            progress(f"{point.label} of {len(points)}")
        vehicle = point_vehicle(study, point)
        truth_model = point_truth_model(study, point, vehicle)
        spec = point_maneuver_spec(study, point, truth_model, vehicle)
        sensors = point_sensors(study, point, vehicle)
        simulated, _failed = _simulate_seeds(study, point, truth_model, spec, vehicle)
        for seed, result in simulated:
            sensor_seed = point_seeds(seed, point)[1]
            log = measure(result.truth, sensors, seed=sensor_seed)
            reference = scoring_reference(result.truth, sensors, sensor_seed)
            runs.append(LabelledRun(
                f"{point.label}/seed {seed}",
                log[list(signal_names.LOG_COLUMNS)].to_numpy(dtype=float),
                reference[signal_names.SIDESLIP].to_numpy(dtype=float),
                truth_model.observer_parameters().wheelbase,
                study.sample_rate,
            ))  # fmt: skip
    return runs


def _suite_vehicle(suite: Any) -> str:
    from truthsim.vehicle import builtin_vehicles

    if suite.vehicle in builtin_vehicles():
        return suite.vehicle
    return str((suite.base_dir / suite.vehicle).resolve())


def is_log(data: str | Path) -> bool:
    """Whether ``--data`` names a log (by its suffix, or a ROS 2 bag folder) rather than a
    suite or a study."""
    path = Path(data)
    return path.suffix.lower() in LOG_SUFFIXES or (path.is_dir() and any(path.glob("*.db3")))


def training_data(
    data: str | Path,
    *,
    channels: ChannelMap | str | Path | None = None,
    vehicle: Any = None,
    from_s: float | None = None,
    to_s: float | None = None,
    progress: Callable[[str], None] | None = None,
) -> TrainingData:
    """The labelled runs of ``data``: a log (``vehicle`` required: its wheelbase; optional
    span), a suite or a study (built-in name or YAML file; their own vehicle, or ``vehicle``
    instead)."""
    from truthsim.pipeline.suite import builtin_suites, load_suite
    from truthsim.study import load_study
    from truthsim.study.design import builtin_studies
    from truthsim.vehicle import VehicleParameters, load_vehicle

    if is_log(data):
        if vehicle is None:
            raise ConfigError(f"--data {data}: a log needs --vehicle (its wheelbase)")
        if not isinstance(vehicle, VehicleParameters):
            vehicle = load_vehicle(vehicle)
        run = log_run(data, channels, vehicle.wheelbase, from_s, to_s)
        span = f", {run.signals[0, 0]:g}-{run.signals[-1, 0]:g} s"
        return TrainingData((run,), f"log {Path(data).name}{span} ({vehicle.name})")
    for flag, value in (("--channels", channels), ("--from-s", from_s), ("--to-s", to_s)):
        if value is not None:
            raise ConfigError(f"{flag}: only for a log; --data {data} is a suite or a study")
    kind = _suite_or_study(data, builtin_suites(), builtin_studies())
    if kind == "suite":
        suite = load_suite(data)
        if vehicle is not None:
            suite = replace(suite, vehicle=str(vehicle))
        runs = suite_runs(suite, progress)
        seeds = ", ".join(map(str, suite.seeds))
        description = (
            f"suite {suite.name} ({len(suite.cases)} cases, seeds {seeds}, vehicle "
            f"{suite.vehicle})"
        )
    else:
        study = load_study(data)
        if vehicle is not None:
            study = replace(study, vehicle=str(vehicle))
        runs = study_runs(study, progress)
        description = (
            f"study {study.name} ({len(study.points())} points × {len(study.seeds)} seeds, "
            f"vehicle {study.vehicle})"
        )
    if not runs:
        raise ConfigError(f"--data {data}: no run to learn from")
    rates = sorted({run.sample_rate for run in runs})
    if len(rates) > 1:
        raise ConfigError(
            f"--data {data}: runs at {', '.join(f'{r:g}' for r in rates)} Hz; a model is "
            "trained at one sample rate"
        )
    return TrainingData(tuple(runs), description)


def _suite_or_study(data: str | Path, suites: list[str], studies: list[str]) -> str:
    from truthsim.config import read_yaml

    text = str(data)
    if text in suites:
        return "suite"
    if text in studies:
        return "study"
    path = Path(text)
    if not path.is_file():
        raise ConfigError(
            f"--data {text}: not a log file, a built-in suite or study, or a YAML file; "
            f"built-in suites: {', '.join(suites)}; studies: {', '.join(studies)}"
        )
    content = read_yaml(path)
    if isinstance(content, dict) and "factors" in content:
        return "study"
    if isinstance(content, dict) and "cases" in content:
        return "suite"
    raise ConfigError(f"--data {text}: a YAML file with neither 'cases' (a suite) nor "
                      "'factors' (a study)")  # fmt: skip


def mirrored(run: LabelledRun) -> LabelledRun:
    """The run driven mirror-wise: δ, r, a_y and β negated (a car's dynamics are symmetric
    left to right; the sensor errors become their mirror images, equally likely ones)."""
    signals = run.signals.copy()
    signals[:, [1, 3, 4]] *= -1.0
    return replace(run, name=f"{run.name} (mirrored)", signals=signals, sideslip=-run.sideslip)


def feature_rows(
    runs: Sequence[LabelledRun], window_s: float, min_speed: float = MIN_SPEED
) -> tuple[np.ndarray, np.ndarray]:
    """(features (N, len(FEATURES)), sideslip labels (N,)) of the usable samples of every
    run and of the mirror image of each simulated one (:func:`mirrored`; module docstring)."""
    features, labels = [], []
    for run in [*runs, *(mirrored(run) for run in runs if run.mirror)]:
        window = window_samples(window_s, run.sample_rate)
        x = window_features(run.signals[:, 1:5], run.wheelbase, window_s, run.sample_rate)
        keep = (
            (np.arange(len(x)) >= window - 1)
            & (run.signals[:, 2] >= min_speed)
            & np.isfinite(run.sideslip)
            & np.all(np.isfinite(x), axis=1)
        )
        features.append(x[keep])
        labels.append(run.sideslip[keep])
    return np.concatenate(features), np.concatenate(labels)


def fit(
    data: TrainingData,
    *,
    window_s: float = DEFAULT_WINDOW,
    seed: int = 0,
    command: str = "",
) -> LearnedModel:
    """Train the regressor on ``data`` (module docstring); the model carries its metadata."""
    require_learn_extra()
    import sklearn

    if not (math.isfinite(window_s) and 0.05 <= window_s <= 10.0):
        raise ConfigError(f"--window-s {window_s!r}: expected a number in [0.05, 10] s")
    features, labels = feature_rows(data.runs, window_s)
    if len(labels) < 100:
        raise ConfigError(
            f"{data.description}: {len(labels)} usable samples (above {MIN_SPEED:g} m/s, "
            "with a sideslip label); expected at least 100"
        )
    regressor = ResidualBoosting(RIDGE_ALPHA, BOOSTING_SETTINGS, seed).fit(features, labels)
    residual = regressor.predict(features) - labels
    metadata = {
        "signals": list(SIGNALS),
        "features": list(FEATURES),
        "window_s": float(window_s),
        "sample_rate_hz": float(data.sample_rate),
        "training_data": data.description,
        "training_runs": len(data.runs),
        "training_samples": int(len(labels)),
        "training_beta_rmse_deg": math.degrees(float(np.sqrt(np.mean(residual**2)))),
        "truthsim_version": truthsim_version(),
        "sklearn_version": sklearn.__version__,
        "command": command,
        "regressor": repr(regressor),
    }
    return LearnedModel(regressor, metadata)


def truthsim_version() -> str:
    """The installed truthsim's version (its package metadata)."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("truthsim")
    except PackageNotFoundError:  # pragma: no cover - a source tree that is not installed
        return "unknown"


def train(
    data: str | Path,
    out: str | Path,
    *,
    channels: ChannelMap | str | Path | None = None,
    vehicle: Any = None,
    from_s: float | None = None,
    to_s: float | None = None,
    window_s: float = DEFAULT_WINDOW,
    seed: int = 0,
    command: str = "",
    progress: Callable[[str], None] | None = None,
) -> LearnedModel:
    """:func:`training_data`, :func:`fit` and :func:`write_model` in one: the model is
    written to ``out`` (a ``.joblib`` file) only when training succeeded."""
    out = Path(out)
    if out.suffix != ".joblib":  # before minutes of simulation
        raise ConfigError(f"--out {out}: expected a .joblib file name")
    if out.is_dir():
        raise ConfigError(f"--out {out}: is a folder; expected a .joblib file name")
    require_learn_extra()
    found = training_data(
        data, channels=channels, vehicle=vehicle, from_s=from_s, to_s=to_s, progress=progress
    )
    if progress:
        progress(f"fitting on {found.description}")
    model = fit(found, window_s=window_s, seed=seed, command=command)
    write_model(model, out)
    return model


def write_model(model: LearnedModel, path: str | Path) -> Path:
    """Write the model file atomically (joblib, compressed); ConfigError for a path that is
    not a ``.joblib`` file."""
    joblib = require_learn_extra()
    path = Path(path)
    if path.suffix != ".joblib":
        raise ConfigError(f"--out {path}: expected a .joblib file name")
    content = {"format": MODEL_FORMAT, "metadata": model.metadata, "regressor": model.regressor}
    atomic_write(path, lambda tmp: joblib.dump(content, tmp, compress=3))
    return path
