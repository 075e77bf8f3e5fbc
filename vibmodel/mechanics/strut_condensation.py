r"""Static condensation of a strut assembly's massless directions (:mod:`vibmodel.mechanics.struts`).

Coordinates that carry no mass follow the others statically (exact: they have no inertia). This
module splits the coordinates into those that carry mass and those that carry none, condenses the
latter, and finds the zero-energy motions that are left (mechanisms, a leg spinning about its axis).
"""
from __future__ import annotations

from typing import Any

import numpy as np

from ..errors import InputError

#: relative size below which a mass or stiffness eigenvalue of a scaled block counts as zero
NULL_RTOL = 1e-11
#: eigenvalues of a diagonally scaled stiffness below this fraction of the largest are zero energy
ZERO_RTOL = 1e-12


def massive_split(M: np.ndarray, p_dof: int) -> tuple[np.ndarray, np.ndarray]:
    """``(B, Z)``: a basis of the platform coordinates and the internal directions that carry mass, and
    one of the internal directions that carry none (``M Z = 0``), together spanning every coordinate."""
    n = M.shape[0]
    d = np.diag(M)
    idx = np.flatnonzero(d[p_dof:] > 0.0) + p_dof
    none = np.setdiff1d(np.arange(p_dof, n), idx)
    B = np.zeros((n, p_dof))
    B[np.arange(p_dof), np.arange(p_dof)] = 1.0
    Z = np.zeros((n, len(none)))
    Z[none, np.arange(len(none))] = 1.0
    if idx.size == 0:
        return B, Z
    w = 1.0 / np.sqrt(d[idx])
    Mh = M[np.ix_(idx, idx)] * w[:, None] * w[None, :]
    if clearly_definite(Mh):                       # the usual case: the coordinates themselves
        Bm = np.zeros((n, idx.size))
        Bm[idx, np.arange(idx.size)] = 1.0
        return np.hstack([B, Bm]), Z
    lam, V = np.linalg.eigh(Mh)
    heavy = lam > NULL_RTOL * lam[-1]
    Bm, Zm = np.zeros((n, int(heavy.sum()))), np.zeros((n, int((~heavy).sum())))
    Bm[idx] = V[:, heavy] * w[:, None]
    Zm[idx] = V[:, ~heavy] * w[:, None]
    return np.hstack([B, Bm]), np.hstack([Z, Zm])


def static_response(q: Any, B: np.ndarray, Z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(T, Z Kzz⁺ Zᵀ)``: the map of the kept coordinates onto all of them, the massless directions
    following statically (zero-energy ones, which strain nothing, dropped), and those directions' own
    compliance (the feedthrough of forces on them)."""
    n = q.K.shape[0]
    if not Z.shape[1]:
        return B, np.zeros((n, n))
    if np.any(Z.T @ q.C @ Z) or np.any(Z.T @ q.C @ B):
        raise InputError("damping", "a joint damper acts on a coordinate without mass (massless bars on both "
                                    "sides): give the bars' material a density, or use a damping ratio")
    Kzz = Z.T @ q.K @ Z
    lam, V = np.linalg.eigh(0.5 * (Kzz + Kzz.T))
    pos = lam > NULL_RTOL * max(1.0, float(np.abs(lam).max()) if lam.size else 1.0)
    Kzz_pinv = (V[:, pos] / lam[pos]) @ V[:, pos].T
    return B - Z @ (Kzz_pinv @ (Z.T @ q.K @ B)), Z @ Kzz_pinv @ Z.T


def free_motions(Gz: np.ndarray, U: np.ndarray) -> np.ndarray:
    r"""Basis (6, k) of the platform motions ``Δ = U w`` that strain nothing: ``Gzᵀ w = 0`` for some ``w``
    (the strains of every element and spring vanish), decided on the uncondensed strains with each
    coordinate and each strain normalised (rank tolerance 1e-9, as the chains' own span test)."""
    A = Gz.T
    cn = np.linalg.norm(A, axis=0)
    cn = np.where(cn > 0, cn, 1.0)
    A = A / cn[None, :]
    rn = np.linalg.norm(A, axis=1)
    A = A[rn > 0] / rn[rn > 0][:, None]
    if A.shape[0] == 0:
        null = np.eye(Gz.shape[0])
    else:
        _, sv, Vt = np.linalg.svd(A)
        r = int(np.sum(sv > 1e-9 * sv[0]))
        null = Vt[r:].T
    if null.shape[1] == 0:
        return np.zeros((6, 0))
    # the platform part of each (unit, scaled) null vector: O(1) for a mechanism, rounding for a joint
    # motion that leaves the platform at rest (a leg's spin)
    u, sm, _ = np.linalg.svd((U / cn[None, :]) @ null, full_matrices=False)
    return u[:, sm > 1e-9]


def internal_zeros(K: np.ndarray, p_dof: int, owner: list) -> int:
    """Motions of the chains' internal coordinates, the platform held, that strain nothing (a leg
    spinning about its own axis): the null spaces of each chain's internal stiffness block."""
    count = 0
    for ci in sorted(set(owner[p_dof:])):
        idx = [k for k in range(p_dof, len(owner)) if owner[k] == ci]
        block = K[np.ix_(idx, idx)]
        d = np.sqrt(np.clip(np.diag(block), 0.0, None))
        d = np.where(d > 0, d, 1.0)
        lam = np.linalg.eigvalsh(block / d[:, None] / d[None, :])
        count += int(np.sum(lam <= ZERO_RTOL * max(float(lam[-1]), 1e-300)))
    return count


def clearly_definite(A: np.ndarray) -> bool:
    """A unit-diagonal symmetric ``A`` is positive definite with its smallest pivot ratio above 1e-10
    (one Cholesky factorisation; the eigen-decomposition decides otherwise)."""
    try:
        L = np.linalg.cholesky(A)
    except np.linalg.LinAlgError:
        return False
    return float(np.min(np.diag(L))) ** 2 > 1e2 * NULL_RTOL


def sqrt_psd(X: np.ndarray) -> np.ndarray:
    """``Y`` with ``Y Yᵀ = X`` for a symmetric PSD ``X``."""
    lam, V = np.linalg.eigh(0.5 * (X + X.T))
    return V * np.sqrt(np.clip(lam, 0.0, None))[None, :]
