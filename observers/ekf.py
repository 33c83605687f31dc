"""The extended Kalman filter cycle shared by the EKF family (docs/models/observers.md).

:class:`ExtendedKalmanFilter` does the bookkeeping and the numerically careful linear
algebra; a subclass supplies only the model: the discrete transition f and its Jacobian F,
the discrete process-noise covariance Qd, the measurement function h and its Jacobian H, and
the initial estimate. Per sample k, with the inputs (δ, u) of the previous sample::

    predict   x⁻ = f(x⁺_{k-1}, u_{k-1})         P⁻ = F P⁺ Fᵀ + Qd
    update    ν = z_k − h(x⁻, u_k)               S = H P⁻ Hᵀ + R
              K = P⁻ Hᵀ S⁻¹                      x⁺ = x⁻ + K ν
              P⁺ = (I − K H) P⁻ (I − K H)ᵀ + K R Kᵀ   (Joseph form), then symmetrised

The first sample is an update of the prior (no prediction). The measurement function gets
the current sample's steer angle and speed (h of ``adaptive-ekf-zoh`` depends on δ_k).

Minimum speed: the single-track model divides by the speed u. Below ``min_speed`` the
filter neither predicts nor updates: the estimate and its covariance are held unchanged, the
output is flagged ``updated = False``, and the next prediction starts from the last input
that was above the limit. Stiffness is unobservable at such speeds anyway.

No measurement: a sample without one (the grid points of a short gap in a real log,
:meth:`Observer.run` with ``measured``) is predicted to with the last input and not updated:
``updated = False``, its inputs are the next prediction's.

Compiled fast path: a filter declares its compiled model
(:attr:`ExtendedKalmanFilter.compiled_model`, the way scipy's Runge–Kutta classes declare their
tableaux) and the record its model functions read
(:meth:`ExtendedKalmanFilter.kernel_parameters`); its ``transition`` and ``measurement`` call
the same model functions (:mod:`observers.kernels`). :meth:`Observer.run` then runs the log in
a numba kernel with this same cycle (:mod:`observers.kernels.cycle`), unless a subclass
overrides the model in Python; ``run(log, reference=True)`` runs this Python code.
"""

from __future__ import annotations

import importlib
import math
from abc import abstractmethod
from collections.abc import Callable
from typing import Any, ClassVar, NamedTuple

import numpy as np

from observers.base import Estimate, Observer, ObserverRun, Sample


class ExtendedKalmanFilter(Observer):
    """Template EKF; see the module docstring for the cycle and the minimum-speed rule."""

    #: below this forward speed [m/s] the filter holds its estimate (module docstring)
    min_speed: float = 3.0
    #: keep each sample's prediction for the RTS smoother (:func:`observers.estimators.rts.smooth`
    # sets it)
    record_predictions: bool = False
    #: samples the record holds before it grows (the smoother sets the log's length)
    prediction_capacity: int = 1024

    #: the compiled model of this class (scipy's Runge–Kutta classes declare their tableaux
    #: so): ``"module:attribute"`` of an :class:`observers.kernels.cycle.CompiledModel`, whose
    #: loop runs this class's model functions (:mod:`observers.kernels`) with the record of
    #: :meth:`kernel_parameters`. None: no compiled model, :meth:`run` takes the Python loop.
    #: A subclass that overrides any of :data:`MODEL_ATTRIBUTES` gets None automatically
    #: (:meth:`__init_subclass__`) unless it declares a compiled model of its own.
    compiled_model: ClassVar[str | None] = None

    def __init_subclass__(cls, **kwargs: object) -> None:
        super().__init_subclass__(**kwargs)
        if "compiled_model" not in vars(cls) and any(
            name in vars(cls) for name in MODEL_ATTRIBUTES
        ):
            cls.compiled_model = None  # the model is written in Python here: the Python loop

    def kernel_parameters(self) -> np.ndarray:
        """The parameter record the model functions read (float vector, laid out by the
        filter's module in :mod:`observers.kernels`); empty for a filter without one."""
        return np.empty(0)

    def compiled(self) -> Any | None:
        """The :class:`observers.kernels.cycle.CompiledModel` this filter runs with, or None
        (no ``compiled_model``, or the instance carries its own copy of a model method).
        The module is imported here, on the first run: it imports numba and loads or
        compiles the kernels."""
        if self.compiled_model is None or any(name in vars(self) for name in MODEL_ATTRIBUTES):
            return None
        module, _, attribute = self.compiled_model.partition(":")
        return getattr(importlib.import_module(module), attribute)

    def resume_from(self, end: CycleEnd) -> None:
        """Continue from where a compiled run left the cycle: its last estimate, time, input
        and measured lateral acceleration (as if the Python loop had run the log), so that
        :meth:`step` goes on from there."""
        self.x, self.P = end.state, end.covariance
        self._previous_time = end.time
        self._last_input = end.last_input

    def _reset_estimate(self) -> None:
        #: the record as Python floats, for the Python path (the arithmetic of plain floats:
        #: an overflow raises, as observers.base.Observer.run expects)
        self._record_values = self.kernel_parameters().tolist()
        self.x = np.array(self.initial_state(), dtype=float)
        self.P = np.array(self.initial_covariance(), dtype=float)
        self._identity = np.eye(self.x.size)
        self._R = np.array(self.measurement_covariance(), dtype=float)
        self._last_input: tuple[float, float] | None = None
        self._nan_innovation = np.full(len(self.measurement_names), np.nan)
        self._nan_innovation_cov = np.full((len(self.measurement_names),) * 2, np.nan)
        #: per sample (F, x⁻, P⁻) while ``record_predictions`` is set
        # (:mod:`observers.estimators.rts`)
        self.prediction_record: PredictionRecord | None = (
            PredictionRecord(self.x.size, self.prediction_capacity)
            if self.record_predictions
            else None
        )

    def _record_prediction(self, F: np.ndarray, x: np.ndarray, P: np.ndarray) -> None:
        """Keep the transition Jacobian and the predicted mean and covariance of this sample
        for the RTS smoother; a held sample or the first one records F = I and the estimate
        it starts from (no prediction)."""
        if self.prediction_record is not None:
            self.prediction_record.append(F, x, P)

    # --- the model a subclass supplies -----------------------------------------------------
    @abstractmethod
    def initial_state(self) -> np.ndarray:
        """Prior mean x0."""

    @abstractmethod
    def initial_covariance(self) -> np.ndarray:
        """Prior covariance P0."""

    @abstractmethod
    def measurement_covariance(self) -> np.ndarray:
        """R, the measurement-noise covariance."""

    @abstractmethod
    def transition(
        self, x: np.ndarray, steer_angle: float, speed: float, time_step: float
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(f(x), F = ∂f/∂x, Qd) for one step of ``time_step`` seconds."""

    @abstractmethod
    def measurement(
        self, x: np.ndarray, steer_angle: float, speed: float
    ) -> tuple[np.ndarray, np.ndarray]:
        """(h(x), H = ∂h/∂x) at the current sample's steer angle and speed."""

    def _model_transition(
        self,
        function: Callable[..., None],
        x: np.ndarray,
        steer_angle: float,
        speed: float,
        time_step: float,
        previous_lateral_acceleration: float = 0.0,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(x⁻, F, Qd) of a model function of :mod:`observers.kernels` (their calling
        convention: :mod:`observers.kernels.single_track`), run as Python on plain floats."""
        m = x.size
        x_next, F, Qd = np.empty(m), np.zeros((m, m)), np.zeros((m, m))
        function(
            x.tolist(),
            steer_angle,
            speed,
            time_step,
            previous_lateral_acceleration,
            self._record_values,
            x_next,
            F,
            Qd,
        )
        return x_next, F, Qd

    def _model_measurement(
        self, function: Callable[..., None], x: np.ndarray, steer_angle: float, speed: float
    ) -> tuple[np.ndarray, np.ndarray]:
        """(h, H) of a measurement function of :mod:`observers.kernels`, run as Python."""
        h, H = np.empty(2), np.zeros((2, x.size))
        function(x.tolist(), steer_angle, speed, self._record_values, h, H)
        return h, H

    # --- the cycle ---------------------------------------------------------------------------
    def _run_compiled(self, signals: np.ndarray) -> ObserverRun | None:
        """The declared compiled model's loop (:attr:`compiled_model`): the same cycle as
        :meth:`_step`; None (the Python loop) when the class has none."""
        model = self.compiled()
        if model is None:
            return None
        return model.run(self, signals, record_predictions=self.record_predictions)

    def _step(self, sample: Sample, time_step: float) -> Estimate:
        # self.x and self.P are replaced, never modified in place, so an Estimate can hold them
        if sample.speed < self.min_speed:
            self._record_prediction(self._identity, self.x, self.P)
            return Estimate(self.x, self.P, self._nan_innovation, self._nan_innovation_cov, False)
        if self._last_input is not None:
            steer_angle, speed = self._last_input
            self.x, F, Qd = self.transition(self.x, steer_angle, speed, time_step)
            self.P = F @ self.P @ F.T + Qd
            self._record_prediction(F, self.x, self.P)
        else:
            self._record_prediction(self._identity, self.x, self.P)
        self._last_input = (sample.steer_angle, sample.speed)
        if not (math.isfinite(sample.yaw_rate) and math.isfinite(sample.lateral_acceleration)):
            # no measurement (a short gap, Observer.run(measured=...)): the prediction only
            return Estimate(self.x, self.P, self._nan_innovation, self._nan_innovation_cov, False)
        return self._update(sample)

    def _update(self, sample: Sample, held: list[int] | None = None) -> Estimate:
        """The measurement update of the predicted ``self.x``, ``self.P`` at ``sample``
        (module docstring). held: states that get no gain, keeping their estimate and their
        variance (a Schmidt update, Schmidt 1966; the Joseph form stays valid for any gain).
        While smoothing, the information the held states declined is recorded
        (:meth:`PredictionRecord.decline`, the consider-parameter smoother of
        :mod:`observers.estimators.rts`)."""
        z = np.array((sample.yaw_rate, sample.lateral_acceleration))
        z_predicted, H = self.measurement(self.x, sample.steer_angle, sample.speed)
        innovation = z - z_predicted
        PHt = self.P @ H.T
        S = H @ PHt + self._R
        K = PHt @ _inverse(S)
        if held:
            if self.prediction_record is not None:  # what the smoother adds back (rts.py)
                declined = K[held]
                self.prediction_record.decline(held, declined @ S @ declined.T)
            K[held] = 0.0
        self.x = self.x + K @ innovation
        I_KH = self._identity - K @ H
        P = I_KH @ self.P @ I_KH.T + K @ self._R @ K.T
        self.P = 0.5 * (P + P.T)
        return Estimate(self.x, self.P, innovation, S, True)


class CycleEnd(NamedTuple):
    """The cycle's state after the last sample of a log (:meth:`ExtendedKalmanFilter.resume_from`):
    state x (m,), covariance P (m, m), time [s], the last input (steer angle [rad], speed
    [m/s]) above the minimum speed (None if there was none) and the lateral acceleration of
    the last updated sample [m/s²] (0.0 if none)."""

    state: np.ndarray
    covariance: np.ndarray
    time: float
    last_input: tuple[float, float] | None
    last_lateral_acceleration: float


#: what a subclass must leave alone for the compiled model to be its model: the model methods,
#: the cycle, the reset, and the names of states and measurements (the output layout)
MODEL_ATTRIBUTES = (
    "transition",
    "measurement",
    "initial_state",
    "initial_covariance",
    "measurement_covariance",
    "_step",
    "_update",
    "_checked_step",
    "_reset_estimate",
    "reset",
    "state_names",
    "measurement_names",
)


class PredictionRecord:
    """Per sample k: the Jacobian F_k of the transition into k, the predicted x⁻_k and P⁻_k
    (state size m), and the information its update declined for the states it held
    (:meth:`decline`; zero where none), in arrays that grow by doubling (no per-sample
    Python objects kept)."""

    def __init__(self, size: int, capacity: int = 1024) -> None:
        self.count = 0
        self.jacobians = np.empty((capacity, size, size))
        self.states = np.empty((capacity, size))
        self.covariances = np.empty((capacity, size, size))
        self.declined = np.zeros((capacity, size, size))

    @classmethod
    def of_arrays(
        cls,
        jacobians: np.ndarray,
        states: np.ndarray,
        covariances: np.ndarray,
        declined: np.ndarray,
    ) -> PredictionRecord:
        """A full record of the arrays a compiled run filled (used, not copied)."""
        record = cls(states.shape[1], 0)
        record.jacobians, record.states, record.covariances = jacobians, states, covariances
        record.declined = declined
        record.count = states.shape[0]
        return record

    def append(self, F: np.ndarray, x: np.ndarray, P: np.ndarray) -> None:
        if self.count == self.states.shape[0]:
            grow = self.states.shape[0]
            self.jacobians = np.concatenate([self.jacobians, np.empty_like(self.jacobians)])
            self.states = np.concatenate([self.states, np.empty((grow, self.states.shape[1]))])
            self.covariances = np.concatenate([self.covariances, np.empty_like(self.covariances)])
            self.declined = np.concatenate([self.declined, np.zeros_like(self.declined)])
        k = self.count
        self.jacobians[k], self.states[k], self.covariances[k] = F, x, P
        self.count += 1

    def decline(self, held: list[int], information: np.ndarray) -> None:
        """The last recorded sample's update held the states ``held`` (a Schmidt update):
        ``information`` = K̄_c S K̄_cᵀ, the covariance reduction the optimal gain K̄ would have
        given those states, which the consider-parameter smoother adds back to P⁻ of that
        sample (:mod:`observers.estimators.rts`)."""
        self.declined[self.count - 1][np.ix_(held, held)] = information

    def __len__(self) -> int:
        return self.count


def _inverse(matrix: np.ndarray) -> np.ndarray:
    """Inverse of the innovation covariance; closed form for the usual 2 x 2 (it is ~5x
    cheaper than a LAPACK call at this size), LAPACK otherwise."""
    if matrix.shape == (2, 2):
        (a, b), (c, d) = matrix.tolist()
        determinant = a * d - b * c
        return np.array([[d, -b], [-c, a]]) / determinant
    return np.linalg.inv(matrix)
