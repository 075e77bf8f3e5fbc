r"""Harmonic responses of the second-order model: transmissibility and any input/output pair.

In steady state at the pulsation ``ω`` the generalised coordinates are
``q = (K − ω² M + iω C)⁻¹ G u``: ``G`` the generalised load per input (wrench inputs: ``Uᵀ η B_w``,
eq. 25; base accelerations: ``−B_b``), ``C`` the joints' own dampers plus the structural damping.

* Classical damping (none, modal ratios or Rayleigh, no joint dampers): one symmetric eigen-solve,
  then ``q = Φ diag(1/(p_k² − ω² + iω c_k)) Φᵀ G`` — exact modal superposition.
* Joint dampers (non-classical): the first-order form ``ẋ = A x + B u`` is diagonalised once,
  ``(iω − A)⁻¹ = V diag(1/(iω − λ)) V⁻¹``; when ``V`` is ill-conditioned (cond > 1e8) every pulsation is
  solved directly instead (batched LU).

**Transmissibility.** With the base moving rigidly by the screw ``Δ_b`` (rad, m, about O) and ``q``
relative to it, ``M q̈ + C q̇ + K q = −B_b Δ̈_b`` and the platform's absolute motion is
``Δ = U q + Δ_b``, so ``T(ω) = I + ω² U H(ω) B_b`` with ``H = (K − ω²M + iωC)⁻¹``. For massless bars
``B_b = Uᵀ ηM`` and this is ``(K − ω²M)⁻¹K`` (undamped, all chains elastic). ``T(0) = I``: a rigid
motion of the base strains nothing, so the platform follows it (unless it is a mechanism).
"""
from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import scipy.linalg as sla
from numpy.typing import ArrayLike

from ..errors import InputError
from ..mechanics.platform import Model
from ..mechanics.screws import DELTA_LABELS
from ..system import DampingSpec, PointOutput, modal_damping, statespace
from ..system.damping import damping_matrix
from ..system.state_space import base_inertia, generalized_inputs
from .frequency import check_grid

#: condition number of the eigenvector matrix above which the non-classical route solves directly
EIGVEC_COND_LIMIT = 1e8


def check_pulsations(omega: ArrayLike, path: str = "omega") -> np.ndarray:
    """``omega`` as a 1-D float array of finite, non-negative pulsations (1/s): one axis, then the analyses'
    own grid check (:func:`~vibmodel.analysis.frequency.check_grid`); an :class:`InputError` otherwise."""
    w = np.atleast_1d(np.asarray(omega, dtype=float))
    if w.ndim != 1:
        raise InputError(path, f"must be a 1-D sequence of pulsations (1/s), got shape {w.shape}")
    return check_grid(w, path)


def _has_joint_dampers(model: Model) -> bool:
    """Whether the joints' own dampers act (the damping is then not classical)."""
    return model.struts is not None and bool(np.any(model.struts.damping))


def harmonic_response(model: Model, omega: ArrayLike, G: np.ndarray, Yq: np.ndarray, Yv: np.ndarray,
                      damping: DampingSpec = None) -> np.ndarray:
    """``Y(ω) = (Yq + iω Yv) (K − ω²M + iωC)⁻¹ G`` for every pulsation: complex ``(len(omega), p, m)``.

    ``G`` (n, m) generalised loads per input, ``Yq``, ``Yv`` (p, n) output rows on ``q`` and ``q̇``.
    """
    w = check_pulsations(omega)
    if not _has_joint_dampers(model):          # classical damping: modal superposition
        return _modal(model, w, G, Yq, Yv, damping)
    return _first_order(model, damping, w, G, Yq, Yv)


def _modal(model: Model, w: np.ndarray, G: np.ndarray, Yq: np.ndarray, Yv: np.ndarray,
           damping: DampingSpec) -> np.ndarray:
    md = model.modes()
    p, phi = np.asarray(md.eigenpulsations), np.asarray(md.shapes)
    c = modal_damping(damping, p)
    left_q, left_v, right = Yq @ phi, Yv @ phi, phi.T @ G
    den = p[None, :] ** 2 - w[:, None] ** 2 + 1j * w[:, None] * c[None, :]
    with np.errstate(divide="ignore", invalid="ignore"):
        h = 1.0 / den
    zero = den == 0                           # ω = 0 on a zero-frequency mode: no static response
    h[zero] = 0.0
    left = left_q[None, :, :] + 1j * w[:, None, None] * left_v[None, :, :]
    return np.einsum("fpk,fk,km->fpm", left, h, right)


def _first_order(model: Model, damping: DampingSpec, w: np.ndarray, G: np.ndarray, Yq: np.ndarray,
                 Yv: np.ndarray) -> np.ndarray:
    n = model.dof
    cho = sla.cho_factor(np.asarray(model.mass))
    C = damping_matrix(model, damping)                  # the joints' dampers and the structural damping
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-sla.cho_solve(cho, np.asarray(model.stiffness)), -sla.cho_solve(cho, C)]])
    B = np.vstack([np.zeros_like(G), sla.cho_solve(cho, G)])
    Cy = np.hstack([Yq, Yv])
    lam, V = np.linalg.eig(A)
    if np.linalg.cond(V) <= EIGVEC_COND_LIMIT:
        left, right = Cy @ V, np.linalg.solve(V, B)
        with np.errstate(divide="ignore", invalid="ignore"):
            h = 1.0 / (1j * w[:, None] - lam[None, :])
        return np.einsum("pk,fk,km->fpm", left, h, right)
    out = np.empty((w.size, Cy.shape[0], G.shape[1]), dtype=complex)
    for i, wi in enumerate(w):
        out[i] = Cy @ np.linalg.solve(1j * wi * np.eye(2 * n) - A, B)
    return out


def transmissibility(model: Model, omega: ArrayLike, damping: DampingSpec = None) -> np.ndarray:
    r"""Transmissibility ``T(ω)`` from rigid base motion to the platform's absolute motion.

    Parameters
    ----------
    model : Model
    omega : array_like
        Pulsations, 1/s (≥ 0).
    damping : None, float, sequence, dict or Damping
        Structural damping as :func:`vibmodel.statespace` takes it (the joints' own dampers always act).

    Returns
    -------
    ndarray, complex, shape ``(len(omega), 6, 6)``
        ``T[k] = ∂Δ/∂Δ_b`` at ``omega[k]``: platform motion screw at O ``[θX θY θZ δX δY δZ]`` per unit base
        motion screw at O (same ordering), ``T = I + ω² U H B_b`` (module docstring); ``T(0) = I`` for a
        platform that is not a mechanism.

    Examples
    --------
    >>> import numpy as np, vibmodel
    >>> from vibmodel.analysis.transfer import transmissibility
    >>> T = transmissibility(vibmodel.hexapod_platform().model(), [0.0, 100.0])
    >>> bool(np.allclose(T[0], np.eye(6))), T.shape
    (True, (2, 6, 6))
    """
    w = check_pulsations(omega)
    U = np.asarray(model.U)
    H = harmonic_response(model, w, base_inertia(model), U, np.zeros_like(U), damping)
    return np.eye(6)[None, :, :] + (w**2)[:, None, None] * H


def frf(model: Model, omega: ArrayLike, inputs: Any = "wrench", outputs: Sequence[str] = ("displacement",),
        damping: DampingSpec = None, points: Sequence[PointOutput] = ()) -> tuple[np.ndarray, list[str], list[str]]:
    """Frequency responses of every output of ``statespace(model, inputs, outputs, damping, points)`` to every
    input: ``(H, output_names, input_names)``, ``H`` complex ``(len(omega), n_out, n_in)`` in the signals'
    SI units (exact: the same second-order solve as :func:`transmissibility`, joint dampers included)."""
    w = check_pulsations(omega)
    sys = statespace(model, inputs=inputs, outputs=outputs, damping=damping, points=points)
    n = model.dof
    C, D = np.asarray(sys.C), np.asarray(sys.D)
    G, names, _, _ = generalized_inputs(model, inputs)
    acc = np.array([lab.endswith("_ddot") for lab in sys.output_labels], dtype=bool)
    Yq, Yv, Dy = C[:, :n].copy(), C[:, n:].copy(), D.copy()
    # accelerations in steady state are −ω² U q (+ the base's own): written so, not through the rows'
    # K and C parts, which cancel to the last digits far below resonance
    Ya = np.zeros((int(acc.sum()), n))
    for r, i in enumerate(np.flatnonzero(acc)):
        lab = sys.output_labels[i]
        Ya[r] = np.asarray(model.U)[DELTA_LABELS.index(lab.removeprefix("abs_").removesuffix("_ddot"))]
        Dy[i] = [1.0 if (lab.startswith("abs_") and nm == "base_" + lab.removeprefix("abs_")) else 0.0 for nm in names]
    Yq[acc], Yv[acc] = 0.0, 0.0
    H = harmonic_response(model, w, G, Yq, Yv, damping)
    if acc.any():
        H[:, acc, :] = -(w**2)[:, None, None] * harmonic_response(model, w, G, Ya, np.zeros_like(Ya), damping)
    return H + Dy[None, :, :], list(sys.output_labels), names
