"""The error model of the virtual sensors: a frozen type and its mapping keys.

The settings are read from a suite's (or a case's) ``sensors`` mapping, from a vehicle file's
``sensors:`` section and from ``truthsim simulate --sensor KEY=VALUE``, all in the key format
of :data:`SENSOR_KEYS` (degrees at the edge, SI inside). What each error does to a signal,
with its equation, is in :mod:`truthsim.pipeline.sensors` (which applies them) and on the
docs page ``docs/models/sensor-errors.md``. This module is a foundation (it imports nothing
of the simulator) so that a vehicle file's section is checked when the file is loaded.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, fields
from typing import Any

from truthsim.core.checks import near_miss, non_negative, number
from truthsim.errors import ConfigError


@dataclass(frozen=True)
class SensorSettings:
    """Sensor noise and errors, SI units; every field but the two noise levels defaults to 0
    (off).

    White noise and constant bias: gyro_noise_std [rad/s], accelerometer_noise_std [m/s^2],
    gyro_bias [rad/s], accelerometer_bias [m/s^2], steer_angle_noise_std [rad] (road-wheel
    angle sensor), speed_noise_std [m/s].

    steer_angle_offset [rad]: the steer sensor reads δ + offset.
    accelerometer_position_x, accelerometer_position_y [m]: the accelerometer's position
    relative to the CG in body axes (x forward, y left); it reads a_y + x_s ṙ − y_s r².
    gyro_latency, accelerometer_latency, steer_angle_latency, speed_latency [s]: the channel
    at time t reads its signal at t − latency.
    gyro_bias_random_walk [rad/s/√s], accelerometer_bias_random_walk [m/s^2/√s]: the bias is
    the constant plus a Wiener process of that density (variance σ² t at time t).
    sideslip_reference_bias [rad], sideslip_reference_noise_std [rad]: an INS-like error on
    the sideslip the observers are scored against (the true sideslip stays in the truth).
    steer_angle_gain [-] (default 1: none): the steer sensor reads gain × δ + offset (a
    steering ratio that differs from the one the angle was converted with).
    steer_angle_braking_offset [rad per m/s^2]: the steer reading shifts by this much per
    m/s² of the car's deceleration, max(−a_x, 0) (brake steer: under braking the road
    wheels point elsewhere than the steering system reads).
    gyro_error_markov_std [rad/s], gyro_error_markov_time [s], accelerometer_error_markov_std
    [m/s^2], accelerometer_error_markov_time [s]: a coloured error on the channel, a
    stationary first-order Gauss-Markov process of that standard deviation and correlation
    time (autocorrelation σ² exp(−|Δt|/τ); :func:`truthsim.pipeline.sensors.gauss_markov`).
    """

    gyro_noise_std: float = math.radians(1.0)
    accelerometer_noise_std: float = 0.5
    gyro_bias: float = 0.0
    accelerometer_bias: float = 0.0
    steer_angle_noise_std: float = 0.0
    speed_noise_std: float = 0.0
    steer_angle_offset: float = 0.0
    accelerometer_position_x: float = 0.0
    accelerometer_position_y: float = 0.0
    gyro_latency: float = 0.0
    accelerometer_latency: float = 0.0
    steer_angle_latency: float = 0.0
    speed_latency: float = 0.0
    gyro_bias_random_walk: float = 0.0
    accelerometer_bias_random_walk: float = 0.0
    sideslip_reference_bias: float = 0.0
    sideslip_reference_noise_std: float = 0.0
    steer_angle_gain: float = 1.0
    gyro_error_markov_std: float = 0.0
    gyro_error_markov_time: float = 0.0
    accelerometer_error_markov_std: float = 0.0
    accelerometer_error_markov_time: float = 0.0
    steer_angle_braking_offset: float = 0.0

    def __post_init__(self) -> None:
        for f in fields(self):
            name = f.name
            value = getattr(self, name)
            if name.endswith(NON_NEGATIVE_SUFFIXES):
                non_negative(f"sensors.{name}", value, error=ConfigError)
            else:
                number(f"sensors.{name}", value, error=ConfigError)
        if not self.steer_angle_gain > 0.0:
            raise ConfigError(
                f"sensors.steer_angle_gain = {self.steer_angle_gain!r}: expected a number > 0"
            )
        for channel in ("gyro", "accelerometer"):
            std = getattr(self, f"{channel}_error_markov_std")
            time = getattr(self, f"{channel}_error_markov_time")
            if std > 0.0 and not time > 0.0:
                raise ConfigError(
                    f"sensors.{channel}_error_markov_time = {time!r}: expected a correlation "
                    f"time > 0 s with {channel}_error_markov_std > 0"
                )


#: fields (by the end of their name) that must not be negative
NON_NEGATIVE_SUFFIXES = ("_std", "_latency", "_random_walk", "_markov_time")


def _identity(value: float) -> float:
    return float(value)


#: mapping key -> (SensorSettings field, conversion to SI); the keys name their unit
SENSOR_KEYS: dict[str, tuple[str, Callable[[float], float]]] = {
    "gyro_noise_std_deg_s": ("gyro_noise_std", math.radians),
    "accelerometer_noise_std_m_s2": ("accelerometer_noise_std", _identity),
    "gyro_bias_deg_s": ("gyro_bias", math.radians),
    "accelerometer_bias_m_s2": ("accelerometer_bias", _identity),
    "steer_angle_noise_std_deg": ("steer_angle_noise_std", math.radians),
    "speed_noise_std_m_s": ("speed_noise_std", _identity),
    "steer_angle_offset_deg": ("steer_angle_offset", math.radians),
    "accelerometer_position_x_m": ("accelerometer_position_x", _identity),
    "accelerometer_position_y_m": ("accelerometer_position_y", _identity),
    "gyro_latency_s": ("gyro_latency", _identity),
    "accelerometer_latency_s": ("accelerometer_latency", _identity),
    "steer_angle_latency_s": ("steer_angle_latency", _identity),
    "speed_latency_s": ("speed_latency", _identity),
    "gyro_bias_random_walk_deg_s_per_sqrt_s": ("gyro_bias_random_walk", math.radians),
    "accelerometer_bias_random_walk_m_s2_per_sqrt_s": (
        "accelerometer_bias_random_walk",
        _identity,
    ),
    "sideslip_reference_bias_deg": ("sideslip_reference_bias", math.radians),
    "sideslip_reference_noise_std_deg": ("sideslip_reference_noise_std", math.radians),
    "steer_angle_gain": ("steer_angle_gain", _identity),
    "gyro_error_markov_std_deg_s": ("gyro_error_markov_std", math.radians),
    "gyro_error_markov_time_s": ("gyro_error_markov_time", _identity),
    "accelerometer_error_markov_std_m_s2": ("accelerometer_error_markov_std", _identity),
    "accelerometer_error_markov_time_s": ("accelerometer_error_markov_time", _identity),
    "steer_angle_braking_offset_deg_per_m_s2": ("steer_angle_braking_offset", math.radians),
}


def checked_sensor_mapping(data: Any, where: str = "sensors") -> dict[str, float]:
    """``data`` (None: empty) as a mapping of :data:`SENSOR_KEYS` keys to finite numbers;
    ConfigError naming ``where`` and the key for anything else (near misses suggested). The
    values are checked as :class:`SensorSettings` checks them (no negative noise level,
    latency or random walk)."""
    if data is None:
        return {}
    if not isinstance(data, Mapping):
        raise ConfigError(
            f"{where} must be a mapping of sensor keys to numbers, got {type(data).__name__}"
        )
    checked: dict[str, float] = {}
    for key, value in data.items():
        if key not in SENSOR_KEYS:
            raise ConfigError(
                f"unknown key {where}.{key}{near_miss(str(key), SENSOR_KEYS)}; "
                f"expected: {', '.join(SENSOR_KEYS)}"
            )
        value = number(f"{where}.{key}", value, error=ConfigError)
        name, _ = SENSOR_KEYS[key]
        if name.endswith(NON_NEGATIVE_SUFFIXES) and value < 0:
            raise ConfigError(f"{where}.{key} = {value!r}: expected a number >= 0")
        checked[str(key)] = float(value)
    return checked


def sensor_settings_from_mapping(data: Mapping[str, Any] | None) -> SensorSettings:
    """Sensor settings from a mapping in the :data:`SENSOR_KEYS` format (degree keys at the
    edge); keys not given keep the :class:`SensorSettings` defaults."""
    values: dict[str, float] = {}
    for key, value in checked_sensor_mapping(data).items():
        name, convert = SENSOR_KEYS[key]
        values[name] = convert(value)
    return SensorSettings(**values)
