"""Vehicle parameters: a frozen, validated type filled from YAML (docs/models/observers.md,
docs/models/truth-models.md; Reina & Messina 2019, Table 1).

A vehicle file has the single-track data every truth model and observer needs at the top
level, an optional ``body`` section (outer dimensions, for cone hits) and an optional
``two_track`` section (the extra data of the 7-DOF truth, docs/models/truth-models.md). Every key is
required
inside the sections that are present; unknown keys are rejected with a near-miss hint.
A ``sources`` mapping (free text) records where each number came from. An optional
``sensors`` section gives the car's sensor errors in the key format of a suite's ``sensors``
mapping (:data:`truthsim.sensor_settings.SENSOR_KEYS`, checked on load); a suite or case
overrides it key by key (:func:`truthsim.pipeline.sensors.sensor_settings_for`).

Built-in vehicles live in ``truthsim/vehicles/*.yaml`` and are loaded by name
(``paper-sedan``); anything else is read as a path.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import tyres
from observers.model import SingleTrackParameters
from truthsim.config import read_yaml
from truthsim.core.checks import gauss_markov_parameters, near_miss, non_negative, number, positive
from truthsim.errors import ConfigError
from truthsim.sensor_settings import checked_sensor_mapping

BUILTIN_DIR = Path(__file__).parent / "vehicles"
GRAVITY = 9.81  # m/s^2, used throughout truthsim


@dataclass(frozen=True)
class BodyDimensions:
    """Outer dimensions for cone-hit counting: width, length, CG to front bumper [m]."""

    width: float
    length: float
    cg_to_front_bumper: float

    def __post_init__(self) -> None:
        _require_positive(self, ("width", "length", "cg_to_front_bumper"))


#: the replay disturbances of a calibrated twin, (standard deviation, correlation time) field
#: names of :class:`TwoTrackData`
REPLAY_DISTURBANCE_FIELDS = (
    ("replay_steer_disturbance_std_deg", "replay_steer_disturbance_time_s"),
    ("replay_lateral_force_disturbance_std_n", "replay_lateral_force_disturbance_time_s"),
    ("replay_yaw_moment_disturbance_std_n_m", "replay_yaw_moment_disturbance_time_s"),
)


@dataclass(frozen=True)
class TwoTrackData:
    """Data of the 7-DOF two-track truth (docs/models/truth-models.md).

    cg_height [m]; track_front, track_rear [m]; wheel_radius (effective rolling radius) [m];
    wheel_inertia_front, wheel_inertia_rear (spin inertia of one wheel) [kg m^2];
    roll_stiffness_front_share [-] in (0, 1): front axle's share of the total roll stiffness,
    which sets how lateral load transfer splits between the axles; tyre_front, tyre_rear:
    .tir property files (resolved relative to the vehicle file, then in ``tyres/data``).

    roll_gradient_deg_per_g [deg/g] (optional, None = no body roll): the quasi-static body
    roll per g of lateral specific force, a positive number (typically 3-7 deg/g for a
    passenger car); the 7-DOF truth then writes a ``roll_angle [rad]`` column
    φ = roll_gradient · f_y / g (:mod:`truthsim.models.two_track`, "Body roll and road bank").
    roll_stiffness [N m/rad] (optional, instead of the roll gradient): the total roll stiffness
    of both axles; the roll gradient is then M g h / (K_φ − M g h) rad per g (roll axis at the
    ground, as the load transfer assumes), which needs K_φ > M g h.

    downforce_area C_z A [m^2] (optional, 0 = none): aerodynamic downforce
    F_z,aero = ½ ρ C_z A v_x², added to the axle loads before the load transfer, a share
    downforce_front_share [-] (0 to 1) on the front axle (:mod:`truthsim.models.two_track`,
    "Aerodynamic downforce"; docs/models/truth-models.md).

    replay_steer_disturbance_std_deg [deg], replay_steer_disturbance_time_s [s] (optional,
    0 = none): an unmodelled front lateral-force disturbance of a calibrated twin, used only by
    a replay's twin log (:func:`truthsim.twin.replay.run_replay`): a first-order Gauss-Markov
    process of this standard deviation and correlation time added to the road-wheel angle the
    truth gets and not read by the steer sensor (docs/guide/twin.md).

    replay_lateral_force_disturbance_std_n [N], replay_lateral_force_disturbance_time_s [s],
    replay_yaw_moment_disturbance_std_n_m [N m], replay_yaw_moment_disturbance_time_s [s]
    (optional, 0 = none): an unmodelled body disturbance of a calibrated twin, used only by a
    replay's twin log (a simulation takes its own from a suite's or a study's
    ``body_disturbance`` or ``simulate --body-disturbance``): two independent first-order
    Gauss-Markov processes of these standard deviations and correlation times, a lateral
    force F_d at the CG and a yaw moment M_d, added to the 7-DOF body equations
    (:func:`truthsim.twin.replay.body_disturbance_of`,
    :func:`truthsim.models.two_track_equations.body_rates`; docs/guide/twin.md).

    yaw_inertia [kg m^2] (optional, None = the vehicle's ``yaw_inertia``): the 7-DOF truth's own
    yaw inertia, a calibrated twin's (``truthsim calibrate --fit yaw_inertia``); the observers
    keep the vehicle's single-track ``yaw_inertia``, the car's published data.
    """

    cg_height: float
    track_front: float
    track_rear: float
    wheel_radius: float
    wheel_inertia_front: float
    wheel_inertia_rear: float
    roll_stiffness_front_share: float
    tyre_front: Path
    tyre_rear: Path
    roll_gradient_deg_per_g: float | None = None
    roll_stiffness: float | None = None
    downforce_area: float = 0.0
    downforce_front_share: float = 0.5
    replay_steer_disturbance_std_deg: float = 0.0
    replay_steer_disturbance_time_s: float = 0.0
    replay_lateral_force_disturbance_std_n: float = 0.0
    replay_lateral_force_disturbance_time_s: float = 0.0
    replay_yaw_moment_disturbance_std_n_m: float = 0.0
    replay_yaw_moment_disturbance_time_s: float = 0.0
    yaw_inertia: float | None = None

    def __post_init__(self) -> None:
        if self.yaw_inertia is not None:
            inertia = positive("two_track.yaw_inertia", self.yaw_inertia, "kg m^2",
                               error=ConfigError)  # fmt: skip
            object.__setattr__(self, "yaw_inertia", inertia)
        # the replay disturbances (off by default): a standard deviation and, with it, a
        # correlation time > 0 each
        for std_name, time_name in REPLAY_DISTURBANCE_FIELDS:
            std, time = gauss_markov_parameters(
                std_name, getattr(self, std_name), time_name, getattr(self, time_name),
                prefix="two_track.", error=ConfigError,
            )  # fmt: skip
            object.__setattr__(self, std_name, std)
            object.__setattr__(self, time_name, time)
        # aerodynamic downforce (off by default)
        area = non_negative("two_track.downforce_area", self.downforce_area, "m^2",
                            error=ConfigError)  # fmt: skip
        object.__setattr__(self, "downforce_area", area)
        front = self.downforce_front_share
        if not (isinstance(front, (int, float)) and not isinstance(front, bool)
                and 0.0 <= front <= 1.0):  # fmt: skip
            raise ConfigError(
                f"two_track.downforce_front_share = {front!r}: expected a number from 0 to 1"
            )
        object.__setattr__(self, "downforce_front_share", float(front))
        if self.roll_stiffness is not None:
            if self.roll_gradient_deg_per_g is not None:
                raise ConfigError(
                    "two_track: roll_gradient_deg_per_g and roll_stiffness both given; give one "
                    "(the roll gradient follows from the roll stiffness)"
                )
            stiffness = positive(
                "two_track.roll_stiffness", self.roll_stiffness, "N m/rad", error=ConfigError
            )
            object.__setattr__(self, "roll_stiffness", stiffness)
        if self.roll_gradient_deg_per_g is not None:
            gradient = non_negative(
                "two_track.roll_gradient_deg_per_g", self.roll_gradient_deg_per_g,
                "deg/g", error=ConfigError,
            )  # fmt: skip
            object.__setattr__(self, "roll_gradient_deg_per_g", gradient)
        _require_positive(
            self,
            (
                "cg_height",
                "track_front",
                "track_rear",
                "wheel_radius",
                "wheel_inertia_front",
                "wheel_inertia_rear",
            ),
        )
        share = self.roll_stiffness_front_share
        if not 0.0 < share < 1.0:
            raise ConfigError(
                f"roll_stiffness_front_share = {share!r}: expected a number between 0 and 1"
            )


@dataclass(frozen=True)
class VehicleParameters:
    """A vehicle, SI units (Reina & Messina 2019, Table 1 for the paper car).

    mass [kg]; yaw_inertia [kg m^2]; cg_to_front_axle (a), cg_to_rear_axle (b) [m];
    cornering_stiffness_front, cornering_stiffness_rear: nominal axle cornering stiffness
    (both tyres of the axle) of the linear model [N/rad]; steering_ratio [-]:
    steering-wheel angle / road-wheel angle (20 for the paper car). sensors: the car's sensor
    errors, a mapping in the key format of :data:`truthsim.sensor_settings.SENSOR_KEYS`
    (empty: the defaults), checked on construction.
    """

    name: str
    mass: float
    yaw_inertia: float
    cg_to_front_axle: float
    cg_to_rear_axle: float
    cornering_stiffness_front: float
    cornering_stiffness_rear: float
    steering_ratio: float
    body: BodyDimensions | None = None
    two_track: TwoTrackData | None = None
    sources: dict[str, str] = field(default_factory=dict, compare=False)
    sensors: dict[str, float] = field(default_factory=dict, hash=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "sensors", checked_sensor_mapping(self.sensors, "sensors"))
        if self.two_track is not None and self.two_track.roll_stiffness is not None:
            overturning = self.mass * GRAVITY * self.two_track.cg_height
            if not self.two_track.roll_stiffness > overturning:
                raise ConfigError(
                    f"two_track.roll_stiffness = {self.two_track.roll_stiffness:g} N m/rad: "
                    f"expected more than M g h = {overturning:.0f} N m/rad, else the body "
                    "would not stand up against its own weight"
                )
        _require_positive(
            self,
            (
                "mass",
                "yaw_inertia",
                "cg_to_front_axle",
                "cg_to_rear_axle",
                "cornering_stiffness_front",
                "cornering_stiffness_rear",
                "steering_ratio",
            ),
        )

    @property
    def wheelbase(self) -> float:
        """a + b [m]."""
        return self.cg_to_front_axle + self.cg_to_rear_axle

    def static_axle_loads(self) -> tuple[float, float]:
        """Static front and rear axle loads M g b / L and M g a / L [N]."""
        weight = self.mass * GRAVITY
        return (
            weight * self.cg_to_rear_axle / self.wheelbase,
            weight * self.cg_to_front_axle / self.wheelbase,
        )

    def single_track(self) -> SingleTrackParameters:
        """The plain parameters an observer takes (observers know no simulator code)."""
        return SingleTrackParameters(
            mass=self.mass,
            yaw_inertia=self.yaw_inertia,
            cg_to_front_axle=self.cg_to_front_axle,
            cg_to_rear_axle=self.cg_to_rear_axle,
            cornering_stiffness_front=self.cornering_stiffness_front,
            cornering_stiffness_rear=self.cornering_stiffness_rear,
        )

    def require_body(self) -> BodyDimensions:
        if self.body is None:
            raise ConfigError(f"vehicle {self.name!r} has no 'body' section (width, length, ...)")
        return self.body

    def roll_gradient(self) -> float | None:
        """The quasi-static body roll per lateral specific force [rad per m/s^2] of the
        ``two_track`` section: roll_gradient_deg_per_g in SI, or from roll_stiffness K_φ,
        M h / (K_φ − M g h) — the moment balance about a roll axis at the ground, K_φ φ =
        M h (f_y + g φ) (Gillespie, *Fundamentals of Vehicle Dynamics*, ch. 7, with the roll
        centres at the ground as the load transfer assumes); None without either."""
        data = self.two_track
        if data is None:
            return None
        if data.roll_gradient_deg_per_g is not None:
            return math.radians(data.roll_gradient_deg_per_g) / GRAVITY
        if data.roll_stiffness is not None:
            overturning = self.mass * GRAVITY * data.cg_height
            return self.mass * data.cg_height / (data.roll_stiffness - overturning)
        return None

    def require_two_track(self) -> TwoTrackData:
        if self.two_track is None:
            raise ConfigError(
                f"vehicle {self.name!r} has no 'two_track' section: the 7-DOF truth needs "
                "cg_height, track widths, wheel radius and inertia, roll split and tyre files"
            )
        return self.two_track

    def with_cornering_stiffness(self, front: float, rear: float) -> VehicleParameters:
        """A copy with other nominal axle cornering stiffness [N/rad]."""
        return dataclasses.replace(
            self, cornering_stiffness_front=front, cornering_stiffness_rear=rear
        )


def builtin_vehicles() -> list[str]:
    """Names of the vehicles shipped with truthsim."""
    return sorted(p.stem for p in BUILTIN_DIR.glob("*.yaml"))


def vehicle_file(name_or_path: str | Path) -> Path | None:
    """The YAML file of a built-in vehicle's name or of a vehicle file's path; None if there
    is none."""
    builtin = BUILTIN_DIR / f"{name_or_path}.yaml"
    if builtin.is_file():
        return builtin
    path = Path(name_or_path)
    return path if path.is_file() else None


def load_vehicle(name_or_path: str | Path) -> VehicleParameters:
    """Load a built-in vehicle by name, or a vehicle YAML file by path."""
    text = str(name_or_path)
    path = vehicle_file(text)
    if path is not None:
        return vehicle_from_file(path)
    raise ConfigError(
        f"vehicle {text!r}: no built-in vehicle of that name and no such file; "
        f"built-in vehicles: {', '.join(builtin_vehicles())}{near_miss(text, builtin_vehicles())}"
    )


def vehicle_from_file(path: Path) -> VehicleParameters:
    """Read and validate one vehicle YAML file; errors name the file and the field."""
    data = read_yaml(path)
    try:
        return vehicle_from_mapping(data, default_name=path.stem, base_dir=path.parent)
    except ConfigError as exc:
        raise ConfigError(f"{path}: {exc}") from None


def vehicle_from_mapping(
    data: Any, *, default_name: str = "vehicle", base_dir: Path | None = None
) -> VehicleParameters:
    """Build a vehicle from a plain mapping (as read from YAML)."""
    if not isinstance(data, dict):
        raise ConfigError(f"expected a mapping of vehicle fields, got {type(data).__name__}")
    data = dict(data)
    body = data.pop("body", None)
    two_track = data.pop("two_track", None)
    sources = data.pop("sources", {}) or {}
    if not isinstance(sources, dict):
        raise ConfigError("'sources' must be a mapping of field name to text")
    sensors = checked_sensor_mapping(data.pop("sensors", None), "sensors")
    data.setdefault("name", default_name)
    fields = _checked_fields(
        VehicleParameters, data, "vehicle", skip={"body", "two_track", "sources", "sensors"}
    )
    if body is not None:
        fields["body"] = BodyDimensions(**_checked_fields(BodyDimensions, body, "body"))
    if two_track is not None:
        raw = _checked_fields(TwoTrackData, two_track, "two_track")
        for key in ("tyre_front", "tyre_rear"):
            raw[key] = resolve_tyre_file(str(raw[key]), base_dir, f"two_track.{key}")
        fields["two_track"] = TwoTrackData(**raw)
    return VehicleParameters(
        **fields, sources={str(k): str(v) for k, v in sources.items()}, sensors=sensors
    )


def resolve_tyre_file(name: str, base_dir: Path | None, key: str) -> Path:
    """The .tir file ``name``: beside ``base_dir`` (the vehicle or study file's folder), as
    given, or in ``tyres/data``; ``key`` names the field in the error."""
    tyre_data_dir = Path(tyres.__file__).parent / "data"
    candidates = [Path(name)]
    if base_dir is not None:
        candidates.insert(0, base_dir / name)
    candidates.append(tyre_data_dir / name)
    for candidate in candidates:
        if candidate.is_file():
            return candidate.resolve()
    raise ConfigError(
        f"{key} = {name!r}: no such tyre property file (looked beside the file that names it "
        f"and in {tyre_data_dir})"
    )


def _checked_fields(cls: type, data: Any, where: str, skip: set[str] = frozenset()) -> dict:
    """Check a mapping against a dataclass: no unknown, no missing key, numbers finite."""
    if not isinstance(data, dict):
        raise ConfigError(f"'{where}' must be a mapping, got {type(data).__name__}")
    spec = {f.name: f for f in dataclasses.fields(cls) if f.name not in skip}
    for key in data:
        if key not in spec:
            raise ConfigError(
                f"unknown key {where}.{key}{near_miss(str(key), spec)}; "
                f"expected keys: {', '.join(spec)}"
            )
    out: dict[str, Any] = {}
    for name, f in spec.items():
        if name not in data:
            if f.default is not dataclasses.MISSING or f.default_factory is not dataclasses.MISSING:
                continue
            raise ConfigError(f"missing key {where}.{name}")
        value = data[name]
        if f.type in ("float", float):
            value = number(f"{where}.{name}", value, error=ConfigError)
        out[name] = value
    return out


def _require_positive(obj: object, names: tuple[str, ...]) -> None:
    for name in names:
        positive(name, getattr(obj, name), error=ConfigError)
