"""The commands of ``truthsim``: one function per sub-command, each ``args -> exit status``.

The parser (:func:`truthsim.cli.build_parser`) names these as its sub-commands' functions;
each one reads its arguments, calls the library and prints or writes its result. They import
what they need when they run, so that ``truthsim --help`` imports none of it. The errors a
user can fix are raised and turned into one line and an exit status by :func:`truthsim.cli.main`.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path


def _parse_assignments(pairs: list[str] | None, flag: str) -> dict:
    """KEY=VALUE pairs; values are parsed as YAML scalars (numbers, true/false, lists)."""
    from truthsim.config import parse_yaml
    from truthsim.errors import ConfigError

    values = {}
    for pair in pairs or []:
        key, sep, raw = pair.partition("=")
        if not sep or not key:
            raise ConfigError(f"{flag} {pair!r}: expected KEY=VALUE")
        values[key.strip()] = parse_yaml(raw, f"{flag} {pair}")
    return values


def held_settings(settings_file: str | None, pairs: list[str] | None) -> dict:
    """Observer settings from ``--settings FILE`` (a settings YAML, as ``truthsim tune``
    writes) overridden key by key by ``--set KEY=VALUE``."""
    from truthsim.config import read_settings_file

    settings = read_settings_file(settings_file) if settings_file else {}
    settings.update(_parse_assignments(pairs, "--set"))
    return settings


def cmd_bench(args: argparse.Namespace) -> int:
    from truthsim.output.figures import figure_candidates
    from truthsim.output.files import output_folder
    from truthsim.output.progress import Progress
    from truthsim.output.report import console_table, write_report
    from truthsim.pipeline.budget import check_size, suite_size
    from truthsim.pipeline.inputs import suite_inputs
    from truthsim.pipeline.runner import run_suite
    from truthsim.pipeline.suite import load_suite, parse_seeds, sampling_warnings

    suite = load_suite(args.suite)
    out = Path(args.out) if args.out else Path("truthsim-results") / suite.name
    seeds = parse_seeds(args.seed, "--seed") if args.seed else suite.seeds
    for warning in sampling_warnings(suite.sample_rate, suite.observers, f"suite {suite.name}"):
        _warn(warning)
    check_size(
        suite_size(suite, seeds), yes=args.yes,
        what=f"suite {suite.name!r} ({len(suite.cases)} cases × {len(seeds)} seeds)",
    )  # fmt: skip
    inputs = suite_inputs(suite, source=args.suite)
    with output_folder(out, kind="bench", force=args.force, inputs=inputs) as staging:
        logs = sum(case.log is not None for case in suite.cases)  # run once, not per seed
        total = (len(suite.cases) - logs) * len(seeds) + logs
        with Progress("cases", total, quiet=args.quiet) as progress:
            result = run_suite(
                suite, seeds=args.seed, observers=args.observer, progress=progress.step,
                warn=_warn, batched=args.batched,
            )  # fmt: skip
        count = figure_candidates(result) if not args.no_figures else 0
        with Progress("figures", count, quiet=args.quiet or not count) as progress:
            write_report(result, staging, figures=not args.no_figures, on_figure=progress.step)
    print(console_table(result.results_frame()))
    print(f"\nreport: {out / 'results.md'}   table: {out / 'results.csv'}")
    return 0


def cmd_study(args: argparse.Namespace) -> int:
    from truthsim.output.progress import Progress
    from truthsim.pipeline.suite import sampling_warnings
    from truthsim.study import load_study, run_study, write_report
    from truthsim.study.design import find_study
    from truthsim.study.execute import check_dask_address, check_study_size, default_workers

    study = load_study(args.study)
    if args.dask is not None:
        check_dask_address(args.dask)
    cores = default_workers()
    check_study_size(  # before the points are made: a design can be huge
        study, yes=args.yes, workers=min(args.workers or cores, cores)
    )
    out = Path(args.out) if args.out else Path("truthsim-studies") / study.name
    for warning in sampling_warnings(study.sample_rate, study.observers, f"study {study.name}"):
        _warn(warning)
    total = len(study.points())
    with Progress("points", total, quiet=args.quiet) as progress:
        result = run_study(
            study, out, workers=args.workers, dask=args.dask, restart=args.restart,
            force=args.force, yes=args.yes, note=_warn, inputs=[find_study(args.study)],
            progress=lambda done, _total, label: progress.update(done, label),
        )  # fmt: skip
    written = write_report(result, out, figures=not args.no_figures, force=args.force)
    failed = result.results[result.results["status"] != "ok"]
    if len(failed):
        reasons = failed["reason"].value_counts().head(3)
        _warn(
            f"{len(failed)} of {len(result.results)} runs did not finish: "
            + "; ".join(f"{n} × {reason}" for reason, n in reasons.items())
        )
    print(
        f"{len(result.results)} rows ({result.ran} points run, {result.resumed} resumed) in "
        f"{result.seconds:.1f} s on {result.executor}"
    )
    print(f"report: {out / 'study.md'}   table: {out / 'results.csv'}   ({len(written)} files)")
    return 0


def _warn(message: str) -> None:
    print(f"warning: {message}", file=sys.stderr, flush=True)


def _print_names(rows: list[tuple[str, str]]) -> None:
    """(name, description) rows as two aligned columns."""
    width = max((len(name) for name, _ in rows), default=0)
    for name, description in rows:
        print(f"{name.ljust(width)}  {description}")


def cmd_observers(args: argparse.Namespace) -> int:
    from observers.installed import describe_observers, get_observer

    if args.settings is None:
        _print_names(describe_observers())
        return 0
    from truthsim.tuning.space import settings_table

    print(settings_table(get_observer(args.settings)))
    return 0


def cmd_truth_models(args: argparse.Namespace) -> int:
    from truthsim.models.registry import describe_truth_models

    _print_names(describe_truth_models())
    return 0


def cmd_simulate(args: argparse.Namespace) -> int:
    from truthsim.config import read_yaml
    from truthsim.errors import ConfigError
    from truthsim.models.registry import make_truth_model
    from truthsim.output.files import write_frame
    from truthsim.output.progress import Progress
    from truthsim.pipeline.inputs import estimate_inputs, maneuver_files
    from truthsim.pipeline.runner import build_maneuver
    from truthsim.pipeline.sensors import (
        log_with_reference,
        measure,
        scoring_reference,
        sensor_settings_for,
    )
    from truthsim.pipeline.simulate import SimulationSettings, simulate_with_outcome
    from truthsim.pipeline.suite import checked_body_disturbance, road_bank_from
    from truthsim.pipeline.truth_checks import truth_warnings
    from truthsim.vehicle import load_vehicle

    vehicle = load_vehicle(args.vehicle)
    body_disturbance = None
    if args.body_disturbance:
        body_disturbance = checked_body_disturbance(
            _parse_assignments(args.body_disturbance, "--body-disturbance"), "--body-disturbance"
        )
    spec_path = Path(args.maneuver)
    if spec_path.suffix in (".yaml", ".yml"):
        if not spec_path.is_file():
            raise ConfigError(f"--maneuver {args.maneuver}: no such file")
        spec = read_yaml(spec_path)
        base_dir = spec_path.parent
        if not isinstance(spec, dict):
            raise ConfigError(f"{spec_path}: expected a mapping with a 'type'")
    else:
        spec, base_dir = {"type": args.maneuver}, Path.cwd()
    spec.update(_parse_assignments(args.param, "-p"))
    spec_file = spec_path if spec_path.suffix in (".yaml", ".yml") else None
    inputs = estimate_inputs(spec_file, None, args.vehicle) + maneuver_files(spec, base_dir)
    if Path(args.out).resolve() in inputs:
        raise ConfigError(f"--out {args.out}: is an input of this run; write the log elsewhere")
    maneuver = build_maneuver(spec, vehicle, base_dir)
    road_bank = road_bank_from(args.road_bank_angle_deg, args.road_bank_trace, "--road-bank")
    truth_model = make_truth_model(args.truth, vehicle, args.road_friction, road_bank)
    if body_disturbance is not None:
        truth_model.check_body_disturbance()
    sensors = sensor_settings_for(vehicle, _parse_assignments(args.sensor, "--sensor"))
    settings = SimulationSettings(seed=args.seed, body_disturbance=body_disturbance)
    bars: list[Progress] = []  # made at the first report, when the sample count is known

    def report(done: int, total: int) -> None:
        if not bars:
            bars.append(Progress("samples", total, quiet=args.quiet))
        bars[0].update(done)

    try:
        result = simulate_with_outcome(
            truth_model, maneuver, vehicle.steering_ratio, settings, report
        )
    finally:
        for bar in bars:
            bar.close()
    truth = result.truth
    if result.outcome.lost_control:
        _warn(f"{result.outcome}; the log stops there")
    for warning in truth_warnings(truth_model, truth, maneuver):
        _warn(warning)
    sensor_seed = (args.seed, 1)
    log = log_with_reference(
        measure(truth, sensors, seed=sensor_seed),
        truth,
        scoring_reference(truth, sensors, sensor_seed),
    )
    out = Path(args.out)
    write_frame(log, out)
    print(f"{len(log)} samples of {maneuver.kind} on {args.truth} written to {out}")
    return 0


def cmd_estimate(args: argparse.Namespace) -> int:
    from observers.estimators.rts import check_smoothable
    from observers.installed import get_observer
    from truthsim.output.estimate_report import metric_lines, write_estimate
    from truthsim.output.files import output_folder
    from truthsim.output.progress import Progress
    from truthsim.pipeline.estimate import estimate_log
    from truthsim.pipeline.inputs import estimate_inputs
    from truthsim.vehicle import load_vehicle

    vehicle = load_vehicle(args.vehicle)
    observer_class = get_observer(args.observer)
    observer = observer_class.from_settings(
        vehicle.single_track(), held_settings(args.settings, args.set)
    )
    if args.smooth:
        check_smoothable(observer)  # before anything is read or written
    out = Path(args.out)
    inputs = estimate_inputs(args.log, args.channels, args.vehicle)
    with Progress("estimate", 4, quiet=args.quiet) as progress:
        with output_folder(out, kind="estimate", force=args.force, inputs=inputs) as staging:
            result = estimate_log(
                args.log,
                observer,
                args.channels,
                strict=args.strict,
                progress=progress.step,
                smooth=args.smooth,
                keep_run=False,  # an hour-long run's covariances are hundreds of MB
            )
            progress.step(f"writing {args.out}")
            write_estimate(result, staging, figures=not args.no_figures)
    for finding in result.findings:
        if finding.level == "warning":
            _warn(f"{finding.column}: {finding.message}")
    if result.scored_samples:
        scored = ", ".join(
            f"{name} ({used} of {len(result.prepared.frame)} samples)"
            for name, (_, used) in result.scored_samples.items()
        )
    else:
        scored = "none (NIS and cost only)"
    lines = metric_lines(result)
    c = result.consistency
    print(f"{len(result.prepared.frame)} samples -> {out / f'{args.observer}.csv'}")
    print(f"truth columns scored: {scored}")
    print("\n".join(lines))
    nis = (
        f"NIS inside its 95 % band: {100 * c.share_in_band:.1f} % of the updates; "
        f"{len(c.segments)} inconsistent segment(s)"
        if c.measurements else "no NIS (no measurement update)"
    )  # fmt: skip
    print(
        f"{nis}; report: "
        f"{out / f'{args.observer}_consistency.md'}, checks: {out / 'checks.md'}"
    )
    return 0


def cmd_train(args: argparse.Namespace) -> int:
    import shlex

    from truthsim.study.training import train

    command = "truthsim train " + " ".join(shlex.quote(a) for a in sys.argv[2:])
    model = train(
        args.data, args.out, channels=args.channels, vehicle=args.vehicle, from_s=args.from_s,
        to_s=args.to_s, window_s=args.window_s, seed=args.seed, command=command,
        progress=None if args.quiet else lambda message: print(message, file=sys.stderr),
    )  # fmt: skip
    meta = model.metadata
    print(
        f"{args.out}: learned-sideslip model on {meta['training_data']}: "
        f"{meta['training_samples']} samples at {meta['sample_rate_hz']:g} Hz, window "
        f"{meta['window_s']:g} s, training β RMSE {meta['training_beta_rmse_deg']:.3f} deg; "
        f"use: --observer learned-sideslip --set model={args.out}"
    )
    return 0


def cmd_understeer(args: argparse.Namespace) -> int:
    from truthsim.models.registry import make_truth_model
    from truthsim.pipeline.understeer import measure_understeer_gradient
    from truthsim.vehicle import load_vehicle

    vehicle = load_vehicle(args.vehicle)
    truth_model = make_truth_model(args.truth, vehicle)
    rate = None if args.steering_rate_deg_s is None else math.radians(args.steering_rate_deg_s)
    result = measure_understeer_gradient(
        truth_model,
        vehicle.wheelbase,
        vehicle.steering_ratio,
        speed=args.speed_kph / 3.6,
        steering_rate=rate,
        duration=args.duration_s,
    )
    low, high = result.lateral_acceleration_range
    print(
        f"understeer gradient of {vehicle.name} on {args.truth}: "
        f"{result.understeer_gradient_deg_per_g:.3f} deg/g "
        f"(ramp steer at {3.6 * result.speed:.1f} km/h, fit over a_y {low:.2f}-{high:.2f} m/s^2, "
        f"{result.samples} samples, residual {result.residual_rms:.1e} rad)"
    )
    return 0
