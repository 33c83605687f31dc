"""Writing outputs: whole files atomically, output folders without ever deleting a user's file.

A file is written to a temporary name beside its target and renamed into place, so an
interrupted run never leaves a half-written file. A run's output folder (``bench --out``,
``estimate --out``, a study's folder) follows four rules (the user's page:
``docs/reference/output-folders-and-stores.md``):

1. ``--out`` never holds an input of the run (the log, the channel map, the suite, study or
   vehicle file, a tyre or trace file): refused, ``--force`` or not.
2. A folder truthsim writes carries a marker file, :data:`OUTPUT_MARKER`, that lists the files
   truthsim wrote there. truthsim replaces or deletes only the files on that list; every
   other file in the folder is left alone.
3. A run is staged in a new folder and moved in when it has finished: its files replace those
   of the same names, and the files the previous run listed that this run did not write are
   deleted (the folder then holds no stale figures or time series). A run that fails leaves
   the folder as it was.
4. A non-empty folder without a marker, a file of the same name as an output that is not on
   the list, or a folder holding another kind of run's outputs (a study's store, say, for an
   ``estimate``) is refused unless ``--force``; with ``--force`` the run writes its files
   beside the others — it still deletes nothing it did not list.

Files and folders get the modes a plain ``open()`` / ``mkdir()`` would give them under the
user's umask.
"""

from __future__ import annotations

import gzip
import io
import os
import shutil
import tempfile
from collections.abc import Callable, Iterable, Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass
from fnmatch import fnmatch
from pathlib import Path

import numpy as np
import pandas as pd

from truthsim.errors import ConfigError

CSV_FLOAT_FORMAT = "%.10g"


#: the file that marks a folder as a truthsim output folder and lists the files truthsim wrote
OUTPUT_MARKER = ".truthsim-output"
_MARKER_HEADER = "truthsim output folder:"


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


@dataclass(frozen=True)
class Marker:
    """What a folder's :data:`OUTPUT_MARKER` says: the kind of run that wrote it (``bench``,
    ``estimate``, ``study``, ...) and the files truthsim wrote there (paths relative to the
    folder, ``/``). ``legacy``: the marker of an older truthsim, which listed nothing (its
    kind None, or ``study`` for a study folder's: :func:`prepare_output_folder` takes the
    study's own file names over)."""

    kind: str | None
    files: frozenset[str]
    legacy: bool = False


def read_marker(folder: Path) -> Marker | None:
    """The folder's marker, or None when it has none."""
    path = Path(folder) / OUTPUT_MARKER
    if not path.is_file():
        return None
    lines = path.read_text(errors="replace").splitlines()
    if not lines or not lines[0].startswith(_MARKER_HEADER):  # an older truthsim's marker:
        study = bool(lines) and "its next run adds to it" in lines[0]  # a study folder's
        return Marker("study" if study else None, frozenset(), legacy=True)
    kind = lines[0][len(_MARKER_HEADER) :].strip() or None
    files = {line for line in lines[1:] if line and not line.startswith("#")}
    return Marker(kind, frozenset(files))


def write_marker(folder: Path, kind: str, files: set[str] | frozenset[str]) -> None:
    """The marker of ``folder``: written by a ``kind`` run, owning ``files``."""
    text = "\n".join([
        f"{_MARKER_HEADER} {kind}",
        "# truthsim replaces or deletes only the files listed below (the files its runs wrote",
        "# here); every other file in this folder is left alone.",
        *sorted(files),
        "",
    ])  # fmt: skip
    atomic_write(Path(folder) / OUTPUT_MARKER, lambda tmp: tmp.write_text(text))


def check_output_folder(
    out: Path, *, kind: str, force: bool = False, inputs: Iterable[Path] = ()
) -> Path:
    """``out`` as an absolute path, refused when it cannot be an output folder of a ``kind``
    run (module docstring): the root, the home folder, a folder holding the working directory
    or one of the run's ``inputs``, a file; unless ``force``, a non-empty folder without a
    marker (or with an older truthsim's, which listed nothing) or holding another kind of
    run's outputs."""
    out = Path(os.path.abspath(out))
    if out == Path(out.anchor) or out == Path.home() or Path.cwd().is_relative_to(out):
        raise ConfigError(
            f"--out {out}: holds the working directory (or is the home or root folder); "
            "an output folder is replaced by each run: choose a folder of its own"
        )
    if out.exists() and not out.is_dir():
        raise ConfigError(f"--out {out}: is a file; expected a folder (it would be replaced)")
    resolved = out.resolve()
    for path in inputs:
        if Path(path).resolve().is_relative_to(resolved):
            raise ConfigError(
                f"--out {out}: holds {path}, an input of this run; write the outputs to a "
                "folder of their own"
            )
    if not out.is_dir() or force or not any(out.iterdir()):
        return out
    marker = read_marker(out)
    if marker is None:
        raise ConfigError(
            f"--out {out}: a non-empty folder that truthsim did not write; choose another "
            "folder, or pass --force to write into it (truthsim deletes no file it did not "
            "write)"
        )
    if marker.kind is None:
        raise ConfigError(
            f"--out {out}: written by an older truthsim that did not list its files; delete "
            "the folder or choose another, or pass --force to write into it"
        )
    if marker.kind != kind:
        raise ConfigError(
            f"--out {out}: holds the outputs of a truthsim {marker.kind} run; this {kind} run "
            f"would replace them: choose another folder, or pass --force"
        )
    return out


def prepare_output_folder(
    out: Path,
    *,
    kind: str,
    files: Iterable[str],
    force: bool = False,
    inputs: Iterable[Path] = (),
) -> Path:
    """A folder that outputs are added to over several runs (a study's run store and
    report): checked like :func:`output_folder`'s target, created, and marked as a ``kind``
    folder owning ``files`` (the names it will write). A file of one of those names that
    truthsim did not write is refused unless ``force``."""
    out = check_output_folder(out, kind=kind, force=force, inputs=inputs)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigError(f"--out {out}: cannot create the folder ({exc.strerror})") from None
    marker = read_marker(out)
    owned = set(marker.files) if marker is not None else set()
    files = set(files)
    if marker is not None and marker.legacy and marker.kind == kind:  # an older study folder
        owned |= files | {name for name in _files_below(out) if fnmatch(name, "figures/*")}
    if not force:
        _refuse_unlisted(out, [name for name in sorted(files) if name not in owned])
    if marker is None or marker.legacy or marker.kind != kind or not files <= owned:
        try:
            write_marker(out, kind, owned | files)
        except OSError as exc:
            raise ConfigError(f"--out {out}: cannot write into it ({exc.strerror})") from None
    return out


def _refuse_unlisted(out: Path, names: Iterable[str]) -> None:
    """Refuse when one of ``names`` exists in ``out`` (it is not on the marker's list)."""
    taken = [name for name in names if os.path.lexists(out / name)]
    if taken:
        more = f" (and {len(taken) - 1} more)" if len(taken) > 1 else ""
        raise ConfigError(
            f"--out {out}: {taken[0]}{more} was not written by truthsim and would be "
            "replaced: move it, or pass --force"
        )


def _files_below(folder: Path) -> set[str]:
    """Every file below ``folder`` as a relative ``/`` path, the marker left out."""
    return {
        path.relative_to(folder).as_posix()
        for path in folder.rglob("*")
        if not path.is_dir() and path.name != OUTPUT_MARKER
    }


@contextmanager
def output_folder(
    out: Path,
    *,
    kind: str,
    force: bool = False,
    inputs: Iterable[Path] = (),
    keep: Iterable[str] = (),
) -> Iterator[Path]:
    """A new, empty staging folder for a ``kind`` run whose outputs belong in ``out``
    (checked first, :func:`check_output_folder`); when the block ends without an error, the
    staged files move into ``out`` and the files the previous run listed that this run did
    not write are deleted, except those matching a ``keep`` pattern (fnmatch; a study keeps
    its run store). On an error the staging folder is removed and ``out`` is untouched."""
    out = check_output_folder(out, kind=kind, force=force, inputs=inputs)
    out.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(dir=out.parent, prefix=f".{out.name}.", suffix=".new"))
    try:
        os.chmod(staging, 0o777 & ~_umask())
        yield staging
        written = _files_below(staging)
        if not out.exists():
            write_marker(staging, kind, written)
            os.replace(staging, out)
        else:
            _move_in(staging, out, kind, written, force, tuple(keep))
    finally:
        if staging.exists():
            shutil.rmtree(staging, ignore_errors=True)


def _move_in(
    staging: Path, out: Path, kind: str, written: set[str], force: bool, keep: tuple[str, ...]
) -> None:
    """Move the staged files into ``out`` (:func:`output_folder`)."""
    marker = read_marker(out)
    owned = set(marker.files) if marker is not None else set()
    root = out.resolve()
    for name in sorted(written):
        target = out / name
        if not target.parent.resolve().is_relative_to(root) or target.is_dir():
            raise ConfigError(f"--out {out}: {name} cannot be written there (a folder or a link)")
    if not force:
        _refuse_unlisted(out, [name for name in sorted(written) if name not in owned])
    kept = {name for name in owned - written if any(fnmatch(name, k) for k in keep)}
    stale = owned - written - kept
    write_marker(out, kind, owned | written)  # a crash from here on leaves every file listed
    for name in sorted(written):
        target = out / name
        target.parent.mkdir(parents=True, exist_ok=True)
        os.replace(staging / name, target)
    for name in sorted(stale):
        target = out / name
        if target.parent.resolve().is_relative_to(root) and not target.is_dir():
            target.unlink(missing_ok=True)
            _remove_empty_parents(target.parent, out)
    write_marker(out, kind, written | kept)


def _remove_empty_parents(folder: Path, root: Path) -> None:
    """Remove ``folder`` and its parents below ``root`` while they are empty."""
    while folder != root and folder.is_relative_to(root) and folder.is_dir():
        if any(folder.iterdir()):
            return
        folder.rmdir()
        folder = folder.parent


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
    if any(array.dtype.kind == "u" and array.size and array.max() > np.iinfo(np.int64).max
           for array in arrays):  # fmt: skip
        return None  # beyond the compiled writer's int64
    return names, arrays


def csv_chunks(names: list[str], arrays: list[np.ndarray]) -> Iterator[str]:
    """The CSV text of numeric columns in chunks of rows, exactly as pandas'
    ``to_csv(index=False, float_format=CSV_FLOAT_FORMAT)`` writes them (header first; floats
    as ``%.10g``, NaN as an empty field; ints and bools as ``str``), formatted by the
    compiled :func:`truthsim.output.csv_text.format_rows` (about 10x faster than one
    Python ``%`` per row)."""
    from truthsim.output import csv_text  # imports numba: only when a table is written

    yield ",".join(names) + "\n"
    kinds = np.array([csv_text.FLOAT if a.dtype.kind == "f" else csv_text.BOOLEAN
                      if a.dtype.kind == "b" else csv_text.INTEGER for a in arrays])  # fmt: skip
    integer_kinds = kinds != csv_text.FLOAT  # ints and bools: one int64 matrix
    columns = np.zeros(len(arrays), dtype=np.int64)  # each column's place in its matrix
    for chosen in (integer_kinds, ~integer_kinds):
        columns[chosen] = np.arange(np.count_nonzero(chosen))
    rows = len(arrays[0]) if arrays else 0
    for start in range(0, rows, CSV_CHUNK_ROWS):
        stop = min(start + CSV_CHUNK_ROWS, rows)
        floats = np.empty((stop - start, int(np.count_nonzero(~integer_kinds))))
        integers = np.empty((stop - start, int(np.count_nonzero(integer_kinds))), np.int64)
        for array, kind, column in zip(arrays, kinds, columns, strict=True):
            target = floats if kind == csv_text.FLOAT else integers
            target[:, column] = array[start:stop]
        text = csv_text.csv_rows(floats, integers, kinds, columns, CSV_FLOAT_FORMAT)
        yield text.decode("ascii")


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
