"""Rule 3 of :mod:`observers.truth_free.divergence` on an hour of covariances, compiled: a
screen that passes the rows that are clearly covariances, so that the numpy rule runs only
on a block that holds a doubtful row.

A row P_k (m, m) passes the screen when every entry is finite, every variance is ≥ 0, a
state with zero variance has a zero row, and the Cholesky factorisation of
C − m² ε I (C = D^(-1/2) P D^(-1/2), the correlation matrix of rule 3, its held states'
diagonal 1) has every pivot d_j = A_jj − Σ_{k<j} L_jk² above :data:`PIVOT_MARGIN`. LAPACK's
factorisation, which the numpy rule uses, fails exactly when one of its pivots is ≤ 0; its
pivots and these differ by the rounding of the sums (a few ε for a matrix of unit
diagonal), far below the margin, so a row that passes here passes there. Any other row —
a true failure or one too close to call — sends its block to the numpy rule, which decides
it, and the reason it gives, exactly as without the screen.

At 100 Hz an hour is 360 000 covariances: numpy spends about 4 µs a row on them (the
batched factorisation and the masks), this loop well under 0.1 µs.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

#: a pivot of the factorisation of C − m² ε I below this sends its block to the numpy rule
PIVOT_MARGIN = 1e-9


@njit(cache=True)
def first_doubtful_row(covariances: np.ndarray, shift: float, margin: float) -> int:
    """The first row k of ``covariances`` (n, m, m) that does not clearly pass rule 3
    (module docstring), or −1 when every row does. ``shift`` = m² ε, ``margin`` =
    :data:`PIVOT_MARGIN`."""
    n, m = covariances.shape[0], covariances.shape[1]
    scale = np.empty(m)  # 1 / √P_jj (1 for a held state)
    held = np.empty(m, dtype=np.bool_)
    A = np.empty((m, m))
    L = np.zeros((m, m))
    for k in range(n):
        for i in range(m):
            for j in range(m):
                if not math.isfinite(covariances[k, i, j]):
                    return k
        for j in range(m):
            variance = covariances[k, j, j]
            if variance < 0.0:
                return k
            held[j] = variance == 0.0
            if held[j]:
                for i in range(m):
                    if abs(covariances[k, j, i]) > 0.0:
                        return k
                scale[j] = 1.0
            else:
                scale[j] = 1.0 / math.sqrt(variance)  # (rounding: far inside the margin)
        for i in range(m):  # the lower triangle, the one LAPACK's factorisation reads
            for j in range(i):
                A[i, j] = covariances[k, i, j] * scale[i] * scale[j]
            A[i, i] = (1.0 if held[i] else covariances[k, i, i] * scale[i] * scale[i]) - shift
        for j in range(m):
            pivot = A[j, j]
            for i in range(j):
                pivot -= L[j, i] * L[j, i]
            if not margin < pivot < math.inf:  # (NaN fails too)
                return k
            L[j, j] = math.sqrt(pivot)
            for i in range(j + 1, m):
                total = A[i, j]
                for q in range(j):
                    total -= L[i, q] * L[j, q]
                L[i, j] = total / L[j, j]
    return -1
