"""The real track log shipped in ``examples/real-log/data/`` (docs/results/real-log.md) in our log
format, for
tests: read through the channel map shipped in ``examples/real-log/`` (as ``truthsim estimate
--channels`` reads it).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from observers.logs.channels import load_channel_map
from observers.logs.resample import prepare_log
from observers.logs.sources import read_source
from observers.model import SingleTrackParameters

REAL_LOG = (
    Path(__file__).resolve().parents[1]
    / "examples" / "real-log" / "data" / "stanford_track_20140222_part1.csv"
)  # fmt: skip
#: the shipped channel map of the log
CHANNEL_MAP = Path(__file__).resolve().parents[1] / "examples/real-log/stanford-track.channels.yaml"
#: the car's published single-track data (truthsim/vehicles/stanford-track-car.yaml)
STANFORD_TRACK_CAR = SingleTrackParameters(
    mass=982.0,
    yaw_inertia=1606.0,
    cg_to_front_axle=1.33,
    cg_to_rear_axle=1.07,
    cornering_stiffness_front=70000.0,
    cornering_stiffness_rear=120000.0,
)
#: the two halves of the log [s]: settings were chosen on the first (README)
HALF_SPLIT = 275.0


def read_real_log() -> pd.DataFrame:
    """The real log in our format (the observers' 100 Hz grid, truth columns ``true_``)."""
    source = read_source(REAL_LOG, load_channel_map(CHANNEL_MAP))
    return prepare_log(source, time_step=0.01).frame


def sideslip_rmse_deg(
    time: np.ndarray, sideslip: np.ndarray, truth: np.ndarray, start: float, stop: float
) -> float:
    """RMSE [deg] of a sideslip estimate [rad] against the truth for start <= t < stop [s]."""
    inside = (time >= start) & (time < stop)
    return float(np.degrees(np.sqrt(np.mean((sideslip[inside] - truth[inside]) ** 2))))
