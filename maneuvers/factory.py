"""Build a manoeuvre from a plain dict, as read from a YAML suite file.

Every spec has a ``type`` (one of :data:`KINDS`) and that type's keys, listed in
:data:`SPEC_KEYS` with their defaults (``REQUIRED`` = no default). Units are in the key
names: ``_kph`` km/h, ``_deg`` degrees, ``_s`` seconds, ``_m`` metres, ``_rad_s`` rad/s;
the manoeuvre objects themselves take SI values. Unknown keys are errors (with the closest
known key suggested), so a misspelt key never falls back silently to its default.
"""

from __future__ import annotations

import difflib
import math
import numbers
from collections.abc import Mapping
from pathlib import Path

from checks import positive

from .base import Maneuver
from .closed_loop import DoubleLaneChange, Overtaking
from .driver import DriverSettings
from .iso3888 import STANDARDS
from .open_loop import RampSteer, SinePassing, SteeringTrace, StepSteer


class ManeuverSpecError(ValueError):
    """A manoeuvre spec dict is malformed: unknown type or key, missing or bad value."""


#: marks a spec key that has no default
REQUIRED = object()

#: manoeuvre types and what each one is
KINDS: dict[str, str] = {
    "sine-passing": "sinusoidal steering δ0 sin(2π u t / L) at constant speed (the paper's)",
    "step-steer": "ISO 7401 step: fast linear ramp to a held steering-wheel angle",
    "ramp-steer": "slowly rising steering-wheel angle at constant speed (understeer gradient)",
    "steering-trace": "steering-wheel angle and speed replayed from a CSV file",
    "double-lane-change": "ISO 3888-1 / -2 lane change through cones, closed-loop driver",
    "overtaking": "highway overtaking, out one lane and back, closed-loop driver",
}

#: keys of the optional ``driver`` mapping of the closed-loop types, with their defaults
DRIVER_SPEC_KEYS: dict[str, object] = {
    "preview_time_s": DriverSettings.preview_time,
    "min_look_ahead_m": DriverSettings.min_look_ahead,
    "steering_lag_s": DriverSettings.steering_lag,
    "max_steering_wheel_angle_deg": math.degrees(DriverSettings.max_steering_wheel_angle),
    "max_steering_wheel_rate_rad_s": DriverSettings.max_steering_wheel_rate,
}

#: the keys of each type (besides ``type``) and their defaults
SPEC_KEYS: dict[str, dict[str, object]] = {
    "sine-passing": {
        "speed_kph": 80.0,
        "wavelength_m": 33.0,
        "amplitude_deg": 60.0,
        "duration_s": 10.0,
    },
    "step-steer": {
        "speed_kph": REQUIRED,
        "steering_wheel_angle_deg": REQUIRED,
        "ramp_time_s": 0.15,
        "start_time_s": 0.5,
        "duration_s": 10.0,
    },
    "ramp-steer": {
        "speed_kph": REQUIRED,
        "rate_rad_s": REQUIRED,
        "duration_s": 30.0,
        "start_time_s": 1.0,
    },
    "steering-trace": {"file": REQUIRED},
    "double-lane-change": {
        "standard": "iso3888-1",
        "speed_kph": 40.0,
        "approach_length_m": 20.0,
        "run_out_length_m": 30.0,
        "driver": {},
    },
    "overtaking": {
        "speed_kph": 100.0,
        "lane_width_m": 3.5,
        "approach_length_m": 40.0,
        "transition_length_m": 50.0,
        "passing_length_m": 60.0,
        "run_out_length_m": 80.0,
        "driver": {},
    },
}


def _check_keys(spec: Mapping[str, object], known: Mapping[str, object], where: str) -> None:
    """Raise on the first unknown or missing key of ``spec``."""
    for key in spec:
        if key not in known:
            close = difflib.get_close_matches(str(key), list(known), n=1, cutoff=0.6)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            raise ManeuverSpecError(
                f"{where}: unknown key {key!r}{hint} (known keys: {', '.join(known)})"
            )
    for key, default in known.items():
        if default is REQUIRED and key not in spec:
            raise ManeuverSpecError(f"{where}: missing required key {key!r}")


def _number(
    spec: Mapping[str, object],
    defaults: Mapping[str, object],
    key: str,
    where: str,
    *,
    condition: str = "> 0",
) -> float:
    """The value of ``key`` (or its default) as a float meeting ``condition``."""
    value = spec.get(key, defaults[key])
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ManeuverSpecError(f"{where}: {key} must be a number, got {value!r}")
    result = float(value)
    ok = (
        math.isfinite(result)
        and {
            "> 0": result > 0.0,
            ">= 0": result >= 0.0,
            "!= 0": result != 0.0,
            "any": True,
        }[condition]
    )
    if not ok:
        wanted = "a finite number" if condition == "any" else f"a finite number {condition}"
        raise ManeuverSpecError(f"{where}: {key} must be {wanted}, got {value!r}")
    return result


def _driver_settings(spec: Mapping[str, object], where: str) -> DriverSettings:
    driver = spec.get("driver")
    if driver is None:  # absent, or an empty ``driver:`` in YAML
        driver = {}
    where = f"{where}, driver"
    if not isinstance(driver, Mapping):
        raise ManeuverSpecError(f"{where}: must be a mapping of driver keys, got {driver!r}")
    _check_keys(driver, DRIVER_SPEC_KEYS, where)
    return DriverSettings(
        preview_time=_number(driver, DRIVER_SPEC_KEYS, "preview_time_s", where),
        min_look_ahead=_number(driver, DRIVER_SPEC_KEYS, "min_look_ahead_m", where),
        steering_lag=_number(driver, DRIVER_SPEC_KEYS, "steering_lag_s", where, condition=">= 0"),
        max_steering_wheel_angle=math.radians(
            _number(driver, DRIVER_SPEC_KEYS, "max_steering_wheel_angle_deg", where)
        ),
        max_steering_wheel_rate=_number(
            driver, DRIVER_SPEC_KEYS, "max_steering_wheel_rate_rad_s", where
        ),
    )


def from_spec(
    spec: Mapping[str, object],
    *,
    wheelbase: float,
    steering_ratio: float,
    vehicle_width: float | None = None,
    base_dir: Path | None = None,
) -> Maneuver:
    """Build the manoeuvre described by ``spec`` (module docstring, :data:`SPEC_KEYS`).

    wheelbase [m], steering_ratio [-] and vehicle_width [m] of the vehicle that will drive
    it (the closed-loop driver needs the first two, a lane change's cone layout the width,
    which may be None for any other manoeuvre); base_dir: folder that a
    steering trace's relative ``file`` is read from (default: the working directory).
    Raises :class:`ManeuverSpecError` on a malformed spec.
    """
    positive("wheelbase", wheelbase, "m")
    positive("steering_ratio", steering_ratio, "-")
    if vehicle_width is not None:
        positive("vehicle_width", vehicle_width, "m")
    if not isinstance(spec, Mapping):
        raise ManeuverSpecError(f"a manoeuvre spec must be a mapping, got {spec!r}")
    kind = spec.get("type")
    if kind is None:
        raise ManeuverSpecError(f"manoeuvre spec has no 'type'; known types: {', '.join(KINDS)}")
    if not isinstance(kind, str) or kind not in KINDS:
        close = difflib.get_close_matches(str(kind), list(KINDS), n=1, cutoff=0.6)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        raise ManeuverSpecError(
            f"unknown manoeuvre type {kind!r}{hint}; known types: {', '.join(KINDS)}"
        )
    where = f"manoeuvre {kind!r}"
    fields = {key: value for key, value in spec.items() if key != "type"}
    _check_keys(fields, SPEC_KEYS[kind], where)
    try:
        return _build(kind, fields, where, wheelbase, steering_ratio, vehicle_width, base_dir)
    except ManeuverSpecError:
        raise
    except ValueError as error:  # a constructor's check, or a bad steering-trace file
        raise ManeuverSpecError(f"{where}: {error}") from error


def _build(
    kind: str,
    fields: Mapping[str, object],
    where: str,
    wheelbase: float,
    steering_ratio: float,
    vehicle_width: float | None,
    base_dir: Path | None,
) -> Maneuver:
    """Construct a manoeuvre of ``kind`` from its checked spec ``fields``."""
    defaults = SPEC_KEYS[kind]

    def number(key: str, condition: str = "> 0") -> float:
        return _number(fields, defaults, key, where, condition=condition)

    if kind == "sine-passing":
        return SinePassing(
            speed=number("speed_kph") / 3.6,
            wavelength=number("wavelength_m"),
            amplitude=math.radians(number("amplitude_deg", "any")),
            duration=number("duration_s"),
        )
    if kind == "step-steer":
        return StepSteer(
            speed=number("speed_kph") / 3.6,
            amplitude=math.radians(number("steering_wheel_angle_deg", "any")),
            ramp_time=number("ramp_time_s", ">= 0"),
            start_time=number("start_time_s", ">= 0"),
            duration=number("duration_s"),
        )
    if kind == "ramp-steer":
        return RampSteer(
            speed=number("speed_kph") / 3.6,
            rate=number("rate_rad_s", "!= 0"),
            duration=number("duration_s"),
            start_time=number("start_time_s", ">= 0"),
        )
    if kind == "steering-trace":
        file = fields["file"]
        if not isinstance(file, (str, Path)) or not str(file):
            raise ManeuverSpecError(f"{where}: file must be a path, got {file!r}")
        path = Path(file)
        if not path.is_absolute() and base_dir is not None:
            path = Path(base_dir) / path
        if not path.is_file():
            raise ManeuverSpecError(f"{where}: file {str(path)!r} does not exist")
        return SteeringTrace.from_csv(path)
    driver_settings = _driver_settings(fields, where)
    if kind == "double-lane-change":
        standard = fields.get("standard", defaults["standard"])
        if standard not in STANDARDS:
            raise ManeuverSpecError(
                f"{where}: standard must be one of {', '.join(STANDARDS)}, got {standard!r}"
            )
        if vehicle_width is None:
            raise ManeuverSpecError(
                f"{where}: a double lane change needs the vehicle's width (its cone layout "
                "depends on it); none was given"
            )
        return DoubleLaneChange(
            vehicle_width=vehicle_width,
            wheelbase=wheelbase,
            steering_ratio=steering_ratio,
            standard=str(standard),
            speed=number("speed_kph") / 3.6,
            approach_length=number("approach_length_m"),
            run_out_length=number("run_out_length_m"),
            driver_settings=driver_settings,
        )
    return Overtaking(
        wheelbase=wheelbase,
        steering_ratio=steering_ratio,
        speed=number("speed_kph") / 3.6,
        lane_width=number("lane_width_m"),
        approach_length=number("approach_length_m"),
        transition_length=number("transition_length_m"),
        passing_length=number("passing_length_m"),
        run_out_length=number("run_out_length_m"),
        driver_settings=driver_settings,
    )
