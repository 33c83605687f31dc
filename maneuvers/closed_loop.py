"""Closed-loop manoeuvres: a driver model follows a lane-change path at a held speed.

The vehicle starts at x = 0, y = 0, heading along x, at the target speed. Both paths are
straight lanes joined by quintic (minimum-jerk) transitions (see :mod:`maneuvers.paths`):
offset, heading and curvature are continuous, so the steering starts from zero without a
jump. The peak lateral acceleration of a transition of length ``l`` over a lateral shift
``h`` driven at speed ``u`` is about ``5.77 h u² / l²``.

Double lane change (ISO 3888-1 / -2, see :mod:`maneuvers.iso3888` for the cones): a
straight approach of ``approach_length`` (20 m) to the entry of section 1, then the path
holds the centre of each coned section over its whole length and changes lane across the
unconed sections 2 and 4 (the transition spans the whole gap, so the CG is on the lane
centre with zero heading at every gate entry and exit), then runs straight out for
``run_out_length`` (30 m) beyond section 5. For ISO 3888-1 and b = 1.8 m at 40 km/h: lane
centre +3.59 m over 30 m (peak 0.29 g), back to +0.18 m over 25 m (0.40 g); 160 m, 14.4 s.
ISO 3888-2 at 40 km/h asks for 3.5 m over 13.5 m, about 1.4 g along the centre line: more
than a car's tyres give, so a real car will run wide of this path there (drivers in that
test use the full lane width).

Overtaking (100 km/h, one lane width to the left and back)::

    approach       40 m   straight in the original lane (1.4 s at 100 km/h)
    lane change    50 m   quintic, 3.5 m to the left   (1.8 s, peak 0.64 g)
    passing        60 m   straight in the passing lane (2.2 s)
    lane change    50 m   quintic, back to y = 0       (1.8 s, peak 0.64 g)
    run-out        80 m   straight in the original lane (2.9 s)

280 m in all, 10.1 s at 100 km/h: an aggressive, evasive-style highway overtake whose
lateral acceleration (0.6 g) takes passenger-car tyres well into their nonlinear range.
"""

from __future__ import annotations

from truthsim.core.checks import positive

from .base import ConstantSpeedManeuver, ReferencePath, VehiclePose
from .driver import DriverSettings, PathFollowingDriver
from .iso3888 import STANDARDS, ConeLayout, cone_layout
from .paths import QUINTIC_PEAK_CURVATURE_FACTOR, Hold, lane_change_path

#: straight path [m] drawn behind the start and beyond the end of every manoeuvre, so the
#: driver's aim point never runs off the path
_PATH_MARGIN = 50.0


class _PathFollowing(ConstantSpeedManeuver):
    """Shared part: a path, a held speed, a driver; duration = path length / speed."""

    def __init__(
        self,
        holds: list[Hold],
        *,
        speed: float,
        course_end: float,
        wheelbase: float,
        steering_ratio: float,
        driver_settings: DriverSettings | None,
    ) -> None:
        self.speed = speed
        self._holds = tuple(holds)
        self._path = lane_change_path(holds)
        self._duration = course_end / speed
        self.driver = PathFollowingDriver(
            self._path,
            wheelbase=wheelbase,
            steering_ratio=steering_ratio,
            settings=driver_settings,
        )

    @property
    def duration(self) -> float:
        """Time to drive from x = 0 to the end of the run-out at the held speed [s]."""
        return self._duration

    def steering_wheel_angle(self, pose: VehiclePose) -> float:
        """The driver's steering-wheel angle [rad] for ``pose``."""
        return self.driver.steering_wheel_angle(pose)

    def reset(self) -> None:
        """Reset the driver (steering state, position along the path)."""
        self.driver.reset()

    @property
    def reference_path(self) -> ReferencePath:
        """The path the driver follows (including straight margins before and after)."""
        return self._path

    @property
    def holds(self) -> tuple[Hold, ...]:
        """The straight stretches of the path, joined by quintic transitions."""
        return self._holds

    def peak_path_lateral_acceleration(self) -> float:
        """Largest u² κ along the path's transitions at the held speed [m/s²]."""
        peaks = [
            QUINTIC_PEAK_CURVATURE_FACTOR * abs(b.y - a.y) / (b.x_start - a.x_end) ** 2
            for a, b in zip(self._holds[:-1], self._holds[1:], strict=True)
        ]
        return self.speed**2 * max(peaks, default=0.0)


class DoubleLaneChange(_PathFollowing):
    """ISO 3888-1 or ISO 3888-2 lane change driven by :class:`PathFollowingDriver`.

    vehicle_width [m]: sets the cone layout; wheelbase [m], steering_ratio [-]: for the
    driver; standard: ``"iso3888-1"`` (default) or ``"iso3888-2"``; speed [m/s] (default
    40 km/h); approach_length [m]: straight from the start (x = 0) to the entry of
    section 1; run_out_length [m]: straight beyond the exit of section 5 until the end of
    the manoeuvre; driver_settings: driver tuning. Path geometry in the module docstring.
    """

    kind = "double-lane-change"

    def __init__(
        self,
        *,
        vehicle_width: float,
        wheelbase: float,
        steering_ratio: float,
        standard: str = "iso3888-1",
        speed: float = 40.0 / 3.6,
        approach_length: float = 20.0,
        run_out_length: float = 30.0,
        driver_settings: DriverSettings | None = None,
    ) -> None:
        if standard not in STANDARDS:
            raise ValueError(
                f"DoubleLaneChange.standard must be one of {', '.join(STANDARDS)}; got {standard!r}"
            )
        speed = positive("DoubleLaneChange.speed", speed, "m/s")
        approach_length = positive("DoubleLaneChange.approach_length", approach_length, "m")
        run_out_length = positive("DoubleLaneChange.run_out_length", run_out_length, "m")
        self.standard = standard
        self.cones: ConeLayout = cone_layout(standard, vehicle_width, start_x=approach_length)
        entry, side, exit_ = self.cones.gates
        course_end = exit_.x_exit + run_out_length
        holds = [
            Hold(-_PATH_MARGIN, entry.x_exit, entry.y_centre),
            Hold(side.x_entry, side.x_exit, side.y_centre),
            Hold(exit_.x_entry, course_end + _PATH_MARGIN, exit_.y_centre),
        ]
        super().__init__(
            holds,
            speed=speed,
            course_end=course_end,
            wheelbase=wheelbase,
            steering_ratio=steering_ratio,
            driver_settings=driver_settings,
        )
        self.approach_length = approach_length
        self.run_out_length = run_out_length

    def __repr__(self) -> str:
        return (
            f"DoubleLaneChange(standard={self.standard!r}, speed={self.speed:.3f} m/s, "
            f"vehicle_width={self.cones.vehicle_width} m)"
        )


class Overtaking(_PathFollowing):
    """Highway overtaking: lane change out by ``lane_width``, pass, lane change back.

    wheelbase [m], steering_ratio [-]: for the driver; speed [m/s] (default 100 km/h);
    lane_width [m]: lateral shift to the left (3.5 m); approach_length, transition_length,
    passing_length, run_out_length [m]: lengths of the straight approach, of each lane
    change, of the straight in the passing lane and of the straight run-out; driver_settings:
    driver tuning. Defaults and the resulting accelerations in the module docstring.
    """

    kind = "overtaking"

    def __init__(
        self,
        *,
        wheelbase: float,
        steering_ratio: float,
        speed: float = 100.0 / 3.6,
        lane_width: float = 3.5,
        approach_length: float = 40.0,
        transition_length: float = 50.0,
        passing_length: float = 60.0,
        run_out_length: float = 80.0,
        driver_settings: DriverSettings | None = None,
    ) -> None:
        speed = positive("Overtaking.speed", speed, "m/s")
        self.lane_width = positive("Overtaking.lane_width", lane_width, "m")
        self.approach_length = positive("Overtaking.approach_length", approach_length, "m")
        self.transition_length = positive("Overtaking.transition_length", transition_length, "m")
        self.passing_length = positive("Overtaking.passing_length", passing_length, "m")
        self.run_out_length = positive("Overtaking.run_out_length", run_out_length, "m")
        out_start = self.approach_length
        pass_start = out_start + self.transition_length
        back_start = pass_start + self.passing_length
        run_out_start = back_start + self.transition_length
        course_end = run_out_start + self.run_out_length
        holds = [
            Hold(-_PATH_MARGIN, out_start, 0.0),
            Hold(pass_start, back_start, self.lane_width),
            Hold(run_out_start, course_end + _PATH_MARGIN, 0.0),
        ]
        super().__init__(
            holds,
            speed=speed,
            course_end=course_end,
            wheelbase=wheelbase,
            steering_ratio=steering_ratio,
            driver_settings=driver_settings,
        )

    def __repr__(self) -> str:
        return (
            f"Overtaking(speed={self.speed:.3f} m/s, lane_width={self.lane_width} m, "
            f"transition_length={self.transition_length} m, "
            f"passing_length={self.passing_length} m)"
        )
