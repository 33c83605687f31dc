"""The truth models a suite or ``truthsim simulate`` can name (docs/models/truth-models.md),
registered through
the entry-point group ``truthsim.truth_models`` — the built-ins (``pyproject.toml``) as well as
third-party ones. A package that declares, in its own pyproject::

    [project.entry-points."truthsim.truth_models"]
    my-truth = "my_package.module:MyTruthModel"

shows up in ``truthsim truth-models`` and can be named in a suite's ``truth:``. The entry must
name a subclass of :class:`truthsim.models.base.TruthModel`; it is loaded on first use.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from truthsim.core.plugins import EntryPointRegistry
from truthsim.errors import ConfigError
from truthsim.models.base import RoadBank, TruthModel, checked_road_friction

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


def make_truth_model(
    name: str,
    vehicle: VehicleParameters,
    road_friction: float = 1.0,
    road_bank: RoadBank | None = None,
) -> TruthModel:
    """Build the truth model ``name`` for ``vehicle`` on a road of relative friction
    ``road_friction`` (> 0; 1, the default, is the tyre data's own grip).

    The number is checked by :func:`~truthsim.models.base.checked_road_friction`, the road by
    the model class (:meth:`~truthsim.models.base.TruthModel.check_road_friction`: anything
    but 1 needs a model that declares
    :attr:`~truthsim.models.base.TruthModel.has_road_friction`), and the model is built with
    ``from_vehicle(vehicle, road_friction=...)``. The 7-DOF truth scales both tyres' Magic
    Formula peak-friction factors λμx, λμy (LMUX, LMUY) by it, which scales μx, μy, hence Dx,
    Dy and the vertical shifts SVx, SVy, and leaves Kxκ and Kyα (the cornering stiffness) as
    they are (:meth:`tyres.magic_formula.MagicFormulaTyre.with_friction_scaling`).

    road_bank: the road's bank (None: flat), for a model that declares
    :attr:`~truthsim.models.base.TruthModel.has_road_bank` (it gets ``road_bank=...`` too);
    any other model refuses one.
    """
    road_friction = checked_road_friction(road_friction, f"truth model {name!r}: road_friction")
    model_class = get_truth_model(name)
    model_class.check_road_friction(road_friction)
    options: dict[str, object] = {}
    if road_bank is not None:
        if not isinstance(road_bank, RoadBank):
            raise ConfigError(
                f"truth model {name!r}: road_bank = {road_bank!r}: expected a RoadBank"
            )
        if not model_class.has_road_bank:
            raise ConfigError(
                f"truth model {name!r} takes no road bank: a banked road needs two-track-7dof"
            )
        options["road_bank"] = road_bank
    return model_class.from_vehicle(vehicle, road_friction=road_friction, **options)


def describe_truth_models() -> list[tuple[str, str]]:
    """(name, one-line description) of every registered truth model."""
    return TRUTH_MODELS.describe()
