"""Reading YAML (vehicle, suite, study, manoeuvre and observer-settings files; ``-p`` /
``--set`` values) with the numbers users write and no key given twice:
:mod:`truthsim.core.yaml_files`, the one loader of the project, with truthsim's
:class:`~truthsim.errors.ConfigError`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from truthsim.core import yaml_files
from truthsim.errors import ConfigError


def parse_yaml(text: str, source: str) -> Any:
    """The YAML document ``text``; a syntax error, a tag or a duplicate key becomes a one-line
    ConfigError naming ``source`` and the place."""
    return yaml_files.parse_yaml(text, source, error=ConfigError)


def read_yaml(path: Path) -> Any:
    """The YAML file ``path`` (errors name the file)."""
    return yaml_files.read_yaml(path, error=ConfigError)


def read_settings_file(path: str | Path, where: str = "--settings") -> dict[str, Any]:
    """The mapping ``setting: value`` of an observer-settings file (as ``truthsim tune`` writes,
    docs/guide/tuning.md); ConfigError naming ``where`` and
    the file for a missing file or anything but a mapping of names. The values are checked
    by the observer (:meth:`Observer.from_settings`)."""
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"{where} {path}: no such file")
    data = read_yaml(path)
    if data is None:
        return {}
    if not isinstance(data, dict) or not all(isinstance(key, str) for key in data):
        raise ConfigError(
            f"{where} {path}: expected a mapping of setting names to values "
            f"(as truthsim tune writes), got {type(data).__name__}"
        )
    return dict(data)
