"""Study files: what a regime study varies, and the list of points it runs.

A study file (``benchmarks/studies/regimes.yaml`` is a complete one)::

    name: my-study                     # defaults to the file name
    description: one line
    truth: two-track-7dof              # a truthsim.models.registry name
    vehicle: paper-sedan               # built-in name or path (relative to the study file)
    sample_rate_hz: 100                # optional, as in a suite
    steer_noise_std_deg: 0.03          # optional, as in a suite
    adaptation_window_s: 1.0           # optional, as in a suite
    sensors: {gyro_noise_std_deg_s: 1.0, accelerometer_noise_std_m_s2: 0.5}
    body_disturbance: {lateral_force_std_n: 400, lateral_force_time_s: 1.2,   # optional,
                       yaw_moment_std_n_m: 300, yaw_moment_time_s: 0.5}       # as in a suite
    maneuver: {type: step-steer, duration_s: 6}          # the manoeuvre every point drives, or
    maneuvers:                                           # several, named, and a factor
      step: {type: step-steer, duration_s: 6}            #   ``maneuver`` choosing among them
      sine: {type: sine-passing, duration_s: 6}
    observers: [adaptive-ekf, {name: fixed-ekf, settings: {stiffness_fraction: 0.8}}]
    seeds: 5                           # Monte Carlo runs per point: a count, or a list of seeds
    factors:                           # name: list of levels, or {min: a, max: b} when sampled
      speed_kph: [40, 80, 120]
      target_lateral_acceleration_mu_g: {min: 0.1, max: 1.0}
      road_friction: [1.0, 0.6]
    design: grid                       # or {type: random, points: N, seed: S}
                                       # or {type: latin-hypercube, points: N, seed: S}
    report:                            # optional
      breakdown_beta_rmse_deg: 0.5     # β RMSE threshold(s) of the breakdown point [deg]
      mismatch: {rows: road_friction, columns: speed_kph, metric: beta_rmse_deg}  # or observer
      bootstrap_samples: 1000

The factors a study may vary are the table :data:`FACTORS` (each with its unit and where it
acts: the truth, the manoeuvre, the sensors or the observers' model). A *point* is one value
of every factor; each point runs ``seeds`` Monte Carlo runs (truth process noise and sensor
noise drawn from seeds derived from the point and the seed, so a point's numbers do not
depend on which other points the study has or on the order they run in).

Designs: ``grid`` is the full factorial of the listed levels, in the order of the file
(the last factor varies fastest). ``random`` draws N points, each factor independently and
uniformly (from a range, or among the listed levels); ``latin-hypercube`` draws N points so
that each factor's range (or list of levels) is cut into N equal strata, each used once
(McKay, Beckman & Conover 1979). Both are reproducible for their ``seed``. A point drawn
twice (possible when the factors are lists of levels) is run once, so a sampled design may
have fewer than N points; ``study.md`` gives the number.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from truthsim.config import read_yaml
from truthsim.core.checks import near_miss, number
from truthsim.errors import ConfigError
from truthsim.pipeline.body_disturbance import BodyDisturbance
from truthsim.pipeline.budget import MAX_DESIGN_POINTS, MAX_SEEDS
from truthsim.pipeline.metrics import METRICS_BY_NAME
from truthsim.pipeline.suite import (
    ObserverEntry,
    builtin_names,
    check_keys,
    check_truth_takes_body_disturbance,
    checked_body_disturbance,
    find_builtin,
    number_field,
    parse_observers,
    parse_seeds,
    path_part,
    truth_name,
)
from truthsim.sensor_settings import checked_sensor_mapping

PACKAGED_STUDIES = Path(__file__).parents[1] / "studies"
SOURCE_STUDIES = Path(__file__).resolve().parents[2] / "benchmarks" / "studies"


@dataclass(frozen=True)
class Factor:
    """A quantity a study can vary.

    name: the key in ``factors`` and the column in results; unit: of its levels as written;
    acts_on: ``truth``, ``maneuver``, ``sensors`` or ``observer model``; description: in
    words; minimum / above: levels must be >= minimum (or > above); numeric: False for a
    factor whose levels are names (``maneuver``, ``tyres``).
    """

    name: str
    unit: str
    acts_on: str
    description: str
    minimum: float | None = None
    above: float | None = None
    numeric: bool = True


#: every factor a study may vary (module docstring); one entry per factor
FACTORS: dict[str, Factor] = {
    f.name: f
    for f in (
        Factor("maneuver", "-", "maneuver", "which of the study's named manoeuvres",
               numeric=False),
        Factor("speed_kph", "km/h", "maneuver", "the manoeuvre's speed", above=0.0),
        Factor("steering_wheel_angle_deg", "deg", "maneuver",
               "steering-wheel amplitude (step height, sine amplitude)"),
        Factor("target_lateral_acceleration_mu_g", "μg", "maneuver",
               "target peak lateral acceleration as a fraction of road_friction × g: the "
               "steering amplitude whose steady-state turn reaches it on the truth's tyres "
               "(truthsim.study.steering)", above=0.0),
        Factor("road_friction", "-", "truth", "μ scaling of the tyres' grip (λμx, λμy)",
               above=0.0),
        Factor("tyres", "-", "truth",
               "the truth's tyres: one .tir file for both axles, or {front: F, rear: R}",
               numeric=False),
        Factor("sensor_noise_scale", "-", "sensors",
               "factor on the gyro and accelerometer noise standard deviations", minimum=0.0),
        Factor("gyro_bias_deg_s", "deg/s", "sensors", "constant yaw-rate gyro bias"),
        Factor("accelerometer_bias_m_s2", "m/s^2", "sensors",
               "constant lateral accelerometer bias"),
        # the realistic sensor errors (docs/models/sensor-errors.md): each one the suite
        # sensors key of the same name, over the study's sensors
        Factor("steer_angle_offset_deg", "deg", "sensors", "steer sensor offset"),
        Factor("accelerometer_position_x_m", "m", "sensors",
               "accelerometer ahead of the CG: it reads a_y + x ṙ"),
        Factor("accelerometer_position_y_m", "m", "sensors",
               "accelerometer left of the CG: it reads a_y − y r²"),
        Factor("gyro_latency_s", "s", "sensors", "yaw-rate gyro latency", minimum=0.0),
        Factor("accelerometer_latency_s", "s", "sensors", "accelerometer latency",
               minimum=0.0),
        Factor("steer_angle_latency_s", "s", "sensors", "steer sensor latency", minimum=0.0),
        Factor("gyro_bias_random_walk_deg_s_per_sqrt_s", "deg/s/√s", "sensors",
               "density of the gyro bias's random walk", minimum=0.0),
        Factor("accelerometer_bias_random_walk_m_s2_per_sqrt_s", "m/s^2/√s", "sensors",
               "density of the accelerometer bias's random walk", minimum=0.0),
        Factor("sideslip_reference_bias_deg", "deg", "sensors",
               "bias of the INS-like sideslip the observers are scored against"),
        Factor("sideslip_reference_noise_std_deg", "deg", "sensors",
               "white noise on the INS-like sideslip reference", minimum=0.0),
        Factor("mass_error_pct", "%", "observer model",
               "the observers' mass relative to the truth's", above=-100.0),
        Factor("yaw_inertia_error_pct", "%", "observer model",
               "the observers' yaw inertia relative to the truth's", above=-100.0),
        Factor("cg_position_error_pct", "% of wheelbase", "observer model",
               "the observers' CG moved forward (+) or rearward (−) by this share of the "
               "wheelbase: a − x L, b + x L", above=-100.0),
        Factor("stiffness_prior_error_pct", "%", "observer model",
               "the observers' nominal axle stiffness relative to the truth's reference "
               "stiffness (their own settings, e.g. initial_stiffness_fraction, apply on top)",
               above=-100.0),
    )
}  # fmt: skip

#: the factors that are sensors keys of the same name (truthsim.sensor_settings.SENSOR_KEYS),
#: applied over the study's sensors mapping (truthsim.study.run.point_sensors)
SENSOR_KEY_FACTORS = (
    "steer_angle_offset_deg", "accelerometer_position_x_m", "accelerometer_position_y_m",
    "gyro_latency_s", "accelerometer_latency_s", "steer_angle_latency_s",
    "gyro_bias_random_walk_deg_s_per_sqrt_s", "accelerometer_bias_random_walk_m_s2_per_sqrt_s",
    "sideslip_reference_bias_deg", "sideslip_reference_noise_std_deg",
)  # fmt: skip

#: factors whose effect needs a manoeuvre amplitude: exactly one of them per study
AMPLITUDE_FACTORS = ("steering_wheel_angle_deg", "target_lateral_acceleration_mu_g")
DESIGNS = ("grid", "random", "latin-hypercube")
#: the most bootstrap resamples a report may ask for (each draws every run once)
MAX_BOOTSTRAP_SAMPLES = 10_000


@dataclass(frozen=True)
class Range:
    """A continuous factor's sampling range [minimum, maximum] (random and LHS designs)."""

    minimum: float
    maximum: float


@dataclass(frozen=True)
class Design:
    """How points are made from the factors (module docstring)."""

    kind: str = "grid"
    points: int = 0
    seed: int = 0


@dataclass(frozen=True)
class ReportSettings:
    """breakdown_beta_rmse_deg [deg]: β RMSE thresholds above which an observer has broken
    down (the first is the headline; the report gives a breakdown point for each);
    mismatch: (rows factor, columns factor, metric) of the mismatch matrix, or None for the
    first two factors with more than one level and β RMSE; bootstrap_samples: resamples of
    the breakdown point's confidence interval (95 %)."""

    breakdown_beta_rmse_deg: tuple[float, ...] = (0.5,)
    mismatch: tuple[str, str, str] | None = None
    bootstrap_samples: int = 1000


@dataclass(frozen=True)
class Point:
    """One value of every factor; ``index`` is its place in the design."""

    index: int
    values: tuple[tuple[str, Any], ...]

    @property
    def label(self) -> str:
        """``p0001`` etc.: the point's name in results and files."""
        return f"p{self.index:04d}"

    @property
    def key(self) -> str:
        """The point's identity (its factor values), independent of its index: seeds are
        derived from it, and the run store recognises a finished point by it."""
        return json.dumps(dict(self.values), sort_keys=True)

    def value(self, name: str, default: Any = None) -> Any:
        return dict(self.values).get(name, default)


@dataclass(frozen=True)
class Study:
    """A validated study file (module docstring); ``base_dir`` resolves relative paths;
    ``body_disturbance`` the truth's (:mod:`truthsim.pipeline.body_disturbance`), None: none."""

    name: str
    description: str
    truth: str
    vehicle: str
    maneuvers: dict[str, dict[str, Any]]
    observers: tuple[ObserverEntry, ...]
    seeds: tuple[int, ...]
    factors: dict[str, tuple[Any, ...] | Range]
    design: Design
    report: ReportSettings = ReportSettings()
    sample_rate: float = 100.0
    steer_noise_std: float = math.radians(0.03)
    adaptation_window: float = 1.0
    sensors: dict[str, Any] = field(default_factory=dict)
    base_dir: Path = Path(".")
    body_disturbance: BodyDisturbance | None = None

    def points(self) -> list[Point]:
        """The design's points, in order (module docstring)."""
        return design_points(self.factors, self.design)

    def point_count(self) -> int:
        """How many points the design has (at most, for a sampled one), without making them."""
        if self.design.kind != "grid":
            return self.design.points
        return math.prod(len(levels) for levels in self.factors.values())

    def input_files(self) -> list[Path]:
        """Every file the study reads besides its own: vehicle, tyre and trace files
        (:mod:`truthsim.pipeline.inputs`)."""
        from truthsim.pipeline.inputs import run_inputs

        tyres = self.factors.get("tyres", ())
        return run_inputs(
            self.vehicle, self.base_dir, self.maneuvers.values(),
            tyres if isinstance(tyres, tuple) else (),
        )  # fmt: skip

    def fingerprint_parts(self) -> dict[str, str]:
        """What a run's numbers and rows depend on, each hashed: the study's name (it is in
        every row), its settings (truth, vehicle, manoeuvres, observers, seeds, points,
        sensors, the body disturbance when it has one; not its description or report
        settings), and the content of every file it reads (``file NAME``, NAME the file's
        name: moving the study's files elsewhere keeps its fingerprint)."""
        content = {
            "truth": self.truth,
            "vehicle": self.vehicle,
            "maneuvers": self.maneuvers,
            "observers": [[o.name, o.label, o.settings] for o in self.observers],
            "seeds": list(self.seeds),
            "points": [p.key for p in self.points()],
            "sample_rate": self.sample_rate,
            "steer_noise_std": self.steer_noise_std,
            "adaptation_window": self.adaptation_window,
            "sensors": self.sensors,
        }
        if self.body_disturbance is not None:  # absent: the fingerprint of earlier runs
            content["body_disturbance"] = self.body_disturbance.as_mapping()
        text = json.dumps(content, sort_keys=True, default=str)
        parts = {
            "study name": self.name,
            "settings": hashlib.sha256(text.encode()).hexdigest()[:16],
        }
        for path in self.input_files():  # by file name: the same wherever the study runs
            name = path.name
            while f"file {name}" in parts:
                name = f"{name} (again)"
            try:
                parts[f"file {name}"] = hashlib.sha256(path.read_bytes()).hexdigest()[:16]
            except OSError:
                parts[f"file {name}"] = "unreadable"
        return parts

    def fingerprint(self, parts: dict[str, str] | None = None) -> str:
        """A hash of :meth:`fingerprint_parts` (or of ``parts``, already made): the run store
        refuses to mix runs of different fingerprints."""
        text = json.dumps(self.fingerprint_parts() if parts is None else parts, sort_keys=True)
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    def varied_factors(self) -> list[str]:
        """The factors with more than one level (or a range), in file order."""
        return [
            name
            for name, levels in self.factors.items()
            if isinstance(levels, Range) or len(levels) > 1
        ]


_STUDY_KEYS = {
    "name", "description", "truth", "vehicle", "sample_rate_hz", "steer_noise_std_deg",
    "adaptation_window_s", "sensors", "body_disturbance", "maneuver", "maneuvers", "observers",
    "seeds", "factors", "design", "report",
}  # fmt: skip
_DESIGN_KEYS = {"type", "points", "seed"}
_REPORT_KEYS = {"breakdown_beta_rmse_deg", "mismatch", "bootstrap_samples"}
_MISMATCH_KEYS = {"rows", "columns", "metric"}


def builtin_studies() -> list[str]:
    """Names of the studies shipped with truthsim."""
    return builtin_names(_study_dirs())


def _study_dirs() -> list[Path]:
    return [d for d in (PACKAGED_STUDIES, SOURCE_STUDIES) if d.is_dir()]


def find_study(name_or_path: str | Path) -> Path:
    return find_builtin(name_or_path, _study_dirs(), "study", "studies")


def load_study(name_or_path: str | Path) -> Study:
    """Read and validate a study file; errors name the file and the field."""
    path = find_study(name_or_path)
    try:
        return study_from_mapping(read_yaml(path), path)
    except ConfigError as exc:
        raise ConfigError(f"study file {path}: {exc}") from None


def study_from_mapping(data: Any, path: Path | str = Path("study.yaml")) -> Study:
    """A study from a mapping in the study-file format; ``path`` stands for the file it came
    from (its folder resolves relative paths, its stem is the default name)."""
    path = Path(path)
    data = check_keys(data, _STUDY_KEYS, "the study", {"truth", "vehicle", "observers", "factors"})
    maneuvers = _maneuvers(data)
    factors = _factors(data.get("factors"), maneuvers)
    design = _design(data.get("design", "grid"), factors)
    if design.kind == "grid":
        count = math.prod(len(levels) for levels in factors.values())
        if count > MAX_DESIGN_POINTS:
            raise ConfigError(
                f"factors: a grid of {count:,} points "
                f"({' × '.join(str(len(v)) for v in factors.values())}); a design has at most "
                f"{MAX_DESIGN_POINTS:,} points: use fewer levels, or a sampled design"
            )
    sensors = checked_sensor_mapping(data.get("sensors"), "sensors")
    body_disturbance = checked_body_disturbance(data.get("body_disturbance"))
    if body_disturbance is not None:
        check_truth_takes_body_disturbance(truth_name(data["truth"], "the study"), "the study")
    seeds = data.get("seeds", 1)
    if isinstance(seeds, int) and not isinstance(seeds, bool):  # a count: seeds 1..N
        if not 0 < seeds <= MAX_SEEDS:
            expected = f"of at most {MAX_SEEDS:,}" if seeds > 0 else ">= 1 or a list of seeds"
            raise ConfigError(f"seeds = {seeds!r}: expected a count {expected}")
        seeds = range(1, seeds + 1)  # nothing to check one by one
    return Study(
        name=path_part(data.get("name", path.stem), "name"),
        description=str(data.get("description", "")),
        truth=truth_name(data["truth"], "the study"),
        vehicle=str(data["vehicle"]),
        maneuvers=maneuvers,
        observers=tuple(parse_observers(data["observers"], path.parent)),
        seeds=tuple(seeds if isinstance(seeds, range) else parse_seeds(seeds)),
        factors=factors,
        design=design,
        report=_report(data.get("report") or {}, factors),
        sample_rate=number_field(data, "sample_rate_hz", 100.0, "the study", minimum=1.0),
        steer_noise_std=math.radians(number_field(data, "steer_noise_std_deg", 0.03, "the study")),
        adaptation_window=number_field(data, "adaptation_window_s", 1.0, "the study"),
        sensors=sensors,
        base_dir=path.parent,
        body_disturbance=body_disturbance,
    )


def _maneuvers(data: dict) -> dict[str, dict[str, Any]]:
    if ("maneuver" in data) == ("maneuvers" in data):
        raise ConfigError(
            "expected exactly one of 'maneuver' (the manoeuvre of every point) and "
            "'maneuvers' (named manoeuvres, chosen by the factor 'maneuver')"
        )
    if "maneuver" in data:
        spec = data["maneuver"]
        if not isinstance(spec, dict) or "type" not in spec:
            raise ConfigError("maneuver must be a mapping with a 'type'")
        return {str(spec["type"]): dict(spec)}
    named = data["maneuvers"]
    if not isinstance(named, dict) or not named:
        raise ConfigError("maneuvers must be a non-empty mapping of name to manoeuvre")
    checked = {}
    for name, spec in named.items():
        where = f"maneuvers.{name}"
        if not isinstance(spec, dict) or "type" not in spec:
            raise ConfigError(f"{where} must be a mapping with a 'type'")
        checked[path_part(name, "maneuvers")] = dict(spec)
    return checked


def _factors(data: Any, maneuvers: dict) -> dict[str, tuple[Any, ...] | Range]:
    if not isinstance(data, dict) or not data:
        raise ConfigError(
            f"factors must be a non-empty mapping of factor to levels; factors: "
            f"{', '.join(FACTORS)}"
        )
    factors: dict[str, tuple[Any, ...] | Range] = {}
    for name, levels in data.items():
        if name not in FACTORS:
            raise ConfigError(
                f"factors: unknown factor {name!r}{near_miss(str(name), FACTORS)}; "
                f"factors: {', '.join(FACTORS)}"
            )
        factors[name] = _levels(FACTORS[name], levels, maneuvers)
    amplitude = [name for name in AMPLITUDE_FACTORS if name in factors]
    if len(amplitude) > 1:
        raise ConfigError(
            f"factors: {' and '.join(amplitude)} both set the steering amplitude; keep one"
        )
    if "maneuver" not in factors:
        if len(maneuvers) > 1:
            raise ConfigError(
                f"factors: several maneuvers ({', '.join(maneuvers)}) but no factor 'maneuver' "
                "choosing among them"
            )
        factors = {"maneuver": (next(iter(maneuvers)),), **factors}
    return factors


def _levels(factor: Factor, levels: Any, maneuvers: dict) -> tuple[Any, ...] | Range:
    where = f"factors.{factor.name}"
    if isinstance(levels, dict) and factor.numeric:
        check_keys(levels, {"min", "max"}, where, {"min", "max"})
        low = _level_number(factor, levels["min"], f"{where}.min")
        high = _level_number(factor, levels["max"], f"{where}.max")
        if not high > low:
            raise ConfigError(f"{where}: max = {high!r} must be above min = {low!r}")
        return Range(low, high)
    if not isinstance(levels, list):
        levels = [levels]
    if not levels:
        raise ConfigError(f"{where}: expected at least one level")
    checked = []
    for i, level in enumerate(levels):
        if factor.name == "maneuver":
            if level not in maneuvers:
                raise ConfigError(
                    f"{where}[{i}] = {level!r}: not one of the study's maneuvers"
                    f"{near_miss(str(level), maneuvers)}; maneuvers: {', '.join(maneuvers)}"
                )
            checked.append(str(level))
        elif factor.name == "tyres":
            checked.append(_tyre_level(level, f"{where}[{i}]"))
        else:
            checked.append(_level_number(factor, level, f"{where}[{i}]"))
    if len(set(map(str, checked))) != len(checked):
        raise ConfigError(f"{where}: levels must be distinct, got {levels}")
    return tuple(checked)


def _level_number(factor: Factor, value: Any, where: str) -> float:
    value = float(number(where, value, error=ConfigError))
    if factor.minimum is not None and value < factor.minimum:
        raise ConfigError(f"{where} = {value!r}: expected a number >= {factor.minimum:g}")
    if factor.above is not None and value <= factor.above:
        raise ConfigError(f"{where} = {value!r}: expected a number > {factor.above:g}")
    return value


def _tyre_level(level: Any, where: str) -> str:
    """A tyres level as text: ``FILE`` (both axles) or ``FRONT|REAR``."""
    if isinstance(level, str) and level and "|" not in level:
        return level
    if isinstance(level, dict):
        check_keys(level, {"front", "rear"}, where, {"front", "rear"})
        front, rear = level["front"], level["rear"]
        if all(isinstance(f, str) and f and "|" not in f for f in (front, rear)):
            return f"{front}|{rear}"
    raise ConfigError(
        f"{where} = {level!r}: expected a .tir file name for both axles, or "
        "{front: FILE, rear: FILE}"
    )


def _design(data: Any, factors: dict) -> Design:
    if data == "grid" or data == {"type": "grid"}:
        ranged = [name for name, levels in factors.items() if isinstance(levels, Range)]
        if ranged:
            raise ConfigError(
                f"design grid: factor {', '.join(ranged)} is a range; a grid needs a list of "
                "levels (or use design {type: random | latin-hypercube, points: N, seed: S})"
            )
        return Design("grid")
    if isinstance(data, str):
        data = {"type": data}
    data = check_keys(data, _DESIGN_KEYS, "design", {"type"})
    kind = data["type"]
    if kind not in DESIGNS:
        raise ConfigError(
            f"design.type = {kind!r}: expected one of {', '.join(DESIGNS)}"
            f"{near_miss(str(kind), DESIGNS)}"
        )
    points = data.get("points")
    if not isinstance(points, int) or isinstance(points, bool) or points < 1:
        raise ConfigError(f"design.points = {points!r}: expected a whole number >= 1")
    if points > MAX_DESIGN_POINTS:
        raise ConfigError(
            f"design.points = {points!r}: a design has at most {MAX_DESIGN_POINTS:,} points"
        )
    seed = data.get("seed", 0)
    if not isinstance(seed, int) or isinstance(seed, bool) or seed < 0:
        raise ConfigError(f"design.seed = {seed!r}: expected a whole number >= 0")
    return Design(kind, points, seed)


def _report(data: Any, factors: dict) -> ReportSettings:
    data = check_keys(data, _REPORT_KEYS, "report", set())
    thresholds = data.get("breakdown_beta_rmse_deg", [0.5])
    thresholds = thresholds if isinstance(thresholds, list) else [thresholds]
    if not thresholds:
        raise ConfigError("report.breakdown_beta_rmse_deg: expected a number or a list of them")
    for i, value in enumerate(thresholds):
        value = number(f"report.breakdown_beta_rmse_deg[{i}]", value, error=ConfigError)
        if not value > 0:
            raise ConfigError(f"report.breakdown_beta_rmse_deg[{i}] = {value!r}: expected > 0")
    samples = data.get("bootstrap_samples", 1000)
    if not (isinstance(samples, int) and not isinstance(samples, bool)
            and 100 <= samples <= MAX_BOOTSTRAP_SAMPLES):  # fmt: skip
        raise ConfigError(
            f"report.bootstrap_samples = {samples!r}: expected a whole number from 100 to "
            f"{MAX_BOOTSTRAP_SAMPLES:,} (a 95 % interval needs about 1000)"
        )
    mismatch = None
    if "mismatch" in data:
        entry = check_keys(data["mismatch"], _MISMATCH_KEYS, "report.mismatch", {"rows", "columns"})
        axes = [*factors, "observer"]
        for key in ("rows", "columns"):
            if entry[key] not in axes:
                raise ConfigError(
                    f"report.mismatch.{key} = {entry[key]!r}: not a factor of the study"
                    f"{near_miss(str(entry[key]), axes)}; factors: {', '.join(factors)}, "
                    "or observer"
                )
        metric = entry.get("metric", "beta_rmse_deg")
        if metric not in METRICS_BY_NAME:
            raise ConfigError(
                f"report.mismatch.metric = {metric!r}: not a result column"
                f"{near_miss(str(metric), METRICS_BY_NAME)}"
            )
        mismatch = (str(entry["rows"]), str(entry["columns"]), str(metric))
    return ReportSettings(tuple(float(t) for t in thresholds), mismatch, samples)


def design_points(factors: dict[str, tuple[Any, ...] | Range], design: Design) -> list[Point]:
    """The points of ``design`` over ``factors`` (module docstring)."""
    names = list(factors)
    if design.kind == "grid":
        combos = itertools.product(*(factors[name] for name in names))
        return [Point(i, tuple(zip(names, combo, strict=True))) for i, combo in enumerate(combos)]
    rng = np.random.default_rng(design.seed)
    n = design.points
    columns = []
    for name in names:
        levels = factors[name]
        if design.kind == "random":
            unit = rng.random(n)
        else:  # latin hypercube: one draw in each of n strata, strata in random order
            unit = (rng.permutation(n) + rng.random(n)) / n
        if isinstance(levels, Range):
            values = [float(levels.minimum + u * (levels.maximum - levels.minimum)) for u in unit]
        else:
            values = [levels[min(int(u * len(levels)), len(levels) - 1)] for u in unit]
        columns.append(values)
    points, seen = [], set()
    for i in range(n):  # a point drawn twice (all factors lists of levels) runs once
        point = Point(len(points), tuple((name, columns[j][i]) for j, name in enumerate(names)))
        if point.key not in seen:
            seen.add(point.key)
            points.append(point)
    return points
