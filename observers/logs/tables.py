"""The measurement-log format observers read (also a real car's log), and its checks.

A log is a table, one row per sample, with these columns (SI units in brackets)::

    t [s]                          sample time, strictly increasing
    steer_angle [rad]              road-wheel steer angle (steering-wheel angle / ratio), + left
    speed [m/s]                    forward speed
    yaw_rate [rad/s]               yaw-rate gyro, + turning left
    lateral_acceleration [m/s^2]   lateral accelerometer at the CG, + left

Optional ground-truth columns are scored when present. A truth column carries the name of an
observer state (``sideslip [rad]``, ``sideslip_rate [rad/s]``, ``yaw_acceleration [rad/s^2]``,
``cornering_stiffness_front [N/rad]``, ``cornering_stiffness_rear [N/rad]``,
``friction_coefficient [-]``), or the same name prefixed with ``true_``; the prefix is required
for quantities that are also measured (``true_yaw_rate [rad/s]``,
``true_lateral_acceleration [m/s^2]``). ``truthsim simulate`` writes exactly this format.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from truthsim.core.signal_names import LOG_COLUMNS, TIME, TRUE_PREFIX


class LogError(ValueError):
    """The log does not have the documented format; the message names the column and row."""


def validate_log(
    log: pd.DataFrame, source: str = "log", header_lines: int | None = None
) -> pd.DataFrame:
    """Check a log and return its required columns as float64 (a new frame).

    Raises :class:`LogError` for a missing column, a non-numeric or NaN/inf value (naming the
    column and the row, counted from 0 among the data rows — plus the file line when
    ``header_lines`` says how many lines precede the data), fewer than two rows, or time that
    does not strictly increase.
    """

    def where(row: int) -> str:
        line = f" (line {row + header_lines + 1} of the file)" if header_lines is not None else ""
        return f"row {row}{line}"

    missing = [c for c in LOG_COLUMNS if c not in log.columns]
    if missing:
        raise LogError(
            f"{source}: missing column(s) {', '.join(repr(c) for c in missing)}; "
            f"a log needs {', '.join(repr(c) for c in LOG_COLUMNS)}"
        )
    if len(log) < 2:
        raise LogError(f"{source}: needs at least two rows, has {len(log)}")
    out = {}
    for column in LOG_COLUMNS:
        values = pd.to_numeric(log[column], errors="coerce").to_numpy(dtype=float)
        bad = np.flatnonzero(~np.isfinite(values))
        if bad.size:
            row = int(bad[0])
            raise LogError(
                f"{source}: column {column!r}, {where(row)}: value {log[column].iloc[row]} is "
                "not a finite number"
            )
        out[column] = values
    steps = np.diff(out[TIME])
    bad = np.flatnonzero(steps <= 0)
    if bad.size:
        row = int(bad[0]) + 1
        raise LogError(
            f"{source}: column {TIME!r}, {where(row)}: time {out[TIME][row]} does not increase "
            f"(previous row: {out[TIME][row - 1]})"
        )
    return pd.DataFrame(out)


def log_signals(log: pd.DataFrame | np.ndarray, source: str = "log") -> np.ndarray:
    """The required columns of a log as one (n, 5) float array, in :data:`LOG_COLUMNS` order,
    with exactly the checks of :func:`validate_log` (whose errors it raises).

    ``log`` is a table, or already an (n, 5) array of those columns in that order. The checks
    run on the array, which is cheaper than :func:`validate_log`; a log that fails them goes
    through :func:`validate_log` for its error message.
    """
    if isinstance(log, np.ndarray):
        if log.ndim != 2 or log.shape[1] != len(LOG_COLUMNS):
            raise LogError(
                f"{source}: expected an (n, {len(LOG_COLUMNS)}) array of "
                f"{', '.join(LOG_COLUMNS)}, got shape {log.shape}"
            )
        signals = np.ascontiguousarray(log, dtype=float)
    else:
        signals = _required_columns(log)
    if (
        signals is None
        or signals.shape != (len(log), len(LOG_COLUMNS))
        or len(log) < 2
        or not np.all(np.isfinite(signals))
        or not np.all(signals[1:, 0] > signals[:-1, 0])
    ):
        if isinstance(log, np.ndarray):
            log = pd.DataFrame(signals, columns=list(LOG_COLUMNS))
        checked = validate_log(log, source)  # raises the LogError naming column and row
        signals = np.column_stack([checked[c].to_numpy() for c in LOG_COLUMNS])
    return signals


def _required_columns(log: pd.DataFrame) -> np.ndarray | None:
    """The LOG_COLUMNS of a table as an (n, 5) float array, unchecked; None if they cannot be
    read as floats. Whole-table conversion first: reading five columns one by one costs
    about 70 µs in pandas, the table at once (numeric columns) a few µs."""
    try:
        names = log.columns.tolist()  # plain strings: cheaper than pandas' index lookups
        if len(set(names)) == len(names):
            positions = [names.index(c) for c in LOG_COLUMNS]
            return np.ascontiguousarray(log.to_numpy()[:, positions], dtype=float)
    except (AttributeError, TypeError, ValueError):
        pass
    try:
        return np.column_stack([log[c].to_numpy(dtype=float) for c in LOG_COLUMNS])
    except (AttributeError, KeyError, TypeError, ValueError):
        return None


def read_log(path: str | Path, state_names: tuple[str, ...] | None = None) -> pd.DataFrame:
    """Read a CSV (also ``.csv.gz``) or Parquet log in this format and validate it strictly (a
    NaN is an error here; ``truthsim estimate`` reads through :mod:`observers.logs.sources`, where a
    NaN is a gap); returns its columns, the checked ones as float — all of them, or with
    ``state_names`` only the required ones and the truth columns of those states
    (:func:`truth_columns`; an hour-long log with every truth column then needs a fraction of
    the memory). Errors name the real cause: a file separated by ``;`` or tabs (a comma-decimal
    CSV), a comment line before the header, Parquet without pyarrow, time as date-times."""
    path = Path(path)
    if not path.is_file():
        raise LogError(f"{path}: no such file")
    parquet = path.suffix == ".parquet"
    if parquet:
        require_parquet_engine(path)
    else:
        check_csv_header(path)
    try:
        wanted = None
        if state_names is not None:
            header = (
                pd.read_parquet(path).columns if parquet else pd.read_csv(path, nrows=0).columns
            )
            names = set(LOG_COLUMNS) | set(state_names) | {TRUE_PREFIX + n for n in state_names}
            wanted = [c for c in header if c in names]
    except (ValueError, pd.errors.ParserError, OSError, EOFError) as exc:
        raise LogError(f"{path}: cannot be read as a table: {exc}") from exc
    frame = read_table(path, wanted)
    if TIME in frame.columns and (
        pd.api.types.is_datetime64_any_dtype(frame[TIME])
        or pd.api.types.is_timedelta64_dtype(frame[TIME])
    ):
        raise LogError(
            f"{path}: column {TIME!r} holds date-times ({frame[TIME].dtype}); expected seconds "
            "as numbers, e.g. (t - t[0]) in seconds"
        )
    header_lines = None if parquet else 1
    checked = validate_log(frame, source=str(path), header_lines=header_lines)
    for column in checked:
        frame[column] = checked[column].to_numpy()
    return frame


def require_parquet_engine(path: Path) -> None:
    """LogError naming the extra when pyarrow (pandas' Parquet engine) is missing."""
    try:
        import pyarrow  # noqa: F401 - pandas' Parquet engine
    except ImportError:
        raise LogError(
            f"{path}: reading Parquet needs pyarrow: pip install 'truthsim[parquet]'"
        ) from None


def check_csv_header(path: Path) -> None:
    """The first line of a CSV log must be its comma-separated header (LogError otherwise)."""
    import gzip

    opener = gzip.open if path.suffix == ".gz" else open
    try:
        with opener(path, "rt", errors="replace") as handle:
            first = handle.readline().strip()
    except (OSError, EOFError) as exc:
        raise LogError(f"{path}: cannot be read: {exc}") from exc
    if first.startswith("#"):
        raise LogError(
            f"{path}: line 1 is a comment ({first[:40]!r}); the header must be the first line "
            "(remove the comment lines)"
        )
    if "," not in first:
        for separator, name in ((";", "';'"), ("\t", "tabs")):
            if separator in first:
                raise LogError(
                    f"{path}: the fields are separated by {name} (a comma-decimal CSV?); a log "
                    "is comma-separated with '.' as the decimal point"
                )


def read_table(path: Path, columns: list[str] | None = None) -> pd.DataFrame:
    """``columns`` (None: all) of a CSV (also .csv.gz) or Parquet file; a file that cannot be
    read as a table is a :class:`LogError` with the reader's words."""
    try:
        if path.suffix == ".parquet":
            return pd.read_parquet(path, columns=columns)
        return pd.read_csv(path, usecols=columns)
    except (ValueError, pd.errors.ParserError, OSError, EOFError) as exc:
        raise LogError(f"{path}: cannot be read as a table: {exc}") from exc


def with_truth(log: pd.DataFrame, truth: pd.DataFrame) -> pd.DataFrame:
    """The log with every truth column but the time appended, each prefixed ``true_`` (the
    format ``truthsim simulate`` writes and :func:`truth_columns` reads); rows aligned."""
    return log.assign(**{TRUE_PREFIX + c: truth[c].to_numpy() for c in truth.columns if c != TIME})


def truth_columns(log: pd.DataFrame, state_names: tuple[str, ...]) -> dict[str, np.ndarray]:
    """The ground truth a log carries for the given observer states (see module docstring)."""
    found: dict[str, np.ndarray] = {}
    for name in state_names:
        if TRUE_PREFIX + name in log.columns:
            found[name] = _numbers(log, TRUE_PREFIX + name)
        elif name in log.columns and name not in LOG_COLUMNS:
            found[name] = _numbers(log, name)
    return found


def _numbers(log: pd.DataFrame, column: str) -> np.ndarray:
    """A truth column as floats (NaN stays NaN); LogError naming the first non-number."""
    values = pd.to_numeric(log[column], errors="coerce").to_numpy(dtype=float)
    bad = np.flatnonzero(np.isnan(values) & log[column].notna().to_numpy())
    if bad.size:
        row = int(bad[0])
        raise LogError(
            f"truth column {column!r}, row {row}: value {log[column].iloc[row]!r} is not a number"
        )
    return values
