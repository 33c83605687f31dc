"""The exact zero-order-hold step of the linear single-track model (docs/models/observers.md
equations) and
the φ1 function it needs, for ``adaptive-ekf-zoh`` (:mod:`observers.estimators.adaptive_ekf_zoh`,
whose
module docstring derives them: (Z1), φ1 by Cayley–Hamilton algebra, complex steps).

Plain, complex-step-safe arithmetic on floats, so the compiled kernels
(:mod:`observers.kernels.compiled`) use the same functions as the Python filter.
"""

from __future__ import annotations

import math

from observers.model import SingleTrackParameters, single_track_derivatives

#: the ‖Z‖∞ the matrix is scaled down to, and the longest φ1 series needed there
_SCALED_NORM = 0.25
_SERIES_ORDER = 12
#: series order N -> largest ‖Z‖∞ whose truncation bound ‖Z‖^{N+1}/(N+2)! stays below 2^−56
_ORDER_LIMITS = tuple(
    (n, (math.factorial(n + 2) * 2.0**-56) ** (1.0 / (n + 1))) for n in range(1, _SERIES_ORDER)
)
#: complex step, relative to the parameter it perturbs
COMPLEX_STEP = 1e-20


def phi1_2x2(
    z11: complex, z12: complex, z21: complex, z22: complex
) -> tuple[complex, complex, complex, complex]:
    """φ1(Z) = Σ_{n≥0} Zⁿ/(n+1)! = ∫_0^1 e^{Z s} ds of a 2 × 2 matrix, entries row by row.

    Works with real or complex entries (complex-step safe). The method is in the module
    docstring.
    """
    m = 0.5 * (z11 + z22)
    k = 0.5 * (z11 - z22)  # K = Z − m I = [[k, z12], [z21, −k]], K² = q I
    q = k * k + z12 * z21
    norm = max(abs(z11.real) + abs(z12.real), abs(z21.real) + abs(z22.real))
    squarings = 0
    if norm > _SCALED_NORM:
        squarings = math.ceil(math.log2(norm / _SCALED_NORM))
    scale = 0.5**squarings
    order = _SERIES_ORDER
    for n, limit in _ORDER_LIMITS:
        if norm * scale <= limit:
            order = n
            break
    ms, cs = m * scale, scale  # Z 2^−s = ms I + cs K
    a, c = 1.0, 0.0  # Horner: T = I + Z T / (n + 1), n = N … 1
    for n in range(order + 1, 1, -1):
        a, c = 1.0 + (ms * a + q * cs * c) / n, (ms * c + cs * a) / n
    if squarings:
        ea, ec = 1.0 + ms * a + q * cs * c, ms * c + cs * a  # e^Y = I + Y φ1(Y)
        for _ in range(squarings):
            a, c = 0.5 * ((1.0 + ea) * a + q * ec * c), 0.5 * ((1.0 + ea) * c + ec * a)
            ea, ec = ea * ea + q * ec * ec, 2.0 * ea * ec
    return a + c * k, c * z12, c * z21, a - c * k


def system_matrix(
    cornering_stiffness_front: complex,
    cornering_stiffness_rear: complex,
    speed: float,
    vehicle: SingleTrackParameters,
) -> tuple[complex, complex, complex, complex]:
    """A of ż = A z + b δ, z = [β, r], entries row by row. Read off the one home of the
    equations (:func:`~observers.model.single_track_derivatives`), which is linear in (β, r, δ),
    at unit vectors. Complex stiffness is allowed (complex step)."""
    cf, cr = cornering_stiffness_front, cornering_stiffness_rear
    a11, a21 = single_track_derivatives(1.0, 0.0, 0.0, speed, cf, cr, vehicle)
    a12, a22 = single_track_derivatives(0.0, 1.0, 0.0, speed, cf, cr, vehicle)
    return a11, a12, a21, a22


def zoh_step(
    sideslip: float,
    yaw_rate: float,
    cornering_stiffness_front: complex,
    cornering_stiffness_rear: complex,
    steer_angle: float,
    speed: float,
    time_step: float,
    vehicle: SingleTrackParameters,
) -> tuple[tuple[complex, complex], tuple[complex, ...], tuple[complex, ...]]:
    """(Z1): ((β, r) after Δt with δ, u held, Ψ, A), matrices row by row. Complex-step safe."""
    cf, cr, dt = cornering_stiffness_front, cornering_stiffness_rear, time_step
    a = system_matrix(cf, cr, speed, vehicle)
    beta_dot, r_dot = single_track_derivatives(
        sideslip, yaw_rate, steer_angle, speed, cf, cr, vehicle
    )
    phi11, phi12, phi21, phi22 = phi1_2x2(a[0] * dt, a[1] * dt, a[2] * dt, a[3] * dt)
    p11, p12, p21, p22 = phi11 * dt, phi12 * dt, phi21 * dt, phi22 * dt  # Ψ = Δt φ1(A Δt)
    sideslip_next = sideslip + p11 * beta_dot + p12 * r_dot
    yaw_rate_next = yaw_rate + p21 * beta_dot + p22 * r_dot
    return (sideslip_next, yaw_rate_next), (p11, p12, p21, p22), a
