"""Every built-in observer on the real track log through the shipped channel map: the table
of the README's real-log walk-through.

    python benchmarks/real_log_table.py [PATH/TO/stanford_track_20140222_part1.csv]

It also draws ``examples/real-log/real-log-estimates.png`` (the README's figure): β of each
observer against the INS sideslip, and the axle stiffness of the adaptive ones, over the whole
log.

β RMSE against the GNSS/INS sideslip and r RMSE against the gyro (the log has no independent
yaw-rate truth), both after the first second; final CF, CR; NIS > cut: share of the updates
with NIS above χ²(2, 0.99); NIS in band: share inside the 95 % band of one NIS; inconsistent:
share of the log in segments where the 1-s mean NIS stays above its band for over 1 s.
"""

from __future__ import annotations

import sys
from pathlib import Path

import truthsim
from observers.estimators.fixed_ekf import FixedEKFSettings
from truthsim.core import signal_names

HERE = Path(__file__).resolve().parents[1] / "examples" / "real-log"
LOG = HERE / "data" / "stanford_track_20140222_part1.csv"
#: (observer, RTS-smoothed): the built-in filters with their default settings, causal, and
#: track-ekf (the observer for real driving) causal and smoothed
OBSERVERS = (
    ("adaptive-ekf", False),
    ("fixed-ekf", False),
    ("dugoff-ekf", False),
    ("adaptive-ekf-zoh", False),
    ("track-ekf", False),
    ("track-ekf", True),
)


def main(argv: list[str]) -> int:
    log = Path(argv[0]) if argv else LOG
    results = []
    print("| observer | β RMSE [deg] | r RMSE [deg/s] | final CF [N/rad] | final CR [N/rad] "
          "| NIS > cut | NIS in band | inconsistent |")  # fmt: skip
    print("|---|---:|---:|---:|---:|---:|---:|---:|")
    for name, smooth in OBSERVERS:
        result = truthsim.estimate(log, name, "stanford-track-car", smooth=smooth,
                                   channels=HERE / "stanford-track.channels.yaml")  # fmt: skip
        label = f"{name} (smoothed)" if smooth else name
        results.append(result)
        m, c, e = result.metrics, result.consistency, result.estimates
        car = truthsim.load_vehicle("stanford-track-car").single_track()
        kept = FixedEKFSettings().stiffness_fraction  # what fixed-ekf keeps throughout
        final = []
        for state, nominal in (
            (signal_names.CORNERING_STIFFNESS_FRONT, car.cornering_stiffness_front),
            (signal_names.CORNERING_STIFFNESS_REAR, car.cornering_stiffness_rear),
        ):
            final.append(f"{e[state][-1]:,.0f}" if state in e else
                         f"{kept * nominal:,.0f} (fixed)")  # fmt: skip
        duration = c.time[-1] - c.time[0]
        inconsistent = sum(s.duration for s in c.segments) / duration
        print(f"| {label} | {m['beta_rmse_deg']:.3f} | {m['yaw_rate_rmse_deg_s']:.3f} | "
              f"{final[0]} | {final[1]} | {m['nis_outlier_share']:.3f} | "
              f"{100 * c.share_in_band:.1f} % | {100 * inconsistent:.1f} % |")  # fmt: skip
    draw([r for r, (_, smooth) in zip(results, OBSERVERS, strict=True) if not smooth],
         HERE / "real-log-estimates.png")  # fmt: skip
    return 0


def draw(results: list, path: Path) -> None:
    """β of every observer against the INS sideslip; CF and CR of those that estimate them."""
    import numpy as np

    from truthsim.output.plotting import new_figure, save_figure

    figure = new_figure(10, 7)
    sideslip, stiffness = figure.subplots(2, 1, sharex=True)
    frame = results[0].prepared.frame
    time = frame[signal_names.TIME].to_numpy()
    sideslip.plot(time, np.degrees(frame["true_" + signal_names.SIDESLIP]), color="k", lw=1.4,
                  label="INS sideslip (truth)")  # fmt: skip
    styles = ("-", "--", "-.", ":", "-")
    for result, style in zip(results, styles, strict=True):
        e = result.estimates
        sideslip.plot(
            time,
            np.degrees(e[signal_names.SIDESLIP]),
            ls=style,
            lw=0.9,
            label=f"{result.observer} ({result.metrics['beta_rmse_deg']:.2f} deg RMSE)",
        )
        for state, colour in ((signal_names.CORNERING_STIFFNESS_FRONT, "C0"),
                              (signal_names.CORNERING_STIFFNESS_REAR, "C3")):  # fmt: skip
            if state in e:
                axle = "CF" if state == signal_names.CORNERING_STIFFNESS_FRONT else "CR"
                stiffness.plot(time, e[state] / 1000, ls=style, lw=0.9, color=colour,
                               label=f"{axle}, {result.observer}")  # fmt: skip
    car = truthsim.load_vehicle("stanford-track-car")
    for value, colour in ((car.cornering_stiffness_front, "C0"),
                          (car.cornering_stiffness_rear, "C3")):  # fmt: skip
        stiffness.axhline(value / 1000, color=colour, lw=0.6, alpha=0.5)
    sideslip.set_ylim(bottom=-10.0)  # room for the legend below the data
    stiffness.set_ylim(bottom=-45.0)
    sideslip.set_ylabel("sideslip β [deg]")
    sideslip.set_title("Real track log (examples/real-log/data): estimates through the shipped map")
    sideslip.legend(loc="lower left", fontsize=8, ncol=3)
    stiffness.set_ylabel("axle stiffness [kN/rad]")
    stiffness.set_xlabel("t [s]")
    stiffness.legend(loc="lower left", fontsize=8, ncol=3, title="thin lines: the source's Cf, Cr",
                     title_fontsize=8)  # fmt: skip
    figure.subplots_adjust(left=0.08, right=0.98, bottom=0.08, top=0.95, hspace=0.1)
    save_figure(figure, path)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
