"""``learned-sideslip``: sideslip regressed on a causal window of the four signals.

A regressor (scikit-learn's histogram gradient boosting, written by ``truthsim train``) maps
features of the last ``window_s`` seconds of road-wheel steer δ, speed u, yaw rate r and
lateral acceleration a_y to the sideslip β at the CG. The features at sample k use samples
k − W + 1 … k only (W = window_s × sample rate; before the log has W samples, the first sample
stands in for the missing ones), so the estimate never sees the future
(docs/guide/learned-observer.md). The features are the signals and the quantities the
single-track kinematics tie to β (docs/models/observers.md):

* curvature κ = r/u [1/m] (steady state: β = b κ − m a a_y / (L C_R), linear in κ and a_y);
* kinematic sideslip rate a_y/u − r [rad/s] (β̇ = a_y/u − r for a constant speed) and the
  lateral acceleration beyond the centripetal one, a_y − u r [m/s²];
* δ·u [rad m/s] and the slip-angle difference δ − L r/u [rad] (α_F − α_R of the single-track
  model with this observer's wheelbase L);
* moving means over a short (0.2 s) and the long window of δ, r, a_y and a_y/u − r, and their
  least-squares slopes over both windows (derivatives that the noise does not dominate);
* odd powers of the short-window mean lateral acceleration, ā_y |ā_y| / g and ā_y³ / g², and
  r u, δ u²: the rear slip angle α_R = b r/u − β grows faster than linearly with the axle
  force as the tyre saturates (Pacejka, Tyre and Vehicle Dynamics, 3rd ed., §1.2-1.3), and
  these let the linear part of the regressor follow that growth beyond the training range.

The regressor (:class:`ResidualBoosting`) is a ridge regression on the standardised
features plus gradient-boosted trees on its residual: the linear part extrapolates with the
physics (a log that corners harder than the training data), the trees correct what is not
linear within the range they saw and cannot run away outside it.

There is no covariance: ``covariances`` are NaN and the observer makes no measurement update,
so it has no innovations (zero measurements); the metrics that need either are empty for it
(:mod:`truthsim.pipeline.metrics`). Below ``min_speed`` the estimate is 0 and ``updated`` is
False, as the EKFs hold theirs there.

The model file is a joblib file of a dict ``{"format": MODEL_FORMAT, "metadata": {...},
"regressor": ...}`` (:func:`load_model` checks it). Loading a joblib file runs code stored in
it (it is a pickle): load only model files you trust.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view

from observers.base import Estimate, Observer, ObserverRun, ObserverSettingsError, Sample, setting
from observers.model import SingleTrackParameters
from truthsim.core import signal_names

NAME = "learned-sideslip"
#: the ``format`` entry of a model file
MODEL_FORMAT = "truthsim-learned-sideslip/1"
#: the signals a model reads, in the order of :data:`truthsim.core.signal_names.LOG_COLUMNS` after
# time
SIGNALS = (
    signal_names.STEER_ANGLE,
    signal_names.SPEED,
    signal_names.YAW_RATE,
    signal_names.LATERAL_ACCELERATION,
)
#: length of the short window of the moving means and slopes [s]
SHORT_WINDOW = 0.2
#: gravitational acceleration, the scale of the lateral-acceleration powers [m/s²]
GRAVITY = 9.81
#: speed below which the kinematic features are not formed (u is floored there) [m/s]
SPEED_FLOOR = 1.0
#: the metadata a model file must carry
METADATA_KEYS = (
    "signals", "features", "window_s", "sample_rate_hz", "training_data", "truthsim_version",
    "command", "regressor",
)  # fmt: skip
_EXTRA = "pip install 'truthsim[learn]'"


def feature_names() -> tuple[str, ...]:
    """The names of the columns :func:`window_features` returns, in order."""
    names = [
        "steer_angle", "speed", "yaw_rate", "lateral_acceleration", "curvature",
        "kinematic_sideslip_rate", "lateral_acceleration_minus_centripetal", "steer_times_speed",
        "slip_angle_difference",
    ]  # fmt: skip
    names += [
        "lateral_acceleration_squared_signed", "lateral_acceleration_cubed",
        "yaw_rate_times_speed", "steer_times_speed_squared",
    ]  # fmt: skip
    for window in ("short", "long"):
        for signal in ("steer_angle", "yaw_rate", "lateral_acceleration",
                       "kinematic_sideslip_rate"):  # fmt: skip
            names.append(f"mean_{window}_{signal}")
        for signal in ("steer_angle", "yaw_rate", "lateral_acceleration"):
            names.append(f"slope_{window}_{signal}")
    return tuple(names)


FEATURES = feature_names()


def window_samples(window_s: float, sample_rate_hz: float) -> int:
    """W: the samples in a window of ``window_s`` [s] at ``sample_rate_hz`` [Hz] (at least 2)."""
    return max(2, int(round(window_s * sample_rate_hz)))


def causal_windows(values: np.ndarray, samples: int) -> np.ndarray:
    """(n, W) view: row k holds values[k − W + 1 … k], values[0] standing in before the start."""
    padded = np.concatenate([np.full(samples - 1, values[0]), values])
    return sliding_window_view(padded, samples)


def _slope_weights(samples: int, time_step: float) -> np.ndarray:
    """Weights w with Σ w_i x_i the least-squares slope of x over equally spaced samples [1/s]."""
    offsets = np.arange(samples) - (samples - 1) / 2.0
    return offsets / (np.sum(offsets**2) * time_step)


def window_features(
    signals: np.ndarray, wheelbase: float, window_s: float, sample_rate_hz: float
) -> np.ndarray:
    """(n, len(FEATURES)) features of the (n, 4) signals δ [rad], u [m/s], r [rad/s],
    a_y [m/s²] sampled at ``sample_rate_hz``; row k uses rows ≤ k only (module docstring)."""
    steer, speed, yaw_rate, lateral = (np.asarray(signals[:, i], float) for i in range(4))
    u = np.maximum(speed, SPEED_FLOOR)
    kinematic_rate = lateral / u - yaw_rate
    columns = [
        steer, speed, yaw_rate, lateral, yaw_rate / u, kinematic_rate,
        lateral - u * yaw_rate, steer * speed, steer - wheelbase * yaw_rate / u,
    ]  # fmt: skip
    time_step = 1.0 / sample_rate_hz
    short = window_samples(SHORT_WINDOW, sample_rate_hz)
    mean_lateral = causal_windows(lateral, short) @ np.full(short, 1.0 / short)
    columns += [
        mean_lateral * np.abs(mean_lateral) / GRAVITY, mean_lateral**3 / GRAVITY**2,
        yaw_rate * speed, steer * speed**2,
    ]  # fmt: skip
    for length in (SHORT_WINDOW, window_s):
        samples = window_samples(length, sample_rate_hz)
        mean = np.full(samples, 1.0 / samples)
        slope = _slope_weights(samples, time_step)
        for values in (steer, yaw_rate, lateral, kinematic_rate):
            columns.append(causal_windows(values, samples) @ mean)
        for values in (steer, yaw_rate, lateral):
            columns.append(causal_windows(values, samples) @ slope)
    return np.column_stack(columns)


class ResidualBoosting:
    """Ridge regression on standardised features plus histogram gradient boosting on its
    residual (module docstring): ``predict(X) = ridge(X) + trees(X)``. scikit-learn is
    imported when it is fitted (the extra ``learn``)."""

    def __init__(self, ridge_alpha: float, boosting: dict[str, Any], seed: int = 0) -> None:
        self.ridge_alpha = ridge_alpha
        self.boosting = dict(boosting)
        self.seed = seed
        self.linear: Any = None
        self.trees: Any = None

    def fit(self, features: np.ndarray, target: np.ndarray) -> ResidualBoosting:
        from sklearn.ensemble import HistGradientBoostingRegressor
        from sklearn.linear_model import Ridge
        from sklearn.pipeline import make_pipeline
        from sklearn.preprocessing import StandardScaler

        self.linear = make_pipeline(StandardScaler(), Ridge(alpha=self.ridge_alpha))
        self.linear.fit(features, target)
        residual = target - self.linear.predict(features)
        self.trees = HistGradientBoostingRegressor(**self.boosting, random_state=self.seed)
        self.trees.fit(features, residual)
        return self

    def predict(self, features: np.ndarray) -> np.ndarray:
        return self.linear.predict(features) + self.trees.predict(features)

    def __repr__(self) -> str:
        return (
            f"ResidualBoosting(ridge_alpha={self.ridge_alpha}, "
            f"HistGradientBoostingRegressor({self.boosting}), seed={self.seed})"
        )


class ModelFileError(ObserverSettingsError):
    """A model file that cannot be used: not one, or trained for other signals or rates."""


@dataclass(frozen=True)
class LearnedModel:
    """A trained regressor with its metadata (:data:`METADATA_KEYS`)."""

    regressor: Any
    metadata: dict[str, Any]

    @property
    def window_s(self) -> float:
        return float(self.metadata["window_s"])

    @property
    def sample_rate_hz(self) -> float:
        return float(self.metadata["sample_rate_hz"])


def require_learn_extra() -> Any:
    """The joblib module; a one-line error naming the extra when it (or scikit-learn) is
    missing."""
    try:
        import joblib
        import sklearn  # noqa: F401 - the regressor's own classes are unpickled from it
    except ImportError as exc:
        raise ObserverSettingsError(
            f"{NAME}: needs scikit-learn and joblib (the extra 'learn': {_EXTRA}); "
            f"{exc.name or 'a module'} is not installed"
        ) from None
    return joblib


def load_model(path: str | Path) -> LearnedModel:
    """Read and check a model file written by ``truthsim train``: one clear line
    (:class:`ModelFileError`) for a file that is missing, not a model, or made for other
    signals or features than this observer reads."""
    joblib = require_learn_extra()
    path = Path(path)
    if path.is_dir():
        raise ModelFileError(
            f"{NAME}: model = {str(path)!r}: a folder; expected a model file (.joblib) written "
            "by truthsim train"
        )
    if not path.is_file():
        raise ModelFileError(f"{NAME}: model = {str(path)!r}: no such file")
    try:
        content = joblib.load(path)
    except Exception as exc:  # noqa: BLE001 - any unreadable file is "not a model"
        raise ModelFileError(
            f"{NAME}: model = {str(path)!r}: not a model file written by truthsim train "
            f"({type(exc).__name__})"
        ) from None
    if not isinstance(content, dict) or content.get("format") != MODEL_FORMAT:
        raise ModelFileError(
            f"{NAME}: model = {str(path)!r}: not a model file written by truthsim train "
            f"(expected format {MODEL_FORMAT!r})"
        )
    metadata = content.get("metadata")
    missing = [k for k in METADATA_KEYS if not isinstance(metadata, dict) or k not in metadata]
    if missing or not hasattr(content.get("regressor"), "predict"):
        what = f"metadata {', '.join(missing)}" if missing else "a regressor"
        raise ModelFileError(f"{NAME}: model = {str(path)!r}: the model file lacks {what}")
    if tuple(metadata["signals"]) != SIGNALS:
        raise ModelFileError(
            f"{NAME}: model = {str(path)!r}: trained for the signals "
            f"{', '.join(metadata['signals'])}; this observer reads {', '.join(SIGNALS)}"
        )
    if tuple(metadata["features"]) != FEATURES:
        raise ModelFileError(
            f"{NAME}: model = {str(path)!r}: trained on {len(metadata['features'])} other "
            f"features than the {len(FEATURES)} this observer computes (retrain it with this "
            "truthsim)"
        )
    rate, window = metadata["sample_rate_hz"], metadata["window_s"]
    for key, value in (("sample_rate_hz", rate), ("window_s", window)):
        if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
            raise ModelFileError(f"{NAME}: model = {str(path)!r}: metadata {key} = {value!r}")
    return LearnedModel(content["regressor"], dict(metadata))


@dataclass(frozen=True)
class LearnedSideslipSettings:
    """model: the model file written by ``truthsim train`` (required); min_speed [m/s]: below
    it the estimate is 0 and not updated (the single-track kinematics divide by u)."""

    model: str = ""
    min_speed: float = setting(3.0, 0.0, 50.0, "m/s")

    def __post_init__(self) -> None:
        from observers.base import check_setting_bounds

        if not isinstance(self.model, str | Path):
            raise ObserverSettingsError(
                f"{NAME}: model = {self.model!r}: expected the path of a model file"
            )
        check_setting_bounds(self, NAME)


class LearnedSideslip(Observer):
    """Sideslip from a regressor on a causal window of the four signals (module docstring)."""

    name = NAME
    description = (
        "sideslip regressed on a causal window of δ, u, r, a_y (a model from truthsim train; "
        "extra 'learn'); no covariance"
    )
    state_names = (signal_names.SIDESLIP,)
    measurement_names = ()
    Settings = LearnedSideslipSettings
    path_settings = ("model",)
    runs_with_defaults = False

    def __init__(self, vehicle: SingleTrackParameters, settings: Any = None) -> None:
        chosen = self.Settings() if settings is None else settings
        if not str(chosen.model):
            raise ObserverSettingsError(
                f"{NAME}: no model: set model=FILE, a model file written by truthsim train"
            )
        self.model = load_model(chosen.model)
        self.nominal_time_step = 1.0 / self.model.sample_rate_hz
        self.min_speed = float(chosen.min_speed)
        self.window = window_samples(self.model.window_s, self.model.sample_rate_hz)
        super().__init__(vehicle, chosen)

    def _reset_estimate(self) -> None:
        self._buffer: list[tuple[float, float, float, float]] = []
        self._held: tuple[float, float] | None = None

    def features(self, signals: np.ndarray) -> np.ndarray:
        """:func:`window_features` of (n, 4) signals for this model and vehicle."""
        return window_features(
            signals, self.vehicle.wheelbase, self.model.window_s, self.model.sample_rate_hz
        )

    def _check_rate(self, time_step: float) -> None:
        rate = 1.0 / time_step
        if abs(rate / self.model.sample_rate_hz - 1.0) > 0.01:
            raise ObserverSettingsError(
                f"{NAME}: the model was trained at {self.model.sample_rate_hz:g} Hz; this log "
                f"is sampled at {rate:.4g} Hz (its windows would span another time; train on "
                "logs of this rate or resample the log)"
            )

    def _step(self, sample: Sample, time_step: float) -> Estimate:
        if self._buffer:
            self._check_rate(time_step)
        measurements = (sample.yaw_rate, sample.lateral_acceleration)
        if all(math.isfinite(v) for v in measurements):
            self._held = measurements
        yaw_rate, lateral = self._held if self._held is not None else (0.0, 0.0)
        self._buffer.append((sample.steer_angle, sample.speed, yaw_rate, lateral))
        if len(self._buffer) > self.window:
            self._buffer.pop(0)
        updated = sample.speed >= self.min_speed and self._held is not None
        beta = 0.0
        if updated:
            rows = np.array(self._buffer)
            if len(rows) < self.window:  # the first sample stands in before the start
                rows = np.vstack([np.repeat(rows[:1], self.window - len(rows), axis=0), rows])
            beta = float(self.model.regressor.predict(self.features(rows)[-1:])[0])
        return Estimate(
            np.array([beta]), np.full((1, 1), np.nan), np.empty(0), np.empty((0, 0)), updated
        )

    def _run_compiled(self, signals: np.ndarray) -> ObserverRun:
        """The whole log at once: the same features and predictions as :meth:`step` row by row
        (a vectorised window), without the per-sample Python loop."""
        import time as wall_clock

        start = wall_clock.perf_counter()
        n = len(signals)
        if n > 1:
            self._check_rate(float(np.median(np.diff(signals[:, 0]))))
        inputs = np.array(signals[:, 1:5], dtype=float)
        measured = np.isfinite(inputs[:, 2]) & np.isfinite(inputs[:, 3])
        for column in (2, 3):  # an unmeasured sample holds the last measured value
            values = inputs[:, column]
            index = np.where(measured, np.arange(n), -1)
            last = np.maximum.accumulate(index)
            inputs[:, column] = np.where(last >= 0, values[np.maximum(last, 0)], 0.0)
        seen = np.maximum.accumulate(measured)
        updated = (inputs[:, 1] >= self.min_speed) & seen
        beta = np.zeros(n)
        if np.any(updated):
            beta[updated] = self.model.regressor.predict(self.features(inputs)[updated])
        elapsed = wall_clock.perf_counter() - start
        return ObserverRun(
            observer=self.name,
            state_names=self.state_names,
            time=signals[:, 0].copy(),
            states=beta[:, None],
            covariances=np.full((n, 1, 1), np.nan),
            innovations=np.empty((n, 0)),
            innovation_covariances=np.empty((n, 0, 0)),
            updated=updated,
            seconds_per_step=elapsed / max(n, 1),
        )
