"""Open-loop manoeuvres: the steering-wheel angle is a function of time only.

All run at a constant target speed (a steering trace carries its own speed). Angles are
at the steering wheel [rad], positive to the left; the road-wheel angle is this divided by
the vehicle's steering ratio. Each class is a frozen dataclass whose fields are its
parameters, checked on construction.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from truthsim.core.checks import non_negative, number, positive

from .base import ConstantSpeedManeuver, Maneuver, VehiclePose


@dataclass(frozen=True, kw_only=True)
class SinePassing(ConstantSpeedManeuver):
    """Sinusoidal steering, the paper's "passing" manoeuvre.

    .. math:: \\delta_{sw}(t) = \\delta_0 \\sin(\\omega t), \\qquad \\omega = 2 \\pi u / L

    speed u [m/s] (default 80 km/h), wavelength L [m] (33 m: the distance driven during one
    steering period, 1.49 s at 80 km/h), amplitude δ0 [rad] at the steering wheel (60 deg),
    duration [s] (10 s).
    """

    kind = "sine-passing"

    speed: float = 80.0 / 3.6
    wavelength: float = 33.0
    amplitude: float = math.radians(60.0)
    duration: float = 10.0

    def __post_init__(self) -> None:
        positive("SinePassing.speed", self.speed, "m/s")
        positive("SinePassing.wavelength", self.wavelength, "m")
        number("SinePassing.amplitude", self.amplitude, "rad")
        positive("SinePassing.duration", self.duration, "s")

    @property
    def angular_frequency(self) -> float:
        """ω = 2π u / L [rad/s]."""
        return 2.0 * math.pi * self.speed / self.wavelength

    @property
    def period(self) -> float:
        """Steering period L / u [s]."""
        return self.wavelength / self.speed

    def steering_wheel_angle(self, pose: VehiclePose) -> float:
        """δ0 sin(ω t) [rad]."""
        return self.amplitude * math.sin(self.angular_frequency * pose.time)


@dataclass(frozen=True, kw_only=True)
class StepSteer(ConstantSpeedManeuver):
    """Step steer, ISO 7401 style: straight, then a fast linear ramp to a held angle.

    speed [m/s]; amplitude [rad]: the steering-wheel angle held after the ramp (positive
    left); ramp_time [s]: duration of the linear ramp from 0 to ``amplitude``; start_time [s]:
    when the ramp begins (0.5 s of straight running first); duration [s] (10 s).

    The default ramp, 0.15 s, gives a 10-90 % rise time of 0.12 s, inside the 0.15 s that
    ISO 7401 allows for a step input, is resolved by 15 samples of the 10 ms control
    loop, and means 200 deg/s for the paper's 30 deg step, the low end of what a test
    driver or steering robot does. ``ramp_time = 0`` gives an ideal step (one control
    sample).
    """

    kind = "step-steer"

    speed: float
    amplitude: float
    ramp_time: float = 0.15
    start_time: float = 0.5
    duration: float = 10.0

    def __post_init__(self) -> None:
        positive("StepSteer.speed", self.speed, "m/s")
        number("StepSteer.amplitude", self.amplitude, "rad")
        non_negative("StepSteer.ramp_time", self.ramp_time, "s")
        non_negative("StepSteer.start_time", self.start_time, "s")
        positive("StepSteer.duration", self.duration, "s")
        if self.start_time + self.ramp_time >= self.duration:
            raise ValueError(
                f"StepSteer.duration must exceed start_time + ramp_time = "
                f"{self.start_time + self.ramp_time} s, got {self.duration} s"
            )

    def steering_wheel_angle(self, pose: VehiclePose) -> float:
        """0 before start_time, linear ramp, then ``amplitude`` [rad]."""
        elapsed = pose.time - self.start_time
        if elapsed <= 0.0:
            return 0.0
        if elapsed >= self.ramp_time:
            return self.amplitude
        return self.amplitude * elapsed / self.ramp_time


@dataclass(frozen=True, kw_only=True)
class RampSteer(ConstantSpeedManeuver):
    """Slow steering ramp at constant speed, for the understeer gradient (ISO 4138 style).

    speed [m/s]; rate [rad/s]: steering-wheel angle rate (positive: to the left), non-zero;
    duration [s] (30 s); start_time [s]: straight running before the ramp begins (1 s). The angle
    is ``rate * (t - start_time)`` after ``start_time``; slow enough rates keep the vehicle
    quasi-steady, so lateral acceleration against steering angle gives the understeer
    gradient.
    """

    kind = "ramp-steer"

    speed: float
    rate: float
    duration: float = 30.0
    start_time: float = 1.0

    def __post_init__(self) -> None:
        positive("RampSteer.speed", self.speed, "m/s")
        if number("RampSteer.rate", self.rate, "rad/s") == 0.0:
            raise ValueError("RampSteer.rate must be non-zero [rad/s], got 0.0")
        positive("RampSteer.duration", self.duration, "s")
        non_negative("RampSteer.start_time", self.start_time, "s")
        if self.start_time >= self.duration:
            raise ValueError(
                f"RampSteer.duration must exceed start_time = {self.start_time} s, "
                f"got {self.duration} s"
            )

    @property
    def final_angle(self) -> float:
        """Steering-wheel angle reached at the end [rad]."""
        return self.rate * (self.duration - self.start_time)

    def steering_wheel_angle(self, pose: VehiclePose) -> float:
        """``rate * (t - start_time)`` after start_time, 0 before [rad]."""
        return self.rate * max(0.0, pose.time - self.start_time)


#: column names of a steering-trace CSV file
TIME_COLUMN = "t [s]"
ANGLE_COLUMN_RAD = "steering_wheel_angle [rad]"
ANGLE_COLUMN_DEG = "steering_wheel_angle [deg]"
SPEED_COLUMN = "speed [m/s]"


@dataclass(frozen=True, eq=False, kw_only=True)
class SteeringTrace(Maneuver):
    """A recorded steering-wheel angle and speed, linearly interpolated in time.

    time [s] (strictly increasing; the manoeuvre's t = 0 is the first sample), angle [rad]
    (steering wheel, positive left) and speed [m/s] (>= 0, > 0 at the first sample) as
    equal-length arrays of at least two samples; source: where they came from (for
    messages). Outside the recorded span the first / last values are held. Read a file
    with :meth:`from_csv`.
    """

    kind = "steering-trace"

    time: np.ndarray = field(repr=False)
    angle: np.ndarray = field(repr=False)
    speed: np.ndarray = field(repr=False)
    source: str = "<arrays>"

    def __post_init__(self) -> None:
        arrays = {}
        for name in ("time", "angle", "speed"):
            array = np.array(getattr(self, name), dtype=float)
            if array.ndim != 1:
                raise ValueError(
                    f"SteeringTrace.{name} must be 1-D, got shape {array.shape} ({self.source})"
                )
            arrays[name] = array
        sizes = {name: array.size for name, array in arrays.items()}
        if len(set(sizes.values())) != 1:
            raise ValueError(f"SteeringTrace arrays differ in length {sizes} ({self.source})")
        if arrays["time"].size < 2:
            raise ValueError(
                f"SteeringTrace needs at least 2 samples, got {arrays['time'].size} ({self.source})"
            )
        for name, array in arrays.items():
            bad = np.flatnonzero(~np.isfinite(array))
            if bad.size:
                raise ValueError(
                    f"SteeringTrace.{name} is not finite at sample {bad[0]}: "
                    f"{array[bad[0]]!r} ({self.source})"
                )
        step = np.diff(arrays["time"])
        if np.any(step <= 0.0):
            index = int(np.flatnonzero(step <= 0.0)[0]) + 1
            raise ValueError(
                f"SteeringTrace.time must increase strictly, but sample {index} has "
                f"t = {arrays['time'][index]} s after t = {arrays['time'][index - 1]} s "
                f"({self.source})"
            )
        if np.any(arrays["speed"] < 0.0):
            index = int(np.flatnonzero(arrays["speed"] < 0.0)[0])
            raise ValueError(
                f"SteeringTrace.speed must be >= 0 m/s, got {arrays['speed'][index]} at "
                f"sample {index} ({self.source})"
            )
        if not arrays["speed"][0] > 0.0:
            raise ValueError(
                f"SteeringTrace.speed must be > 0 m/s at the first sample, got "
                f"{arrays['speed'][0]} ({self.source})"
            )
        for name, array in arrays.items():
            array.setflags(write=False)
            object.__setattr__(self, name, array)

    @classmethod
    def from_csv(cls, path: str | Path) -> SteeringTrace:
        """Read a CSV file with a header row naming the columns ``t [s]``,
        ``steering_wheel_angle [rad]`` (or ``steering_wheel_angle [deg]``) and
        ``speed [m/s]``; other columns are ignored. Errors name the file, the column and
        the line of the file (1 = first line).
        """
        path = Path(path)
        numbered_rows = []  # (line number in the file, cells), blank lines skipped
        with path.open(newline="", encoding="utf-8") as stream:
            reader = csv.reader(stream)
            for row in reader:
                if any(cell.strip() for cell in row):
                    numbered_rows.append((reader.line_num, row))
        if not numbered_rows:
            raise ValueError(
                f"steering trace {path} is empty: expected a header row with "
                f"{TIME_COLUMN!r}, {ANGLE_COLUMN_RAD!r}, {SPEED_COLUMN!r}"
            )
        _, header_row = numbered_rows[0]
        header = [cell.strip() for cell in header_row]
        if ANGLE_COLUMN_RAD in header:
            angle_column, angle_scale = ANGLE_COLUMN_RAD, 1.0
        elif ANGLE_COLUMN_DEG in header:
            angle_column, angle_scale = ANGLE_COLUMN_DEG, math.pi / 180.0
        else:
            raise ValueError(
                f"steering trace {path} has no column {ANGLE_COLUMN_RAD!r} (or "
                f"{ANGLE_COLUMN_DEG!r}); its columns are {header}"
            )
        columns = {}
        for name in (TIME_COLUMN, angle_column, SPEED_COLUMN):
            if name not in header:
                raise ValueError(
                    f"steering trace {path} has no column {name!r}; its columns are {header}"
                )
            columns[name] = header.index(name)
        data_rows = numbered_rows[1:]
        if len(data_rows) < 2:
            raise ValueError(
                f"steering trace {path} has {len(data_rows)} data rows, needs at least 2"
            )
        values = {name: np.empty(len(data_rows)) for name in columns}
        lines = [line for line, _ in data_rows]
        for position, (number_in_file, row) in enumerate(data_rows):
            for name, index in columns.items():
                cell = row[index].strip() if index < len(row) else ""
                try:
                    value = float(cell)
                except ValueError:
                    raise ValueError(
                        f"steering trace {path}, row {number_in_file}, column {name!r}: "
                        f"{cell!r} is not a number"
                    ) from None
                if not math.isfinite(value):
                    raise ValueError(
                        f"steering trace {path}, row {number_in_file}, column {name!r}: "
                        f"value {cell!r} is not finite"
                    )
                values[name][position] = value
        time = values[TIME_COLUMN]
        step = np.diff(time)
        if np.any(step <= 0.0):
            index = int(np.flatnonzero(step <= 0.0)[0]) + 1
            raise ValueError(
                f"steering trace {path}, row {lines[index]}: time {time[index]} s does not "
                f"increase (previous row has {time[index - 1]} s)"
            )
        speed = values[SPEED_COLUMN]
        negative = np.flatnonzero(speed < 0.0)
        if negative.size:
            raise ValueError(
                f"steering trace {path}, row {lines[negative[0]]}: speed "
                f"{speed[negative[0]]} m/s is negative"
            )
        return cls(
            time=time,
            angle=values[angle_column] * angle_scale,
            speed=speed,
            source=str(path),
        )

    @property
    def duration(self) -> float:
        """Recorded span, last time minus first time [s]."""
        return float(self.time[-1] - self.time[0])

    @property
    def initial_speed(self) -> float:
        """Speed of the first sample [m/s]."""
        return float(self.speed[0])

    def target_speed(self, time: float) -> float:
        """Recorded speed [m/s] at ``time`` seconds after the first sample."""
        return self._interpolate(self.speed, float(self.time[0]) + time)

    def steering_wheel_angle(self, pose: VehiclePose) -> float:
        """Recorded angle [rad] at ``pose.time`` seconds after the first sample."""
        return self._interpolate(self.angle, float(self.time[0]) + pose.time)

    def _interpolate(self, values: np.ndarray, time: float) -> float:
        """``values`` linearly interpolated at ``time`` [s] (the ends held), as
        ``numpy.interp`` but at a cost of O(log n) per call: a binary search
        (``numpy.searchsorted``) finds the interval, where ``numpy.interp`` converts and
        scans the whole trace at each call (issue #18: O(n²) for a run)."""
        times = self.time
        index = int(np.searchsorted(times, time, side="right"))
        if index <= 0:
            return float(values[0])
        if index >= times.size:
            return float(values[-1])
        t0, t1 = float(times[index - 1]), float(times[index])
        v0, v1 = float(values[index - 1]), float(values[index])
        if time == t0:
            return v0
        slope = (v1 - v0) / (t1 - t0)  # numpy.interp's own arithmetic: bitwise its result
        return slope * (time - t0) + v0
