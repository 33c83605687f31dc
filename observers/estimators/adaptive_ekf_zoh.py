"""The paper's adaptive EKF with an exact zero-order-hold discretisation (not the paper's).

``adaptive-ekf`` (:mod:`observers.estimators.adaptive_ekf`) is kept exactly as published. Its Euler
model
lags a continuous-time truth: β_{k+1} = β_k + Δt β̇_k with a rate β̇_k = f3(x_{k−1}, δ_{k−1}) one
sample old, and h2 = u (β̇ + r) uses that old rate. On the sine passing manoeuvre this leaves a
β floor of about 0.1 deg and biases CF low (docs/models/observers.md, a known floor). This observer
uses the
same model equations, measurements, noise settings and prior. It models the truth that
``truthsim`` samples with no lag: at sample k the truth is in state x(t_k), the steer δ_k is
held over [t_k, t_{k+1}), and the accelerometer reads a_y(t_k) = u_k (f3(x(t_k), δ_k) + r(t_k)).

State x = [β, r, CF, CR] (z = [β, r], θ = [CF, CR]). The rates are not states. Here they are
functions of (z, θ, δ): ż = A(θ, u) z + b(θ, u) δ, with A and b the single-track equations
(:func:`observers.model.single_track_derivatives`). Holding β̇, ṙ as states as well would give
two states with one noise channel (the steer). b2 β̇ − b1 ṙ = (b2 A1 − b1 A2) z would then be an
exact constraint, which the EKF linearises. The filter believes that constraint to zero
variance while its estimate meets it only to second order (ΔCF Δβ terms). The 6-state
covariance is then near-singular, and its Mahalanobis distance fails. On step steers (80 km/h,
30 deg, 8 seeds) the 6-d outlier share averaged 0.32, against 0.01 for this 4-state form, with
the same β RMSE and stiffness errors. The benchmark therefore scores β, r, CF, CR of this
observer, and its Mahalanobis distance is 4-dimensional.

Transition from sample k−1 to sample k with that sample's input (δ_{k−1}, u_{k−1}) held, the
base filter's convention (:mod:`observers.ekf`)::

    z_k = z_{k−1} + Ψ ż_{k−1},   ż_{k−1} = A z_{k−1} + b δ_{k−1},   Ψ = ∫_0^Δt e^{Aτ} dτ   (Z1)
    θ_k = θ_{k−1}                                                   (random walk)

(Z1) is the exact solution of the linear model over Δt. The ZOH solution is
e^{AΔt} z + Ψ b δ, and e^{AΔt} = I + Ψ A. As Δt → 0, Ψ → Δt I gives back the paper's Euler row
z_{k+1} = z_k + Δt ż_k, but without the lag. Here Ψ = Δt φ1(A Δt), with A, b at u_{k−1}.

Measurement at sample k with its own input (δ_k, u_k), through
:meth:`~observers.ekf.ExtendedKalmanFilter.measurement`::

    h1 = r_k        h2 = u_k (f3(z_k, θ, δ_k) + r_k)                                    (Z2)
    H  = [[0, 1, 0, 0], [u A31, u (A32 + 1), u A35, u A36]]

with the paper's Appendix entries A31, A32, A35, A36 at (z_k, δ_k) (from
:func:`observers.model.euler_transition`). R is the paper's.

Process noise Qd = Δt Bx Q Bxᵀ, Q = diag(σ_δ², σ_CF², σ_CR²), as in the paper, but Bx's steer
column is the input column of this discrete model, ∂z_k/∂δ_{k−1} = Ψ b, with
b = [CF/(M u), a CF/I] the paper's Bx[3,1], Bx[4,1]. The stiffness columns are the identity.
The truth's per-sample steer noise w_k also enters a_y(t_k), as (CF/M) w_k. That is a variance
of (CF/M)² Δt σ_δ² ≈ (0.044 m/s²)², 0.8 % of σ_acc², and it is correlated with the next
step's process noise. This model neglects it. A variant that carries the applied steer as a
state and models it exactly gave the same β RMSE and consistency to the third digit.

Jacobian F = ∂x_k/∂x_{k−1}: ∂z_k/∂z = I + Ψ A = e^{AΔt}. ∂z_k/∂θ_j comes from complex-step
differentiation of (Z1), Im z_k(θ + i h e_j)/h, with h 1e-20 of θ_j. It is exact to rounding
(no subtractive cancellation), because the model and φ1 below are plain complex-safe
arithmetic. Their branches depend on real parts only.

φ1(Z) = Σ_n Zⁿ/(n+1)! of the 2 × 2 matrix Z = A Δt is closed-form Cayley–Hamilton algebra. No
eigenvalues are computed, so repeated or complex eigenvalues need no special case. Write
Z = m I + K with m = tr Z / 2; then K² = q I with q = m² − det Z. So every power series in Z is
α I + γ K, and products reduce to (α1 α2 + q γ1 γ2, α1 γ2 + α2 γ1). The Taylor series is
summed by Horner's rule after scaling Z by 2^−s so that ‖Z‖∞ ≤ 1/4. Its order N ≤ 12 is the
smallest whose truncation bound ‖Z‖^{N+1}/(N+2)! is below 2^−56. The scaling is undone by s
steps of φ1(2Y) = (I + e^Y) φ1(Y)/2, e^{2Y} = (e^Y)², with e^Y = I + Y φ1(Y). At 80 km/h
‖AΔt‖∞ ≈ 0.09, so s = 0 and N = 9.

Settings: those of ``adaptive-ekf``
(:class:`~observers.estimators.adaptive_ekf.AdaptiveEKFSettings`), so
a suite can swap the two observers. The β̇, ṙ entries of ``initial_std`` are unused here.
Low speed and the first sample: as for every EKF here (:mod:`observers.ekf`).
"""

from __future__ import annotations

import numpy as np

from observers.ekf import ExtendedKalmanFilter
from observers.estimators.adaptive_ekf import AdaptiveEKFSettings
from observers.kernels.single_track import vehicle_record, zoh_measurement, zoh_transition
from observers.model import sensor_noise_covariance, stiffness_prior
from truthsim.core import signal_names


class AdaptiveEKFZOH(ExtendedKalmanFilter):
    """Sideslip, yaw rate and axle cornering stiffness with an exact ZOH model (module
    docstring): the paper's filter without the Euler lag."""

    name = "adaptive-ekf-zoh"
    description = "adaptive EKF with an exact zero-order-hold discretisation (not the paper's)"
    state_names = (
        signal_names.SIDESLIP,
        signal_names.YAW_RATE,
        signal_names.CORNERING_STIFFNESS_FRONT,
        signal_names.CORNERING_STIFFNESS_REAR,
    )
    Settings = AdaptiveEKFSettings
    compiled_model = "observers.kernels.compiled:ADAPTIVE_EKF_ZOH"

    def initial_state(self) -> np.ndarray:
        """β, r = 0; CF, CR at ``initial_stiffness_fraction`` of nominal."""
        return np.concatenate([np.zeros(2), stiffness_prior(self.vehicle, self.settings)[0]])

    def initial_covariance(self) -> np.ndarray:
        kinematic = np.radians(np.asarray(self.settings.initial_std[:2], dtype=float))  # β, r
        return np.diag(
            np.concatenate([kinematic, stiffness_prior(self.vehicle, self.settings)[1]]) ** 2
        )

    def measurement_covariance(self) -> np.ndarray:
        s = self.settings
        return sensor_noise_covariance(s.gyro_noise_std_deg_s, s.accelerometer_noise_std)

    def kernel_parameters(self) -> np.ndarray:
        """The record of :mod:`observers.kernels.single_track`: the vehicle, σ_δ², σ_CF²."""
        s = self.settings
        record = vehicle_record(self.vehicle, s.steer_noise_std_deg)
        return np.array(record + [s.stiffness_noise_std**2])

    def transition(
        self, x: np.ndarray, steer_angle: float, speed: float, time_step: float
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(Z1) over Δt with (steer_angle, speed) held, its Jacobian and Qd (module docstring;
        :func:`observers.kernels.single_track.zoh_transition`)."""
        return self._model_transition(zoh_transition, x, steer_angle, speed, time_step)

    def measurement(
        self, x: np.ndarray, steer_angle: float, speed: float
    ) -> tuple[np.ndarray, np.ndarray]:
        """(Z2): h = [r, u (f3(z, θ, δ_k) + r)] and H with the paper's A31, A32, A35, A36."""
        return self._model_measurement(zoh_measurement, x, steer_angle, speed)
