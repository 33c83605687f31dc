"""truthsim.output.files: the fast CSV writer gives pandas' bytes, writes are atomic."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from truthsim.output import csv_text, files
from truthsim.output.files import CSV_FLOAT_FORMAT, csv_chunks, write_frame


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


def _python_csv_text(names: list[str], arrays: list[np.ndarray]) -> str:
    """The CSV text as the writer made it before it was compiled: one Python ``%`` per row
    (``%.10g`` for floats, NaN empty, ``str`` for ints and bools): the reference."""
    cells = []
    for array in arrays:
        if array.dtype.kind == "f":
            cells.append(["" if x != x else CSV_FLOAT_FORMAT % x for x in array.tolist()])
        else:
            cells.append([str(x) for x in array.tolist()])
    rows = ["".join(",".join(row) + "\n") for row in zip(*cells, strict=True)]
    return ",".join(names) + "\n" + "".join(rows)


def _awkward_floats() -> np.ndarray:
    """Values where %.10g is easy to get wrong: signed zeros, NaN, infinities, ties of the
    11th digit (exactly representable halves), the edges of fixed notation (1e-4, 1e-5,
    1e9, 1e10), values next to powers of ten, subnormals, the largest double, integers,
    and random values and bit patterns over the whole range."""
    rng = np.random.default_rng(3)
    powers = 10.0 ** np.arange(-20, 40)
    special = [0.0, -0.0, np.nan, np.inf, -np.inf, 0.5, -2.5, 1234567890.5, 1234567891.5,
               9999999999.5, 99999.999995, 9.9999999995e-5, 1e-4, 1e-5, 0.00012345678905,
               1e9, 1e10, 999999999.96, 12345678901.0, 82068.0, -23448.0, 5e-324, 2.2e-308,
               1.7976931348623157e308, 0.1 + 0.2, 0.07 * 1.0, 1e-300, -1e300]  # fmt: skip
    parts = [
        np.array(special),
        powers, powers * (1 - 2**-52), powers * (1 + 2**-52), -powers,
        rng.normal(0.0, 0.02, 2000), rng.normal(1.2e5, 3e4, 2000),
        np.sign(rng.normal(size=3000)) * 10.0 ** rng.uniform(-30.0, 35.0, 3000),
        np.round(rng.normal(0.0, 1e4, 1000), 3),
        rng.integers(0, 2**63, 3000, dtype=np.int64).view(np.float64),
    ]
    return np.concatenate(parts)


def test_the_compiled_csv_text_is_the_python_formatting_on_awkward_values():
    values = _awkward_floats()
    rng = np.random.default_rng(4)
    arrays = [
        values,
        values[::-1].copy(),
        np.where(np.abs(values) < 3e38, values, 0.0).astype(np.float32),
        rng.integers(-(2**62), 2**62, values.size),
        np.resize(np.array([0, -1, 7, np.iinfo(np.int64).min, np.iinfo(np.int64).max]),
                  values.size),
        rng.integers(0, 2, values.size).astype(bool),
        rng.integers(0, 2**40, values.size).astype(np.uint64),
    ]  # fmt: skip
    names = [f"c{i}" for i in range(len(arrays))]
    assert "".join(csv_chunks(names, arrays)) == _python_csv_text(names, arrays)


def test_the_hard_values_are_formatted_by_python_in_their_places():
    """Ties of the 11th digit and values outside 1e-12..1e31 are left to Python: the
    compiled pass leaves a gap at the right place for each."""
    hard = np.array([[1234567890.5, 1.0], [2.0, 5e-324], [1e200, 1234567891.5]])
    assert csv_text._digits(1234567890.5)[0] == -1 and csv_text._digits(1e200)[0] == -1
    text = csv_text.csv_rows(hard, np.empty((3, 0), np.int64), np.zeros(2, np.int64),
                             np.array([0, 1]), CSV_FLOAT_FORMAT)  # fmt: skip
    assert text == b"1234567890,1\n2,4.940656458e-324\n1e+200,1234567892\n"


def test_status_strings_and_numbers_in_one_table_give_the_pandas_bytes(tmp_path):
    frame = pd.DataFrame({"case": ["dlc", "sine"], "observer_status": ["ok", "diverged"],
                          "beta_rmse_deg": [-0.0, 1e-7], "us_per_step": [3.0, np.nan]})
    write_frame(frame, tmp_path / "results.csv")
    expected = frame.to_csv(index=False, float_format=CSV_FLOAT_FORMAT)
    assert (tmp_path / "results.csv").read_text() == expected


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
