"""Running a study: which points are left, where they run, and keeping every result.

Executors, all giving the same numbers (a point is a plain function of the study and itself,
:func:`truthsim.study.run.run_point`):

* ``workers=1``: in this process, one point after the other;
* ``workers=N`` (default: every core): N local worker processes (``spawn``ed, so a script
  calling :func:`run_study` needs the usual ``if __name__ == "__main__":`` guard);
* ``dask="local"``: a Dask ``LocalCluster`` of ``workers`` processes; ``dask="tcp://host:port"``:
  the workers of a running Dask scheduler (they must be able to import truthsim and read the
  study's vehicle and tyre files under the same paths). Dask is the optional extra ``dask``.

Each finished point goes to the run store at once (:mod:`truthsim.study.store`); the results
table is assembled from the store in the design's order, so it is the same whichever executor
ran the points and in whatever order they finished, and after any number of resumptions.
"""

from __future__ import annotations

import os
import time as clock
from collections.abc import Callable, Iterable
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import dataclass, field
from multiprocessing import get_context
from pathlib import Path

import pandas as pd

from truthsim.errors import ConfigError
from truthsim.output.files import prepare_output_folder
from truthsim.pipeline.metrics import METRICS
from truthsim.study.design import Point, Study
from truthsim.study.run import KEY_COLUMNS, STATUS_COLUMNS, PointResult, check_point, run_point
from truthsim.study.store import STORE_NAME, RunStore


@dataclass(frozen=True)
class StudyResult:
    """A finished study: ``results`` (one row per point, observer and seed),
    ``consistency`` (one row per point and observer: ANEES/ANIS), ``series`` (point label ->
    observer label -> (5, k) array, :meth:`~truthsim.study.consistency.Consistency.series`), and
    how it ran."""

    study: Study
    results: pd.DataFrame
    consistency: pd.DataFrame
    series: dict[str, dict[str, object]] = field(repr=False)
    ran: int = 0
    resumed: int = 0
    seconds: float = 0.0
    executor: str = ""


def default_workers() -> int:
    """Every core this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not on Linux
        return os.cpu_count() or 1


def run_study(
    study: Study,
    out: Path | None = None,
    *,
    workers: int | None = None,
    dask: str | None = None,
    restart: bool = False,
    force: bool = False,
    progress: Callable[[int, int, str], None] | None = None,
) -> StudyResult:
    """Run every point of ``study`` not yet in the store at ``out / runs.sqlite`` (no store,
    nothing kept, when ``out`` is None) and return all results. ``out`` is created and marked
    as truthsim's; a non-empty folder truthsim did not write is refused unless ``force``
    (:func:`truthsim.output.files.prepare_output_folder`). progress(done, total, label) after
    each point."""
    workers = default_workers() if workers is None else workers
    if not isinstance(workers, int) or isinstance(workers, bool) or workers < 1:
        raise ConfigError(f"workers = {workers!r}: expected a whole number >= 1")
    points = study.points()
    for point in points:  # everything is checked before the first run
        try:
            check_point(study, point)
        except ConfigError as exc:
            raise ConfigError(f"point {point.label} ({_describe(point)}): {exc}") from None
    store = None
    if out is not None:
        out = prepare_output_folder(Path(out), force=force)
        store = RunStore.open(out / STORE_NAME, study.name, study.fingerprint(), restart=restart)
    started = clock.perf_counter()
    try:
        stored = store.results() if store is not None else {}
        todo = [p for p in points if p.key not in stored]
        results = dict(stored)
        executor = _executor_name(workers, dask, len(todo))
        done = len(points) - len(todo)
        if progress:
            progress(done, len(points), f"{done} stored" if done else "")

        def keep(result: PointResult) -> None:
            nonlocal done
            if store is not None:
                store.add(result)
            results[result.key] = result
            done += 1
            if progress:
                progress(done, len(points), points[result.index].label)

        if todo:
            if dask is not None:
                _run_dask(study, todo, workers, dask, keep)
            elif workers == 1 or len(todo) == 1:
                for point in todo:
                    keep(run_point(study, point))
            else:
                _run_processes(study, todo, workers, keep)
    finally:
        if store is not None:
            store.close()
    ordered = [results[p.key] for p in points]
    return StudyResult(
        study,
        results_frame(study, ordered),
        consistency_frame(ordered),
        {points[i].label: dict(r.series) for i, r in enumerate(ordered)},
        ran=len(todo),
        resumed=len(points) - len(todo),
        seconds=clock.perf_counter() - started,
        executor=executor,
    )


def _describe(point: Point) -> str:
    return ", ".join(f"{name}={value}" for name, value in point.values)


def _executor_name(workers: int, dask: str | None, count: int) -> str:
    if dask == "local":
        return f"Dask LocalCluster, {workers} worker processes"
    if dask is not None:
        return f"Dask scheduler {dask}"
    if workers == 1 or count <= 1:
        return "1 process"
    return f"{workers} worker processes"


def _run_processes(
    study: Study, points: list[Point], workers: int, keep: Callable[[PointResult], None]
) -> None:
    """Local worker processes; at most 2 points per worker in flight, so a kill loses few."""
    with ProcessPoolExecutor(max_workers=workers, mp_context=get_context("spawn")) as pool:
        pending = set()
        queue = iter(points)
        for point in _take(queue, 2 * workers):
            pending.add(pool.submit(run_point, study, point))
        while pending:
            finished, pending = wait(pending, return_when=FIRST_COMPLETED)
            for future in finished:
                keep(future.result())
                for point in _take(queue, 1):
                    pending.add(pool.submit(run_point, study, point))


def _take(queue: Iterable[Point], count: int) -> list[Point]:
    taken = []
    for point in queue:
        taken.append(point)
        if len(taken) == count:
            break
    return taken


def _run_dask(
    study: Study,
    points: list[Point],
    workers: int,
    address: str,
    keep: Callable[[PointResult], None],
) -> None:
    """The points as Dask tasks, on a LocalCluster (``address == "local"``) or a scheduler."""
    try:
        from dask.distributed import Client, LocalCluster, as_completed
    except ImportError:
        raise ConfigError(
            "--dask needs Dask's distributed scheduler: pip install 'truthsim[dask]'"
        ) from None
    import logging

    cluster = None
    try:
        if address == "local":
            cluster = LocalCluster(
                n_workers=workers,
                threads_per_worker=1,
                processes=True,
                dashboard_address=None,
                silence_logs=logging.ERROR,
            )
            client = Client(cluster)
        else:
            try:
                client = Client(address, timeout="10s")
            except OSError as exc:
                raise ConfigError(f"--dask {address}: cannot reach the scheduler ({exc})") from None
        with client:
            futures = [client.submit(run_point, study, p, pure=False) for p in points]
            for future in as_completed(futures):
                keep(future.result())
    finally:
        if cluster is not None:
            cluster.close()


def results_frame(study: Study, results: list[PointResult]) -> pd.DataFrame:
    """The results table, columns in this order: study, point, observer, seed; the study's
    factors in file order; status, reason; every result column of
    :data:`truthsim.pipeline.metrics.METRICS` not already there as a factor (empty for a
    failed run)."""
    metrics = [m.name for m in METRICS if m.name not in study.factors]  # road_friction is both
    columns = [*KEY_COLUMNS, *study.factors, *STATUS_COLUMNS, *metrics]
    rows = [row for result in results for row in result.rows]
    return pd.DataFrame(rows, columns=columns)


def consistency_frame(results: list[PointResult]) -> pd.DataFrame:
    """One row per point and observer: the ANEES / ANIS verdicts."""
    return pd.DataFrame([row for result in results for row in result.consistency])
