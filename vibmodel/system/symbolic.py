"""Small dense linear algebra on CasADi ``SX`` matrices, unrolled (the parametric builds' Cholesky factors)."""
from __future__ import annotations

from typing import Any

import numpy as np


def sparse_constant(ca: Any, X: np.ndarray) -> Any:
    """A float matrix as a sparse CasADi constant (structural zeros cost no instruction)."""
    return ca.sparsify(ca.DM(np.asarray(X, dtype=float)))


def cholesky(ca: Any, A: Any, n: int) -> tuple[Any, list]:
    """Unrolled lower Cholesky factor of the symmetric SX ``A`` (n×n) and its pivots (each must be > 0)."""
    L = ca.SX(n, n)
    pivots = []
    for j in range(n):
        d = A[j, j] - sum((L[j, k] * L[j, k] for k in range(j)), ca.SX(0))
        pivots.append(d)
        L[j, j] = ca.sqrt(d)
        for i in range(j + 1, n):
            L[i, j] = (A[i, j] - sum((L[i, k] * L[j, k] for k in range(j)), ca.SX(0))) / L[j, j]
    return L, pivots


def forward(ca: Any, L: Any, Bt: Any, n: int) -> Any:
    """``L⁻¹ Bᵀ`` by forward substitution (L lower triangular SX, n×n)."""
    X = ca.SX(n, Bt.shape[1])
    for i in range(n):
        acc = Bt[i, :]
        for k in range(i):
            acc = acc - L[i, k] * X[k, :]
        X[i, :] = acc / L[i, i]
    return X
