"""The observer registry, fed by the entry-point group ``truthsim.observers``.

Built-in observers register through the same group as third-party ones (see
``pyproject.toml``), so a package that declares, in its own pyproject::

    [project.entry-points."truthsim.observers"]
    my-observer = "my_package.module:MyObserver"

shows up in ``truthsim observers`` and can be named in a suite without any change here.
An entry point must name a subclass of :class:`observers.base.Observer`. Entry points are
loaded lazily: listing names costs nothing, importing happens on first use.
"""

from __future__ import annotations

from importlib.metadata import EntryPoint, entry_points

from checks import near_miss
from observers.base import Observer

GROUP = "truthsim.observers"


class UnknownObserverError(LookupError):
    """No observer of that name is registered."""


def _entry_points() -> dict[str, EntryPoint]:
    return {ep.name: ep for ep in entry_points(group=GROUP)}


def observer_names() -> list[str]:
    """Names of all registered observers, sorted."""
    return sorted(_entry_points())


def get_observer(name: str) -> type[Observer]:
    """The observer class registered as ``name``."""
    registered = _entry_points()
    if name not in registered:
        raise UnknownObserverError(
            f"no observer named {name!r}{near_miss(name, registered)}; registered: "
            f"{', '.join(sorted(registered)) or 'none (is truthsim installed?)'}"
        )
    loaded = registered[name].load()
    if not (isinstance(loaded, type) and issubclass(loaded, Observer)):
        raise UnknownObserverError(
            f"entry point {name!r} ({registered[name].value}) is not an Observer subclass"
        )
    return loaded


def describe_observers() -> list[tuple[str, str]]:
    """(name, one-line description) of every registered observer; a plug-in that fails to
    load is listed with its error instead of breaking the listing."""
    rows = []
    for name in observer_names():
        try:
            rows.append((name, get_observer(name).description))
        except Exception as exc:  # noqa: BLE001 - a broken plug-in must not hide the others
            rows.append((name, f"(fails to load: {exc})"))
    return rows
