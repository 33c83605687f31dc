"""track-ekf on the real track log (SPEC §7b): β RMSE of each ingredient switched off, both
stiffness priors (0.7 and 1.3 × the published Cf, Cr), on the whole log after 1 s and on each
half (settings were chosen on the first half, t < 275 s), causal and RTS-smoothed.

    python benchmarks/track_ekf_real_log.py [LOG.csv]

The log's columns are renamed to ours here (the channel map of ``truthsim estimate`` does the
same for foreign logs). About 1 min on one core.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pandas as pd

from observers import log as cols
from observers.adaptive_ekf import AdaptiveEKF, AdaptiveEKFSettings
from observers.fixed_ekf import FixedEKFSettings, FixedStiffnessEKF
from observers.model import SingleTrackParameters
from observers.rts import smooth
from observers.track_ekf import TrackEKF, TrackEKFSettings

DEFAULT_LOG = (
    Path(__file__).resolve().parents[2] / "shared/data/real/stanford_track_20140222_part1.csv"
)
SOURCE_COLUMNS = {
    "t": cols.TIME,
    "delta": cols.STEER_ANGLE,
    "vx": cols.SPEED,
    "yawRate": cols.YAW_RATE,
    "ayCG": cols.LATERAL_ACCELERATION,
}
CAR = SingleTrackParameters(982.0, 1606.0, 1.33, 1.07, 70000.0, 120000.0)
HALF_SPLIT = 275.0
ABLATION = {
    "track-ekf (all ingredients)": {},
    "  linear axle instead of tanh + μ": {"tyre_model": "linear"},
    "  no accelerometer offset state": {"estimate_accelerometer_offset": False},
    "  no steer offset state": {"estimate_steer_offset": False},
    "  no gating (CF, CR adapt on straights too)": {"stiffness_excitation_band": (1e-4, 100.0)},
    "  gated to 1-5 m/s² (Schmidt band of SPEC §7b)": {"stiffness_excitation_band": (1.0, 5.0)},
    "  axle-force noise 30 N/√s instead of 10": {"axle_force_noise_std": 30.0},
}


def rmse(time: np.ndarray, error_rad: np.ndarray) -> tuple[float, float, float]:
    """β RMSE [deg]: whole log after 1 s, first half, second half."""
    after = time >= time[0] + 1.0
    parts = (after, after & (time < HALF_SPLIT), time >= HALF_SPLIT)
    return tuple(float(np.degrees(np.sqrt(np.mean(error_rad[p] ** 2)))) for p in parts)


def main(path: Path) -> None:
    source = pd.read_csv(path)
    log = source[list(SOURCE_COLUMNS)].rename(columns=SOURCE_COLUMNS)
    time, truth = source["t"].to_numpy(), source["beta_true"].to_numpy()
    print("| observer | prior | causal all / 1st / 2nd half [deg] | smoothed all / 1st / 2nd |")
    print("|---|---|---|---|")
    rows = [
        ("fixed-ekf (0.8 × published)", FixedStiffnessEKF(CAR, FixedEKFSettings()), None),
        ("adaptive-ekf (paper)", AdaptiveEKF(CAR, AdaptiveEKFSettings(0.7)), 0.7),
    ]
    for label, observer, prior in rows:
        causal = rmse(time, observer.run(log).states[:, 0] - truth)
        print(f"| {label} | {prior or '-'} | {'/'.join(f'{v:.3f}' for v in causal)} | |")
    for label, changes in ABLATION.items():
        for prior in (0.7, 1.3):
            observer = TrackEKF(CAR, TrackEKFSettings(initial_stiffness_fraction=prior, **changes))
            causal = rmse(time, observer.run(log).states[:, 0] - truth)
            smoothed = rmse(time, smooth(observer, log).states[:, 0] - truth)
            print(
                f"| {label} | {prior} | {'/'.join(f'{v:.3f}' for v in causal)} | "
                f"{'/'.join(f'{v:.3f}' for v in smoothed)} |",
                flush=True,
            )


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else DEFAULT_LOG)
