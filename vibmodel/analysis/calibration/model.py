r"""The model's FRFs and natural frequencies with their exact derivatives w.r.t. the parameters.

The parametric build (:func:`vibmodel.system.parametric.parametric_model`) is a CasADi function
``p → M, F, G, Cq, Cv, Ca, ζ, α, β``; CasADi differentiates it (``K = F Fᵀ`` included) by automatic
differentiation. The rest is closed-form linear algebra, differentiated by hand — no finite differences:

* ``M = L Lᵀ``, the SVD ``L⁻¹ F = V Σ …`` gives the eigenpulsations ``ω_k`` and the mass-normalised modes
  ``Φ = L⁻ᵀ V`` (``Φᵀ M Φ = I``, ``Φᵀ K Φ = Ω²``).
* The modal damping matrix (ratio ζ on every mode, plus Rayleigh ``α M + β K``) is
  ``C = 2ζ W + α M + β K`` with ``W = M Φ Ω Φᵀ M = L S Lᵀ``, ``S = (L⁻¹ K L⁻ᵀ)^{1/2}``: the unique
  positive semi-definite solution of ``W M⁻¹ W = K``. Differentiating that equation gives the Lyapunov
  equation ``P dW + dW Pᵀ = dK + P dM Pᵀ`` with ``P = W M⁻¹``, whose solution in modal coordinates is
  ``(Φᵀ dW Φ)_ij = ((Φᵀ dK Φ)_ij + ω_i ω_j (Φᵀ dM Φ)_ij) / (ω_i + ω_j)`` — exact for repeated eigenvalues
  too (the symmetric hexapod has three pairs), needing only ``ω_i + ω_j > 0`` (no mechanism).
* ``H(ω) = Y(ω) Z⁻¹ G`` with ``Z = K − ω² M + iω C``, ``Y = Cq + iω Cv − ω² Ca``; ``Φᵀ Z Φ = diag(d)``,
  ``d_k = ω_k² − ω² + iω (2ζω_k + α + βω_k²)``, so ``H = (YΦ) diag(1/d) (ΦᵀG)`` and
  ``dH = dY Z⁻¹ G + Y Z⁻¹ dG − (YΦ) diag(1/d) (Φᵀ dZ Φ) diag(1/d) (ΦᵀG)``.
* ``dλ_k = φ_kᵀ (dK − λ_k dM) φ_k`` for ``λ_k = ω_k²`` (a degenerate group: the derivative of its mean).
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ...errors import InputError

#: matrices the calibration function returns, with their derivatives (same order)
_MATS = ("M", "K", "F", "G", "Cq", "Cv", "Ca", "zeta", "alpha", "beta")
_DIFF = ("M", "K", "G", "Cq", "Cv", "Ca", "zeta", "alpha", "beta")
#: eigenpulsations closer than this (relative) form one degenerate group
DEGENERATE_RTOL = 1e-6


def derivative_function(build: Any) -> Any:
    """A CasADi function ``p → (M, K, F, G, Cq, Cv, Ca, ζ, α, β, checks, dM, dK, dG, …)`` of ``build``
    (a :class:`~vibmodel.system.parametric.ParametricBuild`): the build's outputs and their exact Jacobians
    ``d vec(X) / dp`` (column-major ``vec``), by CasADi's automatic differentiation."""
    import casadi as ca
    fn = build.function
    p = ca.SX.sym("p", fn.size1_in(0))
    o = fn(p=p)
    vals = dict(o)
    vals["K"] = ca.mtimes(o["F"], o["F"].T)
    outs = [vals[k] for k in _MATS] + [o["checks"]]
    jacs = [ca.densify(ca.jacobian(ca.vec(vals[k]), p)) for k in _DIFF]
    return ca.Function("vibmodel_calibration", [p], [ca.densify(x) for x in outs] + jacs)


@dataclass(frozen=True)
class ModalState:
    """The model at one parameter point, in modal coordinates, with the derivative data.

    Attributes
    ----------
    omega : ndarray
        Eigenpulsations (1/s), ascending.
    phi : ndarray
        Mass-normalised modes (n × n), columns in the order of ``omega``.
    values : dict
        The build's matrices (``M``, ``K``, ``G``, ``Cq``, ``Cv``, ``Ca``) and ``zeta``, ``alpha``, ``beta``.
    m_t, k_t, c_t : ndarray, shape ``(n_p, n, n)``
        ``Φᵀ dM Φ``, ``Φᵀ dK Φ`` and ``Φᵀ dC Φ`` per parameter.
    d_out : dict
        ``dG``, ``dCq``, ``dCv``, ``dCa`` as ``(n_p, rows, cols)`` arrays.
    """

    omega: np.ndarray
    phi: np.ndarray
    values: dict
    m_t: np.ndarray
    k_t: np.ndarray
    c_t: np.ndarray
    d_out: dict

    @property
    def damping(self) -> np.ndarray:
        """Modal damping coefficients ``c_k = 2ζω_k + α + βω_k²`` (1/s)."""
        v = self.values
        return 2 * v["zeta"] * self.omega + v["alpha"] + v["beta"] * self.omega**2


def _unpack(res: Sequence[Any], n_p: int, check_labels: Sequence[str]) -> tuple[dict, dict]:
    vals: dict[str, Any] = {k: np.array(res[i], dtype=float) for i, k in enumerate(_MATS)}
    for k in ("zeta", "alpha", "beta"):
        vals[k] = float(vals[k].ravel()[0])
    checks = np.array(res[len(_MATS)], dtype=float).ravel()
    bad = np.flatnonzero(~(checks > 0))
    if bad.size:
        raise InputError("parameters", f"at the values tried, {check_labels[bad[0]]}")
    jac = {}
    for i, k in enumerate(_DIFF):
        J = np.array(res[len(_MATS) + 1 + i], dtype=float)
        shape = np.shape(vals[k]) if k not in ("zeta", "alpha", "beta") else (1, 1)
        jac[k] = J.reshape(shape[1], shape[0], n_p).transpose(2, 1, 0)        # (n_p, rows, cols), vec is column-major
    return vals, jac


def modal_state(fn: Any, x: np.ndarray, check_labels: Sequence[str] = ()) -> ModalState:
    """Evaluate the derivative function ``fn`` at the parameters ``x`` and go to modal coordinates."""
    n_p = x.size
    vals, jac = _unpack(fn(x), n_p, check_labels)
    M, F = vals["M"], vals["F"]
    n = M.shape[0]
    L = np.linalg.cholesky(0.5 * (M + M.T))
    W = np.linalg.solve(L, F)            # (scipy's solve_triangular measured 11 ms for 6×6 here, numpy 22 µs)
    V, s, _ = np.linalg.svd(W, full_matrices=True)
    omega = np.zeros(n)
    omega[: min(s.size, n)] = s[:n]
    if not omega.min() > 1e-9 * max(omega.max(), 1e-300):
        raise InputError("parameters", "at the values tried the platform is a mechanism (a zero-frequency mode): "
                                       "its FRF and modal damping are not defined")
    order = np.argsort(omega)
    omega, V = omega[order], V[:, order]
    phi = np.linalg.solve(L.T, V)
    m_t = np.einsum("ai,pab,bj->pij", phi, jac["M"], phi)
    k_t = np.einsum("ai,pab,bj->pij", phi, jac["K"], phi)
    m_t = 0.5 * (m_t + m_t.transpose(0, 2, 1))
    k_t = 0.5 * (k_t + k_t.transpose(0, 2, 1))
    Om = np.diag(omega)
    w_t = (k_t + omega[None, :, None] * omega[None, None, :] * m_t) / (omega[:, None] + omega[None, :])[None]
    dz, da, db = (jac[k][:, 0, 0] for k in ("zeta", "alpha", "beta"))
    c_t = (2 * vals["zeta"] * w_t + 2 * dz[:, None, None] * Om[None] + da[:, None, None] * np.eye(n)[None]
           + vals["alpha"] * m_t + db[:, None, None] * (Om**2)[None] + vals["beta"] * k_t)
    d_out = {f"d{k}": jac[k] for k in ("G", "Cq", "Cv", "Ca")}
    return ModalState(omega, phi, vals, m_t, k_t, c_t, d_out)


def frf_and_jacobian(st: ModalState, w: np.ndarray, out_idx: np.ndarray, in_idx: np.ndarray,
                     jacobian: bool = True) -> tuple[np.ndarray, np.ndarray | None]:
    """``(H, dH)``: the channels ``(out_idx[c], in_idx[c])`` at the pulsations ``w`` (1/s),
    ``H`` complex ``(len(w), n_ch)``, ``dH`` complex ``(len(w), n_ch, n_p)`` (module documentation)."""
    v, phi = st.values, st.phi
    iw, w2 = 1j * w[:, None, None], (w**2)[:, None, None]
    lq, lv, la = (v[k][out_idx, :] @ phi for k in ("Cq", "Cv", "Ca"))    # (n_ch, n) each
    left = lq[None] + iw * lv[None] - w2 * la[None]                       # (f, c, n)
    right = (phi.T @ v["G"][:, in_idx]).T                                 # (c, n)
    d = st.omega[None, :] ** 2 - w[:, None] ** 2 + 1j * w[:, None] * st.damping[None, :]
    h = 1.0 / d                                                           # (f, n)
    A = left * h[:, None, :]                                              # (f, c, n)
    H = np.einsum("fcn,cn->fc", A, right)
    if not jacobian:
        return H, None
    B = h[:, None, :] * right[None]                                       # (f, c, n)
    dH = -(np.einsum("fck,pkl,fcl->fcp", A, st.k_t, B, optimize=True)
           + 1j * w[:, None, None] * np.einsum("fck,pkl,fcl->fcp", A, st.c_t, B, optimize=True)
           - w2 * np.einsum("fck,pkl,fcl->fcp", A, st.m_t, B, optimize=True))
    dG = st.d_out["dG"]
    if np.any(dG):
        dright = np.einsum("an,pac->pcn", phi, dG[:, :, in_idx])           # (p, c, n)
        dH += np.einsum("fcn,pcn->fcp", A, dright)
    dq, dv, da = (st.d_out[k] for k in ("dCq", "dCv", "dCa"))
    if np.any(dq) or np.any(dv) or np.any(da):
        Rq, Rv, Ra = (np.einsum("pcn,nk->pck", X[:, out_idx, :], phi) for X in (dq, dv, da))
        dleft = Rq[None] + iw[..., None] * Rv[None] - w2[..., None] * Ra[None]   # (f, p, c, n)
        dH += np.einsum("fpcn,fn,cn->fcp", dleft, h, right, optimize=True)
    return H, dH


def degenerate_groups(omega: np.ndarray) -> list[list[int]]:
    """Indices of the eigenpulsations, grouped where consecutive ones agree to :data:`DEGENERATE_RTOL`."""
    groups: list[list[int]] = [[0]]
    for k in range(1, omega.size):
        if omega[k] - omega[groups[-1][-1]] <= DEGENERATE_RTOL * omega[k]:
            groups[-1].append(k)
        else:
            groups.append([k])
    return groups


def frequencies_and_jacobian(st: ModalState) -> tuple[np.ndarray, np.ndarray]:
    """``(ω, dω)``: eigenpulsations (1/s) and ``dω_k/dp`` (n × n_p); within a degenerate group each member
    gets the derivative of the group's mean ``λ`` (the individual ones are not differentiable there)."""
    lam = st.omega**2
    dl = np.einsum("pkk->kp", st.k_t) - lam[:, None] * np.einsum("pkk->kp", st.m_t)
    for g in degenerate_groups(st.omega):
        dl[g] = dl[g].mean(axis=0)
    return st.omega, dl / (2 * st.omega[:, None])
