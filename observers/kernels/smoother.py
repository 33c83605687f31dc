"""The RTS backward pass of :mod:`observers.estimators.rts`, compiled: the same recursion, (RTS)
with
(C1), over plain loops, for the long logs a smoother is run on after a drive (an hour at
100 Hz is 360 000 samples: the numpy loop of :func:`observers.estimators.rts.rts_backward_pass`
spends
about 30 µs a sample in numpy's per-call overhead).

:func:`backward_pass` stops at the first sample it cannot smooth on its own (P̃⁻ not
positive definite: the numpy pass then inverts it in the least-squares sense) or that fails
a check, and returns that sample, so that
:func:`observers.estimators.rts.rts_backward_pass_compiled`
does that sample as the reference does and goes on, or raises the reference's error.
P̃⁻ is solved by Cholesky (it is a covariance: symmetric positive definite wherever the
numpy pass's LU solve succeeds with a meaningful gain).

The matrix products run with the loop over a row's entries innermost: each entry is still
the same sum in the same order (so the results are the same to the bit), but the m sums of a
row are independent and the processor overlaps them, where the loop over the summation index
innermost made every product one chain of dependent additions (about 3x the time).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

#: what :func:`backward_pass` returns with the sample it stopped at
DONE, NOT_POSITIVE_DEFINITE, FAILED = 0, 1, 2


@njit(cache=True)
def _cholesky_solve(A: np.ndarray, B: np.ndarray, L: np.ndarray, X: np.ndarray) -> bool:
    """X = A⁻¹ B for symmetric positive definite A (m, m) and B (m, m), through A = L Lᵀ;
    False if A is not positive definite (nothing else is written then)."""
    m = A.shape[0]
    for j in range(m):
        total = A[j, j]
        for k in range(j):
            total -= L[j, k] * L[j, k]
        if not total > 0.0:
            return False
        L[j, j] = math.sqrt(total)
        for i in range(j + 1, m):
            total = A[i, j]
            for k in range(j):
                total -= L[i, k] * L[j, k]
            L[i, j] = total / L[j, j]
    n = B.shape[1]
    for i in range(m):  # L Y = B, all columns at once (each sum in the same order)
        for c in range(n):
            X[i, c] = B[i, c]
        for k in range(i):
            for c in range(n):
                X[i, c] -= L[i, k] * X[k, c]
        for c in range(n):
            X[i, c] /= L[i, i]
    for i in range(m - 1, -1, -1):  # Lᵀ X = Y
        for k in range(i + 1, m):
            for c in range(n):
                X[i, c] -= L[k, i] * X[k, c]
        for c in range(n):
            X[i, c] /= L[i, i]
    return True


@njit(cache=True)
def backward_pass(
    filtered_states: np.ndarray,
    filtered_covariances: np.ndarray,
    transition_jacobians: np.ndarray,
    predicted_states: np.ndarray,
    predicted_covariances: np.ndarray,
    declined_information: np.ndarray,
    states: np.ndarray,
    covariances: np.ndarray,
    start: int,
    variance_tolerance: float,
) -> tuple[int, int]:
    """(RTS) with (C1) from sample ``start`` down to 0, into ``states`` and ``covariances``
    (which hold the smoothed sample start + 1 on entry); declined_information of size 0:
    none. Returns (DONE, -1), or (code, k) for the sample k it stopped at."""
    m = filtered_states.shape[1]
    P_tilde, FP, gain_t, L = np.empty((m, m)), np.empty((m, m)), np.empty((m, m)), np.empty((m, m))
    difference, correction = np.empty(m), np.empty(m)
    D, GD, GDG = np.empty((m, m)), np.empty((m, m)), np.empty((m, m))
    considered = declined_information.shape[0] > 0
    for k in range(start, -1, -1):
        F = transition_jacobians[k + 1]
        P = filtered_covariances[k]
        for i in range(m):
            for j in range(m):
                P_tilde[i, j] = predicted_covariances[k + 1, i, j]
                if considered:
                    P_tilde[i, j] += declined_information[k + 1, i, j]  # (C1)
                FP[i, j] = 0.0
            for s in range(m):  # the inner loop over j: m independent sums, each in s order
                for j in range(m):
                    FP[i, j] += F[i, s] * P[s, j]
        if not _cholesky_solve(P_tilde, FP, L, gain_t):  # gain_t = (P̃⁻)⁻¹ F P = Gᵀ
            return NOT_POSITIVE_DEFINITE, k
        for i in range(m):
            for j in range(m):
                if not math.isfinite(gain_t[i, j]):
                    return FAILED, k
            difference[i] = states[k + 1, i] - predicted_states[k + 1, i]
        for i in range(m):
            correction[i] = 0.0
        for j in range(m):
            for i in range(m):
                correction[i] += gain_t[j, i] * difference[j]
        for i in range(m):
            states[k, i] = filtered_states[k, i] + correction[i]
            for j in range(m):
                D[i, j] = covariances[k + 1, i, j] - P_tilde[i, j]
        for i in range(m):  # G D
            for j in range(m):
                GD[i, j] = 0.0
            for s in range(m):
                for j in range(m):
                    GD[i, j] += gain_t[s, i] * D[s, j]
        for i in range(m):  # G D Gᵀ
            for j in range(m):
                GDG[i, j] = 0.0
            for s in range(m):
                for j in range(m):
                    GDG[i, j] += GD[i, s] * gain_t[s, j]
        for i in range(m):  # P + G D Gᵀ, symmetrised
            for j in range(i, m):
                mean = 0.5 * ((P[i, j] + GDG[i, j]) + (P[j, i] + GDG[j, i]))
                covariances[k, i, j] = mean
                covariances[k, j, i] = mean
        for i in range(m):
            variance, filtered_variance = covariances[k, i, i], P[i, i]
            grown = not (variance <= filtered_variance * (1.0 + variance_tolerance) + 1e-300)
            if grown or not math.isfinite(states[k, i]):
                return FAILED, k
    return DONE, -1
