"""Plausibility checks of a log before any estimation: wrong units, signs and time bases.

A log in degrees instead of radians, in km/h instead of m/s, with the lateral-acceleration
sign flipped or the steering-wheel angle in place of the road-wheel angle runs through an
observer without complaint and gives plausible-looking numbers. These checks look at the
data for the marks such mistakes leave. Each :class:`Finding` names the column and what was
expected; ``error`` where the data cannot be right, ``warning`` where it is merely
suspicious (``strict`` turns warnings into errors), ``ok`` for a check that passed.

Two stages: :func:`check_source` on the channels as read (time base, missing samples) —
before anything is resampled, since a time column in milliseconds would make a grid a
thousand times too fine — and :func:`check_signals` on the log on the observer's grid.

The physical relations used (ISO 8855 signs, + left; docs/models/observers.md single-track model):

* kinematics: a_y = u (β̇ + r) ≈ u r — the least-squares slope of a_y on u·r over the samples
  with |u r| > 1 m/s² is 1 within about 10 % on real and simulated logs (0.99 on the track
  log); a slope near 1/9.81 says a_y is in g, near 1/3.6 the speed is in km/h, near π/180
  the yaw rate is in deg/s; a negative correlation says one of the two signs is flipped
  (correlations here are about zero, Σxy / sqrt(Σx² Σy²), so that a steady corner counts);
* steady cornering: δ = L r / u + K_us a_y, so δ is of the order of the kinematic angle
  L r / u (L the wheelbase) — slope 1.75 on the track log at up to 1.7 g; a slope of a
  steering ratio (10-20) says δ is the steering-wheel angle; corr(δ, r) > 0 at speed;
* magnitudes: a car's yaw rate stays below about 2 rad/s (115 deg/s) outside a spin, its
  road-wheel angle below 0.7 rad (40 deg), its lateral acceleration below 3 g, its speed
  below 120 m/s (430 km/h).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from observers.logs.resample import PreparedLog, median_interval, missing_runs
from observers.logs.sources import SourceLog
from observers.logs.tables import LogError
from truthsim.core import signal_names

ERROR, WARNING, OK = "error", "warning", "ok"
G = 9.80665  # m/s^2

#: limits of the checks (module docstring)
MAX_SPEED = 120.0  # m/s
MAX_YAW_RATE = 2.0  # rad/s, 99th percentile of |r|
MAX_STEER_ANGLE = 0.7  # rad, 99th percentile of |δ|
MAX_LATERAL_ACCELERATION = 3.0 * G  # m/s^2, 99.9th percentile of |a_y|
MIN_CORNERING = 1.0  # m/s^2 of |u r| for the kinematic checks
KINEMATIC_SLOPE_RANGE = (0.7, 1.4)  # a_y / (u r)
STEER_SLOPE_WARNING, STEER_SLOPE_ERROR = 3.0, 6.0  # δ / (L r / u)
STRONG_CORRELATION = 0.5
MAX_INTERVAL = 1.0  # s: a longer median sample interval is an error
COARSE_INTERVAL_FACTOR = 5.0  # × the observer's step: a warning
FINE_INTERVAL_FACTOR = 1e-3  # × the observer's step: a warning (a time unit too small?)
MIN_SPEED_SHARE = 0.5  # below the observer's minimum speed for more than this share: warning
REVERSING_SPEED = 0.5  # m/s: a speed below minus this is driving backwards
DEAD_MIN_DURATION = 2.0  # s driven: a channel exactly constant over at least this is an error
STUCK_DURATION = 5.0  # s: a channel exactly repeating one value this long while driving: warning
#: the channels a moving car cannot hold exactly constant (the speed can: a cruise, a simulation)
LIVE_CHANNELS = (signal_names.STEER_ANGLE, signal_names.YAW_RATE, signal_names.LATERAL_ACCELERATION)


@dataclass(frozen=True)
class Finding:
    """One check's result: level (error, warning, ok), the check's name, the column it is
    about and a message saying what was found and what was expected."""

    level: str
    check: str
    column: str
    message: str

    def line(self) -> str:
        return f"{self.level}: {self.column}: {self.message}"


class PlausibilityError(LogError):
    """The log fails a plausibility check (an error, or a warning under ``strict``)."""

    def __init__(self, message: str, findings: tuple[Finding, ...]) -> None:
        super().__init__(message)
        self.findings = findings


def check_source(source: SourceLog, observer_time_step: float) -> list[Finding]:
    """Time base and missing samples of the channels as read (module docstring)."""
    findings = []
    time_column = source.time_description
    if source.shared_time:  # one time column: one finding for it
        time = source.signals[0].time
        findings.append(_interval_finding(signal_names.TIME, time_column, median_interval(time),
                                          observer_time_step, time_column))  # fmt: skip
    for channel in source.signals:
        valid = ~np.isnan(channel.values)
        if valid.sum() < 2:
            findings.append(
                Finding(
                    ERROR,
                    "missing samples",
                    channel.column,
                    f"channel {channel.channel!r} has no valid samples",
                )
            )
            continue  # fmt: skip
        if not source.shared_time:
            interval = median_interval(channel.time[valid])
            findings.append(_interval_finding(channel.column, channel.channel, interval,
                                              observer_time_step, time_column))  # fmt: skip
        runs = missing_runs(channel)
        if runs:
            longest = max(runs, key=lambda r: r.samples)
            total = sum(r.samples for r in runs)
            findings.append(Finding(
                WARNING, "missing samples", channel.column,
                f"{total} missing (NaN or empty) sample(s) of {channel.channel!r} in "
                f"{len(runs)} run(s), the longest {longest.samples} samples from "
                f"t = {longest.start:.3f} s to {longest.end:.3f} s; treated as gaps (no "
                "interpolation across them; expected a value in every row)",
            ))  # fmt: skip
        else:
            findings.append(Finding(OK, "missing samples", channel.column, "no missing sample"))
    duration = max(c.time[-1] for c in source.signals) - min(c.time[0] for c in source.signals)
    if duration > 86400.0:
        findings.append(Finding(
            WARNING, "time unit", time_column,
            f"the log spans {duration:.4g} s ({duration / 86400:.1f} days); expected a drive "
            "of minutes to hours: is the time unit right (ms, us, ns)?",
        ))  # fmt: skip
    return findings


def _interval_finding(
    column: str, channel: str, interval: float, observer_time_step: float, time_column: str
) -> Finding:
    check = "sample interval"
    hint = ""
    for unit, factor in (("ms", 1e-3), ("us", 1e-6), ("ns", 1e-9)):
        if 1e-4 <= interval * factor <= 0.1:
            hint = f" (the time looks like {unit}: give its unit in the channel map, " \
                   f"time: {{channel: ..., unit: {unit}}})"  # fmt: skip
            break
    if interval > MAX_INTERVAL:
        return Finding(ERROR, check, column,
                       f"{_named(channel, time_column)}median sample interval {interval:.6g} s; "
                       f"expected about the observer's {observer_time_step:g} s (at most "
                       f"{MAX_INTERVAL:g} s){hint}")  # fmt: skip
    if interval > COARSE_INTERVAL_FACTOR * observer_time_step:
        return Finding(WARNING, check, column,
                       f"{_named(channel, time_column)}median sample interval {interval:.4g} s, "
                       f"far coarser than the observer's {observer_time_step:g} s; it is "
                       "interpolated linearly onto the observer's grid")  # fmt: skip
    if interval < FINE_INTERVAL_FACTOR * observer_time_step:
        return Finding(WARNING, check, column,
                       f"{_named(channel, time_column)}median sample interval {interval:.3g} s, "
                       f"far finer than the observer's {observer_time_step:g} s: is the time unit "
                       "right?")  # fmt: skip
    return Finding(OK, check, column, f"median sample interval {interval:.4g} s")


def _named(channel: str, time_column: str) -> str:
    """``"channel 'x': "`` for one channel's own time, ``"column 't': "`` for a table's."""
    return f"column {channel!r}: " if channel == time_column else f"channel {channel!r}: "


def check_signals(
    prepared: PreparedLog, wheelbase: float, min_speed: float, observer_time_step: float
) -> list[Finding]:
    """Units, signs and ranges of the signals on the observer's grid (module docstring).
    wheelbase L [m]; min_speed [m/s]: below it the observer holds its estimate."""
    frame = prepared.frame
    speed = frame[signal_names.SPEED].to_numpy()
    yaw_rate = frame[signal_names.YAW_RATE].to_numpy()
    steer = frame[signal_names.STEER_ANGLE].to_numpy()
    lateral = frame[signal_names.LATERAL_ACCELERATION].to_numpy()
    findings = _speed_findings(speed, min_speed)
    findings.append(
        _magnitude(
            yaw_rate,
            99.0,
            MAX_YAW_RATE,
            signal_names.YAW_RATE,
            "rad/s",
            "a log in deg/s? give unit: deg/s in the channel map",
        )
    )
    findings.append(
        _magnitude(
            steer,
            99.0,
            MAX_STEER_ANGLE,
            signal_names.STEER_ANGLE,
            "rad",
            "a log in degrees, or the steering-wheel angle? give unit: deg "
            "or steering_ratio in the channel map",
        )
    )
    findings.append(_magnitude(lateral, 99.9, MAX_LATERAL_ACCELERATION,
                               signal_names.LATERAL_ACCELERATION, "m/s^2",
                               "beyond 3 g: is the unit right?"))  # fmt: skip
    moving = speed >= max(min_speed, 1.0)
    time = frame[signal_names.TIME].to_numpy()
    findings.extend(_live_channel_finding(time, frame[c].to_numpy(), moving, speed, c)
                    for c in LIVE_CHANNELS)  # fmt: skip
    reversing = float(np.mean(speed < -REVERSING_SPEED))
    findings.append(_kinematic_finding(lateral[moving], speed[moving] * yaw_rate[moving],
                                       reversing, float(np.min(speed))))  # fmt: skip
    findings.extend(_steer_findings(steer[moving], yaw_rate[moving], speed[moving], wheelbase))
    if prepared.resampled:
        findings.append(Finding(
            OK, "sampling", signal_names.TIME,
            f"resampled by linear interpolation onto a {prepared.time_step:g} s grid "
            f"(median intervals: {_intervals(prepared)})",
        ))  # fmt: skip
    else:
        findings.append(
            Finding(
                OK,
                "sampling",
                signal_names.TIME,
                f"steady {prepared.time_step:.4g} s interval, used as it is",
            )
        )
        if not (observer_time_step / COARSE_INTERVAL_FACTOR <= prepared.time_step
                <= COARSE_INTERVAL_FACTOR * observer_time_step):  # fmt: skip
            findings.append(Finding(
                WARNING, "sample interval", signal_names.TIME,
                f"the observer runs at the log's interval {prepared.time_step:.4g} s, far from "
                f"its own {observer_time_step:g} s",
            ))  # fmt: skip
    predicted = [g for g in prepared.gaps if g.kind == "predicted"]
    restarted = [g for g in prepared.gaps if g.kind != "predicted"]
    if prepared.gaps:
        findings.append(Finding(
            WARNING, "gaps", ", ".join(sorted({c for g in prepared.gaps for c in g.channels})),
            f"{len(predicted)} gap(s) predicted through "
            f"({sum(g.duration for g in predicted):.3g} s), {len(restarted)} re-initialisation(s) "
            f"after longer gaps ({sum(g.duration for g in restarted):.3g} s); marked in the "
            "'gap [-]' column of the estimates",
        ))  # fmt: skip
    else:
        findings.append(Finding(OK, "gaps", "all signals", "no gap"))
    return findings


def _intervals(prepared: PreparedLog) -> str:
    return ", ".join(f"{c.partition(' ')[0]} {v:.4g} s" for c, v in prepared.intervals.items())


def _speed_findings(speed: np.ndarray, min_speed: float) -> list[Finding]:
    column = signal_names.SPEED
    findings = []
    median = float(np.median(speed))
    if median < 0:
        findings.append(Finding(ERROR, "speed sign", column,
                                f"median speed {median:.3g} m/s is negative; expected the "
                                "forward speed > 0 (a flipped sign? give sign: -1 in the "
                                "channel map)"))  # fmt: skip
    elif np.any(speed < -REVERSING_SPEED):
        share = float(np.mean(speed < -REVERSING_SPEED))
        findings.append(Finding(
            WARNING, "speed sign", column,
            f"{100 * share:.2g} % of the samples below -{REVERSING_SPEED:g} m/s (minimum "
            f"{speed.min():.3g} m/s): negative speed, the car reverses there; expected the "
            "forward speed >= 0 (the observers hold their estimate below their minimum speed)",
        ))  # fmt: skip
    else:
        findings.append(Finding(OK, "speed sign", column, "forward speed >= 0"))
    top = float(np.max(speed))
    if top > MAX_SPEED:
        findings.append(
            Finding(
                ERROR,
                "speed range",
                column,
                f"speed reaches {top:.4g} m/s; expected at most {MAX_SPEED:g} "
                "m/s (a log in km/h? give unit: km/h in the channel map)",
            )
        )
    else:
        findings.append(Finding(OK, "speed range", column, f"maximum {top:.3g} m/s"))
    slow = float(np.mean(speed < min_speed))
    if slow >= 1.0:
        findings.append(Finding(ERROR, "minimum speed", column,
                                f"the speed is below the observer's minimum {min_speed:g} m/s "
                                "in every sample: the observer would hold its prior throughout "
                                "(expected a drive above it)"))  # fmt: skip
    elif slow > MIN_SPEED_SHARE:
        findings.append(
            Finding(
                WARNING,
                "minimum speed",
                column,
                f"{100 * slow:.3g} % of the samples are below the observer's "
                f"minimum speed {min_speed:g} m/s, where it holds its estimate",
            )
        )
    else:
        findings.append(
            Finding(
                OK,
                "minimum speed",
                column,
                f"{100 * slow:.3g} % of the samples below {min_speed:g} m/s",
            )
        )
    return findings


def _live_channel_finding(
    time: np.ndarray, values: np.ndarray, moving: np.ndarray, speed: np.ndarray, column: str
) -> Finding:
    """A steer angle, yaw rate or lateral acceleration that does not move while the car does:
    exactly one value over all of the driving (at least :data:`DEAD_MIN_DURATION`) is a dead
    or unconnected channel (error) — a real sensor has noise and a driver corrects; one value
    repeated exactly for :data:`STUCK_DURATION` or longer while driving is a channel stuck
    for a while (warning). The track log repeats a value for at most 0.12 s."""
    check = "live channel"
    driving = moving & np.isfinite(values)
    driven = float(np.sum(np.diff(time)[driving[1:] & driving[:-1]]))
    if driven >= DEAD_MIN_DURATION and np.ptp(values[driving]) == 0.0:
        return Finding(ERROR, check, column,
                       f"exactly {values[driving][0]:.6g} in every sample of the {driven:.4g} s "
                       f"driven (up to {np.max(speed[driving]):.3g} m/s): a dead or unconnected "
                       "channel (or a wrong channel map entry)? expected it to vary while the "
                       "car drives")  # fmt: skip
    same = driving[1:] & driving[:-1] & (np.diff(values) == 0.0)
    edges = np.flatnonzero(np.diff(np.concatenate([[0], same.astype(np.int8), [0]])))
    longest, run = 0.0, (0, 0)
    for first, last in zip(edges[::2], edges[1::2], strict=True):  # values[first..last] equal
        if time[last] - time[first] > longest:
            longest, run = float(time[last] - time[first]), (int(first), int(last))
    if longest >= STUCK_DURATION:
        first, last = run
        return Finding(WARNING, check, column,
                       f"stuck at exactly {values[first]:.6g} for {longest:.4g} s from t = "
                       f"{time[first]:.3f} s while driving (up to "
                       f"{np.max(speed[first:last + 1]):.3g} m/s); expected a live channel to "
                       "vary (a frozen or dropped-out sensor?)")  # fmt: skip
    return Finding(OK, check, column, f"varies while driving (longest exactly repeated value "
                   f"{longest:.3g} s)")  # fmt: skip


def _magnitude(
    values: np.ndarray, percentile: float, limit: float, column: str, unit: str, hint: str
) -> Finding:
    level = float(np.percentile(np.abs(values), percentile))
    check = f"{column.partition(' ')[0]} range"
    if level > limit:
        return Finding(ERROR, check, column,
                       f"{percentile:g}th percentile of |value| is {level:.4g} {unit}; expected "
                       f"below {limit:.3g} {unit} for a car ({hint})")  # fmt: skip
    return Finding(OK, check, column, f"{percentile:g}th percentile of |value| {level:.3g} {unit}")


def _slope_and_correlation(y: np.ndarray, x: np.ndarray) -> tuple[float, float]:
    """Least-squares slope of y = k x through the origin, and the correlation of x and y
    about zero, Σxy / sqrt(Σx² Σy²) (not about their means: a steady corner, where both are
    nearly constant, agrees in sign as much as a slalom)."""
    with np.errstate(over="ignore", invalid="ignore"):  # absurd magnitudes: the range checks
        xx, yy, xy = float(np.dot(x, x)), float(np.dot(y, y)), float(np.dot(x, y))
    if xx == 0 or yy == 0 or not all(map(math.isfinite, (xx, yy, xy))):
        return 0.0, 0.0
    return xy / xx, xy / np.sqrt(xx * yy)


#: unit mistakes that scale a_y / (u r), with the slope each leaves
_KINEMATIC_CAUSES = (
    (1 / G, "lateral acceleration in g (give unit: g)"),
    (1 / 3.6, "speed in km/h (give unit: km/h)"),
    (math.pi / 180, "yaw rate in deg/s (give unit: deg/s)"),
    (G, "lateral acceleration in m/s^2 given as g"),
    (3.6, "speed in m/s given as km/h"),
)


def _kinematic_finding(
    lateral: np.ndarray,
    speed_times_yaw_rate: np.ndarray,
    reversing_share: float = 0.0,
    lowest_speed: float = 0.0,
) -> Finding:
    """a_y against u·r (module docstring) on the samples driven forward. On a log that also
    reverses (``reversing_share`` of the samples below -0.5 m/s) a slope off 1 is not read
    as a unit mistake: the speed itself is then the suspect."""
    column = signal_names.LATERAL_ACCELERATION
    check = "a_y against u·r"
    cornering = np.abs(speed_times_yaw_rate) > MIN_CORNERING
    if cornering.sum() < 50:
        return Finding(OK, check, column,
                       f"too little cornering to check (|u·r| > {MIN_CORNERING:g} m/s^2 in "
                       f"{int(cornering.sum())} samples)")  # fmt: skip
    slope, correlation = _slope_and_correlation(lateral[cornering], speed_times_yaw_rate[cornering])
    said = f"slope a_y/(u·r) = {slope:.3g}, correlation {correlation:.2f}"
    if correlation < -STRONG_CORRELATION:
        return Finding(ERROR, check, column,
                       f"{said}: a_y and u·r have opposite signs; expected a_y ≈ u·r with both "
                       "+ left (ISO 8855): the sign of a_y or of the yaw rate is flipped (an "
                       "SAE log? give sign: -1 in the channel map)")  # fmt: skip
    if correlation < STRONG_CORRELATION:
        return Finding(
            WARNING, check, column, f"{said}: a_y and u·r barely agree; expected a_y ≈ u·r"
        )
    low, high = KINEMATIC_SLOPE_RANGE
    if not low <= slope <= high and reversing_share > 0:
        return Finding(ERROR, check, column,
                       f"{said}; expected a_y ≈ u·r (slope {low:g}-{high:g}) on the samples "
                       f"driven forward: the speed is negative (reversing) in "
                       f"{100 * reversing_share:.2g} % of the samples, down to "
                       f"{lowest_speed:.3g} m/s — is the speed channel the car's signed "
                       "forward speed? (the observers model driving forward)")  # fmt: skip
    if not low <= slope <= high:
        cause = min(_KINEMATIC_CAUSES, key=lambda c: abs(math.log(slope / c[0])))
        return Finding(ERROR, check, column,
                       f"{said}; expected a_y ≈ u·r (slope {low:g}-{high:g}): looks like "
                       f"{cause[1]}")  # fmt: skip
    return Finding(OK, check, column, said)


def _steer_findings(
    steer: np.ndarray, yaw_rate: np.ndarray, speed: np.ndarray, wheelbase: float
) -> list[Finding]:
    column = signal_names.STEER_ANGLE
    kinematic = wheelbase * yaw_rate / speed
    turning = np.abs(kinematic) > 0.005  # rad: corners tighter than R = L / 0.005
    if turning.sum() < 50:
        return [Finding(OK, "steer sign", column, "too little cornering to check")]
    slope, correlation = _slope_and_correlation(steer[turning], kinematic[turning])
    said = f"corr(δ, r) = {correlation:.2f}, slope δ/(L·r/u) = {slope:.3g}"
    findings = []
    if correlation < -STRONG_CORRELATION:
        findings.append(Finding(ERROR, "steer sign", column,
                                f"{said}: the steer angle turns against the yaw rate; expected "
                                "δ and r both + left (a flipped sign? give sign: -1 in the "
                                "channel map)"))  # fmt: skip
        return findings
    if correlation < STRONG_CORRELATION:
        findings.append(
            Finding(
                WARNING,
                "steer sign",
                column,
                f"{said}: the steer angle barely follows the yaw rate",
            )
        )
        return findings
    findings.append(Finding(OK, "steer sign", column, said))
    message = (f"δ is {slope:.3g} times the kinematic angle L·r/u; expected about 1-2 for a "
               "road-wheel angle (a steering-wheel angle is a steering ratio, 10-20, times "
               "it: give steering_ratio in the channel map)")  # fmt: skip
    if slope > STEER_SLOPE_ERROR:
        findings.append(Finding(ERROR, "steering-wheel angle", column, message))
    elif slope > STEER_SLOPE_WARNING:
        findings.append(Finding(WARNING, "steering-wheel angle", column, message))
    else:
        findings.append(
            Finding(
                OK,
                "steering-wheel angle",
                column,
                f"δ is {slope:.3g} times L·r/u: a road-wheel angle",
            )
        )
    return findings


def check_truth(prepared: PreparedLog, scored: np.ndarray | None = None) -> list[Finding]:
    """Truth columns that are partly or wholly missing: how much is scored. ``scored``: the
    samples the metrics would score (after the adaptation window, updated), all if None."""
    findings = []
    for name, values in prepared.truth().items():
        column = signal_names.TRUE_PREFIX + name
        mask = np.ones(values.size, dtype=bool) if scored is None else scored
        finite = np.isfinite(values)
        share = float(np.mean(finite[mask])) if mask.any() else 0.0
        total = int(mask.sum())
        if share == 0.0:
            findings.append(
                Finding(
                    WARNING, "truth", column, "no valid value among the scored samples: not scored"
                )
            )
        elif share < 1.0:
            findings.append(Finding(WARNING, "truth", column,
                                    f"{100 * (1 - share):.3g} % NaN; the metrics score the "
                                    f"other {100 * share:.3g} % ({int(finite[mask].sum())} of "
                                    f"{total} samples)"))  # fmt: skip
        else:
            findings.append(Finding(OK, "truth", column, f"complete ({total} scored samples)"))
    return findings


def raise_on_errors(findings: list[Finding], source: str, strict: bool = False) -> None:
    """PlausibilityError listing every error (and warning, under ``strict``)."""
    failing = [f for f in findings if f.level == ERROR or (strict and f.level == WARNING)]
    if failing:
        lines = "; ".join(f.line() for f in failing)
        why = " (--strict: warnings are errors)" if strict and any(
            f.level == WARNING for f in failing) else ""  # fmt: skip
        raise PlausibilityError(
            f"{source}: the log fails {len(failing)} plausibility check(s){why}: {lines}",
            tuple(failing),
        )


def findings_markdown(findings: list[Finding], title: str) -> str:
    """The checks as a markdown report: errors and warnings first, then what passed."""
    order = {ERROR: 0, WARNING: 1, OK: 2}
    rows = sorted(findings, key=lambda f: order[f.level])
    counts = {level: sum(f.level == level for f in findings) for level in order}
    lines = [
        f"# Plausibility checks: {title}",
        "",
        f"{counts[ERROR]} error(s), {counts[WARNING]} warning(s), {counts[OK]} passed "
        "(observers/logs/plausibility.py).",
        "",
        "| result | check | column | finding |",
        "|---|---|---|---|",
    ]
    for f in rows:
        message = f.message.replace("|", "\\|")  # a literal | inside a table cell
        lines.append(f"| {f.level} | {f.check} | `{f.column}` | {message} |")
    return "\n".join(lines) + "\n"
