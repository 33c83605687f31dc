"""Plug-in registries fed by entry-point groups: the mechanism and the project's group names.

Built-in plug-ins register through the same groups as third-party ones (see
``pyproject.toml``): the observers under ``truthsim.observers`` (their registry:
:mod:`observers.installed`), the truth models under ``truthsim.truth_models``
(:mod:`truthsim.models.registry`). An entry must name a subclass of the registry's base
class. Entry points are loaded lazily: listing names costs nothing, importing happens on
first use. This module imports nothing of the project: the base class is given by the
registry's owner.
"""

from __future__ import annotations

from importlib.metadata import EntryPoint, entry_points
from typing import Generic, TypeVar

from truthsim.core.checks import near_miss

Plugin = TypeVar("Plugin")


class EntryPointRegistry(Generic[Plugin]):
    """Classes registered under one entry-point group, each a subclass of ``base``.

    group: the entry-point group; base: the class every entry must subclass; kind: what an
    entry is, for messages (``"observer"``); error: the exception raised for an unknown or
    broken entry.
    """

    def __init__(self, group: str, base: type[Plugin], kind: str, error: type[Exception]) -> None:
        self.group, self.base, self.kind, self.error = group, base, kind, error
        self._found: dict[str, EntryPoint] | None = None

    def _entry_points(self) -> dict[str, EntryPoint]:
        """The group's entry points, read from the installed packages' metadata once per
        process (about 4 ms a read; a study asks for its observers at every point). A package
        installed while the process runs is seen by the next process."""
        if self._found is None:
            self._found = {ep.name: ep for ep in entry_points(group=self.group)}
        return self._found

    def names(self) -> list[str]:
        """Names of all registered entries, sorted."""
        return sorted(self._entry_points())

    def get(self, name: str) -> type[Plugin]:
        """The class registered as ``name``."""
        registered = self._entry_points()
        if name not in registered:
            raise self.error(
                f"no {self.kind} named {name!r}{near_miss(name, registered)}; registered: "
                f"{', '.join(sorted(registered)) or 'none (is truthsim installed?)'}"
            )
        loaded = registered[name].load()
        if not (isinstance(loaded, type) and issubclass(loaded, self.base)):
            raise self.error(
                f"entry point {name!r} ({registered[name].value}) is not a "
                f"{self.base.__module__}.{self.base.__name__} subclass"
            )
        return loaded

    def describe(self) -> list[tuple[str, str]]:
        """(name, one-line description) of every entry; a plug-in that fails to load is
        listed with its error instead of breaking the listing."""
        rows = []
        for name in self.names():
            try:
                rows.append((name, self.get(name).description))
            except Exception as exc:  # noqa: BLE001 - a broken plug-in must not hide the others
                rows.append((name, f"(fails to load: {exc})"))
        return rows
