"""Every tunable built-in observer tuned on the first half of the shared real log, scored on
the second half (docs/guide/tuning.md, "On the real log").

    python benchmarks/tune_real_log.py [--trials 100] [--work DIR] [OBSERVER ...]
    python benchmarks/tune_real_log.py --objective innovation-likelihood [OBSERVER ...]
    python benchmarks/tune_real_log.py --score-only [OBSERVER ...]   # the committed files

The log (``examples/real-log/data/stanford_track_20140222_part1.csv``) spans t = 149.99 to
399.99 s at 0.01 s. First half: ``--from-s 149.99 --to-s 274.99`` (12501 samples); second
half: ``--from-s 275.0 --to-s 399.99`` (12500 samples), the leaderboard suite's two log cases.
Spans are inclusive; each run starts from the observer's prior at the span's first sample and
is scored after its first second.

For each observer, two ``truthsim tune`` commands on the first half (``beta-rmse``, against
the log's INS sideslip; ``innovation-likelihood``, no truth), each with the method's options
(:data:`METHOD`, docs/guide/tuning.md "On the real log"), each timed, then the β RMSE
on the second half at the defaults and at both tuned settings. The tuned settings files are
copied to ``benchmarks/suites/tuned/OBSERVER.OBJECTIVE.yaml`` with their command in the
header. Prints the table (Markdown) and the timings. One core per tuning.
"""

from __future__ import annotations

import argparse
import math
import os
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
LOG = "examples/real-log/data/stanford_track_20140222_part1.csv"
CHANNELS = "examples/real-log/stanford-track.channels.yaml"
VEHICLE = "stanford-track-car"
FIRST_HALF = ("149.99", "274.99")
SECOND_HALF = (275.0, 399.99)
OBSERVERS = (
    "adaptive-ekf", "fixed-ekf", "adaptive-ekf-zoh", "dugoff-ekf", "track-ekf", "ukf", "track-ukf",
)  # fmt: skip
OBJECTIVES = ("beta-rmse", "innovation-likelihood")
#: the tuning method of each objective, chosen on the first half alone (docs/guide/tuning.md)
METHOD = {
    "beta-rmse": ["--blocks", "5", "--block-score", "worst-regret"],
    "innovation-likelihood": ["--horizon-s", "3"],
}
TUNED = ROOT / "benchmarks" / "suites" / "tuned"


def tune_command(observer: str, objective: str, trials: int, out: Path) -> list[str]:
    return [
        "truthsim", "tune", observer, "--on", LOG, "--channels", CHANNELS,
        "--vehicle", VEHICLE, "--trials", str(trials), "--seed", "1",
        "--objective", objective, "--from-s", FIRST_HALF[0], "--to-s", FIRST_HALF[1],
        *METHOD[objective], "--quiet", "--out", str(out),
    ]  # fmt: skip


def publish(out: Path, observer: str, objective: str) -> Path:
    """Copy the tuning folder's best settings to benchmarks/suites/tuned/, with a header."""
    text = (ROOT / out / "best-settings.yaml").read_text()
    target = TUNED / f"{observer}.{objective}.yaml"
    target.write_text(
        f"# Tuned on the FIRST HALF of the shared real log only (t = 149.99-274.99 s of "
        f"{LOG});\n# scored on the second half in docs/guide/tuning.md "
        f"(python benchmarks/tune_real_log.py).\n" + text
    )
    return target


def main() -> int:
    from truthsim.config import read_settings_file
    from truthsim.tuning import score_settings

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("observers", nargs="*", default=list(OBSERVERS))
    parser.add_argument("--trials", type=int, default=100)
    parser.add_argument("--work", default="truthsim-tunings", help="the tuning folders")
    parser.add_argument(
        "--objective", action="append", choices=OBJECTIVES, dest="objectives",
        help="tune for this objective only (repeatable; default: both); the other's "
        "committed settings file is scored",
    )  # fmt: skip
    parser.add_argument(
        "--score-only", action="store_true",
        help="no tuning: score the settings files in benchmarks/suites/tuned (both halves, "
        "β RMSE, innovation likelihood and NIS consistency)",
    )  # fmt: skip
    parser.add_argument(
        "--publish-only", action="store_true",
        help="no tuning: copy the tuning folders' best settings in --work to "
        "benchmarks/suites/tuned, then --score-only",
    )  # fmt: skip
    args = parser.parse_args()
    work = Path(args.work)
    if args.publish_only:
        for observer in args.observers:
            for objective in OBJECTIVES:
                publish(work / f"{observer}.{objective}", observer, objective)
    if args.score_only or args.publish_only:
        return score_only(args.observers)
    work = Path(args.work)  # relative to the repository: the headers name it so
    TUNED.mkdir(parents=True, exist_ok=True)
    rows, timings = [], []
    for observer in args.observers:
        scores = {}
        second = {"from_s": SECOND_HALF[0], "to_s": SECOND_HALF[1]}
        common = {"vehicle": VEHICLE, "channels": ROOT / CHANNELS, **second}
        scores["defaults"] = score_settings(observer, ROOT / LOG, **common)
        for objective in OBJECTIVES:
            if objective not in (args.objectives or OBJECTIVES):
                settings = read_settings_file(TUNED / f"{observer}.{objective}.yaml")
                scores[objective] = score_settings(observer, ROOT / LOG, settings=settings,
                                                   **common)  # fmt: skip
                continue
            out = work / f"{observer}.{objective}"
            command = tune_command(observer, objective, args.trials, out)
            started = time.perf_counter()
            subprocess.run(command, cwd=ROOT, check=True)
            seconds = time.perf_counter() - started
            timings.append((observer, objective, seconds, os.getloadavg()[0]))
            settings = read_settings_file(publish(out, observer, objective))
            scores[objective] = score_settings(observer, ROOT / LOG, settings=settings, **common)
            print(f"{observer} {objective}: {seconds:.1f} s; second-half β RMSE "
                  f"{scores[objective]:.4f} deg", file=sys.stderr, flush=True)  # fmt: skip
        rows.append((observer, scores))
    print("| observer | defaults [deg] | tuned, beta-rmse [deg] | tuned, innovation-likelihood "
          "[deg] | likelihood / beta-rmse |")  # fmt: skip
    print("|---|---:|---:|---:|---:|")
    for observer, s in rows:
        ratio = s["innovation-likelihood"] / s["beta-rmse"]
        print(f"| {observer} | {s['defaults']:.3f} | {s['beta-rmse']:.3f} | "
              f"{s['innovation-likelihood']:.3f} | {ratio:.2f} |")  # fmt: skip
    print()
    for observer, objective, seconds, load in timings:
        print(f"tune {observer} {objective}, {args.trials} trials on 125 s: {seconds:.0f} s "
              f"(load average {load:.1f} at its end)")  # fmt: skip
    return 0


def score_only(observers: list[str]) -> int:
    """The table of every settings file on both halves, each objective (the likelihood also
    at the horizon of :data:`METHOD`), and the second half's β RMSE summary."""
    from truthsim.config import read_settings_file
    from truthsim.errors import ConfigError
    from truthsim.tuning import score_settings

    def score(observer: str, settings: dict, span: tuple[float, float], objective: str) -> float:
        objective, _, horizon = objective.partition(" --horizon-s ")
        try:
            return score_settings(
                observer, ROOT / LOG, vehicle=VEHICLE, channels=ROOT / CHANNELS,
                settings=settings, from_s=span[0], to_s=span[1], objective=objective,
                horizon_s=float(horizon) if horizon else None,
            )  # fmt: skip
        except ConfigError:  # the run diverged: no score
            return math.nan

    halves = {"first": (float(FIRST_HALF[0]), float(FIRST_HALF[1])), "second": SECOND_HALF}
    summary = []
    objectives = ("beta-rmse", "innovation-likelihood", "innovation-likelihood --horizon-s 3",
                  "nis-consistency")  # fmt: skip
    print("| observer | settings | " + " | ".join(
        f"{o}, {h} half" for h in halves for o in objectives) + " |")  # fmt: skip
    print("|---|---|" + "---:|" * (len(halves) * len(objectives)))
    for observer in observers:
        for tag in ("defaults", *OBJECTIVES):
            path = TUNED / f"{observer}.{tag}.yaml"
            settings = {} if tag == "defaults" else read_settings_file(path)
            values = [score(observer, settings, span, o) for span in halves.values()
                      for o in objectives]  # fmt: skip
            summary.append((observer, tag, values[len(objectives)]))
            print(f"| {observer} | {tag} | " + " | ".join(f"{v:.3f}" for v in values) + " |")
    print("\nβ RMSE on the second half [deg]:\n")
    print("| observer | defaults | tuned, beta-rmse | tuned, innovation-likelihood (no truth) | "
          "likelihood-tuned / beta-tuned |")  # fmt: skip
    print("|---|---:|---:|---:|---:|")
    for observer in observers:
        s = {tag: value for name, tag, value in summary if name == observer}
        ratio = s["innovation-likelihood"] / s["beta-rmse"]
        print(f"| {observer} | {s['defaults']:.3f} | {s['beta-rmse']:.3f} | "
              f"{s['innovation-likelihood']:.3f} | {ratio:.2f} |")  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
