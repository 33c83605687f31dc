"""Benchmark suites: YAML files naming truth, vehicle, manoeuvres, sensors, seeds, observers.

A suite file (see ``benchmarks/suites/paper-linear.yaml`` for a complete one)::

    name: paper-linear                 # defaults to the file name
    description: one line
    truth: linear-single-track         # a truthsim.models.registry name; a case may override it
    vehicle: paper-sedan               # built-in name or path (relative to the suite file)
    seeds: [1]
    sample_rate_hz: 100                # optional, default 100
    steer_noise_std_deg: 0.03          # optional: truth process noise on the road-wheel angle
    adaptation_window_s: 1.0           # optional, metrics window (docs/guide/suites.md)
    sensors: {gyro_noise_std_deg_s: 1.0, accelerometer_noise_std_m_s2: 0.5}   # optional
    body_disturbance:                  # optional: the 7-DOF truth's body disturbance (below)
      {lateral_force_std_n: 400, lateral_force_time_s: 1.2, yaw_moment_std_n_m: 300,
       yaw_moment_time_s: 0.5}
    observers:
      - name: adaptive-ekf             # a registered observer
        label: adaptive-ekf            # optional: the name in results (to run one observer twice)
        settings: {initial_stiffness_fraction: 0.7}   # or a settings file: tuned/NAME.yaml
    cases:
      - name: sine-passing-80kph
        truth: linear-single-track     # optional override
        maneuver: {type: sine-passing, speed_kph: 80}
        road_friction: 1.0             # optional, default 1 (a number > 0, see below)
        road_bank_angle_deg: 0.0       # optional, the road's constant bank (see below)
        sensors: {gyro_latency_s: 0.02}   # optional, overrides the suite's sensors key by key
        paper: {adaptive-ekf: {beta_rmse_deg: 0.02}}   # optional reference values (results.md)
      - name: track-second-half        # a real log instead of a manoeuvre (below)
        log: ../../examples/real-log/data/stanford_track_20140222_part1.csv
        channels: ../../examples/real-log/stanford-track.channels.yaml
        vehicle: stanford-track-car    # optional, default the suite's vehicle
        from_s: 275.0                  # optional span [s of the log's own time], both ends in
        to_s: 399.99

A **log case** (``log:`` instead of ``maneuver:``) runs every observer on a recorded log,
read through its channel map as ``truthsim estimate`` reads it, cut to ``from_s ≤ t ≤ to_s``
and scored against the map's truth channels — except a truth channel that is the file
channel of a measured signal (a map's ``truth: yaw_rate`` that names the gyro itself): that
is the measurement, not a truth, and is not scored. Relative paths (log, map, vehicle file)
are resolved against the suite file. A log case has no seed (it is run once, its row carries
the suite's first seed), no truth model (``truth`` is ``log``), and takes none of the
manoeuvre keys (truth, road friction, bank, sensors); the observers are given the single-track
parameters of the case's vehicle (docs/guide/suites.md, log cases).

``road_friction`` is the road's grip relative to the tyre data: the 7-DOF truth scales both
tyres' Magic Formula peak-friction factors λμx, λμy (LMUX, LMUY) by it — so μx, μy, the peak
forces Dx, Dy and the vertical shifts SVx, SVy — and keeps the slip stiffnesses Kxκ, Kyα (the
cornering stiffness) as they are. A truth without friction-limited tyres (the linear
single-track ones) refuses a value other than 1. A run that loses control (spins, slides an
axle, :mod:`truthsim.pipeline.simulate`) ends there: results.csv says so in ``outcome`` and
its metrics are computed on the truth up to that moment.

``sensors`` (suite and case): the sensor error model in the keys of
:data:`truthsim.sensor_settings.SENSOR_KEYS` (noise, bias and its random walk, latency per
channel, steer offset, accelerometer lever arm, the INS-like error of the scored sideslip;
``docs/models/sensor-errors.md``). The vehicle file's ``sensors:`` section comes first, the
suite's mapping overrides it key by key, a case's overrides both.

``road_bank_angle_deg`` [deg]: the road's bank under the car, ISO 8855 roll sense (positive:
the road's right side lower), constant over the case; ``road_bank_trace``: a CSV file
(relative to the suite file) with the columns ``t [s]`` and ``road_bank_angle [deg]``, the
bank over time (linear between the rows, the ends held). Either one, for a truth model that
takes a road bank (``two-track-7dof``, :mod:`truthsim.models.two_track`).

``body_disturbance`` (suite): an unmodelled lateral force F_d at the CG and yaw moment M_d,
two stationary first-order Gauss-Markov processes of standard deviation ``lateral_force_std_n``
[N] / ``yaw_moment_std_n_m`` [N m] and correlation time ``lateral_force_time_s`` /
``yaw_moment_time_s`` [s] (each key optional, default 0; a σ > 0 needs its τ > 0), drawn
per run from the run's truth seed on a stream of their own and added to the body equations
of every simulated case (:mod:`truthsim.pipeline.body_disturbance`). Only a truth with body
equations takes it (``two-track-7dof``); absent (the default): none.

Observers are given the vehicle's single-track parameters with the nominal axle stiffness set
to the truth's reference stiffness (the linear truth's own values; for the 7-DOF truth the
sum of the tyres' Kyα at static load, docs/models/truth-models.md), so "started 30 % low" means 30 %
below the
truth. Built-in suites live in ``benchmarks/suites`` (also shipped inside the package).
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from truthsim.config import read_yaml
from truthsim.core.checks import near_miss, number
from truthsim.errors import ConfigError
from truthsim.models.base import RoadBank, checked_road_friction
from truthsim.models.registry import get_truth_model, truth_model_names
from truthsim.pipeline.body_disturbance import BODY_DISTURBANCE_KEYS, BodyDisturbance
from truthsim.pipeline.metrics import METRICS_BY_NAME
from truthsim.sensor_settings import checked_sensor_mapping

# an installed wheel carries the suites in truthsim/suites; a source checkout (editable
# install) reads them from benchmarks/suites
PACKAGED_SUITES = Path(__file__).parents[1] / "suites"
SOURCE_SUITES = Path(__file__).resolve().parents[2] / "benchmarks" / "suites"
DEFAULT_SUITE = "paper-linear"
# the real track log and its channel map, likewise (``real-log:FILE`` in a log case)
PACKAGED_REAL_LOG = Path(__file__).parents[1] / "real_log"
SOURCE_REAL_LOG = Path(__file__).resolve().parents[2] / "examples" / "real-log"


@dataclass(frozen=True)
class ObserverEntry:
    """One observer of a suite: registered name, result label, settings mapping, and the
    settings file it was read from (``settings: FILE``; None for an inline mapping)."""

    name: str
    label: str
    settings: dict[str, Any] = field(default_factory=dict)
    settings_file: Path | None = None


@dataclass(frozen=True)
class LogCase:
    """A recorded log as a suite case: its file and channel map (None: the file's columns
    carry our names), the vehicle (a built-in name or an absolute path) and the span
    [s, the log's own time; None: its start or end]."""

    path: Path
    channels: Path | None
    vehicle: str
    from_s: float | None = None
    to_s: float | None = None


#: the ``truth`` of a log case (results.csv's ``truth`` column)
LOG_TRUTH = "log"


@dataclass(frozen=True)
class Case:
    """One manoeuvre on one truth model; ``paper`` holds the paper's values per observer;
    ``road_friction`` [-] the road's grip relative to the tyre data (> 0, module docstring);
    ``sensors`` the case's sensor keys over the suite's; ``road_bank`` the road's bank (None:
    a flat road)."""

    name: str
    truth: str
    maneuver: dict[str, Any]
    paper: dict[str, dict[str, float]] = field(default_factory=dict)
    road_friction: float = 1.0
    sensors: dict[str, float] = field(default_factory=dict)
    road_bank: RoadBank | None = None
    log: LogCase | None = None


@dataclass(frozen=True)
class Suite:
    name: str
    description: str
    vehicle: str
    seeds: tuple[int, ...]
    observers: tuple[ObserverEntry, ...]
    cases: tuple[Case, ...]
    sample_rate: float = 100.0
    steer_noise_std: float = math.radians(0.03)
    adaptation_window: float = 1.0
    sensors: dict[str, Any] = field(default_factory=dict)
    base_dir: Path = Path(".")
    body_disturbance: BodyDisturbance | None = None


_SUITE_KEYS = {
    "name", "description", "truth", "vehicle", "seeds", "sample_rate_hz",
    "steer_noise_std_deg", "adaptation_window_s", "sensors", "observers", "cases",
    "body_disturbance",
}  # fmt: skip
_CASE_KEYS = {
    "name", "truth", "maneuver", "paper", "road_friction", "sensors", "road_bank_angle_deg",
    "road_bank_trace", "log", "channels", "vehicle", "from_s", "to_s",
}  # fmt: skip
#: the keys of a log case (module docstring)
_LOG_CASE_KEYS = {"name", "log", "channels", "vehicle", "from_s", "to_s", "paper"}
_OBSERVER_KEYS = {"name", "label", "settings"}


def builtin_suites() -> list[str]:
    """Names of the suites shipped with truthsim."""
    return builtin_names(_suite_dirs())


def _suite_dirs() -> list[Path]:
    return [d for d in (PACKAGED_SUITES, SOURCE_SUITES) if d.is_dir()]


def find_suite(name_or_path: str | Path) -> Path:
    return find_builtin(name_or_path, _suite_dirs(), "suite", "suites")


def builtin_names(directories: list[Path]) -> list[str]:
    """The stems of the YAML files in ``directories`` (the built-in suites or studies)."""
    return sorted({p.stem for d in directories for p in d.glob("*.yaml")})


def find_builtin(name_or_path: str | Path, directories: list[Path], kind: str, kinds: str) -> Path:
    """The file of a built-in ``kind`` (a suite, a study) named ``name_or_path`` in
    ``directories``, else that path; else an error listing the built-in names."""
    text = str(name_or_path)
    for directory in directories:
        candidate = directory / f"{text}.yaml"
        if candidate.is_file():
            return candidate
    path = Path(text)
    if path.is_file():
        return path
    names = builtin_names(directories)
    raise ConfigError(
        f"{kind} {text!r}: no built-in {kind} of that name and no such file; built-in {kinds}: "
        f"{', '.join(names)}{near_miss(text, names)}"
    )


def load_suite(name_or_path: str | Path) -> Suite:
    """Read and validate a suite; errors name the file and the field."""
    path = find_suite(name_or_path)
    data = read_yaml(path)
    try:
        return suite_from_mapping(data, path)
    except ConfigError as exc:
        raise ConfigError(f"suite file {path}: {exc}") from None


def check_keys(data: Any, known: set[str], where: str, required: set[str]) -> dict:
    if not isinstance(data, dict):
        raise ConfigError(f"{where} must be a mapping, got {type(data).__name__}")
    for key in data:
        if key not in known:
            raise ConfigError(
                f"unknown key {key!r} in {where}{near_miss(str(key), known)}; "
                f"expected: {', '.join(sorted(known))}"
            )
    for key in sorted(required):
        if key not in data:
            raise ConfigError(f"missing key {key!r} in {where}")
    return data


def number_field(data: dict, key: str, default: float, where: str, minimum: float = 0.0) -> float:
    value = number(f"{where}.{key}", data.get(key, default), error=ConfigError)
    if value < minimum:
        raise ConfigError(f"{where}.{key} = {value!r}: expected a number >= {minimum}")
    return float(value)


#: what a name that becomes part of a file path may hold (suite, case, observer label)
PATH_PART = re.compile(r"[A-Za-z0-9][A-Za-z0-9._-]{0,99}")


def path_part(value: Any, where: str) -> str:
    """``value`` as a name that is safe as one part of a file path: letters, digits, ``.``,
    ``_`` and ``-``, starting with a letter or digit, at most 100 characters — so no
    separator, no ``..``, no absolute path (the report writes ``timeseries/CASE/...``)."""
    text = str(value)
    if isinstance(value, bool) or not PATH_PART.fullmatch(text):
        raise ConfigError(
            f"{where} = {value!r}: expected a name of letters, digits, '.', '_' and '-' "
            "(starting with a letter or digit, at most 100 characters): it names files"
        )
    return text


def _paper_values(paper: Any, labels: list[str], where: str) -> dict[str, dict[str, float]]:
    """A case's ``paper`` mapping: observer label -> {metric: number}, every label one of the
    suite's observers and every metric a result column (near misses suggested)."""
    if not isinstance(paper, dict):
        raise ConfigError(f"{where} must be a mapping of observer label to values")
    checked: dict[str, dict[str, float]] = {}
    for label, values in paper.items():
        if label not in labels:
            raise ConfigError(
                f"{where}: {label!r} is not an observer label of the suite"
                f"{near_miss(label, labels)}; labels: {', '.join(labels)}"
            )
        if not isinstance(values, dict):
            raise ConfigError(f"{where}.{label} must be a mapping of metric to value")
        for metric, value in values.items():
            if metric not in METRICS_BY_NAME:
                raise ConfigError(
                    f"{where}.{label}: unknown metric {metric!r}"
                    f"{near_miss(metric, METRICS_BY_NAME)}; metrics: {', '.join(METRICS_BY_NAME)}"
                )
            number(f"{where}.{label}.{metric}", value, error=ConfigError)
        checked[str(label)] = {str(m): float(v) for m, v in values.items()}
    return checked


def truth_name(value: Any, where: str) -> str:
    known = truth_model_names()
    if value not in known:
        raise ConfigError(
            f"{where}.truth = {value!r}: unknown truth model{near_miss(value, known)}; "
            f"known: {', '.join(known)}"
        )
    return str(value)


def checked_body_disturbance(data: Any, where: str = "body_disturbance") -> BodyDisturbance | None:
    """A ``body_disturbance`` mapping (suite, study, ``simulate --body-disturbance``) with
    the keys :data:`~truthsim.pipeline.body_disturbance.BODY_DISTURBANCE_KEYS`: None when
    it is absent (None) or both its σ are 0, else the checked
    :class:`~truthsim.pipeline.body_disturbance.BodyDisturbance` (a one-line ConfigError
    naming ``where``, the key and the value otherwise)."""
    if data is None:
        return None
    data = check_keys(data, set(BODY_DISTURBANCE_KEYS), where, set())
    disturbance = BodyDisturbance(**{str(k): v for k, v in data.items()}, where=where)
    return None if disturbance.is_off else disturbance


def check_truth_takes_body_disturbance(truth: str, where: str) -> None:
    """ConfigError naming ``where`` unless truth model ``truth`` takes a body disturbance
    (:meth:`~truthsim.models.base.TruthModel.check_body_disturbance`)."""
    try:
        get_truth_model(truth).check_body_disturbance()
    except ConfigError as error:
        raise ConfigError(f"{where}: {error}") from None


def _road_friction(entry: dict, truth: str, where: str) -> float:
    """A case's ``road_friction`` (default 1): :func:`~truthsim.models.base.checked_road_friction`,
    and a road the case's truth model can drive on (:meth:`TruthModel.check_road_friction`)."""
    value = checked_road_friction(entry.get("road_friction", 1.0), f"{where}.road_friction")
    try:
        get_truth_model(truth).check_road_friction(value)
    except ConfigError as error:
        raise ConfigError(f"{where}.{error}") from None
    return value


def road_bank_from(
    angle_deg: Any, trace: str | Path | None, where: str, base_dir: Path | None = None
) -> RoadBank | None:
    """The road bank of a constant ``angle_deg`` [deg] or of a ``trace`` CSV file (``t [s]``,
    ``road_bank_angle [deg]``; relative to ``base_dir``), not both; None for neither.
    ``where`` names the keys in the errors (``cases[0] (x)``, ``--road-bank``)."""
    if angle_deg is None and trace is None:
        return None
    if angle_deg is not None and trace is not None:
        raise ConfigError(f"{where}: a road bank angle and a bank trace both given; give one")
    if angle_deg is not None:
        angle = number(f"{where}.road_bank_angle_deg", angle_deg, error=ConfigError)
        return RoadBank.constant(math.radians(angle), where=f"{where}.road_bank_angle_deg")
    path = Path(str(trace))
    if base_dir is not None and not path.is_absolute():
        path = base_dir / path
    return RoadBank.from_csv(path, where=f"{where}.road_bank_trace")


def _road_bank(entry: dict, truth: str, where: str, base_dir: Path) -> RoadBank | None:
    """A case's road bank: ``road_bank_angle_deg`` (a constant) or ``road_bank_trace`` (a
    CSV file relative to the suite), for a truth model that takes a road bank
    (:attr:`TruthModel.has_road_bank`)."""
    bank = road_bank_from(
        entry.get("road_bank_angle_deg"), entry.get("road_bank_trace"), where, base_dir
    )
    if bank is not None and not get_truth_model(truth).has_road_bank:
        key = "road_bank_angle_deg" if "road_bank_angle_deg" in entry else "road_bank_trace"
        raise ConfigError(
            f"{where}.{key}: truth model {truth!r} takes no road bank; use two-track-7dof"
        )
    return bank


def parse_seeds(seeds: Any, name: str = "seeds") -> list[int]:
    """A ``seeds`` field: one non-negative integer or a non-empty list of distinct ones
    (``name``: the field or option, for the message)."""
    if isinstance(seeds, int) and not isinstance(seeds, bool):
        seeds = [seeds]
    if (
        not isinstance(seeds, list)
        or not seeds
        or not all(isinstance(s, int) and not isinstance(s, bool) and s >= 0 for s in seeds)
    ):
        raise ConfigError(f"{name} = {seeds!r}: expected a list of non-negative integers")
    repeated = sorted({s for s in seeds if seeds.count(s) > 1})
    if repeated:
        raise ConfigError(
            f"{name} = {seeds!r}: seed(s) {', '.join(map(str, repeated))} given more than once; "
            "expected distinct seeds (a repeated seed repeats the same run and would count "
            "twice in the averages)"
        )
    return seeds


def sampling_warnings(
    sample_rate: float, observers: Sequence[ObserverEntry], where: str
) -> list[str]:
    """The warning ``truthsim estimate`` gives a log sampled far coarser than its observer's
    time step (:func:`observers.logs.plausibility.check_source`: an interval above
    ``COARSE_INTERVAL_FACTOR`` × the step), given before a suite or study simulates logs at
    ``sample_rate`` [Hz]; one sentence per time step, naming the observers."""
    from observers.installed import get_observer
    from observers.logs.plausibility import COARSE_INTERVAL_FACTOR

    interval = 1.0 / sample_rate
    by_step: dict[float, list[str]] = {}
    for entry in observers:
        step = float(get_observer(entry.name).nominal_time_step)
        if interval > COARSE_INTERVAL_FACTOR * step:
            by_step.setdefault(step, []).append(entry.label)
    return [
        f"{where}: sample_rate_hz = {sample_rate:g}: a sample every {interval:.4g} s, far "
        f"coarser than the {step:g} s time step of {', '.join(labels)} (more than "
        f"{COARSE_INTERVAL_FACTOR:g}×; truthsim estimate warns on such a log): the "
        f"estimates degrade; expected at least {1.0 / (COARSE_INTERVAL_FACTOR * step):g} Hz"
        for step, labels in by_step.items()
    ]


def parse_observers(entries: Any, base_dir: Path = Path(".")) -> list[ObserverEntry]:
    """An ``observers`` field: a non-empty list of names or {name, label, settings}; the
    labels (the names in results and file names) must be unique and safe as path parts.
    ``settings`` is a mapping, or a settings file (relative to ``base_dir``, the suite's
    folder) as ``truthsim tune`` writes (:func:`truthsim.tuning.space.read_settings_file`)."""
    from truthsim.config import read_settings_file

    if not isinstance(entries, list) or not entries:
        raise ConfigError("observers: expected a non-empty list")
    observers = []
    for i, entry in enumerate(entries):
        if isinstance(entry, str):
            entry = {"name": entry}
        entry = check_keys(entry, _OBSERVER_KEYS, f"observers[{i}]", {"name"})
        settings = entry.get("settings") or {}
        settings_file = None
        if isinstance(settings, str):
            settings_file = Path(settings) if Path(settings).is_absolute() else base_dir / settings
            settings = read_settings_file(settings_file, f"observers[{i}].settings")
        if not isinstance(settings, dict):
            raise ConfigError(
                f"observers[{i}].settings must be a mapping or a settings file (YAML)"
            )
        label = path_part(entry.get("label", entry["name"]), f"observers[{i}].label")
        observers.append(ObserverEntry(str(entry["name"]), label, settings, settings_file))
    labels = [o.label for o in observers]
    if len(set(labels)) != len(labels):
        raise ConfigError(f"observers: labels must be unique, got {labels} (set 'label')")
    return observers


def _shipped_file(value: str) -> Path | None:
    """``real-log:FILE`` names a file of the real track log that ships with truthsim
    (``examples/real-log/`` in a source checkout, ``truthsim/real_log/`` in an installed copy),
    e.g. ``real-log:data/stanford_track_20140222_part1.csv``. None for a plain path."""
    prefix = "real-log:"
    if not value.startswith(prefix):
        return None
    name = value[len(prefix):]
    folders = [d for d in (PACKAGED_REAL_LOG, SOURCE_REAL_LOG) if d.is_dir()]
    for folder in folders:
        if (folder / name).exists():
            return folder / name
    return (folders[0] if folders else SOURCE_REAL_LOG) / name  # named as missing by the caller


def _log_case(entry: dict, where: str, labels: list[str], vehicle: str, base_dir: Path) -> Case:
    """A log case (module docstring): its keys checked, its paths resolved against
    ``base_dir`` (the suite file's folder), its span numbers checked."""
    for key in entry:
        if key not in _LOG_CASE_KEYS:
            raise ConfigError(
                f"{where}: {key!r} does not apply to a log case (a recorded log has no "
                f"manoeuvre, truth model, road or simulated sensors); a log case takes "
                f"{', '.join(sorted(_LOG_CASE_KEYS))}"
            )
    name = path_part(entry.get("name", ""), f"{where}.name")
    where = f"{where} ({name})"

    def resolved(value: Any, key: str) -> Path:
        if not isinstance(value, str | Path) or not str(value):
            raise ConfigError(f"{where}.{key} = {value!r}: expected a file path")
        shipped = _shipped_file(str(value))
        if shipped is not None:
            found = shipped
        else:
            found = Path(value) if Path(value).is_absolute() else base_dir / value
        if not found.exists():
            raise ConfigError(f"{where}.{key} = {str(value)!r}: no such file ({found})")
        return found

    log = resolved(entry["log"], "log")
    channels = resolved(entry["channels"], "channels") if entry.get("channels") else None
    case_vehicle = str(entry.get("vehicle", vehicle))
    from truthsim.vehicle import builtin_vehicles

    if case_vehicle not in builtin_vehicles():
        case_vehicle = str(resolved(case_vehicle, "vehicle").resolve())
    span = []
    for key in ("from_s", "to_s"):
        value = entry.get(key)
        if value is not None:
            value = number(f"{where}.{key}", value, error=ConfigError)
            if not math.isfinite(value):
                raise ConfigError(f"{where}.{key} = {value!r}: expected a finite time [s]")
        span.append(value)
    if span[0] is not None and span[1] is not None and not span[1] - span[0] >= 1.0:
        raise ConfigError(
            f"{where}: from_s = {span[0]:g}, to_s = {span[1]:g}: expected a span of at "
            "least 1 s"
        )
    paper = _paper_values(entry.get("paper") or {}, labels, f"{where}.paper")
    return Case(
        name, LOG_TRUTH, {}, paper, log=LogCase(log, channels, case_vehicle, *span)
    )


def with_resolved_paths(observers: list[ObserverEntry], base_dir: Path) -> list[ObserverEntry]:
    """The entries with each relative file setting (an observer's ``path_settings``, e.g.
    ``learned-sideslip``'s ``model``) made a path from ``base_dir``, the suite file's folder;
    an unregistered or broken observer is left as it is (the run names it)."""
    from observers.installed import get_observer

    resolved = []
    for entry in observers:
        try:
            keys = get_observer(entry.name).path_settings
        except Exception:  # noqa: BLE001 - unknown or broken: the run reports it, by name
            keys = ()
        settings = dict(entry.settings)
        for key in keys:
            value = settings.get(key)
            if isinstance(value, str) and value and not Path(value).is_absolute():
                settings[key] = str(base_dir / value)
        resolved.append(replace(entry, settings=settings))
    return resolved


def suite_from_mapping(data: Any, path: Path) -> Suite:
    """A suite from a mapping in the suite-file format; ``path`` stands for the file it came
    from (its folder resolves relative paths, its stem is the default name)."""
    data = check_keys(data, _SUITE_KEYS, "the suite", {"vehicle", "seeds", "observers", "cases"})
    default_truth = data.get("truth")
    seeds = parse_seeds(data["seeds"])
    observers = with_resolved_paths(parse_observers(data["observers"], path.parent), path.parent)
    labels = [o.label for o in observers]

    cases = []
    if not isinstance(data["cases"], list) or not data["cases"]:
        raise ConfigError("cases: expected a non-empty list")
    for i, entry in enumerate(data["cases"]):
        where = f"cases[{i}]"
        if isinstance(entry, dict) and "log" in entry:
            cases.append(_log_case(entry, where, labels, str(data["vehicle"]), path.parent))
            continue
        entry = check_keys(entry, _CASE_KEYS, where, {"name", "maneuver"})
        for key in sorted(_LOG_CASE_KEYS - {"name", "paper"}):
            if key in entry:
                raise ConfigError(f"{where}: {key!r} belongs to a log case (with 'log: FILE')")
        truth = entry.get("truth", default_truth)
        if truth is None:
            raise ConfigError(f"{where}: no 'truth' here and no suite-level 'truth'")
        if not isinstance(entry["maneuver"], dict):
            raise ConfigError(f"{where}.maneuver must be a mapping with a 'type'")
        paper = _paper_values(entry.get("paper") or {}, labels, f"{where}.paper")
        name = path_part(entry["name"], f"{where}.name")
        truth = truth_name(truth, where)
        road_friction = _road_friction(entry, truth, f"{where} ({name})")
        case_sensors = checked_sensor_mapping(entry.get("sensors"), f"{where} ({name}).sensors")
        road_bank = _road_bank(entry, truth, f"{where} ({name})", path.parent)
        maneuver = dict(entry["maneuver"])
        cases.append(Case(name, truth, maneuver, paper, road_friction, case_sensors, road_bank))
    names = [c.name for c in cases]
    if len(set(names)) != len(names):
        raise ConfigError(f"cases: names must be unique, got {names}")

    sensors = checked_sensor_mapping(data.get("sensors"), "sensors")
    body_disturbance = checked_body_disturbance(data.get("body_disturbance"))
    if body_disturbance is not None:
        for case in cases:
            if case.log is None:
                check_truth_takes_body_disturbance(case.truth, f"case {case.name}")
    return Suite(
        name=path_part(data.get("name", path.stem), "name"),
        description=str(data.get("description", "")),
        vehicle=str(data["vehicle"]),
        seeds=tuple(seeds),
        observers=tuple(observers),
        cases=tuple(cases),
        sample_rate=number_field(data, "sample_rate_hz", 100.0, "the suite", minimum=1.0),
        steer_noise_std=math.radians(number_field(data, "steer_noise_std_deg", 0.03, "the suite")),
        adaptation_window=number_field(data, "adaptation_window_s", 1.0, "the suite"),
        sensors=sensors,
        base_dir=path.parent,
        body_disturbance=body_disturbance,
    )
