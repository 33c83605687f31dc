"""truthsim.output.plotting: envelopes keep what a pixel column shows, saves are atomic and
give the bytes of a plain ``savefig``."""

from __future__ import annotations

import io

import numpy as np
import pytest

from truthsim.output import plotting
from truthsim.output.plotting import envelope, new_figure, save_figure


def _runs(n: int, columns: int) -> np.ndarray:
    return np.linspace(0, n, columns + 1).astype(int)


def test_the_envelope_keeps_the_min_and_max_of_every_column():
    rng = np.random.default_rng(5)
    n, columns = 100_003, 250
    y = np.cumsum(rng.normal(size=n))
    y[rng.integers(0, n, 500)] = np.nan  # NaN samples are ignored for the extremes
    y[1000:1500] = np.nan  # and a column of NaN only stays a break
    x = np.arange(n) * 0.01
    xs, ys = envelope(x, y, columns)
    assert xs.size <= 4 * columns and np.all(np.diff(xs) > 0)  # in time order, no repeats
    assert xs[0] == x[0] and xs[-1] == x[-1]
    bounds = _runs(n, columns)
    for start, stop in zip(bounds[:-1], bounds[1:], strict=True):
        column = y[start:stop]
        kept = ys[(xs >= x[start]) & (xs <= x[stop - 1])]
        if np.all(np.isnan(column)):
            assert np.all(np.isnan(kept))
        else:
            assert np.nanmin(kept) == np.nanmin(column)
            assert np.nanmax(kept) == np.nanmax(column)


def test_a_short_series_is_drawn_as_it_is():
    x, y = np.arange(10.0), np.arange(10.0) ** 2
    xs, ys = envelope(x, y, columns=100)
    assert np.array_equal(xs, x) and np.array_equal(ys, y)


def _small_figure():
    figure = new_figure(4, 3, layout="constrained")
    ax = figure.subplots()
    ax.plot([0, 1, 2], [1, 3, 2], label="line")
    ax.set_xlabel("t [s]")
    ax.legend()
    figure.suptitle("title")
    return figure


def test_a_saved_figure_has_the_bytes_of_a_plain_savefig(tmp_path):
    """Laid out once and drawn once: the pixels (and bytes) savefig gives on its own."""
    reference = io.BytesIO()
    _small_figure().savefig(reference, format="png", dpi=plotting.DPI,
                            metadata={"Software": None})  # fmt: skip
    path = save_figure(_small_figure(), tmp_path / "figure.png")
    assert path.read_bytes() == reference.getvalue()


def test_a_failed_save_leaves_no_file(tmp_path, monkeypatch):
    figure = _small_figure()

    def broken(target, **kwargs):
        target.write_bytes(b"\x89PNG half a figure")
        raise OSError("disk full")

    monkeypatch.setattr(figure, "savefig", broken)
    with pytest.raises(OSError, match="disk full"):
        save_figure(figure, tmp_path / "figure.png")
    assert list(tmp_path.iterdir()) == []
