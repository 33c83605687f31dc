"""truthsim.output.files: the fast CSV writer gives pandas' bytes, writes are atomic."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from truthsim.output import files
from truthsim.output.files import CSV_FLOAT_FORMAT, write_frame


def _awkward_frame(rows: int) -> pd.DataFrame:
    rng = np.random.default_rng(7)
    frame = pd.DataFrame(
        {
            "t [s]": np.arange(rows) * 0.01,
            "sideslip [rad]": rng.normal(0.0, 0.02, rows),
            "cornering_stiffness_front [N/rad]": rng.normal(1.2e5, 3e4, rows),
            "nis [-]": rng.chisquare(2, rows),
            "updated [-]": rng.integers(0, 2, rows),
            "flag [-]": rng.integers(0, 2, rows).astype(bool),
        }
    )
    frame.loc[::7, "nis [-]"] = np.nan  # NaN fields are written empty
    frame.loc[3, "sideslip [rad]"] = np.inf
    frame.loc[4, "sideslip [rad]"] = -np.inf
    frame.loc[5, "sideslip [rad]"] = -0.0
    frame.loc[6, "sideslip [rad]"] = 1e-300
    return frame


@pytest.mark.parametrize("rows", [7, 10, 2 * 50_000 + 3])
def test_fast_csv_writer_gives_exactly_the_pandas_bytes(tmp_path, rows, monkeypatch):
    monkeypatch.setattr(files, "CSV_CHUNK_ROWS", 10_000)  # several chunks, a short last one
    frame = _awkward_frame(rows)
    write_frame(frame, tmp_path / "fast.csv")
    expected = frame.to_csv(index=False, float_format=CSV_FLOAT_FORMAT)
    assert (tmp_path / "fast.csv").read_text() == expected


def test_text_columns_go_through_pandas_quoting(tmp_path):
    frame = pd.DataFrame({"case": ["a,b", 'say "x"'], "value": [1.5, np.nan]})
    write_frame(frame, tmp_path / "mixed.csv")
    assert (tmp_path / "mixed.csv").read_text() == 'case,value\n"a,b",1.5\n"say ""x""",\n'
    assert pd.read_csv(tmp_path / "mixed.csv")["case"].tolist() == ["a,b", 'say "x"']


def test_a_failed_write_leaves_nothing_behind(tmp_path):
    def broken(tmp):
        tmp.write_text("half")
        raise RuntimeError("disk full")

    with pytest.raises(RuntimeError, match="disk full"):
        files.atomic_write(tmp_path / "out.csv", broken)
    assert list(tmp_path.iterdir()) == []
