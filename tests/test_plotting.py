"""truthsim.output.plotting: the band of a long series keeps what a pixel column shows,
saves are atomic and give the bytes of a plain ``savefig``."""

from __future__ import annotations

import io

import numpy as np
import pytest

from truthsim.output import plotting
from truthsim.output.plotting import column_extremes, new_figure, plot_series, save_figure


def test_the_band_keeps_the_min_and_max_of_every_column():
    rng = np.random.default_rng(5)
    n, columns = 100_003, 250
    y = np.cumsum(rng.normal(size=n))
    y[rng.integers(0, n, 500)] = np.nan  # NaN samples are ignored for the extremes
    y[1000:1500] = np.nan  # and a column of NaN only stays a gap
    x = np.arange(n) * 0.01
    start, low, high = column_extremes(x, y, columns)
    bounds = np.linspace(0, n, columns + 1).astype(int)
    assert np.array_equal(start, x[bounds[:-1]])
    for i, (first, stop) in enumerate(zip(bounds[:-1], bounds[1:], strict=True)):
        column = y[first:stop]
        if np.all(np.isnan(column)):
            assert np.isnan(low[i]) and np.isnan(high[i])
        else:
            assert low[i] == np.nanmin(column) and high[i] == np.nanmax(column)


def test_a_short_series_is_a_plain_line_a_long_one_its_band():
    figure = new_figure(4, 3)
    ax = figure.subplots()
    plot_series(ax, np.arange(10.0), np.arange(10.0) ** 2, color="C0")
    assert len(ax.lines) == 1 and np.array_equal(ax.lines[0].get_ydata(), np.arange(10.0) ** 2)
    plot_series(ax, np.arange(100_000.0), np.sin(np.arange(100_000.0)), color="C1")
    assert len(ax.lines) == 1 and len(ax.collections) == 1  # the band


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


def _sine_figure(path, frequency):
    figure = new_figure(3, 2)
    x = np.linspace(0, 1, 200)
    figure.subplots().plot(x, np.sin(2 * np.pi * frequency * x))
    return save_figure(figure, path)


def _refuse(path):
    raise ValueError(f"{path.name}: no figure")


@pytest.mark.skipif(plotting.available_processors() < 2, reason="one processor: no workers")
def test_figures_drawn_by_workers_have_the_bytes_of_figures_drawn_here(tmp_path):
    import functools

    jobs = [functools.partial(_sine_figure, tmp_path / f"worker-{k}.png", k) for k in (1, 2, 3)]
    jobs.append(lambda: None)  # a job that draws nothing
    with plotting.FigureJobs(jobs, labels=["1", "2", "3", "none"]) as drawing:
        assert drawing._pool is not None  # in worker processes
        results = list(drawing.results())
    assert results == [tmp_path / f"worker-{k}.png" for k in (1, 2, 3)] + [None]  # in order
    drawn_by_workers = [path.read_bytes() for path in results[:3]]
    here_jobs = [functools.partial(_sine_figure, tmp_path / f"here-{k}.png", k) for k in (1, 2, 3)]
    with plotting.FigureJobs(here_jobs, processes=0) as here:  # processes=0: drawn here
        assert here._pool is None
        drawn_here = [path.read_bytes() for path in here.results()]
    assert drawn_here == drawn_by_workers
    assert len(set(drawn_here)) == 3  # three different figures


def test_a_workers_error_is_raised_by_results(tmp_path):
    import functools

    jobs = [functools.partial(_sine_figure, tmp_path / "first.png", 1),
            functools.partial(_refuse, tmp_path / "second.png")]  # fmt: skip
    with plotting.FigureJobs(jobs) as drawing:
        results = drawing.results()
        assert next(results) == tmp_path / "first.png"
        with pytest.raises(ValueError, match="second.png: no figure"):
            next(results)
    assert not (tmp_path / "second.png").exists()
