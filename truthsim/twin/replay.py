"""Replay a real car's log on the 7-DOF truth: the twin driven by the measured steer and speed.

Inputs taken from the log (through its channel map, :mod:`observers.logs.channels`), on the log's
own time grid (:func:`observers.logs.resample.prepare_log`):

* the road-wheel steer angle: the mean of the two front wheels' angles when the map names
  them (``inputs: steer_angle_front_left / _right``), with their difference δ_FL − δ_FR
  passed to the truth (:class:`truthsim.models.base.ControlInput`), else the map's
  ``steer_angle`` (both fronts at that angle); minus the steer sensor's offset when the
  vehicle's sensor errors give one (:class:`truthsim.twin.sensor_errors.SensorErrors`);
* the speed: the speed hold's set point follows the measured speed u_m with a feed-forward
  of its rate, v_target = u_m + u̇_m / k_p, so that the PI law (module docstring of
  :mod:`truthsim.models.two_track`) asks for a ≈ u̇_m when it tracks; u̇_m is the map's
  ``longitudinal_acceleration`` input when it names one, else the central difference of the
  measured speed. Braking torque goes to all four wheels in proportion to their loads
  (``brake_by_load`` of the truth: the real car brakes with all four wheels, and the log has
  no brake pressures);
* the initial state at the span's first sample: v_x = measured speed, r = measured yaw rate,
  the loads' accelerations = measured a_y and u̇_m, v_y from the steady-state single-track
  relation β = r (b − M a u² / (C_r L)) / u (Gillespie, *Fundamentals of Vehicle Dynamics*,
  eq. 6-11, with the vehicle file's nominal rear stiffness), wheel spins at their equilibrium.
  The sideslip channel is not used: it stays the validation truth;
* a span holds no gap longer than a short one (0.1 s): the grid leaves the samples of such a
  gap out (:func:`observers.logs.resample.prepare_log`), and :meth:`ReplayInputs.span` refuses
  a span across one.

The twin's sensors (:class:`truthsim.twin.sensor_errors.SensorErrors`, deterministic part):
the gyro reads r(t − τ) + b_r, the accelerometer at (x_s, 0) from the CG reads
a_y(t − τ) + x_s ṙ(t − τ) + g sin(φ) + b_a with the quasi-static body roll φ = k_φ a_y / g
(k_φ the roll gradient [rad per g]; the body rolls outward, so the lateral axis of the
body-fixed accelerometer tilts up and reads gravity's share in the sense of a_y), τ the
latency (linear interpolation on the grid, the first sample held before the start). The
random part (white noise of the vehicle's or the default sensor settings) is added only to
the written log, not to the fit; so is a calibrated twin's unmodelled front lateral-force
disturbance (``two_track.replay_steer_disturbance_*``, :func:`steer_disturbance_of`) and
its unmodelled body disturbance, a lateral force and a yaw moment in the body equations
(``two_track.replay_lateral_force_disturbance_*``, ``replay_yaw_moment_disturbance_*``,
:func:`body_disturbance_of`): the written log then comes from a second truth run with them,
the fit from the first.

Fit (:func:`fit_table`): RMSE, bias (mean of twin − measured) and R² = 1 − SSE / SST of the
twin's yaw rate and lateral acceleration readings against the measured ones and of its
sideslip β against the sideslip channel, overall and per |a_y| band (measured, 0–4, 4–8,
8+ m/s²).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
import pandas as pd

from observers.logs.channels import ChannelMap, load_channel_map
from observers.logs.resample import Gap, median_interval, prepare_log
from observers.logs.sources import read_source
from truthsim.core import signal_names
from truthsim.core.checks import number
from truthsim.errors import ConfigError, SimulationError
from truthsim.models.base import (
    STEER_ANGLE_COMMAND,
    STEERING_WHEEL_ANGLE,
    TARGET_SPEED,
    ControlInput,
)
from truthsim.models.two_track import (
    LATERAL_VELOCITY,
    LOAD_LATERAL_ACCELERATION,
    LOAD_LONGITUDINAL_ACCELERATION,
    YAW_RATE,
    SpeedHoldGains,
    TwoTrackModel,
)
from truthsim.pipeline.body_disturbance import BodyDisturbance
from truthsim.pipeline.held_control import HeldControlIntegrator
from truthsim.pipeline.sensors import (
    SensorSettings,
    gauss_markov,
    log_with_reference,
    random_walk,
    scoring_reference,
    sensor_settings_for,
    steer_angle_from_reading,
    with_markov_errors,
)
from truthsim.twin.sensor_errors import SensorErrors, sensor_errors_of, twin_readings
from truthsim.vehicle import VehicleParameters

#: |a_y| bands of the fit table [m/s^2]: (label, low, high)
BANDS = (("all", 0.0, math.inf), ("0-4", 0.0, 4.0), ("4-8", 4.0, 8.0), ("8+", 8.0, math.inf))
#: the replay's speed hold: k_p 4 /s, k_i 4 /s² as the default, a_max 15 m/s² (the real car
#: brakes at 1 g and more; the default 0.3 g is for the speed holds of the manoeuvres)
REPLAY_SPEED_HOLD = SpeedHoldGains(proportional=4.0, integral=4.0, max_acceleration=15.0)
#: the truth's name (the only one a replay drives: it needs two front wheels and a speed hold)
TRUTH = "two-track-7dof"
#: the options a span's start and end come from (the validation span has its own)
SPAN_FLAGS = ("--from-s", "--to-s")


@dataclass(frozen=True)
class ReplayInputs:
    """A span of a log as the replay uses it, on the log's grid (module docstring).

    time [s]; steer_angle (mean road-wheel angle as measured) [rad]; steer_angle_difference
    δ_FL − δ_FR [rad] (zeros without per-wheel channels); speed [m/s]; speed_rate u̇_m
    [m/s^2]; yaw_rate, lateral_acceleration: measured [rad/s], [m/s^2]; sideslip: the
    sideslip channel [rad] or None; source: the file; described: what was taken from where;
    gaps: the log's gaps longer than a short one (:mod:`observers.logs.resample`), whose
    samples the grid leaves out: a span must not hold one.
    """

    time: np.ndarray
    steer_angle: np.ndarray
    steer_angle_difference: np.ndarray
    speed: np.ndarray
    speed_rate: np.ndarray
    yaw_rate: np.ndarray
    lateral_acceleration: np.ndarray
    sideslip: np.ndarray | None
    source: str
    described: tuple[str, ...] = field(default=())
    gaps: tuple[Gap, ...] = field(default=())

    @property
    def sample_interval(self) -> float:
        return float(np.median(np.diff(self.time)))

    def span(
        self, from_s: float | None, to_s: float | None, flags: tuple[str, str] = SPAN_FLAGS
    ) -> ReplayInputs:
        """The samples with from_s ≤ t ≤ to_s (ConfigError, naming the ``flags``, when outside
        the log's span, or when a gap of the log's is inside it)."""
        keep = span_mask(self.time, from_s, to_s, self.source, flags)
        low, high = float(self.time[keep][0]), float(self.time[keep][-1])
        for gap in self.gaps:
            if gap.start < high and gap.end > low:
                raise ConfigError(
                    f"{self.source}: no {', '.join(gap.channels)} data from t = {gap.start:g} "
                    f"to {gap.end:g} s ({gap.duration:.2f} s) inside the span {low:g}-{high:g} "
                    "s; a replay needs every sample of steer, speed, yaw rate and lateral "
                    "acceleration: choose --from-s and --to-s on one side of the gap"
                )
        require_a_moving_car(self.time[keep], self.speed[keep], self.source, flags)
        return replace(
            self,
            time=self.time[keep],
            steer_angle=self.steer_angle[keep],
            steer_angle_difference=self.steer_angle_difference[keep],
            speed=self.speed[keep],
            speed_rate=self.speed_rate[keep],
            yaw_rate=self.yaw_rate[keep],
            lateral_acceleration=self.lateral_acceleration[keep],
            sideslip=None if self.sideslip is None else self.sideslip[keep],
        )


def span_mask(
    time: np.ndarray,
    from_s: float | None,
    to_s: float | None,
    source: str,
    flags: tuple[str, str] = SPAN_FLAGS,
) -> np.ndarray:
    """Samples with from_s ≤ t ≤ to_s [s, log time]; ConfigError, naming the ``flags`` of
    from_s and to_s, for a bound that is not a number, a span outside the log or one shorter
    than 1 s."""
    start, end = float(time[0]), float(time[-1])
    low = start if from_s is None else number(flags[0], from_s, "s", error=ConfigError)
    high = end if to_s is None else number(flags[1], to_s, "s", error=ConfigError)
    slack = float(np.median(np.diff(time))) + 1e-9  # a bound within one sample of the ends
    for flag, value in zip(flags, (low, high), strict=True):
        if not start - slack <= value <= end + slack:
            raise ConfigError(
                f"{flag} {value:g}: outside the log's span {start:g}-{end:g} s ({source})"
            )
    if high - low < 1.0:
        raise ConfigError(
            f"{flags[0]} {low:g} {flags[1]} {high:g}: the span must be at least 1 s long "
            f"({source})"
        )
    return (time >= low - 1e-9) & (time <= high + 1e-9)


#: the slowest measured speed a replay follows [m/s] (at or below it the twin can reverse)
REPLAY_MIN_SPEED = 1.0


def require_a_moving_car(
    time: np.ndarray, speed: np.ndarray, source: str, flags: tuple[str, str] = SPAN_FLAGS
) -> None:
    """ConfigError, naming the time and the span ``flags``, when the measured speed [m/s] is
    not above :data:`REPLAY_MIN_SPEED` at every sample (a stop: a pit lane)."""
    slow = np.flatnonzero(~(speed > REPLAY_MIN_SPEED))
    if slow.size == 0:
        return
    first = int(slow[0])
    if first == 0:
        raise ConfigError(
            f"{source}: the speed at t = {time[0]:g} s is {speed[0]:.2f} m/s; a replay starts "
            f"from a moving car (> {REPLAY_MIN_SPEED:g} m/s): choose {flags[0]} where it drives"
        )
    raise ConfigError(
        f"{source}: the speed falls to {REPLAY_MIN_SPEED:g} m/s or below at t = {time[first]:g} "
        f"s ({speed[first]:.3g} m/s), inside the span {time[0]:g}-{time[-1]:g} s; a replay "
        f"follows a moving car (> {REPLAY_MIN_SPEED:g} m/s) and cannot take it through a stop: "
        f"end the span before it ({flags[1]}) or start it after ({flags[0]})"
    )


def read_replay_inputs(
    log: str | Path, channels: ChannelMap | str | Path | None = None
) -> ReplayInputs:
    """The replay's inputs from a log file through its channel map (module docstring)."""
    channel_map = channels if isinstance(channels, ChannelMap) or channels is None else (
        load_channel_map(channels))  # fmt: skip
    source = read_source(log, channel_map, (signal_names.SIDESLIP,))
    time_step = median_interval(source.signals[0].time)
    prepared = prepare_log(source, time_step)
    frame = prepared.frame
    time = frame[signal_names.TIME].to_numpy(dtype=float)
    signals = {c: frame[c].to_numpy(dtype=float) for c in signal_names.LOG_COLUMNS}
    for name in (
        signal_names.STEER_ANGLE,
        signal_names.SPEED,
        signal_names.YAW_RATE,
        signal_names.LATERAL_ACCELERATION,
    ):
        bad = np.flatnonzero(~np.isfinite(signals[name]))
        if bad.size:
            raise ConfigError(
                f"{log}: {name} is missing at t = {time[bad[0]]:g} s; a replay needs every "
                "sample of steer, speed, yaw rate and lateral acceleration"
            )
    inputs = {
        channel.column: np.interp(time, channel.time, channel.values)
        for channel in source.inputs
    }
    described = []
    left, right = "steer_angle_front_left [rad]", "steer_angle_front_right [rad]"
    used_map = source.channel_map
    spec_of = {spec.column: spec for spec in (*used_map.signals, *used_map.inputs)}
    if (left in inputs) != (right in inputs):
        given, other = (left, right) if left in inputs else (right, left)
        raise ConfigError(
            f"{used_map.source}: inputs: {spec_of[given].name} without {other.split()[0]}; "
            "map both front wheels' steer angles, or neither (steer_angle then steers both)"
        )
    if left in inputs and right in inputs:
        steer = 0.5 * (inputs[left] + inputs[right])
        difference = inputs[left] - inputs[right]
        described.append(
            f"steer: each front wheel, {spec_of[left].channel} and {spec_of[right].channel}"
        )
    else:
        steer = signals[signal_names.STEER_ANGLE]
        difference = np.zeros_like(steer)
        described.append(f"steer: {spec_of[signal_names.STEER_ANGLE].channel} on both front wheels")
    speed = signals[signal_names.SPEED]
    along = "longitudinal_acceleration [m/s^2]"
    if along in inputs:
        speed_rate = inputs[along]
        described.append(f"speed: {spec_of[signal_names.SPEED].channel}, fed forward by "
                         f"{spec_of[along].channel}")  # fmt: skip
    else:
        speed_rate = np.gradient(speed, time)
        described.append(
            f"speed: {spec_of[signal_names.SPEED].channel}, fed forward by its central difference"
        )
    sideslip_column = signal_names.TRUE_PREFIX + signal_names.SIDESLIP
    sideslip = frame[sideslip_column].to_numpy(dtype=float) if sideslip_column in frame else None
    return ReplayInputs(
        time=time,
        steer_angle=steer,
        steer_angle_difference=difference,
        speed=speed,
        speed_rate=speed_rate,
        yaw_rate=signals[signal_names.YAW_RATE],
        lateral_acceleration=signals[signal_names.LATERAL_ACCELERATION],
        sideslip=sideslip,
        source=str(log),
        described=tuple(described),
        gaps=tuple(gap for gap in prepared.gaps if gap.kind != "predicted"),
    )


def twin_model(vehicle: VehicleParameters, **options) -> TwoTrackModel:
    """The 7-DOF truth of ``vehicle`` set up for a replay (speed hold, brake balance)."""
    options.setdefault("speed_hold", REPLAY_SPEED_HOLD)
    options.setdefault("brake_by_load", True)
    return TwoTrackModel(vehicle, **options)


def replay_controls(
    model: TwoTrackModel, inputs: ReplayInputs, errors: SensorErrors
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per sample: the road-wheel angle the truth gets (the measured angle through the steer
    sensor's inverse, :func:`truthsim.pipeline.sensors.steer_angle_from_reading`, with the
    measured speed rate as a_x), δ_FL − δ_FR, and the speed hold's set point with its
    feed-forward [rad, rad, m/s]."""
    steer = steer_angle_from_reading(
        inputs.steer_angle, inputs.speed_rate, errors.steer_angle_gain,
        errors.steer_angle_offset, errors.steer_angle_braking_offset,
    )  # fmt: skip
    difference = inputs.steer_angle_difference
    if errors.steer_angle_gain != 1.0:
        difference = difference / errors.steer_angle_gain
    target = inputs.speed + inputs.speed_rate / model.speed_hold.proportional
    return steer, difference, np.maximum(target, 0.0)


def initial_state(model: TwoTrackModel, inputs: ReplayInputs) -> np.ndarray:
    """The truth's state at the first sample from the log (module docstring)."""
    vehicle = model.vehicle
    require_a_moving_car(inputs.time[:1], inputs.speed[:1], inputs.source)  # span(): the rest
    speed = float(inputs.speed[0])
    state = model.initial_state(speed)
    yaw_rate = float(inputs.yaw_rate[0])
    a, b, length = vehicle.cg_to_front_axle, vehicle.cg_to_rear_axle, vehicle.wheelbase
    sideslip = yaw_rate * (
        b - vehicle.mass * a * speed**2 / (vehicle.cornering_stiffness_rear * length)
    ) / speed
    state[LATERAL_VELOCITY] = speed * math.tan(sideslip)
    state[YAW_RATE] = yaw_rate
    state[LOAD_LATERAL_ACCELERATION] = float(inputs.lateral_acceleration[0])
    state[LOAD_LONGITUDINAL_ACCELERATION] = float(inputs.speed_rate[0])
    return state


#: a twin whose sensors read the truth as it is
NO_SENSOR_ERRORS = SensorErrors()


def replay_truth(
    vehicle: VehicleParameters,
    inputs: ReplayInputs,
    errors: SensorErrors = NO_SENSOR_ERRORS,
    model: TwoTrackModel | None = None,
    steer_disturbance: np.ndarray | None = None,
    body_disturbance: tuple[np.ndarray, np.ndarray] | None = None,
    why: str = "its parameters do not describe this drive",
) -> pd.DataFrame:
    """The twin's truth frame on the inputs' grid, integrated by the truth's own solver
    (:class:`~truthsim.pipeline.held_control.HeldControlIntegrator`, controls held over each
    sample), with the loop's input columns as :func:`truthsim.pipeline.simulate.simulate`;
    ``steer_disturbance`` [rad] per sample is added to both front wheels' angle
    (:func:`steer_disturbance_of`); ``body_disturbance``, F_d [N] and M_d [N m] per sample,
    enters the body equations (:func:`body_disturbance_of`). SimulationError when the twin
    loses control (it has left the drive; ``why`` ends the message)."""
    model = model or twin_model(vehicle)
    steer, difference, target = replay_controls(model, inputs, errors)
    if steer_disturbance is not None:
        steer = steer + steer_disturbance
    time = inputs.time
    force, moment = body_disturbance if body_disturbance is not None else (
        np.zeros(time.size), np.zeros(time.size))  # fmt: skip
    state = initial_state(model, inputs)
    integrator = HeldControlIntegrator(model.derivatives, model.solver, model.name)
    states = np.empty((time.size, state.size))
    for k in range(time.size):
        states[k] = state
        control = ControlInput(
            float(steer[k]), float(target[k]), float(difference[k]),
            lateral_force_disturbance=float(force[k]), yaw_moment_disturbance=float(moment[k]),
        )  # fmt: skip
        if k > 0:
            reason = model.loss_of_control(float(time[k]), state, control)
            if reason is not None:
                raise SimulationError(
                    f"replay of {inputs.source}: the twin lost control at t = {time[k]:.2f} s "
                    f"({reason}); {why}"
                )
        if k < time.size - 1:
            state = integrator.advance(float(time[k]), state, control, float(time[k + 1]))
            if not np.all(np.isfinite(state)):
                raise SimulationError(
                    f"replay of {inputs.source}: the state became non-finite after "
                    f"t = {time[k]:.2f} s"
                )
    truth = model.truth(time, states, steer, target, difference, body_disturbance)
    truth[STEERING_WHEEL_ANGLE] = steer * vehicle.steering_ratio
    truth[STEER_ANGLE_COMMAND] = steer
    truth[TARGET_SPEED] = target
    return truth


def twin_log(
    truth: pd.DataFrame,
    inputs: ReplayInputs,
    errors: SensorErrors,
    noise: SensorSettings,
    seed: int = 1,
) -> pd.DataFrame:
    """The twin's log in the simulate format: virtual sensors (the deterministic readings
    plus the random part of ``noise``: white noise and the biases' random walks
    (:func:`truthsim.pipeline.sensors.random_walk`); its constant biases ignored: ``errors``
    carries them; the steer sensor reads the measured angle, offset included) and every truth
    column ``true_`` — the sideslip there with ``noise``'s INS-like reference error when it
    sets one (:func:`truthsim.pipeline.sensors.scoring_reference`, the true β then as
    ``exact_sideslip``). Draws: white noise of steer, speed, gyro, accelerometer, then the
    gyro's and the accelerometer's walk steps (so a log without walks is unchanged), then
    the Gauss-Markov errors' draws (:func:`truthsim.pipeline.sensors.with_markov_errors`)."""
    rng = np.random.default_rng(seed)
    n = len(truth)
    time = truth[signal_names.TIME].to_numpy(dtype=float)
    gyro, accelerometer = twin_readings(truth, errors)
    steer_noise = rng.normal(0.0, noise.steer_angle_noise_std, n)
    speed_noise = rng.normal(0.0, noise.speed_noise_std, n)
    gyro_noise = rng.normal(0.0, noise.gyro_noise_std, n)
    accelerometer_noise = rng.normal(0.0, noise.accelerometer_noise_std, n)
    if noise.gyro_bias_random_walk != 0.0 or noise.accelerometer_bias_random_walk != 0.0:
        gyro_steps = rng.standard_normal(max(n - 1, 0))
        accelerometer_steps = rng.standard_normal(max(n - 1, 0))
        gyro = gyro + random_walk(time, noise.gyro_bias_random_walk, gyro_steps)
        accelerometer = accelerometer + random_walk(
            time, noise.accelerometer_bias_random_walk, accelerometer_steps
        )
    gyro, accelerometer = with_markov_errors(rng, time, gyro, accelerometer, noise)
    log = pd.DataFrame(
        {
            signal_names.TIME: time,
            signal_names.STEER_ANGLE: inputs.steer_angle + steer_noise,
            signal_names.SPEED: truth[signal_names.SPEED].to_numpy() + speed_noise,
            signal_names.YAW_RATE: gyro + gyro_noise,
            signal_names.LATERAL_ACCELERATION: accelerometer + accelerometer_noise,
        }
    )
    return log_with_reference(log, truth, scoring_reference(truth, noise, seed))


def fit_table(
    inputs: ReplayInputs,
    yaw_rate: np.ndarray,
    lateral_acceleration: np.ndarray,
    sideslip: np.ndarray,
) -> pd.DataFrame:
    """RMSE, bias, R² of the twin against the log (module docstring), one row per signal
    (:func:`compared_signals`) and |a_y| band."""
    band_of = np.abs(inputs.lateral_acceleration)
    rows = []
    pairs = compared_signals(inputs, yaw_rate, lateral_acceleration, sideslip)
    for signal, (twin, measured) in pairs.items():
        for band, low, high in BANDS:
            keep = (band_of >= low) & (band_of < high) & np.isfinite(measured) & np.isfinite(twin)
            rows.append({"signal": signal, "band": band, **_fit(twin[keep], measured[keep])})
    return pd.DataFrame(rows)


def compared_signals(inputs: ReplayInputs, yaw_rate: np.ndarray, lateral_acceleration: np.ndarray,
                     sideslip: np.ndarray) -> dict[str, tuple[np.ndarray, np.ndarray]]:  # fmt: skip
    """What a replay's fit compares, name → (twin, log): r [deg/s], a_y [m/s^2], β [deg]."""
    pairs = {"yaw_rate [deg/s]": (np.degrees(yaw_rate), np.degrees(inputs.yaw_rate)),
             "lateral_acceleration [m/s^2]": (lateral_acceleration, inputs.lateral_acceleration)}
    if inputs.sideslip is not None:
        pairs["sideslip [deg]"] = (np.degrees(sideslip), np.degrees(inputs.sideslip))
    return pairs  # fmt: skip


def _fit(twin: np.ndarray, measured: np.ndarray) -> dict[str, float]:
    n = twin.size
    if n == 0:
        return {"samples": 0, "rmse": math.nan, "bias": math.nan, "r2": math.nan}
    error = twin - measured
    total = float(np.sum((measured - measured.mean()) ** 2))
    r2 = 1.0 - float(np.sum(error**2)) / total if total > 0.0 else math.nan
    return {
        "samples": n,
        "rmse": float(np.sqrt(np.mean(error**2))),
        "bias": float(np.mean(error)),
        "r2": r2,
    }


def fit_markdown(table: pd.DataFrame, title: str, lines: tuple[str, ...] = ()) -> str:
    """The fit table as Markdown."""
    out = [f"# {title}", "", *lines, "",
           "| signal | |a_y| band [m/s^2] | samples | RMSE | bias | R² |",
           "|---|---|---:|---:|---:|---:|"]  # fmt: skip
    for row in table.itertuples():
        out.append(
            f"| {row.signal} | {row.band} | {row.samples} | {row.rmse:.3f} | {row.bias:+.3f} | "
            f"{row.r2:.3f} |"
        )
    return "\n".join(out) + "\n"


def overlay_figure(inputs: ReplayInputs, truth: pd.DataFrame, yaw_rate, lateral_acceleration):
    """Twin against measured: yaw rate, lateral acceleration, sideslip (when mapped)."""
    from truthsim.output.plotting import new_figure

    rows = 3 if inputs.sideslip is not None else 2
    figure = new_figure(11, 2.6 * rows + 0.6, layout="constrained")
    axes = figure.subplots(rows, 1, sharex=True, squeeze=False).ravel()
    t = inputs.time
    panels = [
        ("yaw rate [deg/s]", np.degrees(inputs.yaw_rate), np.degrees(yaw_rate)),
        ("a_y [m/s²]", inputs.lateral_acceleration, lateral_acceleration),
    ]
    if inputs.sideslip is not None:
        panels.append(
            ("sideslip β [deg]", np.degrees(inputs.sideslip),
             np.degrees(truth[signal_names.SIDESLIP].to_numpy()))
        )  # fmt: skip
    for ax, (label, measured, twin) in zip(axes, panels, strict=True):
        ax.plot(t, measured, color="0.3", lw=0.8, label="measured (log)")
        ax.plot(t, twin, color="tab:red", lw=0.8, label="twin (replay)")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[0].legend(loc="upper right", fontsize=8)
    axes[-1].set_xlabel("t [s]")
    figure.suptitle(f"replay of {Path(inputs.source).name}: twin against the measured signals")
    return figure


@dataclass(frozen=True)
class ReplayResult:
    """A replay: the inputs used, the twin's truth frame, its log (simulate format), the
    fit table, the deterministic readings (yaw rate, a_y) the fit compares."""

    inputs: ReplayInputs
    truth: pd.DataFrame
    log: pd.DataFrame
    fit: pd.DataFrame
    yaw_rate: np.ndarray
    lateral_acceleration: np.ndarray


def run_replay(
    log: str | Path,
    vehicle: VehicleParameters,
    channels: ChannelMap | str | Path | None = None,
    *,
    from_s: float | None = None,
    to_s: float | None = None,
    errors: SensorErrors | None = None,
    noise: SensorSettings | None = None,
    seed: int = 1,
) -> ReplayResult:
    """Read, replay and compare (module docstring); nothing written."""
    vehicle.require_two_track()
    inputs = read_replay_inputs(log, channels).span(from_s, to_s)
    errors = errors if errors is not None else sensor_errors_of(vehicle)
    noise = noise if noise is not None else sensor_settings_for(vehicle)
    truth = replay_truth(vehicle, inputs, errors)
    yaw_rate, lateral_acceleration = twin_readings(truth, errors)
    table = fit_table(
        inputs, yaw_rate, lateral_acceleration, truth[signal_names.SIDESLIP].to_numpy()
    )
    steer_disturbance = steer_disturbance_of(vehicle, inputs.time, seed)
    body_disturbance = body_disturbance_of(vehicle, inputs.time, seed)
    if steer_disturbance is not None or body_disturbance is not None:  # the fit's run got through
        why = (f"with its random disturbance of seed {seed}; without it the twin follows the "
               "drive: try another --seed, or a smaller disturbance")
        truth = replay_truth(vehicle, inputs, errors, steer_disturbance=steer_disturbance,
                             body_disturbance=body_disturbance, why=why)  # fmt: skip
    twin = twin_log(truth, inputs, errors, noise, seed)
    return ReplayResult(inputs, truth, twin, table, yaw_rate, lateral_acceleration)


#: the extra seed entry of the steer disturbance's Generator (its own stream)
DISTURBANCE_STREAM = 3


def steer_disturbance_of(
    vehicle: VehicleParameters, time: np.ndarray, seed: int
) -> np.ndarray | None:
    """The twin's unmodelled front lateral-force disturbance as a road-wheel angle [rad] per
    sample of ``time``, or None when the vehicle has none: a first-order Gauss-Markov process
    (:func:`truthsim.pipeline.sensors.gauss_markov`) of σ ``two_track.replay_steer_
    disturbance_std_deg`` and τ ``replay_steer_disturbance_time_s``, drawn from
    ``default_rng((seed, 3))``. In the linear range it adds C_f δ_d to the front axle's force,
    seen by the gyro and the accelerometer through the motion, not by the steer sensor."""
    data = vehicle.require_two_track()
    if data.replay_steer_disturbance_std_deg == 0.0:
        return None
    rng = np.random.default_rng((seed, DISTURBANCE_STREAM))
    return gauss_markov(
        time, math.radians(data.replay_steer_disturbance_std_deg),
        data.replay_steer_disturbance_time_s, rng.standard_normal(time.size),
    )  # fmt: skip


def body_disturbance_of(
    vehicle: VehicleParameters, time: np.ndarray, seed: int
) -> tuple[np.ndarray, np.ndarray] | None:
    """The twin's unmodelled body disturbance per sample of ``time``, (F_d [N], M_d [N m]),
    or None when the vehicle has none: the vehicle file's
    ``two_track.replay_lateral_force_disturbance_std_n`` / ``_time_s`` and
    ``replay_yaw_moment_disturbance_std_n_m`` / ``_time_s``
    (:meth:`~truthsim.pipeline.body_disturbance.BodyDisturbance.of_vehicle`), drawn as in a
    simulation from ``default_rng((seed, 4))`` (the force's n standard normals, then the
    moment's; :meth:`~truthsim.pipeline.body_disturbance.BodyDisturbance.draw`). They enter
    the body equations, M (v̇_y + v_x r) = Σ F_y,i + F_d and I_z ṙ = Σ M_z,i + M_d
    (:func:`truthsim.models.two_track_equations.body_rates`): the gyro and the
    accelerometer see them through the motion, the steer sensor does not."""
    disturbance = BodyDisturbance.of_vehicle(vehicle)
    if disturbance.is_off:
        return None
    return disturbance.draw(time, seed)
