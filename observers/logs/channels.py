"""Channel maps: a foreign log's channel names, units and signs, read into our signals.

Real logs do not use the column names and units of :mod:`observers.logs.tables`: a yaw rate called
``yawRate`` in deg/s, a speed ``speedo_obd`` in km/h, a steering-wheel angle in degrees, time
in milliseconds. A channel map says, for each signal, where it is and how to convert it; a
map file (YAML) looks like this::

    time: {channel: t, unit: s}              # s, ms, us (µs), ns or datetime
    signals:                                 # the four measured signals, all required
      steer_angle: {channel: SW_pos_obd, unit: deg, steering_ratio: 15.0}
      speed: {channel: speedo_obd, unit: km/h}
      yaw_rate: {channel: yawRate, unit: deg/s, sign: -1}
      lateral_acceleration: {channel: ayCG, unit: g}
    truth:                                   # optional: ground truth to score against
      sideslip: {channel: beta_true, unit: rad}
    inputs:                                  # optional: further inputs a replay can use
      steer_angle_front_left: {channel: deltaFL, unit: rad}
      steer_angle_front_right: {channel: deltaFR, unit: rad}

A ROS 2 bag (:mod:`observers.logs.sources`) has topics of messages instead of channels: an entry
names the topic and the field path inside its message, and ``time`` says which clock to use —
each message's ``header.stamp`` (``source: header``) or the time the recorder received it
(``source: receive``)::

    time: {source: header}                   # header or receive
    signals:
      steer_angle: {topic: /steering, field: data, unit: deg, steering_ratio: 15.0}
      speed: {topic: /twist, field: twist.linear.x, unit: m/s}
      yaw_rate: {topic: /imu/data, field: angular_velocity.z, unit: rad/s}
      lateral_acceleration: {topic: /imu/data, field: linear_acceleration.y, unit: m/s^2}

A topic whose message type has no header (``std_msgs/msg/Float64``) takes its receive time
under ``source: header`` only when its entry says so: ``time: receive``.

``sign: -1`` flips a channel (a log in another sign convention: ISO 8855 and this project use
+ left for δ, r and a_y; SAE J670 has the lateral axis to the right and z down, so an SAE log
needs ``sign: -1`` on all three — the plausibility checks catch one or two flipped signs, not
all three, which only mirror the drive). For an MDF4 file the ``time`` entry is not needed:
each channel comes with its own master time in seconds. ``steering_ratio``
marks a steering-wheel angle: it is divided by the ratio to give the road-wheel angle. The
value in SI units is ``sign * factor * raw / steering_ratio``; the factors are in
:data:`UNITS` (exact: 1 deg = π/180 rad, 1 km/h = 1/3.6 m/s, 1 g = 9.80665 m/s², ISO 80000).

A log whose channels already carry our names needs no map: ``yaw_rate [rad/s]`` (a column of
:mod:`observers.logs.tables`), or ``yaw_rate`` with the unit ``rad/s`` stored beside it (an MDF4
channel's unit) — :func:`map_from_units` builds the map from the names and units it finds.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from observers.logs.tables import LogError
from truthsim.core import signal_names
from truthsim.core.checks import near_miss, positive

#: factor to SI for each unit a quantity may be given in, by the kind of quantity
UNITS: dict[str, dict[str, float]] = {
    "angle": {"rad": 1.0, "deg": math.pi / 180.0, "°": math.pi / 180.0},
    "angular rate": {"rad/s": 1.0, "deg/s": math.pi / 180.0, "°/s": math.pi / 180.0},
    "angular acceleration": {
        "rad/s^2": 1.0, "rad/s²": 1.0, "deg/s^2": math.pi / 180.0, "deg/s²": math.pi / 180.0,
    },
    "speed": {"m/s": 1.0, "km/h": 1.0 / 3.6, "kph": 1.0 / 3.6, "mph": 0.44704},
    "acceleration": {"m/s^2": 1.0, "m/s²": 1.0, "g": 9.80665},
    "stiffness": {"N/rad": 1.0, "N/deg": 180.0 / math.pi},
    "ratio": {"-": 1.0, "1": 1.0, "": 1.0},
}  # fmt: skip
#: factor to seconds for each unit a numeric time channel may be given in
TIME_UNITS: dict[str, float] = {"s": 1.0, "ms": 1e-3, "us": 1e-6, "µs": 1e-6, "ns": 1e-9}
DATETIME = "datetime"
#: a ROS 2 bag's clocks: each message's header.stamp, or the time the recorder received it
TIME_SOURCES = ("header", "receive")

#: the measured signals (short name -> log column) and the kind of each
SIGNALS: dict[str, tuple[str, str]] = {
    "steer_angle": (signal_names.STEER_ANGLE, "angle"),
    "speed": (signal_names.SPEED, "speed"),
    "yaw_rate": (signal_names.YAW_RATE, "angular rate"),
    "lateral_acceleration": (signal_names.LATERAL_ACCELERATION, "acceleration"),
}
#: the truth quantities a map may name (short name -> observer state column) and their kinds
TRUTH: dict[str, tuple[str, str]] = {
    "sideslip": (signal_names.SIDESLIP, "angle"),
    "yaw_rate": (signal_names.YAW_RATE, "angular rate"),
    "lateral_acceleration": (signal_names.LATERAL_ACCELERATION, "acceleration"),
    "sideslip_rate": (signal_names.SIDESLIP_RATE, "angular rate"),
    "yaw_acceleration": (signal_names.YAW_ACCELERATION, "angular acceleration"),
    "cornering_stiffness_front": (signal_names.CORNERING_STIFFNESS_FRONT, "stiffness"),
    "cornering_stiffness_rear": (signal_names.CORNERING_STIFFNESS_REAR, "stiffness"),
    "friction_coefficient": (signal_names.FRICTION_COEFFICIENT, "ratio"),
}


#: further inputs a map may name (short name -> column, kind): each front wheel's road-wheel
#: angle and the longitudinal acceleration, read by ``truthsim replay`` (observers ignore them)
INPUTS: dict[str, tuple[str, str]] = {
    "steer_angle_front_left": ("steer_angle_front_left [rad]", "angle"),
    "steer_angle_front_right": ("steer_angle_front_right [rad]", "angle"),
    "longitudinal_acceleration": ("longitudinal_acceleration [m/s^2]", "acceleration"),
}


class ChannelMapError(LogError):
    """A channel map is malformed or does not fit the log; the message names the entry."""


@dataclass(frozen=True)
class ChannelSpec:
    """Where one signal is and how to convert it to SI (module docstring).

    name: the short signal name (``yaw_rate``); column: our log column it becomes
    (``yaw_rate [rad/s]``); channel: the source channel; unit: its unit (a key of
    :data:`UNITS` for the signal's kind); sign: +1 or -1; steering_ratio: for a
    steering-wheel angle, steering-wheel / road-wheel angle [-], else None; topic, field: a
    ROS 2 bag's topic and the field path in its message (``angular_velocity.z``), else None
    (channel is then ``TOPIC:FIELD``, for messages); time_source: this topic's clock when it
    differs from the map's (``receive`` for a message type without a header), else None.
    """

    name: str
    column: str
    channel: str
    unit: str
    sign: float = 1.0
    steering_ratio: float | None = None
    topic: str | None = None
    field: str | None = None
    time_source: str | None = None

    @property
    def factor(self) -> float:
        """Raw value -> SI: sign · unit factor / steering ratio."""
        kind = _kind_of(self.name, self.column)
        ratio = 1.0 if self.steering_ratio is None else self.steering_ratio
        return self.sign * UNITS[kind][self.unit] / ratio

    def describe(self) -> str:
        """``yawRate [deg/s, sign -1]`` for reports."""
        extras = [self.unit]
        if self.sign < 0:
            extras.append("sign flipped")
        if self.steering_ratio is not None:
            extras.append(f"steering wheel / {self.steering_ratio:g}")
        return f"{self.channel} [{', '.join(extras)}]"


@dataclass(frozen=True)
class ChannelMap:
    """Time channel and unit, the four measured signals, optional truth and optional further
    inputs (:data:`INPUTS`; module docstring).

    time_channel None: the time comes with each channel (an MDF4 file's master channels, a
    ROS 2 bag's messages); time_source: for a bag, ``header`` or ``receive`` (else None).
    """

    time_channel: str | None
    time_unit: str
    signals: tuple[ChannelSpec, ...]
    truth: tuple[ChannelSpec, ...] = ()
    source: str = "channel map"
    time_source: str | None = None
    inputs: tuple[ChannelSpec, ...] = ()

    @property
    def names_topics(self) -> bool:
        """The map is a ROS 2 bag's: its entries name topics and fields."""
        return any(spec.topic is not None for spec in (*self.signals, *self.truth, *self.inputs))

    def __post_init__(self) -> None:
        if self.time_unit not in TIME_UNITS and self.time_unit != DATETIME:
            hint = near_miss(self.time_unit, [*TIME_UNITS, DATETIME])
            raise ChannelMapError(
                f"{self.source}: time unit {self.time_unit!r}{hint}; expected one of "
                f"{', '.join([*TIME_UNITS, DATETIME])}"
            )
        names = [spec.name for spec in self.signals]
        missing = [name for name in SIGNALS if name not in names]
        if missing:
            raise ChannelMapError(
                f"{self.source}: signals: missing {', '.join(missing)}; a map needs "
                f"{', '.join(SIGNALS)}"
            )
        if self.time_source not in (None, *TIME_SOURCES):
            raise ChannelMapError(
                f"{self.source}: time: source {self.time_source!r}"
                f"{near_miss(str(self.time_source), TIME_SOURCES)}; expected header or receive"
            )
        kinds = {spec.topic is not None for spec in (*self.signals, *self.truth, *self.inputs)}
        if len(kinds) > 1:
            raise ChannelMapError(
                f"{self.source}: every entry names either a channel (a table, an MDF4 file) or "
                "a topic and field (a ROS 2 bag), not a mix"
            )

    def channels(self) -> list[str]:
        """Every source channel the map reads (time first, then signals, truth, inputs)."""
        found = [self.time_channel] if self.time_channel else []
        for spec in (*self.signals, *self.truth, *self.inputs):
            if spec.channel not in found:
                found.append(spec.channel)
        return found


def _kind_of(name: str, column: str) -> str:
    for table in (SIGNALS, TRUTH, INPUTS):
        if name in table and table[name][0] == column:
            return table[name][1]
    raise ChannelMapError(f"no signal {name!r}")  # pragma: no cover - built by the loaders


def load_channel_map(path: str | Path) -> ChannelMap:
    """A channel map from a YAML file (module docstring), read by the project's one loader
    (:mod:`truthsim.core.yaml_files`: ``1e1`` is a number, a key given twice is an error);
    ChannelMapError naming the entry."""
    from truthsim.core.yaml_files import read_yaml

    path = Path(path)
    if not path.is_file():
        raise ChannelMapError(f"--channels {path}: no such file")
    return channel_map_from_mapping(read_yaml(path, error=ChannelMapError), str(path))


def channel_map_from_mapping(data: Any, source: str = "channel map") -> ChannelMap:
    """A channel map from a plain mapping in the file's format (module docstring)."""
    if not isinstance(data, Mapping):
        raise ChannelMapError(f"{source}: expected a mapping with time, signals (and truth)")
    sections = ["time", "signals", "truth", "inputs"]
    unknown = [key for key in data if key not in sections]
    if unknown:
        hint = near_miss(str(unknown[0]), sections)
        raise ChannelMapError(
            f"{source}: unknown key {unknown[0]!r}{hint}; expected {', '.join(sections)}"
        )
    time = data.get("time")
    time_source = None
    if time is None:
        time_channel, time_unit = None, "s"
    elif isinstance(time, Mapping) and set(time) <= {"channel", "unit"} and "channel" in time:
        time_channel, time_unit = str(time["channel"]), str(time.get("unit", "s"))
    elif isinstance(time, Mapping) and set(time) == {"source"}:
        time_channel, time_unit, time_source = None, "s", str(time["source"])
    else:
        raise ChannelMapError(
            f"{source}: time: expected {{channel: NAME, unit: s|ms|us|ns|datetime}} (a table) "
            "or {source: header|receive} (a ROS 2 bag)"
        )
    signals = _specs(data.get("signals"), SIGNALS, f"{source}: signals", required=True)
    truth = _specs(data.get("truth") or {}, TRUTH, f"{source}: truth", required=False)
    inputs = _specs(data.get("inputs") or {}, INPUTS, f"{source}: inputs", required=False)
    return ChannelMap(time_channel, time_unit, signals, truth, source, time_source, inputs)


def _specs(
    entries: Any, table: Mapping[str, tuple[str, str]], where: str, required: bool
) -> tuple[ChannelSpec, ...]:
    if not isinstance(entries, Mapping):
        raise ChannelMapError(f"{where}: expected a mapping of {', '.join(table)}")
    specs = []
    for name, entry in entries.items():
        if name not in table:
            raise ChannelMapError(
                f"{where}: unknown signal {name!r}{near_miss(str(name), table)}; known: "
                f"{', '.join(table)}"
            )
        specs.append(_spec(str(name), entry, table[name], f"{where}.{name}"))
    return tuple(specs)


def _spec(name: str, entry: Any, column_and_kind: tuple[str, str], where: str) -> ChannelSpec:
    column, kind = column_and_kind
    keys = ("channel", "topic", "field", "time", "unit", "sign", "steering_ratio")
    if not isinstance(entry, Mapping) or not ("channel" in entry or "topic" in entry):
        raise ChannelMapError(
            f"{where}: expected {{channel: NAME, unit: UNIT}} or, in a ROS 2 bag, "
            "{topic: /TOPIC, field: PATH, unit: UNIT}"
        )
    topic = field = None
    if "topic" in entry:
        if "channel" in entry or not isinstance(entry.get("field"), str) or not entry["field"]:
            raise ChannelMapError(
                f"{where}: a topic entry needs field (the path in the message, e.g. "
                "angular_velocity.z) and no channel"
            )
        topic, field = str(entry["topic"]), str(entry["field"])
    elif "field" in entry or "time" in entry:
        raise ChannelMapError(f"{where}: field and time belong to a topic entry (a ROS 2 bag)")
    time_source = entry.get("time")
    if time_source is not None and time_source not in TIME_SOURCES:
        raise ChannelMapError(
            f"{where}: time = {time_source!r}{near_miss(str(time_source), TIME_SOURCES)}; "
            "expected header or receive"
        )
    for key in entry:
        if key not in keys:
            raise ChannelMapError(
                f"{where}: unknown key {key!r}{near_miss(str(key), keys)}; known: {', '.join(keys)}"
            )
    unit = str(entry.get("unit", next(iter(UNITS[kind]))))
    if unit not in UNITS[kind]:
        raise ChannelMapError(
            f"{where}: unit {unit!r}{near_miss(unit, UNITS[kind])}; a {kind} is given in "
            f"{', '.join(u for u in UNITS[kind] if u)}"
        )
    sign = entry.get("sign", 1)
    if sign not in (1, -1) or isinstance(sign, bool):
        raise ChannelMapError(f"{where}: sign = {sign!r}: expected 1 or -1")
    ratio = entry.get("steering_ratio")
    if ratio is not None:
        if name != "steer_angle":
            raise ChannelMapError(f"{where}: steering_ratio applies only to steer_angle")
        ratio = positive(f"{where}: steering_ratio", ratio, error=ChannelMapError)
    channel = f"{topic}:{field}" if topic is not None else str(entry["channel"])
    return ChannelSpec(name, column, channel, unit, float(sign), ratio, topic, field, time_source)


def map_from_units(
    channel_units: Mapping[str, str | None], state_names: tuple[str, ...] = (), source: str = "log"
) -> ChannelMap | None:
    """The map of a log whose channels carry our names (module docstring), or None when the
    four measured signals are not all there.

    channel_units: channel name -> its unit (None if the file stores none). A channel named
    like one of our columns (``yaw_rate [rad/s]``) is taken in that unit; one named by the
    short name (``yaw_rate``) needs a unit of :data:`UNITS`. Truth: ``true_NAME`` or, for a
    state that is not measured, ``NAME`` — for the states in ``state_names``.
    """
    signals = []
    for name, (column, kind) in SIGNALS.items():
        spec = _by_name(name, column, kind, channel_units, source)
        if spec is None:
            return None
        signals.append(spec)
    truth = []
    for name, (column, kind) in TRUTH.items():
        if column not in state_names:
            continue
        candidates = [signal_names.TRUE_PREFIX + name]
        if name not in SIGNALS:
            candidates.append(name)
        for candidate in candidates:
            spec = _by_name(name, column, kind, channel_units, source, candidate)
            if spec is not None:
                truth.append(spec)
                break
    time_channel = next((c for c in (signal_names.TIME, "t", "time") if c in channel_units), None)
    time_unit = "s"
    if time_channel not in (None, signal_names.TIME):
        unit = channel_units[time_channel] or "s"
        time_unit = unit if unit in TIME_UNITS else "s"
    return ChannelMap(time_channel, time_unit, tuple(signals), tuple(truth), source)


def _by_name(
    name: str,
    column: str,
    kind: str,
    channel_units: Mapping[str, str | None],
    source: str,
    short: str | None = None,
) -> ChannelSpec | None:
    short = short or name
    unit_of_column = column.partition(" [")[2].rstrip("]")
    full = (
        (signal_names.TRUE_PREFIX + column)
        if short.startswith(signal_names.TRUE_PREFIX)
        else column
    )
    if full in channel_units:
        return ChannelSpec(name, column, full, unit_of_column)
    if short in channel_units:
        unit = channel_units[short]
        if unit is None or unit not in UNITS[kind]:
            raise ChannelMapError(
                f"{source}: channel {short!r} has unit {unit!r}; expected one of "
                f"{', '.join(u for u in UNITS[kind] if u)} (or give a channel map, --channels)"
            )
        return ChannelSpec(name, column, short, unit)
    return None
