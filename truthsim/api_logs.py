"""The Python API for a measurement file (a real car's log): its checks, an observer on it, its
7-DOF twin, the learned observer's training and the tuning of an observer's settings.

    a measurement file -> checks -> observer -> metrics, NIS report
                          check_log  estimate
    the twin of the car: replay, calibrate, transfer;  train, tune

Exposed by :mod:`truthsim.api` (``truthsim.estimate`` and so on); the arguments are checked as
there (:mod:`truthsim.api_arguments`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from observers.base import Observer
from observers.estimators import rts
from observers.installed import get_observer
from observers.logs.channels import ChannelMap, channel_map_from_mapping, load_channel_map
from observers.logs.plausibility import Finding
from observers.model import SingleTrackParameters
from truthsim.api_arguments import (
    PATH_TYPES,
    PATH_WORDS,
    check_channels,
    check_flag,
    check_log_file,
    check_number,
    check_path_or_none,
    check_vehicle,
    name_list,
    require,
    seed_of,
    vehicle_of,
)
from truthsim.pipeline.estimate import EstimateResult, estimate_log
from truthsim.pipeline.estimate import check_log as check_estimate_log
from truthsim.vehicle import VehicleParameters


def _observer(
    name: str, vehicle: VehicleParameters | SingleTrackParameters | str | Path, settings: Any
) -> Observer:
    parameters = vehicle if isinstance(vehicle, SingleTrackParameters) else (
        vehicle_of(vehicle).single_track())  # fmt: skip
    return get_observer(name).from_settings(parameters, settings)


def check_log(
    log: str | Path,
    observer: str = "adaptive-ekf",
    vehicle: VehicleParameters | SingleTrackParameters | str | Path = "paper-sedan",
    *,
    channels: ChannelMap | Mapping[str, Any] | str | Path | None = None,
    strict: bool = False,
) -> list[Finding]:
    """The plausibility checks of a measurement file (:mod:`observers.logs.plausibility`) for an
    observer (its time step and minimum speed) on a vehicle (its wheelbase), without running
    it. channels: a channel map — a YAML file, a mapping in that format or a
    :class:`~observers.logs.channels.ChannelMap` (:mod:`observers.logs.channels`); None when the
    file's
    channels carry our names and units. Raises PlausibilityError on an error (or a warning
    with ``strict``); returns every finding otherwise."""
    check_log_file("check_log", log)
    require("check_log", "observer", observer, (str,), "a registered observer name (str)")
    check_vehicle("check_log", vehicle, single_track=True)
    check_channels("check_log", channels)
    check_flag("check_log", "strict", strict)
    _, findings = check_estimate_log(
        log, _observer(observer, vehicle, {}), _channel_map(channels), strict=strict
    )
    return findings


def estimate(
    log: str | Path,
    observer: str,
    vehicle: VehicleParameters | SingleTrackParameters | str | Path,
    *,
    channels: ChannelMap | Mapping[str, Any] | str | Path | None = None,
    strict: bool = False,
    smooth: bool = False,
    out: str | Path | None = None,
    figures: bool = True,
    force: bool = False,
    **settings: Any,
) -> EstimateResult:
    """``truthsim estimate`` as a function: read a CSV/Parquet/MDF4 log through a channel map
    (see :func:`check_log`), check it, put it on the observer's grid, run the observer
    through the gaps, score it against the truth the map names, and summarise its NIS and
    excitation (:mod:`observers.truth_free.consistency`). smooth: the offline RTS smoother's
    estimates
    (:mod:`observers.estimators.rts`, EKF-type observers) instead of the causal filter's. out:
    write the
    estimate folder there
    (:mod:`truthsim.output.estimate_report`). settings: the observer's settings. Returns the
    :class:`~truthsim.pipeline.estimate.EstimateResult` (``.metrics``, ``.findings``,
    ``.consistency``, ``.run``, ``.prepared.frame``)."""
    check_log_file("estimate", log)
    require("estimate", "observer", observer, (str,), "a registered observer name (str)")
    check_vehicle("estimate", vehicle, single_track=True)
    check_channels("estimate", channels)
    check_path_or_none("estimate", "out", out)
    for argument, value in (
        ("strict", strict),
        ("smooth", smooth),
        ("figures", figures),
        ("force", force),
    ):
        check_flag("estimate", argument, value)
    built = _observer(observer, vehicle, settings)
    if smooth:
        rts.check_smoothable(built)  # before anything is read or written
    if out is None:
        return estimate_log(log, built, _channel_map(channels), strict=strict, smooth=smooth)
    from truthsim.output.estimate_report import write_estimate
    from truthsim.output.files import output_folder
    from truthsim.pipeline.inputs import estimate_inputs

    inputs = estimate_inputs(log, channels, vehicle)
    with output_folder(Path(out), kind="estimate", force=force, inputs=inputs) as staging:
        result = estimate_log(log, built, _channel_map(channels), strict=strict, smooth=smooth)
        write_estimate(result, staging, figures=figures)
    return result


def _channel_map(
    channels: ChannelMap | Mapping[str, Any] | str | Path | None,
) -> ChannelMap | None:
    if channels is None or isinstance(channels, ChannelMap):
        return channels
    if isinstance(channels, Mapping):
        return channel_map_from_mapping(channels)
    return load_channel_map(channels)


def _check_log_command(function: str, log: object, vehicle: object, channels: object) -> None:
    """The types of the log, vehicle and channel map of a twin or tuning function."""
    check_log_file(function, log)
    check_vehicle(function, vehicle)
    check_channels(function, channels)


def replay(
    log: str | Path,
    vehicle: VehicleParameters | str | Path,
    *,
    channels: ChannelMap | Mapping[str, Any] | str | Path | None = None,
    from_s: float | None = None,
    to_s: float | None = None,
    out: str | Path | None = None,
    force: bool = False,
    seed: int = 1,
):
    """Replay a log on the vehicle's 7-DOF twin (``truthsim replay``,
    :mod:`truthsim.twin.replay`); returns a ReplayResult (.truth, .log, .fit); with ``out``
    also writes twin.csv, fit.csv, fit.md and replay.png there. ``seed``: the twin log's
    noise and disturbance draws."""
    from truthsim.twin.commands import replay_to_folder
    from truthsim.twin.replay import run_replay

    _check_log_command("replay", log, vehicle, channels)
    check_path_or_none("replay", "out", out)
    check_flag("replay", "force", force)
    seed = seed_of("replay", seed)
    channel_map = _channel_map(channels)
    if out is not None:
        return replay_to_folder(log, vehicle, out, channels=channel_map, from_s=from_s,
                                to_s=to_s, force=force, seed=seed)  # fmt: skip
    return run_replay(log, vehicle_of(vehicle), channel_map, from_s=from_s, to_s=to_s,
                      seed=seed)  # fmt: skip


def calibrate(
    log: str | Path,
    vehicle: VehicleParameters | str | Path,
    fit: str | Sequence[str],
    out: str | Path,
    *,
    channels: ChannelMap | Mapping[str, Any] | str | Path | None = None,
    from_s: float | None = None,
    to_s: float | None = None,
    validate_from_s: float | None = None,
    validate_to_s: float | None = None,
    start: Mapping[str, float] | None = None,
    loss: str = "linear",
    stiffness_from_vehicle: bool = False,
    coloured_sensor_error: bool = False,
    steer_disturbance: bool = False,
    body_disturbance: bool = False,
):
    """Fit the twin's parameters to a log's yaw rate and a_y (``truthsim calibrate``,
    :mod:`truthsim.twin.calibrate`) and write the vehicle file ``out``; returns the
    CalibrationResult (values, standard errors, correlation, fits).
    ``stiffness_from_vehicle``: the tyres' cornering stiffness set from the vehicle's axle
    stiffness (``--stiffness-from-vehicle``; fit cornering_stiffness_factor_front/_rear to
    scale it); ``coloured_sensor_error``: the twin's sensors get Gauss-Markov errors estimated
    from the calibration residuals (``--coloured-sensor-error``); ``steer_disturbance``: the
    twin gets an unmodelled front lateral-force disturbance for its replays, estimated from
    the yaw-rate residual (``--steer-disturbance``); ``body_disturbance``: an unmodelled
    lateral force and yaw moment in its body equations, estimated from the yaw-rate and a_y
    residuals (``--body-disturbance``)."""
    from truthsim.twin.commands import calibrate_to_file

    _check_log_command("calibrate", log, vehicle, channels)
    if not isinstance(fit, str):
        fit = name_list("calibrate", "fit", fit)
    require("calibrate", "out", out, PATH_TYPES, "a vehicle file path (.yaml)")
    if start is not None:
        require("calibrate", "start", start, (Mapping,), "a mapping of fitted names to values")
    for argument, value in (
        ("stiffness_from_vehicle", stiffness_from_vehicle),
        ("coloured_sensor_error", coloured_sensor_error),
        ("steer_disturbance", steer_disturbance),
        ("body_disturbance", body_disturbance),
    ):
        check_flag("calibrate", argument, value)
    return calibrate_to_file(
        log, vehicle, fit, out,
        channels=_channel_map(channels), from_s=from_s, to_s=to_s,
        validate_from_s=validate_from_s, validate_to_s=validate_to_s,
        start=dict(start) if start else None, loss=loss, command="truthsim.calibrate(...)",
        stiffness_from_vehicle=stiffness_from_vehicle,
        coloured_sensor_error=coloured_sensor_error,
        steer_disturbance=steer_disturbance,
        body_disturbance=body_disturbance,
    )  # fmt: skip


def transfer(
    log: str | Path,
    vehicle: VehicleParameters | str | Path,
    *,
    channels: ChannelMap | Mapping[str, Any] | str | Path | None = None,
    observers: Sequence[str] | None = None,
    from_s: float | None = None,
    to_s: float | None = None,
    out: str | Path | None = None,
    force: bool = False,
    seed: int = 1,
):
    """Observers on the real log and on its twin (``truthsim transfer``,
    :mod:`truthsim.twin.transfer`); returns a TransferResult (.table, .spearman, .finished).
    A diverged run is a row with NaN scores and its reason in ``real_run`` / ``twin_run``.
    ``seed``: the twin log's noise and disturbance draws."""
    from truthsim.twin.transfer import run_transfer

    _check_log_command("transfer", log, vehicle, channels)
    observers = name_list("transfer", "observers", observers or None)
    check_path_or_none("transfer", "out", out)
    seed = seed_of("transfer", seed)
    check_flag("transfer", "force", force)
    return run_transfer(log, vehicle_of(vehicle), _channel_map(channels),
                        observers=observers, from_s=from_s,
                        to_s=to_s, out=out, force=force, seed=seed)  # fmt: skip


def train(
    data: str | Path,
    out: str | Path,
    *,
    channels: ChannelMap | Mapping[str, Any] | str | Path | None = None,
    vehicle: VehicleParameters | str | Path | None = None,
    from_s: float | None = None,
    to_s: float | None = None,
    window_s: float = 2.0,
    seed: int = 0,
) -> Any:
    """``truthsim train`` as a function: train ``learned-sideslip`` on ``data`` — a built-in
    suite or study name, a suite or study file, or a log with a sideslip truth channel (then
    ``vehicle`` is required, ``channels`` its map, ``from_s``/``to_s`` its span in the log's
    own time) — and write the model file ``out`` (``.joblib``; needs the extra ``learn``).
    Returns the :class:`observers.estimators.learned_sideslip.LearnedModel` (``.metadata``). Use it
    as
    ``estimate(log, "learned-sideslip", vehicle, model=out)``
    (:mod:`truthsim.study.training`)."""
    from truthsim.study.training import train as train_model

    require("train", "data", data, PATH_TYPES, "a suite or study name, or a file path")
    require("train", "out", out, PATH_TYPES, "a .joblib file path")
    check_channels("train", channels)
    if vehicle is not None:
        check_vehicle("train", vehicle)
    for argument, value in (("from_s", from_s), ("to_s", to_s)):
        if value is not None:
            check_number("train", argument, value)
    check_number("train", "window_s", window_s)
    seed = seed_of("train", seed)
    call = f"truthsim.api.train({str(data)!r}, {str(out)!r}, window_s={window_s!r}, seed={seed!r})"
    return train_model(
        data, out, channels=_channel_map(channels), vehicle=vehicle, from_s=from_s, to_s=to_s,
        window_s=float(window_s), seed=seed, command=call,
    )  # fmt: skip


def tune(observer: str, on: str | Path, *, out: str | Path, **options: Any):
    """Tune an observer's declared settings on a log or a suite (``truthsim tune``,
    :func:`truthsim.tuning.study.tune`, docs/guide/tuning.md; the extra ``tune``: optuna).
    ``options``: objective, trials, seed, vehicle, channels, from_s, to_s, settings (held),
    workers, blocks, block_score, measured_noise, force, progress. Returns a TuneResult
    (.best, .best_settings, .frame())."""
    from truthsim.tuning.study import tune as run_tuning

    require("tune", "observer", observer, (str,), "a registered observer name (str)")
    require("tune", "on", on, PATH_TYPES, f"a log file or a suite (name or file; {PATH_WORDS})")
    require("tune", "out", out, PATH_TYPES, f"a folder ({PATH_WORDS})")
    check_channels("tune", options.get("channels"))
    if options.get("vehicle") is not None:
        check_vehicle("tune", options["vehicle"])
    if options.get("settings") is not None:
        require("tune", "settings", options["settings"], (Mapping,),
                "a mapping of setting names to values (held)")  # fmt: skip
    for argument in ("measured_noise", "force"):
        if argument in options:
            check_flag("tune", argument, options[argument])
    return run_tuning(observer, on, out=out, **options)
