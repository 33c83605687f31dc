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
#: a series of more points than this per pixel column is drawn as its band (plot_series)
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


def column_extremes(
    x: np.ndarray, y: np.ndarray, columns: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(x at the start of each column, smallest y, largest y) of ``columns`` runs of equal
    count (NaN ignored; a run of NaN only gives NaN): the band a dense line fills."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    starts = np.linspace(0, y.size, columns + 1).astype(int)[:-1]
    with np.errstate(invalid="ignore"):
        low = np.minimum.reduceat(np.where(np.isnan(y), np.inf, y), starts)
        high = np.maximum.reduceat(np.where(np.isnan(y), -np.inf, y), starts)
    empty = low > high  # NaN only
    return x[starts], np.where(empty, np.nan, low), np.where(empty, np.nan, high)


def plot_series(
    ax, x: np.ndarray, y: np.ndarray, *, color: str, lw: float = 1.0, **style
) -> None:
    """``ax.plot(x, y, color=color, lw=lw, **style)``; a series of more than
    :data:`ENVELOPE_POINTS_PER_COLUMN` samples per pixel column of the axes is drawn as the
    band between its smallest and largest value in each column (:func:`column_extremes`),
    outlined with the line's width: the pixels the dense line covers, at the cost of a few
    thousand points (a stroked zig-zag through 360 000 samples, or through their min and max
    points, costs seconds in Agg)."""
    columns = max(1, int(ax.get_figure().get_figwidth() * DPI * ax.get_position().width))
    if np.size(y) <= ENVELOPE_POINTS_PER_COLUMN * columns:
        ax.plot(x, y, color=color, lw=lw, **style)
        return
    start, low, high = column_extremes(x, y, columns)
    ax.fill_between(start, low, high, facecolor=color, edgecolor=color, linewidth=lw,
                    **style)  # fmt: skip
