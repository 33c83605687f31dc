"""Everyday speed (issue #6, part 5), whole processes:

* the README's main job, ``truthsim bench`` on the default suite with its figures, in a new
  folder: wall time (target ≤ 30 s);
* ``truthsim estimate --observer track-ekf --smooth`` on an hour of log (360 000 rows,
  :func:`io_speed.write_long_log`), after a run on a short log has filled the compile
  cache: wall time (target ≤ 10 s, issue #15);
* the default test run, ``pytest`` in the repository (slow end-to-end tests deselected, as
  the README's test command runs it): wall time (≤ 120 s).

Each runs ``--repeats`` times, best kept (the first bench also fills the numba cache).

    python benchmarks/everyday.py [--repeats 1] [--skip-pytest] [--json FILE]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

from _figures import at_most, report
from io_speed import HOUR_ROWS, SHORT_ROWS, best, truthsim_command, write_long_log

ROOT = Path(__file__).resolve().parents[1]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=1)
    parser.add_argument("--skip-pytest", action="store_true")
    parser.add_argument("--json", help="also write the figures to this JSON file")
    args = parser.parse_args(argv)
    figures = []
    with tempfile.TemporaryDirectory() as folder:
        bench = truthsim_command() + ["bench"]
        best(bench, Path(folder), 1)  # a first run fills the compile cache
        bench_time, _ = best(bench, Path(folder), args.repeats)
    figures.append(at_most("truthsim bench (default suite, with figures)", bench_time, "s", 30))
    with tempfile.TemporaryDirectory() as folder:
        work = Path(folder)
        for rows, name in ((HOUR_ROWS, "hour.csv"), (SHORT_ROWS, "short.csv")):
            write_long_log(rows, work / name)
        smooth = truthsim_command() + [
            "estimate", "--vehicle", "paper-sedan", "--observer", "track-ekf", "--smooth",
            "--quiet", "--force", "--out", "estimates", "--log",
        ]  # fmt: skip
        best(smooth + ["short.csv"], work, 1)  # fills the compile cache
        smooth_time, _ = best(smooth + ["hour.csv"], work, args.repeats)
    figures.append(at_most("estimate track-ekf --smooth, 1-hour log: wall time", smooth_time,
                           "s", 10.0))  # fmt: skip
    if not args.skip_pytest:
        pytest_time, _ = best([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider"],
                              ROOT, args.repeats)  # fmt: skip
        figures.append(at_most("pytest (default run)", pytest_time, "s", 120))
    return report("everyday speed (benchmarks/everyday.py)", figures, args.json)


if __name__ == "__main__":
    sys.exit(main())
