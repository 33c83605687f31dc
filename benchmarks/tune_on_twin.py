"""Tuning without the car's sideslip, on its twin: every tunable built-in observer tuned by
``beta-rmse`` against the *twin's* truth on the twin's replay of the shared real log's first
half, then scored on the real second half against the INS sideslip (docs/guide/tuning.md,
"Tuning on the twin").

    python benchmarks/tune_on_twin.py [--trials 100] [--seeds 1 2 3] [--work DIR] [OBSERVER ...]

The steps, each a ``truthsim`` command (printed as it runs):

1. ``truthsim calibrate`` of the 7-DOF twin on the first half (t = 149.99-274.99 s) to the
   measured yaw rate and lateral acceleration only, with the shipped twin's fitted set
   (``truthsim/vehicles/stanford-track-car.yaml``) and ``--body-disturbance`` (the unmodelled
   lateral force and yaw moment estimated from the r and a_y residuals);
2. ``truthsim replay --seed S`` of the first half on that twin: the real driver's steer and
   speed, the twin's virtual sensors, its simulated sideslip as the truth (``twin.csv``);
3. ``truthsim tune OBSERVER --on twin.csv --objective beta-rmse --blocks 5 --block-score
   worst-regret`` (the method of ``tune_real_log.py``), 100 trials, seed 1;
4. the tuned settings scored on the real second half (β RMSE against the log's sideslip),
   beside the defaults and the settings tuned on the real first half's own sideslip
   (``benchmarks/suites/tuned/OBSERVER.beta-rmse.yaml``).

No measured sideslip enters steps 1-3: what a user without an INS can do on their own car.
Prints the table (Markdown). A tuned setting whose run diverges on the second half scores NaN,
and so does every observer of a seed whose disturbed replay leaves the drive (the twin loses
control: the replay's message says where).
"""

from __future__ import annotations

import argparse
import math
import subprocess
import sys
from pathlib import Path

from tune_real_log import CHANNELS, FIRST_HALF, LOG, OBSERVERS, ROOT, SECOND_HALF, TUNED, VEHICLE

#: the shipped twin's fitted set (truthsim/vehicles/stanford-track-car.yaml's header)
FIT = (
    "friction_scale,roll_stiffness_front_share,cornering_stiffness_factor_front,"
    "steer_angle_offset_deg,gyro_bias_deg_s,accelerometer_bias_m_s2,latency_s,"
    "roll_gradient_deg_per_g,steer_angle_braking_offset_deg_per_m_s2,"
    "longitudinal_stiffness_scale_rear,yaw_inertia"
)
START_VEHICLE = "examples/real-log/stanford-track-car-initial.yaml"


def run(command: list[str]) -> None:
    print("$ " + " ".join(command), file=sys.stderr, flush=True)
    subprocess.run(command, cwd=ROOT, check=True, stdout=subprocess.DEVNULL)


def main() -> int:
    from truthsim.config import read_settings_file
    from truthsim.errors import ConfigError
    from truthsim.tuning import score_settings

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("observers", nargs="*", default=list(OBSERVERS))
    parser.add_argument("--trials", type=int, default=100)
    parser.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3],
                        help="the replay's seeds (its sensor noise and disturbance draws)")
    parser.add_argument("--work", default="truthsim-tunings/on-twin", help="the working folder")
    args = parser.parse_args()
    work = Path(args.work)
    twin = work / "twin-first-half" / "stanford-track-car-first-half.yaml"
    if not (ROOT / twin).is_file():
        run(["truthsim", "calibrate", "--log", LOG, "--channels", CHANNELS, "--vehicle",
             START_VEHICLE, "--stiffness-from-vehicle", "--fit", FIT,
             "--start", "friction_scale=1.1,roll_gradient_deg_per_g=1.0",
             "--from-s", FIRST_HALF[0], "--to-s", FIRST_HALF[1], "--body-disturbance",
             "--name", "stanford-track-car", "--out", str(twin)])  # fmt: skip

    def second_half(observer: str, settings: dict) -> float:
        try:
            return score_settings(observer, ROOT / LOG, vehicle=VEHICLE, channels=ROOT / CHANNELS,
                                  settings=settings, from_s=SECOND_HALF[0],
                                  to_s=SECOND_HALF[1])  # fmt: skip
        except ConfigError:  # the run diverged: no score
            return math.nan

    scores: dict[str, list[float]] = {observer: [] for observer in args.observers}
    for seed in args.seeds:
        replay = work / f"replay-seed-{seed}"
        try:
            run(["truthsim", "replay", "--log", LOG, "--channels", CHANNELS, "--vehicle",
                 str(twin), "--from-s", FIRST_HALF[0], "--to-s", FIRST_HALF[1], "--seed",
                 str(seed), "--no-figures", "--force", "--out", str(replay)])  # fmt: skip
        except subprocess.CalledProcessError:  # the disturbed twin left the drive: no log
            print(f"seed {seed}: the replay stopped (its message above); no tuning",
                  file=sys.stderr)  # fmt: skip
            for observer in args.observers:
                scores[observer].append(math.nan)
            continue
        for observer in args.observers:
            out = work / f"{observer}.seed-{seed}"
            run(["truthsim", "tune", observer, "--on", str(replay / "twin.csv"), "--vehicle",
                 VEHICLE, "--trials", str(args.trials), "--seed", "1", "--objective",
                 "beta-rmse", "--blocks", "5", "--block-score", "worst-regret", "--quiet",
                 "--force", "--out", str(out)])  # fmt: skip
            settings = read_settings_file(ROOT / out / "best-settings.yaml")
            scores[observer].append(second_half(observer, settings))
    header = " | ".join(f"tuned on the twin, seed {seed} (ratio)" for seed in args.seeds)
    print(f"| observer | defaults | tuned on the real first half's sideslip | {header} |")
    print("|---|---:|---:|" + "---:|" * len(args.seeds))
    for observer in args.observers:
        defaults = second_half(observer, {})
        truth_tuned = second_half(observer,
                                  read_settings_file(TUNED / f"{observer}.beta-rmse.yaml"))
        cells = " | ".join(f"{value:.3f} ({value / truth_tuned:.2f})"
                           for value in scores[observer])  # fmt: skip
        print(f"| {observer} | {defaults:.3f} | {truth_tuned:.3f} | {cells} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
