"""track-ekf on the real track log (docs/results/real-log.md): β RMSE of each ingredient switched
off, both
stiffness priors (0.7 and 1.3 × the published Cf, Cr), on the whole log after 1 s and on each
half (settings were chosen on the first half, t < 275 s), causal and RTS-smoothed; the
built-in EKFs, causal and smoothed, for scale.

    python benchmarks/track_ekf_real_log.py [LOG.csv]            # the ablation, about 1.5 min
    python benchmarks/track_ekf_real_log.py --select [LOG.csv]   # the selection grid, ~4 min

``--select`` runs the 48 candidate settings the defaults were chosen from and ranks them by
the worse of the two priors on the first half (the choice), and, for cross-validation, on the
second half. The log is read through its shipped channel map
(``examples/real-log/stanford-track.channels.yaml``), as ``truthsim estimate --channels``
reads it. One core.
"""

from __future__ import annotations

import itertools
import sys
from pathlib import Path

import numpy as np
import pandas as pd

from observers.estimators.adaptive_ekf import AdaptiveEKF, AdaptiveEKFSettings
from observers.estimators.adaptive_ekf_zoh import AdaptiveEKFZOH
from observers.estimators.dugoff_ekf import DugoffEKF
from observers.estimators.fixed_ekf import FixedStiffnessEKF
from observers.estimators.rts import SmoothingError, smooth
from observers.estimators.track_ekf import TrackEKF, TrackEKFSettings
from observers.logs.channels import load_channel_map
from observers.logs.resample import prepare_log
from observers.logs.sources import read_source
from observers.model import SingleTrackParameters
from truthsim.core import signal_names

DEFAULT_LOG = (
    Path(__file__).resolve().parents[1]
    / "examples/real-log/data/stanford_track_20140222_part1.csv"
)
CHANNEL_MAP = Path(__file__).resolve().parents[1] / "examples/real-log/stanford-track.channels.yaml"
CAR = SingleTrackParameters(982.0, 1606.0, 1.33, 1.07, 70000.0, 120000.0)
HALF_SPLIT = 275.0
ABLATION = {
    "track-ekf (all ingredients)": {},
    "  tanh axle curve instead of algebraic": {"tyre_model": "tanh"},
    "  linear axle instead of a saturating one with μ": {"tyre_model": "linear"},
    "  no accelerometer offset state": {"estimate_accelerometer_offset": False},
    "  no steer offset state": {"estimate_steer_offset": False},
    "  roll in a_y, 1 deg/g": {"roll_gradient_deg_per_g": 1.0},
    "  no gating (CF, CR adapt on straights too)": {"stiffness_excitation_band": (1e-4, 100.0)},
    "  gated to 1-5 m/s² (a Schmidt band)": {"stiffness_excitation_band": (1.0, 5.0)},
    "  axle-force noise 30 N/√s instead of 10": {"axle_force_noise_std": 30.0},
}
#: the candidates the defaults were chosen from (``--select``)
SELECTION_GRID = {
    "tyre_model": ("tanh", "algebraic"),
    "axle_force_noise_std": (10.0, 30.0),
    "stiffness_excitation_band": ((0.5, 100.0), (1.0, 100.0), (1.0, 5.0)),
    "estimate_steer_offset": (True, False),
    "roll_gradient_deg_per_g": (0.0, 1.0),
}
PRIORS = (0.7, 1.3)


def rmse(time: np.ndarray, error_rad: np.ndarray) -> tuple[float, float, float]:
    """β RMSE [deg]: whole log after 1 s, first half, second half."""
    after = time >= time[0] + 1.0
    parts = (after, after & (time < HALF_SPLIT), time >= HALF_SPLIT)
    return tuple(float(np.degrees(np.sqrt(np.mean(error_rad[p] ** 2)))) for p in parts)


def _formatted(values: tuple[float, ...]) -> str:
    return " / ".join(f"{v:.3f}" for v in values)


def _track_rmse(log, time, truth, settings, smoothed=False):
    observer = TrackEKF(CAR, TrackEKFSettings(**settings))
    run = smooth(observer, log) if smoothed else observer.run(log)
    return rmse(time, run.states[:, 0] - truth)


def ablation(log: pd.DataFrame, time: np.ndarray, truth: np.ndarray) -> None:
    """The README's table: built-in EKFs, then track-ekf with one ingredient changed."""
    print("| observer | prior | causal: all / 1st / 2nd half [deg] | smoothed: all / 1st / 2nd |")
    print("|---|---|---|---|")
    for observer, prior in (
        (FixedStiffnessEKF(CAR), "0.8, fixed"),
        (AdaptiveEKF(CAR, AdaptiveEKFSettings(initial_stiffness_fraction=0.7)), 0.7),
        (AdaptiveEKFZOH(CAR), 0.7),
        (DugoffEKF(CAR), 0.7),
    ):
        causal = rmse(time, observer.run(log).states[:, 0] - truth)
        smoothed = rmse(time, smooth(observer, log).states[:, 0] - truth)
        print(f"| {observer.name} | {prior} | {_formatted(causal)} | {_formatted(smoothed)} |")
    for label, changes in ABLATION.items():
        for prior in PRIORS:
            settings = {"initial_stiffness_fraction": prior, **changes}
            causal = _track_rmse(log, time, truth, settings)
            try:
                smoothed = _formatted(_track_rmse(log, time, truth, settings, smoothed=True))
            except SmoothingError as exc:
                smoothed = f"refused: {str(exc).split(' (')[0].split(': ', 1)[1]}"
            print(f"| {label} | {prior} | {_formatted(causal)} | {smoothed} |", flush=True)


def select(log: pd.DataFrame, time: np.ndarray, truth: np.ndarray) -> None:
    """Every candidate of SELECTION_GRID from both priors; ranked by the worse prior on the
    first half (how the defaults were chosen) and on the second half (cross-validation)."""
    rows = []
    for values in itertools.product(*SELECTION_GRID.values()):
        candidate = dict(zip(SELECTION_GRID, values, strict=True))
        scores = [
            _track_rmse(log, time, truth, {"initial_stiffness_fraction": p, **candidate})
            for p in PRIORS
        ]
        worst = tuple(max(s[i] for s in scores) for i in range(3))  # all, 1st, 2nd half
        rows.append((candidate, worst))
        print(f"{candidate}: worse prior all / 1st / 2nd {_formatted(worst)}", flush=True)
    for half, name in ((1, "first"), (2, "second")):
        print(f"\nranked on the {name} half (worse of the two priors):")
        for candidate, worst in sorted(rows, key=lambda row: row[1][half])[:5]:
            print(f"  {_formatted(worst)}  {candidate}")


def main(arguments: list[str]) -> None:
    selecting = "--select" in arguments
    paths = [a for a in arguments if a != "--select"]
    source = read_source(Path(paths[0]) if paths else DEFAULT_LOG, load_channel_map(CHANNEL_MAP))
    frame = prepare_log(source, time_step=0.01).frame
    log = frame[list(signal_names.LOG_COLUMNS)]
    time, truth = frame[signal_names.TIME].to_numpy(), frame["true_sideslip [rad]"].to_numpy()
    (select if selecting else ablation)(log, time, truth)


if __name__ == "__main__":
    main(sys.argv[1:])
