"""Plug-in registries fed by entry-point groups; the observers' is ``truthsim.observers``.

Built-in observers register through the same group as third-party ones (see
``pyproject.toml``), so a package that declares, in its own pyproject::

    [project.entry-points."truthsim.observers"]
    my-observer = "my_package.module:MyObserver"

shows up in ``truthsim observers`` and can be named in a suite without any change here.
An entry point must name a subclass of :class:`observers.base.Observer`. Entry points are
loaded lazily: listing names costs nothing, importing happens on first use.

:class:`EntryPointRegistry` is the mechanism; ``truthsim`` uses it for its truth models too
(group ``truthsim.truth_models``).
"""

from __future__ import annotations

from importlib.metadata import EntryPoint, entry_points
from typing import Generic, TypeVar

from checks import near_miss
from observers.base import Observer

GROUP = "truthsim.observers"

Plugin = TypeVar("Plugin")


class UnknownObserverError(LookupError):
    """No observer of that name is registered."""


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


OBSERVERS: EntryPointRegistry[Observer] = EntryPointRegistry(
    GROUP, Observer, "observer", UnknownObserverError
)


def observer_names() -> list[str]:
    """Names of all registered observers, sorted."""
    return OBSERVERS.names()


def get_observer(name: str) -> type[Observer]:
    """The observer class registered as ``name``."""
    return OBSERVERS.get(name)


def describe_observers() -> list[tuple[str, str]]:
    """(name, one-line description) of every registered observer."""
    return OBSERVERS.describe()
