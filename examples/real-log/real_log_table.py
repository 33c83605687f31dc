"""Every built-in observer on the real track log through the shipped channel map: the table
of the README's real-log walk-through.

    python examples/real-log/real_log_table.py [PATH/TO/stanford_track_20140222_part1.csv]

β RMSE against the GNSS/INS sideslip and r RMSE against the gyro (the log has no independent
yaw-rate truth), both after the first second; final CF, CR; NIS > cut: share of the updates
with NIS above χ²(2, 0.99); NIS in band: share inside the 95 % band of one NIS; inconsistent:
share of the log in segments where the 1-s mean NIS stays above its band for over 1 s.
"""

from __future__ import annotations

import sys
from pathlib import Path

import truthsim
from observers import log as cols
from observers.fixed_ekf import FixedEKFSettings

HERE = Path(__file__).resolve().parent
LOG = HERE.parents[1].parent / "shared" / "data" / "real" / "stanford_track_20140222_part1.csv"
OBSERVERS = ("adaptive-ekf", "fixed-ekf", "dugoff-ekf", "adaptive-ekf-zoh")


def main(argv: list[str]) -> int:
    log = Path(argv[0]) if argv else LOG
    print("| observer | β RMSE [deg] | r RMSE [deg/s] | final CF [N/rad] | final CR [N/rad] "
          "| NIS > cut | NIS in band | inconsistent |")  # fmt: skip
    print("|---|---:|---:|---:|---:|---:|---:|---:|")
    for name in OBSERVERS:
        result = truthsim.estimate(log, name, "stanford-track-car",
                                   channels=HERE / "stanford-track.channels.yaml")  # fmt: skip
        m, c, e = result.metrics, result.consistency, result.estimates
        car = truthsim.load_vehicle("stanford-track-car").single_track()
        kept = FixedEKFSettings().stiffness_fraction  # what fixed-ekf keeps throughout
        final = []
        for state, nominal in (
            (cols.CORNERING_STIFFNESS_FRONT, car.cornering_stiffness_front),
            (cols.CORNERING_STIFFNESS_REAR, car.cornering_stiffness_rear),
        ):
            final.append(f"{e[state][-1]:,.0f}" if state in e else
                         f"{kept * nominal:,.0f} (fixed)")  # fmt: skip
        duration = c.time[-1] - c.time[0]
        inconsistent = sum(s.duration for s in c.segments) / duration
        print(f"| {name} | {m['beta_rmse_deg']:.3f} | {m['yaw_rate_rmse_deg_s']:.3f} | "
              f"{final[0]} | {final[1]} | {m['nis_outlier_share']:.3f} | "
              f"{100 * c.share_in_band:.1f} % | {100 * inconsistent:.1f} % |")  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
