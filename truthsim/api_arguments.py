"""The Python API's argument checks: a wrong type is a ``TypeError`` naming the function, the
argument and what it accepts; a value of the right type that is wrong a ``ConfigError``.

Used by :mod:`truthsim.api` and :mod:`truthsim.api_logs`, so that each public function checks
its arguments at the boundary the way the command line checks its options.
"""

from __future__ import annotations

import numbers
import os
from collections.abc import Mapping, Sequence
from pathlib import Path

import pandas as pd

from observers.logs.channels import ChannelMap
from observers.model import SingleTrackParameters
from truthsim.errors import ConfigError
from truthsim.pipeline.suite import (
    parse_seeds,
)
from truthsim.vehicle import VehicleParameters, load_vehicle

PATH_TYPES = (str, os.PathLike)
PATH_WORDS = "a path (str or pathlib.Path)"
VEHICLE_WORDS = "a built-in vehicle name, a vehicle file or a VehicleParameters"


def describe(value: object) -> str:
    """``value`` for a message: its repr, short; a table by its shape."""
    if isinstance(value, pd.DataFrame | pd.Series):
        return f"a {type(value).__name__} of {len(value)} rows"
    text = repr(value)
    return text if len(text) <= 60 else f"{text[:57]}..."


def require(
    function: str, argument: str, value: object, accepted: tuple[type, ...], what: str
) -> None:
    """TypeError ``"FUNCTION: ARGUMENT = VALUE: expected WHAT"`` unless ``value`` is one of
    the ``accepted`` types (a bool is not a number)."""
    if isinstance(value, accepted) and not (isinstance(value, bool) and bool not in accepted):
        return
    raise TypeError(f"{function}: {argument} = {describe(value)}: expected {what}")


def check_number(function: str, argument: str, value: object) -> None:
    require(function, argument, value, (numbers.Real,), "a number")


def check_flag(function: str, argument: str, value: object) -> None:
    require(function, argument, value, (bool,), "True or False")


def check_path_or_none(function: str, argument: str, value: object) -> None:
    if value is not None:
        require(function, argument, value, PATH_TYPES, f"{PATH_WORDS} or None")


def seed_of(function: str, seed: object) -> int | tuple[int, ...]:
    """A noise seed: an integer >= 0, or a tuple of them (the form the suites derive per
    case); TypeError for another type, ConfigError for a negative one."""
    entries = seed if isinstance(seed, tuple) and seed else (seed,)
    for entry in entries:
        if isinstance(entry, bool) or not isinstance(entry, numbers.Integral):
            raise TypeError(
                f"{function}: seed = {describe(seed)}: expected an integer >= 0 (or a tuple "
                "of them)"
            )
        if entry < 0:
            raise ConfigError(f"{function}: seed = {seed!r}: expected an integer >= 0")
    return tuple(int(e) for e in seed) if isinstance(seed, tuple) else int(seed)


def seed_list(function: str, seeds: object) -> list[int] | None:
    """``seeds`` of run_suite as the CLI's ``--seed``: None, an integer >= 0 or a sequence of
    distinct ones (:func:`truthsim.pipeline.suite.parse_seeds`); a string is not a list."""
    if seeds is None:
        return None
    what = "an integer >= 0 or a list of distinct integers >= 0"
    if isinstance(seeds, numbers.Integral) and not isinstance(seeds, bool):
        seeds = [seeds]
    if isinstance(seeds, str | bytes) or not isinstance(seeds, Sequence):
        raise TypeError(f"{function}: seeds = {describe(seeds)}: expected {what}")
    if any(isinstance(s, bool) or not isinstance(s, numbers.Integral) for s in seeds):
        raise TypeError(f"{function}: seeds = {describe(seeds)}: expected {what}")
    return parse_seeds([int(s) for s in seeds], f"{function}: seeds")


def name_list(function: str, argument: str, names: object) -> list[str] | None:
    """None, one name (a string) or a sequence of names."""
    if names is None:
        return None
    if isinstance(names, str):
        return [names]
    what = "a name (str) or a list of names"
    if not isinstance(names, Sequence) or not all(isinstance(n, str) for n in names):
        raise TypeError(f"{function}: {argument} = {describe(names)}: expected {what}")
    if not names:
        raise ConfigError(f"{function}: {argument} = []: expected at least one name (or None)")
    return list(names)


def check_vehicle(function: str, vehicle: object, single_track: bool = False) -> None:
    accepted: tuple[type, ...] = (VehicleParameters, *PATH_TYPES)
    what = VEHICLE_WORDS
    if single_track:
        accepted, what = (*accepted, SingleTrackParameters), f"{what} or SingleTrackParameters"
    require(function, "vehicle", vehicle, accepted, what)


def check_channels(function: str, channels: object) -> None:
    if channels is not None:
        require(
            function,
            "channels",
            channels,
            (ChannelMap, Mapping, *PATH_TYPES),
            "a channel-map file, a mapping in that format, a ChannelMap or None",
        )


def check_log_file(function: str, log: object) -> None:
    if isinstance(log, pd.DataFrame):
        raise TypeError(
            f"{function}: log = {describe(log)}: expected the path of a measurement file "
            "(CSV, Parquet or MDF4); a DataFrame in the log format goes to run_observer() "
            "and score()"
        )
    require(function, "log", log, PATH_TYPES, f"the path of a measurement file ({PATH_WORDS})")


def check_frame(function: str, argument: str, frame: object, what: str) -> pd.DataFrame:
    if isinstance(frame, PATH_TYPES):
        raise TypeError(
            f"{function}: {argument} = {frame!r}: expected {what}, not a path (read the file "
            "with pandas.read_csv or pandas.read_parquet first)"
        )
    require(function, argument, frame, (pd.DataFrame,), what)
    return frame


def vehicle_of(vehicle: VehicleParameters | str | Path) -> VehicleParameters:
    return vehicle if isinstance(vehicle, VehicleParameters) else load_vehicle(vehicle)
