"""``truthsim tune``: an observer's declared settings tuned by optuna's TPE sampler.

    truthsim tune OBSERVER --on SUITE|LOG [--channels MAP] [--vehicle V] --trials N --seed S
                  --objective beta-rmse|innovation-likelihood|nis-consistency
                  [--from-s A --to-s B] [--set KEY=VALUE ...] [--workers K]
                  [--blocks K] [--measured-noise] [--horizon-s H] --out DIR

The search space is the observer's own declaration (:func:`observers.base.search_space`):
every setting marked ``tune=...`` with its range and scale; settings given with ``--set``
(or ``settings=``) are held at those values and not tuned. Trial 0 is the observer's defaults
(so the best trial is never worse than them on the tuning data); the others are drawn by the
Tree-structured Parzen Estimator (Bergstra et al., "Algorithms for Hyper-Parameter
Optimization", NeurIPS 2011; optuna's ``TPESampler``, multivariate). A trial runs the observer
on every case (:mod:`truthsim.tuning.data`) and scores it with the objective
(:mod:`truthsim.tuning.objectives`); on a suite the trial's value is the mean over its
(case, seed) runs. A trial is *failed* (recorded, with its reason, never a crash) when the
settings are refused (a constraint between them), a run diverges
(:func:`observers.truth_free.divergence.find_divergence`) or the objective is not finite; the
sampler
is told +inf for it, so TPE counts it among the worst trials and draws away from its
settings (a trial ignored instead would leave TPE drawing there again: on the real log most
of the paper filter's random first trials diverge).

With ``--blocks K`` each run is scored on K contiguous blocks of its scored samples, and a
trial's value is their mean plus spread or (``--block-score worst-regret``) its largest loss
against the defaults' value on the same block, the defaults run once before the first trial
(:mod:`truthsim.tuning.objectives`, docs/guide/tuning.md "Blocks"). ``--measured-noise``
holds the gyro and accelerometer noise at the tuning data's own measured noise
(:func:`truthsim.tuning.data.measured_noise_settings`). ``--horizon-s H`` (with
``innovation-likelihood``) scores the measurements H apart, each predicted H ahead by the
filter updated only with the ones before (:func:`horizon_cases`; docs/guide/tuning.md, "The
prediction horizon").

Reproducibility: the sampler of trial n is seeded by (S, n), so with ``--workers 1`` a seed
gives the same trials, and a run interrupted and resumed gives the trials an uninterrupted
run gives (a trial interrupted in the middle is recorded failed, ``interrupted``, and counts).
With K > 1 workers the trials run in parallel processes sharing the storage; which trials
each sees finished depends on timing, so the sequence (and the best value) is not
reproducible, only each trial's value for its settings.

The folder DIR holds ``tune.db`` (optuna's SQLite storage: re-running the same command
continues up to N trials; a DIR tuned on other data, another observer, objective, span, seed
or held settings is refused, and so is a DIR another ``tune`` is running in),
``best-settings.yaml``, ``trials.csv`` and ``objective.png``.
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
import os
import time
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from observers.base import (
    ObserverSettingsError,
    TunableSetting,
    search_space,
    settings_with,
)
from observers.installed import get_observer
from observers.truth_free.divergence import find_divergence
from truthsim.errors import ConfigError
from truthsim.pipeline.metrics import MetricSettings
from truthsim.tuning.data import (
    NOISE_CHANNELS,
    TuningCase,
    file_digest,
    log_case,
    measured_noise_settings,
    require_sideslip_truth,
    suite_cases,
)
from truthsim.tuning.horizon import check_horizon, check_scored_samples, horizon_cases
from truthsim.tuning.objectives import (
    BLOCK_SCORES,
    Objective,
    block_score,
    block_values,
    get_objective,
)
from truthsim.tuning.output_files import (
    BEST,
    FIGURE,
    TRIALS,
    TuneResult,
    finish,
    trials_of,
)

STUDY_NAME = "truthsim-tune"
STORAGE = "tune.db"
LOCK = "tune.lock"
OUTPUTS = (STORAGE, LOCK, BEST, TRIALS, FIGURE)
#: trials drawn at random before TPE models the history
STARTUP_TRIALS = 10
#: the most blocks a run may be cut into (--blocks)
MAX_BLOCKS = 100


def require_optuna() -> Any:
    """The optuna module, or a ConfigError naming the extra that installs it."""
    try:
        import optuna
    except ImportError:
        raise ConfigError(
            "truthsim tune needs optuna, which is not installed: pip install 'truthsim[tune]'"
        ) from None
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    warnings.filterwarnings("ignore", category=optuna.exceptions.ExperimentalWarning)
    return optuna


@dataclass(frozen=True)
class _Job:
    """What a trial needs (pickled to the worker processes)."""

    observer: str
    space: tuple[TunableSetting, ...]
    held: dict[str, Any]
    objective: str
    cases: tuple[TuningCase, ...]
    adaptation_window: float
    seed: int
    trials: int
    folder: str
    blocks: int = 1
    #: worst-regret: the defaults' per-block values, one tuple per scored run
    #: (:func:`scored_runs`, over the cases in order; None: mean-spread)
    baseline: tuple[tuple[float, ...], ...] | None = None
    #: ``--horizon-s``: the objective scores runs with an update every this many seconds
    #: (:func:`horizon_cases`); None: every sample's update
    horizon_s: float | None = None


def _seed_of(seed: int, number: int) -> int:
    """The sampler seed of trial ``number`` of a tuning seeded ``seed``."""
    return int(np.random.SeedSequence([seed, number]).generate_state(1)[0])


def scored_runs(
    job: _Job, case: TuningCase, observer: Any
) -> tuple[list[tuple[TuningCase, Any]], str]:
    """The observer's runs the objective scores on ``case`` (:func:`horizon_cases`), with
    "" or the reason of a failure: the run over every sample of the case (the run a user
    gets) diverged. The decimated runs of a horizon are not checked for divergence (the
    check costs more than the run): one that went wrong scores badly or not at all (NaN: a
    failed trial)."""
    run = case.run(observer)
    divergence = find_divergence(run, case.vehicle)
    if divergence is not None:
        return [], f"diverged on {case.name}: {divergence}"
    if job.horizon_s is None:
        return [(case, run)], ""
    return [(scored, scored.run(observer)) for scored in horizon_cases(case, job.horizon_s)], ""


def evaluate(job: _Job, values: Mapping[str, float]) -> tuple[float, str, dict[str, float]]:
    """(objective, failure reason or "", value per case) of one set of tuned values; a
    case's value is the mean over its scored runs (:func:`scored_runs`)."""
    observer_class = get_observer(job.observer)
    objective = get_objective(job.objective)
    settings = settings_with(observer_class.Settings, values, job.held)
    metric_settings = MetricSettings(adaptation_window=job.adaptation_window)
    per_case = {}
    number = 0  # the scored run's place in job.baseline
    for case in job.cases:
        try:
            observer = observer_class.from_settings(case.vehicle, settings)
        except ObserverSettingsError as exc:
            return math.nan, f"settings refused: {exc}", per_case
        runs, failure = scored_runs(job, case, observer)
        if failure:
            return math.nan, failure, per_case
        case_values = []
        for scored, run in runs:
            baseline = None if job.baseline is None else np.array(job.baseline[number])
            number += 1
            case_values.append(
                block_score(objective, run, scored.truth, metric_settings, job.blocks, baseline)
            )
        value = float(np.mean(case_values))
        if not math.isfinite(value):
            return math.nan, f"objective not finite on {case.name}", per_case
        per_case[case.name] = value
    return float(np.mean(list(per_case.values()))), "", per_case


@contextlib.contextmanager
def _locked(folder: Path):
    """An exclusive lock on the folder's lock file (the workers' ask is one at a time)."""
    import fcntl

    with open(folder / LOCK, "a") as handle:
        fcntl.flock(handle, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)


def _storage_url(folder: Path) -> str:
    return f"sqlite:///{Path(folder).resolve() / STORAGE}"


def _run_trials(job: _Job, study: Any = None, report: Callable[[], None] | None = None) -> int:
    """Ask, evaluate and tell trials until the study holds ``job.trials``; returns how many
    this process ran. Each ask takes the folder's lock, so K workers never overshoot.
    ``study``: the study of this process (None: a worker process loads it); ``report``
    after each trial."""
    optuna = require_optuna()
    from optuna.trial import TrialState

    folder = Path(job.folder)
    if study is None:
        study = optuna.load_study(study_name=STUDY_NAME, storage=_storage_url(folder))
    ran = 0
    while True:
        with _locked(folder):
            count = len(study.get_trials(deepcopy=False))
            if count >= job.trials:
                return ran
            study.sampler = optuna.samplers.TPESampler(
                seed=_seed_of(job.seed, count), n_startup_trials=STARTUP_TRIALS,
                multivariate=True, constant_liar=True,
            )  # fmt: skip
            trial = study.ask()
        started = time.perf_counter()
        try:
            values = {
                d.name: trial.suggest_float(d.name, d.low, d.high, log=d.scale == "log")
                for d in job.space
            }
            value, failure, per_case = evaluate(job, values)
        except KeyboardInterrupt:
            trial.set_user_attr("failure", "interrupted")
            study.tell(trial, state=TrialState.FAIL)
            raise
        trial.set_user_attr("seconds", time.perf_counter() - started)
        for name, case_value in per_case.items():
            trial.set_user_attr(f"case: {name}", case_value)
        if failure:  # the sampler sees +inf: TPE ranks it last and draws away from it
            trial.set_user_attr("failure", failure)
            study.tell(trial, math.inf)
        else:
            study.tell(trial, value)
        ran += 1
        if report is not None:
            report()


def _identity(
    observer: str, objective: str, data: dict[str, Any], seed: int, held: Mapping[str, Any]
) -> dict[str, str]:
    """What a tuning folder must agree on to be continued (module docstring), as text."""
    return {
        "observer": observer,
        "objective": objective,
        **{key: str(value) for key, value in data.items()},
        "seed": str(seed),
        "held settings": str(sorted(held.items())),
    }


def _check_same_tuning(folder: Path, identity: dict[str, str]) -> None:
    """ConfigError when ``folder`` holds a tuning that is not ``identity``."""
    optuna = require_optuna()
    if not (folder / STORAGE).is_file() or not (folder / STORAGE).stat().st_size:
        return
    try:
        study = optuna.load_study(study_name=STUDY_NAME, storage=_storage_url(folder))
    except Exception as exc:  # noqa: BLE001 - any unreadable store is refused the same way
        raise ConfigError(f"--out {folder}: {STORAGE} is not a truthsim tuning ({exc})") from None
    stored = study.user_attrs
    for key, value in identity.items():
        if stored.get(key) != value:
            raise ConfigError(
                f"--out {folder}: holds a tuning with {key} {stored.get(key)!r}, not "
                f"{value!r}; choose another folder to tune this (or delete {STORAGE})"
            )


def tune(
    observer: str,
    on: str | Path,
    *,
    out: str | Path,
    objective: str = "beta-rmse",
    trials: int = 100,
    seed: int = 0,
    vehicle: str | Path | None = None,
    channels: str | Path | None = None,
    from_s: float | None = None,
    to_s: float | None = None,
    settings: Mapping[str, Any] | None = None,
    workers: int = 1,
    blocks: int = 1,
    block_score: str = "mean-spread",
    measured_noise: bool = False,
    horizon_s: float | None = None,
    force: bool = False,
    progress: Callable[[int, int, str], None] | None = None,
    command: str | None = None,
) -> TuneResult:
    """Tune ``observer``'s declared settings on ``on`` (a suite name or file, or a log) and
    write DIR = ``out`` (module docstring). ``settings``: held settings (not tuned);
    ``blocks``: a trial's value is the mean plus spread of the objective over this many
    contiguous blocks of each run (1: over the whole run), or (``block_score`` =
    ``"worst-regret"``) its largest per-block loss against the defaults; ``measured_noise``:
    the measurement-noise settings held at the noise measured on the tuning data
    (:func:`truthsim.tuning.data.measured_noise_settings`); ``horizon_s``: with
    ``innovation-likelihood``, the likelihood of the measurements ``horizon_s`` seconds
    apart, each predicted that far ahead (:func:`horizon_cases`; None: every sample's);
    ``progress(done, total, label)`` after each finished trial; ``command``: the command
    line for the settings file's header (default: this call as a ``truthsim tune`` line)."""
    from truthsim.output.files import prepare_output_folder
    from truthsim.pipeline.inputs import estimate_inputs, suite_inputs
    from truthsim.pipeline.suite import find_suite, load_suite
    from truthsim.vehicle import load_vehicle

    optuna = require_optuna()
    counts = {"--trials": trials, "--workers": workers, "--seed": seed, "--blocks": blocks}
    for flag, value in counts.items():  # a bool is not a count
        if isinstance(value, bool):
            raise ConfigError(f"{flag} {value!r}: expected an integer")
    if not (isinstance(trials, int) and trials >= 1):
        raise ConfigError(f"--trials {trials!r}: expected an integer >= 1")
    if not (isinstance(workers, int) and workers >= 1):
        raise ConfigError(f"--workers {workers!r}: expected an integer >= 1")
    if not (isinstance(seed, int) and seed >= 0):
        raise ConfigError(f"--seed {seed!r}: expected an integer >= 0")
    if not (isinstance(blocks, int) and 1 <= blocks <= MAX_BLOCKS):
        raise ConfigError(f"--blocks {blocks!r}: expected an integer in [1, {MAX_BLOCKS}]")
    if block_score not in BLOCK_SCORES:
        raise ConfigError(
            f"--block-score {block_score!r}: expected one of {', '.join(BLOCK_SCORES)}"
        )
    observer_class = get_observer(observer)
    goal = get_objective(objective)
    check_horizon(horizon_s, objective)
    held = dict(settings or {})
    _space_of(observer_class, held, measured_noise)
    is_suite = _is_suite(on)
    if is_suite:
        suite = load_suite(on)
        if from_s is not None or to_s is not None:
            raise ConfigError("--from-s/--to-s: a span applies to a log, not to a suite")
        if channels is not None:
            raise ConfigError("--channels: a channel map applies to a log, not to a suite")
        if vehicle is not None and str(vehicle) != suite.vehicle:
            raise ConfigError(
                f"--vehicle {vehicle}: suite {suite.name!r} names its vehicle "
                f"({suite.vehicle}); leave --vehicle out"
            )
        inputs = suite_inputs(suite, on)
        data = {"suite": str(find_suite(on).resolve()),
                "suite file": file_digest(find_suite(on))}  # fmt: skip
        source = f"suite {suite.name}"
    else:
        if vehicle is None:
            raise ConfigError("--vehicle: required to tune on a log")
        inputs = estimate_inputs(on, channels, vehicle)
        data = {"log": file_digest_or_error(on), "channels": _digest(channels),
                "vehicle": str(vehicle), "from_s": str(from_s), "to_s": str(to_s)}  # fmt: skip
        source = str(on)
    identity = _identity(observer, objective, data, seed, held)
    if blocks != 1:
        identity["blocks"] = f"{blocks} {block_score}"
    if measured_noise:  # the measured values join the held settings once the data are read
        identity["measured noise"] = "yes"
    if horizon_s is not None:
        identity["horizon_s"] = repr(float(horizon_s))
    folder = Path(os.path.abspath(out))
    from truthsim.output.files import check_output_folder

    check_output_folder(folder, kind="tune", force=force, inputs=inputs)
    _check_same_tuning(folder, identity)
    # the data, and the held settings checked, before anything is written
    if is_suite:
        cases = suite_cases(suite, load_vehicle(_suite_vehicle(suite)), observer_class, held)
        window = suite.adaptation_window
    else:
        car = load_vehicle(vehicle)
        base = observer_class.from_settings(car.single_track(), held)
        cases = [log_case(on, base, channels, from_s, to_s)]
        window = MetricSettings().adaptation_window
    if measured_noise:
        held = {**measured_noise_settings(observer_class, cases, held), **held}
    space = _space_of(observer_class, held, measured_noise)
    for case in cases:
        observer_class.from_settings(case.vehicle, held)
    if goal.needs_truth:
        require_sideslip_truth(cases, source)
    check_scored_samples(cases, blocks, horizon_s, window)
    job = _Job(observer, space, held, objective, tuple(cases), window, seed, trials, str(folder),
               blocks, horizon_s=None if horizon_s is None else float(horizon_s))  # fmt: skip
    if blocks != 1 and block_score == "worst-regret":
        job = dataclasses.replace(job, baseline=_default_blocks(job, goal))
    prepare_output_folder(folder, kind="tune", files=OUTPUTS, force=force, inputs=inputs)
    with _running(folder):
        study = _open_study(optuna, folder, identity, space)
        _run(job, workers, study, progress)
        return finish(job, goal, study, source, from_s, to_s, command, on)


def _default_blocks(job: _Job, goal: Objective) -> tuple[tuple[float, ...], ...]:
    """The defaults' (and held settings') objective on each block of each scored run
    (:func:`scored_runs`); NaN where they fail (worst-regret's baseline,
    :func:`truthsim.tuning.objectives.worst_regret`)."""
    observer_class = get_observer(job.observer)
    settings = settings_with(observer_class.Settings, {}, job.held)
    metric_settings = MetricSettings(adaptation_window=job.adaptation_window)
    found = []
    for case in job.cases:
        runs, failure = scored_runs(job, case, observer_class.from_settings(case.vehicle, settings))
        if failure:
            found += [(math.nan,) * job.blocks] * len(horizon_cases(case, job.horizon_s))
            continue
        for scored, run in runs:
            values = block_values(goal, run, scored.truth, metric_settings, job.blocks)
            found.append(tuple(float(v) for v in values))
    return tuple(found)


def _space_of(
    observer_class: type, held: Mapping[str, Any], measured_noise: bool
) -> tuple[TunableSetting, ...]:
    """The declared search space without the held settings (and, with ``measured_noise``,
    without the measurement-noise settings); ConfigError when nothing is left to tune."""
    skip = set(held) | (set(NOISE_CHANNELS) if measured_noise else set())
    space = tuple(d for d in search_space(observer_class.Settings) if d.field not in skip)
    if not space:
        raise ConfigError(
            f"{observer_class.name}: no setting to tune (its Settings declare none with "
            "tune=..., or --set/--measured-noise hold them all; truthsim observers --settings "
            "NAME lists them)"
        )
    return space


@contextlib.contextmanager
def _running(folder: Path):
    """Hold ``tune.db``'s run lock while this command tunes in ``folder``: a second command
    on the same folder is refused (it would take the first one's running trial for an
    interrupted one)."""
    import fcntl

    with open(folder / STORAGE, "ab") as handle:
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise ConfigError(
                f"--out {folder}: another truthsim tune is running in it; wait for it to end, "
                "or use --workers to run trials in parallel"
            ) from None
        try:
            yield
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)


def _open_study(
    optuna: Any, folder: Path, identity: dict[str, str], space: Sequence[TunableSetting]
) -> Any:
    """The study in ``folder``: created (its identity stored, the defaults queued as trial 0)
    or continued (trials a killed run left running recorded failed)."""
    study = optuna.create_study(
        study_name=STUDY_NAME, storage=_storage_url(folder), direction="minimize",
        load_if_exists=True,
    )  # fmt: skip
    if not study.user_attrs:
        for key, value in identity.items():
            study.set_user_attr(key, value)
    if not study.get_trials(deepcopy=False):
        study.enqueue_trial({d.name: d.default for d in space})
    _fail_interrupted(study)
    return study


def file_digest_or_error(path: str | Path) -> str:
    """The log's SHA-256, or the one-line error of a log that is not there."""
    if not Path(path).exists():
        raise ConfigError(f"--on {path}: no such log file and no built-in suite of that name")
    if Path(path).is_dir():  # a ROS 2 bag folder: its files' digests
        return ",".join(file_digest(p) for p in sorted(Path(path).rglob("*")) if p.is_file())
    return file_digest(path)


def _digest(path: str | Path | None) -> str:
    return "none" if path is None else file_digest_or_error(path)


def _is_suite(on: str | Path) -> bool:
    """A built-in suite name or a YAML file is a suite; anything else a log."""
    from truthsim.pipeline.suite import builtin_suites

    return str(on) in builtin_suites() or Path(str(on)).suffix.lower() in (".yaml", ".yml")


def _suite_vehicle(suite: Any) -> str:
    from truthsim.vehicle import builtin_vehicles

    if suite.vehicle in builtin_vehicles():
        return suite.vehicle
    return str((suite.base_dir / suite.vehicle).resolve())


def _fail_interrupted(study: Any) -> None:
    """Trials left running by a process that was killed: recorded failed (``interrupted``)."""
    from optuna.trial import TrialState

    storage = study._storage
    for trial in study.get_trials(deepcopy=False, states=(TrialState.RUNNING,)):
        storage.set_trial_user_attr(trial._trial_id, "failure", "interrupted")
        storage.set_trial_state_values(trial._trial_id, TrialState.FAIL)


def _run(job: _Job, workers: int, study: Any, progress: Callable | None) -> None:
    """The trials, in this process (one worker) or in ``workers`` processes."""

    def report() -> None:
        if progress is None:
            return
        done = trials_of(study)
        values = [t.value for t in done if t.state == "ok"]
        label = f"best {min(values):.5g}" if values else "no trial finished yet"
        progress(len(done), job.trials, label)

    if workers == 1:
        _run_trials(job, study, report)
        return
    from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
    from multiprocessing import get_context

    from truthsim.worker_process import start_worker

    with ProcessPoolExecutor(
        max_workers=workers, mp_context=get_context("spawn"), initializer=start_worker,
        initargs=(os.getpid(),),
    ) as pool:  # fmt: skip
        pending = {pool.submit(_run_trials, job) for _ in range(workers)}
        while pending:
            finished, pending = wait(pending, timeout=0.5, return_when=FIRST_COMPLETED)
            for future in finished:
                future.result()
            report()


def score_settings(
    observer: str,
    log: str | Path,
    *,
    vehicle: str | Path,
    settings: Mapping[str, Any] | None = None,
    channels: str | Path | None = None,
    from_s: float | None = None,
    to_s: float | None = None,
    objective: str = "beta-rmse",
    horizon_s: float | None = None,
) -> float:
    """The objective of ``observer`` at ``settings`` on the span of a log (what a trial
    computes, without a study): e.g. the β RMSE of tuned settings on a held-out span;
    ``horizon_s`` as :func:`tune` takes it. ConfigError when the run fails (the reason of a
    failed trial)."""
    from truthsim.vehicle import load_vehicle

    observer_class = get_observer(observer)
    goal = get_objective(objective)
    check_horizon(horizon_s, objective)
    held = dict(settings or {})
    base = observer_class.from_settings(load_vehicle(vehicle).single_track(), held)
    case = log_case(log, base, channels, from_s, to_s)
    if goal.needs_truth:
        require_sideslip_truth([case], str(log))
    job = _Job(observer, (), held, objective, (case,), MetricSettings().adaptation_window, 0, 1, "",
               horizon_s=None if horizon_s is None else float(horizon_s))  # fmt: skip
    value, failure, _ = evaluate(job, {})
    if failure:
        raise ConfigError(f"{observer} on {case.name}: {failure}")
    return value
