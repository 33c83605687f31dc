"""The twin's lateral acceleration and yaw rate against the log's, per speed bin, in corners.

An open-loop replay of a span by the calibration's fixed-step path
(:func:`truthsim.twin.calibrate.fast_truth`), the twin's truth a_y and r against the
measured ones, both smoothed by a 0.51 s centred moving average; in corners (measured
|a_y| above a threshold) the median of twin / measured per speed bin. A ratio that falls with
speed says the twin is too weak at speed (docs/guide/twin.md, "Is the missing piece
aerodynamic downforce?")::

    python examples/real-log/twin_speed_trend.py --vehicle stanford-track-car \\
        --from-s 150 --to-s 400
"""

from __future__ import annotations

import argparse

import numpy as np

from truthsim.twin.calibrate import Twin, fast_truth
from truthsim.twin.replay import read_replay_inputs
from truthsim.twin.sensor_errors import sensor_errors_of
from truthsim.vehicle import load_vehicle

LOG = "examples/real-log/data/stanford_track_20140222_part1.csv"
CHANNELS = "examples/real-log/stanford-track.channels.yaml"
#: speed bins [m/s]
SPEED_BINS = ((0.0, 20.0), (20.0, 23.0), (23.0, 26.0), (26.0, 30.0), (30.0, 40.0))
#: samples of the moving average (51: 0.51 s at 100 Hz)
WINDOW = 51
#: fewest samples for a bin's median
MIN_SAMPLES = 20


def moving_average(values: np.ndarray, window: int = WINDOW) -> np.ndarray:
    """Centred moving average over ``window`` samples (zero-padded at the ends)."""
    return np.convolve(values, np.ones(window) / window, mode="same")


def speed_trend(
    vehicle: str, from_s: float, to_s: float, threshold: float = 4.0
) -> dict[str, list[float]]:
    """Median twin / measured a_y and r per :data:`SPEED_BINS` where the smoothed measured
    |a_y| exceeds ``threshold`` [m/s^2]; NaN for a bin with too few samples."""
    car = load_vehicle(vehicle)
    inputs = read_replay_inputs(LOG, CHANNELS).span(from_s, to_s)
    truth = fast_truth(Twin(car, sensor_errors_of(car)), inputs)
    measured_ay = moving_average(inputs.lateral_acceleration)
    ratios = {
        "lateral_acceleration": moving_average(truth["lateral_acceleration"]) / measured_ay,
        "yaw_rate": moving_average(truth["yaw_rate"]) / moving_average(inputs.yaw_rate),
    }
    corner = np.abs(measured_ay) > threshold
    out: dict[str, list[float]] = {}
    for name, ratio in ratios.items():
        medians = []
        for low, high in SPEED_BINS:
            chosen = corner & (inputs.speed >= low) & (inputs.speed < high)
            medians.append(
                float(np.median(ratio[chosen])) if chosen.sum() >= MIN_SAMPLES else np.nan
            )
        out[name] = medians
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--vehicle", required=True, help="built-in name or vehicle YAML")
    parser.add_argument("--from-s", type=float, required=True)
    parser.add_argument("--to-s", type=float, required=True)
    parser.add_argument("--threshold", type=float, default=4.0, help="|a_y| [m/s^2]")
    args = parser.parse_args()
    trend = speed_trend(args.vehicle, args.from_s, args.to_s, args.threshold)
    header = " | ".join(f"{low:g}-{high:g} m/s" for low, high in SPEED_BINS)
    print(f"| twin / measured, |a_y| > {args.threshold:g} m/s^2 | {header} |")
    print("|---|" + "---:|" * len(SPEED_BINS))
    for name, medians in trend.items():
        print(f"| {name} | " + " | ".join(f"{m:.3f}" for m in medians) + " |")


if __name__ == "__main__":
    main()
