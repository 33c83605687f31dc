"""The deterministic errors of a twin's sensors and their readings (the model of
docs/models/sensor-errors.md, which :mod:`truthsim.twin.replay` and
:mod:`truthsim.twin.calibrate` share): the gyro reads the yaw rate late by the latency plus
its bias; the accelerometer reads the specific force at its position, with the gravity share
of the body's quasi-static roll, late by the latency plus its bias,

    a_y,meas(t) = a_y(t − τ) + x_s ṙ(t − τ) − y_s r²(t − τ) + g sin(φ(t − τ)) + b_a,
    φ = k_φ a_y / g,

and the steer sensor reads gain × δ + offset + k_b max(−a_x, 0) (brake steer,
:func:`truthsim.pipeline.sensors.steer_angle_reading`). The section of a vehicle file that
holds them (:func:`sensors_section`) and the errors a vehicle file gives
(:func:`sensor_errors_of`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd

from truthsim.core import signal_names
from truthsim.errors import ConfigError
from truthsim.pipeline.sensors import delayed, sensor_settings_for
from truthsim.vehicle import GRAVITY, VehicleParameters


@dataclass(frozen=True)
class SensorErrors:
    """The deterministic errors of the twin's sensors (module docstring), SI units.

    gyro_bias [rad/s]; accelerometer_bias [m/s^2]; steer_angle_offset [rad]: the steer sensor
    reads gain × δ + offset; accelerometer_position_x [m]: ahead of the CG; roll_gradient
    [rad per g]: quasi-static body roll per lateral acceleration; latency [s] of the gyro and
    the accelerometer behind the steer and speed channels (negative: ahead of them);
    steer_angle_gain [-]: the steer sensor's gain (1: none; the measured angle over the
    gain is the road-wheel angle, docs/models/sensor-errors.md); accelerometer_position_y
    [m]: left of the CG (reads − y_s r²); steer_angle_braking_offset [rad per m/s^2]: the
    steer reading's shift per m/s² of deceleration (brake steer).
    """

    gyro_bias: float = 0.0
    accelerometer_bias: float = 0.0
    steer_angle_offset: float = 0.0
    accelerometer_position_x: float = 0.0
    roll_gradient: float = 0.0
    latency: float = 0.0
    steer_angle_gain: float = 1.0
    accelerometer_position_y: float = 0.0
    steer_angle_braking_offset: float = 0.0

    def __post_init__(self) -> None:
        for name in self.__dataclass_fields__:
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value)):
                raise ConfigError(f"sensor error {name} = {value!r}: expected a finite number")
        if not self.steer_angle_gain > 0.0:
            raise ConfigError(
                f"sensor error steer_angle_gain = {self.steer_angle_gain!r}: expected a number > 0"
            )


def sensor_readings(
    time: np.ndarray,
    yaw_rate: np.ndarray,
    lateral_acceleration: np.ndarray,
    yaw_acceleration: np.ndarray,
    errors: SensorErrors,
) -> tuple[np.ndarray, np.ndarray]:
    """The gyro's and the accelerometer's deterministic readings [rad/s, m/s^2] (module
    docstring)."""
    roll = errors.roll_gradient * lateral_acceleration / GRAVITY
    specific_force = (
        lateral_acceleration
        + errors.accelerometer_position_x * yaw_acceleration
        + GRAVITY * np.sin(roll)
    )
    if errors.accelerometer_position_y != 0.0:
        specific_force = specific_force - errors.accelerometer_position_y * yaw_rate**2
    gyro = delayed(time, yaw_rate, errors.latency) + errors.gyro_bias
    accelerometer = delayed(time, specific_force, errors.latency) + errors.accelerometer_bias
    return gyro, accelerometer


def twin_readings(truth: pd.DataFrame, errors: SensorErrors) -> tuple[np.ndarray, np.ndarray]:
    """:func:`sensor_readings` of a truth frame."""
    return sensor_readings(
        truth[signal_names.TIME].to_numpy(),
        truth[signal_names.YAW_RATE].to_numpy(),
        truth[signal_names.LATERAL_ACCELERATION].to_numpy(),
        truth[signal_names.YAW_ACCELERATION].to_numpy(),
        errors,
    )


def sensor_errors_of(vehicle: VehicleParameters) -> SensorErrors:
    """The deterministic sensor errors of a vehicle file: its ``sensors`` section
    (:func:`truthsim.pipeline.sensors.sensor_settings_for`: biases, steer offset, lever arm
    x, latencies) and the body roll of its ``two_track`` section
    (:meth:`~truthsim.vehicle.VehicleParameters.roll_gradient`: the roll gradient, or from
    the roll stiffness). The replay's one latency is the
    gyro's behind the steer sensor's (gyro_latency − steer_angle_latency; the accelerometer
    is taken to share the gyro's, as in a calibrated vehicle file)."""
    settings = sensor_settings_for(vehicle)
    per_specific_force = vehicle.roll_gradient()  # rad per m/s^2, or None: no roll
    roll = 0.0 if per_specific_force is None else per_specific_force * GRAVITY  # rad per g
    return SensorErrors(
        gyro_bias=settings.gyro_bias,
        accelerometer_bias=settings.accelerometer_bias,
        steer_angle_offset=settings.steer_angle_offset,
        accelerometer_position_x=settings.accelerometer_position_x,
        roll_gradient=roll,
        latency=settings.gyro_latency - settings.steer_angle_latency,
        steer_angle_gain=settings.steer_angle_gain,
        accelerometer_position_y=settings.accelerometer_position_y,
        steer_angle_braking_offset=settings.steer_angle_braking_offset,
    )


def sensors_section(errors: SensorErrors, noise: dict[str, float]) -> dict[str, float]:
    """A vehicle file's ``sensors`` section (the :data:`truthsim.sensor_settings.SENSOR_KEYS`
    format) for ``errors`` and the white-noise levels ``noise`` (gyro_noise_std_deg_s,
    accelerometer_noise_std_m_s2); a negative latency delays the steer sensor instead."""
    section = {
        **noise,
        "gyro_bias_deg_s": math.degrees(errors.gyro_bias),
        "accelerometer_bias_m_s2": errors.accelerometer_bias,
        "steer_angle_offset_deg": math.degrees(errors.steer_angle_offset),
        "accelerometer_position_x_m": errors.accelerometer_position_x,
        **({"accelerometer_position_y_m": errors.accelerometer_position_y}
           if errors.accelerometer_position_y != 0.0 else {}),
        **({"steer_angle_gain": errors.steer_angle_gain}
           if errors.steer_angle_gain != 1.0 else {}),
        **({"steer_angle_braking_offset_deg_per_m_s2":
            math.degrees(errors.steer_angle_braking_offset)}
           if errors.steer_angle_braking_offset != 0.0 else {}),
        "gyro_latency_s": max(errors.latency, 0.0),
        "accelerometer_latency_s": max(errors.latency, 0.0),
        "steer_angle_latency_s": max(-errors.latency, 0.0),
    }
    return {key: round(float(value), 6) for key, value in section.items()}
