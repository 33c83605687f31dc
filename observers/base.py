"""The observer interface: one sample in, estimate and covariance out; or a whole log.

:class:`Observer` is a template: the public :meth:`Observer.step` checks the sample, keeps the
time step and the bookkeeping, and calls the subclass's :meth:`Observer._step`, which holds
only the estimator's maths. :meth:`Observer.run` applies ``step`` to every row of a log.
Observers know no simulator code: they take plain parameters
(:class:`~observers.model.SingleTrackParameters`) and the signals of :mod:`observers.logs.tables`.

Settings: every observer has a frozen ``Settings`` dataclass; :meth:`Observer.from_settings`
builds one from a plain mapping (a suite file's ``settings:``), rejecting unknown keys.
"""

from __future__ import annotations

import dataclasses
import math
import time as wall_clock
from abc import ABC, abstractmethod
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, ClassVar, NamedTuple

import numpy as np
import pandas as pd

from observers.logs.tables import log_signals
from observers.model import SingleTrackParameters
from truthsim.core import signal_names
from truthsim.core.checks import near_miss


class ObserverSettingsError(ValueError):
    """An observer setting is unknown or out of range; the message names it.

    ``detail`` is the message without the leading ``"observer-name: "``, so that an observer
    that shares another's settings (``adaptive-ekf-zoh`` those of ``adaptive-ekf``) can name
    itself (:func:`settings_from_mapping`)."""

    def __init__(self, message: str, detail: str | None = None) -> None:
        super().__init__(message)
        self.detail = message if detail is None else detail


#: the scales of a tuning range: a noise density or a prior σ is searched on a log scale
TUNING_SCALES = ("linear", "log")


@dataclass(frozen=True)
class TuningRange:
    """Where ``truthsim tune`` searches one setting: ``low <= value <= high`` (inside the
    setting's :class:`SettingBounds`, around its default), on a ``"log"`` scale (a noise
    density, a prior σ: the search draws log(value) uniformly, so each decade gets the same
    share) or a ``"linear"`` one. docs/guide/tuning.md."""

    low: float
    high: float
    scale: str = "linear"

    def __post_init__(self) -> None:
        if self.scale not in TUNING_SCALES:
            raise ValueError(f"tuning scale {self.scale!r}: expected one of {TUNING_SCALES}")
        if not (math.isfinite(self.low) and math.isfinite(self.high) and self.low < self.high):
            raise ValueError(f"tuning range ({self.low!r}, {self.high!r}): expected low < high")
        if self.scale == "log" and not self.low > 0:
            raise ValueError(
                f"tuning range ({self.low!r}, {self.high!r}): a log scale needs low > 0"
            )


@dataclass(frozen=True)
class SettingBounds:
    """The accepted range of one numeric setting, ``low <= value <= high`` (for a tuple
    setting: of each of its numbers), in the setting's own unit, which ``unit`` names for the
    messages. The bounds are physical, not tuning ranges: beyond them a noise density or a
    prior stops meaning anything for a car (observers' Settings docstrings give the reasons).
    ``tuning``: where ``truthsim tune`` searches it (None: the setting is not tuned)."""

    low: float
    high: float
    unit: str = ""
    tuning: TuningRange | None = None

    def __post_init__(self) -> None:
        if (
            self.tuning is not None
            and not self.low <= self.tuning.low < self.tuning.high <= self.high
        ):
            raise ValueError(
                f"tuning range ({self.tuning.low:g}, {self.tuning.high:g}) is not inside the "
                f"bounds [{self.low:g}, {self.high:g}]"
            )

    @property
    def tunable(self) -> bool:
        return self.tuning is not None

    def check(self, owner: str, name: str, value: Any) -> None:
        """ObserverSettingsError naming ``name``, ``value`` and the range unless it is a
        finite number within the bounds (not a bool)."""
        number = isinstance(value, int | float) and not isinstance(value, bool)
        if not (number and math.isfinite(value) and self.low <= value <= self.high):
            unit = f" {self.unit}" if self.unit else ""
            detail = f"{name} = {value!r}: expected a number in [{self.low:g}, {self.high:g}]{unit}"
            raise ObserverSettingsError(f"{owner}: {detail}", detail)


def setting(
    default: Any,
    low: float,
    high: float,
    unit: str = "",
    *,
    tune: bool | tuple[float, float] = False,
    scale: str = "linear",
) -> Any:
    """A settings dataclass field with its default and its :class:`SettingBounds` (kept in
    the field's metadata under ``"bounds"``; :func:`check_setting_bounds` reads them)::

        gyro_noise_std_deg_s: float = setting(1.0, 1e-4, 100.0, "deg/s")

    ``tune`` declares the setting tunable by ``truthsim tune`` (:func:`search_space`):
    ``True`` searches the whole of [low, high], a pair ``(a, b)`` the range a..b inside it;
    ``scale`` ``"log"`` (noise densities, prior σ) or ``"linear"``. The default must lie in
    the tuning range (the tuner's first trial is the default)::

        gyro_noise_std_deg_s: float = setting(1.0, 1e-4, 100.0, "deg/s", tune=(0.01, 10.0),
                                              scale="log")

    A tuple setting is tuned number by number (``initial_std[0]``, ``initial_std[1]``, ...).
    """
    tuning = None
    if tune is True:
        tuning = TuningRange(float(low), float(high), scale)
    elif tune is not False:
        tuning = TuningRange(float(tune[0]), float(tune[1]), scale)
    elif scale != "linear":
        raise ValueError(f"setting: scale = {scale!r} given without tune")
    bounds = SettingBounds(low, high, unit, tuning)
    if tuning is not None:
        for value in default if isinstance(default, tuple) else (default,):
            if not tuning.low <= value <= tuning.high:
                raise ValueError(
                    f"setting: default {value!r} outside its tuning range "
                    f"({tuning.low:g}, {tuning.high:g})"
                )
    return dataclasses.field(default=default, metadata={"bounds": bounds})


def setting_bounds(settings_type: type) -> dict[str, SettingBounds]:
    """The declared bounds of a settings dataclass (or instance), by field name."""
    return {
        f.name: f.metadata["bounds"]
        for f in dataclasses.fields(settings_type)
        if "bounds" in f.metadata
    }


@dataclass(frozen=True)
class TunableSetting:
    """One dimension of an observer's search space: ``name`` as the tuner and the settings
    file call it (``initial_std[1]`` for the second number of a tuple setting), ``field``
    the settings field, ``index`` the position in a tuple setting (None for a number),
    ``default`` the field's default there, ``low``, ``high``, ``scale`` the tuning range,
    ``unit`` the setting's unit."""

    name: str
    field: str
    index: int | None
    default: float
    low: float
    high: float
    scale: str
    unit: str


def search_space(settings_type: type) -> list[TunableSetting]:
    """The tunable settings of a settings dataclass, in field order (docs/guide/tuning.md):
    every field declared with ``setting(..., tune=...)``."""
    space = []
    for f in dataclasses.fields(settings_type):
        bounds = f.metadata.get("bounds")
        if bounds is None or bounds.tuning is None:
            continue
        r = bounds.tuning
        if isinstance(f.default, tuple):
            for i, value in enumerate(f.default):
                space.append(
                    TunableSetting(
                        f"{f.name}[{i}]",
                        f.name,
                        i,
                        float(value),
                        r.low,
                        r.high,
                        r.scale,
                        bounds.unit,
                    )  # fmt: skip
                )
        else:
            space.append(
                TunableSetting(
                    f.name, f.name, None, float(f.default), r.low, r.high, r.scale, bounds.unit
                )  # fmt: skip
            )
    return space


def settings_with(
    settings_type: type, values: Mapping[str, float], base: Mapping[str, Any] | None = None
) -> dict[str, Any]:
    """A settings mapping (for :meth:`Observer.from_settings`) from ``base`` and the tuner's
    ``values`` by :class:`TunableSetting` name: ``initial_std[1]`` sets the second number of
    ``initial_std``, the others of it are taken from ``base`` or the default."""
    mapping: dict[str, Any] = dict(base or {})
    defaults = {f.name: f.default for f in dataclasses.fields(settings_type)}
    for entry in search_space(settings_type):
        if entry.name not in values:
            continue
        value = float(values[entry.name])
        if entry.index is None:
            mapping[entry.field] = value
        else:
            current = list(mapping.get(entry.field, defaults[entry.field]))
            current[entry.index] = value
            mapping[entry.field] = current
    return mapping


def check_setting_bounds(settings: Any, owner: str) -> None:
    """Every field with declared bounds (:func:`setting`) must hold a number within them; a
    tuple field as many numbers as its default, each within them. ObserverSettingsError
    naming the setting, its value and the accepted range otherwise."""
    for f in dataclasses.fields(settings):
        bounds = f.metadata.get("bounds")
        if bounds is None:
            continue
        value = getattr(settings, f.name)
        if isinstance(f.default, tuple):
            if not isinstance(value, tuple) or len(value) != len(f.default):
                detail = f"{f.name} = {value!r}: expected {len(f.default)} numbers"
                raise ObserverSettingsError(f"{owner}: {detail}", detail)
            for i, item in enumerate(value):
                bounds.check(owner, f"{f.name}[{i}]", item)
        else:
            bounds.check(owner, f.name, value)


class Sample(NamedTuple):
    """One row of a log: time [s], road-wheel steer angle [rad], forward speed [m/s],
    measured yaw rate [rad/s] and lateral acceleration [m/s^2] (a NamedTuple: immutable and
    cheap to make at every sample)."""

    time: float
    steer_angle: float
    speed: float
    yaw_rate: float
    lateral_acceleration: float


class Estimate(NamedTuple):
    """The observer's output after one sample (a NamedTuple, made at every sample).

    state (m,) in the order of ``Observer.state_names``; covariance (m, m); innovation (p,)
    and innovation_covariance (p, p) of the measurement update, NaN when no update was made
    (``updated`` False, e.g. below the minimum speed).
    """

    state: np.ndarray
    covariance: np.ndarray
    innovation: np.ndarray
    innovation_covariance: np.ndarray
    updated: bool


@dataclass(frozen=True)
class ObserverRun:
    """An observer's estimates over a whole log, one row per input sample."""

    observer: str
    state_names: tuple[str, ...]
    time: np.ndarray  # (n,) [s]
    states: np.ndarray  # (n, m)
    covariances: np.ndarray  # (n, m, m)
    innovations: np.ndarray  # (n, p)
    innovation_covariances: np.ndarray  # (n, p, p)
    updated: np.ndarray  # (n,) bool
    seconds_per_step: float

    def standard_deviations(self) -> np.ndarray:
        """(n, m) square roots of the covariance diagonals."""
        return np.sqrt(np.clip(np.diagonal(self.covariances, axis1=1, axis2=2), 0.0, None))

    def normalised_innovation_squared(self) -> np.ndarray:
        """NIS_k = ν_kᵀ S_k⁻¹ ν_k (NaN where no update was made, and everywhere for an
        observer without measurements, such as ``learned-sideslip``). Computed once per run
        (a run's arrays are not changed after it is made; an hour-long run's NIS is asked
        for by the divergence check, the metrics, the consistency summary and the CSV);
        each call returns a copy."""
        if "_nis" not in self.__dict__:
            object.__setattr__(self, "_nis", self._compute_nis())  # a frozen dataclass
        return self.__dict__["_nis"].copy()

    def _compute_nis(self) -> np.ndarray:
        nis = np.full(self.time.size, np.nan)
        done = self.updated
        if np.any(done) and self.innovations.shape[1] > 0:
            innovations, covariances = self.innovations[done], self.innovation_covariances[done]
            try:
                solved = np.linalg.solve(covariances, innovations[..., None])[..., 0]
            except np.linalg.LinAlgError:  # a singular S (a diverged run): NaN there
                solved = np.full_like(innovations, np.nan)
                for i in range(innovations.shape[0]):
                    try:
                        solved[i] = np.linalg.solve(covariances[i], innovations[i])
                    except np.linalg.LinAlgError:
                        pass
            nis[done] = np.einsum("ij,ij->i", innovations, solved)
        return nis

    def to_frame(self) -> pd.DataFrame:
        """Estimates with their 3σ bounds, one row per sample (:meth:`columns`)."""
        return pd.DataFrame(self.columns())

    def columns(self) -> dict[str, np.ndarray]:
        """The columns of :meth:`to_frame` by name, without building the DataFrame (cheaper
        for writing an hour-long run straight to a file).

        ``t [s]``; for each state ``name [unit]``, then ``name_lower_3sigma [unit]`` and
        ``name_upper_3sigma [unit]``; then ``nis [-]`` and ``updated [-]`` (1 or 0).
        """
        sigma = self.standard_deviations()
        data: dict[str, np.ndarray] = {signal_names.TIME: self.time}
        for i, name in enumerate(self.state_names):
            data[name] = self.states[:, i]
            data[bound_column(name, "lower")] = self.states[:, i] - 3.0 * sigma[:, i]
            data[bound_column(name, "upper")] = self.states[:, i] + 3.0 * sigma[:, i]
        data[signal_names.NIS] = self.normalised_innovation_squared()
        data[signal_names.UPDATED] = self.updated.astype(int)
        return data


def bound_column(state_name: str, side: str) -> str:
    """``"sideslip [rad]"`` -> ``"sideslip_lower_3sigma [rad]"`` (side: lower or upper)."""
    quantity, _, unit = state_name.partition(" ")
    return f"{quantity}_{side}_3sigma {unit}".rstrip()


class Observer(ABC):
    """Base class of every observer (built-in or plug-in).

    A subclass sets ``name``, ``description``, ``state_names``, a frozen ``Settings``
    dataclass, and implements :meth:`_reset_estimate` and :meth:`_step`. It is constructed with the
    vehicle's plain parameters and its settings.
    """

    name: ClassVar[str] = ""
    description: ClassVar[str] = ""
    state_names: ClassVar[tuple[str, ...]] = ()
    measurement_names: ClassVar[tuple[str, ...]] = (
        signal_names.YAW_RATE,
        signal_names.LATERAL_ACCELERATION,
    )
    Settings: ClassVar[type] = type(None)
    #: settings that name a file (``learned-sideslip``'s ``model``): a suite resolves a
    #: relative one against the suite file's folder
    path_settings: ClassVar[tuple[str, ...]] = ()
    #: False for an observer that cannot run on its default settings (``learned-sideslip``
    #: needs a model file): left out where "every observer" runs at its defaults
    runs_with_defaults: ClassVar[bool] = True
    #: time step used for the very first sample and when a log has a single row [s]
    nominal_time_step: ClassVar[float] = 0.01

    def __init__(self, vehicle: SingleTrackParameters, settings: Any = None) -> None:
        if not isinstance(vehicle, SingleTrackParameters):
            raise TypeError(
                f"{self.name}: vehicle must be SingleTrackParameters, got {type(vehicle).__name__}"
            )
        self.vehicle = vehicle
        self.settings = self.Settings() if settings is None else settings
        self.reset()

    @classmethod
    def from_settings(
        cls, vehicle: SingleTrackParameters, settings: Mapping[str, Any] | None = None
    ) -> Observer:
        """Build the observer from a plain mapping of settings (unknown keys rejected)."""
        return cls(vehicle, settings_from_mapping(cls.Settings, settings or {}, cls.name))

    def reset(self) -> None:
        """Forget every sample: back to the initial estimate and covariance."""
        self._previous_time: float | None = None
        self._reset_estimate()

    @abstractmethod
    def _reset_estimate(self) -> None:
        """Set the initial estimate and covariance (the subclass's part of :meth:`reset`)."""

    @abstractmethod
    def _step(self, sample: Sample, time_step: float) -> Estimate:
        """The estimator's maths for one sample (``time_step`` since the previous one [s])."""

    def step(self, sample: Sample) -> Estimate:
        """Process one sample; returns the estimate after it."""
        if not all(math.isfinite(value) for value in sample):
            raise ValueError(f"{self.name}: sample at t = {sample.time!r} has a non-finite value")
        return self._checked_step(sample)

    def _checked_step(self, sample: Sample) -> Estimate:
        """Time-step bookkeeping for a sample whose values are known to be finite."""
        if self._previous_time is None:
            time_step = self.nominal_time_step
        else:
            time_step = sample.time - self._previous_time
            if not time_step > 0:
                raise ValueError(
                    f"{self.name}: time {sample.time!r} s does not follow {self._previous_time!r} s"
                )
        self._previous_time = sample.time
        return self._step(sample, time_step)

    def run(
        self,
        log: pd.DataFrame,
        *,
        reference: bool = False,
        measured: np.ndarray | None = None,
    ) -> ObserverRun:
        """Reset, then step through every row of a validated log (see :mod:`observers.logs.tables`).

        The EKFs that declare a compiled model run the whole log in a compiled loop with the
        same results (:mod:`observers.kernels`, through :meth:`_run_compiled`);
        ``reference=True`` forces the Python loop below, the tested reference, which every
        other observer takes anyway.

        measured: (n,) bools, False at samples that carry no measurement (the grid points of a
        short gap, :mod:`observers.logs.resample`): there the steer angle and speed are still the
        inputs, the yaw-rate and lateral-acceleration values are ignored (they may be NaN),
        and the observer only predicts — ``updated`` is False. A subclass sees such a sample
        with NaN measurements.
        """
        if measured is None:
            signals = log_signals(log)
        else:
            signals = _without_measurements(log, measured)
        self.reset()
        if not reference:
            compiled = self._run_compiled(signals)
            if compiled is not None:
                return compiled
        n, m, p = len(signals), len(self.state_names), len(self.measurement_names)
        states = np.empty((n, m))
        covariances = np.empty((n, m, m))
        innovations = np.empty((n, p))
        innovation_covariances = np.empty((n, p, p))
        updated = np.empty(n, dtype=bool)
        rows = signals.tolist()
        start = wall_clock.perf_counter()
        for k, row in enumerate(rows):  # finite, but for the measurements of unmeasured samples
            try:
                estimate = self._checked_step(Sample(*row))
            except (ArithmeticError, np.linalg.LinAlgError):
                # the arithmetic gave out (an overflow in a diverged filter): the rest of the
                # run is NaN, as the compiled loop's IEEE arithmetic leaves it, and
                # observers.truth_free.divergence reports where it went wrong
                _fill_from(k, states, covariances, innovations, innovation_covariances, updated)
                break
            states[k] = estimate.state
            covariances[k] = estimate.covariance
            innovations[k] = estimate.innovation
            innovation_covariances[k] = estimate.innovation_covariance
            updated[k] = estimate.updated
        elapsed = wall_clock.perf_counter() - start
        return ObserverRun(
            observer=self.name,
            state_names=tuple(self.state_names),
            time=signals[:, 0].copy(),
            states=states,
            covariances=covariances,
            innovations=innovations,
            innovation_covariances=innovation_covariances,
            updated=updated,
            seconds_per_step=elapsed / n,
        )

    def _run_compiled(self, signals: np.ndarray) -> ObserverRun | None:
        """The whole log in compiled code, or None (the default) for the Python loop.

        ``signals`` is the checked (n, 5) array of :func:`observers.logs.tables.log_signals`; the
        observer has just been reset. The EKF template implements it
        (:meth:`observers.ekf.ExtendedKalmanFilter._run_compiled`).
        """
        return None


def _fill_from(k: int, *arrays: np.ndarray) -> None:
    """Rows k.. of the run's arrays NaN (``updated`` False)."""
    for array in arrays:
        array[k:] = False if array.dtype == bool else np.nan


def _without_measurements(log: pd.DataFrame | np.ndarray, measured: np.ndarray) -> np.ndarray:
    """The log's checked signals with NaN measurements where ``measured`` is False (the values
    there are not checked: they are not used)."""
    if isinstance(log, pd.DataFrame):
        log = log[list(signal_names.LOG_COLUMNS)].to_numpy(dtype=float)
    signals = np.array(log, dtype=float)
    measured = np.asarray(measured)
    if measured.dtype != bool or measured.shape != (len(signals),):
        raise ValueError(
            f"measured: expected {len(signals)} bools (one per sample), got {measured.dtype} "
            f"of shape {measured.shape}"
        )
    columns = [
        signal_names.LOG_COLUMNS.index(c)
        for c in (signal_names.YAW_RATE, signal_names.LATERAL_ACCELERATION)
    ]
    signals[np.ix_(~measured, columns)] = 0.0  # placeholders, so the checks pass
    signals = log_signals(signals)
    signals[np.ix_(~measured, columns)] = np.nan
    return signals


def settings_from_mapping(settings_type: type, data: Mapping[str, Any], owner: str) -> Any:
    """Fill a frozen settings dataclass from a mapping; unknown keys get a near-miss hint."""
    known = {f.name: f for f in dataclasses.fields(settings_type)}
    for key in data:
        if key not in known:
            raise ObserverSettingsError(
                f"{owner}: unknown setting {key!r}{near_miss(key, known)}; "
                f"known settings: {', '.join(known)}"
            )
    values = {}
    for key, value in data.items():
        values[key] = _setting_like_its_default(known[key], value, owner)
    try:
        return settings_type(**values)
    except TypeError as exc:
        raise ObserverSettingsError(f"{owner}: {exc}") from None
    except ObserverSettingsError as exc:  # named after this observer, not the settings' owner
        raise ObserverSettingsError(f"{owner}: {exc.detail}", exc.detail) from None


def _setting_like_its_default(field: dataclasses.Field, value: Any, owner: str) -> Any:
    """``value`` in the shape of the field's default: a list of as many numbers for a tuple
    default (returned as a tuple), one number for a number default; ObserverSettingsError
    naming the setting otherwise. Fields without a default take the value as it is."""
    default = field.default
    if isinstance(default, tuple):
        if not isinstance(value, list | tuple) or len(value) != len(default):
            raise ObserverSettingsError(
                f"{owner}: {field.name} = {value!r}: expected a list of {len(default)} numbers"
            )
        return tuple(value)
    if isinstance(default, int | float) and not isinstance(default, bool):
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ObserverSettingsError(f"{owner}: {field.name} = {value!r}: expected a number")
    return value
