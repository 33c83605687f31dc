"""Reading a measurement file's channels through a channel map: CSV, Parquet, MDF4, ROS 2.

:func:`read_source` returns every channel the map names as its own (time [s], value [SI])
arrays — the channels of a CSV or Parquet table share one time column, those of an MDF4 file
(ASAM MDF 4, read with ``asammdf``: the optional extra ``truthsim[mdf]``) each have their own
master time, often at different rates. Empty cells stay NaN (a missing sample, handled as a
gap by :mod:`observers.logs.resample`); a cell that is not a number is an error naming the column
and the row. Putting the channels on one time grid is :mod:`observers.logs.resample`'s job.

Formats by file name: ``.csv`` and ``.csv.gz`` (comma-separated, header first, as in
:mod:`observers.logs.tables`), ``.parquet``, ``.mf4`` / ``.mdf`` (MDF4), and ROS 2 bags — ``.mcap``,
``.db3`` or a bag folder with its ``metadata.yaml`` (:mod:`observers.logs.ros_bags`, the extra
``truthsim[ros]``), whose topics also come with their own times.
"""

from __future__ import annotations

import gc
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from observers.logs.channels import (
    DATETIME,
    SIGNALS,
    TIME_UNITS,
    TRUTH,
    ChannelMap,
    ChannelMapError,
    ChannelSpec,
    map_from_units,
)
from observers.logs.ros_bags import is_ros_bag, read_bag
from observers.logs.tables import LogError, check_csv_header, read_table, require_parquet_engine
from truthsim.core import signal_names
from truthsim.core.checks import near_miss

MDF_SUFFIXES = (".mf4", ".mdf")


@dataclass(frozen=True)
class SourceChannel:
    """One signal as read: column (ours, e.g. ``yaw_rate [rad/s]`` or ``true_sideslip
    [rad]``), channel (the file's name, for messages), time [s] strictly increasing, values in
    SI units (NaN: a missing sample)."""

    column: str
    channel: str
    time: np.ndarray
    values: np.ndarray


@dataclass(frozen=True)
class SourceLog:
    """The channels of one file: path, the map used, the measured signals (in
    :data:`truthsim.core.signal_names.LOG_COLUMNS` order, without time), the truth channels and the
    map's further inputs (:data:`observers.logs.channels.INPUTS`, for a replay); shared_time: all
    channels come on one time base (a table)."""

    path: str
    channel_map: ChannelMap
    signals: tuple[SourceChannel, ...]
    truth: tuple[SourceChannel, ...]
    shared_time: bool
    time_description: str
    inputs: tuple[SourceChannel, ...] = ()


def is_mdf(path: str | Path) -> bool:
    return Path(path).suffix.lower() in MDF_SUFFIXES


def read_source(
    path: str | Path,
    channel_map: ChannelMap | None = None,
    state_names: tuple[str, ...] = (),
) -> SourceLog:
    """The map's channels of a CSV/Parquet/MDF4 file in SI units (module docstring).

    Without a map the file's channels must carry our names (:func:`channel_map_from_units`);
    ``state_names``: the observer's states, whose truth channels are read when present.
    """
    path = Path(path)
    if is_ros_bag(path) and path.exists():
        signals, truth, description, inputs = read_bag(path, channel_map)
        signals = tuple(SourceChannel(*channel) for channel in signals)
        truth = tuple(SourceChannel(*channel) for channel in truth)
        inputs = tuple(SourceChannel(*channel) for channel in inputs)
        return SourceLog(str(path), channel_map, signals, truth, False, description, inputs)
    if not path.is_file():
        raise LogError(f"{path}: no such file")
    if channel_map is not None and channel_map.names_topics:
        raise ChannelMapError(
            f"{channel_map.source}: its entries name topics, which only a ROS 2 bag has "
            f"(.mcap, .db3 or a bag folder); {path} is not one"
        )
    if is_mdf(path):
        return _read_mdf(path, channel_map, state_names)
    return _read_table(path, channel_map, state_names)


# ------------------------------------------------------------------------------ tables


def _read_table(path: Path, channel_map: ChannelMap | None, state_names: tuple[str, ...]):
    parquet = path.suffix.lower() == ".parquet"
    if parquet:
        require_parquet_engine(path)
    else:
        check_csv_header(path)
    try:
        if parquet:
            header = list(pd.read_parquet(path).columns)
        else:
            header = list(pd.read_csv(path, nrows=0).columns)
    except (ValueError, pd.errors.ParserError, OSError, EOFError) as exc:
        raise LogError(f"{path}: cannot be read as a table: {exc}") from exc
    if channel_map is None:
        channel_map = map_from_units({name: None for name in header}, state_names, str(path))
        if channel_map is None:
            missing = [c for c in signal_names.LOG_COLUMNS if c not in header]
            raise LogError(
                f"{path}: missing column(s) {', '.join(repr(c) for c in missing)}; a log needs "
                f"{', '.join(repr(c) for c in signal_names.LOG_COLUMNS)} — or a channel map "
                "(--channels MAP.yaml) that names the file's own channels and units"
            )
    if channel_map.time_channel is None:
        raise ChannelMapError(f"{channel_map.source}: time: a table needs its time channel")
    wanted = channel_map.channels()
    absent = [c for c in wanted if c not in header]
    if absent:
        raise ChannelMapError(
            f"{path}: no channel {absent[0]!r}{near_miss(absent[0], header)} (named in "
            f"{channel_map.source}); the file has {', '.join(header[:12])}"
            + (" ..." if len(header) > 12 else "")
        )
    frame = read_table(path, wanted)
    header_lines = None if parquet else 1
    time = _time_seconds(frame[channel_map.time_channel], channel_map, path, header_lines)
    _require_increasing(time, channel_map.time_channel, path, header_lines)
    signals = tuple(_table_channel(frame, spec, time, path, header_lines) for spec in
                    channel_map.signals)  # fmt: skip
    signals = tuple(sorted(signals, key=lambda s: signal_names.LOG_COLUMNS.index(s.column)))
    truth = tuple(
        _table_channel(frame, spec, time, path, header_lines, truth=True)
        for spec in channel_map.truth
    )
    inputs = tuple(
        _table_channel(frame, spec, time, path, header_lines) for spec in channel_map.inputs
    )
    name = channel_map.time_channel
    description = name if name.endswith("]") else f"{name} [{channel_map.time_unit}]"
    return SourceLog(str(path), channel_map, signals, truth, True, description, inputs)


def _where(row: int, header_lines: int | None) -> str:
    line = f" (line {row + header_lines + 1} of the file)" if header_lines is not None else ""
    return f"row {row}{line}"


def _time_seconds(
    raw: pd.Series, channel_map: ChannelMap, path: Path, header_lines: int | None
) -> np.ndarray:
    """The time channel in seconds: numbers times the unit's factor, or date-times as
    seconds since the first sample (unit ``datetime``)."""
    name = channel_map.time_channel
    is_datetime = pd.api.types.is_datetime64_any_dtype(raw) or pd.api.types.is_timedelta64_dtype(
        raw
    )
    if channel_map.time_unit == DATETIME:
        if pd.api.types.is_numeric_dtype(raw) and not pd.api.types.is_bool_dtype(raw):
            raise LogError(
                f"{path}: column {name!r} holds numbers (first {raw.iloc[0]:.10g}), not "
                "date-times; expected date-times for unit datetime — for a time in seconds "
                f"(or ms, us, ns) give time: {{channel: {name}, unit: s}} in the channel map"
            )
        try:
            stamps = raw if is_datetime else pd.to_datetime(raw, format="mixed")
        except (ValueError, TypeError) as exc:
            raise LogError(f"{path}: column {name!r}: not date-times ({exc})") from None
        if getattr(getattr(stamps, "dt", None), "tz", None) is not None:  # with a time zone
            stamps = stamps.dt.tz_convert("UTC").dt.tz_localize(None)
        if pd.api.types.is_timedelta64_dtype(stamps):
            nanoseconds = stamps.to_numpy().astype("timedelta64[ns]").astype(np.int64)
        else:
            nanoseconds = stamps.to_numpy().astype("datetime64[ns]").astype(np.int64)
        if stamps.isna().any():
            row = int(np.flatnonzero(stamps.isna().to_numpy())[0])
            raise LogError(f"{path}: column {name!r}, {_where(row, header_lines)}: no date-time")
        return (nanoseconds - nanoseconds[0]) * 1e-9
    if is_datetime:
        raise LogError(
            f"{path}: column {name!r} holds date-times ({raw.dtype}); expected seconds "
            "as numbers, e.g. (t - t[0]) in seconds — or a channel map with "
            f"time: {{channel: {name}, unit: datetime}}"
        )
    values = pd.to_numeric(raw, errors="coerce").to_numpy(dtype=float)
    bad = np.flatnonzero(~np.isfinite(values))
    if bad.size:
        row = int(bad[0])
        text = raw.iloc[row]
        hint = ""
        if isinstance(text, str) and pd.notna(pd.to_datetime(text, errors="coerce")):
            hint = f"; date-times need time: {{channel: {name}, unit: datetime}} in a channel map"
        raise LogError(
            f"{path}: column {name!r}, {_where(row, header_lines)}: value {text} is not a "
            f"finite number{hint}"
        )
    return values * TIME_UNITS[channel_map.time_unit]


def _require_increasing(
    time: np.ndarray, name: str | None, path: Path, header_lines: int | None
) -> None:
    if time.size < 2:
        raise LogError(f"{path}: needs at least two rows, has {time.size}")
    bad = np.flatnonzero(np.diff(time) <= 0)
    if bad.size:
        row = int(bad[0]) + 1
        raise LogError(
            f"{path}: column {name!r}, {_where(row, header_lines)}: time {time[row]:.10g} does not "
            f"increase (previous row: {time[row - 1]:.10g}; in seconds)"
        )


def _table_channel(
    frame: pd.DataFrame,
    spec: ChannelSpec,
    time: np.ndarray,
    path: Path,
    header_lines: int | None,
    truth: bool = False,
) -> SourceChannel:
    raw = frame[spec.channel]
    values = pd.to_numeric(raw, errors="coerce").to_numpy(dtype=float)
    bad = np.flatnonzero(np.isnan(values) & raw.notna().to_numpy())
    if bad.size:
        row = int(bad[0])
        kind, where = ("truth column", _where(row, None)) if truth else (
            "column", _where(row, header_lines))  # fmt: skip
        raise LogError(
            f"{path}: {kind} {spec.channel!r}, {where}: value {raw.iloc[row]!r} is not a number"
        )
    values = np.where(np.isfinite(values), values, np.nan)  # ±inf: as missing as an empty cell
    column = signal_names.TRUE_PREFIX + spec.column if truth else spec.column
    factor = spec.factor
    return SourceChannel(column, spec.channel, time, values if factor == 1.0 else values * factor)


# ------------------------------------------------------------------------------ MDF4


def _read_mdf(path: Path, channel_map: ChannelMap | None, state_names: tuple[str, ...]):
    """MDF4 through asammdf (imported here: an optional extra)."""
    try:
        from asammdf import MDF
    except ImportError:
        raise LogError(f"{path}: reading MDF4 needs asammdf: pip install 'truthsim[mdf]'") from None
    mdf = _open_mdf(MDF, path)
    try:
        names = [name for name in mdf.channels_db if name not in ("t", "time")]
        if channel_map is None:
            units = {}
            for name in names:
                if name.partition(" [")[0] in _OUR_NAMES:
                    units[name] = _mdf_get(mdf, name, path).unit or None
            channel_map = map_from_units(units, state_names, str(path))
            if channel_map is None:
                raise LogError(
                    f"{path}: no channel map given and the file's channels do not carry our "
                    f"names ({', '.join(SIGNALS)} with their units); give one with "
                    "--channels MAP.yaml"
                )
        absent = [c for c in channel_map.channels() if c != channel_map.time_channel and c not in
                  mdf.channels_db]  # fmt: skip
        if absent:
            raise ChannelMapError(
                f"{path}: no channel {absent[0]!r}{near_miss(absent[0], names)} (named in "
                f"{channel_map.source}); the file has {', '.join(names[:12])}"
                + (" ..." if len(names) > 12 else "")
            )
        signals = tuple(_mdf_channel(mdf, spec, path) for spec in channel_map.signals)
        signals = tuple(sorted(signals, key=lambda s: signal_names.LOG_COLUMNS.index(s.column)))
        truth = tuple(_mdf_channel(mdf, spec, path, truth=True) for spec in channel_map.truth)
        inputs = tuple(_mdf_channel(mdf, spec, path) for spec in channel_map.inputs)
    finally:
        mdf.close()
    return SourceLog(
        str(path), channel_map, signals, truth, False, "each channel's master time [s]", inputs
    )


#: channel names an MDF4 file without a map may use (with their units stored beside them)
_OUR_NAMES = set(SIGNALS) | set(TRUTH) | {signal_names.TRUE_PREFIX + name for name in TRUTH}


def _open_mdf(reader: type, path: Path) -> Any:
    """``reader(path)`` (asammdf's MDF), or one LogError line. asammdf raises many kinds of
    exception for a file that is not MDF4 or is cut short, and the half-built reader it
    leaves behind fails again in its ``__del__`` ("Exception ignored in MDF4.__del__" with a
    traceback, printed after our message): that object is collected here, with only that
    report silenced."""
    failure = None
    previous_hook = sys.unraisablehook

    def hook(unraisable: Any) -> None:
        if not getattr(unraisable.object, "__module__", "").startswith("asammdf"):
            previous_hook(unraisable)

    sys.unraisablehook = hook
    try:
        try:
            return reader(str(path))
        except Exception as exc:  # noqa: BLE001 - any failure of the reader is the file's
            failure = str(exc) or type(exc).__name__
        gc.collect()  # the half-built reader, while its __del__ report is silenced
    finally:
        sys.unraisablehook = previous_hook
    raise LogError(f"{path}: cannot be read as MDF4 (not MDF4, damaged or cut short?): {failure}")


def _mdf_get(mdf: Any, name: str, path: Path) -> Any:
    """The channel ``name`` of an MDF4 file; a LogError when the name is in more than one
    channel group (a map names a channel, not a group, so the choice would be silent)."""
    places = mdf.channels_db.get(name, ())
    if len(places) > 1:
        groups = sorted({group for group, _ in places})
        raise LogError(
            f"{path}: channel {name!r} occurs {len(places)} times (channel group(s) "
            f"{', '.join(map(str, groups))}); expected each channel the map reads once: "
            "rename the copies or export the file with one of them"
        )
    return mdf.get(name)


def _mdf_channel(mdf, spec: ChannelSpec, path: Path, truth: bool = False) -> SourceChannel:
    signal = _mdf_get(mdf, spec.channel, path)
    time = np.asarray(signal.timestamps, dtype=float)
    try:
        values = np.asarray(signal.samples, dtype=float)
    except (TypeError, ValueError):
        raise LogError(
            f"{path}: channel {spec.channel!r} does not hold numbers ({signal.samples.dtype})"
        ) from None
    if values.ndim != 1:
        raise LogError(f"{path}: channel {spec.channel!r} is not a scalar channel")
    _require_increasing(time, f"{spec.channel} (master time)", path, None)
    values = np.where(np.isfinite(values), values, np.nan)
    column = signal_names.TRUE_PREFIX + spec.column if truth else spec.column
    factor = spec.factor
    return SourceChannel(column, spec.channel, time, values if factor == 1.0 else values * factor)
