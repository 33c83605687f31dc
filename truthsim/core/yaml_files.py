"""Reading YAML the one way every file of the project is read: suites, studies, vehicle files,
channel maps, and the ``-p`` / ``--set`` values of the command line.

Two rules on top of PyYAML's safe loader (no tags executed):

* **numbers as users write them**: PyYAML follows YAML 1.1, which reads ``1e1``, ``8e1``,
  ``1.0e1`` or ``7e-1`` (an exponent without a dot or a sign) as strings, so
  ``steering_ratio: 1e1`` would be refused as "not a number". :class:`StrictLoader` reads
  every float Python's ``float()`` accepts as a float; ``.inf`` and ``.nan`` are floats too,
  and each field's check (:func:`truthsim.core.checks.number`,
  :func:`truthsim.core.checks.positive`) refuses what is not
  finite where a finite number is needed;
* **no silent choice**: a key given twice in one mapping is an error naming the key and both
  lines (PyYAML keeps the last one silently: a second ``observers:`` would replace the
  first). Keys brought in by a merge (``<<: *defaults``) may be overridden, as YAML intends.

Each caller passes the error class its users catch (``truthsim`` passes ``ConfigError``, the
channel maps ``ChannelMapError``), as for the checks in :mod:`truthsim.core.checks`.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import yaml

__all__ = ["StrictLoader", "parse_yaml", "read_yaml"]

#: a float as Python's float() reads it (without the YAML 1.1 rules' dot and sign demands)
_PYTHON_FLOAT = re.compile(
    r"""^[-+]?(?:
        (?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9][0-9_]*)[eE][-+]?[0-9][0-9_]*
        |[0-9][0-9_]*\.[0-9_]*|\.[0-9][0-9_]*
        |inf|infinity|nan
    )$""",
    re.X | re.I,
)
_MERGE_TAG = "tag:yaml.org,2002:merge"


class DuplicateKeyError(yaml.constructor.ConstructorError):
    """A mapping gives the same key twice (the message names the key and both lines)."""


class StrictLoader(yaml.SafeLoader):
    """yaml.SafeLoader that reads Python float syntax (``1e1``, ``1.1724e5``) as floats and
    refuses a key given twice in one mapping (module docstring)."""

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict:
        if isinstance(node, yaml.MappingNode):
            first: dict[Any, yaml.Mark] = {}
            for key_node, _ in node.value:
                if key_node.tag == _MERGE_TAG:
                    continue
                key = self.construct_object(key_node, deep=True)
                try:
                    hash(key)
                except TypeError:
                    continue  # PyYAML's own message follows: a key must be hashable
                mark = key_node.start_mark
                if key in first:
                    raise DuplicateKeyError(
                        None, None,
                        f"duplicate key {key!r} ({_places(first[key], mark)}): give each key once",
                        mark,
                    )  # fmt: skip
                first[key] = mark
        return super().construct_mapping(node, deep=deep)


def _places(first: yaml.Mark, second: yaml.Mark) -> str:
    """``line 4 and line 7``; on one line (a flow mapping) with the columns."""
    if first.line == second.line:
        return f"line {first.line + 1}, columns {first.column + 1} and {second.column + 1}"
    return f"line {first.line + 1} and line {second.line + 1}"


StrictLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float", _PYTHON_FLOAT, list("-+0123456789.iInN")
)


def parse_yaml(text: str, source: str, *, error: type[Exception] = ValueError) -> Any:
    """The YAML document ``text``; a syntax error, a tag or a duplicate key becomes one line
    ``error("SOURCE: not valid YAML (line L, column C): PROBLEM")``."""
    try:
        return yaml.load(text, Loader=StrictLoader)  # noqa: S506 - a SafeLoader subclass
    except DuplicateKeyError as exc:
        raise error(f"{source}: {exc.problem}") from None
    except yaml.YAMLError as exc:
        where = ""
        mark = getattr(exc, "problem_mark", None)
        if mark is not None:
            where = f" (line {mark.line + 1}, column {mark.column + 1})"
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise error(f"{source}: not valid YAML{where}: {problem}") from None


def read_yaml(path: str | Path, *, error: type[Exception] = ValueError) -> Any:
    """The YAML file ``path`` (:func:`parse_yaml`; errors name the file)."""
    path = Path(path)
    try:
        text = path.read_text()
    except (OSError, UnicodeDecodeError) as exc:
        raise error(f"{path}: cannot be read: {exc}") from None
    return parse_yaml(text, str(path), error=error)
