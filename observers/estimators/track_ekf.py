"""An EKF for real driving at the limit (not the paper's): saturating axle forces, a friction
state, sensor offsets and excitation-gated stiffness adaptation (docs/results/real-log.md).

Why: on the real track log (docs/results/real-log.md) the paper's adaptive EKF loses to a fixed one,
because
its linear-tyre random walk pulls CF, CR down wherever the tyres saturate and wanders on
straights. This observer changes the model structure as a vehicle-dynamics engineer would:

1. **Saturating axle curves with a friction state.** Each axle's lateral force has the axle
   cornering stiffness C as its slope at zero slip and μ Fz as its limit, so saturation is
   explained by μ instead of by a falling C. With s_i = C_i α_i / (μ Fz_i), i = F, R::

       Fy_i = −C_i α_i / √(1 + s_i²)          (algebraic curve, the default)            (T1b)
       Fy_i = −μ Fz_i tanh(s_i)               (tanh curve, ``tyre_model = "tanh"``)      (T1)

   Fz_i are the static axle loads (FzF = M g b/L, FzR = M g a/L). For small slip both give
   Fy = −C α, the paper's linear axle. The algebraic curve bends earlier and approaches the
   limit more slowly, as a real axle does (load transfer, the tyres' load sensitivity); it
   ranked first on the data the settings were chosen on (README). μ is the curves' asymptote,
   one value for both axles (a front and a rear μ did worse).
2. **a_y from the axle forces, no rates as states.** State x = [β, r, CF, CR, μ, b_ay, δ0]
   (indices 0..6): sideslip [rad], yaw rate [rad/s], front and rear axle cornering stiffness
   [N/rad], friction coefficient [-], accelerometer offset b_ay [m/s²], steer-angle offset
   δ0 [rad] (what the steer channel reads with the wheels straight). With the slip angles
   αF = β + a r/u − (δ − δ0), αR = β − b r/u (docs/models/observers.md) the continuous model is::

       β̇ = (FyF + FyR)/(M u) − r          ṙ = (a FyF − b FyR)/I                         (T2)

   and the measurements at sample k, with that sample's own steer angle and speed::

       h1 = r        h2 = (FyF + FyR)/M + b_ay                                           (T3)

   (T3) is what a body-fixed accelerometer at the CG reads: the specific force, i.e. the
   tyre forces over the mass, plus its mounting/bank offset. With a roll gradient κ
   [rad per g] (``roll_gradient_deg_per_g``, default 0) the body rolls by κ a_y/g and the
   sensor also reads g sin(κ a_y/g) ≈ κ a_y, so h2 = (1 + κ)(FyF + FyR)/M + b_ay. The
   paper's h2 = u (β̇ + r) with β̇ a lagged state (docs/models/observers.md, a known floor) is
   avoided.
3. **Discretisation.** (T2) is stepped from sample k−1 to k with the input of sample k−1
   held, by explicit Euler on the continuous model: x_k = x_{k−1} + Δt f(x_{k−1}). With the
   rates not states, its error is O(Δt²) per step (a few thousandths of a degree per step
   at 100 Hz), not the one-sample lag of the paper's form: on the real log, four Euler
   substeps per sample change the β RMSE by 0.004 deg. The Jacobian F = I + Δt ∂f/∂x is
   exact (see :meth:`TrackEKF.transition`; tested by finite differences).
4. **Excitation gating (Schmidt-style).** CF, CR are adapted only while the measured |a_y|
   lies in ``stiffness_excitation_band`` (default from 1 m/s², no upper limit: 100 m/s²).
   Below it their random walk is off *and* their gain rows are zero, so their estimate and σ
   are held (a straight teaches nothing about stiffness, docs/models/observers.md). No upper limit
   is needed
   because μ, not a falling C, explains saturation; a 1–5 m/s² band was worse on the data the
   settings were chosen on (README). μ is adapted while |a_y| > ``friction_excitation_fraction``
   · μ g (default 0: always; its Jacobian column vanishes at small slip anyway). The Joseph
   update is exact for such a suboptimal gain.
5. **Friction floor.** The tyres have just produced |a_y|; the prediction projects μ onto
   μ ≥ ``friction_margin`` · |a_y|/g (and ≥ ``friction_coefficient_floor``), so the limit can
   never sit below what was measured. CF, CR are projected onto ≥ ``stiffness_floor_fraction``
   of nominal. The covariance uses the unprojected identity rows (as in ``dugoff-ekf``).

Process noise (continuous, integrated over Δt): an axle-force disturbance of σ_F per axle
[N/√s] entering β̇ and ṙ through (T2), the random walks of CF, CR (σ_C, gated), μ (σ_μ,
gated), b_ay (σ_b) and δ0 (σ_δ0). R = diag(σ_gyro², σ_acc²) as in the paper.

The ``tyre_model``, ``roll_gradient_deg_per_g`` and ``estimate_*`` settings switch single
ingredients, for the ablation in the README; the defaults are the full observer. Settings
were chosen on the first half of the real log (README, "An observer for real driving").

Low speed and the first sample: as for every EKF here (:mod:`observers.ekf`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from observers.base import Estimate, ObserverSettingsError, Sample, check_setting_bounds, setting
from observers.ekf import CycleEnd, ExtendedKalmanFilter
from observers.kernels import track
from observers.kernels.single_track import vehicle_record
from observers.kernels.track import (  # noqa: F401 - the state indices and curves, re-exported
    GRAVITY,
    TrackState,
    algebraic_axle_force,
    linear_axle_force,
    tanh_axle_force,
)
from observers.model import (
    ACCELEROMETER_NOISE_BOUNDS,
    FRICTION_BOUNDS,
    FRICTION_FLOOR_BOUNDS,
    FRICTION_NOISE_BOUNDS,
    GYRO_NOISE_BOUNDS,
    KINEMATIC_PRIOR_BOUNDS,
    STIFFNESS_FLOOR_BOUNDS,
    STIFFNESS_FRACTION_BOUNDS,
    STIFFNESS_NOISE_BOUNDS,
    STIFFNESS_STD_FRACTION_BOUNDS,
    sensor_noise_covariance,
    stiffness_prior,
)
from truthsim.core import signal_names

ACCELEROMETER_OFFSET = signal_names.ACCELEROMETER_OFFSET
STEER_OFFSET = signal_names.STEER_OFFSET
TYRE_MODELS = ("algebraic", "tanh", "linear")


#: the switches
BOOLEAN = ("estimate_accelerometer_offset", "estimate_steer_offset")


@dataclass(frozen=True)
class TrackEKFSettings:
    """Settings of ``track-ekf`` (module docstring for the model).

    initial_stiffness_fraction: CF0, CR0 as a fraction of the vehicle's nominal stiffness;
    initial_stiffness_std_fraction: their prior σ, same fraction;
    initial_friction_coefficient μ0 [-] and initial_friction_std its prior σ [-];
    axle_force_noise_std σ_F [N/√s] per axle; stiffness_noise_std σ_C [N/rad/√s];
    friction_noise_std σ_μ [1/√s]; accelerometer_offset_noise_std σ_b [m/s²/√s];
    steer_offset_noise_std_deg σ_δ0 [deg/√s];
    initial_accelerometer_offset_std [m/s²] and initial_steer_offset_std_deg [deg]: prior σ
    (prior means 0);
    stiffness_excitation_band: (low, high) |a_y| [m/s²] inside which CF, CR adapt;
    friction_excitation_fraction: μ adapts while |a_y| > this · μ g;
    friction_margin: μ ≥ this · |a_y|/g; friction_coefficient_floor, stiffness_floor_fraction:
    positivity guards; gyro_noise_std_deg_s σ_gyro; accelerometer_noise_std σ_acc [m/s²];
    initial_std: prior σ of (β [deg], r [deg/s]);
    tyre_model: "algebraic" (T1b), "tanh" (T1) or "linear" (Fy = −C α, μ unused and held);
    roll_gradient_deg_per_g: body roll per g of lateral acceleration in (T3) [deg/g], ≥ 0;
    estimate_accelerometer_offset, estimate_steer_offset: carry those states (False: held at 0).

    Each number's accepted range is declared with it (:func:`observers.base.setting`; the
    shared ones with their reasons in :mod:`observers.model`): an axle-force disturbance up to
    1e5 N/√s (about an axle's load per √s), offsets' random walks up to 10 m/s²/√s and
    10 deg/√s, their priors up to 10 m/s² and 30 deg, the excitation band within
    [0, 1000] m/s² (from 0: always adapting), a roll gradient up to 30 deg/g.
    """

    initial_stiffness_fraction: float = setting(1.0, *STIFFNESS_FRACTION_BOUNDS)
    initial_stiffness_std_fraction: float = setting(
        0.3, *STIFFNESS_STD_FRACTION_BOUNDS, tune=(0.01, 1.0), scale="log"
    )
    initial_friction_coefficient: float = setting(1.5, *FRICTION_BOUNDS)
    initial_friction_std: float = setting(
        0.3, *FRICTION_FLOOR_BOUNDS, tune=(0.01, 1.0), scale="log"
    )
    axle_force_noise_std: float = setting(
        10.0, 1e-3, 1e5, "N/sqrt(s)", tune=(0.1, 1e4), scale="log"
    )
    stiffness_noise_std: float = setting(
        2000.0, *STIFFNESS_NOISE_BOUNDS, tune=(1.0, 1e5), scale="log"
    )
    friction_noise_std: float = setting(0.01, *FRICTION_NOISE_BOUNDS, tune=(1e-4, 1.0), scale="log")
    accelerometer_offset_noise_std: float = setting(
        0.002, 1e-6, 10.0, "m/s^2/sqrt(s)", tune=(1e-5, 0.1), scale="log"
    )
    steer_offset_noise_std_deg: float = setting(
        0.006, 1e-6, 10.0, "deg/sqrt(s)", tune=(1e-5, 0.1), scale="log"
    )
    initial_accelerometer_offset_std: float = setting(
        0.5, 1e-4, 10.0, "m/s^2", tune=(0.01, 2.0), scale="log"
    )
    initial_steer_offset_std_deg: float = setting(
        0.5, 1e-4, 30.0, "deg", tune=(0.01, 3.0), scale="log"
    )
    stiffness_excitation_band: tuple[float, float] = setting((1.0, 100.0), 0.0, 1e3, "m/s^2")
    friction_excitation_fraction: float = setting(0.0, 0.0, 10.0)
    friction_margin: float = setting(1.05, 1e-3, 10.0)
    friction_coefficient_floor: float = setting(0.3, *FRICTION_FLOOR_BOUNDS)
    stiffness_floor_fraction: float = setting(0.2, *STIFFNESS_FLOOR_BOUNDS)
    gyro_noise_std_deg_s: float = setting(1.0, *GYRO_NOISE_BOUNDS, tune=(0.01, 10.0), scale="log")
    accelerometer_noise_std: float = setting(
        0.5, *ACCELEROMETER_NOISE_BOUNDS, tune=(0.01, 5.0), scale="log"
    )
    initial_std: tuple[float, float] = setting((1.0, 1.0), *KINEMATIC_PRIOR_BOUNDS)
    tyre_model: str = "algebraic"
    roll_gradient_deg_per_g: float = setting(0.0, 0.0, 30.0, "deg/g")
    estimate_accelerometer_offset: bool = True
    estimate_steer_offset: bool = True

    def __post_init__(self) -> None:
        owner = "track-ekf"
        for name in BOOLEAN:
            if not isinstance(getattr(self, name), bool):
                _refuse(owner, f"{name} = {getattr(self, name)!r}: expected true or false")
        check_setting_bounds(self, owner)
        low, high = self.stiffness_excitation_band
        if not low < high:
            _refuse(
                owner,
                f"stiffness_excitation_band = {self.stiffness_excitation_band!r}: "
                "expected (low, high) with low < high [m/s^2]",
            )
        if self.tyre_model not in TYRE_MODELS:
            _refuse(owner, f"tyre_model = {self.tyre_model!r}: expected one of {TYRE_MODELS}")
        if not self.friction_coefficient_floor < self.initial_friction_coefficient:
            _refuse(
                owner,
                f"friction_coefficient_floor = {self.friction_coefficient_floor!r}: must be "
                f"below initial_friction_coefficient = {self.initial_friction_coefficient!r}",
            )
        if not self.stiffness_floor_fraction < self.initial_stiffness_fraction:
            _refuse(
                owner,
                f"stiffness_floor_fraction = {self.stiffness_floor_fraction!r}: must be below "
                f"initial_stiffness_fraction = {self.initial_stiffness_fraction!r}",
            )


def _refuse(owner: str, detail: str) -> None:
    raise ObserverSettingsError(f"{owner}: {detail}", detail)


#: tyre_model setting -> axle force function
AXLE_FORCES = {
    "algebraic": algebraic_axle_force,
    "tanh": tanh_axle_force,
    "linear": linear_axle_force,
}


class TrackEKF(ExtendedKalmanFilter):
    """Sideslip, yaw rate, axle stiffness, friction and sensor offsets for real driving at the
    limit (module docstring)."""

    name = "track-ekf"
    description = (
        "EKF for real driving (not the paper's): saturating axle curves with μ, a_y and steer "
        "offsets, stiffness held on straights"
    )
    state_names = (
        signal_names.SIDESLIP,
        signal_names.YAW_RATE,
        signal_names.CORNERING_STIFFNESS_FRONT,
        signal_names.CORNERING_STIFFNESS_REAR,
        signal_names.FRICTION_COEFFICIENT,
        ACCELEROMETER_OFFSET,
        STEER_OFFSET,
    )
    Settings = TrackEKFSettings

    compiled_model = "observers.kernels.compiled:TRACK_EKF"

    def _reset_estimate(self) -> None:
        v, s = self.vehicle, self.settings
        weight = v.mass * GRAVITY
        #: static axle loads [N]: front M g b/L, rear M g a/L
        self.axle_loads = (
            weight * v.cg_to_rear_axle / v.wheelbase,
            weight * v.cg_to_front_axle / v.wheelbase,
        )
        self.stiffness_floors = (
            s.stiffness_floor_fraction * v.cornering_stiffness_front,
            s.stiffness_floor_fraction * v.cornering_stiffness_rear,
        )
        #: κ of (T3): roll angle per g of lateral acceleration [rad/g]
        self.roll_gain = math.radians(s.roll_gradient_deg_per_g)
        self._last_lateral_acceleration = 0.0
        super()._reset_estimate()

    def kernel_parameters(self) -> np.ndarray:
        """The record of :mod:`observers.kernels.track` (its layout: the vehicle, the noise
        variances, axle loads, floors, gating limits, κ and the axle curve's code)."""
        s = self.settings
        record = vehicle_record(self.vehicle, 0.0)[:4]
        low, high = s.stiffness_excitation_band
        record += [
            s.axle_force_noise_std**2,
            s.stiffness_noise_std**2,
            s.friction_noise_std**2,
            s.accelerometer_offset_noise_std**2 if s.estimate_accelerometer_offset else 0.0,
            math.radians(s.steer_offset_noise_std_deg) ** 2 if s.estimate_steer_offset else 0.0,
            *self.axle_loads,
            *self.stiffness_floors,
            s.friction_coefficient_floor,
            s.friction_margin,
            low,
            high,
            s.friction_excitation_fraction,
            self.roll_gain,
            track.TYRE_MODEL_CODES[s.tyre_model],
        ]
        return np.array(record)

    def resume_from(self, end: CycleEnd) -> None:
        """As the EKF's, and the gating's last measured lateral acceleration."""
        super().resume_from(end)
        self._last_lateral_acceleration = end.last_lateral_acceleration

    # --- the model ---------------------------------------------------------------------------
    def initial_state(self) -> np.ndarray:
        """β, r = 0; CF, CR at ``initial_stiffness_fraction`` of nominal; μ0; offsets 0."""
        stiffness = stiffness_prior(self.vehicle, self.settings)[0]
        return np.array(
            [0.0, 0.0, *stiffness, self.settings.initial_friction_coefficient, 0.0, 0.0]
        )

    def initial_covariance(self) -> np.ndarray:
        s = self.settings
        kinematic = np.radians(np.asarray(s.initial_std, dtype=float))
        stiffness = stiffness_prior(self.vehicle, s)[1]
        spread = np.array(
            [
                *kinematic,
                *stiffness,
                s.initial_friction_std if s.tyre_model != "linear" else 0.0,
                s.initial_accelerometer_offset_std if s.estimate_accelerometer_offset else 0.0,
                math.radians(s.initial_steer_offset_std_deg) if s.estimate_steer_offset else 0.0,
            ]
        )
        return np.diag(spread**2)

    def measurement_covariance(self) -> np.ndarray:
        s = self.settings
        return sensor_noise_covariance(s.gyro_noise_std_deg_s, s.accelerometer_noise_std)

    def _projected(self, x: np.ndarray, lateral_acceleration: float) -> np.ndarray:
        """The parameters the model may use (module docstring, 5): CF, CR above their floors,
        μ above the floor and above ``friction_margin`` |a_y|/g
        (:func:`observers.kernels.track.track_ekf_project`)."""
        projected = np.empty(x.size)
        track.track_ekf_project(x.tolist(), lateral_acceleration, self._record_values, projected)
        return projected

    def transition(
        self, x: np.ndarray, steer_angle: float, speed: float, time_step: float
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Euler step of (T2) over Δt, its exact Jacobian F = I + Δt ∂f/∂x, and Qd for the
        axle-force disturbance and the ungated random walks (b_ay, δ0); the gated ones are
        added by :meth:`_step`. With Fα_i, FC_i, Fμ_i the partials of the axle curve
        (:data:`AXLE_FORCES`) and ∂αF/∂(β, r, δ0) = (1, a/u, 1), ∂αR/∂(β, r) = (1, −b/u)::

            ∂β̇/∂β = (FαF + FαR)/(M u)            ∂ṙ/∂β = (a FαF − b FαR)/I
            ∂β̇/∂r = (a FαF − b FαR)/(M u²) − 1   ∂ṙ/∂r = (a² FαF + b² FαR)/(I u)
            ∂β̇/∂CF = FCF/(M u), ∂β̇/∂CR = FCR/(M u)   ∂ṙ/∂CF = a FCF/I, ∂ṙ/∂CR = −b FCR/I
            ∂β̇/∂μ = (FμF + FμR)/(M u)            ∂ṙ/∂μ = (a FμF − b FμR)/I
            ∂β̇/∂δ0 = FαF/(M u)                    ∂ṙ/∂δ0 = a FαF/I
        """
        return self._model_transition(track.track_ekf_euler_step, x, steer_angle, speed, time_step)

    def measurement(
        self, x: np.ndarray, steer_angle: float, speed: float
    ) -> tuple[np.ndarray, np.ndarray]:
        """(T3): h = [r, (FyF + FyR)/M + b_ay] and its Jacobian H
        (:func:`observers.kernels.track.track_ekf_measurement`)."""
        return self._model_measurement(track.track_ekf_measurement, x, steer_angle, speed)

    def prediction(
        self,
        x: np.ndarray,
        steer_angle: float,
        speed: float,
        time_step: float,
        previous_lateral_acceleration: float,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The whole prediction the cycle makes (:meth:`_step`): x projected at the last
        measured a_y [m/s²], the Euler step, and Qd with the gated random walks
        (:func:`observers.kernels.track.track_ekf_transition`, as the compiled loop runs it)."""
        return self._model_transition(
            track.track_ekf_transition, x, steer_angle, speed, time_step,
            previous_lateral_acceleration,
        )  # fmt: skip

    # --- excitation gating -------------------------------------------------------------------
    def stiffness_excited(self, lateral_acceleration: float) -> bool:
        """CF, CR adapt at this measured |a_y| [m/s²] (``stiffness_excitation_band``)."""
        return track.stiffness_excited(lateral_acceleration, self._record_values)

    def friction_excited(self, lateral_acceleration: float, friction_coefficient: float) -> bool:
        """μ adapts at this measured |a_y| [m/s²] (``friction_excitation_fraction``; saturating
        curves only)."""
        return track.friction_excited(
            lateral_acceleration, friction_coefficient, self._record_values
        )

    def _step(self, sample: Sample, time_step: float) -> Estimate:
        """The EKF cycle of :mod:`observers.ekf` with the projection and the gating of the
        module docstring (4, 5); records the prediction when smoothing
        (:mod:`observers.estimators.rts`)."""
        if sample.speed < self.min_speed:
            self._record_prediction(self._identity, self.x, self.P)
            return Estimate(self.x, self.P, self._nan_innovation, self._nan_innovation_cov, False)
        if self._last_input is not None:
            steer_angle, speed = self._last_input
            previous_acceleration = self._last_lateral_acceleration
            x = self._projected(self.x, previous_acceleration)
            x, F, Qd = self.transition(x, steer_angle, speed, time_step)
            track.track_ekf_gate_process_noise(
                x.tolist(), previous_acceleration, time_step, self._record_values, Qd
            )
            self.x = x
            self.P = F @ self.P @ F.T + Qd
            self._record_prediction(F, self.x, self.P)
        else:
            self._record_prediction(self._identity, self.x, self.P)
        self._last_input = (sample.steer_angle, sample.speed)
        if not (math.isfinite(sample.yaw_rate) and math.isfinite(sample.lateral_acceleration)):
            # no measurement (observers.ekf): the prediction only; the gating keeps the last a_y
            return Estimate(self.x, self.P, self._nan_innovation, self._nan_innovation_cov, False)
        self._last_lateral_acceleration = sample.lateral_acceleration
        held = []  # Schmidt: held with their σ while not excited
        if not self.stiffness_excited(sample.lateral_acceleration):
            held += [TrackState.STIFFNESS_FRONT, TrackState.STIFFNESS_REAR]
        if not self.friction_excited(sample.lateral_acceleration, self.x[TrackState.FRICTION]):
            held.append(TrackState.FRICTION)
        return self._update(sample, held)
