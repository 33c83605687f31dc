"""What a tuning trial runs the observer on: a log's span, or a suite's simulated runs.

Everything here is made once, before the first trial: a log is read through its channel map,
checked and put on the observer's grid as ``truthsim estimate`` does
(:func:`truthsim.pipeline.estimate.check_log`), then cut to the span ``from_s <= t <= to_s``
(:func:`truthsim.twin.replay.span_mask`, inclusive at both ends as ``replay`` and
``transfer``); the observer starts from its prior at the span's first sample. A suite's
cases are simulated once for each seed (the truth, the sensors, the scoring reference, as
``truthsim bench`` makes them, :mod:`truthsim.pipeline.runner`), a suite's log case is read
like a log, and every trial runs the observer on those same logs.
"""

from __future__ import annotations

import dataclasses
import hashlib
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from observers.base import Observer, ObserverRun
from observers.estimators.gapped_runs import run_with_gaps
from observers.logs.channels import ChannelMap
from observers.logs.resample import PreparedLog
from observers.model import SingleTrackParameters
from truthsim.core import signal_names
from truthsim.errors import ConfigError
from truthsim.pipeline.estimate import check_log
from truthsim.pipeline.suite import Suite
from truthsim.vehicle import VehicleParameters


@dataclass(frozen=True)
class TuningCase:
    """One run of every trial: ``name``; the observer's single-track parameters
    (``vehicle``); the data, either a log on the observer's grid (``prepared``) or a
    simulated sensor log (``log``); the truth by observer state name (the scoring reference
    of a simulated run, the truth channels of a log: possibly none)."""

    name: str
    vehicle: SingleTrackParameters
    truth: dict[str, np.ndarray]
    prepared: PreparedLog | None = None
    log: pd.DataFrame | None = None
    #: (n,) bools, False at the samples of a simulated ``log`` whose measurements the
    #: observer does not get (:func:`updates_every`); None: every sample is measured
    measured: np.ndarray | None = None

    def run(self, observer: Observer) -> ObserverRun:
        """The observer's run on this case (the compiled loop where it has one)."""
        if self.prepared is not None:
            return run_with_gaps(observer, self.prepared)
        return observer.run(self.log, measured=self.measured)

    @property
    def time_step(self) -> float:
        """The case's sample interval [s] (the median one of a simulated log)."""
        if self.prepared is not None:
            return float(self.prepared.time_step)
        return float(np.median(np.diff(self.log[signal_names.TIME].to_numpy(dtype=float))))

    @property
    def time(self) -> np.ndarray:
        """(n,) the case's sample times [s]."""
        frame = self.prepared.frame if self.prepared is not None else self.log
        return frame[signal_names.TIME].to_numpy(dtype=float)

    @property
    def measured_mask(self) -> np.ndarray:
        """(n,) bools: the samples whose measurements the observer gets (the others it
        predicts through: a short gap, :func:`updates_every`)."""
        if self.prepared is not None:
            return self.prepared.measured
        return np.ones(len(self.log), dtype=bool) if self.measured is None else self.measured

    @property
    def has_sideslip_truth(self) -> bool:
        values = self.truth.get(signal_names.SIDESLIP)
        return values is not None and bool(np.isfinite(values).any())


def file_digest(path: str | Path) -> str:
    """The SHA-256 of a file's bytes (a tuning folder remembers its data by it)."""
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def log_case(
    path: str | Path,
    observer: Observer,
    channels: ChannelMap | str | Path | None,
    from_s: float | None,
    to_s: float | None,
) -> TuningCase:
    """The span of the log at ``path`` as one case (module docstring); ``observer`` (any
    settings) gives the grid and the vehicle."""
    from truthsim.twin.replay import span_mask

    prepared, _ = check_log(path, observer, channels)
    time = prepared.frame[signal_names.TIME].to_numpy(dtype=float)
    keep = span_mask(time, from_s, to_s, str(path))
    span = dataclasses.replace(
        prepared,
        frame=prepared.frame[keep].reset_index(drop=True),
        gap_marks=prepared.gap_marks[keep],
    )
    start, end = float(time[keep][0]), float(time[keep][-1])
    return TuningCase(f"{Path(path).name} t={start:g}-{end:g} s", observer.vehicle,
                      span.truth(), prepared=span)  # fmt: skip


def suite_cases(
    suite: Suite, vehicle: VehicleParameters, observer_type: type[Observer], held: dict
) -> list[TuningCase]:
    """Every (case, seed) of the suite, simulated once (module docstring); a log case is its
    log's span, once, as :func:`log_case` reads it, with the case's own vehicle (an observer
    of ``observer_type`` with the ``held`` settings gives the grid)."""
    from truthsim.pipeline.runner import case_seeds, simulate_case
    from truthsim.pipeline.sensors import measure, scoring_reference, sensor_settings_for
    from truthsim.vehicle import load_vehicle

    cases = []
    for case in suite.cases:
        if case.log is not None:
            car = load_vehicle(case.log.vehicle).single_track()
            base = observer_type.from_settings(car, held)
            read = log_case(case.log.path, base, case.log.channels, case.log.from_s,
                            case.log.to_s)  # fmt: skip
            cases.append(dataclasses.replace(read, name=f"{case.name} ({read.name})"))
            continue
        sensors = sensor_settings_for(vehicle, suite.sensors, case.sensors)
        for seed in suite.seeds:
            truth_seed, sensor_seed = case_seeds(seed, case.name)
            _, truth_model, result = simulate_case(suite, case, vehicle, truth_seed)
            log = measure(result.truth, sensors, seed=sensor_seed)
            reference = scoring_reference(result.truth, sensors, sensor_seed)
            truth = {c: reference[c].to_numpy() for c in reference.columns}
            cases.append(
                TuningCase(
                    f"{case.name} seed {seed}", truth_model.observer_parameters(), truth, log=log
                )  # fmt: skip
            )
    return cases


def updates_every(case: TuningCase, every: int, phase: int = 0) -> TuningCase:
    """The case with the measurements of only every ``every``-th sample, from sample
    ``phase`` on (counted from the case's first sample), the others predicted to and not
    updated, as inside a short gap (:meth:`observers.base.Observer.run` with ``measured``).
    Each update's innovation is then the prediction of the measurement ``every`` samples
    ahead of the previous update, and its covariance the filter's own predicted one: the
    horizon of ``innovation-likelihood --horizon-s`` (:mod:`truthsim.tuning.objectives`).
    A sample the filter restarts at (after a long gap) keeps its measurement; samples that
    carried none still carry none. ``every`` = 1 (and ``phase`` 0) is the case itself."""
    if not (isinstance(every, int) and every >= 1 and isinstance(phase, int)
            and 0 <= phase < every):  # fmt: skip
        raise ValueError(f"updates_every: every = {every!r}, phase = {phase!r}: expected "
                         "integers with 0 <= phase < every")  # fmt: skip
    if every == 1:
        return case
    name = f"{case.name}, an update every {every} samples from sample {phase}"
    if case.prepared is not None:
        from observers.logs.resample import PREDICTED, REINITIALISED

        marks = case.prepared.gap_marks.copy()
        index = np.arange(marks.size)
        marks[(index % every != phase) & (marks != REINITIALISED)] = PREDICTED
        prepared = dataclasses.replace(case.prepared, gap_marks=marks)
        return dataclasses.replace(case, name=name, prepared=prepared)
    measured = np.ones(len(case.log), dtype=bool) if case.measured is None else case.measured
    keep = np.arange(measured.size) % every == phase
    return dataclasses.replace(case, name=name, measured=measured & keep)


def require_sideslip_truth(cases: list[TuningCase], source: str) -> None:
    """ConfigError (one line) unless every case carries a sideslip truth (``beta-rmse``)."""
    missing = [case.name for case in cases if not case.has_sideslip_truth]
    if missing:
        raise ConfigError(
            f"--objective beta-rmse needs a sideslip truth channel, and {source} has none "
            f"({missing[0]}): map one under the channel map's truth: sideslip, or tune "
            "without truth (--objective innovation-likelihood or nis-consistency)"
        )


#: the measurement-noise settings (R) ``--measured-noise`` holds, by the signal whose noise
#: they are and the factor from its SI unit to the setting's unit. The steer angle's noise
#: is not among them: the filters take δ as an input, and its σ_δ is their process noise
#: (Q = B diag(σ_δ²) Bᵀ), which the tuner is left to find.
NOISE_CHANNELS: dict[str, tuple[str, float]] = {
    "gyro_noise_std_deg_s": (signal_names.YAW_RATE, math.degrees(1.0)),
    "accelerometer_noise_std": (signal_names.LATERAL_ACCELERATION, 1.0),
}


def measured_noise_settings(
    observer_type: type[Observer], cases: list[TuningCase], held: dict
) -> dict[str, float]:
    """The observer's measurement-noise settings (:data:`NOISE_CHANNELS`, those its ``Settings``
    has and ``held`` does not hold) at the noise measured on the cases' own signals: the RMS
    of each signal minus its centred 0.21-s moving average
    (:func:`truthsim.twin.residual_models.noise_level`, the twin's calibration measures its sensors
    so), the root mean square over the cases. No truth is used."""
    from truthsim.twin.residual_models import noise_level

    fields = {f.name for f in dataclasses.fields(observer_type.Settings)}
    measured = {}
    for name, (signal, factor) in NOISE_CHANNELS.items():
        if name not in fields or name in held:
            continue
        levels = []
        for case in cases:
            frame = case.prepared.frame if case.prepared is not None else case.log
            values = frame[signal].to_numpy(dtype=float)
            levels.append(noise_level(values[np.isfinite(values)]))
        measured[name] = float(factor * np.sqrt(np.mean(np.square(levels))))
    return measured
