"""Calibrate the 7-DOF twin to a real car's log: bounded least squares on r and a_y only.

The named parameters (:data:`PARAMETERS`) are fitted by ``scipy.optimize.least_squares``
(trust-region reflective, bounded; ``loss`` one of scipy's, e.g. ``soft_l1`` for a robust fit)
to the residuals of the measured yaw rate and lateral acceleration — never to the sideslip
channel, which stays the validation truth:

    e = [ (r_twin − r_meas) / σ_r ,  (a_y,twin − a_y,meas) / σ_a ]   over the span's samples

with σ_r = 1 deg/s and σ_a = 0.5 m/s² (the default sensor noise levels: they make the two
signals' residuals comparable). Weighting each channel by its own measured noise instead
(:func:`noise_level`: 0.46 deg/s and 1.06 m/s² on the real log) was tried on the real log and
predicted the unseen half no better (docs/guide/twin.md). The twin's readings are those
of :mod:`truthsim.twin.replay`
(latency, lever arm, roll's gravity share, biases). Each parameter set is one open-loop
replay of the span, integrated here by the compiled fixed-step RK4 path
(:func:`truthsim.models.two_track_kernel.integrate_held_controls`, 4 steps per 10 ms) rather
than the adaptive solver (the final fit is checked by the adaptive replay). The Jacobian is a
forward difference; the gyro's and the accelerometer's parameters need no new truth run
(only their readings change), so a Jacobian costs one truth run per vehicle parameter and
per steer sensor parameter (:data:`STEER_INPUTS`: they change what the truth is steered
with).

Uncertainty: the covariance s² (JᵀJ)⁻¹ at the solution, s² = Σe² / (m − p) (the
Gauss-Newton approximation; e.g. Seber & Wild, *Nonlinear Regression*, §2.1). The
residuals are correlated in time (the drive's own errors last seconds), so these standard
errors are lower bounds; the correlation matrix says which parameters trade off.

The calibrated vehicle file (:func:`truthsim.twin.calibration_files.vehicle_yaml`) carries
the fitted sensor errors in its ``sensors`` section, with white-noise levels equal to the
measured channels' own noise on the calibration span (:func:`noise_level`), so that the
twin's virtual sensors are as noisy as the real car's.

With ``stiffness_from_vehicle`` (``--stiffness-from-vehicle``) the tyres' cornering stiffness
is not fitted but set from the vehicle file's axle stiffness
(:func:`stiffness_scales_from_vehicle`): the residuals of r and a_y fix the understeer
gradient, the difference of the axle slips, far better than their common level, which sets β
(docs/guide/twin.md, the diagnosis).

A fit that did not converge, or has a parameter at (within 0.1 % of the range from) a bound,
is refused with an error naming it.
"""

from __future__ import annotations

import dataclasses
import math
import time as clock
from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy.optimize import least_squares

from truthsim.core.checks import near_miss, number
from truthsim.errors import ConfigError
from truthsim.models.two_track_kernel import TwoTrackKernel, integrate_held_controls
from truthsim.twin.replay import ReplayInputs, initial_state, replay_controls, twin_model
from truthsim.twin.residual_models import (
    body_disturbance_estimate,
    markov_error_of,
    noise_level,
    steer_disturbance_estimate,
)
from truthsim.twin.sensor_errors import SensorErrors, sensor_errors_of, sensor_readings
from truthsim.vehicle import VehicleParameters
from tyres.magic_formula import MagicFormulaTyre

#: residual scales: yaw rate [rad/s] and lateral acceleration [m/s^2]
YAW_RATE_SCALE = math.radians(1.0)
LATERAL_ACCELERATION_SCALE = 0.5
#: the sensor parameters that change what the truth is steered with (a new truth run each)
STEER_INPUTS = (
    "steer_angle_offset_deg",
    "steer_angle_gain",
    "steer_angle_braking_offset_deg_per_m_s2",
)
#: RK4 steps per sample interval in the calibration's truth runs
SUBSTEPS = 4


@dataclass(frozen=True)
class Parameter:
    """A fittable parameter: name (as in ``--fit``), unit, where it lives (``vehicle``,
    ``two_track``, ``tyre`` or ``sensor``), its field there, bounds (low, high) in the
    parameter's unit, the factor from that unit to SI, and a description."""

    name: str
    unit: str
    home: str
    field: str
    bounds: tuple[float, float]
    to_si: float
    description: str


PARAMETERS: dict[str, Parameter] = {
    p.name: p
    for p in (
        Parameter("cornering_stiffness_scale_front", "-", "tyre", "front.LKY", (0.2, 4.0), 1.0,
                  "λKyα of the front tyres (Magic Formula LKY)"),
        Parameter("cornering_stiffness_scale_rear", "-", "tyre", "rear.LKY", (0.2, 4.0), 1.0,
                  "λKyα of the rear tyres (LKY)"),
        Parameter("cornering_stiffness_scale", "-", "tyre", "both.LKY", (0.2, 4.0), 1.0,
                  "λKyα of all four tyres (LKY; keeps the tyre files' front/rear ratio)"),
        Parameter("cornering_stiffness_factor_front", "-", "tyre_factor", "front.LKY",
                  (0.5, 2.0), 1.0, "front axle's cornering stiffness over the vehicle file's "
                  "cornering_stiffness_front (with --stiffness-from-vehicle; 1 = published)"),
        Parameter("cornering_stiffness_factor_rear", "-", "tyre_factor", "rear.LKY",
                  (0.5, 2.0), 1.0, "rear axle's cornering stiffness over the vehicle file's "
                  "cornering_stiffness_rear (with --stiffness-from-vehicle; 1 = published)"),
        Parameter("friction_scale", "-", "tyre", "both.LMUY", (0.4, 2.5), 1.0,
                  "λμy (= λμx) of all four tyres"),
        Parameter("friction_scale_front", "-", "tyre", "front.LMUY", (0.4, 2.5), 1.0,
                  "λμy of the front tyres (LMUY; LMUX set equal: one grip level)"),
        Parameter("friction_scale_rear", "-", "tyre", "rear.LMUY", (0.4, 2.5), 1.0,
                  "λμy of the rear tyres (LMUY; LMUX set equal)"),
        Parameter("longitudinal_stiffness_scale", "-", "tyre", "both.LKX", (0.2, 4.0), 1.0,
                  "λKxκ of all four tyres (Magic Formula LKX: the longitudinal slip stiffness)"),
        Parameter("longitudinal_stiffness_scale_front", "-", "tyre", "front.LKX", (0.2, 4.0),
                  1.0, "λKxκ of the front tyres (LKX)"),
        Parameter("longitudinal_stiffness_scale_rear", "-", "tyre", "rear.LKX", (0.2, 4.0), 1.0,
                  "λKxκ of the rear tyres (LKX)"),
        Parameter("yaw_inertia", "kg m^2", "two_track", "yaw_inertia", (300.0, 5000.0), 1.0,
                  "the truth's yaw inertia I_z (two_track.yaw_inertia; the observers keep the "
                  "vehicle's)"),
        Parameter("cg_height", "m", "two_track", "cg_height", (0.15, 0.8), 1.0,
                  "CG height h"),
        Parameter("roll_stiffness_front_share", "-", "two_track", "roll_stiffness_front_share",
                  (0.15, 0.85), 1.0, "front share of the roll stiffness"),
        Parameter("downforce_area", "m^2", "two_track", "downforce_area", (0.0, 8.0), 1.0,
                  "aerodynamic downforce area C_z A (F_z,aero = ½ ρ C_z A v_x²)"),
        Parameter("downforce_front_share", "-", "two_track", "downforce_front_share",
                  (0.05, 0.95), 1.0, "front axle's share of the downforce"),
        Parameter("steer_angle_offset_deg", "deg", "sensor", "steer_angle_offset", (-3.0, 3.0),
                  math.pi / 180.0, "steer sensor offset (reads δ + offset)"),
        Parameter("steer_angle_gain", "-", "sensor", "steer_angle_gain", (0.5, 2.0), 1.0,
                  "steer sensor gain (reads gain × δ + offset)"),
        Parameter("steer_angle_braking_offset_deg_per_m_s2", "deg/(m/s^2)", "sensor",
                  "steer_angle_braking_offset", (-0.3, 0.3), math.pi / 180.0,
                  "steer reading's shift per m/s² of deceleration (brake steer)"),
        Parameter("roll_gradient_deg_per_g", "deg/g", "sensor", "roll_gradient", (-3.0, 8.0),
                  math.pi / 180.0, "body roll gradient (gravity share in a_y)"),
        Parameter("gyro_bias_deg_s", "deg/s", "sensor", "gyro_bias", (-5.0, 5.0),
                  math.pi / 180.0, "gyro bias"),
        Parameter("accelerometer_bias_m_s2", "m/s^2", "sensor", "accelerometer_bias",
                  (-3.0, 3.0), 1.0, "accelerometer bias"),
        Parameter("accelerometer_position_x_m", "m", "sensor", "accelerometer_position_x",
                  (-3.0, 3.0), 1.0, "accelerometer ahead of the CG (lever arm x_s)"),
        Parameter("latency_s", "s", "sensor", "latency", (-0.2, 0.3), 1.0,
                  "latency of gyro and accelerometer behind the steer and speed channels"),
    )
}  # fmt: skip


def parse_fit_names(text: str | list[str] | tuple[str, ...]) -> tuple[str, ...]:
    """``--fit a,b,c`` as names; ConfigError for an unknown one (with a suggestion) or a
    repeated one."""
    names = [n.strip() for n in text.split(",")] if isinstance(text, str) else list(text)
    names = [n for n in names if n]
    if not names:
        raise ConfigError(f"--fit: no parameter named; known: {', '.join(PARAMETERS)}")
    for name in names:
        if name not in PARAMETERS:
            raise ConfigError(
                f"--fit {name}: unknown parameter{near_miss(name, PARAMETERS)}; known: "
                f"{', '.join(PARAMETERS)}"
            )
    repeated = sorted({n for n in names if names.count(n) > 1})
    if repeated:
        raise ConfigError(f"--fit: {repeated[0]} named twice")
    return tuple(names)


class Twin:
    """A vehicle and its sensor errors as a point in parameter space (the fit's model)."""

    def __init__(self, vehicle: VehicleParameters, errors: SensorErrors) -> None:
        data = vehicle.require_two_track()
        self.vehicle = vehicle
        self.errors = errors
        self.tyre_front = MagicFormulaTyre.from_tir(data.tyre_front)
        self.tyre_rear = MagicFormulaTyre.from_tir(data.tyre_rear)
        #: λKyα (LKY) front, rear that a cornering_stiffness_factor_* of 1 means: the tyre
        #: files' own, or the vehicle's axle stiffness (:meth:`anchored_to_vehicle`)
        self.stiffness_reference = (
            float(self.tyre_front.coefficients.LKY),
            float(self.tyre_rear.coefficients.LKY),
        )

    def anchored_to_vehicle(self) -> Twin:
        """A copy whose tyres' λKyα give the vehicle file's axle cornering stiffness at static
        load (:func:`stiffness_scales_from_vehicle`), which is then the reference of the
        cornering_stiffness_factor_* parameters: λKyα = factor × λKyα,vehicle, so the axle's
        static stiffness is factor × cornering_stiffness_front / _rear (Kyα is linear in LKY)."""
        scales = stiffness_scales_from_vehicle(self)
        other = self.with_values(
            {"cornering_stiffness_scale_front": scales[0],
             "cornering_stiffness_scale_rear": scales[1]}
        )  # fmt: skip
        other.stiffness_reference = scales
        return other

    def value(self, name: str) -> float:
        """The current value of a parameter, in its unit."""
        p = PARAMETERS[name]
        if p.home == "tyre":
            axle, _, key = p.field.partition(".")
            tyre = self.tyre_rear if axle == "rear" else self.tyre_front
            return float(getattr(tyre.coefficients, key))
        if p.home == "tyre_factor":
            axle, _, key = p.field.partition(".")
            tyre = self.tyre_rear if axle == "rear" else self.tyre_front
            reference = self.stiffness_reference[1 if axle == "rear" else 0]
            return float(getattr(tyre.coefficients, key)) / reference
        if p.home == "vehicle":
            return float(getattr(self.vehicle, p.field))
        if p.home == "two_track":
            value = getattr(self.vehicle.two_track, p.field)
            # an optional truth value (two_track.yaw_inertia) falls back to the vehicle's
            return float(getattr(self.vehicle, p.field) if value is None else value)
        return float(getattr(self.errors, p.field)) / p.to_si

    def with_values(self, values: dict[str, float]) -> Twin:
        """A copy with the named parameters set (each in its unit)."""
        other = Twin.__new__(Twin)
        vehicle, errors = self.vehicle, self.errors
        front, rear = self.tyre_front, self.tyre_rear
        for name, value in values.items():
            p = PARAMETERS[name]
            value = float(value)
            if p.home == "tyre":
                axle, _, key = p.field.partition(".")
                if axle in ("front", "both"):
                    front = _scaled(front, key, value)
                if axle in ("rear", "both"):
                    rear = _scaled(rear, key, value)
            elif p.home == "tyre_factor":
                axle, _, key = p.field.partition(".")
                if axle == "front":
                    front = _scaled(front, key, value * self.stiffness_reference[0])
                else:
                    rear = _scaled(rear, key, value * self.stiffness_reference[1])
            elif p.home == "vehicle":
                vehicle = dataclasses.replace(vehicle, **{p.field: value})
            elif p.home == "two_track":
                two_track = dataclasses.replace(vehicle.two_track, **{p.field: value})
                vehicle = dataclasses.replace(vehicle, two_track=two_track)
            else:
                errors = dataclasses.replace(errors, **{p.field: value * p.to_si})
        other.vehicle, other.errors, other.tyre_front, other.tyre_rear = (
            vehicle, errors, front, rear)  # fmt: skip
        other.stiffness_reference = self.stiffness_reference
        return other

    def model(self):
        return twin_model(self.vehicle, tyre_front=self.tyre_front, tyre_rear=self.tyre_rear)


def _scaled(tyre: MagicFormulaTyre, key: str, value: float) -> MagicFormulaTyre:
    """The tyre with its scaling factor ``key`` set to ``value``; LMUY sets LMUX too (the
    tyre's grip, Pacejka §4.3.2: the road's λμ acts on both)."""
    changes = {key: value, "LMUX": value} if key == "LMUY" else {key: value}
    coefficients = dataclasses.replace(tyre.coefficients, **changes)
    return MagicFormulaTyre(coefficients, combined_slip=tyre.combined_slip, mirrored=tyre.mirrored)


def fast_truth(twin: Twin, inputs: ReplayInputs) -> dict[str, np.ndarray]:
    """Yaw rate, a_y, ṙ and β of one open-loop replay by the fixed-step path (module
    docstring); NaN after a non-finite state."""
    model = twin.model()
    kernel = TwoTrackKernel.of(model)
    steer, difference, target = replay_controls(model, inputs, twin.errors)
    state = initial_state(model, inputs)
    states, rates = integrate_held_controls(
        state, steer, difference, target, inputs.sample_interval, SUBSTEPS,
        kernel.vehicle, kernel.tyre_front, kernel.tyre_rear,
    )  # fmt: skip
    vx, vy, r = states[:, 0], states[:, 1], states[:, 2]
    return {
        "yaw_rate": r,
        "lateral_acceleration": rates[:, 1] + vx * r,
        "yaw_acceleration": rates[:, 2],
        "sideslip": np.arctan2(vy, vx),
    }


@dataclass(frozen=True)
class CalibrationResult:
    """A fit: the names, values and standard errors (each in its parameter's unit), the
    correlation matrix, the calibrated vehicle and sensor errors, the fit statistics on the
    calibration span (``fit``) and on the validation span (``validation``, or None), the
    number of truth runs, the wall time [s] and scipy's message."""

    names: tuple[str, ...]
    values: np.ndarray
    standard_errors: np.ndarray
    correlation: np.ndarray
    initial: np.ndarray
    vehicle: VehicleParameters
    errors: SensorErrors
    twin: Twin
    fit: dict[str, float]
    validation: dict[str, float] | None
    truth_runs: int
    seconds: float
    message: str
    noise: tuple[float, float] = (math.nan, math.nan)
    #: λKyα front, rear set from the vehicle's axle stiffness (stiffness_from_vehicle), or None
    stiffness_scales: tuple[float, float] | None = None
    #: the twin's coloured sensor errors estimated from the residuals (coloured_sensor_error;
    #: SENSOR_KEYS format: gyro_/accelerometer_error_markov_std_*, _time_s), or None
    coloured_errors: dict[str, float] | None = None

    def table(self) -> pd.DataFrame:
        return pd.DataFrame(
            {
                "parameter": self.names,
                "unit": [PARAMETERS[n].unit for n in self.names],
                "initial": self.initial,
                "value": self.values,
                "standard_error": self.standard_errors,
            }
        )


def span_statistics(twin: Twin, inputs: ReplayInputs) -> dict[str, float]:
    """RMSE of r [deg/s], a_y [m/s^2] and β [deg] (when the log has the sideslip) of an
    open-loop replay of ``inputs`` (fixed-step path)."""
    truth = fast_truth(twin, inputs)
    gyro, accelerometer = sensor_readings(
        inputs.time, truth["yaw_rate"], truth["lateral_acceleration"], truth["yaw_acceleration"],
        twin.errors,
    )  # fmt: skip
    out = {
        "yaw_rate_rmse_deg_s": _rmse(np.degrees(gyro - inputs.yaw_rate)),
        "lateral_acceleration_rmse_m_s2": _rmse(accelerometer - inputs.lateral_acceleration),
    }
    if inputs.sideslip is not None:
        out["sideslip_rmse_deg"] = _rmse(np.degrees(truth["sideslip"] - inputs.sideslip))
    return out


def _rmse(error: np.ndarray) -> float:
    return float(np.sqrt(np.nanmean(error**2))) if np.any(np.isfinite(error)) else math.nan


def calibrate(
    vehicle: VehicleParameters,
    inputs: ReplayInputs,
    names: tuple[str, ...],
    *,
    validation: ReplayInputs | None = None,
    loss: str = "linear",
    max_truth_runs: int = 400,
    start: dict[str, float] | None = None,
    stiffness_from_vehicle: bool = False,
    coloured_sensor_error: bool = False,
    steer_disturbance: bool = False,
    body_disturbance: bool = False,
) -> CalibrationResult:
    """Fit ``names`` to the measured r and a_y of ``inputs`` (module docstring); ``start``:
    initial values of some of them (each in its unit) instead of the vehicle's;
    ``stiffness_from_vehicle``: the tyres' λKyα set first so that each axle's cornering
    stiffness at static load is the vehicle file's (:func:`stiffness_scales_from_vehicle`),
    and not fitted (a cornering_stiffness_factor_* then fits an axle's stiffness relative to
    the vehicle's); ``coloured_sensor_error``: the residuals at the solution give the twin's
    sensors a Gauss-Markov error per channel (:func:`markov_error_of`);
    ``steer_disturbance``: the yaw-rate residual at the solution gives the twin an unmodelled
    front lateral-force disturbance for its replays (:func:`steer_disturbance_estimate`);
    ``body_disturbance``: the yaw-rate and a_y residuals at the solution give it an
    unmodelled lateral force and yaw moment in the body equations
    (:func:`body_disturbance_estimate`)."""
    started = clock.perf_counter()
    if vehicle.two_track is None:
        raise ConfigError(
            f"vehicle {vehicle.name!r} has no 'two_track' section: the fit of {', '.join(names)} "
            "needs the 7-DOF truth's data (cg_height, track widths, wheel radius and inertia, "
            "roll split, tyre files)"
        )
    names = parse_fit_names(list(names))
    base = Twin(vehicle, sensor_errors_of(vehicle))
    anchored = None
    factors = [n for n in names if PARAMETERS[n].home == "tyre_factor"]
    if stiffness_from_vehicle:
        stiffness = [n for n in names if n.startswith("cornering_stiffness_scale")]
        if stiffness:
            axle = stiffness[0].removeprefix("cornering_stiffness_scale")
            raise ConfigError(
                f"--fit {stiffness[0]} with --stiffness-from-vehicle: the tyres' cornering "
                "stiffness is then the vehicle file's; fit it relative to that with "
                f"cornering_stiffness_factor{axle or '_front,cornering_stiffness_factor_rear'}"
            )
        base = base.anchored_to_vehicle()
        anchored = base.stiffness_reference
    elif factors:
        raise ConfigError(
            f"--fit {factors[0]}: a factor on the vehicle file's axle cornering stiffness "
            "needs --stiffness-from-vehicle (without it, fit cornering_stiffness_scale_front"
            "/_rear, the tyres' λKyα)"
        )
    start = dict(start or {})
    for name, value in start.items():
        if name not in names:
            raise ConfigError(f"--start {name}: not among the fitted parameters (--fit)")
        start[name] = number(f"--start {name}", value, PARAMETERS[name].unit, error=ConfigError)
    initial = np.array([start.get(n, base.value(n)) for n in names], dtype=float)
    low = np.array([PARAMETERS[n].bounds[0] for n in names])
    high = np.array([PARAMETERS[n].bounds[1] for n in names])
    for name, value, lo, hi in zip(names, initial, low, high, strict=True):
        bounds = f"{lo:g}..{hi:g} {PARAMETERS[name].unit}"
        if name in start and not lo < value < hi:
            raise ConfigError(f"--start {name}={value:g}: outside the fit's bounds {bounds}; "
                              "expected a start value inside them")  # fmt: skip
        if not lo < value < hi:
            raise ConfigError(
                f"--fit {name}: the vehicle's value {value:g} is outside the fit's bounds "
                f"{bounds}; give a start value inside them with --start {name}=VALUE"
            )
    truth_names = [n for n in names if PARAMETERS[n].home != "sensor" or n in STEER_INPUTS]
    yaw_rate_scale, lateral_acceleration_scale = YAW_RATE_SCALE, LATERAL_ACCELERATION_SCALE
    runs = [0]
    cache: dict[tuple, dict[str, np.ndarray]] = {}

    def truth_of(x: np.ndarray) -> tuple[Twin, dict[str, np.ndarray]]:
        twin = base.with_values(dict(zip(names, x, strict=True)))
        key = tuple(float(v) for n, v in zip(names, x, strict=True) if n in truth_names)
        if key not in cache:
            if runs[0] >= max_truth_runs:
                raise ConfigError(
                    f"calibrate: {max_truth_runs} truth runs without convergence; fit fewer "
                    "parameters or a shorter span"
                )
            runs[0] += 1
            if len(cache) > 64:
                cache.clear()
            cache[key] = fast_truth(twin, inputs)
        return twin, cache[key]

    def residuals(x: np.ndarray) -> np.ndarray:
        twin, truth = truth_of(x)
        gyro, accelerometer = sensor_readings(
            inputs.time, truth["yaw_rate"], truth["lateral_acceleration"],
            truth["yaw_acceleration"], twin.errors,
        )  # fmt: skip
        e = np.concatenate(
            [
                (gyro - inputs.yaw_rate) / yaw_rate_scale,
                (accelerometer - inputs.lateral_acceleration) / lateral_acceleration_scale,
            ]
        )
        return np.where(np.isfinite(e), e, 1e3)

    def jacobian(x: np.ndarray) -> np.ndarray:
        e0 = residuals(x)
        columns = []
        for i in range(x.size):
            step = 1e-4 * max(abs(x[i]), 0.05 * (high[i] - low[i]))
            if x[i] + step > high[i]:
                step = -step
            shifted = x.copy()
            shifted[i] += step
            columns.append((residuals(shifted) - e0) / step)
        return np.column_stack(columns)

    solution = least_squares(
        residuals, initial, jac=jacobian, bounds=(low, high), loss=loss, x_scale="jac",
        xtol=1e-6, ftol=1e-6, gtol=1e-8, max_nfev=60,
    )  # fmt: skip
    if solution.status <= 0:
        raise ConfigError(f"calibrate: the fit did not converge: {solution.message}")
    at_bound = [
        (n, v) for n, v, lo, hi in zip(names, solution.x, low, high, strict=True)
        if min(v - lo, hi - v) < 1e-3 * (hi - lo)
    ]  # fmt: skip
    if at_bound:
        name, value = at_bound[0]
        lo, hi = PARAMETERS[name].bounds
        raise ConfigError(
            f"calibrate: {name} = {value:g} {PARAMETERS[name].unit} sits at its bound "
            f"({lo:g}..{hi:g}): the data push it out of the range a car has; fit without it "
            "or check the log's channels"
        )
    jac = jacobian(solution.x)
    e = residuals(solution.x)
    dof = max(e.size - solution.x.size, 1)
    variance = float(np.sum(e**2)) / dof
    covariance = variance * np.linalg.pinv(jac.T @ jac)
    standard_errors = np.sqrt(np.clip(np.diag(covariance), 0.0, None))
    scale = np.where(standard_errors > 0.0, standard_errors, 1.0)
    correlation = covariance / np.outer(scale, scale)
    twin = base.with_values(dict(zip(names, solution.x, strict=True)))
    coloured = None
    _, truth = truth_of(solution.x)
    gyro, accelerometer = sensor_readings(
        inputs.time, truth["yaw_rate"], truth["lateral_acceleration"],
        truth["yaw_acceleration"], twin.errors,
    )  # fmt: skip
    if steer_disturbance:
        disturbance = steer_disturbance_estimate(twin.model(), inputs, inputs.yaw_rate - gyro)
        two_track = dataclasses.replace(
            twin.vehicle.two_track,
            replay_steer_disturbance_std_deg=math.degrees(disturbance[0]),
            replay_steer_disturbance_time_s=disturbance[1],
        )
        twin.vehicle = dataclasses.replace(twin.vehicle, two_track=two_track)
    if body_disturbance:
        (force_std, force_time), (moment_std, moment_time) = body_disturbance_estimate(
            twin.model(), inputs, inputs.yaw_rate - gyro,
            inputs.lateral_acceleration - accelerometer,
        )
        two_track = dataclasses.replace(
            twin.vehicle.two_track,
            replay_lateral_force_disturbance_std_n=force_std,
            replay_lateral_force_disturbance_time_s=force_time,
            replay_yaw_moment_disturbance_std_n_m=moment_std,
            replay_yaw_moment_disturbance_time_s=moment_time,
        )
        twin.vehicle = dataclasses.replace(twin.vehicle, two_track=two_track)
    if coloured_sensor_error:
        gyro_std, gyro_time = markov_error_of(inputs.time, inputs.yaw_rate - gyro)
        accel_std, accel_time = markov_error_of(
            inputs.time, inputs.lateral_acceleration - accelerometer)  # fmt: skip
        coloured = {
            "gyro_error_markov_std_deg_s": math.degrees(gyro_std),
            "gyro_error_markov_time_s": gyro_time,
            "accelerometer_error_markov_std_m_s2": accel_std,
            "accelerometer_error_markov_time_s": accel_time,
        }
    fit = span_statistics(twin, inputs)
    checked = span_statistics(twin, validation) if validation is not None else None
    runs[0] += 1 + (1 if validation is not None else 0)
    return CalibrationResult(
        names=names, values=solution.x, standard_errors=standard_errors,
        correlation=correlation, initial=initial, vehicle=twin.vehicle, errors=twin.errors,
        twin=twin, fit=fit, validation=checked, truth_runs=runs[0],
        seconds=clock.perf_counter() - started, message=str(solution.message),
        noise=(noise_level(inputs.yaw_rate), noise_level(inputs.lateral_acceleration)),
        stiffness_scales=anchored, coloured_errors=coloured,
    )  # fmt: skip


def stiffness_scales_from_vehicle(twin: Twin) -> tuple[float, float]:
    """λKyα (LKY) of the front and the rear tyres that make the 7-DOF truth's axle
    cornering stiffness at static load (both wheels' Kyα, Pacejka eq. 4.E25, at the static
    loads: :meth:`~truthsim.models.two_track.TwoTrackModel.static_cornering_stiffness`)
    equal the vehicle file's ``cornering_stiffness_front`` / ``_rear`` — the published
    single-track data. Kyα is linear in LKY and does not depend on λμ, so one evaluation
    suffices and the fit's friction scales leave it unchanged."""
    front, rear = twin.model().static_cornering_stiffness()
    vehicle = twin.vehicle
    return (
        float(twin.tyre_front.coefficients.LKY) * vehicle.cornering_stiffness_front / front,
        float(twin.tyre_rear.coefficients.LKY) * vehicle.cornering_stiffness_rear / rear,
    )


# ---------------------------------------------------------------------------------- output
