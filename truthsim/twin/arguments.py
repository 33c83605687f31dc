"""The command-line arguments of ``truthsim replay`` and ``truthsim calibrate`` (light: the
commands' modules are imported when a command runs, :mod:`truthsim.twin.commands`)."""

from __future__ import annotations

import argparse
from collections.abc import Callable


def _run(name: str) -> Callable[[argparse.Namespace], int]:
    def run(args: argparse.Namespace) -> int:
        from truthsim.twin import commands

        return getattr(commands, name)(args)

    return run


def _names(text: str) -> list[str]:
    """An argparse type: one observer name, or several separated by commas."""
    names = [name.strip() for name in text.split(",")]
    if not all(names):
        raise argparse.ArgumentTypeError(f"{text!r}: expected observer names separated by commas")
    return names


def add_commands(sub, finite_number: Callable[[str], float], seed: Callable[[str], int]) -> None:
    """The replay, calibrate and transfer subcommands on the CLI's subparsers;
    ``finite_number`` and ``seed`` (an integer >= 0): the CLI's argparse types."""
    for command, help_text in (
        ("replay", "drive the 7-DOF twin with a log's measured steer and speed, compare"),
        ("calibrate", "fit the twin's parameters to a log's yaw rate and a_y"),
        ("transfer", "run the observers on a log and on its twin, compare their verdicts"),
    ):
        p = sub.add_parser(command, help=help_text, names=("vehicles",))
        p.add_argument("--log", required=True, help="CSV, Parquet or MDF4 log")
        p.add_argument("--channels", help="channel map YAML (observers/logs/channels.py)")
        p.add_argument("--vehicle", required=True, help="built-in name or YAML file")
        p.add_argument("--from-s", type=finite_number, help="span start [s, log time]")
        p.add_argument("--to-s", type=finite_number, help="span end [s, log time]")
        if command in ("replay", "transfer"):
            p.add_argument("--seed", type=seed, default=1, help="seed of the twin log's noise "
                           "and disturbance draws (default 1)")  # fmt: skip
        if command == "transfer":
            p.add_argument("--observer", action="extend", type=_names,
                           help="observer, repeated or comma-separated (default: every one "
                           "that runs on its defaults)")  # fmt: skip
            p.add_argument("--out", required=True, help="output folder")
            p.add_argument("--force", action="store_true", help="replace --out even if "
                           "truthsim did not write it")  # fmt: skip
            p.set_defaults(func=_run("cmd_transfer"))
        elif command == "replay":
            p.add_argument(
                "--truth", default="two-track-7dof", help="truth model (two-track-7dof only)"
            )
            p.add_argument("--out", required=True, help="output folder")
            p.add_argument("--force", action="store_true", help="replace --out even if "
                           "truthsim did not write it")  # fmt: skip
            p.add_argument("--no-figures", action="store_true", help="skip replay.png")
            p.set_defaults(func=_run("cmd_replay"))
        else:
            p.add_argument("--fit", required=True, help="parameters, comma-separated "
                           "(docs/guide/twin.md lists them)")  # fmt: skip
            p.add_argument("--start", help="initial values NAME=VALUE,... (default: vehicle's)")
            p.add_argument(
                "--loss", default="linear", help="linear, soft_l1, huber, cauchy or arctan"
            )
            p.add_argument("--stiffness-from-vehicle", action="store_true",
                           help="set each axle's tyre cornering stiffness to the vehicle "
                           "file's cornering_stiffness_front/_rear (a "
                           "cornering_stiffness_factor_* fits it relative to that)")  # fmt: skip
            p.add_argument("--coloured-sensor-error", action="store_true",
                           help="give the twin's gyro and accelerometer a Gauss-Markov error "
                           "estimated from the calibration residuals")  # fmt: skip
            p.add_argument("--steer-disturbance", action="store_true",
                           help="give the twin an unmodelled front lateral-force disturbance "
                           "(a steer angle the steer sensor does not read) for its replays, "
                           "estimated from the yaw-rate residual")  # fmt: skip
            p.add_argument("--body-disturbance", action="store_true",
                           help="give the twin an unmodelled lateral force at the CG and yaw "
                           "moment in its body equations for its replays, estimated from the "
                           "yaw-rate and lateral-acceleration residuals")  # fmt: skip
            p.add_argument("--validate-from-s", type=finite_number, help="validation start")
            p.add_argument("--validate-to-s", type=finite_number, help="validation end")
            p.add_argument("--name", help="the calibrated vehicle's name (default: file stem)")
            p.add_argument("--out", required=True, help="vehicle YAML to write")
            p.set_defaults(func=_run("cmd_calibrate"))
