"""Virtual onboard sensors sampled from the ground truth (docs/models/sensors.md), with a real car's
errors.

Yaw-rate gyro and lateral accelerometer with white Gaussian noise (σ = 1 deg/s and
0.5 m/s² by default), optional noise on the steering-angle sensor and on the speed signal.
The output is a measurement log in the format of :mod:`observers.logs.tables` — exactly what a real
car's logger would give an observer. The error model (:class:`SensorSettings`, every error
but the two noise levels off by default; equations, units and keys on the docs page
``docs/models/sensor-errors.md``), channel by channel, with t the sample time::

    steer(t) = g_δ δ(t − τ_δ) + δ_offset + k_b d(t − τ_δ) + n_δ,  d = max(−a_x, 0)
    speed(t) = v_x(t − τ_v) + n_v
    gyro(t)  = r(t − τ_r) + b_r(t) + n_r
    accel(t) = f_y(t − τ_a) + b_a(t) + n_a
    f_y      = a_y + x_s ṙ − y_s r² + g sin(φ + θ)
    b(t)     = b_0 + W(t) + M(t),  W a Wiener process of density σ_w: W(0) = 0,
               Var W(t) = σ_w² t;  M a first-order Gauss-Markov process (stationary,
               E[M(t) M(t + Δt)] = σ_m² exp(−|Δt|/τ_m); :func:`gauss_markov`)

n: white Gaussian noise per sample; g_δ: the steer sensor's gain (1 unless set: a steering
ratio other than the one the angle was converted with); k_b: the steer reading's shift per
m/s² of the car's deceleration d (a_x its longitudinal acceleration, the truth's
``longitudinal_acceleration`` column; 0 for a truth without one, which runs at constant
speed): brake steer, the road wheels' angle under braking other than the steering system
reads (:func:`steer_angle_reading`); τ: latency (linear interpolation on
the truth grid, the first sample held before the start); a_y = v̇_y + v_x r the CG's lateral
acceleration in the road plane; (x_s, y_s) the accelerometer's position relative to the CG
in body axes and ṙ the truth's yaw acceleration (central differences of r on the grid when
the truth frame has no ``yaw_acceleration`` column) — rigid-body kinematics of planar
motion, a_P = a_CG + ṙ ẑ × p − r² p; φ the body's roll relative to the road (the truth's
``roll_angle`` column) and θ the road's bank (``road_bank_angle``), both ISO 8855 (positive:
right side down), so a body-fixed accelerometer reads the share g sin(φ + θ) of gravity
along its y axis (to first order in the tilt: the specific force, what an accelerometer
measures, is a − g). A term whose setting is zero (or whose column is absent) is not
computed, so a log without the new errors is bit-identical to what the plain model gave.

Random draws: one numpy Generator ``default_rng(seed)`` per log, in the order gyro noise,
accelerometer noise, steer noise, speed noise (as always), then the gyro's and the
accelerometer's random-walk steps (n − 1 standard normals each, drawn whether the walk is
on or not, so switching one error on does not change the other draws), then the gyro's and
the accelerometer's Gauss-Markov draws (n each, drawn only when that error is on: they come
last, so they change no other draw). The same seed gives
bit-identical logs; with every noise level and random walk zero, :func:`measure` is a
deterministic function of the truth frame.

Scoring reference: :func:`scoring_reference` gives the truth frame the observers are scored
against, with an INS-like error on the sideslip β_ref = β + b_β + n_β (a real car's "truth"
is a measurement good to 0.1–0.2 deg); its noise comes from its own Generator (the sensor
seed with one more entry, 2), so it neither shifts nor correlates with the sensor draws.
The suites (:mod:`truthsim.pipeline.runner`; their time series' ``true_sideslip``),
``truthsim simulate`` (the log's ``true_sideslip`` column, the true value beside it as
``exact_sideslip [rad]``, :func:`log_with_reference`) and the API
(:func:`truthsim.api.scoring_reference`) all use it.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
import pandas as pd

from observers.logs.tables import with_truth
from truthsim.core import signal_names
from truthsim.models.base import ROAD_BANK_ANGLE, ROLL_ANGLE, STEER_ANGLE_COMMAND
from truthsim.models.two_track_truth import LONGITUDINAL_ACCELERATION
from truthsim.sensor_settings import (
    SENSOR_KEYS,
    SensorSettings,
    checked_sensor_mapping,
    sensor_settings_from_mapping,
)
from truthsim.vehicle import GRAVITY, VehicleParameters

__all__ = [
    "EXACT_SIDESLIP",
    "SENSOR_KEYS",
    "log_with_reference",
    "SensorSettings",
    "measure",
    "scoring_reference",
    "sensor_settings_for",
    "sensor_settings_from_mapping",
]

#: the extra seed entry of the scoring reference's Generator (module docstring)
REFERENCE_STREAM = 2
#: a written log's column of the true sideslip when its ``true_sideslip`` is a reference
#: with an INS-like error (:func:`log_with_reference`)
EXACT_SIDESLIP = "exact_sideslip [rad]"


def measure(truth: pd.DataFrame, settings: SensorSettings, seed: int | tuple) -> pd.DataFrame:
    """Sample the sensors from a truth frame; returns a log (``observers.logs.tables`` format).

    The steering-angle sensor reads the commanded road-wheel angle (the process noise of
    docs/models/truth-models.md is unknown to the car's sensors); the accelerometer the lateral
    specific force
    at its position. Equations and the order of the random draws: module docstring.
    """
    rng = np.random.default_rng(seed)
    n = len(truth)
    gyro_noise = rng.normal(0.0, settings.gyro_noise_std, n)
    accelerometer_noise = rng.normal(0.0, settings.accelerometer_noise_std, n)
    steer_noise = rng.normal(0.0, settings.steer_angle_noise_std, n)
    speed_noise = rng.normal(0.0, settings.speed_noise_std, n)
    gyro_walk_steps = rng.standard_normal(max(n - 1, 0))
    accelerometer_walk_steps = rng.standard_normal(max(n - 1, 0))

    time = truth[signal_names.TIME].to_numpy(dtype=float)
    steer = (
        truth[STEER_ANGLE_COMMAND]
        if STEER_ANGLE_COMMAND in truth
        else truth[signal_names.STEER_ANGLE]
    )
    steer = delayed(time, steer.to_numpy(), settings.steer_angle_latency)
    longitudinal_acceleration = 0.0
    if settings.steer_angle_braking_offset != 0.0 and LONGITUDINAL_ACCELERATION in truth:
        longitudinal_acceleration = delayed(
            time, truth[LONGITUDINAL_ACCELERATION].to_numpy(), settings.steer_angle_latency
        )
    steer = steer_angle_reading(
        steer, longitudinal_acceleration, settings.steer_angle_gain,
        settings.steer_angle_offset, settings.steer_angle_braking_offset,
    )  # fmt: skip
    speed = delayed(time, truth[signal_names.SPEED].to_numpy(), settings.speed_latency)
    yaw_rate = delayed(time, truth[signal_names.YAW_RATE].to_numpy(), settings.gyro_latency)
    gyro_bias = settings.gyro_bias + random_walk(
        time, settings.gyro_bias_random_walk, gyro_walk_steps
    )
    specific_force = delayed(
        time, lateral_specific_force(truth, settings), settings.accelerometer_latency
    )
    accelerometer_bias = settings.accelerometer_bias + random_walk(
        time, settings.accelerometer_bias_random_walk, accelerometer_walk_steps
    )
    gyro_bias, accelerometer_bias = with_markov_errors(
        rng, time, gyro_bias, accelerometer_bias, settings
    )
    return pd.DataFrame(
        {
            signal_names.TIME: truth[signal_names.TIME].to_numpy(),
            signal_names.STEER_ANGLE: steer + steer_noise,
            signal_names.SPEED: speed + speed_noise,
            signal_names.YAW_RATE: yaw_rate + gyro_bias + gyro_noise,
            signal_names.LATERAL_ACCELERATION: specific_force
            + accelerometer_bias
            + accelerometer_noise,
        }
    )


def steer_angle_reading(
    steer: np.ndarray,
    longitudinal_acceleration: np.ndarray | float,
    gain: float,
    offset: float,
    braking_offset: float,
) -> np.ndarray:
    """The steer sensor's deterministic reading [rad] of the road-wheel angle δ [rad] (module
    docstring): g_δ δ + δ_offset + k_b max(−a_x, 0), with a_x [m/s^2] the car's longitudinal
    acceleration, ``gain`` g_δ, ``offset`` δ_offset [rad] and ``braking_offset`` k_b [rad per
    m/s^2 of deceleration]. A term whose setting is off is not computed (bit-identical logs
    without it). :func:`steer_angle_from_reading` is its inverse."""
    reading = steer
    if gain != 1.0:
        reading = gain * reading
    if offset != 0.0:
        reading = reading + offset
    if braking_offset != 0.0:
        reading = reading + braking_offset * np.maximum(-np.asarray(longitudinal_acceleration), 0.0)
    return reading


def steer_angle_from_reading(
    reading: np.ndarray,
    longitudinal_acceleration: np.ndarray | float,
    gain: float,
    offset: float,
    braking_offset: float,
) -> np.ndarray:
    """The road-wheel angle [rad] that gives the steer sensor's ``reading`` [rad]: the inverse
    of :func:`steer_angle_reading`, (reading − δ_offset − k_b max(−a_x, 0)) / g_δ (what a
    replay steers the twin with, from a log's steer and longitudinal acceleration)."""
    steer = reading - offset
    if braking_offset != 0.0:
        steer = steer - braking_offset * np.maximum(-np.asarray(longitudinal_acceleration), 0.0)
    if gain != 1.0:
        steer = steer / gain
    return steer


def lateral_specific_force(truth: pd.DataFrame, settings: SensorSettings) -> np.ndarray:
    """What an ideal lateral accelerometer at ``settings``' position reads [m/s^2]:
    f_y = a_y + x_s ṙ − y_s r² + g sin(φ + θ) (module docstring). ṙ: the truth's
    ``yaw_acceleration`` column, else :func:`numpy.gradient` of r on the time grid (second-
    order central differences, one-sided at the ends). φ, θ: the ``roll_angle`` and
    ``road_bank_angle`` columns where the truth frame has them."""
    force = truth[signal_names.LATERAL_ACCELERATION].to_numpy(dtype=float)
    x_s, y_s = settings.accelerometer_position_x, settings.accelerometer_position_y
    if x_s != 0.0:
        force = force + x_s * yaw_acceleration(truth)
    if y_s != 0.0:
        yaw_rate = truth[signal_names.YAW_RATE].to_numpy(dtype=float)
        force = force - y_s * yaw_rate * yaw_rate
    tilt_columns = [c for c in (ROLL_ANGLE, ROAD_BANK_ANGLE) if c in truth]
    if tilt_columns:
        tilt = np.sum([truth[c].to_numpy(dtype=float) for c in tilt_columns], axis=0)
        force = force + GRAVITY * np.sin(tilt)
    return force


def yaw_acceleration(truth: pd.DataFrame) -> np.ndarray:
    """ṙ [rad/s^2]: the truth's ``yaw_acceleration`` column, else central differences of the
    yaw rate on the time grid (:func:`numpy.gradient`, exact for a quadratic r(t))."""
    if signal_names.YAW_ACCELERATION in truth:
        return truth[signal_names.YAW_ACCELERATION].to_numpy(dtype=float)
    time = truth[signal_names.TIME].to_numpy(dtype=float)
    yaw_rate = truth[signal_names.YAW_RATE].to_numpy(dtype=float)
    if time.size < 2:
        return np.zeros_like(yaw_rate)
    return np.gradient(yaw_rate, time)


def delayed(time: np.ndarray, values: np.ndarray, latency: float) -> np.ndarray:
    """The signal ``values`` (on the increasing grid ``time`` [s]) read ``latency`` [s] late:
    x(t − latency) by linear interpolation, x(t_0) held before the start; the values
    themselves when latency is 0."""
    if latency == 0.0:
        return values
    return np.interp(time - latency, time, values)


def random_walk(time: np.ndarray, density: float, steps: np.ndarray) -> np.ndarray:
    """A Wiener process of ``density`` σ_w [unit/√s] on the grid ``time`` [s] from the
    standard normal ``steps`` (one per interval): W(t_0) = 0, W(t_k) = W(t_{k−1}) +
    σ_w √(t_k − t_{k−1}) ξ_k, so Var W(t) = σ_w² (t − t_0). All zeros for σ_w = 0."""
    walk = np.zeros(time.size)
    if density != 0.0 and time.size > 1:
        walk[1:] = np.cumsum(density * np.sqrt(np.diff(time)) * steps[: time.size - 1])
    return walk


def gauss_markov(
    time: np.ndarray, std: float, correlation_time: float, draws: np.ndarray
) -> np.ndarray:
    """A stationary first-order Gauss-Markov process of standard deviation ``std`` σ_m and
    correlation time ``correlation_time`` τ_m [s] on the grid ``time`` [s] from the standard
    normal ``draws`` (one per sample), discretised exactly (Brown & Hwang, *Introduction to
    Random Signals and Applied Kalman Filtering*, ch. 2 and 4, the Gauss-Markov process):
    M(t_0) = σ_m ξ_0, M(t_k) = φ_k M(t_{k−1}) + σ_m √(1 − φ_k²) ξ_k, φ_k = exp(−(t_k −
    t_{k−1}) / τ_m); so Var M(t) = σ_m² at every t and E[M(t_j) M(t_k)] = σ_m² exp(−|t_k −
    t_j| / τ_m). All zeros for σ_m = 0."""
    process = np.zeros(time.size)
    if std == 0.0 or time.size == 0:
        return process
    decay = np.exp(-np.diff(time) / correlation_time)
    innovation = std * np.sqrt(1.0 - decay**2) * draws[1 : time.size]
    process[0] = std * draws[0]
    for k in range(1, time.size):
        process[k] = decay[k - 1] * process[k - 1] + innovation[k - 1]
    return process


def with_markov_errors(
    rng: np.random.Generator,
    time: np.ndarray,
    gyro: np.ndarray,
    accelerometer: np.ndarray,
    settings: SensorSettings,
) -> tuple[np.ndarray, np.ndarray]:
    """``gyro`` and ``accelerometer`` (arrays on ``time``) plus their Gauss-Markov errors
    (:func:`gauss_markov`) of ``settings``, drawn from ``rng`` (n standard normals per
    channel, the gyro's first, each only when its error is on); unchanged when both are off."""
    if settings.gyro_error_markov_std != 0.0:
        gyro = gyro + gauss_markov(time, settings.gyro_error_markov_std,
                                   settings.gyro_error_markov_time,
                                   rng.standard_normal(time.size))  # fmt: skip
    if settings.accelerometer_error_markov_std != 0.0:
        accelerometer = accelerometer + gauss_markov(
            time, settings.accelerometer_error_markov_std,
            settings.accelerometer_error_markov_time, rng.standard_normal(time.size),
        )  # fmt: skip
    return gyro, accelerometer


def scoring_reference(
    truth: pd.DataFrame, settings: SensorSettings, seed: int | tuple
) -> pd.DataFrame:
    """The truth the observers are scored against: ``truth`` itself, or (with a sideslip
    reference error set) a copy whose sideslip column is β + b_β + n_β, n_β white Gaussian
    noise of σ = ``sideslip_reference_noise_std`` from the Generator of ``seed`` extended by
    :data:`REFERENCE_STREAM` (module docstring). The truth frame's own sideslip column is
    left as it is."""
    bias, noise_std = settings.sideslip_reference_bias, settings.sideslip_reference_noise_std
    if bias == 0.0 and noise_std == 0.0:
        return truth
    entries = tuple(seed) if isinstance(seed, (tuple, list)) else (seed,)
    rng = np.random.default_rng((*entries, REFERENCE_STREAM))
    noise = rng.normal(0.0, noise_std, len(truth))
    reference = truth.copy()
    reference[signal_names.SIDESLIP] = (
        truth[signal_names.SIDESLIP].to_numpy(dtype=float) + bias + noise
    )
    return reference


def log_with_reference(
    log: pd.DataFrame, truth: pd.DataFrame, reference: pd.DataFrame
) -> pd.DataFrame:
    """A log as ``truthsim simulate`` and the suites' time series write it: the sensor
    columns, then every column of the scoring ``reference`` prefixed ``true_``
    (:func:`observers.logs.tables.with_truth`) — so ``true_sideslip`` is what the observers are
    scored against, as a real log's INS channel is — and, when the reference is not the truth
    itself, the true sideslip as :data:`EXACT_SIDESLIP` (not read as truth by any scoring)."""
    written = with_truth(log, reference)
    if reference is not truth:
        written[EXACT_SIDESLIP] = truth[signal_names.SIDESLIP].to_numpy()
    return written


def sensor_settings_for(
    vehicle: VehicleParameters, *overrides: Mapping[str, Any] | None
) -> SensorSettings:
    """The sensor settings of a run: the vehicle file's ``sensors`` section, overridden key by
    key by each mapping of ``overrides`` in turn (a suite's ``sensors``, then a case's), all
    in the :data:`SENSOR_KEYS` format."""
    merged = dict(vehicle.sensors)
    for mapping in overrides:
        merged.update(checked_sensor_mapping(mapping))
    return sensor_settings_from_mapping(merged)
