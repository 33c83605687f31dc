"""The ``truthsim`` command line: load -> validate -> call the library -> write a table.

    truthsim bench [--suite NAME|FILE] [--out DIR] [--seed N ...] [--observer NAME ...] [--yes]
    truthsim observers [--settings NAME]
    truthsim truth-models
    truthsim simulate --maneuver TYPE|FILE [-p KEY=VALUE ...] [--truth NAME] [--vehicle V]
                      [--seed N] [--road-friction MU] --out FILE.csv|FILE.parquet
    truthsim estimate --log FILE [--channels MAP.yaml] --vehicle V --observer NAME
                      [--settings FILE] [--set KEY=VALUE ...] [--strict] [--smooth]
                      [--no-figures] --out DIR
    truthsim understeer [--truth NAME] [--vehicle V] [--speed-kph U]
    truthsim replay --log FILE [--channels MAP] --vehicle V [--from-s A --to-s B] --out DIR
    truthsim calibrate --log FILE [--channels MAP] --vehicle V --fit NAME,... --out CAR.yaml
    truthsim train --data SUITE|STUDY|LOG [--channels MAP] [--vehicle V] [--from-s A --to-s B]
                   [--window-s W] [--seed S] --out MODEL.joblib
    truthsim study NAME|FILE [--out DIR] [--workers N] [--dask ADDRESS|local] [--restart] [--yes]
    truthsim tune OBSERVER --on SUITE|LOG [--channels MAP] [--vehicle V] --trials N --seed S
                  --objective beta-rmse|innovation-likelihood|nis-consistency
                  [--from-s A --to-s B] [--workers K] --out DIR

Errors the user can fix (a bad file, an unknown name, a malformed log) print one line naming
what is wrong and exit with status 2; nothing half-written is left behind. An observer whose
run diverged (``truthsim estimate``; observers/truth_free/divergence.py) is one line naming the
sample and
the reason, exit status 3, nothing scored or written.
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Callable

from truthsim.cli_commands import (
    cmd_bench,
    cmd_estimate,
    cmd_observers,
    cmd_simulate,
    cmd_study,
    cmd_train,
    cmd_truth_models,
    cmd_understeer,
    held_settings,
)

EXIT_USAGE = 2
#: the observer's run diverged (observers/truth_free/divergence.py): nothing was scored or written
EXIT_DIVERGED = 3


def _user_errors() -> tuple[type[BaseException], ...]:
    from observers.base import ObserverSettingsError
    from observers.estimators.rts import SmoothingError
    from observers.installed import UnknownObserverError
    from observers.logs.tables import LogError
    from truthsim.errors import TruthsimError

    errors: list[type[BaseException]] = [
        TruthsimError,
        SmoothingError,
        LogError,
        ObserverSettingsError,
        UnknownObserverError,
    ]
    try:
        from tyres.tir import TirError
    except ImportError:  # pragma: no cover - tyres without a TirError base
        pass
    else:
        errors.append(TirError)
    return tuple(errors)


def _whole_number(minimum: int) -> Callable[[str], int]:
    """An argparse type: an integer >= ``minimum``."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"{text!r}: expected an integer >= {minimum}"
            ) from None
        if value < minimum:
            raise argparse.ArgumentTypeError(f"{text!r}: expected an integer >= {minimum}")
        return value

    return parse


#: a seed (>= 0) and a number of worker processes (>= 1)
_seed, _workers = _whole_number(0), _whole_number(1)


def _road_friction(text: str) -> float:
    """An argparse type: a road friction (truthsim.models.base.checked_road_friction)."""
    from truthsim.errors import ConfigError
    from truthsim.models.base import checked_road_friction

    try:
        return checked_road_friction(_finite_number(text), "road friction")
    except ConfigError as error:
        raise argparse.ArgumentTypeError(str(error)) from None


def _finite_number(text: str) -> float:
    """An argparse type: a finite number (Python's float syntax, e.g. 8e1)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: expected a number") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"{text!r}: expected a finite number")
    return value


class _HelpFormatter(argparse.RawDescriptionHelpFormatter):
    """Each option's default in its help (when it has one worth saying); the epilog's lines
    kept as they are."""

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        default = action.default
        if action.option_strings and default not in (None, False, argparse.SUPPRESS):
            if "%(default)" not in text:
                text += " (default: %(default)s)"
        return text


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser whose help ends with the valid names (suites, manoeuvre types, truth
    models, observers, vehicles), looked up only when the help is shown."""

    def __init__(self, *args, names: tuple[str, ...] = (), **kwargs) -> None:
        kwargs.setdefault("formatter_class", _HelpFormatter)
        super().__init__(*args, **kwargs)
        self.names = names

    def format_help(self) -> str:
        if self.names:
            self.epilog = "\n".join(
                f"{kind}: {', '.join(_valid_names(kind))}" for kind in self.names
            )
        return super().format_help()


def _valid_names(kind: str) -> list[str]:
    if kind == "suites":
        from truthsim.pipeline.suite import builtin_suites

        return builtin_suites()
    if kind == "studies":
        from truthsim.study.design import builtin_studies

        return builtin_studies()
    if kind == "manoeuvre types":
        from maneuvers import MANEUVER_TYPES

        return list(MANEUVER_TYPES)
    if kind == "truth models":
        from truthsim.models.registry import truth_model_names

        return truth_model_names()
    if kind == "observers":
        from observers.installed import observer_names

        return observer_names()
    from truthsim.vehicle import builtin_vehicles

    return [*builtin_vehicles(), "or a vehicle YAML file"]


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="truthsim",
        description="Truth-model vehicle simulator and observer benchmark.",
    )
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    bench = sub.add_parser(
        "bench",
        help="run a benchmark suite and write a report folder",
        names=("suites", "observers"),
    )
    bench.add_argument("--suite", default="paper-linear", help="built-in name or YAML file")
    bench.add_argument("--out", help="report folder (default truthsim-results/SUITE)")
    bench.add_argument(
        "--seed", type=_seed, nargs="+", action="extend",
        help="seed(s) >= 0, distinct, overriding the suite's (--seed 1 2 or --seed 1 --seed 2)",
    )  # fmt: skip
    bench.add_argument("--observer", nargs="+", help="run only these observers (label or name)")
    bench.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    bench.add_argument(
        "--force", action="store_true",
        help="write into --out even if truthsim did not write it (or another kind of run did); "
        "files truthsim did not write are never deleted",
    )  # fmt: skip
    bench.add_argument("--quiet", action="store_true", help="no progress on stderr")
    bench.add_argument(
        "--yes", action="store_true",
        help="run a suite over the size limits (more than 100 000 truth runs or 1e8 samples)",
    )  # fmt: skip
    bench.add_argument(
        "--batched",
        action="store_true",
        help="run the (case, seed) runs together (the 7-DOF truths then agree with single "
        "runs within the integration tolerance)",
    )
    bench.set_defaults(func=cmd_bench)

    study = sub.add_parser(
        "study",
        help="run a regime study (factors x levels x seeds) and write its report",
        names=("studies",),
    )
    study.add_argument("study", help="built-in study name or YAML file")
    study.add_argument("--out", help="study folder (default truthsim-studies/STUDY)")
    study.add_argument("--workers", type=_workers, help="worker processes (default: every core)")
    study.add_argument(
        "--dask",
        metavar="ADDRESS",
        help="run on Dask: 'local' starts a LocalCluster of --workers processes, "
        "tcp://HOST:PORT joins a running scheduler (extra 'dask')",
    )
    study.add_argument(
        "--restart", action="store_true", help="discard the stored runs and start again"
    )
    study.add_argument(
        "--force", action="store_true",
        help="write into --out even if truthsim did not write it; files truthsim did not "
        "write are never deleted",
    )  # fmt: skip
    study.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    study.add_argument("--quiet", action="store_true", help="no progress on stderr")
    study.add_argument(
        "--yes", action="store_true",
        help="run a study over the size limits (more than 100 000 truth runs or 1e8 samples)",
    )  # fmt: skip
    study.set_defaults(func=cmd_study)

    observers = sub.add_parser(
        "observers", help="list the registered observers, or one observer's settings"
    )
    observers.add_argument(
        "--settings", metavar="NAME",
        help="print the observer's settings: default, bounds, unit, tuning range and scale",
    )  # fmt: skip
    observers.set_defaults(func=cmd_observers)

    truth_models = sub.add_parser("truth-models", help="list the registered truth models")
    truth_models.set_defaults(func=cmd_truth_models)

    simulate = sub.add_parser(
        "simulate",
        help="run a truth model on a manoeuvre",
        names=("manoeuvre types", "truth models", "vehicles"),
    )
    simulate.add_argument("--maneuver", required=True, help="manoeuvre type or YAML spec file")
    simulate.add_argument("-p", "--param", action="append", help="manoeuvre KEY=VALUE")
    simulate.add_argument("--truth", default="linear-single-track", help="truth model name")
    simulate.add_argument("--vehicle", default="paper-sedan", help="built-in name or YAML file")
    simulate.add_argument(
        "--seed", type=_seed, default=1, help="seed >= 0 of the noise (as the suites)"
    )
    simulate.add_argument(
        "--road-friction", type=_road_friction, default=1.0,
        help="road grip relative to the tyre data, > 0 (two-track-7dof only; default 1)",
    )  # fmt: skip
    bank = simulate.add_mutually_exclusive_group()
    bank.add_argument(
        "--road-bank-angle-deg", type=float, default=None,
        help="constant road bank [deg], positive: the road's right side lower (two-track-7dof)",
    )  # fmt: skip
    bank.add_argument(
        "--road-bank-trace", default=None,
        help="CSV of the road bank over time: columns 't [s]', 'road_bank_angle [deg]'",
    )  # fmt: skip
    simulate.add_argument(
        "--sensor", action="append", metavar="KEY=VALUE",
        help="sensor error over the vehicle file's sensors: section (keys as a suite's "
        "sensors, e.g. gyro_latency_s=0.02); the log's true_sideslip carries the "
        "sideslip_reference_* error",
    )  # fmt: skip
    simulate.add_argument(
        "--body-disturbance", action="append", metavar="KEY=VALUE",
        help="the truth's body disturbance, a lateral force and a yaw moment as Gauss-Markov "
        "processes (two-track-7dof; keys lateral_force_std_n, lateral_force_time_s, "
        "yaw_moment_std_n_m, yaw_moment_time_s as a suite's body_disturbance; default none)",
    )  # fmt: skip
    simulate.add_argument("--out", required=True, help="output file, .csv, .csv.gz or .parquet")
    simulate.add_argument("--quiet", action="store_true", help="no progress on stderr")
    simulate.set_defaults(func=cmd_simulate)

    estimate = sub.add_parser(
        "estimate", help="run an observer on a measurement log", names=("observers", "vehicles")
    )
    estimate.add_argument(
        "--log",
        required=True,
        help="CSV, .csv.gz, Parquet or MDF4 (.mf4) log, or a ROS 2 bag (.mcap, .db3 or its "
        "folder; observers/logs/tables.py, observers/logs/sources.py, observers/logs/ros_bags.py)",
    )
    estimate.add_argument(
        "--channels",
        help="channel map YAML: the log's channel names, units, signs "
        "(observers/logs/channels.py); not needed when the channels carry our names and units",
    )
    estimate.add_argument(
        "--strict", action="store_true", help="plausibility warnings are errors too"
    )
    estimate.add_argument(
        "--no-figures", action="store_true", help="skip the NIS figure (OBSERVER_nis.png)"
    )
    estimate.add_argument("--vehicle", required=True, help="built-in name or YAML file")
    estimate.add_argument("--observer", required=True, help="registered observer name")
    estimate.add_argument(
        "--settings", metavar="FILE",
        help="observer settings YAML (as truthsim tune writes: best-settings.yaml)",
    )  # fmt: skip
    estimate.add_argument(
        "--set", action="append", help="observer setting KEY=VALUE (overrides --settings)"
    )
    estimate.add_argument("--out", default="truthsim-estimates", help="output folder")
    estimate.add_argument(
        "--force", action="store_true",
        help="write into --out even if truthsim did not write it (or another kind of run did); "
        "files truthsim did not write are never deleted",
    )  # fmt: skip
    estimate.add_argument("--quiet", action="store_true", help="no progress on stderr")
    estimate.add_argument(
        "--smooth",
        action="store_true",
        help="offline RTS smoother over the whole log (EKF-type observers; "
        "observers/estimators/rts.py)",
    )
    estimate.set_defaults(func=cmd_estimate)

    from truthsim.twin.arguments import add_commands as add_twin_commands

    add_twin_commands(sub, _finite_number, _seed)

    train = sub.add_parser(
        "train",
        help="train the learned-sideslip observer on simulated runs or a log (extra 'learn')",
        names=("suites", "vehicles"),
    )
    train.add_argument(
        "--data", required=True,
        help="built-in suite or study name, a suite or study YAML file, or a log with a "
        "sideslip truth channel",
    )  # fmt: skip
    train.add_argument("--channels", help="channel map YAML of a log (observers/logs/channels.py)")
    train.add_argument(
        "--vehicle", help="built-in name or YAML file (a log's; a suite's or study's instead of "
        "its own)",
    )  # fmt: skip
    train.add_argument("--from-s", type=_finite_number, help="log span start [s, log time]")
    train.add_argument("--to-s", type=_finite_number, help="log span end [s, log time]")
    train.add_argument(
        "--window-s", type=_finite_number, default=2.0, help="length of the causal window [s]"
    )
    train.add_argument("--seed", type=_seed, default=0, help="seed of the regressor")
    train.add_argument("--out", required=True, help="model file to write (.joblib)")
    train.add_argument("--quiet", action="store_true", help="no progress on stderr")
    train.set_defaults(func=cmd_train)

    from truthsim.tuning.arguments import add_command as add_tune_command

    add_tune_command(sub, _finite_number, _whole_number, held_settings)

    understeer = sub.add_parser(
        "understeer",
        help="measure the understeer gradient with a ramp steer (ISO 4138)",
        names=("truth models", "vehicles"),
    )
    understeer.add_argument("--truth", default="two-track-7dof", help="truth model name")
    understeer.add_argument("--vehicle", default="paper-sedan", help="built-in name or YAML file")
    understeer.add_argument(
        "--speed-kph", type=_finite_number, default=80.0, help="constant speed [km/h]"
    )
    understeer.add_argument(
        "--steering-rate-deg-s",
        type=_finite_number,
        help="steering-wheel rate of the ramp [deg/s] (default: the slowest that reaches 0.3 g)",
    )
    understeer.add_argument(
        "--duration-s", type=_finite_number, default=6.0, help="length of the run [s]"
    )
    understeer.set_defaults(func=cmd_understeer)
    return parser


#: the exit status of a command stopped by Ctrl-C (128 + SIGINT, as a shell reports it)
EXIT_INTERRUPTED = 130


def _divergence_error() -> type[BaseException]:
    from observers.truth_free.divergence import DivergenceError

    return DivergenceError


def main(argv: list[str] | None = None) -> int:
    # the error classes are imported only when an error reaches here (an except clause's
    # expression is evaluated then): `truthsim --help` stays free of pandas and numpy
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except KeyboardInterrupt as exc:  # a study's says how many points it stored
        print(f"truthsim {args.command}: {exc or 'interrupted; nothing written'}",
              file=sys.stderr)  # fmt: skip
        return EXIT_INTERRUPTED
    except _divergence_error() as exc:
        print(f"truthsim {args.command}: error: {exc}", file=sys.stderr)
        return EXIT_DIVERGED
    except _user_errors() as exc:
        print(f"truthsim {args.command}: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except OSError as exc:  # a path that cannot be read or written (/proc, a folder, ...)
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"truthsim {args.command}: error: {where}{exc.strerror or exc}", file=sys.stderr)
        return EXIT_USAGE


if __name__ == "__main__":
    sys.exit(main())
