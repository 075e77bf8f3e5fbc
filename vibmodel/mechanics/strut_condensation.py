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


def static_response(q: Any, B: np.ndarray, Z: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(T, Z Kzz⁺ Zᵀ, F)``: the map of the kept coordinates onto all of them, the massless directions
    following statically (zero-energy ones, which strain nothing, dropped), those directions' own
    compliance (the feedthrough of forces on them), and a factor ``F`` of the condensed stiffness
    ``K = F Fᵀ``.

    Everything is taken from the strain factor ``G`` (``K = G Gᵀ``), never from ``Kzz = G_z G_zᵀ``: the
    massless directions take ``s = −(G_zᵀ)⁺ G_bᵀ q`` (a least-squares solve, conditioned as ``G_z`` and not
    as its square), and ``F = G_b N`` with ``N`` an orthonormal basis of the null space of ``G_z`` (the
    strains the massless directions cannot relieve), which subtracts no large stiffness from another —
    a soft actuator in series with stiff flexures keeps its digits."""
    n = q.K.shape[0]
    Gb, Gz = B.T @ q.Gz, Z.T @ q.Gz
    if not Z.shape[1]:
        return B, np.zeros((n, n)), Gb
    if np.any(Z.T @ q.C @ Z) or np.any(Z.T @ q.C @ B):
        raise InputError("damping", "a joint damper acts on a coordinate without mass (massless bars on both "
                                    "sides): give the bars' material a density, or use a damping ratio")
    Y = _pinv_transpose(Gz)                       # (nz, r): (G_zᵀ)⁺
    T = B - Z @ (Y @ Gb.T)
    pure, groups = strain_groups(Gz, np.sqrt((Gb**2).sum(axis=0) + (Gz**2).sum(axis=0)))
    blocks = [Gb[:, pure]] + [Gb[:, g] @ null_basis(Gz[:, g]) for g in groups]
    return T, Z @ (Y @ Y.T) @ Z.T, np.hstack(blocks)


def _pinv_transpose(Gz: np.ndarray) -> np.ndarray:
    """``(G_zᵀ)⁺`` (nz × r) by an SVD of the row-scaled ``G_z``, singular values below ``√NULL_RTOL`` of the
    largest dropped (the zero-energy directions, as an eigenvalue ``NULL_RTOL`` of ``Kzz``)."""
    d = np.linalg.norm(Gz, axis=1)
    d = np.where(d > 0, d, 1.0)
    U, s, Vt = np.linalg.svd(Gz / d[:, None], full_matrices=False)
    keep = s > np.sqrt(NULL_RTOL) * (s[0] if s.size else 1.0)
    return (U[:, keep] / s[keep][None, :]) @ Vt[keep] / d[:, None]


#: relative size of a strain column's massless rows below which it touches none (rounding of a rotated basis)
TOUCH_RTOL = 1e-13
#: singular values of a group's massless rows below this fraction of the largest span no constraint
RANK_RTOL = 1e-10


def strain_groups(Gz: np.ndarray, norms: np.ndarray) -> tuple[np.ndarray, list[np.ndarray]]:
    """The strain columns that touch no massless direction, and the others grouped by the massless
    directions they share (connected components of the column–direction incidence: in practice one
    group per chain); ``norms`` the columns' norms over every row."""
    R = Gz.shape[1]
    if Gz.shape[0] == 0 or R == 0:
        return np.arange(R), []
    touch = np.abs(Gz) > TOUCH_RTOL * np.maximum(norms, 1e-300)[None, :]
    pure = np.flatnonzero(~touch.any(axis=0))
    parent = list(range(R))

    def find(a: int) -> int:
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        return a

    for row in touch:
        js = np.flatnonzero(row)
        for j in js[1:]:
            parent[find(int(j))] = find(int(js[0]))
    roots: dict[int, list[int]] = {}
    for j in range(R):
        if touch[:, j].any():
            roots.setdefault(find(j), []).append(j)
    return pure, [np.array(v) for v in roots.values()]


def null_basis(Gz: np.ndarray) -> np.ndarray:
    """Orthonormal basis of ``{x: G_z x = 0}``, the rank decided on columns scaled to unit norm."""
    d = np.linalg.norm(Gz, axis=0)
    d = np.where(d > 0, d, 1.0)
    _, s, Vt = np.linalg.svd(Gz / d[None, :])
    r = int(np.sum(s > RANK_RTOL * s[0])) if s.size else 0
    Y = Vt[r:].T / d[:, None]                   # the null space of G_z itself
    if Y.shape[1] == 0:
        return Y
    Q, _ = np.linalg.qr(Y)
    return Q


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
