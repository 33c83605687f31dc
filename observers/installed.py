"""The installed observers: every class registered under the entry-point group
``truthsim.observers``, by name.

Built-in observers register through the same group as third-party ones (see
``pyproject.toml``), so a package that declares, in its own pyproject::

    [project.entry-points."truthsim.observers"]
    my-observer = "my_package.module:MyObserver"

shows up in ``truthsim observers`` and can be named in a suite without any change here.
An entry point must name a subclass of :class:`observers.base.Observer`. The mechanism:
:class:`truthsim.core.plugins.EntryPointRegistry`.
"""

from __future__ import annotations

from observers.base import Observer
from truthsim.core.plugins import EntryPointRegistry

GROUP = "truthsim.observers"


class UnknownObserverError(LookupError):
    """No observer of that name is registered."""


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
