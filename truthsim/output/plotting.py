"""The one way truthsim draws a figure: its style, figures made without ``pyplot``, long
series reduced to what a pixel column shows, and atomic PNG files.

Every figure of the project (a benchmark's, a study's, ``estimate``'s NIS figure, the twin's,
``tune``'s) is a plain :class:`matplotlib.figure.Figure` on an Agg canvas
(:func:`new_figure`): no display is needed, the process-wide backend is never set, and no
figure stays registered in ``pyplot`` (nothing leaks over many figures). :func:`save_figure`
writes it through :func:`truthsim.output.files.atomic_write` (an interrupted run leaves no
half-written PNG) without a version stamp in the metadata, so the same figure gives the same
bytes, and releases it.

matplotlib is imported only when a figure is made (``truthsim --help`` stays fast).
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from truthsim.output.files import atomic_write

if TYPE_CHECKING:
    from matplotlib.figure import Figure

#: resolution of every PNG file [dots per inch]
DPI = 110
#: one colour per observer (or case), in order
PALETTE = (
    "tab:blue",
    "tab:red",
    "tab:green",
    "tab:purple",
    "tab:orange",
    "tab:brown",
    "tab:pink",
    "tab:olive",
    "tab:cyan",
    "tab:gray",
)
#: one line style per observer, in order: where two estimates coincide the second still shows
LINESTYLES = ("-", "--", ":", "-.")
#: the truth's line
TRUTH_STYLE = {"color": "black", "linewidth": 1.8, "label": "truth"}
#: measured samples
MEASURED_STYLE = {
    "color": "0.55",
    "marker": ".",
    "markersize": 2.5,
    "linestyle": "none",
    "alpha": 0.6,
}
#: a series longer than this many points per pixel column is drawn as its envelope
ENVELOPE_POINTS_PER_COLUMN = 4


def new_figure(width: float, height: float, *, layout: str | None = None) -> Figure:
    """A figure of ``width`` × ``height`` inches on its own Agg canvas, at :data:`DPI`;
    ``layout``: a matplotlib layout engine ("constrained") or None (place the axes
    yourself, e.g. ``subplots_adjust``)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    figure = Figure(figsize=(width, height), dpi=DPI, layout=layout)
    FigureCanvasAgg(figure)
    return figure


def new_axes(
    rows: int,
    columns: int = 1,
    *,
    width: float = 9.0,
    row_height: float = 3.0,
    sharex: bool = True,
    **kwargs,
) -> tuple[Figure, np.ndarray]:
    """A constrained-layout figure of ``rows`` × ``columns`` axes (``row_height`` inches a
    row, 0.6 inch for the title), and its axes as a flat array."""
    figure = new_figure(width, row_height * rows + 0.6, layout="constrained")
    axes = figure.subplots(rows, columns, sharex=sharex, squeeze=False, **kwargs)
    return figure, axes.ravel()


def save_figure(figure: Figure, path: Path, dpi: float = DPI) -> Path:
    """Write ``figure`` as a PNG at ``dpi``, atomically, and release it; returns ``path``.

    A figure with a layout engine is laid out once, at ``dpi``, and then drawn once:
    ``savefig`` alone would lay it out and draw it twice (a draw to lay out, then the
    drawing); the pixels are the same.
    """
    engine = figure.get_layout_engine()
    if engine is not None:
        figure.set_dpi(dpi)
        engine.execute(figure)
        figure.set_layout_engine(None)
        if figure.get_layout_engine() is not None:  # a matplotlibrc that sets a layout
            figure.set_layout_engine(engine)
    atomic_write(
        Path(path),
        lambda tmp: figure.savefig(tmp, format="png", dpi=dpi, metadata={"Software": None}),
    )
    figure.clear()
    return Path(path)


def envelope(x: np.ndarray, y: np.ndarray, columns: int) -> tuple[np.ndarray, np.ndarray]:
    """``(x, y)`` reduced for a plot ``columns`` pixels wide: the samples split into
    ``columns`` runs of equal count, and of each run the first, smallest, largest and last
    sample, in their order in time. A line through them covers the same pixels as the line
    through every sample (each column keeps its extremes and its ends, so the joins between
    columns are drawn too); NaN is ignored within a run, and a run of NaN only gives NaN (a
    break in the line). A series of at most :data:`ENVELOPE_POINTS_PER_COLUMN` × columns
    samples is returned as it is."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    n = y.size
    if n <= ENVELOPE_POINTS_PER_COLUMN * columns:
        return x, y
    bounds = np.linspace(0, n, columns + 1).astype(int)
    starts, stops = bounds[:-1], bounds[1:]
    above = np.where(np.isnan(y), np.inf, y)  # NaN never the smallest
    below = np.where(np.isnan(y), -np.inf, y)  # nor the largest
    low = np.minimum.reduceat(above, starts)
    high = np.maximum.reduceat(below, starts)
    run = np.repeat(np.arange(columns), stops - starts)
    offset = np.arange(n) - starts[run]
    low_at = _first_where(above == low[run], run, offset, columns)
    high_at = _first_where(below == high[run], run, offset, columns)
    picks = np.stack([starts, starts + np.minimum(low_at, high_at),
                      starts + np.maximum(low_at, high_at), stops - 1], axis=1)  # fmt: skip
    index = picks.ravel()
    index = index[np.concatenate([[True], index[1:] != index[:-1]])]  # each sample once
    return x[index], y[index]  # a run of NaN only: NaN (a break in the line)


def _first_where(hit: np.ndarray, run: np.ndarray, offset: np.ndarray, columns: int) -> np.ndarray:
    """Per run, the offset of its first ``hit`` sample (0 when it has none)."""
    first = np.full(columns, np.iinfo(np.int64).max)
    np.minimum.at(first, run[hit], offset[hit])
    return np.where(first == np.iinfo(np.int64).max, 0, first)


def plot_series(ax, x: np.ndarray, y: np.ndarray, **style) -> None:
    """``ax.plot(x, y, **style)``, through :func:`envelope` for the axes' width in pixels
    (a long log's line looks the same and costs a few thousand points)."""
    width = ax.get_figure().get_figwidth() * DPI * ax.get_position().width
    ax.plot(*envelope(x, y, max(1, int(width))), **style)
