r"""Free vibrations: eigenpulsations, mass-normalised shapes, decoupled blocks, degeneracy, mechanisms.

The symmetric generalised eigenproblem ``K_r φ = p² M_r φ`` (eqs. 17–19, 25) is solved with
LAPACK's symmetric-definite driver. Zero-stiffness motions (mechanisms) are found geometrically —
as the intersection of all chains' motion spaces — and split off M-orthogonally before the solve,
so they come out as exact zeros rather than as round-off.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

DEGENERACY_RTOL = 1e-6
COUPLING_RTOL = 1e-9


@dataclass(frozen=True)
class Modes:
    """Result of :func:`modes`.

    Attributes
    ----------
    eigenpulsations : ndarray (n,)
        ``p`` in 1/s, descending (as in the paper); zeros for mechanism motions.
    shapes : ndarray (n, n)
        Mass-normalised shapes in the generalised coordinates (columns, same order).
    shapes_delta : ndarray (6, n)
        The same shapes as platform displacements ``Δ = U_r φ`` (rad, m).
    coordinates : tuple of str
    blocks : tuple of tuple of str
        Decoupled groups of coordinates (connected components of the coupling of ``M_r`` and ``K_r``).
    degenerate : tuple of tuple of int
        Groups of mode indices (into ``eigenpulsations``) with equal eigenpulsations (rtol 1e-6).
    mechanism_dof : int
        Number of zero-stiffness motions.
    situation : str
    reading : str
    """

    eigenpulsations: np.ndarray
    shapes: np.ndarray
    shapes_delta: np.ndarray
    coordinates: tuple
    blocks: tuple
    degenerate: tuple
    mechanism_dof: int
    situation: str = ""
    reading: str = ""

    @property
    def frequencies(self) -> np.ndarray:
        """Frequencies ``p / 2π`` in Hz, descending."""
        return self.eigenpulsations / (2 * np.pi)

    @property
    def dof(self) -> int:
        """Number of generalised coordinates."""
        return len(self.coordinates)

    def to_dict(self) -> dict:
        """JSON-ready dictionary (lists of floats)."""
        return {
            "eigenpulsations": [float(p) for p in self.eigenpulsations],
            "frequencies_hz": [float(f) for f in self.frequencies],
            "dof": self.dof,
            "coordinates": list(self.coordinates),
            "shapes": [[float(v) for v in row] for row in self.shapes],
            "shapes_delta": [[float(v) for v in row] for row in self.shapes_delta],
            "blocks": [list(b) for b in self.blocks],
            "degenerate": [list(g) for g in self.degenerate],
            "mechanism_dof": int(self.mechanism_dof),
            "situation": self.situation,
            "reading": self.reading,
        }

    def plot(self, ax=None):
        """Stem plot of the eigenpulsations (1/s) by mode index; returns the matplotlib Axes."""
        import matplotlib.pyplot as plt
        if ax is None:
            _, ax = plt.subplots()
        idx = np.arange(1, self.dof + 1)
        ax.stem(idx, self.eigenpulsations)
        ax.set_xlabel("mode index (descending)")
        ax.set_ylabel("eigenpulsation p (1/s)")
        ax.set_title(f"{self.situation} ({self.reading} reading)" if self.reading else self.situation)
        return ax


def coupling_blocks(matrices, labels, rtol: float = COUPLING_RTOL) -> tuple:
    """Connected components of the coupling pattern of symmetric ``matrices`` (method.md §7).

    Entry ``(i, j)`` couples ``i`` and ``j`` when ``|X_ij| > rtol · sqrt(|X_ii X_jj|)`` (or, for a
    zero diagonal, ``rtol · max|X|``) in any of the matrices.
    """
    n = len(labels)
    adj = np.eye(n, dtype=bool)
    for X in matrices:
        X = np.asarray(X, dtype=float)
        d = np.sqrt(np.abs(np.diag(X)))
        scale = np.outer(d, d)
        scale[scale == 0] = np.max(np.abs(X)) if np.any(X) else 1.0
        adj |= np.abs(X) > rtol * scale
    seen, blocks = np.zeros(n, dtype=bool), []
    for i in range(n):
        if seen[i]:
            continue
        stack, comp = [i], []
        seen[i] = True
        while stack:
            k = stack.pop()
            comp.append(k)
            for j in np.flatnonzero(adj[k] & ~seen):
                seen[j] = True
                stack.append(j)
        blocks.append(tuple(labels[k] for k in sorted(comp)))
    return tuple(blocks)


def degenerate_groups(values, rtol: float = DEGENERACY_RTOL) -> tuple:
    """Groups (size ≥ 2) of indices of a descending array whose consecutive values agree to ``rtol``."""
    groups, current = [], [0] if len(values) else []
    for i in range(1, len(values)):
        a, b = values[i - 1], values[i]
        if abs(a - b) <= rtol * max(abs(a), abs(b)) or (a == 0 and b == 0):
            current.append(i)
        else:
            if len(current) > 1:
                groups.append(tuple(current))
            current = [i]
    if len(current) > 1:
        groups.append(tuple(current))
    return tuple(groups)


def _mechanism_in_coordinates(model) -> np.ndarray:
    """Mechanism motions expressed in the generalised coordinates (n × k)."""
    if model.mechanism_dof == 0:
        return np.zeros((model.dof, 0))
    Z, *_ = np.linalg.lstsq(model.U, model.mechanism, rcond=None)
    return Z


def modes(model, degeneracy_rtol: float = DEGENERACY_RTOL, coupling_rtol: float = COUPLING_RTOL) -> Modes:
    """Eigenpulsations and mass-normalised mode shapes of ``model`` (eqs. 17–19; 25 with a rigid chain).

    Parameters
    ----------
    model : Model
    degeneracy_rtol : float
        Relative gap below which eigenpulsations are reported as degenerate.
    coupling_rtol : float
        Relative size below which a matrix entry is treated as zero when finding decoupled blocks.

    Returns
    -------
    Modes
    """
    M, K = model.mass, model.stiffness
    n = model.dof
    Z = _mechanism_in_coordinates(model)
    k = Z.shape[1]
    if k:
        # M-orthonormal mechanism basis, then its M-orthogonal complement W.
        Lz = np.linalg.cholesky(Z.T @ M @ Z)
        Zm = np.linalg.solve(Lz, Z.T).T
        W = sla.null_space(Zm.T @ M)
        lam_w, phi_w = sla.eigh(W.T @ K @ W, W.T @ M @ W) if W.shape[1] else (np.zeros(0), np.zeros((0, 0)))
        lam = np.concatenate([np.clip(lam_w, 0, None), np.zeros(k)])
        phi = np.hstack([W @ phi_w, Zm])
    else:
        lam, phi = sla.eigh(K, M)
        lam = np.clip(lam, 0, None)
    order = np.argsort(-lam, kind="stable")
    lam, phi = lam[order], phi[:, order]
    # Deterministic sign: largest component positive.
    signs = np.sign(phi[np.argmax(np.abs(phi), axis=0), np.arange(phi.shape[1])])
    phi = phi * np.where(signs == 0, 1.0, signs)
    p = np.sqrt(lam)
    return Modes(
        eigenpulsations=p,
        shapes=phi,
        shapes_delta=model.U @ phi,
        coordinates=tuple(model.coordinates),
        blocks=coupling_blocks([M, K], list(model.coordinates), coupling_rtol),
        degenerate=degenerate_groups(p, degeneracy_rtol),
        mechanism_dof=k,
        situation=model.situation,
        reading=model.platform.reading,
    )
