"""The truth models a suite or ``truthsim simulate`` can name (SPEC §3), registered through
the entry-point group ``truthsim.truth_models`` — the built-ins (``pyproject.toml``) as well as
third-party ones. A package that declares, in its own pyproject::

    [project.entry-points."truthsim.truth_models"]
    my-truth = "my_package.module:MyTruthModel"

shows up in ``truthsim truth-models`` and can be named in a suite's ``truth:``. The entry must
name a subclass of :class:`truthsim.models.base.TruthModel`; it is loaded on first use.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from observers.registry import EntryPointRegistry
from truthsim.errors import ConfigError
from truthsim.models.base import TruthModel

if TYPE_CHECKING:
    from truthsim.vehicle import VehicleParameters

GROUP = "truthsim.truth_models"

TRUTH_MODELS: EntryPointRegistry[TruthModel] = EntryPointRegistry(
    GROUP, TruthModel, "truth model", ConfigError
)


def truth_model_names() -> list[str]:
    """Names of all registered truth models, sorted."""
    return TRUTH_MODELS.names()


def get_truth_model(name: str) -> type[TruthModel]:
    """The truth-model class registered as ``name`` (ConfigError with a hint if unknown)."""
    return TRUTH_MODELS.get(name)


def make_truth_model(name: str, vehicle: VehicleParameters) -> TruthModel:
    """Build the truth model ``name`` for ``vehicle``."""
    return get_truth_model(name).from_vehicle(vehicle)


def describe_truth_models() -> list[tuple[str, str]]:
    """(name, one-line description) of every registered truth model."""
    return TRUTH_MODELS.describe()
