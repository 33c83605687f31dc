"""Build a manoeuvre from a plain dict, as read from a YAML suite file.

Every manoeuvre type is one entry of :data:`MANEUVER_TYPES`: its name, a description, its spec
keys (each with its default — or :data:`REQUIRED` —, its check, and the constructor argument
it fills, converted to SI) and the class or function that builds it. A new manoeuvre is one
class plus one entry here. Units are in the key names: ``_kph`` km/h, ``_deg`` degrees, ``_s``
seconds, ``_m`` metres, ``_rad_s`` rad/s; the manoeuvre objects themselves take SI values.
Unknown keys are errors (with the closest known key suggested), so a misspelt key never falls
back silently to its default.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from truthsim.core.checks import near_miss, non_negative, number, positive

from .base import Maneuver
from .closed_loop import DoubleLaneChange, Overtaking
from .driver import DriverSettings
from .iso3888 import STANDARDS
from .open_loop import RampSteer, SinePassing, SteeringTrace, StepSteer


class ManeuverSpecError(ValueError):
    """A manoeuvre spec dict is malformed: unknown type or key, missing or bad value."""


#: marks a spec key that has no default
REQUIRED = object()


def _kph(value: float) -> float:
    return value / 3.6


@dataclass(frozen=True)
class SpecKey:
    """One key of a manoeuvre spec.

    name: the key (its unit in the name); default: its value when absent (:data:`REQUIRED`:
    it must be given); check: ``"> 0"``, ``">= 0"``, ``"!= 0"`` or ``"any"`` for a finite
    number, ``"choice"`` for one of ``choices``, ``"path"`` for a file, ``"driver"`` for the
    driver mapping (:data:`DRIVER_KEYS`); argument: the constructor keyword it fills;
    to_si: converts the number to the constructor's SI unit.
    """

    name: str
    argument: str
    default: object = REQUIRED
    check: str = "> 0"
    to_si: Callable[[float], float] = float
    choices: tuple[str, ...] = ()


@dataclass(frozen=True)
class ManeuverType:
    """One manoeuvre type: kind (the spec's ``type``), description, keys, build (called with
    the keys' arguments and the vehicle geometry it asks for in ``vehicle``: any of
    ``"wheelbase"``, ``"steering_ratio"``, ``"vehicle_width"``)."""

    kind: str
    description: str
    keys: tuple[SpecKey, ...]
    build: Callable[..., Maneuver]
    vehicle: tuple[str, ...] = ()


#: keys of the optional ``driver`` mapping of the closed-loop types (DriverSettings fields)
DRIVER_KEYS = (
    SpecKey("preview_time_s", "preview_time", DriverSettings.preview_time),
    SpecKey("min_look_ahead_m", "min_look_ahead", DriverSettings.min_look_ahead),
    SpecKey("steering_lag_s", "steering_lag", DriverSettings.steering_lag, ">= 0"),
    SpecKey(
        "max_steering_wheel_angle_deg",
        "max_steering_wheel_angle",
        math.degrees(DriverSettings.max_steering_wheel_angle),
        to_si=math.radians,
    ),
    SpecKey(
        "max_steering_wheel_rate_rad_s",
        "max_steering_wheel_rate",
        DriverSettings.max_steering_wheel_rate,
    ),
)
_DRIVER = SpecKey("driver", "driver_settings", {}, "driver")
_PATH_FOLLOWING = ("wheelbase", "steering_ratio")

#: every manoeuvre type, by the name a spec's ``type`` gives
MANEUVER_TYPES: dict[str, ManeuverType] = {
    entry.kind: entry
    for entry in (
        ManeuverType(
            "sine-passing",
            "sinusoidal steering δ0 sin(2π u t / L) at constant speed (the paper's)",
            (
                SpecKey("speed_kph", "speed", 80.0, to_si=_kph),
                SpecKey("wavelength_m", "wavelength", 33.0),
                SpecKey("amplitude_deg", "amplitude", 60.0, "any", math.radians),
                SpecKey("duration_s", "duration", 10.0),
            ),
            SinePassing,
        ),
        ManeuverType(
            "step-steer",
            "ISO 7401 step: fast linear ramp to a held steering-wheel angle",
            (
                SpecKey("speed_kph", "speed", to_si=_kph),
                SpecKey("steering_wheel_angle_deg", "amplitude", check="any", to_si=math.radians),
                SpecKey("ramp_time_s", "ramp_time", 0.15, ">= 0"),
                SpecKey("start_time_s", "start_time", 0.5, ">= 0"),
                SpecKey("duration_s", "duration", 10.0),
            ),
            StepSteer,
        ),
        ManeuverType(
            "ramp-steer",
            "slowly rising steering-wheel angle at constant speed (understeer gradient)",
            (
                SpecKey("speed_kph", "speed", to_si=_kph),
                SpecKey("rate_rad_s", "rate", check="!= 0"),
                SpecKey("duration_s", "duration", 30.0),
                SpecKey("start_time_s", "start_time", 1.0, ">= 0"),
            ),
            RampSteer,
        ),
        ManeuverType(
            "steering-trace",
            "steering-wheel angle and speed replayed from a CSV file",
            (SpecKey("file", "path", check="path"),),
            SteeringTrace.from_csv,
        ),
        ManeuverType(
            "double-lane-change",
            "ISO 3888-1 / -2 lane change through cones, closed-loop driver",
            (
                SpecKey("standard", "standard", "iso3888-1", "choice", choices=STANDARDS),
                SpecKey("speed_kph", "speed", 40.0, to_si=_kph),
                SpecKey("approach_length_m", "approach_length", 20.0),
                SpecKey("run_out_length_m", "run_out_length", 30.0),
                _DRIVER,
            ),
            DoubleLaneChange,
            vehicle=(*_PATH_FOLLOWING, "vehicle_width"),
        ),
        ManeuverType(
            "overtaking",
            "highway overtaking, out one lane and back, closed-loop driver",
            (
                SpecKey("speed_kph", "speed", 100.0, to_si=_kph),
                SpecKey("lane_width_m", "lane_width", 3.5),
                SpecKey("approach_length_m", "approach_length", 40.0),
                SpecKey("transition_length_m", "transition_length", 50.0),
                SpecKey("passing_length_m", "passing_length", 60.0),
                SpecKey("run_out_length_m", "run_out_length", 80.0),
                _DRIVER,
            ),
            Overtaking,
            vehicle=_PATH_FOLLOWING,
        ),
    )
}

#: manoeuvre types and what each one is
KINDS: dict[str, str] = {kind: entry.description for kind, entry in MANEUVER_TYPES.items()}
#: the keys of each type (besides ``type``) and their defaults
SPEC_KEYS: dict[str, dict[str, object]] = {
    kind: {key.name: key.default for key in entry.keys} for kind, entry in MANEUVER_TYPES.items()
}


def _check_keys(spec: Mapping[str, object], keys: tuple[SpecKey, ...], where: str) -> None:
    """Raise on the first unknown or missing key of ``spec``."""
    known = [key.name for key in keys]
    for name in spec:
        if name not in known:
            raise ManeuverSpecError(
                f"{where}: unknown key {name!r}{near_miss(name, known)}; "
                f"known keys: {', '.join(known)}"
            )
    for key in keys:
        if key.default is REQUIRED and key.name not in spec:
            raise ManeuverSpecError(f"{where}: missing required key {key.name!r}")


def _arguments(
    spec: Mapping[str, object], keys: tuple[SpecKey, ...], where: str, base_dir: Path | None
) -> dict[str, Any]:
    """The constructor arguments of ``keys``: each spec value (or default), checked and in SI."""
    _check_keys(spec, keys, where)
    arguments: dict[str, Any] = {}
    for key in keys:
        value = spec.get(key.name, key.default)
        arguments[key.argument] = _value(key, value, f"{where}: {key.name}", base_dir)
    return arguments


def _value(key: SpecKey, value: object, name: str, base_dir: Path | None) -> Any:
    """One spec value, checked as its key says."""
    if key.check == "choice":
        if value not in key.choices:
            raise ManeuverSpecError(
                f"{name} = {value!r}: expected one of {', '.join(key.choices)}"
                f"{near_miss(value, key.choices)}"
            )
        return str(value)
    if key.check == "path":
        if not isinstance(value, (str, Path)) or not str(value):
            raise ManeuverSpecError(f"{name} = {value!r}: expected a file path")
        path = Path(value)
        if not path.is_absolute() and base_dir is not None:
            path = Path(base_dir) / path
        if not path.is_file():
            raise ManeuverSpecError(f"{name}: file {str(path)!r} does not exist")
        return path
    if key.check == "driver":
        driver = {} if value is None else value  # absent, or an empty ``driver:`` in YAML
        if not isinstance(driver, Mapping):
            raise ManeuverSpecError(f"{name} = {value!r}: expected a mapping of driver keys")
        return DriverSettings(**_arguments(driver, DRIVER_KEYS, name, base_dir))
    if key.check == "> 0":
        result = positive(name, value, error=ManeuverSpecError)
    elif key.check == ">= 0":
        result = non_negative(name, value, error=ManeuverSpecError)
    else:
        result = number(name, value, error=ManeuverSpecError)
        if key.check == "!= 0" and result == 0.0:
            raise ManeuverSpecError(f"{name} = {value!r}: expected a non-zero number")
    return key.to_si(result)


def from_spec(
    spec: Mapping[str, object],
    *,
    wheelbase: float,
    steering_ratio: float,
    vehicle_width: float | None = None,
    base_dir: Path | None = None,
) -> Maneuver:
    """Build the manoeuvre described by ``spec`` (module docstring, :data:`MANEUVER_TYPES`).

    wheelbase [m], steering_ratio [-] and vehicle_width [m] of the vehicle that will drive
    it (the closed-loop driver needs the first two, a lane change's cone layout the width,
    which may be None for any other manoeuvre); base_dir: folder that a
    steering trace's relative ``file`` is read from (default: the working directory).
    Raises :class:`ManeuverSpecError` on a malformed spec.
    """
    geometry = {
        "wheelbase": positive("wheelbase", wheelbase, "m"),
        "steering_ratio": positive("steering_ratio", steering_ratio, "-"),
        "vehicle_width": (
            None if vehicle_width is None else positive("vehicle_width", vehicle_width, "m")
        ),
    }
    if not isinstance(spec, Mapping):
        raise ManeuverSpecError(f"a manoeuvre spec must be a mapping, got {spec!r}")
    kind = spec.get("type")
    if kind is None:
        raise ManeuverSpecError(
            f"manoeuvre spec has no 'type'; known types: {', '.join(MANEUVER_TYPES)}"
        )
    if not isinstance(kind, str) or kind not in MANEUVER_TYPES:
        raise ManeuverSpecError(
            f"unknown manoeuvre type {kind!r}{near_miss(kind, MANEUVER_TYPES)}; "
            f"known types: {', '.join(MANEUVER_TYPES)}"
        )
    entry = MANEUVER_TYPES[kind]
    where = f"manoeuvre {kind!r}"
    fields = {key: value for key, value in spec.items() if key != "type"}
    arguments = _arguments(fields, entry.keys, where, base_dir)
    if "vehicle_width" in entry.vehicle and vehicle_width is None:
        raise ManeuverSpecError(
            f"{where}: needs the vehicle's width (its cone layout depends on it; a vehicle "
            "file gives it in its 'body' section); none was given"
        )
    arguments.update({name: geometry[name] for name in entry.vehicle})
    try:
        return entry.build(**arguments)
    except ManeuverSpecError:
        raise
    except ValueError as error:  # a constructor's check, or a bad steering-trace file
        raise ManeuverSpecError(f"{where}: {error}") from error
