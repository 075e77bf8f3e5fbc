r"""Free vibrations of a model with real struts: platform modes, strut-local modes, zero modes.

``K φ = p² M φ`` is solved in its factored form: with the exact strain factor ``K = G Gᵀ`` and
``M = L Lᵀ`` (both scaled to a unit mass diagonal), the shapes are ``φ = L⁻ᵀ v`` with ``v`` the
eigenvectors of ``W Wᵀ``, ``W = L⁻¹ G``, and each ``p = ‖Wᵀ v‖`` is taken through the factor (a Rayleigh
quotient, accurate to second order); the zero-energy motions are counted from the platform's mechanisms and
each chain's internal stiffness and come out as exact zeros. Each mode is labelled by who carries its kinetic energy ``φᵀ M φ = Σ ‖L_cᵀ φ‖² = 1``: the body, when
it carries at least half of it (``"platform"``), else the chain with the largest share
(``"strut <chain>"``; a collective mode of all legs names the leg with the largest share); ``"zero"`` for a motion that
strains nothing (a mechanism of the platform, or a leg spinning about its own axis once bars have
mass) — a genuine zero-frequency mode, never an instability.
"""
from __future__ import annotations

from typing import Any, Protocol

import numpy as np
import scipy.linalg as sla
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components

from .conditioning import NumericalRangeError
from .modes import COUPLING_RTOL, DEGENERACY_RTOL, Modes, coupling_blocks, degenerate_groups


class Model(Protocol):
    """What the modes read of a :class:`~vibmodel.mechanics.platform.Model` (a structural type: platform.py
    calls this module)."""

    @property
    def mass(self) -> np.ndarray: ...
    @property
    def stiffness(self) -> np.ndarray: ...
    @property
    def ref_factor(self) -> np.ndarray: ...
    @property
    def U(self) -> np.ndarray: ...
    @property
    def coordinates(self) -> tuple: ...
    @property
    def struts(self) -> Any: ...
    @property
    def platform(self) -> Any: ...
    @property
    def mechanism_dof(self) -> int: ...
    @property
    def situation(self) -> str: ...

def mode_kinds(model: Model, shapes: np.ndarray, pulsations: np.ndarray) -> tuple[str, ...]:
    """``"platform"``, ``"strut <chain>"`` or ``"zero"`` for every mode (columns of ``shapes``)."""
    assert model.struts is not None
    names = [name for name, _ in model.struts.kinetic]
    shares = np.array([np.sum((L.T @ shapes) ** 2, axis=0) for _, L in model.struts.kinetic])
    out = []
    for j, p in enumerate(pulsations):
        if p == 0.0:
            out.append("zero")
            continue
        body = shares[names.index("body"), j] if "body" in names else 0.0
        legs = [k for k, nm in enumerate(names) if nm != "body"]
        if body >= 0.5 or not legs:
            out.append("platform")
        else:
            out.append(f"strut {names[legs[int(np.argmax(shares[legs, j]))]]}")
    return tuple(out)


def _mass_culprit(model: Model) -> tuple[str, str]:
    """``(field, why)`` when the mass matrix of bars with mass is not positive definite in double precision:
    the heaviest bar (ρ A L, kg) against the body's mass — a bar thousands of kilometres long or of a
    density far beyond any material makes the body's inertia vanish beside its own."""
    best, path = -1.0, "chains"
    for i, ch in enumerate(model.platform.chains):
        for j, b in enumerate(ch.bars):
            rho = getattr(b.material, "density", 0.0) if b.material is not None else 0.0
            m = rho * b.section.A * b.length if rho and b.section is not None else 0.0
            if m > best:
                best, path = m, f"chains[{i}].bars[{j}]"
    return path, (f"weighs {best:.3g} kg beside a body of {float(model.platform.body.mass):.3g} kg: the mass matrix "
                  "of the platform and its bars is not positive definite in double precision")


def strut_modes(model: Model, degeneracy_rtol: float = DEGENERACY_RTOL,
                coupling_rtol: float = COUPLING_RTOL) -> Modes:
    """Eigenpulsations (1/s, descending), mass-normalised shapes and kinds of a real-strut model."""
    assert model.struts is not None
    M, K = model.mass, model.stiffness
    n = M.shape[0]
    d = 1.0 / np.sqrt(np.diag(M))                      # unit mass diagonal: the pencil's scaling
    try:
        L = np.linalg.cholesky(M * d[:, None] * d[None, :])
    except np.linalg.LinAlgError:
        raise NumericalRangeError(*_mass_culprit(model)) from None
    W = sla.solve_triangular(L, np.asarray(model.ref_factor) * d[:, None], lower=True)
    # the left singular vectors of W (K = G Gᵀ, M = L Lᵀ, W = L⁻¹ G), not the eigenvectors of W Wᵀ: their
    # error is ε·p_max/gap, not ε·p_max²/gap², which keeps a cluster of close strut modes (six equal legs)
    # apart; each p is then taken through the factor, p = ‖Wᵀ v‖, a Rayleigh quotient whose error is
    # second order in the vector's — the low modes keep their digits beside the very high ones that
    # stiff joints and short bars bring
    # (thin when W has at least n columns: U is then n × n already, and the thin SVD costs as a W Wᵀ eigh)
    V = np.linalg.svd(W, full_matrices=W.shape[1] < n)[0] if W.shape[1] else np.eye(n)
    p = np.linalg.norm(W.T @ V, axis=0)
    order = np.argsort(-p, kind="stable")
    p, V = p[order], V[:, order]
    zeros = model.mechanism_dof + model.struts.internal_zeros
    if zeros:
        p[n - zeros:] = 0.0
    phi = sla.solve_triangular(L.T, V, lower=False) * d[:, None]
    big = np.argmax(np.abs(phi), axis=0)
    phi = phi * np.where(phi[big, np.arange(n)] < 0, -1.0, 1.0)[None, :]
    kinds = mode_kinds(model, phi, p)
    mech = model.mechanism_dof
    return Modes(eigenpulsations=p, shapes=phi, shapes_delta=model.U @ phi, coordinates=tuple(model.coordinates),
                 blocks=_blocks(M, K, model.coordinates, coupling_rtol),
                 degenerate=degenerate_groups(p.tolist(), degeneracy_rtol), mechanism_dof=mech,
                 situation=model.situation, reading=model.platform.reading, kinds=kinds)


def _blocks(M: np.ndarray, K: np.ndarray, labels: tuple, rtol: float) -> tuple:
    """:func:`~vibmodel.mechanics.modes.coupling_blocks` of ``M`` and ``K``, vectorised for large models
    (connected components of the same coupling pattern)."""
    if len(labels) <= 12:
        return coupling_blocks([M, K], labels, rtol)
    link = np.zeros(M.shape, dtype=bool)
    for X in (M, K):
        a = np.abs(X)
        dg = np.diag(a)
        ref = np.sqrt(np.outer(dg, dg))
        ref = np.where(ref > 0, ref, a.max())
        link |= a > rtol * ref
    _, comp = connected_components(csr_matrix(link), directed=False)
    groups: dict = {}
    for i, c in enumerate(comp):
        groups.setdefault(int(c), []).append(labels[i])
    return tuple(tuple(g) for g in sorted(groups.values(), key=lambda g: labels.index(g[0])))
