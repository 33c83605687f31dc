"""Models of a calibration's residuals (measured − the twin's reading), for the twin's
sensors and replays: a channel's white noise (:func:`noise_level`), a first-order
Gauss-Markov error (:func:`markov_error_of`), and the unmodelled disturbances that explain
the yaw-rate and lateral-acceleration residuals through the linear single-track — a front
steer disturbance (:func:`steer_disturbance_estimate`) and a body force and moment
(:func:`body_disturbance_estimate`). The sideslip channel is never used.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from truthsim.core.checks import positive
from truthsim.errors import ConfigError
from truthsim.models.two_track import TwoTrackModel
from truthsim.twin.replay import ReplayInputs

#: samples of the centred moving average that separates a channel's noise (21: 0.21 s at 100 Hz)
NOISE_WINDOW = 21
#: [m/s] residual samples at or below this speed are left out of the disturbance estimates
#: (the steady yaw gains divide by the speed)
DISTURBANCE_MIN_SPEED = 5.0


def noise_level(values: np.ndarray, window: int = NOISE_WINDOW) -> float:
    """RMS of ``values`` minus their centred moving average over ``window`` samples (the
    ends, where the window does not fit, left out): a channel's high-frequency noise."""
    values = np.asarray(values, dtype=float)
    if values.size <= window:
        return float(np.std(values))
    smooth = np.convolve(values, np.ones(window) / window, mode="valid")
    half = window // 2
    return float(np.sqrt(np.mean((values[half : values.size - half] - smooth) ** 2)))


def markov_error_of(time: np.ndarray, residual: np.ndarray,
                    window: int = NOISE_WINDOW) -> tuple[float, float]:  # fmt: skip
    """A first-order Gauss-Markov model (σ_m, τ_m [s]) of a calibration residual, measured
    minus the twin's reading (:func:`truthsim.pipeline.sensors.gauss_markov`): the residual's
    centred moving average over ``window`` samples (its white part is the channel's noise,
    :func:`noise_level`) less its mean; σ_m its RMS, τ_m the lag at which its sample
    autocorrelation first falls to 1/e (the Gauss-Markov autocorrelation exp(−|Δt|/τ_m),
    Brown & Hwang, *Introduction to Random Signals and Applied Kalman Filtering*, ch. 2),
    interpolated between samples; the grid's mean interval sets the lag's unit. Non-finite
    residuals are left out."""
    time = np.asarray(time, dtype=float)
    residual = np.asarray(residual, dtype=float)
    keep = np.isfinite(residual)
    residual = residual[keep]
    if residual.size <= window + 2:
        raise ConfigError(
            f"calibrate: {residual.size} finite residual samples are too few for a "
            "coloured sensor error"
        )
    dt = float(np.mean(np.diff(time[keep])))
    smooth = np.convolve(residual, np.ones(window) / window, mode="valid")
    smooth = smooth - smooth.mean()
    std = float(np.sqrt(np.mean(smooth**2)))
    n = smooth.size
    spectrum = np.fft.rfft(smooth, 2 * n)
    autocovariance = np.fft.irfft(spectrum * np.conj(spectrum))[:n] / n
    correlation = autocovariance / autocovariance[0]
    below = np.nonzero(correlation < math.exp(-1.0))[0]
    if below.size == 0:
        return std, n * dt
    k = int(below[0])
    c0, c1 = correlation[k - 1], correlation[k]
    lag = (k - 1) + (c0 - math.exp(-1.0)) / (c0 - c1)
    return std, float(lag * dt)


def steer_disturbance_estimate(
    model: TwoTrackModel, inputs: ReplayInputs, yaw_rate_residual: np.ndarray
) -> tuple[float, float]:
    """σ [rad] and τ [s] of the twin's unmodelled front lateral-force disturbance, as a
    road-wheel angle (:func:`truthsim.twin.replay.steer_disturbance_of`), from the calibration
    span's yaw-rate residual e_r (measured − twin) [rad/s]: each sample turned into the steer
    angle that gives it in steady state, δ_e = e_r / G(u), with the linear single-track yaw
    gain G(u) = u / (L + K u²) and understeer gradient K = M (b / C_f − a / C_r) / L
    (Gillespie, *Fundamentals of Vehicle Dynamics*, eqs. 6-15 and 6-17), C_f, C_r the twin's
    axle cornering stiffness at static load; then :func:`markov_error_of` of δ_e (samples
    below 5 m/s left out)."""
    axles = LinearAxles.of(model)
    speed = np.asarray(inputs.speed, dtype=float)
    moving = speed > DISTURBANCE_MIN_SPEED
    gain = speed / (axles.wheelbase + axles.understeer_gradient * speed**2)
    steer = np.where(moving, yaw_rate_residual / np.where(moving, gain, 1.0), np.nan)
    return markov_error_of(inputs.time, steer)


@dataclass(frozen=True)
class LinearAxles:
    """The twin's linear single-track data for the disturbance estimates: mass M [kg], CG to
    front and rear axle a, b [m], wheelbase L [m], the axles' cornering stiffness at static
    load C_f, C_r [N/rad] (the 7-DOF truth's, :meth:`~truthsim.models.two_track.TwoTrackModel.
    static_cornering_stiffness`) and the understeer gradient K = M (b / C_f − a / C_r) / L
    [s²/m] (Gillespie, *Fundamentals of Vehicle Dynamics*, eq. 6-15)."""

    mass: float
    cg_to_front_axle: float
    cg_to_rear_axle: float
    front: float
    rear: float

    def __post_init__(self) -> None:
        for name in ("mass", "cg_to_front_axle", "cg_to_rear_axle", "front", "rear"):
            object.__setattr__(self, name, positive(name, getattr(self, name), error=ConfigError))

    @classmethod
    def of(cls, model: TwoTrackModel) -> LinearAxles:
        """The linear axles of a 7-DOF model (a calibrated twin's: ``Twin.model()``)."""
        front, rear = model.static_cornering_stiffness()
        vehicle = model.vehicle
        return cls(vehicle.mass, vehicle.cg_to_front_axle, vehicle.cg_to_rear_axle, front, rear)

    @property
    def wheelbase(self) -> float:
        return self.cg_to_front_axle + self.cg_to_rear_axle

    @property
    def understeer_gradient(self) -> float:
        length = self.wheelbase
        return self.mass * (self.cg_to_rear_axle / self.front
                            - self.cg_to_front_axle / self.rear) / length  # fmt: skip


def body_disturbance_series(
    axles: LinearAxles,
    speed: np.ndarray,
    yaw_rate_residual: np.ndarray,
    lateral_acceleration_residual: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """The lateral force F_e [N] at the CG and the yaw moment M_e [N m] per sample that
    explain the residuals (measured − twin) e_r [rad/s] and e_a [m/s²] at the speed u [m/s]
    in the linear single-track with a body disturbance (F_d, M_d):

        M (v̇_y + u r) = F_f + F_r + F_d,    I_z ṙ = a F_f − b F_r + M_d
        F_f = −C_f (v_y + a r) / u,         F_r = −C_r (v_y − b r) / u  (perturbations, δ held)

    * **The moment from the yaw rate, through the steady yaw response.** With F_d = 0 and
      v̇_y = ṙ = 0 the two equations and α_f − α_r = −L r / u give
      r = M_d u (C_f + C_r) / (L C_f C_r (L + K u²)) (K the understeer gradient), so

          M_e = e_r L C_f C_r (L + K u²) / (u (C_f + C_r))

      (a yaw moment's steady yaw gain; with C_f δ at the front axle it is the steer
      disturbance's δ_e = e_r (L + K u²) / u times L C_f C_r / (C_f + C_r)).
    * **The force from the lateral acceleration the yaw rate does not explain.** In steady
      state a_y = u r whatever the disturbance (kinematics), so the a_y residual's share
      u e_r is the yaw residual's, already explained by M_e; the rest is e_a − u e_r = v̇_y,
      the lateral velocity's acceleration, which a side force F_d drives directly
      (M v̇_y = F_d before the tyres respond, their lag M u / (C_f + C_r) ≈ 0.1 s):

          F_e = M (e_a − u e_r)

    From r and a_y alone the split of a slow disturbance into F_d and M_d is not
    identifiable (both give a_y = u r in steady state; they differ in the sideslip, which
    the calibration does not use): this one gives the yaw rate to the moment and to the
    force what the lateral acceleration shows beyond it. NaN at u ≤ 5 m/s."""
    speed = np.asarray(speed, dtype=float)
    moving = speed > DISTURBANCE_MIN_SPEED
    safe_speed = np.where(moving, speed, 1.0)
    length = axles.wheelbase
    moment_per_yaw_rate = (
        length * axles.front * axles.rear * (length + axles.understeer_gradient * speed**2)
        / (safe_speed * (axles.front + axles.rear))
    )  # fmt: skip
    moment = np.where(moving, yaw_rate_residual * moment_per_yaw_rate, np.nan)
    force = np.where(
        moving, axles.mass * (lateral_acceleration_residual - speed * yaw_rate_residual), np.nan
    )
    return force, moment


def body_disturbance_estimate(
    model: TwoTrackModel,
    inputs: ReplayInputs,
    yaw_rate_residual: np.ndarray,
    lateral_acceleration_residual: np.ndarray,
) -> tuple[tuple[float, float], tuple[float, float]]:
    """((σ_F [N], τ_F [s]), (σ_M [N m], τ_M [s])) of the twin's unmodelled body disturbance
    (:func:`truthsim.twin.replay.body_disturbance_of`) from the calibration span's yaw-rate
    and lateral-acceleration residuals (measured − twin reading) [rad/s, m/s²]: the force and
    moment series of :func:`body_disturbance_series` with the twin's linear axles, then
    :func:`markov_error_of` of each (their moving average less its mean; σ its RMS, τ its
    autocorrelation's 1/e lag). The sideslip channel is not used."""
    force, moment = body_disturbance_series(
        LinearAxles.of(model), inputs.speed, yaw_rate_residual, lateral_acceleration_residual
    )
    return markov_error_of(inputs.time, force), markov_error_of(inputs.time, moment)
