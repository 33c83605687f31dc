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

Before the first point: the study's size against the limits of :mod:`truthsim.pipeline.budget`
(``yes`` passes them), the Dask address, the worker count (capped at the cores, with a note),
the output folder (:func:`truthsim.output.files.prepare_output_folder`), the store's lock and
the store itself. Local workers die with the process that started them, even when it is
killed with SIGKILL (each watches its parent); Ctrl-C stops the study with
:class:`StudyInterrupted`, the points finished so far stored. Dask's scratch space is a
temporary folder of the run, removed after it.
"""

from __future__ import annotations

import os
import re
import shutil
import tempfile
import time as clock
from collections.abc import Callable, Iterable
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import dataclass, field
from multiprocessing import get_context
from pathlib import Path

import pandas as pd

from truthsim.errors import ConfigError
from truthsim.output.files import prepare_output_folder
from truthsim.pipeline.budget import RunSize, check_size
from truthsim.pipeline.metrics import METRICS
from truthsim.study.design import Point, Study
from truthsim.study.run import (
    KEY_COLUMNS,
    STATUS_COLUMNS,
    PointResult,
    check_point,
    maneuver_duration,
    run_point,
)
from truthsim.study.store import STORE_FILES, STORE_NAME, RunStore, StoreLock
from truthsim.worker_process import start_worker

#: the report files of a study folder besides its store and figures (truthsim.study.report_files)
REPORT_FILES = ("results.csv", "results.parquet", "consistency.csv", "breakdown.csv", "study.md")
#: how long joining a Dask scheduler may take [s]
DASK_CONNECT_TIMEOUT_S = 10.0
_DASK_ADDRESS = re.compile(r"^(tcp|tls)://(\[[0-9a-fA-F:]+\]|[A-Za-z0-9_.-]+):(\d{1,5})$")


class StudyInterrupted(KeyboardInterrupt):
    """The study was interrupted (Ctrl-C): a KeyboardInterrupt that says how many points
    (``stored``) are in its store."""

    def __init__(self, stored: int, total: int) -> None:
        super().__init__(f"interrupted; {stored} of {total} points stored, rerun to resume")
        self.stored = stored
        self.total = total


@dataclass(frozen=True)
class StudyResult:
    """A finished study: ``results`` (one row per point, observer and seed),
    ``consistency`` (one row per point and observer: ANEES/ANIS), ``series`` (point label ->
    observer label -> (5, k) array,
    :meth:`~truthsim.study.monte_carlo_consistency.Consistency.series`), and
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
    yes: bool = False,
    progress: Callable[[int, int, str], None] | None = None,
    note: Callable[[str], None] | None = None,
    inputs: Iterable[Path] = (),
) -> StudyResult:
    """Run every point of ``study`` not yet in the store at ``out / runs.sqlite`` (no store,
    nothing kept, when ``out`` is None) and return all results. ``out`` is created and marked
    as truthsim's; a non-empty folder truthsim did not write is refused unless ``force``
    (:func:`truthsim.output.files.prepare_output_folder`), and so is a folder holding one of
    ``inputs`` (the study file) or of the files the study reads. ``yes``: run a study over
    the size limits (:mod:`truthsim.pipeline.budget`). progress(done, total, label) after
    each point; note(text) for what the user should know (the worker count capped)."""
    if dask is not None:
        check_dask_address(dask)
        if dask != "local":
            _probe_scheduler(dask, DASK_CONNECT_TIMEOUT_S)  # before any work
    cores = default_workers()
    workers = cores if workers is None else workers
    if not isinstance(workers, int) or isinstance(workers, bool) or workers < 1:
        raise ConfigError(f"workers = {workers!r}: expected a whole number >= 1")
    check_study_size(study, yes=yes, workers=min(workers, cores))
    if workers > cores and (dask is None or dask == "local"):
        if note:
            note(f"--workers {workers}: this machine has {cores} cores; using {cores}")
        workers = cores
    points = study.points()
    for point in points:  # everything is checked before the first run
        try:
            check_point(study, point)
        except ConfigError as exc:
            raise ConfigError(f"point {point.label} ({_describe(point)}): {exc}") from None
    store, lock = None, None
    if out is not None:
        out = prepare_output_folder(
            Path(out), kind="study", files=[*STORE_FILES, *REPORT_FILES], force=force,
            inputs=[*inputs, *study.input_files()],
        )  # fmt: skip
        lock = StoreLock(out).acquire()
    started = clock.perf_counter()
    results: dict[str, PointResult] = {}
    try:
        if lock is not None:
            parts = study.fingerprint_parts()
            store = RunStore.open(
                out / STORE_NAME, study.name, study.fingerprint(parts), restart=restart,
                parts=parts,
            )  # fmt: skip
        stored = store.results() if store is not None else {}
        todo = [p for p in points if p.key not in stored]
        results.update(stored)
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
                _run_processes(study, todo, min(workers, len(todo)), keep)
    except KeyboardInterrupt:
        kept = store.count() if store is not None else len(results)
        raise StudyInterrupted(kept, len(points)) from None
    finally:
        if store is not None:
            store.close()
        if lock is not None:
            lock.release()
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


def study_size(study: Study) -> RunSize:
    """The study's truth runs and samples (:mod:`truthsim.pipeline.budget`), from its design
    size and its manoeuvres' lengths (at their lowest speed), without making its points."""
    names = study.factors["maneuver"]
    durations = [maneuver_duration(study, name) for name in names]
    runs = study.point_count() * len(study.seeds)
    per_run = [round(d * study.sample_rate) + 1 for d in durations]
    return RunSize(
        runs=runs,
        samples=runs * sum(per_run) // len(per_run),
        longest_run=max(per_run),
        observers=len(study.observers),
    )


def check_study_size(study: Study, *, yes: bool = False, workers: int = 1) -> RunSize:
    """The study's size, refused over the limits unless ``yes``
    (:func:`truthsim.pipeline.budget.check_size`)."""
    size = study_size(study)
    check_size(
        size, what=f"study {study.name!r} ({study.point_count():,} points × "
        f"{len(study.seeds):,} seeds)", yes=yes, workers=workers,
    )  # fmt: skip
    return size


def check_dask_address(address: str) -> None:
    """``local`` or ``tcp://HOST:PORT`` (``tls://`` too), the port 1-65535."""
    match = _DASK_ADDRESS.match(address) if isinstance(address, str) else None
    if address == "local":
        return
    if match is None or not 1 <= int(match.group(3)) <= 65535:
        raise ConfigError(
            f"--dask {address!r}: expected 'local' (a LocalCluster on this machine) or a "
            "scheduler address tcp://HOST:PORT"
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
    """Local worker processes; at most 2 points per worker in flight, so a kill loses few.
    Each worker ignores Ctrl-C (this process stops them) and exits when this process is gone
    (:func:`truthsim.worker_process.start_worker`)."""
    pool = ProcessPoolExecutor(
        max_workers=workers, mp_context=get_context("spawn"),
        initializer=start_worker, initargs=(os.getpid(),),
    )  # fmt: skip
    try:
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
    except BaseException:
        for process in list(getattr(pool, "_processes", {}).values()):
            process.terminate()  # their points are lost; the stored ones are kept
        pool.shutdown(wait=True, cancel_futures=True)
        raise
    pool.shutdown(wait=True)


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
    scratch = Path(tempfile.mkdtemp(prefix="truthsim-dask-"))
    try:
        if address == "local":
            import dask

            with dask.config.set({"temporary-directory": str(scratch)}):
                cluster = LocalCluster(
                    n_workers=workers,
                    threads_per_worker=1,
                    processes=True,
                    dashboard_address=None,
                    silence_logs=logging.ERROR,
                    local_directory=str(scratch),
                )
            client = Client(cluster)
        else:
            try:
                client = Client(address, timeout=f"{DASK_CONNECT_TIMEOUT_S}s")
            except (OSError, ValueError) as exc:
                raise ConfigError(f"--dask {address}: cannot reach the scheduler ({exc})") from None
        with client:
            futures = [client.submit(run_point, study, p, pure=False) for p in points]
            for future in as_completed(futures):
                keep(future.result())
    finally:
        if cluster is not None:
            cluster.close()
        shutil.rmtree(scratch, ignore_errors=True)


def _probe_scheduler(address: str, timeout: float) -> None:
    """Refuse ``address`` unless a Dask scheduler answers there within ``timeout`` seconds:
    a server that accepts the connection and then says nothing (not a scheduler) would
    otherwise hold :class:`distributed.Client` far beyond its own timeout."""
    import asyncio

    from distributed.comm import connect

    async def identity() -> object:
        comm = await connect(address, timeout=timeout)
        try:
            await comm.write({"op": "identity", "reply": True})
            return await comm.read()
        finally:
            await comm.close()

    async def bounded() -> object:
        return await asyncio.wait_for(identity(), timeout)

    try:
        reply = asyncio.run(bounded())
    except (asyncio.TimeoutError, TimeoutError):
        raise ConfigError(
            f"--dask {address}: no Dask scheduler answered within {timeout:g} s"
        ) from None
    except Exception as exc:  # noqa: BLE001 - whatever the far end did, one line
        raise ConfigError(
            f"--dask {address}: cannot reach the scheduler ({type(exc).__name__}: {exc})"
        ) from None
    if not isinstance(reply, dict) or reply.get("type") != "Scheduler":
        raise ConfigError(f"--dask {address}: the server there is not a Dask scheduler")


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
