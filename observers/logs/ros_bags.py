"""Reading a ROS 2 bag's topics through a channel map: MCAP or SQLite3, through ``rosbags``.

A ROS 2 bag (a folder with ``metadata.yaml``, or a single ``.mcap`` / ``.db3`` file) holds
topics of serialised messages. A channel-map entry names a topic and the path of a numeric
field inside its message (``{topic: /imu/data, field: angular_velocity.z, unit: rad/s}``,
:mod:`observers.logs.channels`); the map's ``time: {source: header}`` takes each message's
``header.stamp``, ``time: {source: receive}`` the time the recorder received it. Each entry
becomes one channel with its own time (topics come at their own rates; putting them on one
grid is :mod:`observers.logs.resample`'s job), in seconds since the bag's first message.

Message types: the standard ROS 2 messages (``sensor_msgs/msg/Imu``,
``geometry_msgs/msg/TwistStamped``, ``std_msgs/msg/Float64``, ``nav_msgs/msg/Odometry``, …,
those of ``rosbags``' typestore) work out of the box; any other type is read from the
definition the bag stores with its topic, and a type with neither is an error naming it.

Speed: the messages are not deserialised one by one. The storage files are read directly
(an MCAP file's chunks decompressed and their records located by one pass compiled by numba,
:func:`_mcap_records`; a SQLite3 file's ``messages`` table in one query per topic), so each
topic's raw messages lie in one byte array with a start per message, and the field is read
for every message at once by walking the
message definition's CDR layout (OMG DDS-XTypes CDR, as ROS 2 serialises it: each primitive
aligned to its size from the start of the payload, strings and sequences prefixed by a
uint32 length) with numpy arrays of byte positions, one per message. The first message is
also deserialised by ``rosbags`` and the two readings compared; a layout the walk does not
cover (a sequence of messages before the field) falls back to deserialising each message.

Needs the optional extra ``truthsim[ros]`` (``rosbags``); without it the error says so.
"""

from __future__ import annotations

from pathlib import Path

import numba
import numpy as np

from observers.logs.channels import ChannelMap, ChannelMapError, ChannelSpec
from observers.logs.tables import LogError
from truthsim.core import signal_names
from truthsim.core.checks import near_miss

#: file name endings of a ROS 2 bag stored as one file
ROS_SUFFIXES = (".mcap", ".db3")

#: CDR primitive types: numpy type (little-endian) and size [bytes] = alignment
_PRIMITIVES: dict[str, str] = {
    "bool": "u1", "byte": "u1", "char": "u1", "octet": "u1", "int8": "i1", "uint8": "u1",
    "int16": "i2", "uint16": "u2", "int32": "i4", "uint32": "u4", "int64": "i8",
    "uint64": "u8", "float32": "f4", "float64": "f8",
}  # fmt: skip
_CDR_HEADER = 4  # encapsulation: 2 bytes kind (0x0001: little-endian CDR), 2 bytes options


def is_ros_bag(path: str | Path) -> bool:
    """A ``.mcap`` or ``.db3`` file, or a folder holding a bag's ``metadata.yaml``."""
    path = Path(path)
    if path.is_dir():
        return (path / "metadata.yaml").is_file()
    return path.suffix.lower() in ROS_SUFFIXES


class _Unsupported(Exception):
    """A layout the vectorised walk does not cover (the reader then deserialises each
    message)."""


def read_bag(path: Path, channel_map: ChannelMap | None):
    """The map's topics and fields of the bag at ``path`` as SourceChannels (module
    docstring): (signals, truth, time description, inputs), each channel as (column,
    channel, time [s], values [SI]) — :class:`observers.logs.sources.SourceChannel`'s fields;
    inputs: the map's ``inputs:`` entries (a replay's per-wheel steer, a_x)."""
    try:
        from rosbags.rosbag2 import Reader
        from rosbags.typesys import Stores, get_types_from_idl, get_types_from_msg, get_typestore
    except ImportError:
        raise LogError(
            f"{path}: reading a ROS 2 bag needs rosbags: pip install 'truthsim[ros]'"
        ) from None
    if channel_map is None or not channel_map.names_topics:
        raise ChannelMapError(
            f"{path}: a ROS 2 bag needs a channel map whose entries name a topic and a field "
            "(--channels MAP.yaml; e.g. yaw_rate: {topic: /imu/data, field: angular_velocity.z, "
            "unit: rad/s})"
        )
    if channel_map.time_source is None:
        raise ChannelMapError(
            f"{channel_map.source}: time: a ROS 2 bag needs {{source: header}} (each message's "
            "header.stamp) or {source: receive} (the recorder's receive time)"
        )
    try:
        reader = Reader(path)
        reader.open()
    except Exception as exc:  # rosbags raises several kinds for a file that is not a bag
        raise LogError(f"{path}: cannot be read as a ROS 2 bag: {exc}") from None
    try:
        connections = {}
        for connection in reader.connections:
            connections.setdefault(connection.topic, []).append(connection)
        specs = (*channel_map.signals, *channel_map.truth, *channel_map.inputs)
        topics = list(dict.fromkeys(spec.topic for spec in specs))
        for topic in topics:
            if topic not in connections:
                known = sorted(connections)
                raise ChannelMapError(
                    f"{path}: no topic {topic!r}{near_miss(str(topic), known)} (named in "
                    f"{channel_map.source}); the bag has {', '.join(known[:12])}"
                    + (" ..." if len(known) > 12 else "")
                )
        typestore = get_typestore(Stores.LATEST)
        for topic in topics:
            for connection in connections[topic]:
                _register_type(typestore, connection, path, get_types_from_msg,
                               get_types_from_idl)  # fmt: skip
        raw = _read_direct(path, topics)
        if raw is None:
            raw = {topic: _raw_messages(reader, connections[topic], path) for topic in topics}
    finally:
        reader.close()

    for spec in specs:  # every field exists and is a number, before any is read
        _field_type(typestore, connections[spec.topic][0].msgtype, spec.field, path, spec.topic)
    stamps = {}
    for spec in specs:
        msgtype = connections[spec.topic][0].msgtype
        clock = spec.time_source or channel_map.time_source
        if (spec.topic, clock) in stamps:
            continue
        if clock == "receive":
            stamps[spec.topic, clock] = raw[spec.topic].receive_time
            continue
        if not _has_header(typestore, msgtype):
            raise ChannelMapError(
                f"{channel_map.source}: {spec.name}: topic {spec.topic} ({msgtype}) has no "
                "header stamp; use time: {source: receive} for the map, or time: receive in "
                "this entry"
            )
        messages = raw[spec.topic]
        sec = _field_values(typestore, msgtype, "header.stamp.sec", messages, path, spec.topic)
        nanosec = _field_values(typestore, msgtype, "header.stamp.nanosec", messages, path,
                                spec.topic)  # fmt: skip
        stamps[spec.topic, clock] = sec.astype(np.int64) * 1_000_000_000 + nanosec.astype(
            np.int64
        )
    origin = min(int(times.min()) for times in stamps.values() if times.size)

    def channel(spec: ChannelSpec, truth: bool) -> tuple[str, str, np.ndarray, np.ndarray]:
        messages = raw[spec.topic]
        msgtype = connections[spec.topic][0].msgtype
        values = _field_values(typestore, msgtype, spec.field, messages, path, spec.topic)
        values = values.astype(float)
        time = (stamps[spec.topic, spec.time_source or channel_map.time_source] - origin) * 1e-9
        order = np.argsort(time, kind="stable")
        if np.any(order != np.arange(order.size)):  # messages recorded out of stamp order
            time, values = time[order], values[order]
        _require_increasing(time, spec, path)
        values = np.where(np.isfinite(values), values, np.nan)
        column = signal_names.TRUE_PREFIX + spec.column if truth else spec.column
        factor = spec.factor
        return column, spec.channel, time, values if factor == 1.0 else values * factor

    signals = tuple(channel(spec, False) for spec in channel_map.signals)
    signals = tuple(sorted(signals, key=lambda s: signal_names.LOG_COLUMNS.index(s[0])))
    truth = tuple(channel(spec, True) for spec in channel_map.truth)
    inputs = tuple(channel(spec, False) for spec in channel_map.inputs)
    clocks = {spec.time_source or channel_map.time_source for spec in specs}
    clock = " and ".join(f"{c} {'stamps' if c == 'header' else 'times'}" for c in sorted(clocks))
    return signals, truth, f"each topic's {clock} [s since the bag's first message]", inputs


def _register_type(typestore, connection, path: Path, from_msg, from_idl) -> None:
    """Add the connection's message type from the bag's stored definition when the typestore
    lacks it; a clear error when the bag stores none."""
    if connection.msgtype in typestore.fielddefs:
        return
    definition = getattr(connection, "msgdef", None)
    text = getattr(definition, "data", definition) or ""
    fmt = getattr(getattr(definition, "format", None), "name", "MSG")
    if not text:
        raise LogError(
            f"{path}: topic {connection.topic}: message type {connection.msgtype} is not a "
            "standard ROS 2 type and the bag stores no definition of it (record with a "
            "rosbag2 that writes message definitions, or use standard message types)"
        )
    try:
        types = from_idl(text) if fmt == "IDL" else from_msg(text, connection.msgtype)
        typestore.register(types)
    except Exception as exc:  # rosbags' parsers raise several kinds
        raise LogError(
            f"{path}: topic {connection.topic}: the bag's definition of {connection.msgtype} "
            f"cannot be read: {exc}"
        ) from None


class _RawMessages:
    """A topic's raw messages: buffer (uint8), start and length of each message in it, the
    receive time of each [ns], in receive-time order."""

    def __init__(
        self, buffer: np.ndarray, start: np.ndarray, length: np.ndarray, receive_time: np.ndarray
    ) -> None:
        order = np.argsort(receive_time, kind="stable")
        self.buffer = buffer
        self.start, self.length = start[order], length[order]
        self.receive_time = receive_time[order]
        self.first = self.message(0)

    @classmethod
    def joined(cls, chunks: list, receive_time: np.ndarray) -> _RawMessages:
        lengths = np.fromiter(map(len, chunks), dtype=np.int64, count=len(chunks))
        start = np.zeros(lengths.size, dtype=np.int64)
        np.cumsum(lengths[:-1], out=start[1:])
        return cls(np.frombuffer(b"".join(chunks), dtype=np.uint8), start, lengths, receive_time)

    def message(self, k: int) -> bytes:
        return self.buffer[self.start[k] : self.start[k] + self.length[k]].tobytes()

    def each(self):
        return (self.message(k) for k in range(self.start.size))


def _raw_messages(reader, connections: list, path: Path) -> _RawMessages:
    chunks: list = []
    times: list[int] = []
    append_chunk, append_time = chunks.append, times.append
    for _connection, timestamp, data in reader.messages(connections=connections):
        append_time(timestamp)
        append_chunk(data)
    if not chunks:
        raise LogError(f"{path}: topic {connections[0].topic} has no messages")
    return _RawMessages.joined(chunks, np.asarray(times, dtype=np.int64))


def _storage_files(path: Path) -> list[Path]:
    if path.is_dir():
        return sorted([*path.glob("*.mcap"), *path.glob("*.db3")])
    return [path]


def _read_direct(path: Path, topics: list[str]) -> dict[str, _RawMessages] | None:
    """Each topic's raw messages read from the storage files themselves (module docstring);
    None when a file is not one the direct readers cover."""
    files = _storage_files(path)
    if not files or any(f.suffix.lower() not in ROS_SUFFIXES for f in files):
        return None
    pieces: dict[str, list[tuple]] = {topic: [] for topic in topics}
    for file in files:
        found = _read_mcap(file, topics) if file.suffix.lower() == ".mcap" else (
            _read_sqlite3(file, topics))  # fmt: skip
        if found is None:
            return None
        for topic, piece in found.items():
            pieces[topic].append(piece)
    raw = {}
    for topic, parts in pieces.items():
        offsets = np.cumsum([0] + [part[0].size for part in parts[:-1]])
        buffer = parts[0][0] if len(parts) == 1 else np.concatenate([p[0] for p in parts])
        start = np.concatenate([p[1] + offset for p, offset in zip(parts, offsets, strict=True)])
        if start.size == 0:
            raise LogError(f"{path}: topic {topic} has no messages")
        raw[topic] = _RawMessages(
            buffer, start, np.concatenate([p[2] for p in parts]),
            np.concatenate([p[3] for p in parts]),
        )  # fmt: skip
    return raw


def _read_sqlite3(file: Path, topics: list[str]) -> dict[str, tuple] | None:
    """(buffer, starts, lengths, receive times) per topic from a rosbag2 SQLite3 file."""
    import sqlite3

    try:
        with sqlite3.connect(f"file:{file}?mode=ro", uri=True) as db:
            ids = dict(db.execute("SELECT name, id FROM topics").fetchall())
            found = {}
            for topic in topics:
                rows = db.execute(
                    "SELECT timestamp, data FROM messages WHERE topic_id = ? ORDER BY timestamp",
                    (ids.get(topic, -1),),
                ).fetchall()
                times = np.fromiter((row[0] for row in rows), dtype=np.int64, count=len(rows))
                chunks = [row[1] for row in rows]
                raw = _RawMessages.joined(chunks, times) if rows else None
                found[topic] = (raw.buffer, raw.start, raw.length, raw.receive_time) if raw else (
                    np.zeros(0, np.uint8), *(np.zeros(0, np.int64),) * 3)  # fmt: skip
    except sqlite3.Error:
        return None
    return found


_MCAP_MAGIC = b"\x89MCAP0\r\n"
_CHANNEL, _MESSAGE, _CHUNK = 0x04, 0x05, 0x06


def _read_mcap(file: Path, topics: list[str]) -> dict[str, tuple] | None:
    """(buffer, starts, lengths, receive times) per topic from an MCAP file: every chunk
    decompressed into one buffer, its records located by :func:`_mcap_records`."""

    top = np.fromfile(file, dtype=np.uint8)
    if top[:8].tobytes() != _MCAP_MAGIC:
        return None
    ops, starts, lengths = _mcap_records(top, 8)
    pieces = [(top, ops, starts, lengths)]  # records outside chunks
    decompressed = []
    for at in starts[ops == _CHUNK]:
        uncompressed_size = int(top[at + 16 : at + 24].view("<u8")[0])
        compression_length = int(top[at + 28 : at + 32].view("<u4")[0])
        compression = top[at + 32 : at + 32 + compression_length].tobytes().decode()
        begin = at + 40 + compression_length
        end = begin + int(top[begin - 8 : begin].view("<u8")[0])
        if not compression:  # records in place: positions into the file's own buffer
            chunk_ops, chunk_starts, chunk_lengths = _mcap_records(top[:end], begin)
            pieces.append((top, chunk_ops, chunk_starts, chunk_lengths))
            continue
        if compression == "zstd":
            import zstandard

            records = zstandard.ZstdDecompressor().decompress(
                top[begin:end].tobytes(), uncompressed_size
            )
        elif compression == "lz4":
            import lz4.frame

            records = lz4.frame.decompress(top[begin:end].tobytes())
        else:
            return None
        decompressed.append(np.frombuffer(records, dtype=np.uint8))
    # decompressed chunks go after the file in one buffer
    offset = top.size
    buffer = np.concatenate([top, *decompressed]) if decompressed else top
    for chunk in decompressed:
        chunk_ops, chunk_starts, chunk_lengths = _mcap_records(chunk, 0)
        pieces.append((buffer, chunk_ops, chunk_starts + offset, chunk_lengths))
        offset += chunk.size
    channels: dict[int, str] = {}
    for _buffer, ops, starts, _lengths in pieces:
        for at in starts[ops == _CHANNEL]:
            channel_id = int(buffer[at : at + 2].view("<u2")[0])
            topic_length = int(buffer[at + 4 : at + 8].view("<u4")[0])
            channels[channel_id] = buffer[at + 8 : at + 8 + topic_length].tobytes().decode()
    ops = np.concatenate([piece[1] for piece in pieces])
    starts = np.concatenate([piece[2] for piece in pieces])
    lengths = np.concatenate([piece[3] for piece in pieces])
    messages = ops == _MESSAGE
    starts, lengths = starts[messages], lengths[messages]
    channel_ids = _read(buffer, starts, "u2")
    found = {}
    for topic in topics:
        ids = [i for i, name in channels.items() if name == topic]
        mine = np.isin(channel_ids, ids)
        at = starts[mine]
        found[topic] = (buffer, at + 22, lengths[mine] - 22, _read(buffer, at + 6, "i8"))
    return found


@numba.njit(cache=True)
def _mcap_records(buffer, begin):  # pragma: no cover - compiled
    """(opcode, content start, content length) of each record of an MCAP byte buffer from
    ``begin`` on (MCAP: opcode uint8, content length uint64 little-endian, content); stops
    at the footer (opcode 0x02) or the buffer's end."""
    size = buffer.size
    count = 0
    position = begin
    while position + 9 <= size:
        length = 0
        for i in range(8):
            length |= np.int64(buffer[position + 1 + i]) << (8 * i)
        count += 1
        if buffer[position] == 0x02:
            break
        position += 9 + length
    ops = np.empty(count, np.uint8)
    starts = np.empty(count, np.int64)
    lengths = np.empty(count, np.int64)
    position = begin
    for k in range(count):
        length = 0
        for i in range(8):
            length |= np.int64(buffer[position + 1 + i]) << (8 * i)
        ops[k] = buffer[position]
        starts[k] = position + 9
        lengths[k] = min(length, size - position - 9)
        position += 9 + length
    return ops, starts, lengths


def _has_header(typestore, msgtype: str) -> bool:
    fields = dict(typestore.fielddefs[msgtype][1])
    return fields.get("header", (None, None))[1] == "std_msgs/msg/Header"


def _field_values(
    typestore, msgtype: str, field: str, messages: _RawMessages, path: Path, topic: str
) -> np.ndarray:
    """The numeric field at ``field`` (a dotted path) of every message, as one array."""
    dtype = _field_type(typestore, msgtype, field, path, topic)
    kinds = messages.buffer[messages.start]  # first byte of the encapsulation: 0 BE, 1 LE
    if np.any(messages.buffer[messages.start + 1] != 1) or np.any(kinds != 0):
        return _deserialised(typestore, msgtype, field, messages)  # big-endian CDR, rare
    try:
        values = _walk(typestore, msgtype, field.split("."), messages)
    except _Unsupported:
        return _deserialised(typestore, msgtype, field, messages)
    first = _lookup(typestore.deserialize_cdr(messages.first, msgtype), field)
    if not (values[0] == first or (np.isnan(values[0]) and np.isnan(first))):
        return _deserialised(typestore, msgtype, field, messages)  # pragma: no cover - check
    return values.astype(dtype, copy=False)


def _field_type(typestore, msgtype: str, field: str, path: Path, topic: str) -> str:
    """The numpy type of the field; a ChannelMapError naming a field that does not exist or
    is not a number."""
    current = msgtype
    parts = field.split(".")
    for depth, part in enumerate(parts):
        fields = dict(typestore.fielddefs[current][1])
        where = f"{path}: topic {topic} ({msgtype}): field {'.'.join(parts[: depth + 1])!r}"
        if part not in fields:
            raise ChannelMapError(
                f"{where}: no such field{near_miss(part, list(fields))}; "
                f"{current} has {', '.join(fields)}"
            )
        kind, detail = fields[part]
        last = depth == len(parts) - 1
        if kind.name == "NAME":
            if last:
                subfields = ", ".join(name for name, _ in typestore.fielddefs[detail][1])
                raise ChannelMapError(
                    f"{where} is a {detail}, not a number; name one of its fields: {subfields}"
                )
            current = detail
            continue
        if kind.name == "BASE" and detail[0] in _PRIMITIVES and last:
            return _PRIMITIVES[detail[0]]
        raise ChannelMapError(f"{where} is not a number ({kind.name.lower()} {detail})")
    raise AssertionError("unreachable")  # pragma: no cover


def _lookup(message, field: str):
    for part in field.split("."):
        message = getattr(message, part)
    return float(message)


def _deserialised(typestore, msgtype: str, field: str, messages: _RawMessages) -> np.ndarray:
    """The slow path: every message deserialised by rosbags."""
    return np.fromiter(
        (_lookup(typestore.deserialize_cdr(data, msgtype), field) for data in messages.each()),
        dtype=float,
        count=messages.start.size,
    )


def _align(position: np.ndarray, base: np.ndarray, size: int) -> np.ndarray:
    return base + (position - base + size - 1) // size * size


def _read(buffer: np.ndarray, position: np.ndarray, code: str) -> np.ndarray:
    """The value of type ``code`` (little-endian) at each byte position."""
    return _gather(buffer, position, int(code[1])).view("<" + code).ravel()


@numba.njit(cache=True)
def _gather(buffer, position, size):  # pragma: no cover - compiled
    """The ``size`` bytes at each position, one row each."""
    out = np.empty((position.size, size), np.uint8)
    for k in range(position.size):
        for i in range(size):
            out[k, i] = buffer[position[k] + i]
    return out


def _walk(typestore, msgtype: str, parts: list[str], messages: _RawMessages) -> np.ndarray:
    """Read the field at ``parts`` of every message by walking the CDR layout with one byte
    position per message (module docstring)."""
    base = messages.start + _CDR_HEADER
    position = base.copy()
    current = msgtype
    for depth, part in enumerate(parts):
        for name, (kind, detail) in typestore.fielddefs[current][1]:
            if name != part:
                position = _skip(typestore, kind, detail, messages.buffer, position, base)
                continue
            if depth == len(parts) - 1:
                code = _PRIMITIVES[detail[0]]
                position = _align(position, base, int(code[1]))
                return _read(messages.buffer, position, code)
            current = detail
            break
    raise AssertionError("unreachable")  # pragma: no cover - _field_type checked the path


def _skip(typestore, kind, detail, buffer, position, base) -> np.ndarray:
    """Positions after one field of the given kind (rosbags' Nodetype and its details)."""
    if kind.name == "NAME":
        for _name, (sub_kind, sub_detail) in typestore.fielddefs[detail][1]:
            position = _skip(typestore, sub_kind, sub_detail, buffer, position, base)
        return position
    if kind.name == "BASE":
        type_name = detail[0]
        if type_name == "string":
            position = _align(position, base, 4)
            return position + 4 + _read(buffer, position, "u4").astype(np.int64)
        if type_name in _PRIMITIVES:
            size = int(_PRIMITIVES[type_name][1])
            return _align(position, base, size) + size
        raise _Unsupported(type_name)
    if kind.name == "ARRAY":
        (element_kind, element_detail), count = detail
        if element_kind.name == "BASE" and element_detail[0] in _PRIMITIVES:
            size = int(_PRIMITIVES[element_detail[0]][1])
            return _align(position, base, size) + count * size
        for _ in range(count):
            position = _skip(typestore, element_kind, element_detail, buffer, position, base)
        return position
    if kind.name == "SEQUENCE":
        (element_kind, element_detail), _bound = detail
        if element_kind.name == "BASE" and element_detail[0] in _PRIMITIVES:
            position = _align(position, base, 4)
            count = _read(buffer, position, "u4").astype(np.int64)
            position = position + 4
            size = int(_PRIMITIVES[element_detail[0]][1])
            return np.where(count > 0, _align(position, base, size), position) + count * size
        raise _Unsupported("a sequence of messages or strings")
    raise _Unsupported(kind.name)


def _require_increasing(time: np.ndarray, spec: ChannelSpec, path: Path) -> None:
    if time.size < 2:
        raise LogError(f"{path}: topic {spec.topic} needs at least two messages, has {time.size}")
    repeated = np.flatnonzero(np.diff(time) <= 0)
    if repeated.size:
        i = int(repeated[0]) + 1
        raise LogError(
            f"{path}: topic {spec.topic}, message {i}: time {time[i]:.9f} s repeats the one "
            "before it (two messages with one stamp; try time: {source: receive})"
        )
