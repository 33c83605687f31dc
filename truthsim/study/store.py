"""The run store of a study: every finished point, kept durably the moment it ends.

One SQLite file, ``runs.sqlite`` in the study's output folder. Each finished point is one
row, written in its own transaction, so a study killed at any moment (even with SIGKILL) has
lost only the points that were running; the next run of the same command skips the stored
points. SQLite's journal makes a transaction all-or-nothing: a point is either stored whole or
not at all, never twice (its key is the primary key).

The store also holds the study's fingerprint (:meth:`truthsim.study.design.Study.fingerprint`):
runs of a study whose factors, observers or settings changed are not mixed with the old ones —
:meth:`RunStore.open` refuses, unless the caller starts afresh (``--restart``).
"""

from __future__ import annotations

import io
import json
import math
import sqlite3
from pathlib import Path
from typing import Any

import numpy as np

from truthsim.errors import ConfigError
from truthsim.study.run import PointResult

STORE_NAME = "runs.sqlite"
_SCHEMA = """
create table if not exists meta (key text primary key, value text not null);
create table if not exists points (
    key text primary key,
    point integer not null,
    seconds real not null,
    rows text not null,
    consistency text not null,
    series blob not null
);
"""


class RunStore:
    """Finished points of one study (module docstring). Use :meth:`open`."""

    def __init__(self, path: Path, connection: sqlite3.Connection) -> None:
        self.path = path
        self._connection = connection

    @classmethod
    def open(cls, path: Path, study_name: str, fingerprint: str, *, restart: bool) -> RunStore:
        """The store at ``path`` for the study with ``fingerprint``; a new one if there is
        none (or ``restart``); refused when it holds another study's runs."""
        path = Path(path)
        if restart and path.exists():
            path.unlink()
        try:
            connection = sqlite3.connect(path, isolation_level=None)
            connection.execute("pragma synchronous = full")
            connection.executescript(_SCHEMA)
            stored = dict(connection.execute("select key, value from meta").fetchall())
        except sqlite3.DatabaseError as exc:
            raise ConfigError(
                f"{path}: not a truthsim run store ({exc}); remove it or pass --restart"
            ) from None
        if not stored:
            with connection:
                connection.execute("begin")
                connection.executemany(
                    "insert into meta values (?, ?)",
                    [("study", study_name), ("fingerprint", fingerprint)],
                )
        elif stored.get("fingerprint") != fingerprint:
            count = connection.execute("select count(*) from points").fetchone()[0]
            connection.close()
            raise ConfigError(
                f"{path} holds {count} finished points of study {stored.get('study')!r} as it "
                "was when they ran; the study file has changed since (its factors, observers, "
                "seeds or settings), so those runs no longer match it: pass --restart to "
                "discard them and start again, or --out another folder"
            )
        return cls(path, connection)

    def done(self) -> set[str]:
        """Keys of the stored points."""
        return {key for (key,) in self._connection.execute("select key from points")}

    def add(self, result: PointResult) -> None:
        """Store one finished point, durably, in one transaction."""
        buffer = io.BytesIO()
        np.savez(buffer, **result.series)
        with self._connection:
            self._connection.execute("begin")
            self._connection.execute(
                "insert into points values (?, ?, ?, ?, ?, ?)",
                (
                    result.key,
                    result.index,
                    result.seconds,
                    _dumps(result.rows),
                    _dumps(result.consistency),
                    buffer.getvalue(),
                ),
            )

    def results(self) -> dict[str, PointResult]:
        """Every stored point by key."""
        found = {}
        for key, index, seconds, rows, consistency, series in self._connection.execute(
            "select key, point, seconds, rows, consistency, series from points"
        ):
            with np.load(io.BytesIO(series)) as arrays:
                loaded = {name: arrays[name] for name in arrays.files}
            found[key] = PointResult(
                index, key, json.loads(rows), json.loads(consistency), loaded, seconds
            )
        return found

    def close(self) -> None:
        self._connection.close()


def _dumps(records: list[dict[str, Any]]) -> str:
    """JSON of result records; numpy scalars as Python numbers, NaN kept (JSON's NaN)."""
    return json.dumps([{k: _plain(v) for k, v in r.items()} for r in records], allow_nan=True)


def _plain(value: Any) -> Any:
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and math.isnan(value):
        return math.nan
    return value
