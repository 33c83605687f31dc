"""The command-line arguments of ``truthsim tune`` (light: the tuner is imported when the
command runs, :mod:`truthsim.tuning.study`)."""

from __future__ import annotations

import argparse
from collections.abc import Callable


def add_command(
    sub, finite_number: Callable, whole_number: Callable, held_settings: Callable
) -> None:
    """The tune subcommand on the CLI's subparsers; ``held_settings(FILE, PAIRS)``: the CLI's
    reading of ``--settings`` and ``--set``."""
    p = sub.add_parser(
        "tune",
        help="tune an observer's declared settings on a log or a suite (extra 'tune': optuna)",
        names=("observers", "suites", "vehicles"),
    )
    p.add_argument("observer", help="registered observer name")
    p.add_argument("--on", required=True, help="a log file (CSV, Parquet, MDF4, ROS 2 bag) or "
                   "a suite (built-in name or YAML file)")  # fmt: skip
    p.add_argument("--channels", help="channel map YAML of the log (observers/logs/channels.py)")
    p.add_argument("--vehicle", help="built-in name or YAML file (required with a log)")
    p.add_argument("--trials", type=whole_number(1), default=100, help="trials in all")
    p.add_argument("--seed", type=whole_number(0), default=0, help="seed of the sampler")
    p.add_argument(
        "--objective", default="beta-rmse",
        help="beta-rmse (needs a sideslip truth), innovation-likelihood or nis-consistency "
        "(no truth)",
    )  # fmt: skip
    p.add_argument("--from-s", type=finite_number, help="span start [s, log time]")
    p.add_argument("--to-s", type=finite_number, help="span end [s, log time]")
    p.add_argument("--set", action="append", metavar="KEY=VALUE",
                   help="hold a setting at this value (it is not tuned)")  # fmt: skip
    p.add_argument("--settings", metavar="FILE", help="held settings from a settings YAML "
                   "(--set overrides it)")  # fmt: skip
    p.add_argument("--workers", type=whole_number(1), default=1,
                   help="parallel trial processes (reproducible only with 1)")  # fmt: skip
    p.add_argument("--blocks", type=whole_number(1), default=1,
                   help="score a trial over this many contiguous blocks of the span, as "
                   "--block-score says (default 1: the whole span)")  # fmt: skip
    p.add_argument("--block-score", default="mean-spread",
                   help="with --blocks: mean-spread (mean + std of the blocks' values) or "
                   "worst-regret (the largest loss in a block against the defaults)")  # fmt: skip
    p.add_argument("--measured-noise", action="store_true",
                   help="hold the measurement-noise settings (gyro, accelerometer) at the noise "
                   "measured on the tuning data (no truth), tune the rest")  # fmt: skip
    p.add_argument("--horizon-s", type=finite_number, metavar="H",
                   help="with innovation-likelihood: score the measurements H seconds apart, "
                   "each predicted H s ahead by the filter updated only with the ones before "
                   "(default: every sample's one-step prediction)")  # fmt: skip
    p.add_argument("--out", required=True, help="tuning folder (its storage: resumable)")
    p.add_argument("--force", action="store_true", help="write into --out even if truthsim "
                   "did not write it")  # fmt: skip
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")
    p.set_defaults(func=_cmd_tune, held_settings=held_settings)


def _cmd_tune(args: argparse.Namespace) -> int:
    import shlex
    import sys

    from truthsim.output.progress import Progress
    from truthsim.tuning.output_files import summary_lines
    from truthsim.tuning.study import require_optuna, tune

    require_optuna()
    held = args.held_settings(args.settings, args.set)
    command = shlex.join(["truthsim", *sys.argv[1:]])
    with Progress("trials", args.trials, quiet=args.quiet) as progress:
        result = tune(
            args.observer, args.on, out=args.out, objective=args.objective,
            trials=args.trials, seed=args.seed, vehicle=args.vehicle, channels=args.channels,
            from_s=args.from_s, to_s=args.to_s, settings=held, workers=args.workers,
            blocks=args.blocks, block_score=args.block_score,
            measured_noise=args.measured_noise, horizon_s=args.horizon_s, force=args.force,
            command=command,
            progress=lambda done, _total, label: progress.update(done, label),
        )  # fmt: skip
    print("\n".join(summary_lines(result)))
    return 0
