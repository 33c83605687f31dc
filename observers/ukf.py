"""The unscented Kalman filter cycle shared by ``ukf`` and ``track-ukf`` (docs/models/ukf.md).

:class:`UnscentedKalmanFilter` does the bookkeeping and the unscented transform; a subclass
supplies only the model: the discrete transition f of one state, the discrete process-noise
covariance Qd at the mean, the measurement function h, R and the prior. No Jacobian is used.

Scaled sigma points and their weights (Julier 2002, "The scaled unscented transformation";
Wan & Van der Merwe 2000; Van der Merwe 2004, PhD thesis, ch. 3), for a state of size m with
λ = α² (m + κ) − m and γ = √(m + λ)::

    χ_0 = x        χ_i = x + γ L_i        χ_{m+i} = x − γ L_i       (i = 1..m, P = L Lᵀ)
    W_0^m = λ/(m+λ)    W_0^c = λ/(m+λ) + 1 − α² + β    W_i^m = W_i^c = 1/(2 (m+λ))

Per sample k, with the inputs (δ, u) of the previous sample (the UKF for additive noise,
Wan & Van der Merwe 2001, in Haykin (ed.), Kalman Filtering and Neural Networks, ch. 7, with
the sigma points redrawn after the prediction, so that the update sees Qd)::

    predict   Y_i = f(χ_i(x⁺, P⁺), u_{k-1})      x⁻ = Σ W_i^m Y_i
              P⁻ = Σ W_i^c (Y_i − x⁻)(Y_i − x⁻)ᵀ + Qd(x⁺)
    update    Z_i = h(χ_i(x⁻, P⁻), u_k)          ẑ = Σ W_i^m Z_i
              S = Σ W_i^c (Z_i − ẑ)(Z_i − ẑ)ᵀ + R    C = Σ W_i^c (χ_i − x⁻)(Z_i − ẑ)ᵀ
              K = C S⁻¹    x⁺ = x⁻ + K ν    P⁺ = P⁻ − K Cᵀ − C Kᵀ + K S Kᵀ, symmetrised

The covariance update is written for any gain (for K = C S⁻¹ it is P⁻ − K S Kᵀ), so that a
state held by a Schmidt update (its gain row zero, as ``track-ekf`` holds its stiffness on
straights) keeps its estimate and variance, as in :mod:`observers.ekf`'s Joseph form. For a
linear f and h the unscented transform is exact and this is the Kalman filter.

P = L Lᵀ by Cholesky. A state with exactly zero variance and a zero row in P (one its settings
hold, as ``track-ekf``'s offsets with ``estimate_*`` off) gets a zero column of L: its sigma
points do not spread. Any other P that is not positive definite is a numerical failure:
:class:`numpy.linalg.LinAlgError`, which :meth:`Observer.run` turns into NaN from that sample
on, and :mod:`observers.truth_free.divergence` reports the run as diverged (so does the compiled
loop).

The cycle's rules are those of :mod:`observers.ekf`: the first sample is an update of the
prior only, below ``min_speed`` the estimate is held (``updated`` False, the next prediction
uses the last input above the limit), a sample without a measurement (NaN yaw rate or lateral
acceleration) is predicted to and not updated.

A model whose prediction depends on the last measured lateral acceleration (``track-ukf``:
the projection of its parameters and its gated random walks, :mod:`observers.kernels.track`)
gets it as ``previous_lateral_acceleration``; :meth:`projected_mean` maps the mean onto the
parameters the model may use before the sigma points are drawn (``track-ekf`` projects its
mean so), and :meth:`held_states` names the states an update must not change (a Schmidt
update).

Compiled fast path: a class declares its compiled model (``compiled_model``, as the EKFs do,
:mod:`observers.kernels.unscented`) and the record its model functions read
(:meth:`kernel_parameters`); :meth:`Observer.run` then runs the log in numba with this same
cycle, unless a subclass overrides the model in Python (:meth:`__init_subclass__`);
``run(log, reference=True)`` runs this Python code.
"""

from __future__ import annotations

import importlib
from abc import abstractmethod
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from observers.base import Estimate, Observer, ObserverRun, Sample, setting
from observers.ekf import CycleEnd, ExtendedKalmanFilter


@dataclass(frozen=True)
class UnscentedSettings:
    """The unscented transform's scaling (Julier 2002; Van der Merwe 2004, ch. 3), a mixin of
    every UKF's settings.

    unscented_alpha α: spread of the sigma points around the mean, in (0, 1]; with α = 1 and
    κ = 0 they sit at ±√m standard deviations and every weight is ≥ 0 (W_0^m = 0,
    W_0^c = β), so P⁻ is a sum of positive semi-definite terms. A small α (1e-3, the value
    of many texts) puts them close to the mean, where the transform approaches a central
    difference linearisation and W_0 ≈ −1/α² (round-off grows as 1/α²).
    unscented_beta β: prior knowledge of the distribution; 2 is optimal for a Gaussian.
    unscented_kappa κ: secondary scaling, ≥ 0 (negative κ can make P⁻ indefinite).
    """

    # α and κ are searched by ``truthsim tune`` (α on a log scale); β stays at the Gaussian 2
    unscented_alpha: float = setting(1.0, 1e-3, 1.0, tune=True, scale="log")
    unscented_beta: float = setting(2.0, 0.0, 10.0)
    unscented_kappa: float = setting(0.0, 0.0, 10.0, tune=(0.0, 3.0))


class UnscentedWeights:
    """Scaled sigma-point weights for a state of ``size`` m (module docstring).

    scale γ = √(m + λ); mean (2m+1,) W^m; covariance (2m+1,) W^c."""

    def __init__(self, size: int, alpha: float, beta: float, kappa: float) -> None:
        spread = alpha * alpha * (size + kappa)  # m + λ
        if not spread > 0.0:
            raise ValueError(f"unscented weights: α² (m + κ) = {spread!r}, expected > 0")
        lam = spread - size
        self.size = size
        self.scale = float(np.sqrt(spread))
        self.mean = np.full(2 * size + 1, 0.5 / spread)
        self.covariance = self.mean.copy()
        self.mean[0] = lam / spread
        self.covariance[0] = lam / spread + 1.0 - alpha * alpha + beta


def covariance_square_root(P: np.ndarray) -> np.ndarray:
    """Lower-triangular L with L Lᵀ = P (Cholesky). States with exactly zero variance and a
    zero row (held by their settings) get a zero column; LinAlgError if any other part of P
    is not positive definite (module docstring)."""
    variance = np.diagonal(P)
    held = variance == 0.0
    if not np.any(held):
        return np.linalg.cholesky(P)
    if np.any(P[held] != 0.0):
        raise np.linalg.LinAlgError("a state with zero variance has non-zero covariances")
    free = np.flatnonzero(~held)
    L = np.zeros_like(P)
    L[np.ix_(free, free)] = np.linalg.cholesky(P[np.ix_(free, free)])
    return L


def sigma_points(x: np.ndarray, P: np.ndarray, weights: UnscentedWeights) -> np.ndarray:
    """(2m+1, m): χ_0 = x, χ_i = x + γ L_i, χ_{m+i} = x − γ L_i (module docstring)."""
    spread = weights.scale * covariance_square_root(P).T  # row i: γ L_i
    return np.concatenate([x[None, :], x + spread, x - spread])


def weighted_mean(weights: UnscentedWeights, values: np.ndarray) -> np.ndarray:
    """Σ W_i^m y_i over the rows y_i of ``values`` (2m+1, n), as y_0 + Σ_{i≥1} W_i^m (y_i − y_0)
    (the same, for Σ W_i^m = 1): exact where every y_i is equal, as for a state held with
    zero variance, and without the cancellation of a large negative W_0^m at small α."""
    return values[0] + weights.mean[1:] @ (values[1:] - values[0])


def weighted_covariance(
    weights: np.ndarray, deviations: np.ndarray, others: np.ndarray | None = None
) -> np.ndarray:
    """Σ W_i a_i b_iᵀ over the rows a_i of ``deviations`` and b_i of ``others`` (default the
    same rows)."""
    others = deviations if others is None else others
    return (weights[:, None] * deviations).T @ others


class UnscentedKalmanFilter(Observer):
    """Template UKF; see the module docstring for the cycle and the rules it shares with the
    EKFs. A subclass's ``Settings`` must include :class:`UnscentedSettings`."""

    #: below this forward speed [m/s] the filter holds its estimate (as the EKFs)
    min_speed: float = ExtendedKalmanFilter.min_speed
    #: the compiled model of this class: ``"module:attribute"`` of an
    #: :class:`observers.kernels.unscented.CompiledUnscentedModel` that runs this class's model
    #: functions with the record of :meth:`kernel_parameters`; None: the Python loop. A
    #: subclass that overrides any of :data:`MODEL_ATTRIBUTES` gets None automatically.
    compiled_model: ClassVar[str | None] = None

    def __init_subclass__(cls, **kwargs: object) -> None:
        super().__init_subclass__(**kwargs)
        if "compiled_model" not in vars(cls) and any(
            name in vars(cls) for name in MODEL_ATTRIBUTES
        ):
            cls.compiled_model = None  # the model is written in Python here: the Python loop

    def kernel_parameters(self) -> np.ndarray:
        """The parameter record the compiled model functions read (empty: none)."""
        return np.empty(0)

    def compiled(self) -> Any | None:
        """The compiled model this filter runs with, or None (no ``compiled_model``, or the
        instance carries its own copy of a model method); imported on the first run."""
        if self.compiled_model is None or any(name in vars(self) for name in MODEL_ATTRIBUTES):
            return None
        module, _, attribute = self.compiled_model.partition(":")
        return getattr(importlib.import_module(module), attribute)

    def resume_from(self, end: CycleEnd) -> None:
        """Continue from where a compiled run left the cycle (its last estimate, time, input
        and measured lateral acceleration), so that :meth:`step` goes on from there."""
        self.x, self.P = end.state, end.covariance
        self._previous_time = end.time
        self._last_input = end.last_input
        self._last_lateral_acceleration = end.last_lateral_acceleration

    def _reset_estimate(self) -> None:
        self.x = np.array(self.initial_state(), dtype=float)
        self.P = np.array(self.initial_covariance(), dtype=float)
        self._R = np.array(self.measurement_covariance(), dtype=float)
        s = self.settings
        self.weights = UnscentedWeights(
            self.x.size, s.unscented_alpha, s.unscented_beta, s.unscented_kappa
        )
        self._last_input: tuple[float, float] | None = None
        #: the lateral acceleration of the last updated sample [m/s²] (0 before the first)
        self._last_lateral_acceleration = 0.0
        self._nan_innovation = np.full(len(self.measurement_names), np.nan)
        self._nan_innovation_cov = np.full((len(self.measurement_names),) * 2, np.nan)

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
        self,
        x: np.ndarray,
        steer_angle: float,
        speed: float,
        time_step: float,
        previous_lateral_acceleration: float,
    ) -> tuple[np.ndarray, np.ndarray]:
        """(f(x), Qd(x)) for one state (a sigma point) a step of ``time_step`` seconds on;
        the cycle uses the Qd of the mean. previous_lateral_acceleration: the last measured
        a_y [m/s²] (0 before the first)."""

    @abstractmethod
    def measurement(self, x: np.ndarray, steer_angle: float, speed: float) -> np.ndarray:
        """h(x) at the current sample's steer angle and speed."""

    def projected_mean(self, x: np.ndarray, previous_lateral_acceleration: float) -> np.ndarray:
        """The mean the sigma points of the prediction are drawn around: x mapped onto the
        parameters the model may use (default: x itself)."""
        return x

    def held_states(self, x: np.ndarray, lateral_acceleration: float) -> list[int]:
        """The states this update must not change, at the predicted mean x and the measured
        a_y [m/s²] (default: none)."""
        return []

    # --- the cycle ---------------------------------------------------------------------------
    def _run_compiled(self, signals: np.ndarray) -> ObserverRun | None:
        """The declared compiled model's loop: the same cycle as :meth:`_step`; None (the
        Python loop) when the class has none."""
        model = self.compiled()
        return None if model is None else model.run(self, signals)

    def _step(self, sample: Sample, time_step: float) -> Estimate:
        # self.x and self.P are replaced, never modified in place, so an Estimate can hold them
        if sample.speed < self.min_speed:
            return Estimate(self.x, self.P, self._nan_innovation, self._nan_innovation_cov, False)
        if self._last_input is not None:
            self._predict(*self._last_input, time_step)
        self._last_input = (sample.steer_angle, sample.speed)
        if not (np.isfinite(sample.yaw_rate) and np.isfinite(sample.lateral_acceleration)):
            return Estimate(self.x, self.P, self._nan_innovation, self._nan_innovation_cov, False)
        self._last_lateral_acceleration = sample.lateral_acceleration
        return self._update(sample)

    def _predict(self, steer_angle: float, speed: float, time_step: float) -> None:
        """x⁻, P⁻ from the sigma points of x⁺ (:meth:`projected_mean`), P⁺ (module
        docstring); Qd of the mean (the first sigma point)."""
        w = self.weights
        mean = self.projected_mean(self.x, self._last_lateral_acceleration)
        points = sigma_points(mean, self.P, w)
        propagated = np.empty_like(points)
        for i, point in enumerate(points):
            propagated[i], Qd = self.transition(
                point, steer_angle, speed, time_step, self._last_lateral_acceleration
            )
            if i == 0:
                noise = Qd
        x = weighted_mean(w, propagated)
        P = weighted_covariance(w.covariance, propagated - x) + noise
        self.x, self.P = x, 0.5 * (P + P.T)

    def _update(self, sample: Sample) -> Estimate:
        """The measurement update of the predicted ``self.x``, ``self.P`` (module docstring)."""
        w = self.weights
        points = sigma_points(self.x, self.P, w)
        predicted = np.array(
            [self.measurement(p, sample.steer_angle, sample.speed) for p in points]
        )
        z_mean = weighted_mean(w, predicted)
        z_deviations = predicted - z_mean
        S = weighted_covariance(w.covariance, z_deviations) + self._R
        C = weighted_covariance(w.covariance, points - self.x, z_deviations)
        K = C @ np.linalg.inv(S)
        K[self.held_states(self.x, sample.lateral_acceleration)] = 0.0
        innovation = np.array((sample.yaw_rate, sample.lateral_acceleration)) - z_mean
        self.x = self.x + K @ innovation
        P = self.P - K @ C.T - C @ K.T + K @ S @ K.T
        self.P = 0.5 * (P + P.T)
        return Estimate(self.x, self.P, innovation, S, True)


#: what a subclass must leave alone for the compiled model to be its model: the model methods,
#: the cycle, the reset, and the names of states and measurements (the output layout)
MODEL_ATTRIBUTES = (
    "transition",
    "measurement",
    "held_states",
    "projected_mean",
    "initial_state",
    "initial_covariance",
    "measurement_covariance",
    "kernel_parameters",
    "_step",
    "_predict",
    "_update",
    "_checked_step",
    "_reset_estimate",
    "reset",
    "state_names",
    "measurement_names",
)


class UKFOnEKFModel(UnscentedKalmanFilter):
    """A UKF on the model of one of the EKFs (``ukf``, ``track-ukf``), not a copy of it:
    ``ekf_class`` names the EKF; an instance of it with this filter's settings (whose
    ``Settings`` extend the EKF's) gives the prior, R, the parameter record and h, and the
    subclass gives f and Qd (``transition``) from the same model functions
    (:mod:`observers.kernels`)."""

    #: the EKF whose model this filter runs
    ekf_class: ClassVar[type[ExtendedKalmanFilter]]

    def _reset_estimate(self) -> None:
        #: the model: the EKF with these settings (its noise, prior, record and vehicle)
        self.model = self.ekf_class(self.vehicle, self.settings)
        #: the record as Python floats, for the Python path (as observers.ekf keeps it)
        self._record_values = self.model.kernel_parameters().tolist()
        super()._reset_estimate()

    def kernel_parameters(self) -> np.ndarray:
        """The EKF's record (its module in :mod:`observers.kernels`)."""
        return self.model.kernel_parameters()

    def initial_state(self) -> np.ndarray:
        return self.model.initial_state()

    def initial_covariance(self) -> np.ndarray:
        return self.model.initial_covariance()

    def measurement_covariance(self) -> np.ndarray:
        return self.model.measurement_covariance()

    def measurement(self, x: np.ndarray, steer_angle: float, speed: float) -> np.ndarray:
        """The EKF's h (its Jacobian is not used)."""
        return self.model.measurement(x, steer_angle, speed)[0]
