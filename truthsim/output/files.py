"""Writing output files atomically: a temporary file beside the target, renamed into place,
so an interrupted run never leaves a half-written file behind."""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable
from pathlib import Path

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
        atomic_write(
            path, lambda tmp: frame.to_csv(tmp, index=False, float_format=CSV_FLOAT_FORMAT)
        )


def write_text(text: str, path: Path) -> None:
    atomic_write(path, lambda tmp: tmp.write_text(text))
