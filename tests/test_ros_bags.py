"""ROS 2 bags as logs (issue #17): MCAP and SQLite3 bags written here with rosbags, topics at
mixed rates through the channel map's topic/field entries, header or receive time, gaps,
the vectorised field reading against rosbags' own deserialiser, and the errors a user sees."""

from __future__ import annotations

import math
import sqlite3
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import truthsim
from observers.logs.channels import ChannelMapError, channel_map_from_mapping
from observers.logs.resample import PREDICTED, REINITIALISED
from observers.logs.sources import read_source
from observers.logs.tables import LogError
from tests.cli_runner import run_truthsim
from truthsim.core import signal_names

rosbag2 = pytest.importorskip("rosbags.rosbag2")
typesys = pytest.importorskip("rosbags.typesys")

ROOT = Path(__file__).resolve().parents[1]
TYPESTORE = typesys.get_typestore(typesys.Stores.LATEST)
T0 = 1_700_000_000_123_456_789  # the bag's clock at the log's t = 0 [ns]
LATENCY = 3_000_000  # receive time minus header stamp [ns]

BAG_MAP = {
    "time": {"source": "header"},
    "signals": {
        "steer_angle": {"topic": "/steering", "field": "data", "unit": "deg",
                        "steering_ratio": 16.0, "time": "receive"},
        "speed": {"topic": "/vehicle/twist", "field": "twist.linear.x", "unit": "m/s"},
        "yaw_rate": {"topic": "/imu/data", "field": "angular_velocity.z", "unit": "rad/s"},
        "lateral_acceleration": {"topic": "/imu/data", "field": "linear_acceleration.y",
                                 "unit": "m/s^2"},
    },
    "truth": {"sideslip": {"topic": "/ins/odometry", "field": "twist.twist.angular.x",
                           "unit": "rad"}},
}  # fmt: skip




def _types():
    return {name: TYPESTORE.types[f"{package}/msg/{name}"] for package, name in (
        ("std_msgs", "Header"), ("builtin_interfaces", "Time"), ("geometry_msgs", "Vector3"),
        ("geometry_msgs", "Quaternion"), ("geometry_msgs", "Twist"), ("geometry_msgs", "Pose"),
        ("geometry_msgs", "Point"), ("geometry_msgs", "TwistStamped"),
        ("geometry_msgs", "TwistWithCovariance"), ("geometry_msgs", "PoseWithCovariance"),
        ("sensor_msgs", "Imu"), ("std_msgs", "Float64"), ("nav_msgs", "Odometry"))}  # fmt: skip


def _header(t: float, frame: str = "base_link"):
    m = _types()
    stamp = T0 + round(t * 1e9)
    return m["Header"](stamp=m["Time"](sec=stamp // 10**9, nanosec=stamp % 10**9), frame_id=frame)


def _imu(t, yaw_rate, lateral_acceleration, frame="imu_link"):
    m = _types()
    return m["Imu"](
        header=_header(t, frame), orientation=m["Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0),
        orientation_covariance=np.zeros(9),
        angular_velocity=m["Vector3"](x=0.01, y=-0.02, z=yaw_rate),
        angular_velocity_covariance=np.full(9, 1e-4),
        linear_acceleration=m["Vector3"](x=0.5, y=lateral_acceleration, z=9.81),
        linear_acceleration_covariance=np.full(9, 1e-2),
    )  # fmt: skip


def _twist(t, speed):
    m = _types()
    zero = m["Vector3"](x=0.0, y=0.0, z=0.0)
    return m["TwistStamped"](header=_header(t), twist=m["Twist"](
        linear=m["Vector3"](x=speed, y=0.1, z=0.0), angular=zero))  # fmt: skip


def _odometry(t, sideslip, frame="odom"):
    m = _types()
    zero = m["Vector3"](x=0.0, y=0.0, z=0.0)
    pose = m["PoseWithCovariance"](pose=m["Pose"](
        position=m["Point"](x=t, y=0.0, z=0.0),
        orientation=m["Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0)), covariance=np.zeros(36))
    twist = m["TwistWithCovariance"](
        twist=m["Twist"](linear=zero, angular=m["Vector3"](x=sideslip, y=0.0, z=0.0)),
        covariance=np.zeros(36))  # fmt: skip
    return m["Odometry"](header=_header(t, frame), child_frame_id="base_link_" * (1 + int(t) % 3),
                         pose=pose, twist=twist)  # fmt: skip


def _write_bag(folder: Path, log: pd.DataFrame, storage: str = "mcap", drop=None) -> Path:
    """The log as a bag: IMU every sample (100 Hz), steering every 2nd (50 Hz, std_msgs
    Float64 in steering-wheel degrees), twist every 5th (20 Hz), INS odometry every sample
    with the sideslip in a field; receive time = stamp + 3 ms. drop: (start, end) [s] of
    IMU messages left out."""
    plugin = {"mcap": rosbag2.StoragePlugin.MCAP, "sqlite3": rosbag2.StoragePlugin.SQLITE3}
    with rosbag2.Writer(folder, version=9, storage_plugin=plugin[storage]) as writer:
        topics = {
            "/imu/data": "sensor_msgs/msg/Imu", "/steering": "std_msgs/msg/Float64",
            "/vehicle/twist": "geometry_msgs/msg/TwistStamped",
            "/ins/odometry": "nav_msgs/msg/Odometry",
        }  # fmt: skip
        conn = {t: writer.add_connection(t, m, typestore=TYPESTORE) for t, m in topics.items()}
        float64 = _types()["Float64"]
        for k, row in enumerate(log.itertuples(index=False)):
            t = row[0]
            stamp = T0 + round(t * 1e9) + LATENCY

            def write(topic, message, stamp=stamp):
                data = TYPESTORE.serialize_cdr(message, topics[topic])
                writer.write(conn[topic], stamp, data)

            if drop is None or not drop[0] <= t < drop[1]:
                write("/imu/data", _imu(t, row[3], row[4], "imu_link" if k % 7 else "imu"))
            if k % 2 == 0:
                write("/steering", float64(data=math.degrees(row[1]) * 16.0))
            if k % 5 == 0:
                write("/vehicle/twist", _twist(t, row[2]))
            write("/ins/odometry", _odometry(t, row[log.columns.get_loc("true_sideslip [rad]")]))
    return folder


@pytest.fixture(scope="module")
def bags(tmp_path_factory, clean_log):
    log = pd.read_csv(clean_log)
    folder = tmp_path_factory.mktemp("bags")
    return {
        "mcap": _write_bag(folder / "drive_mcap", log, "mcap"),
        "sqlite3": _write_bag(folder / "drive_db3", log, "sqlite3"),
    }


def test_a_bag_reads_each_topic_at_its_rate_with_exact_values(bags, clean_log):
    log = pd.read_csv(clean_log)
    source = read_source(bags["mcap"], channel_map_from_mapping(BAG_MAP))
    by_column = {channel.column: channel for channel in source.signals}
    assert not source.shared_time
    assert "header stamps" in source.time_description and "receive" in source.time_description
    t = log[signal_names.TIME].to_numpy()
    yaw = by_column[signal_names.YAW_RATE]
    assert np.array_equal(yaw.values, log[signal_names.YAW_RATE].to_numpy())  # bit for bit
    assert np.allclose(yaw.time, t, atol=1e-9)  # header stamps: the log's own time
    speed = by_column[signal_names.SPEED]
    assert speed.time.size == math.ceil(len(log) / 5)
    assert np.array_equal(speed.values, log[signal_names.SPEED].to_numpy()[::5])
    steer = by_column[signal_names.STEER_ANGLE]  # receive time: 3 ms after the stamp
    assert np.allclose(steer.time, t[::2] + LATENCY * 1e-9, atol=1e-9)
    assert np.allclose(steer.values, log[signal_names.STEER_ANGLE].to_numpy()[::2], rtol=1e-12)
    (sideslip,) = source.truth
    assert np.array_equal(sideslip.values, log["true_sideslip [rad]"].to_numpy())


def test_mcap_and_sqlite3_bags_give_the_same_estimate_as_the_csv(bags, clean_log, tmp_path):
    """On the recorder's clock every topic keeps the log's timing (the steer then has no
    3 ms lag against the IMU): the estimate differs from the CSV's only by the 50 Hz steer and
    20 Hz speed interpolated onto the 100 Hz grid."""
    receive = {**BAG_MAP, "time": {"source": "receive"}}
    runs = {kind: truthsim.estimate(path, "adaptive-ekf", "paper-sedan", channels=receive)
            for kind, path in bags.items()}  # fmt: skip
    clean = truthsim.estimate(clean_log, "adaptive-ekf", "paper-sedan")
    mcap, db3 = runs["mcap"], runs["sqlite3"]
    assert mcap.prepared.resampled and not mcap.prepared.gaps
    assert mcap.prepared.intervals[signal_names.SPEED] == pytest.approx(0.05)
    assert np.array_equal(mcap.run.states, db3.run.states)
    assert abs(mcap.metrics["beta_rmse_deg"] - clean.metrics["beta_rmse_deg"]) < 0.005
    assert signal_names.SIDESLIP in mcap.scored_samples
    assert not [f for f in mcap.findings if f.level != "ok" and f.check != "sampling"]


def test_a_single_mcap_or_db3_file_reads_like_its_folder(bags):
    channel_map = channel_map_from_mapping(BAG_MAP)
    for folder, suffix in ((bags["mcap"], ".mcap"), (bags["sqlite3"], ".db3")):
        (single,) = folder.glob(f"*{suffix}")
        a, b = read_source(folder, channel_map), read_source(single, channel_map)
        assert all(np.array_equal(x.values, y.values) and np.array_equal(x.time, y.time)
                   for x, y in zip(a.signals, b.signals, strict=True))  # fmt: skip


def test_receive_time_is_the_recorders_clock(bags):
    receive = {**BAG_MAP, "time": {"source": "receive"}}
    header = read_source(bags["mcap"], channel_map_from_mapping(BAG_MAP))
    received = read_source(bags["mcap"], channel_map_from_mapping(receive))
    yaw_h = next(c for c in header.signals if c.column == signal_names.YAW_RATE)
    yaw_r = next(c for c in received.signals if c.column == signal_names.YAW_RATE)
    # both relative to the bag's first time on that clock, so equal here; the steer topic
    # (receive time in both maps) is 3 ms after the header-stamped IMU in the header map
    assert np.allclose(yaw_r.time, yaw_h.time, atol=1e-9)
    steer_h = next(c for c in header.signals if c.column == signal_names.STEER_ANGLE)
    assert steer_h.time[0] == pytest.approx(LATENCY * 1e-9, abs=1e-9)


@pytest.mark.parametrize(("drop", "mark"), [((3.0, 3.05), PREDICTED), ((3.0, 3.4), REINITIALISED)])
def test_a_gap_in_a_topic_is_predicted_through_or_reinitialises(tmp_path, clean_log, drop, mark):
    log = pd.read_csv(clean_log)
    bag = _write_bag(tmp_path / "gap", log, "mcap", drop=drop)
    result = truthsim.estimate(bag, "adaptive-ekf", "paper-sedan", channels=BAG_MAP)
    (gap,) = result.prepared.gaps
    assert gap.start == pytest.approx(drop[0] - 0.01, abs=1e-6)
    assert gap.end == pytest.approx(drop[1], abs=1e-6)
    assert mark in result.prepared.gap_marks


def test_the_vectorised_reading_equals_rosbags_deserialiser_on_odometry(bags):
    """Odometry has two strings of varying length (frame ids) and 36-element arrays before
    the field: every message's value equals rosbags' own deserialisation."""
    from observers.logs.ros_bags import _field_values, _raw_messages

    reader = rosbag2.Reader(bags["sqlite3"])
    reader.open()
    try:
        connection = next(c for c in reader.connections if c.topic == "/ins/odometry")
        messages = _raw_messages(reader, [connection], bags["sqlite3"])
        expected = [TYPESTORE.deserialize_cdr(data, connection.msgtype).twist.twist.angular.x
                    for _, _, data in reader.messages(connections=[connection])]  # fmt: skip
    finally:
        reader.close()
    values = _field_values(TYPESTORE, connection.msgtype, "twist.twist.angular.x", messages,
                           bags["sqlite3"], "/ins/odometry")  # fmt: skip
    assert np.array_equal(values, np.asarray(expected))
    assert len(set(messages.length.tolist())) == 3  # three lengths of child_frame_id


def test_a_wrong_topic_or_field_names_the_nearest(bags):
    wrong_topic = {**BAG_MAP, "signals": {**BAG_MAP["signals"], "yaw_rate": {
        "topic": "/imu/dat", "field": "angular_velocity.z", "unit": "rad/s"}}}  # fmt: skip
    with pytest.raises(ChannelMapError, match=r"no topic '/imu/dat' \(did you mean '/imu/data'"):
        read_source(bags["mcap"], channel_map_from_mapping(wrong_topic))
    wrong_field = {**BAG_MAP, "signals": {**BAG_MAP["signals"], "yaw_rate": {
        "topic": "/imu/data", "field": "angular_velocity.zz", "unit": "rad/s"}}}  # fmt: skip
    with pytest.raises(ChannelMapError, match=r"'angular_velocity.zz': no such field \(did you "
                       r"mean 'z'\?\); geometry_msgs/msg/Vector3 has x, y, z"):
        read_source(bags["mcap"], channel_map_from_mapping(wrong_field))
    not_a_number = {**BAG_MAP, "signals": {**BAG_MAP["signals"], "yaw_rate": {
        "topic": "/imu/data", "field": "angular_velocity", "unit": "rad/s"}}}  # fmt: skip
    with pytest.raises(ChannelMapError, match="is a geometry_msgs/msg/Vector3, not a number"):
        read_source(bags["mcap"], channel_map_from_mapping(not_a_number))


def test_a_header_less_topic_under_header_time_is_refused(bags):
    steer = {k: v for k, v in BAG_MAP["signals"]["steer_angle"].items() if k != "time"}
    channels = {**BAG_MAP, "signals": {**BAG_MAP["signals"], "steer_angle": steer}}
    with pytest.raises(ChannelMapError, match=r"/steering \(std_msgs/msg/Float64\) has no header"):
        read_source(bags["mcap"], channel_map_from_mapping(channels))


def test_a_message_type_without_its_definition_is_a_clear_error(tmp_path):
    """A custom type registered only for writing; the bag's stored definition removed."""
    store = typesys.get_typestore(typesys.Stores.LATEST)
    store.register(typesys.get_types_from_msg("float64 value", "my_msgs/msg/Steer"))
    bag = tmp_path / "custom"
    with rosbag2.Writer(bag, version=9, storage_plugin=rosbag2.StoragePlugin.SQLITE3) as writer:
        conn = writer.add_connection("/steer", "my_msgs/msg/Steer", typestore=store)
        for k in range(3):
            message = store.types["my_msgs/msg/Steer"](value=0.1 * k)
            writer.write(conn, T0 + k, store.serialize_cdr(message, "my_msgs/msg/Steer"))
    (db3,) = bag.glob("*.db3")
    with sqlite3.connect(db3) as db:
        db.execute("UPDATE message_definitions SET encoded_message_definition = ''")
    (bag / "metadata.yaml").unlink()
    channels = {"time": {"source": "receive"}, "signals": {
        name: {"topic": "/steer", "field": "value"} for name in BAG_MAP["signals"]}}  # fmt: skip
    with pytest.raises(LogError, match=r"my_msgs/msg/Steer is not a standard ROS 2 type and the "
                       "bag stores no definition"):
        read_source(db3, channel_map_from_mapping(channels))
    # with its definition the same type reads
    custom = tmp_path / "custom2"
    with rosbag2.Writer(custom, version=9, storage_plugin=rosbag2.StoragePlugin.MCAP) as writer:
        conn = writer.add_connection("/steer", "my_msgs/msg/Steer", typestore=store)
        for k in range(3):
            message = store.types["my_msgs/msg/Steer"](value=0.1 * k)
            writer.write(conn, T0 + k, store.serialize_cdr(message, "my_msgs/msg/Steer"))
    source = read_source(custom, channel_map_from_mapping(channels))
    assert np.allclose(source.signals[0].values, [0.0, 0.1, 0.2])


def test_channel_map_entries_for_bags_are_checked():
    signals = BAG_MAP["signals"]
    with pytest.raises(ChannelMapError, match="a topic entry needs field"):
        channel_map_from_mapping({**BAG_MAP, "signals": {**signals, "speed": {"topic": "/v"}}})
    with pytest.raises(ChannelMapError, match="not a mix"):
        channel_map_from_mapping({**BAG_MAP, "signals": {**signals, "speed": {"channel": "v"}}})
    with pytest.raises(ChannelMapError, match=r"source 'headr' \(did you mean 'header'"):
        channel_map_from_mapping({**BAG_MAP, "time": {"source": "headr"}})
    with pytest.raises(ChannelMapError, match="field and time belong to a topic entry"):
        channel_map_from_mapping({"time": {"channel": "t"}, "signals": {
            name: {"channel": name, "field": "x"} for name in signals}})  # fmt: skip


def test_a_bag_needs_a_topic_map_and_a_table_refuses_one(bags, clean_log):
    with pytest.raises(ChannelMapError, match="a ROS 2 bag needs a channel map"):
        read_source(bags["mcap"])
    with pytest.raises(ChannelMapError, match="time: a ROS 2 bag needs"):
        read_source(bags["mcap"], channel_map_from_mapping({**BAG_MAP, "time": None}))
    with pytest.raises(ChannelMapError, match="its entries name topics"):
        read_source(clean_log, channel_map_from_mapping(BAG_MAP))


def test_a_missing_rosbags_names_the_extra(tmp_path, monkeypatch):
    for name in [m for m in sys.modules if m == "rosbags" or m.startswith("rosbags.")]:
        monkeypatch.setitem(sys.modules, name, None)  # import rosbags... raises ImportError
    monkeypatch.setitem(sys.modules, "rosbags", None)
    (tmp_path / "run.mcap").write_bytes(b"\x89MCAP0\r\n")
    (tmp_path / "map.yaml").write_text("time: {source: receive}\nsignals:\n" + "".join(
        f"  {name}: {{topic: /x, field: data}}\n" for name in BAG_MAP["signals"]))  # fmt: skip
    done = run_truthsim("estimate", "--log", "run.mcap", "--channels", "map.yaml", "--vehicle",
                        "paper-sedan", "--observer", "fixed-ekf", cwd=tmp_path)  # fmt: skip
    assert done.returncode == 2, done.stderr
    assert "reading a ROS 2 bag needs rosbags: pip install 'truthsim[ros]'" in done.stderr


@pytest.mark.parametrize("storage", ["mcap", "sqlite3"])
def test_the_direct_storage_readers_equal_rosbags_message_iterator(bags, storage):
    """The MCAP record walk and the SQLite3 query find the same messages, bytes and receive
    times as rosbags' own reader."""
    from observers.logs.ros_bags import _raw_messages, _read_direct

    topics = ["/imu/data", "/steering", "/vehicle/twist", "/ins/odometry"]
    direct = _read_direct(bags[storage], topics)
    reader = rosbag2.Reader(bags[storage])
    reader.open()
    try:
        for topic in topics:
            connections = [c for c in reader.connections if c.topic == topic]
            expected = _raw_messages(reader, connections, bags[storage])
            assert np.array_equal(direct[topic].receive_time, expected.receive_time)
            assert list(direct[topic].each()) == list(expected.each())
    finally:
        reader.close()


def test_a_bags_inputs_section_feeds_a_replay(bags, clean_log):
    """The map's ``inputs:`` entries (per-wheel steer, a_x) are topics too: the bag reader
    reads them, so ``truthsim replay`` gets each front wheel's angle and the feed-forward
    from a bag as from a table."""
    from truthsim.twin.replay import read_replay_inputs

    log = pd.read_csv(clean_log)
    mapping = {**BAG_MAP, "inputs": {
        "steer_angle_front_left": {"topic": "/steering", "field": "data", "unit": "deg",
                                   "time": "receive"},
        "steer_angle_front_right": {"topic": "/vehicle/twist", "field": "twist.linear.y",
                                    "unit": "rad"},
        "longitudinal_acceleration": {"topic": "/imu/data", "field": "linear_acceleration.x",
                                      "unit": "m/s^2"}}}  # fmt: skip
    channel_map = channel_map_from_mapping(mapping)
    assert channel_map.names_topics
    source = read_source(bags["mcap"], channel_map)
    by_column = {channel.column: channel for channel in source.inputs}
    left = by_column["steer_angle_front_left [rad]"]  # the steering topic: 16 δ in deg
    assert np.allclose(
        left.values, 16.0 * log[signal_names.STEER_ANGLE].to_numpy()[::2], rtol=1e-12
    )
    right = by_column["steer_angle_front_right [rad]"]  # the twist's v_y field: 0.1
    assert right.time.size == math.ceil(len(log) / 5) and np.all(right.values == 0.1)
    assert np.array_equal(by_column["longitudinal_acceleration [m/s^2]"].values,
                          np.full(len(log), 0.5))  # fmt: skip
    inputs = read_replay_inputs(bags["mcap"], channel_map)
    assert any("each front wheel" in line for line in inputs.described)
    assert np.allclose(inputs.speed_rate, 0.5)
    # the mean and the difference of the two wheels' channels on the replay's grid
    wheel = np.interp(inputs.time, left.time, left.values)
    assert np.allclose(inputs.steer_angle, 0.5 * (wheel + 0.1), atol=1e-12)
    assert np.allclose(inputs.steer_angle_difference, wheel - 0.1, atol=1e-12)


def test_a_map_with_topic_inputs_but_channel_signals_is_refused():
    mapping = {"time": {"channel": "t", "unit": "s"},
               "signals": {name: {"channel": name, "unit": unit} for name, unit in (
                   ("steer_angle", "rad"), ("speed", "m/s"), ("yaw_rate", "rad/s"),
                   ("lateral_acceleration", "m/s^2"))},
               "inputs": {"longitudinal_acceleration": {"topic": "/imu/data",
                                                        "field": "linear_acceleration.x",
                                                        "unit": "m/s^2"}}}  # fmt: skip
    with pytest.raises(ChannelMapError, match="not a mix"):
        channel_map_from_mapping(mapping)
