"""Steering and speed inputs for truthsim: open-loop manoeuvres, ISO 3888 cone courses and
a closed-loop path-following driver.

Depends on numpy only (nothing else of the project). Angles are at the steering wheel
[rad], positive to the left; ISO 8855 earth frame (x forward, y left); SI units
throughout, degrees and km/h only in spec-dict keys ending ``_deg`` / ``_kph``.

    open loop     SinePassing, StepSteer, RampSteer, SteeringTrace
    closed loop   DoubleLaneChange (ISO 3888-1 / -2), Overtaking
    driver        PathFollowingDriver, DriverSettings
    cones         cone_layout, iso3888_1_layout, iso3888_2_layout, count_cone_hits
    from YAML     from_spec, MANEUVER_TYPES (one entry per type), KINDS, SPEC_KEYS
"""

from .base import Maneuver, ReferencePath, VehiclePose
from .closed_loop import DoubleLaneChange, Overtaking
from .driver import DriverSettings, PathFollowingDriver
from .factory import (
    DRIVER_KEYS,
    KINDS,
    MANEUVER_TYPES,
    REQUIRED,
    SPEC_KEYS,
    ManeuverSpecError,
    ManeuverType,
    SpecKey,
    from_spec,
)
from .iso3888 import (
    STANDARDS,
    ConeHits,
    ConeLayout,
    Gate,
    cone_layout,
    count_cone_hits,
    iso3888_1_layout,
    iso3888_2_layout,
)
from .open_loop import RampSteer, SinePassing, SteeringTrace, StepSteer
from .paths import Hold, lane_change_path, lateral_deviation, path_curvature

__all__ = [
    "DRIVER_KEYS",
    "KINDS",
    "MANEUVER_TYPES",
    "REQUIRED",
    "SPEC_KEYS",
    "STANDARDS",
    "ConeHits",
    "ConeLayout",
    "DoubleLaneChange",
    "DriverSettings",
    "Gate",
    "Hold",
    "Maneuver",
    "ManeuverSpecError",
    "ManeuverType",
    "Overtaking",
    "PathFollowingDriver",
    "RampSteer",
    "ReferencePath",
    "SinePassing",
    "SpecKey",
    "SteeringTrace",
    "StepSteer",
    "VehiclePose",
    "cone_layout",
    "count_cone_hits",
    "from_spec",
    "iso3888_1_layout",
    "iso3888_2_layout",
    "lane_change_path",
    "lateral_deviation",
    "path_curvature",
]
