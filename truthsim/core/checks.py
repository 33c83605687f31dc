"""Input checks shared by every package: a value that must be a (positive) number, and the
"did you mean …?" hint for a misspelt name.

This is the bottom of the dependency graph: it imports nothing of the project, so ``tyres``,
``maneuvers``, ``observers`` and ``truthsim`` can all use it and the rules live once. Every
message names the field, the value and what was expected, e.g.
``speed = -1.0: expected a positive number [m/s]``. Each caller passes the error class its
users catch (``ValueError`` by default; ``truthsim`` passes ``ConfigError``, the observers
``ObserverSettingsError``).
"""

from __future__ import annotations

import difflib
import math
import numbers
from collections.abc import Iterable

__all__ = ["gauss_markov_parameters", "near_miss", "non_negative", "number", "positive"]


def _expected(what: str, unit: str) -> str:
    return f"{what} [{unit}]" if unit else what


def number(
    name: str, value: object, unit: str = "", *, error: type[Exception] = ValueError
) -> float:
    """``value`` as a finite float, else ``error`` naming ``name`` (bools are not numbers)."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise error(f"{name} = {value!r}: expected {_expected('a number', unit)}")
    result = float(value)
    if not math.isfinite(result):
        raise error(f"{name} = {value!r}: expected {_expected('a finite number', unit)}")
    return result


def positive(
    name: str, value: object, unit: str = "", *, error: type[Exception] = ValueError
) -> float:
    """``value`` as a finite float > 0, else ``error`` naming ``name``."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real) or not value > 0:
        raise error(f"{name} = {value!r}: expected {_expected('a positive number', unit)}")
    return number(name, value, unit, error=error)


def non_negative(
    name: str, value: object, unit: str = "", *, error: type[Exception] = ValueError
) -> float:
    """``value`` as a finite float >= 0, else ``error`` naming ``name``."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real) or not value >= 0:
        raise error(f"{name} = {value!r}: expected {_expected('a number >= 0', unit)}")
    return number(name, value, unit, error=error)


def gauss_markov_parameters(
    std_name: str,
    std: object,
    time_name: str,
    time: object,
    *,
    prefix: str = "",
    unit: str = "",
    error: type[Exception] = ValueError,
) -> tuple[float, float]:
    """(σ, τ) of a first-order Gauss-Markov process, else ``error`` naming the field: the
    standard deviation σ ``std`` [``unit``] and the correlation time τ ``time`` [s] each a
    finite number >= 0, and τ > 0 whenever σ > 0 (σ = 0: the process is off, τ unused).
    ``prefix`` goes before both names in the message (``two_track.``)."""
    std = non_negative(f"{prefix}{std_name}", std, unit, error=error)
    time = non_negative(f"{prefix}{time_name}", time, "s", error=error)
    if std > 0.0 and not time > 0.0:
        raise error(
            f"{prefix}{time_name} = {time!r}: expected a correlation time > 0 s with "
            f"{std_name} > 0"
        )
    return std, time


def near_miss(name: object, known: Iterable[str]) -> str:
    """``" (did you mean 'X'?)"`` when ``name`` is close to one of ``known``, else ``""``."""
    match = difflib.get_close_matches(str(name), list(known), n=1)
    return f" (did you mean {match[0]!r}?)" if match else ""
