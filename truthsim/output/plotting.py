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

import os
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, TypeVar

import numpy as np

from truthsim.output.files import atomic_write

if TYPE_CHECKING:
    from matplotlib.figure import Figure

T = TypeVar("T")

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


class FigureJobs:
    """Figures drawn in worker processes while the caller goes on: each job is a function
    of no argument that draws and saves one figure (:func:`save_figure`) and returns what the
    caller wants back (its path, or None when it draws nothing).

    On a machine with more than one processor the jobs run in ``fork``-started worker
    processes (at most one per processor), which inherit the jobs and their data from this
    process: nothing is pickled but the job's index and its result, and a figure's bytes do
    not depend on the process that draws it. With one processor, where ``fork`` does not
    exist, or in a daemonic worker process (which may start none), :meth:`results` runs
    them here, one after the other. A job's exception is raised from :meth:`results`. Use
    it as a context manager: leaving it stops the workers.
    """

    def __init__(
        self,
        jobs: Sequence[Callable[[], T]],
        *,
        labels: Sequence[str] = (),
        processes: int | None = None,
    ) -> None:
        global _JOBS
        self._jobs = list(jobs)
        self.labels = tuple(labels)  # what each job draws, for a progress display
        self._pool = None
        processes = min(available_processors() if processes is None else processes,
                        len(self._jobs))  # fmt: skip
        if processes >= 1 and available_processors() > 1:
            import multiprocessing

            if ("fork" in multiprocessing.get_all_start_methods()
                    and not multiprocessing.current_process().daemon):  # fmt: skip
                if processes > 1:  # imported once here, not once in every worker
                    import matplotlib.backends.backend_agg  # noqa: F401
                    import matplotlib.figure  # noqa: F401
                _JOBS = self._jobs  # (one worker imports matplotlib while this process goes on)
                self._pool = multiprocessing.get_context("fork").Pool(processes)
                self._results = self._pool.imap(_run_job, range(len(self._jobs)))

    def results(self) -> Iterator[T]:
        """Each job's result, in the order of the jobs, as it is ready."""
        if self._pool is None:
            for job in self._jobs:
                yield job()
            return
        for _ in self._jobs:
            yield next(self._results)

    def __enter__(self) -> FigureJobs:
        return self

    def __exit__(self, *exc_info) -> None:
        global _JOBS
        if self._pool is not None:
            self._pool.terminate()  # the results are in; on an error, stop the others
            self._pool.join()
            self._pool = None
        _JOBS = ()


#: the jobs of the running FigureJobs (the fork-started workers inherit them)
_JOBS: Sequence[Callable[[], object]] = ()


def _run_job(index: int) -> object:
    return _JOBS[index]()


def available_processors() -> int:
    """The processors this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not on Linux
        return os.cpu_count() or 1
