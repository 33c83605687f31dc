"""A one-hour ROS 2 bag through ``truthsim estimate`` against the same hour as CSV (issue #17),
whole processes:

* the CSV: the hour of :mod:`io_speed` (a 10 s sine passing at 80 km/h, linear truth, seed 1,
  repeated with continuous time), its five measured columns at 100 Hz (360 000 rows);
* the bag: the same signals as a ROS 2 bag — ``sensor_msgs/msg/Imu`` at 200 Hz (yaw rate and
  lateral acceleration interpolated linearly to 200 Hz), the steer angle as
  ``std_msgs/msg/Float64`` and the speed as ``geometry_msgs/msg/TwistStamped`` at 100 Hz,
  1 440 000 messages, in MCAP (and, with ``--sqlite3``, SQLite3), read through a channel map
  with header stamps (the steer topic on its receive time).

Target: the bag's wall time ≤ 2× the CSV's. Both run ``adaptive-ekf`` on ``paper-sedan``;
each command runs ``--repeats`` times interleaved, best kept, after one warm-up run of each.

    python benchmarks/ros_speed.py [--repeats 3] [--sqlite3] [--json FILE]
"""

from __future__ import annotations

import argparse
import struct
import sys
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd
from _figures import Figure, at_most, report
from io_speed import HOUR_ROWS, timed, truthsim_command

import truthsim
from truthsim.core import signal_names
from truthsim.output.files import write_frame

T0 = 1_700_000_000_000_000_000  # the bag's clock at t = 0 [ns]
BAG_MAP = """\
time: {source: header}
signals:
  steer_angle: {topic: /steering, field: data, unit: rad, time: receive}
  speed: {topic: /vehicle/twist, field: twist.linear.x, unit: m/s}
  yaw_rate: {topic: /imu/data, field: angular_velocity.z, unit: rad/s}
  lateral_acceleration: {topic: /imu/data, field: linear_acceleration.y, unit: m/s^2}
"""


def hour_log() -> pd.DataFrame:
    """The measured columns of io_speed's hour."""
    truth = truthsim.simulate("sine-passing", speed_kph=80, duration_s=10, seed=1)
    period = truthsim.measure(truth, seed=1).iloc[:-1]
    repeats = -(-HOUR_ROWS // len(period))
    log = pd.concat([period] * repeats, ignore_index=True).iloc[:HOUR_ROWS]
    log[signal_names.TIME] = np.arange(HOUR_ROWS) * 0.01
    return log[list(signal_names.LOG_COLUMNS)]


def _messages(typestore, message, msgtype: str, stamps: np.ndarray, fields: dict) -> list:
    """``stamps.size`` serialised copies of ``message`` with the header stamp and the named
    float64 fields (sentinel value -> values) set: one template, patched with numpy."""
    template = np.frombuffer(typestore.serialize_cdr(message, msgtype), dtype=np.uint8)
    rows = np.tile(template, (stamps.size, 1))
    if hasattr(message, "header"):
        rows[:, 4:8] = (stamps // 10**9).astype("<i4").view(np.uint8).reshape(-1, 4)
        rows[:, 8:12] = (stamps % 10**9).astype("<u4").view(np.uint8).reshape(-1, 4)
    for sentinel, values in fields.items():
        at = template.tobytes().index(struct.pack("<d", sentinel))
        rows[:, at : at + 8] = np.asarray(values, "<f8").view(np.uint8).reshape(-1, 8)
    return [row.tobytes() for row in rows]


def write_bag(log: pd.DataFrame, folder: Path, storage: str) -> None:
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.LATEST)
    m = {name.rsplit("/", 1)[1]: kind for name, kind in store.types.items() if "/msg/" in name}
    t = log[signal_names.TIME].to_numpy()
    t_imu = np.arange(2 * t.size - 1) * 0.005
    stamps_imu = T0 + np.round(t_imu * 1e9).astype(np.int64)
    stamps = T0 + np.round(t * 1e9).astype(np.int64)
    header = m["Header"](stamp=m["Time"](sec=0, nanosec=0), frame_id="imu_link")
    zero = m["Vector3"](x=0.0, y=0.0, z=0.0)
    imu = m["Imu"](
        header=header, orientation=m["Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0),
        orientation_covariance=np.zeros(9), angular_velocity=m["Vector3"](x=0.0, y=0.0, z=1.5e300),
        angular_velocity_covariance=np.zeros(9),
        linear_acceleration=m["Vector3"](x=0.0, y=2.5e300, z=9.81),
        linear_acceleration_covariance=np.zeros(9),
    )  # fmt: skip
    twist = m["TwistStamped"](header=header, twist=m["Twist"](
        linear=m["Vector3"](x=3.5e300, y=0.0, z=0.0), angular=zero))  # fmt: skip
    topics = {
        "/imu/data": ("sensor_msgs/msg/Imu", stamps_imu, _messages(
            store, imu, "sensor_msgs/msg/Imu", stamps_imu, {
                1.5e300: np.interp(t_imu, t, log[signal_names.YAW_RATE]),
                2.5e300: np.interp(t_imu, t, log[signal_names.LATERAL_ACCELERATION])})),
        "/steering": ("std_msgs/msg/Float64", stamps, _messages(store, m["Float64"](data=4.5e300),
            "std_msgs/msg/Float64", stamps, {4.5e300: log[signal_names.STEER_ANGLE]})),
        "/vehicle/twist": ("geometry_msgs/msg/TwistStamped", stamps, _messages(store, twist,
            "geometry_msgs/msg/TwistStamped", stamps, {3.5e300: log[signal_names.SPEED]})),
    }  # fmt: skip
    plugin = StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3
    with Writer(folder, version=9, storage_plugin=plugin) as writer:
        connections = {topic: writer.add_connection(topic, kind, typestore=store)
                       for topic, (kind, _, _) in topics.items()}  # fmt: skip
        # in time order, as a recorder writes them
        order = sorted((int(stamp), topic, k) for topic, (_, stamps_, _) in topics.items()
                       for k, stamp in enumerate(stamps_))  # fmt: skip
        for stamp, topic, k in order:
            writer.write(connections[topic], stamp, topics[topic][2][k])


def info(name: str, value: float, unit: str) -> Figure:
    """A figure without a target of its own (the ratio below carries it)."""
    return Figure(name, value, unit, "(info)", True)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--sqlite3", action="store_true", help="also a SQLite3 bag")
    parser.add_argument("--json", help="also write the figures to this JSON file")
    args = parser.parse_args(argv)
    command = truthsim_command()
    storages = ["mcap", "sqlite3"] if args.sqlite3 else ["mcap"]
    with tempfile.TemporaryDirectory() as folder:
        work = Path(folder)
        log = hour_log()
        write_frame(log, work / "hour.csv")
        for storage in storages:
            write_bag(log, work / f"hour_{storage}", storage)
        (work / "bag.channels.yaml").write_text(BAG_MAP)
        estimate = command + [
            "estimate", "--vehicle", "paper-sedan", "--observer", "adaptive-ekf", "--no-figures",
            "--out", "estimates", "--log",
        ]  # fmt: skip
        runs = {"csv": estimate + ["hour.csv"]}
        for storage in storages:
            runs[storage] = estimate + [f"hour_{storage}", "--channels", "bag.channels.yaml"]
        for run in runs.values():  # warm the file cache and the numba cache
            timed(run, work)
        times: dict[str, list[float]] = {name: [] for name in runs}
        for _ in range(args.repeats):
            for name, run in runs.items():
                times[name].append(timed(run, work)[0])
    csv_time = min(times["csv"])
    figures = [info("estimate, 1-hour CSV (360 000 rows, 100 Hz): wall time", csv_time, "s")]
    for storage in storages:
        bag_time = min(times[storage])
        figures += [
            info(f"estimate, 1-hour ROS 2 bag ({storage}, 1.44 M messages): wall time",
                 bag_time, "s"),  # fmt: skip
            at_most(f"estimate: 1-hour {storage} bag / the same hour as CSV", bag_time / csv_time,
                    "x", 2.0),  # fmt: skip
        ]
    return report("ROS 2 bags (benchmarks/ros_speed.py)", figures, args.json)


if __name__ == "__main__":
    sys.exit(main())
