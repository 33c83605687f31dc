"""``truthsim replay`` and ``truthsim calibrate``: the twin's commands and their writers.

    truthsim replay --log FILE [--channels MAP] --vehicle V [--truth two-track-7dof]
                    [--from-s A --to-s B] --out DIR
    truthsim calibrate --log FILE [--channels MAP] --vehicle V --fit NAME,NAME,...
                       [--start NAME=VALUE,...] [--loss linear|soft_l1|huber|cauchy]
                       [--from-s A --to-s B] [--validate-from-s C --validate-to-s D]
                       --out car.yaml

Everything is computed before anything is written; the writers are the atomic ones of
:mod:`truthsim.output.files`.
"""

from __future__ import annotations

import argparse
import math
import shlex
import sys
from pathlib import Path

import pandas as pd

from observers.logs.channels import ChannelMap
from truthsim.core import signal_names
from truthsim.errors import ConfigError
from truthsim.output.files import (
    atomic_write,
    check_output_folder,
    output_folder,
    write_frame,
    write_text,
)
from truthsim.output.plotting import save_figure
from truthsim.pipeline.inputs import estimate_inputs
from truthsim.twin.calibrate import PARAMETERS, CalibrationResult, calibrate, parse_fit_names
from truthsim.twin.calibration_files import report_markdown, scaled_tir_text, vehicle_yaml
from truthsim.twin.frequency_fit import (
    frequency_markdown,
    residual_by_frequency,
    steer_to_yaw_rate,
)
from truthsim.twin.replay import (
    TRUTH,
    ReplayResult,
    compared_signals,
    fit_markdown,
    overlay_figure,
    read_replay_inputs,
    run_replay,
)
from truthsim.vehicle import VehicleParameters, load_vehicle, vehicle_file

LOSSES = ("linear", "soft_l1", "huber", "cauchy", "arctan")


def _vehicle(vehicle: VehicleParameters | str | Path) -> VehicleParameters:
    return vehicle if isinstance(vehicle, VehicleParameters) else load_vehicle(vehicle)


def _refuse_overwriting_the_input(
    out: Path, targets: tuple[Path, ...], vehicle: VehicleParameters, start_file: Path | None
) -> None:
    """ConfigError if calibrate would write over the vehicle file it starts from or over one
    of its tyre files: the next run of the same command would start from the result (the
    tyre scales compounding), and the start would be lost."""
    inputs = [start_file] if start_file is not None else []
    if vehicle.two_track is not None:
        inputs += [Path(vehicle.two_track.tyre_front), Path(vehicle.two_track.tyre_rear)]
    resolved = {path.resolve(): path for path in inputs}
    for target in targets:
        if target.resolve() in resolved:
            raise ConfigError(
                f"--out {out}: calibrate would write {target.name} over its own input "
                f"{resolved[target.resolve()]}; choose another output name"
            )


def replay_to_folder(
    log: str | Path,
    vehicle: VehicleParameters | str | Path,
    out: str | Path,
    *,
    channels: ChannelMap | str | Path | None = None,
    truth: str = TRUTH,
    from_s: float | None = None,
    to_s: float | None = None,
    force: bool = False,
    figures: bool = True,
    seed: int = 1,
) -> ReplayResult:
    """Replay ``log`` on ``vehicle``'s twin and write ``out/twin.csv``, ``fit.csv``,
    ``fit_by_frequency.csv``, ``steer_to_yaw_rate.csv``, ``fit.md`` and ``replay.png``
    (:mod:`truthsim.twin.replay`, :mod:`truthsim.twin.frequency_fit`); ``seed``: the twin
    log's noise and disturbance draws."""
    if truth != TRUTH:
        raise ConfigError(f"--truth {truth}: a replay drives {TRUTH} only (two front wheels, a "
                          "speed hold)")  # fmt: skip
    inputs = estimate_inputs(log, channels, vehicle)
    check_output_folder(Path(out), kind="replay", force=force, inputs=inputs)  # before the run
    vehicle = _vehicle(vehicle)
    result = run_replay(log, vehicle, channels, from_s=from_s, to_s=to_s, seed=seed)
    lines = (f"Log: {Path(str(log)).name}, t = {result.inputs.time[0]:g}-"
             f"{result.inputs.time[-1]:g} s; vehicle {vehicle.name}; truth {TRUTH} (open loop).",
             "", *(f"- {line}" for line in result.inputs.described),
             "- initial state: speed, yaw rate, a_y and speed rate of the first sample; v_y "
             "from the steady-state single-track relation (the sideslip channel is not used)",
             "", "Twin readings (deterministic sensor errors of the vehicle) against the "
             "measured signals; β: the twin's truth against the sideslip channel.")  # fmt: skip
    bands, response = frequency_tables(result)
    with output_folder(Path(out), kind="replay", force=force, inputs=inputs) as folder:
        write_frame(result.log, folder / "twin.csv")
        write_frame(result.fit, folder / "fit.csv")
        write_frame(bands, folder / "fit_by_frequency.csv")
        write_frame(response, folder / "steer_to_yaw_rate.csv")
        write_text(fit_markdown(result.fit, "Replay fit", lines)
                   + frequency_markdown(bands, response), folder / "fit.md")  # fmt: skip
        if figures:
            figure = overlay_figure(
                result.inputs, result.truth, result.yaw_rate, result.lateral_acceleration
            )
            save_figure(figure, folder / "replay.png")
    return result


def frequency_tables(result: ReplayResult) -> tuple[pd.DataFrame, pd.DataFrame]:
    """The replay's residual by frequency band (yaw rate [deg/s], a_y [m/s^2], β [deg] when
    the log has a sideslip channel) and the steer-to-yaw-rate response of car and twin
    (:mod:`truthsim.twin.frequency_fit`)."""
    inputs = result.inputs
    signals = compared_signals(inputs, result.yaw_rate, result.lateral_acceleration,
                               result.truth[signal_names.SIDESLIP].to_numpy())  # fmt: skip
    interval = inputs.sample_interval
    bands = residual_by_frequency(signals, interval)
    response = steer_to_yaw_rate(inputs.steer_angle, inputs.yaw_rate, result.yaw_rate, interval)
    return bands, response


def calibrate_to_file(
    log: str | Path,
    vehicle: VehicleParameters | str | Path,
    fit: str | list[str] | tuple[str, ...],
    out: str | Path,
    *,
    channels: ChannelMap | str | Path | None = None,
    from_s: float | None = None,
    to_s: float | None = None,
    validate_from_s: float | None = None,
    validate_to_s: float | None = None,
    start: dict[str, float] | None = None,
    loss: str = "linear",
    name: str | None = None,
    command: str = "",
    stiffness_from_vehicle: bool = False,
    coloured_sensor_error: bool = False,
    steer_disturbance: bool = False,
    body_disturbance: bool = False,
) -> CalibrationResult:
    """Calibrate and write the vehicle file ``out`` (YAML), its two tyre files beside it
    (``<stem>_front.tir``, ``<stem>_rear.tir``) and the report ``<stem>.calibration.md``."""
    out = Path(out)
    if out.suffix not in (".yaml", ".yml"):
        raise ConfigError(f"--out {out}: expected a vehicle file name ending in .yaml")
    if loss not in LOSSES:
        raise ConfigError(f"--loss {loss}: expected one of {', '.join(LOSSES)}")
    stem = out.stem
    tyre_names = (f"{stem}_front.tir", f"{stem}_rear.tir")
    report_path = out.parent / f"{stem}.calibration.md"
    targets = (out, report_path, *(out.parent / tyre_name for tyre_name in tyre_names))
    for target in targets:
        if target.is_dir():
            raise ConfigError(
                f"--out {out}: {target} is a folder; expected a file name (calibrate writes "
                f"{out.name}, {report_path.name} and {', '.join(tyre_names)})"
            )
    names = parse_fit_names(fit)
    start_file = None if isinstance(vehicle, VehicleParameters) else vehicle_file(vehicle)
    vehicle = _vehicle(vehicle)
    _refuse_overwriting_the_input(out, targets, vehicle, start_file)
    inputs = read_replay_inputs(log, channels)
    span = inputs.span(from_s, to_s)
    validation = None
    if validate_from_s is not None or validate_to_s is not None:
        validation = inputs.span(validate_from_s, validate_to_s,
                                 ("--validate-from-s", "--validate-to-s"))  # fmt: skip
    result = calibrate(vehicle, span, names, validation=validation, loss=loss, start=start,
                       stiffness_from_vehicle=stiffness_from_vehicle,
                       coloured_sensor_error=coloured_sensor_error,
                       steer_disturbance=steer_disturbance,
                       body_disturbance=body_disturbance)  # fmt: skip
    tyres = []
    fitted_keys = {PARAMETERS[n].field.partition(".")[2] for n in names
                   if PARAMETERS[n].home == "tyre"}  # fmt: skip
    for axle, tyre in (("front", result.twin.tyre_front), ("rear", result.twin.tyre_rear)):
        source = vehicle.two_track.tyre_front if axle == "front" else vehicle.two_track.tyre_rear
        c = tyre.coefficients
        scales = {"LKY": c.LKY, "LMUY": c.LMUY, "LMUX": c.LMUX}
        if "LKX" in fitted_keys:  # set only when fitted: other files keep their text
            scales["LKX"] = c.LKX
        tyres.append(scaled_tir_text(source, scales))
    header = (
        f"# Calibrated by truthsim calibrate (docs/guide/twin.md):\n#   {command}\n"
        f"# Fitted to the measured yaw rate and lateral acceleration only: "
        f"{', '.join(names)}.\n"
        f"# Fit: r RMSE {result.fit['yaw_rate_rmse_deg_s']:.2f} deg/s, a_y RMSE "
        f"{result.fit['lateral_acceleration_rmse_m_s2']:.2f} m/s^2 on the calibration span"
        + (
            f"; validation span: r {result.validation['yaw_rate_rmse_deg_s']:.2f} deg/s, a_y "
            f"{result.validation['lateral_acceleration_rmse_m_s2']:.2f} m/s^2, beta "
            f"{result.validation.get('sideslip_rmse_deg', math.nan):.3f} deg"
            if result.validation
            else ""
        )
        + ".\n"
    )
    text = vehicle_yaml(result, name or stem, tyre_names, header)
    report = report_markdown(result, command)
    out.parent.mkdir(parents=True, exist_ok=True)
    for tyre_name, tyre_text in zip(tyre_names, tyres, strict=True):
        write_text(tyre_text, out.parent / tyre_name)
    write_text(report, report_path)
    atomic_write(out, lambda tmp: Path(tmp).write_text(text, encoding="utf-8"))
    return result


# ------------------------------------------------------------------------------------- CLI


def _start_values(text: str | None) -> dict[str, float] | None:
    if not text:
        return None
    values = {}
    for item in text.split(","):
        key, sep, value = item.partition("=")
        key = key.strip()
        if key in values:
            raise ConfigError(f"--start: {key} named twice")
        try:
            values[key] = float(value)
        except ValueError:
            sep = ""
        if not sep or not math.isfinite(values.get(key, math.nan)):
            raise ConfigError(f"--start {item!r}: expected NAME=NUMBER")
    return values


def cmd_replay(args: argparse.Namespace) -> int:
    result = replay_to_folder(
        args.log, args.vehicle, args.out, channels=args.channels, truth=args.truth,
        from_s=args.from_s, to_s=args.to_s, force=args.force, figures=not args.no_figures,
        seed=args.seed,
    )  # fmt: skip
    overall = result.fit[result.fit.band == "all"]
    for row in overall.itertuples():
        print(f"{row.signal}: RMSE {row.rmse:.3f}, bias {row.bias:+.3f}, R² {row.r2:.3f}")
    print(f"{len(result.log)} samples written to {args.out}/twin.csv (fit.csv, fit.md; by "
          "frequency: fit_by_frequency.csv, steer_to_yaw_rate.csv)")
    return 0


def cmd_calibrate(args: argparse.Namespace) -> int:
    command = "truthsim calibrate " + " ".join(shlex.quote(a) for a in sys.argv[2:])
    result = calibrate_to_file(
        args.log, args.vehicle, args.fit, args.out, channels=args.channels, from_s=args.from_s,
        to_s=args.to_s, validate_from_s=args.validate_from_s, validate_to_s=args.validate_to_s,
        start=_start_values(args.start), loss=args.loss, name=args.name, command=command,
        stiffness_from_vehicle=args.stiffness_from_vehicle,
        coloured_sensor_error=args.coloured_sensor_error,
        steer_disturbance=args.steer_disturbance,
        body_disturbance=args.body_disturbance,
    )  # fmt: skip
    print(result.table().to_string(index=False))
    for label, stats in (("calibration", result.fit), ("validation", result.validation)):
        if stats:
            print(f"{label}: " + ", ".join(f"{k} {v:.3f}" for k, v in stats.items()))
    print(f"{result.truth_runs} truth runs, {result.seconds:.0f} s; written {args.out}")
    return 0


def cmd_transfer(args: argparse.Namespace) -> int:
    from truthsim.twin.transfer import OK, run_transfer

    result = run_transfer(
        args.log, _vehicle(args.vehicle), args.channels, observers=args.observer,
        from_s=args.from_s, to_s=args.to_s, out=args.out, force=args.force, seed=args.seed,
    )  # fmt: skip
    shown = result.table.copy()
    for column in ("real_run", "twin_run"):  # the reasons are listed below the table
        shown[column] = shown[column].where(shown[column] == OK, "diverged")
    print(shown.to_string(index=False, float_format=lambda v: f"{v:.3f}"))
    for row in result.table.itertuples():
        for side, status in (("real log", row.real_run), ("twin", row.twin_run)):
            if status != OK:
                print(f"{row.observer} on the {side}: {status}")
    finished = len(result.finished)
    print(
        f"Spearman rho of the beta RMSE ranking: {result.spearman:.2f} (the {finished} of "
        f"{len(result.table)} observers that finished on both logs); written {args.out}"
    )
    return 0
