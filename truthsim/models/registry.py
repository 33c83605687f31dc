"""The truth models a suite or ``truthsim simulate`` can name (SPEC §3)."""

from __future__ import annotations

from collections.abc import Callable

from truthsim.errors import ConfigError, near_miss
from truthsim.models.base import Plant
from truthsim.vehicle import VehicleParameters


def _linear(vehicle: VehicleParameters) -> Plant:
    from truthsim.models.single_track import LinearSingleTrack

    return LinearSingleTrack(vehicle.single_track())


def _linear_discrete(vehicle: VehicleParameters) -> Plant:
    from truthsim.models.single_track import DiscreteLinearSingleTrack

    return DiscreteLinearSingleTrack(vehicle.single_track())


def _two_track(vehicle: VehicleParameters) -> Plant:
    from truthsim.models.two_track import TwoTrackModel

    return TwoTrackModel(vehicle)


#: name -> (factory, one-line description)
TRUTH_MODELS: dict[str, tuple[Callable[[VehicleParameters], Plant], str]] = {
    "linear-single-track": (
        _linear,
        "linear bicycle model (SPEC §2 equations), continuous, integrated with solve_ivp",
    ),
    "linear-single-track-discrete": (
        _linear_discrete,
        "the paper observer's own Euler-discretised bicycle model (SPEC §7 reference truth)",
    ),
    "two-track-7dof": (
        _two_track,
        "7-DOF two-track vehicle with PAC96 tyres and quasi-static load transfer (SPEC §3b)",
    ),
}


def make_truth_model(name: str, vehicle: VehicleParameters) -> Plant:
    """Build the truth model ``name`` for ``vehicle``."""
    if name not in TRUTH_MODELS:
        raise ConfigError(
            f"unknown truth model {name!r}{near_miss(name, TRUTH_MODELS)}; "
            f"known: {', '.join(TRUTH_MODELS)}"
        )
    return TRUTH_MODELS[name][0](vehicle)
