"""Reading YAML (vehicle, suite and manoeuvre files; ``-p`` / ``--set`` values) with the
numbers users write.

PyYAML follows YAML 1.1, which reads ``1.1724e5``, ``8e1`` or ``7e-1`` (an exponent without a
dot or a sign) as strings, so a vehicle file or ``-p speed_kph=8e1`` would be rejected as "not
a number". :class:`NumberLoader` is PyYAML's safe loader (no tags executed) that also reads
every float Python's ``float()`` accepts — exponents in any form, ``inf``, ``nan`` — as a
float; the checks then reject what is not finite with a clear message.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import yaml

from truthsim.errors import ConfigError

#: a float as Python's float() reads it (without the YAML 1.1 rules' dot and sign demands)
_PYTHON_FLOAT = re.compile(
    r"""^[-+]?(?:
        (?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9][0-9_]*)[eE][-+]?[0-9][0-9_]*
        |[0-9][0-9_]*\.[0-9_]*|\.[0-9][0-9_]*
        |inf|infinity|nan
    )$""",
    re.X | re.I,
)


class NumberLoader(yaml.SafeLoader):
    """yaml.SafeLoader that reads Python float syntax (``8e1``, ``1.1724e5``) as floats."""


NumberLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float", _PYTHON_FLOAT, list("-+0123456789.iInN")
)


def parse_yaml(text: str, source: str) -> Any:
    """The YAML document ``text``; a syntax error or a tag becomes a one-line ConfigError
    naming ``source`` and the place."""
    try:
        return yaml.load(text, Loader=NumberLoader)  # noqa: S506 - a SafeLoader subclass
    except yaml.YAMLError as exc:
        where = ""
        mark = getattr(exc, "problem_mark", None)
        if mark is not None:
            where = f" (line {mark.line + 1}, column {mark.column + 1})"
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise ConfigError(f"{source}: not valid YAML{where}: {problem}") from None


def read_yaml(path: Path) -> Any:
    """The YAML file ``path`` (errors name the file)."""
    try:
        text = path.read_text()
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"{path}: cannot be read: {exc}") from None
    return parse_yaml(text, str(path))
