"""A closed-loop driver that follows a reference centre line: curvature feedforward plus
pure-pursuit feedback.

Why this law. The driver has to work on any truth vehicle, linear or with saturating Magic
Formula tyres, knowing only its wheelbase and steering ratio; model-based optimal-preview
drivers (MacAdam) would need the cornering stiffnesses that the observers under test are
estimating. Pure pursuit is the simplest geometric preview law: aim at a point a look-ahead
distance ahead and steer onto the circular arc through it. Plain pure pursuit (aim point on
the path) cuts the transitions: with the look-ahead long enough to be well damped at
100 km/h (1 s) it smooths the overtaking's 0.64 g lane changes down to about 0.26 g,
and shortened to 0.5 s it overshoots on a single-track car. So the path's own curvature is
fed forward, and pure pursuit only corrects the deviation from the path: it aims at the
point ``look_ahead`` metres along the path's *tangent* at the closest point, which for small
errors is proportional feedback on lateral error e and heading error θ,
``curvature_correction ≈ -2 (e + look_ahead θ) / look_ahead²``. A Stanley controller
(front-axle cross-track plus heading error) would do a similar job but has no preview and
needs extra yaw damping at highway speed.

The law (pure pursuit after R. C. Coulter, "Implementation of the pure pursuit path
tracking algorithm", CMU-RI-TR-92-01, 1992), with (x_t, y_t) the aim point in body axes of
the vehicle's reference point (x forward, y left)::

    look_ahead            = max(min_look_ahead, preview_time * speed)
    curvature_correction  = 2 y_t / (x_t² + y_t²)          arc through the aim point
    curvature_ahead       = path curvature at station + steering_lag * speed
    road-wheel angle      δ = atan(wheelbase * (curvature_ahead + curvature_correction))
    steering-wheel command  = steering_ratio * δ

The command then passes a first-order lag of time constant ``steering_lag`` (the driver's
neuromuscular lag, 0.1 s), a rate limit and an angle limit. The feedforward looks
``steering_lag`` seconds ahead because a first-order lag delays a slowly varying command
by about its time constant. The reference point is the pose the simulator reports (the
CG); the feedforward is exact for the rear axle of a kinematic bicycle. The heading used is
the yaw angle, not the course angle yaw + sideslip: feeding back the sideslip made the
loop unstable at 100 km/h on a single-track car. Lateral error is not integrated, so on a
long steady curve an understeering car would run a little wide; the lane-change paths end
on straights, where the error returns to zero.

Measured with the defaults (wheelbase 2.26 m, ratio 20, b = 1.8 m; largest lateral error
of the reference point from the path): ISO 3888-1 at 40 km/h, 0.02 m on a kinematic
bicycle, 0.05 m on the paper's linear single-track car, 0.04 m on a single-track car with
saturating tyres (μ = 1), no cone hit; overtaking at 100 km/h, 0.04 / 0.67 / 0.60 m. The
dynamic cars lag their path in the 0.64 g transitions, overshoot once by about 0.1 m and
settle in the run-out.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from truthsim.core.checks import non_negative, positive

from .base import ReferencePath, VehiclePose
from .paths import path_curvature, point_at_station, project_onto_path


@dataclass(frozen=True)
class DriverSettings:
    """Tuning of :class:`PathFollowingDriver`.

    preview_time [s]: look-ahead distance per unit speed; min_look_ahead [m]: floor of the
    look-ahead distance (low speed); steering_lag [s]: time constant of the first-order lag
    between the driver's command and the steering wheel (0 = none), also how far ahead
    the curvature feedforward looks;
    max_steering_wheel_angle [rad]: saturation (default 540 deg, 1.5 turns, about lock);
    max_steering_wheel_rate [rad/s]: rate limit (default 800 deg/s, a fast human driver in
    an evasive manoeuvre; ISO 7401 step inputs use 200-500 deg/s).
    """

    preview_time: float = 1.0
    min_look_ahead: float = 4.0
    steering_lag: float = 0.1
    max_steering_wheel_angle: float = float(np.radians(540.0))
    max_steering_wheel_rate: float = float(np.radians(800.0))

    def __post_init__(self) -> None:
        positive("DriverSettings.preview_time", self.preview_time, "s")
        positive("DriverSettings.min_look_ahead", self.min_look_ahead, "m")
        non_negative("DriverSettings.steering_lag", self.steering_lag, "s")
        positive("DriverSettings.max_steering_wheel_angle", self.max_steering_wheel_angle, "rad")
        positive("DriverSettings.max_steering_wheel_rate", self.max_steering_wheel_rate, "rad/s")


class PathFollowingDriver:
    """Path-following driver: curvature feedforward plus pure pursuit (module docstring).

    wheelbase [m] and steering_ratio [-] (steering-wheel angle / road-wheel angle) of the
    driven vehicle. Call :meth:`steering_wheel_angle` once per control sample with
    non-decreasing times; :meth:`reset` before every run.
    """

    #: how far [m] along the path the closest point is searched around the last one
    SEARCH_WINDOW = 30.0

    def __init__(
        self,
        path: ReferencePath,
        *,
        wheelbase: float,
        steering_ratio: float,
        settings: DriverSettings | None = None,
    ) -> None:
        self.path = path
        self.wheelbase = positive("wheelbase", wheelbase, "m")
        self.steering_ratio = positive("steering_ratio", steering_ratio, "-")
        self.settings = DriverSettings() if settings is None else settings
        if path.station.size < 2 or np.any(np.diff(path.station) <= 0.0):
            raise ValueError("path.station must hold >= 2 strictly increasing values [m]")
        spacing = float(np.mean(np.diff(path.station)))
        self._window_points = max(2, int(np.ceil(self.SEARCH_WINDOW / spacing)))
        self._segment_heading = np.arctan2(np.diff(path.y), np.diff(path.x))
        self._curvature = path_curvature(path)
        self.reset()

    def reset(self) -> None:
        """Forget the steering state and the position along the path."""
        self._last_time: float | None = None
        self._last_segment: int | None = None
        self._angle = 0.0
        self.last_lateral_error = 0.0
        self.last_station = 0.0

    def look_ahead_distance(self, speed: float) -> float:
        """Distance [m] from the vehicle to the aim point at ``speed`` [m/s]."""
        return max(self.settings.min_look_ahead, self.settings.preview_time * abs(speed))

    def command(self, pose: VehiclePose) -> float:
        """Steering-wheel angle [rad] the driver wants at ``pose``, before lag and limits.

        Also records the lateral error [m] (positive: vehicle left of the path) and the
        station [m] of the closest path point in ``last_lateral_error`` / ``last_station``.
        """
        if self._last_segment is None:
            first, last = 0, None
        else:
            first = self._last_segment - self._window_points
            last = self._last_segment + self._window_points
        station, offset, segment = project_onto_path(self.path, pose.x, pose.y, first, last)
        self._last_segment = segment
        self.last_lateral_error = offset
        self.last_station = station
        # feedforward: the path's curvature, previewed by the steering lag
        speed = abs(pose.speed)
        curvature_ahead = float(
            np.interp(
                station + self.settings.steering_lag * speed, self.path.station, self._curvature
            )
        )
        # feedback: pure pursuit towards the point look_ahead along the path's tangent
        near_x, near_y = point_at_station(self.path, station)
        tangent = self._tangent_angle(station)
        look_ahead = self.look_ahead_distance(speed)
        dx = near_x + look_ahead * np.cos(tangent) - pose.x
        dy = near_y + look_ahead * np.sin(tangent) - pose.y
        cos_yaw, sin_yaw = np.cos(pose.yaw), np.sin(pose.yaw)
        ahead = cos_yaw * dx + sin_yaw * dy
        left = -sin_yaw * dx + cos_yaw * dy
        curvature_correction = 2.0 * left / (ahead * ahead + left * left)
        road_wheel = np.arctan(self.wheelbase * (curvature_ahead + curvature_correction))
        return float(self.steering_ratio * road_wheel)

    def _tangent_angle(self, station: float) -> float:
        """Heading of the path [rad] at ``station`` [m] (of the segment holding it)."""
        index = int(
            np.clip(np.searchsorted(self.path.station, station) - 1, 0, self.path.station.size - 2)
        )
        return float(self._segment_heading[index])

    def steering_wheel_angle(self, pose: VehiclePose) -> float:
        """Steering-wheel angle [rad] to hold from ``pose.time`` on (lagged and limited).

        The first call after :meth:`reset` returns 0 (the wheel starts straight); each later
        call moves the angle by at most ``max_steering_wheel_rate`` times the elapsed time.
        """
        wanted = self.command(pose)
        settings = self.settings
        if self._last_time is None:
            step = 0.0
        else:
            step = pose.time - self._last_time
            if step < 0.0:
                raise ValueError(
                    f"pose.time went back from {self._last_time} s to {pose.time} s; "
                    "call reset() before a new run"
                )
        self._last_time = pose.time
        if settings.steering_lag > 0.0:
            # first-order lag T dθ/dt = wanted - θ, the new command held over the last step
            wanted = self._angle + (1.0 - np.exp(-step / settings.steering_lag)) * (
                wanted - self._angle
            )
        largest_change = settings.max_steering_wheel_rate * step
        angle = self._angle + np.clip(wanted - self._angle, -largest_change, largest_change)
        limit = settings.max_steering_wheel_angle
        self._angle = float(np.clip(angle, -limit, limit))
        return self._angle
