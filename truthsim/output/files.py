"""Writing output files atomically: a temporary file beside the target, renamed into place,
so an interrupted run never leaves a half-written file behind."""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np
import pandas as pd

from truthsim.errors import ConfigError

CSV_FLOAT_FORMAT = "%.10g"


def atomic_write(path: Path, write: Callable[[Path], None]) -> None:
    """Call ``write(tmp)`` on a temporary file beside ``path``, then rename it to ``path``."""
    path.parent.mkdir(parents=True, exist_ok=True)
    handle, tmp_name = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    os.close(handle)
    tmp = Path(tmp_name)
    try:
        write(tmp)
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()


#: rows formatted at a time by the CSV writer (bounds its memory on hour-long logs)
CSV_CHUNK_ROWS = 50_000


def _is_plain_numeric(frame: pd.DataFrame) -> bool:
    """Every column float, int or bool and every name free of CSV quoting characters."""
    return all(dtype.kind in "fiub" for dtype in frame.dtypes) and not any(
        any(ch in str(name) for ch in ',"\r\n') for name in frame.columns
    )


def csv_chunks(frame: pd.DataFrame) -> Iterator[str]:
    """The CSV text of a numeric frame in chunks of rows, exactly as
    ``frame.to_csv(index=False, float_format=CSV_FLOAT_FORMAT)`` writes it (header first;
    floats as ``%.10g``, NaN as an empty field; ints and bools as ``str``), about 3x faster:
    one ``%`` per row instead of one formatter call per value."""
    yield ",".join(str(name) for name in frame.columns) + "\n"
    arrays = [frame[name].to_numpy() for name in frame.columns]
    for start in range(0, len(frame), CSV_CHUNK_ROWS):
        formats, values = [], []
        for array in arrays:
            chunk = array[start : start + CSV_CHUNK_ROWS]
            if chunk.dtype.kind == "f" and np.isnan(chunk).any():
                formats.append("%s")
                values.append([CSV_FLOAT_FORMAT % x if x == x else "" for x in chunk.tolist()])
            else:
                formats.append(CSV_FLOAT_FORMAT if chunk.dtype.kind == "f" else "%s")
                values.append(chunk.tolist())
        row = ",".join(formats) + "\n"
        yield "".join([row % cells for cells in zip(*values, strict=True)])


def _write_csv(frame: pd.DataFrame, path: Path) -> None:
    if not _is_plain_numeric(frame):
        frame.to_csv(path, index=False, float_format=CSV_FLOAT_FORMAT)
        return
    with path.open("w", newline="") as handle:
        for text in csv_chunks(frame):
            handle.write(text)


def write_frame(frame: pd.DataFrame, path: Path) -> None:
    """CSV or Parquet (by suffix), atomically."""
    if path.suffix == ".parquet":
        try:
            import pyarrow  # noqa: F401 - pandas' Parquet engine
        except ImportError:
            raise ConfigError(
                f"{path}: Parquet output needs pyarrow: pip install 'truthsim[parquet]'"
            ) from None
        atomic_write(path, lambda tmp: frame.to_parquet(tmp, index=False))
    else:
        atomic_write(path, lambda tmp: _write_csv(frame, tmp))


def write_text(text: str, path: Path) -> None:
    atomic_write(path, lambda tmp: tmp.write_text(text))
