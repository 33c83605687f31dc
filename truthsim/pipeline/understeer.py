"""Understeer gradient from a constant-speed ramp steer (ISO 4138, SAE J266).

At constant speed u the steady-state road-wheel angle needed for a lateral acceleration
a_y is (Gillespie, *Fundamentals of Vehicle Dynamics*, eq. 6-15; SAE J266)::

    δ = L / R + K a_y = (L / u² + K) a_y          (R = u² / a_y, the path radius)

so the understeer gradient is the steer-angle gradient less the Ackermann gradient::

    K = dδ / da_y − L / u²        [rad / (m/s²)],   reported also in deg/g

ISO 4138 ("constant speed" method, continuous steer input) measures it with a slow steering
ramp at constant speed. Here the ramp is :class:`maneuvers.RampSteer` driven through the
ordinary simulation loop (without steer noise), and dδ/da_y is the least-squares slope of
the road-wheel angle against the lateral acceleration in the linear range
(``min_lateral_acceleration`` ≤ |a_y| ≤ ``max_lateral_acceleration``, 0.05 g … 0.3 g by
default). A slow ramp lags the steady state by a nearly constant time, which shifts the
line but not its slope. K > 0: understeer, K < 0: oversteer; the linear single-track model
has K = M/L (b/C_F − a/C_R) (Gillespie eq. 6-15), which the method reproduces (tested).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd

from maneuvers import RampSteer
from truthsim.core import signal_names
from truthsim.core.checks import number, positive
from truthsim.errors import ConfigError
from truthsim.models.base import TruthModel
from truthsim.pipeline.simulate import SimulationSettings, simulate
from truthsim.vehicle import GRAVITY

#: rad/(m/s^2) -> deg/g
_DEG_PER_G = math.degrees(1.0) * GRAVITY


@dataclass(frozen=True)
class UndersteerMeasurement:
    """Result of :func:`understeer_gradient`.

    understeer_gradient K [rad/(m/s^2)]; steer_gradient dδ/da_y [rad/(m/s^2)] (road wheel);
    ackermann_gradient L/u² [rad/(m/s^2)]; speed: mean forward speed u over the fit [m/s];
    lateral_acceleration_range: smallest and largest |a_y| used [m/s^2]; samples: number
    of samples fitted; residual_rms: RMS of the fit residual [rad].
    """

    understeer_gradient: float
    steer_gradient: float
    ackermann_gradient: float
    speed: float
    lateral_acceleration_range: tuple[float, float]
    samples: int
    residual_rms: float

    @property
    def understeer_gradient_deg_per_g(self) -> float:
        """K in deg/g (the unit of SAE J266 and the paper)."""
        return self.understeer_gradient * _DEG_PER_G


def understeer_gradient(
    truth: pd.DataFrame,
    wheelbase: float,
    *,
    min_lateral_acceleration: float = 0.05 * GRAVITY,
    max_lateral_acceleration: float = 0.3 * GRAVITY,
) -> UndersteerMeasurement:
    """K = dδ/da_y − L/u² from a constant-speed ramp-steer run (module docstring).

    truth: a simulated (or measured) run with the columns ``steer_angle [rad]`` (road
    wheel), ``lateral_acceleration [m/s^2]`` and ``speed [m/s]``; wheelbase L [m];
    the fit uses the samples with min_lateral_acceleration ≤ |a_y| ≤
    max_lateral_acceleration [m/s^2].
    """
    positive("wheelbase", wheelbase, "m", error=ConfigError)
    if not 0.0 <= min_lateral_acceleration < max_lateral_acceleration:
        raise ConfigError(
            f"lateral-acceleration window [{min_lateral_acceleration!r}, "
            f"{max_lateral_acceleration!r}] m/s^2: expected 0 <= min < max"
        )
    for column in (signal_names.STEER_ANGLE, signal_names.LATERAL_ACCELERATION, signal_names.SPEED):
        if column not in truth.columns:
            raise ConfigError(f"understeer_gradient: the run has no column {column!r}")
    steer = truth[signal_names.STEER_ANGLE].to_numpy(dtype=float)
    lateral_acceleration = truth[signal_names.LATERAL_ACCELERATION].to_numpy(dtype=float)
    speed = truth[signal_names.SPEED].to_numpy(dtype=float)
    magnitude = np.abs(lateral_acceleration)
    window = (magnitude >= min_lateral_acceleration) & (magnitude <= max_lateral_acceleration)
    if np.count_nonzero(window) < 10:
        raise ConfigError(
            f"understeer_gradient: only {np.count_nonzero(window)} samples with |a_y| in "
            f"[{min_lateral_acceleration:.2f}, {max_lateral_acceleration:.2f}] m/s^2 (the run "
            f"reached {magnitude.max():.2f} m/s^2): steer further or longer"
        )
    slope, intercept = np.polyfit(lateral_acceleration[window], steer[window], 1)
    residual = steer[window] - (slope * lateral_acceleration[window] + intercept)
    mean_speed = float(np.mean(speed[window]))
    ackermann = wheelbase / mean_speed**2
    return UndersteerMeasurement(
        understeer_gradient=float(slope - ackermann),
        steer_gradient=float(slope),
        ackermann_gradient=ackermann,
        speed=mean_speed,
        lateral_acceleration_range=(
            float(magnitude[window].min()),
            float(magnitude[window].max()),
        ),
        samples=int(np.count_nonzero(window)),
        residual_rms=float(np.sqrt(np.mean(residual**2))),
    )


#: the slowest ramp used [rad/s at the steering wheel] (ISO 4138 asks for a slow ramp)
MIN_STEERING_RATE = math.radians(5.0)
#: the ramp is set to reach this multiple of the fit's largest |a_y| on the linear model
RAMP_MARGIN = 1.3


def ramp_steering_rate(
    truth_model: TruthModel,
    steering_ratio: float,
    speed: float,
    ramp_time: float,
    max_lateral_acceleration: float,
) -> float:
    """A steering-wheel rate [rad/s] whose ramp reaches :data:`RAMP_MARGIN` × the largest
    fitted |a_y| within ``ramp_time`` [s] at ``speed`` [m/s], by the linear steady state of
    the truth model's reference single-track parameters, δ = (L/u² + K) a_y (Gillespie eq.
    6-15); never below :data:`MIN_STEERING_RATE`. At 80 km/h that is the minimum; at
    40-60 km/h the ramp is steeper, so it still reaches 0.3 g in the same run."""
    parameters = truth_model.observer_parameters()
    a, b = parameters.cg_to_front_axle, parameters.cg_to_rear_axle
    length = parameters.wheelbase
    gradient = (
        parameters.mass
        / length
        * (b / parameters.cornering_stiffness_front - a / parameters.cornering_stiffness_rear)
    )
    road_wheel = (length / speed**2 + gradient) * RAMP_MARGIN * max_lateral_acceleration
    return max(MIN_STEERING_RATE, steering_ratio * road_wheel / ramp_time)


def measure_understeer_gradient(
    truth_model: TruthModel,
    wheelbase: float,
    steering_ratio: float,
    *,
    speed: float = 80.0 / 3.6,
    steering_rate: float | None = None,
    duration: float = 6.0,
    min_lateral_acceleration: float = 0.05 * GRAVITY,
    max_lateral_acceleration: float = 0.3 * GRAVITY,
) -> UndersteerMeasurement:
    """Drive a constant-speed ramp steer on ``truth_model`` and fit K (module docstring).

    speed u [m/s] (at least 10 km/h); steering_rate: steering-wheel angle rate [rad/s], by
    default :func:`ramp_steering_rate` (5 deg/s at 80 km/h: 0.25 deg/s at the road wheel for
    the paper car); duration [s] of the run (the ramp starts after 1 s of straight running).
    No steer noise. Raises ConfigError when the ramp does not reach
    ``max_lateral_acceleration``.
    """
    number("speed", speed, "m/s", error=ConfigError)
    if not speed >= 10.0 / 3.6:
        raise ConfigError(
            f"speed = {3.6 * speed:g} km/h: expected at least 10 km/h for a constant-speed "
            "ramp steer (ISO 4138)"
        )
    positive("duration", duration, "s", error=ConfigError)
    if not duration > 2.0:
        raise ConfigError(f"duration = {duration!r} s: expected more than 2 s (1 s straight first)")
    start_time = 1.0
    if steering_rate is None:
        steering_rate = ramp_steering_rate(
            truth_model, steering_ratio, speed, duration - start_time, max_lateral_acceleration
        )
    positive("steering_rate", steering_rate, "rad/s", error=ConfigError)
    maneuver = RampSteer(speed=speed, rate=steering_rate, duration=duration, start_time=start_time)
    truth = simulate(truth_model, maneuver, steering_ratio, SimulationSettings(steer_noise_std=0.0))
    reached = float(np.max(np.abs(truth[signal_names.LATERAL_ACCELERATION])))
    if reached < max_lateral_acceleration:
        raise ConfigError(
            f"understeer: the ramp ({math.degrees(steering_rate):.1f} deg/s at the steering "
            f"wheel for {duration - start_time:g} s at {3.6 * speed:.0f} km/h) reached |a_y| = "
            f"{reached / GRAVITY:.2f} g, less than the {max_lateral_acceleration / GRAVITY:.2f} g "
            "the fit needs: raise the steering rate or the duration"
        )
    return understeer_gradient(
        truth,
        wheelbase,
        min_lateral_acceleration=min_lateral_acceleration,
        max_lateral_acceleration=max_lateral_acceleration,
    )
