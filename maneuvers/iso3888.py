"""Cone layouts of the ISO 3888 lane-change courses, and counting cone hits.

Coordinates: ISO 8855 earth frame, x along the course, y to the left; the lane change goes
to the left. ``b`` is the vehicle width [m]. The course starts (entry of section 1) at
``x = start_x``; the centre of section 1 is on ``y = 0``.

ISO 3888-1 (severe lane change, "double lane change")::

    section   length        lane width          lateral position
    1 entry   15 m          1.1 b + 0.25        centred on y = 0
    2         30 m          (no cones)          lane change to the left
    3 side    25 m          1.2 b + 0.25        right cone line 3.5 m left of section 1's
    4         25 m          (no cones)          lane change back
    5 exit    15 m (or 30)  1.3 b + 0.25        right cone line in line with section 1's

    total 110 m (125 m with the 30 m exit lane)

ISO 3888-2 (obstacle avoidance, "moose test")::

    section   length        lane width                  lateral position
    1 entry   12 m          1.1 b + 0.25                centred on y = 0
    2         13.5 m        (no cones)
    3 side    11 m          b + 1                       right cone line 1 m left of the
                                                        left cone line of section 1
    4         12.5 m        (no cones)
    5 exit    12 m          1.3 b + 0.25, at least 3 m  right cone line in line with
                                                        section 1's

    total 61 m

Our reading of the "offset" in ISO 3888-1: the 3.5 m is measured between the cone lines on
the same (right-hand) side of sections 1 and 3, so the lane centre moves by
``3.5 + (w3 - w1) / 2`` (3.59 m for b = 1.8 m). In both courses the exit lane shares its
right-hand cone line with the entry lane (it is wider, so its centre sits
``(w5 - w1) / 2`` to the left of y = 0).

Cones stand on the lane boundaries (a cone's centre on the boundary line), in pairs left
and right, at the entry and exit of each coned section and evenly in between, no further
apart than ``cone_spacing`` (default 3 m; the standards' drawings use a few cones per
section, this is our choice). Sections 2 and 4 have no cones.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from truthsim.core.checks import non_negative, number, positive

from .base import ReferencePath

#: the standards this module knows, as accepted by :func:`cone_layout`
STANDARDS = ("iso3888-1", "iso3888-2")


@dataclass(frozen=True)
class Gate:
    """One coned section of the course: a lane between two cone lines.

    section: its number in the standard (1, 3 or 5); x_entry, x_exit [m] where the section
    begins and ends; y_left, y_right [m] the left and right cone lines.
    """

    section: int
    x_entry: float
    x_exit: float
    y_left: float
    y_right: float

    @property
    def width(self) -> float:
        """Lane width between the cone lines [m]."""
        return self.y_left - self.y_right

    @property
    def y_centre(self) -> float:
        """Lateral position of the lane centre [m]."""
        return 0.5 * (self.y_left + self.y_right)

    @property
    def length(self) -> float:
        """Length of the section [m]."""
        return self.x_exit - self.x_entry


@dataclass(frozen=True, eq=False)
class ConeLayout:
    """The cones of one ISO 3888 course for one vehicle width.

    standard: ``"iso3888-1"`` or ``"iso3888-2"``; vehicle_width [m] the ``b`` it was built
    for; cone_x, cone_y [m] the cone positions (read-only arrays); cone_section the section
    number of each cone; gates the three coned sections in order; centre_line the polyline
    through the gate centres at each gate's entry and exit (six points).
    """

    standard: str
    vehicle_width: float
    cone_x: np.ndarray = field(repr=False)
    cone_y: np.ndarray = field(repr=False)
    cone_section: np.ndarray = field(repr=False)
    gates: tuple[Gate, ...]
    centre_line: ReferencePath = field(repr=False)

    def __post_init__(self) -> None:
        for name in ("cone_x", "cone_y", "cone_section"):
            array = np.array(getattr(self, name))
            array.setflags(write=False)
            object.__setattr__(self, name, array)
        if not self.cone_x.shape == self.cone_y.shape == self.cone_section.shape:
            raise ValueError(
                f"cone_x, cone_y, cone_section must have one shape, got {self.cone_x.shape}, "
                f"{self.cone_y.shape}, {self.cone_section.shape}"
            )

    @property
    def x_entry(self) -> float:
        """Where the course begins (entry of section 1) [m]."""
        return self.gates[0].x_entry

    @property
    def x_exit(self) -> float:
        """Where the course ends (exit of section 5) [m]."""
        return self.gates[-1].x_exit

    @property
    def cone_count(self) -> int:
        """Number of cones."""
        return int(self.cone_x.size)


def _build_layout(
    standard: str,
    vehicle_width: float,
    sections: list[tuple[float, float | None, float | None]],
    cone_spacing: float,
    start_x: float,
) -> ConeLayout:
    """sections: (length, width, y_right) per section; width None = no cones."""
    gates: list[Gate] = []
    cone_x: list[np.ndarray] = []
    cone_y: list[np.ndarray] = []
    cone_section: list[np.ndarray] = []
    x = start_x
    for section, (length, width, y_right) in enumerate(sections, start=1):
        if width is not None and y_right is not None:
            gate = Gate(section, x, x + length, y_right + width, y_right)
            gates.append(gate)
            count = int(np.ceil(length / cone_spacing - 1e-9)) + 1
            xs = np.linspace(gate.x_entry, gate.x_exit, count)
            for y_line in (gate.y_left, gate.y_right):
                cone_x.append(xs)
                cone_y.append(np.full(count, y_line))
                cone_section.append(np.full(count, section))
        x += length
    centre_x = [value for gate in gates for value in (gate.x_entry, gate.x_exit)]
    centre_y = [gate.y_centre for gate in gates for _ in range(2)]
    step = np.hypot(np.diff(centre_x), np.diff(centre_y))
    centre_line = ReferencePath(
        station=np.concatenate([[0.0], np.cumsum(step)]),
        x=np.array(centre_x),
        y=np.array(centre_y),
    )
    return ConeLayout(
        standard=standard,
        vehicle_width=vehicle_width,
        cone_x=np.concatenate(cone_x),
        cone_y=np.concatenate(cone_y),
        cone_section=np.concatenate(cone_section),
        gates=tuple(gates),
        centre_line=centre_line,
    )


def iso3888_1_layout(
    vehicle_width: float,
    *,
    exit_length: float = 15.0,
    cone_spacing: float = 3.0,
    start_x: float = 0.0,
) -> ConeLayout:
    """ISO 3888-1 double lane change for a vehicle ``vehicle_width`` [m] wide.

    exit_length [m]: length of section 5 (15 m; some layouts use 30 m). cone_spacing [m]:
    largest distance between neighbouring cones of one line. start_x [m]: entry of
    section 1. Geometry in the module docstring.
    """
    b = positive("vehicle_width", vehicle_width, "m")
    exit_length = positive("exit_length", exit_length, "m")
    cone_spacing = positive("cone_spacing", cone_spacing, "m")
    start_x = number("start_x", start_x, "m")
    width_1 = 1.1 * b + 0.25
    width_3 = 1.2 * b + 0.25
    width_5 = 1.3 * b + 0.25
    right_1 = -0.5 * width_1
    sections = [
        (15.0, width_1, right_1),
        (30.0, None, None),
        (25.0, width_3, right_1 + 3.5),
        (25.0, None, None),
        (exit_length, width_5, right_1),
    ]
    return _build_layout("iso3888-1", b, sections, cone_spacing, start_x)


def iso3888_2_layout(
    vehicle_width: float, *, cone_spacing: float = 3.0, start_x: float = 0.0
) -> ConeLayout:
    """ISO 3888-2 obstacle avoidance for a vehicle ``vehicle_width`` [m] wide.

    cone_spacing [m]: largest distance between neighbouring cones of one line. start_x [m]:
    entry of section 1. Geometry in the module docstring.
    """
    b = positive("vehicle_width", vehicle_width, "m")
    cone_spacing = positive("cone_spacing", cone_spacing, "m")
    start_x = number("start_x", start_x, "m")
    width_1 = 1.1 * b + 0.25
    width_3 = b + 1.0
    width_5 = max(1.3 * b + 0.25, 3.0)
    right_1 = -0.5 * width_1
    sections = [
        (12.0, width_1, right_1),
        (13.5, None, None),
        (11.0, width_3, 0.5 * width_1 + 1.0),
        (12.5, None, None),
        (12.0, width_5, right_1),
    ]
    return _build_layout("iso3888-2", b, sections, cone_spacing, start_x)


def cone_layout(
    standard: str, vehicle_width: float, *, cone_spacing: float = 3.0, start_x: float = 0.0
) -> ConeLayout:
    """The layout of ``standard`` (one of :data:`STANDARDS`), with the default exit lane."""
    if standard == "iso3888-1":
        return iso3888_1_layout(vehicle_width, cone_spacing=cone_spacing, start_x=start_x)
    if standard == "iso3888-2":
        return iso3888_2_layout(vehicle_width, cone_spacing=cone_spacing, start_x=start_x)
    raise ValueError(f"standard must be one of {', '.join(STANDARDS)}; got {standard!r}")


@dataclass(frozen=True)
class ConeHits:
    """Result of :func:`count_cone_hits`.

    count: number of distinct cones touched; cones: their indices into the layout's arrays;
    min_clearance [m]: the smallest distance between a cone and the vehicle's footprint over
    the whole run (negative: how deep the deepest cone was inside the footprint);
    closest_cone, closest_sample: where that minimum occurred.
    """

    count: int
    cones: tuple[int, ...]
    min_clearance: float
    closest_cone: int
    closest_sample: int


def count_cone_hits(
    layout: ConeLayout,
    x: ArrayLike,
    y: ArrayLike,
    yaw: ArrayLike,
    *,
    vehicle_width: float,
    vehicle_length: float,
    cg_to_front: float,
    cone_radius: float = 0.0,
) -> ConeHits:
    """Count the cones of ``layout`` that the vehicle touched along a trajectory.

    x, y [m], yaw [rad]: the CG position and heading at each sample (same length).
    vehicle_width, vehicle_length [m]: the body's rectangle; cg_to_front [m]: CG to front
    bumper (the rear bumper is ``vehicle_length - cg_to_front`` behind the CG).
    cone_radius [m]: radius of a cone's base (0: a cone is a point on the boundary line).

    A cone counts as hit when its disc overlaps (or touches) the footprint rectangle at any
    sample. Approximations: the footprint is a plain rectangle (no mirrors, no rounded
    corners, no roll); only the sampled poses are checked, not the area swept between
    samples (at 100 Hz and 100 km/h the body moves 0.28 m per sample, so a cone brushed only
    between two samples, by less than a few centimetres, can be missed); cones do not move
    when hit (a real cone knocked over can be hit again, here it counts once).
    """
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    yaw = np.asarray(yaw, dtype=float)
    if not (x.ndim == 1 and x.shape == y.shape == yaw.shape and x.size > 0):
        raise ValueError(
            f"x, y, yaw must be 1-D arrays of one non-zero length, got shapes {x.shape}, "
            f"{y.shape}, {yaw.shape}"
        )
    width = positive("vehicle_width", vehicle_width, "m")
    length = positive("vehicle_length", vehicle_length, "m")
    front = positive("cg_to_front", cg_to_front, "m")
    if front > length:
        raise ValueError(f"cg_to_front must be <= vehicle_length = {length} m, got {front} m")
    radius = non_negative("cone_radius", cone_radius, "m")
    rear = length - front
    half_width = 0.5 * width
    cos_yaw, sin_yaw = np.cos(yaw), np.sin(yaw)

    hit: list[int] = []
    best = (np.inf, -1, -1)
    for cone, (cx, cy) in enumerate(zip(layout.cone_x, layout.cone_y, strict=True)):
        # cone centre in body axes (x forward, y left) at every sample
        ex, ey = cx - x, cy - y
        forward = cos_yaw * ex + sin_yaw * ey
        left = -sin_yaw * ex + cos_yaw * ey
        # signed distance from the point to the rectangle [-rear, front] x [-w/2, w/2]
        out_x = np.maximum(np.maximum(forward - front, -rear - forward), 0.0)
        out_y = np.maximum(np.abs(left) - half_width, 0.0)
        inside = np.minimum(np.minimum(front - forward, forward + rear), half_width - np.abs(left))
        distance = np.where(inside > 0.0, -inside, np.hypot(out_x, out_y)) - radius
        sample = int(np.argmin(distance))
        if distance[sample] <= 0.0:
            hit.append(cone)
        if distance[sample] < best[0]:
            best = (float(distance[sample]), cone, sample)
    return ConeHits(
        count=len(hit),
        cones=tuple(hit),
        min_clearance=best[0],
        closest_cone=best[1],
        closest_sample=best[2],
    )
