"""Start-up and log I/O of the command line (issue #6, part 4), whole processes:

* ``truthsim estimate`` (adaptive-ekf, paper-sedan) on a 1-hour 100 Hz log, 360 000 rows in
  the format ``truthsim simulate`` writes (the log and its ``true_`` columns, 20 in all):
  wall time (target ≤ 10 s) and peak memory of the process (≤ 600 MB);
* the same on a 6-minute log (36 000 rows): the 1-hour run may cost at most 11× as much
  (cost linear in the log's length);
* ``truthsim --help``: wall time (≤ 0.5 s).

The long logs repeat a simulated 10 s sine passing at 80 km/h (linear truth, seed 1) with
continuous time, so the observer sees 360 sine periods' worth of excitation. Each command runs
``--repeats`` times, best kept; memory is the process's own peak resident set (``wait4``).

    python benchmarks/io_speed.py [--repeats 3] [--json FILE]
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd
from _figures import at_most, report

import truthsim
from observers.logs.tables import with_truth
from truthsim.output.files import write_frame

HOUR_ROWS = 360_000
SHORT_ROWS = 36_000


def truthsim_command() -> list[str]:
    script = shutil.which("truthsim")
    return [script] if script else [sys.executable, "-m", "truthsim.cli"]


def timed(command: list[str], cwd: Path) -> tuple[float, float]:
    """(wall time [s], peak resident memory [MB]) of one run of ``command``."""
    start = time.perf_counter()
    process = subprocess.Popen(command, cwd=cwd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    _, status, usage = os.wait4(process.pid, 0)
    elapsed = time.perf_counter() - start
    if os.waitstatus_to_exitcode(status) != 0:
        raise SystemExit(f"{' '.join(command)} failed: {process.stderr.read().decode()}")
    return elapsed, usage.ru_maxrss / 1024.0  # Linux: kB


def best(command: list[str], cwd: Path, repeats: int) -> tuple[float, float]:
    runs = [timed(command, cwd) for _ in range(repeats)]
    return min(t for t, _ in runs), max(m for _, m in runs)


def write_long_log(rows: int, path: Path) -> None:
    """``rows`` samples: a 10 s sine passing (linear truth) repeated, time continuous."""
    truth = truthsim.simulate("sine-passing", speed_kph=80, duration_s=10, seed=1)
    period = with_truth(truthsim.measure(truth, seed=1), truth).iloc[:-1]
    repeats = -(-rows // len(period))
    log = pd.concat([period] * repeats, ignore_index=True).iloc[:rows]
    log["t [s]"] = np.arange(rows) * 0.01
    write_frame(log, path)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--json", help="also write the figures to this JSON file")
    args = parser.parse_args(argv)
    command = truthsim_command()
    with tempfile.TemporaryDirectory() as folder:
        work = Path(folder)
        for rows, name in ((HOUR_ROWS, "hour.csv"), (SHORT_ROWS, "short.csv")):
            write_long_log(rows, work / name)
        estimate = command + [
            "estimate", "--vehicle", "paper-sedan", "--observer", "adaptive-ekf",
            "--out", "estimates", "--log",
        ]  # fmt: skip
        best(estimate + ["short.csv"], work, 1)  # warm the file cache and the numba cache
        hour_time, hour_memory = best(estimate + ["hour.csv"], work, args.repeats)
        short_time, _ = best(estimate + ["short.csv"], work, args.repeats)
        help_time, _ = best(command + ["--help"], work, max(args.repeats, 5))
    figures = [
        at_most("estimate, 1-hour log (360 000 rows): wall time", hour_time, "s", 10.0),
        at_most("estimate, 1-hour log: peak memory", hour_memory, "MB", 600.0),
        at_most(
            "estimate: cost of a 10x longer log (360 000 / 36 000 rows)",
            hour_time / short_time,
            "x",
            11.0,
        ),  # fmt: skip
        at_most("truthsim --help: wall time", help_time, "s", 0.5),
    ]
    return report("log I/O and start-up (benchmarks/io_speed.py)", figures, args.json)


if __name__ == "__main__":
    sys.exit(main())
