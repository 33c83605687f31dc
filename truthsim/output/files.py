"""Writing outputs: whole files atomically, whole output folders by a swap.

A file is written to a temporary name beside its target and renamed into place, so an
interrupted run never leaves a half-written file. A run's output folder (``bench --out``,
``estimate --out``) is written as a new temporary folder beside it and swapped in when the run
has finished: the folder then holds exactly that run's files — never a previous run's figures
or time series beside the new results — and a run that fails leaves the old folder as it was.
A folder truthsim writes carries a marker file, :data:`OUTPUT_MARKER`; a non-empty folder
without it is not replaced unless the user says ``--force``. Files and folders get the modes a
plain ``open()`` / ``mkdir()`` would give them under the user's umask.
"""

from __future__ import annotations

import gzip
import io
import os
import shutil
import tempfile
from collections.abc import Callable, Iterator, Mapping
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pandas as pd

from truthsim.errors import ConfigError

CSV_FLOAT_FORMAT = "%.10g"


#: the file that marks a folder as a truthsim output folder (safe to replace)
OUTPUT_MARKER = ".truthsim-output"


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def atomic_write(path: Path, write: Callable[[Path], None]) -> None:
    """Call ``write(tmp)`` on a temporary file beside ``path``, then rename it to ``path``;
    the file gets the mode ``open()`` would give it (0666 less the umask)."""
    if path.is_dir():
        raise ConfigError(f"{path}: is a folder; expected a file name")
    path.parent.mkdir(parents=True, exist_ok=True)
    handle, tmp_name = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    os.close(handle)
    tmp = Path(tmp_name)
    try:
        write(tmp)
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()


def inside(root: Path, *parts: str) -> Path:
    """``root / parts``, refused unless it resolves inside ``root`` (no ``..``, no absolute
    part, no link out of it): every path a report writes goes through here."""
    path = root.joinpath(*parts)
    if not path.resolve().is_relative_to(root.resolve()):
        raise ConfigError(f"{'/'.join(parts)!r}: would be written outside {root}")
    return path


def check_output_folder(out: Path, *, force: bool = False) -> Path:
    """``out`` as an absolute path, refused when it cannot be an output folder: the root,
    the home folder, a folder holding the working directory, a file, or a non-empty folder
    without the truthsim marker (unless ``force``)."""
    out = Path(os.path.abspath(out))
    if out == Path(out.anchor) or out == Path.home() or Path.cwd().is_relative_to(out):
        raise ConfigError(
            f"--out {out}: holds the working directory (or is the home or root folder); "
            "an output folder is replaced by each run: choose a folder of its own"
        )
    if out.exists() and not out.is_dir():
        raise ConfigError(f"--out {out}: is a file; expected a folder (it would be replaced)")
    if out.is_dir() and not force and not (out / OUTPUT_MARKER).is_file():
        if any(out.iterdir()):
            raise ConfigError(
                f"--out {out}: a non-empty folder that truthsim did not write; it would be "
                "replaced: choose another folder, or pass --force to replace it"
            )
    return out


def prepare_output_folder(out: Path, *, force: bool = False) -> Path:
    """A folder that outputs are added to over several runs (a study's run store and
    report): checked like :func:`output_folder`'s target, created, and marked as truthsim's."""
    out = check_output_folder(out, force=force)
    out.mkdir(parents=True, exist_ok=True)
    marker = out / OUTPUT_MARKER
    if not marker.is_file():
        marker.write_text("written by truthsim; its next run adds to it\n")
        os.chmod(marker, 0o666 & ~_umask())
    return out


@contextmanager
def output_folder(out: Path, *, force: bool = False) -> Iterator[Path]:
    """A new, empty staging folder for a run whose outputs belong in ``out``; when the block
    ends without an error the staging folder replaces ``out`` (module docstring), else it is
    removed and ``out`` is untouched. Refuses an existing file, and a non-empty folder without
    the truthsim marker unless ``force``."""
    out = check_output_folder(out, force=force)
    out.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(dir=out.parent, prefix=f".{out.name}.", suffix=".new"))
    try:
        os.chmod(staging, 0o777 & ~_umask())
        yield staging
        (staging / OUTPUT_MARKER).write_text("written by truthsim; replaced by its next run\n")
        os.chmod(staging / OUTPUT_MARKER, 0o666 & ~_umask())
        if out.exists():
            retired = Path(tempfile.mkdtemp(dir=out.parent, prefix=f".{out.name}.", suffix=".old"))
            os.replace(out, retired / out.name)
            os.replace(staging, out)
            shutil.rmtree(retired, ignore_errors=True)
        else:
            os.replace(staging, out)
    finally:
        if staging.exists():
            shutil.rmtree(staging, ignore_errors=True)


#: rows formatted at a time by the CSV writer (bounds its memory on hour-long logs)
CSV_CHUNK_ROWS = 50_000


#: what the writers take: a DataFrame, or columns by name (equal lengths)
Table = pd.DataFrame | Mapping[str, np.ndarray]


def _plain_numeric_columns(table: Table) -> tuple[list[str], list[np.ndarray]] | None:
    """(names, arrays) when every column is float, int or bool and no name needs CSV
    quoting; None otherwise (pandas writes those)."""
    names = [str(name) for name in (table.columns if isinstance(table, pd.DataFrame) else table)]
    if any(any(ch in name for ch in ',"\r\n') for name in names):
        return None
    if isinstance(table, pd.DataFrame):
        arrays = [table[name].to_numpy() for name in table.columns]
    else:
        arrays = [np.asarray(values) for values in table.values()]
    if any(array.dtype.kind not in "fiub" or array.ndim != 1 for array in arrays):
        return None
    return names, arrays


def csv_chunks(names: list[str], arrays: list[np.ndarray]) -> Iterator[str]:
    """The CSV text of numeric columns in chunks of rows, exactly as pandas'
    ``to_csv(index=False, float_format=CSV_FLOAT_FORMAT)`` writes them (header first; floats
    as ``%.10g``, NaN as an empty field; ints and bools as ``str``), about 3x faster: one
    ``%`` per row instead of one formatter call per value."""
    yield ",".join(names) + "\n"
    rows = len(arrays[0]) if arrays else 0
    for start in range(0, rows, CSV_CHUNK_ROWS):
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


def _write_csv(table: Table, path: Path, compress: bool) -> None:
    """CSV text into ``path``, gzip-compressed if ``compress`` (without a time stamp in the
    gzip header, so the same table gives the same bytes)."""
    plain = _plain_numeric_columns(table)
    with path.open("wb") as raw:
        stream = gzip.GzipFile("", "wb", 6, raw, mtime=0) if compress else raw
        with io.TextIOWrapper(stream, encoding="utf-8", newline="") as handle:
            if plain is not None:
                for text in csv_chunks(*plain):
                    handle.write(text)
            else:
                frame = table if isinstance(table, pd.DataFrame) else pd.DataFrame(table)
                frame.to_csv(handle, index=False, float_format=CSV_FLOAT_FORMAT)


def write_frame(table: Table, path: Path) -> None:
    """A DataFrame or columns by name as CSV (``.csv``, or gzip-compressed ``.csv.gz``) or
    Parquet (``.parquet``), by suffix, atomically."""
    if path.suffix == ".parquet":
        try:
            import pyarrow  # noqa: F401 - pandas' Parquet engine
        except ImportError:
            raise ConfigError(
                f"{path}: Parquet output needs pyarrow: pip install 'truthsim[parquet]'"
            ) from None
        frame = table if isinstance(table, pd.DataFrame) else pd.DataFrame(table)
        atomic_write(path, lambda tmp: frame.to_parquet(tmp, index=False))
    else:
        compress = path.name.endswith(".gz")
        atomic_write(path, lambda tmp: _write_csv(table, tmp, compress))


def write_text(text: str, path: Path) -> None:
    atomic_write(path, lambda tmp: tmp.write_text(text))
