"""The calibrated twin's files: its vehicle YAML (a ``two_track`` section, the fitted sensor
errors, the sources of each value), its scaled tyre property files and the calibration report
(the fitted values with their standard errors, the correlation matrix, the fit on the
calibration and validation spans). The fit itself is :mod:`truthsim.twin.calibrate`.
"""

from __future__ import annotations

import dataclasses
import math
import re
from pathlib import Path

from truthsim.errors import ConfigError
from truthsim.twin.calibrate import PARAMETERS, CalibrationResult
from truthsim.twin.sensor_errors import sensors_section


def scaled_tir_text(path: Path, scales: dict[str, float]) -> str:
    """The text of the .tir file at ``path`` with the given scaling factors (LKY, LMUY,
    LMUX, LKX) set; ConfigError when the file has no such line."""
    text = Path(path).read_text(encoding="utf-8", errors="replace")
    for key, value in scales.items():
        pattern = re.compile(rf"^(\s*{key}\s*=\s*)([^\s$]+)", re.MULTILINE | re.IGNORECASE)
        text, count = pattern.subn(lambda m, v=value: f"{m.group(1)}{v:.6g}", text, count=1)
        if count == 0:
            raise ConfigError(f"{path}: no {key} line to set the fitted scaling in")
    return text


def vehicle_yaml(result: CalibrationResult, name: str, tyre_files: tuple[str, str],
                 header: str) -> str:  # fmt: skip
    """The calibrated vehicle file's text (tyre files named relative to it)."""
    import yaml

    v = result.vehicle
    data = {
        "name": name,
        "mass": v.mass,
        "yaw_inertia": round(v.yaw_inertia, 3),
        "cg_to_front_axle": v.cg_to_front_axle,
        "cg_to_rear_axle": v.cg_to_rear_axle,
        "cornering_stiffness_front": v.cornering_stiffness_front,
        "cornering_stiffness_rear": v.cornering_stiffness_rear,
        "steering_ratio": v.steering_ratio,
    }
    if v.body is not None:
        data["body"] = dataclasses.asdict(v.body)
    t = v.two_track
    data["two_track"] = {
        "cg_height": round(t.cg_height, 5),
        "track_front": t.track_front,
        "track_rear": t.track_rear,
        "wheel_radius": t.wheel_radius,
        "wheel_inertia_front": t.wheel_inertia_front,
        "wheel_inertia_rear": t.wheel_inertia_rear,
        "roll_stiffness_front_share": round(t.roll_stiffness_front_share, 5),
        "tyre_front": tyre_files[0],
        "tyre_rear": tyre_files[1],
    }
    e = result.errors
    if t.yaw_inertia is not None:
        data["two_track"]["yaw_inertia"] = round(t.yaw_inertia, 3)
    if t.downforce_area > 0.0:
        data["two_track"]["downforce_area"] = round(t.downforce_area, 5)
        data["two_track"]["downforce_front_share"] = round(t.downforce_front_share, 5)
    if e.roll_gradient != 0.0:
        data["two_track"]["roll_gradient_deg_per_g"] = round(math.degrees(e.roll_gradient), 5)
    body_disturbance = max(t.replay_lateral_force_disturbance_std_n,
                           t.replay_yaw_moment_disturbance_std_n_m) > 0.0  # fmt: skip
    if t.replay_steer_disturbance_std_deg > 0.0:
        data["two_track"]["replay_steer_disturbance_std_deg"] = round(
            t.replay_steer_disturbance_std_deg, 5)  # fmt: skip
        data["two_track"]["replay_steer_disturbance_time_s"] = round(
            t.replay_steer_disturbance_time_s, 5)  # fmt: skip
    if body_disturbance:
        for name in ("replay_lateral_force_disturbance_std_n",
                     "replay_lateral_force_disturbance_time_s",
                     "replay_yaw_moment_disturbance_std_n_m",
                     "replay_yaw_moment_disturbance_time_s"):  # fmt: skip
            data["two_track"][name] = round(getattr(t, name), 5)
    # white noise of the twin's sensors: the measured channels' own noise (module docstring)
    noise = {
        "gyro_noise_std_deg_s": math.degrees(result.noise[0]),
        "accelerometer_noise_std_m_s2": result.noise[1],
        **(result.coloured_errors or {}),
    }
    data["sensors"] = sensors_section(e, noise)
    sources = dict(v.sources)
    sources["calibration"] = ", ".join(
        f"{n} = {x:.5g} ± {s:.2g} {PARAMETERS[n].unit}"
        for n, x, s in zip(result.names, result.values, result.standard_errors, strict=True)
    )
    if result.stiffness_scales is not None:
        sources["tyre_stiffness"] = "truthsim calibrate --stiffness-from-vehicle: " + (
            stiffness_note(result)
        )
    sources["sensors"] = (
        "truthsim calibrate: biases, steer offset, lever arm and latency as fitted (or the "
        "vehicle's); white-noise levels = the calibration span's measured yaw rate and a_y "
        "minus their 0.21 s moving average (RMS)"
    )
    if t.replay_steer_disturbance_std_deg > 0.0:
        sources["replay_steer_disturbance"] = (
            "truthsim calibrate --steer-disturbance: the calibration span's yaw-rate residual "
            "as the steady-state steer angle that gives it, its 0.21 s moving average's RMS "
            "and autocorrelation 1/e time"
        )
    if body_disturbance:
        sources["replay_body_disturbance"] = (
            "truthsim calibrate --body-disturbance: the calibration span's residuals as the "
            "yaw moment whose steady yaw response is the yaw-rate residual and the lateral force "
            "M (e_a - u e_r) (docs/guide/twin.md), each one's 0.21 s moving average's RMS and "
            "autocorrelation 1/e time"
        )
    if result.coloured_errors is not None:
        sources["sensors"] += (
            "; Gauss-Markov errors (--coloured-sensor-error) = the calibration residuals' "
            "0.21 s moving average: its RMS and its autocorrelation's 1/e time"
        )
    data["sources"] = sources
    return header + yaml.safe_dump(data, sort_keys=False, allow_unicode=True)


def stiffness_note(result: CalibrationResult) -> str:
    """What ``--stiffness-from-vehicle`` did: the λKyα that give the vehicle's axle stiffness,
    and, when a cornering_stiffness_factor_* was fitted, the resulting λKyα and stiffness."""
    anchored = result.stiffness_scales
    text = (
        "λKyα front {:.5g}, rear {:.5g} set so that each axle's cornering stiffness at "
        "static load is cornering_stiffness_front / _rear above"
    ).format(*anchored)
    fitted = {n: x for n, x in zip(result.names, result.values, strict=True)
              if PARAMETERS[n].home == "tyre_factor"}  # fmt: skip
    if not fitted:
        return text + " (not fitted)"
    v = result.vehicle
    parts = []
    for axle, reference, published in (
        ("front", anchored[0], v.cornering_stiffness_front),
        ("rear", anchored[1], v.cornering_stiffness_rear),
    ):
        factor = fitted.get(f"cornering_stiffness_factor_{axle}")
        if factor is not None:
            parts.append(
                f"{axle} × {factor:.5g} fitted (λKyα {factor * reference:.5g}, "
                f"{factor * published / 1000.0:.1f} kN/rad)"
            )
    return text + "; " + ", ".join(parts)


def report_markdown(result: CalibrationResult, command: str) -> str:
    """The calibration report: values ± standard errors, correlations, the fits."""
    lines = ["# Calibration", "", f"Command: `{command}`", "",
             f"{result.truth_runs} truth runs, {result.seconds:.0f} s; scipy: {result.message}",
             ""]  # fmt: skip
    if result.stiffness_scales is not None:
        lines += ["--stiffness-from-vehicle: " + stiffness_note(result), ""]
    lines += ["| parameter | unit | initial | value | standard error |",
              "|---|---|---:|---:|---:|"]  # fmt: skip
    for row in result.table().itertuples():
        lines.append(
            f"| {row.parameter} | {row.unit} | {row.initial:.5g} | {row.value:.5g} | "
            f"{row.standard_error:.2g} |"
        )
    lines += ["", "Correlation matrix:", "", "| | " + " | ".join(result.names) + " |",
              "|---|" + "---:|" * len(result.names)]  # fmt: skip
    for name, row in zip(result.names, result.correlation, strict=True):
        lines.append(f"| {name} | " + " | ".join(f"{c:+.2f}" for c in row) + " |")
    lines += ["", "| span | r RMSE [deg/s] | a_y RMSE [m/s^2] | β RMSE [deg] |",
              "|---|---:|---:|---:|"]  # fmt: skip
    for label, stats in (("calibration", result.fit), ("validation", result.validation)):
        if stats:
            lines.append(
                f"| {label} | {stats['yaw_rate_rmse_deg_s']:.3f} | "
                f"{stats['lateral_acceleration_rmse_m_s2']:.3f} | "
                f"{stats.get('sideslip_rmse_deg', math.nan):.3f} |"
            )
    return "\n".join(lines) + "\n"
