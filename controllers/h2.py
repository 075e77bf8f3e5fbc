r"""Robust H2 static output feedback on platform-motion sensors, solved by IPOPT with analytic derivatives.

Measurements ``y = C_y x``: the displacement and velocity of three non-collinear platform points
(``s_<P>_dX … s_<P>_vZ``, 18 signals). They determine the state ``x = [Δ; Δ̇]`` exactly
(``C_y`` has full column rank), so a static gain ``u = −K y`` is a full state feedback
``u = −K_x x`` with ``K_x = K C_y`` and, conversely, ``K = K_x C_y⁺`` (minimum-norm gain).

Objective — the squared H2 norm from the disturbances ``d`` (point loads, N) to the performance
``z`` (platform motion, m) plus an actuator-force penalty ``ρ`` (m²/N²), summed over the design
plants ``p`` (nominal + robust set), each normalised by its value at the start:

    J(K_x) = Σ_p trace([C_z; √ρ K_x] W_p [C_z; √ρ K_x]ᵀ) / J_p⁽⁰⁾,
    (A_p − B_u K_x) W_p + W_p (A_p − B_u K_x)ᵀ + B_d B_dᵀ = 0.

The NLP has the 3 × 12 gain as its only variables (reduced space): the value and the gradient
come in closed form from two Lyapunov solves, ``∇J_p = 2(ρK_x − B_uᵀL_p)W_p`` with the adjoint
``A_clᵀL_p + L_pA_cl + C_zᵀC_z + ρK_xᵀK_x = 0``. For the nominal plant alone and no active
constraint the optimum is the LQR gain with ``Q = C_zᵀC_z``, ``R = ρI`` (``control.lqr``).

Constraints, each with its analytic gradient:

* damping — for every plant, a smooth maximum (Kreisselmeier–Steinhauser, ``β = 400``) of
  ``ζ_min − ζ_k`` over the closed-loop eigenvalues ``λ_k`` with ``Im λ_k ≥ 0``, ``≤ 0``; the
  eigenvalue derivative is ``∂λ_k = w_kᴴ ∂A v_k / w_kᴴ v_k`` (left/right eigenvectors). The smooth
  maximum is never below the true one, so every mode keeps ``ζ ≥ ζ_min``;
* resonance peaks lowered by ``r`` dB: ``‖T_zd(jω)‖_F² ≤ 10^{−r/10} σ̂_k²`` at ``n_b`` frequencies
  of ``ω_k(1 ± b)`` (``σ̂_k`` the open-loop peak of ``σ_max`` in that band; ``‖·‖_F ≥ σ_max``, so
  this is conservative);
* optional actuator force limit ``û_i ≤ F_max`` under the loads (steady-state harmonic bound);
* gain bounds ``|K_x − K_x⁽⁰⁾|_ij ≤ b·s_j`` (column scales ``s`` of the start).

Start: the LQR gain with a prescribed degree of stability ``α`` (:func:`warm_start`), the
smallest ``α`` whose closed loops already satisfy the damping constraints. IPOPT runs its Newton
iteration with the Hessian of the Lagrangian by forward differences of the analytic gradients
(:func:`controllers.nlp.ipopt_minimize`); its status and iteration count are reported as they are.
"""
from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import control
import numpy as np
import scipy.linalg as sla

from vibmodel.errors import InputError

from .closedloop import split
from .nlp import h2_norm, ipopt_minimize, load_terms, min_damping_ratio, peak_force_bound
from .plant import Plant
from .result import Design, static_controller

#: default actuator-force penalty ρ (m²/N²): 1 N of force weighs like 0.1 mm of platform motion
DEFAULT_CONTROL_WEIGHT = 1e-8
#: sharpness of the smooth maximum of the damping constraints (dimensionless)
KS_BETA = 200.0
#: largest condition number of the eigenvector matrix for the modal formulas (else Schur / solves)
MAX_MODAL_COND = 1e6
#: relative margin kept by the peak and force constraints, so that IPOPT's final point passes the numpy check
MARGIN = 1e-6


def platform_measurements(plant: Plant) -> list:
    """The ``s_*`` platform-point measurements of ``plant``; InputError unless they fix the state."""
    meas = [m for m in plant.measurements if m.startswith("s_")]
    if not meas:
        raise InputError("sensors", "the H2 state-feedback design needs platform-point sensors: build the plant "
                         "with sensors=('platform_point', 'platform_point_rate') and three points")
    Cy = split(plant, meas)["Cy"]
    r = np.linalg.matrix_rank(Cy)
    if r < Cy.shape[1]:
        raise InputError("sensors", f"the platform-point measurements determine only {r} of the "
                         f"{Cy.shape[1]} states: use three non-collinear points, displacement and velocity")
    return meas


def lqr_gain(P: dict, rho: float, alpha: float = 0.0) -> np.ndarray:
    r"""Gain of ``control.lqr(A + αI, B_u, C_zᵀC_z, ρI)``.

    ``α = 0``: the unconstrained H2 optimum of the module's objective. ``α > 0``: LQR with a
    prescribed degree of stability (every closed-loop pole has ``Re λ < −α``; Anderson & Moore,
    *Optimal Control*, §3.5), used as a feasible start for the damping constraints.
    """
    A = P["A"] + alpha * np.eye(P["A"].shape[0])
    K, _, _ = control.lqr(A, P["Bu"], P["Cz"].T @ P["Cz"], rho * np.eye(P["Bu"].shape[1]))
    return np.asarray(K, dtype=float)


def warm_start(Ps: Sequence[dict], rho: float, min_damping: float,
               factors: Sequence[float] = (0.0, 0.5, 1.0, 1.5, 2.0, 3.0, 4.0)) -> tuple[np.ndarray, float, float]:
    """``(K_x, α, ζ)``: the α-shifted LQR gain with the smallest ``α = f·ω_min`` whose closed loops
    all have damping ≥ ``min_damping`` (else the one with the best worst-case damping)."""
    w_min = float(np.min(np.abs(np.linalg.eigvals(Ps[0]["A"]))))
    best: tuple[np.ndarray, float, float] | None = None
    for f in factors:
        K = lqr_gain(Ps[0], rho, f * w_min)
        z = min(min_damping_ratio(P["A"] - P["Bu"] @ K) for P in Ps)
        if best is None or z > best[2]:
            best = (K, f * w_min, z)
        if z >= min_damping:
            return K, f * w_min, z
    assert best is not None
    return best


def frequency_response(A: np.ndarray, B: np.ndarray, C: np.ndarray, omega: np.ndarray) -> np.ndarray:
    """``C (jωI − A)⁻¹ B`` at every ``ω`` (1/s), stacked along the first axis."""
    n = A.shape[0]
    M = 1j * np.asarray(omega, dtype=float)[:, None, None] * np.eye(n)[None] - A[None]
    return C[None] @ np.linalg.solve(M, np.broadcast_to(B, (len(omega),) + B.shape))


def open_loop_peaks(P: dict, band: float = 0.03, n: int = 601) -> list:
    """``[(ω_k, σ̂_k)]``: each open-loop resonance (1/s) and the largest ``σ_max(T_zd)`` within ``ω_k(1 ± band)``."""
    ev = np.linalg.eigvals(P["A"])
    out = []
    for wk in np.sort(np.abs(ev[ev.imag > 0])):
        G = frequency_response(P["A"], P["Bd"], P["Cz"], np.linspace((1 - band) * wk, (1 + band) * wk, n))
        out.append((float(wk), float(np.max(np.linalg.svd(G, compute_uv=False)[:, 0]))))
    return out


# ----------------------------------------------------------------- values and analytic gradients
def lyapunov_pair(Acl: np.ndarray, Q: np.ndarray, R: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    r"""``(W, L)`` with ``A W + W Aᵀ + Q = 0`` and ``Aᵀ L + L A + R = 0`` from one real Schur form
    ``A = Z T Zᵀ`` (LAPACK ``dtrsyl`` on ``T X + X Tᵀ`` and ``Tᵀ Y + Y T``; Bartels–Stewart)."""
    T, Z = sla.schur(Acl, output="real")
    X, sx, ix = sla.lapack.dtrsyl(T, T, -(Z.T @ Q @ Z), trana="N", tranb="T")
    Y, sy, iy = sla.lapack.dtrsyl(T, T, -(Z.T @ R @ Z), trana="T", tranb="N")
    if ix < 0 or iy < 0:
        raise InputError("design", "internal: dtrsyl rejected its arguments")
    W, L = Z @ (X / sx) @ Z.T, Z @ (Y / sy) @ Z.T
    return 0.5 * (W + W.T), 0.5 * (L + L.T)


@dataclass(frozen=True)
class Modal:
    """Eigen-decomposition ``A = V Λ V⁻¹`` of a closed loop, used where ``V`` is well conditioned."""

    lam: np.ndarray
    V: np.ndarray
    Vi: np.ndarray

    @staticmethod
    def of(lam: np.ndarray, V: np.ndarray, max_cond: float = MAX_MODAL_COND) -> Modal | None:
        """The decomposition from ``numpy.linalg.eig``'s ``(λ, V)``, or None when the 1-norm condition
        number ``‖V‖₁‖V⁻¹‖₁`` exceeds ``max_cond`` (near-defective eigenvalues: use Schur / solves)."""
        Vi = np.linalg.inv(V)
        if np.abs(V).sum(axis=0).max() * np.abs(Vi).sum(axis=0).max() > max_cond:
            return None
        return Modal(lam, V, Vi)


def lyapunov_pair_modal(m: Modal, Q: np.ndarray, R: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    r""":func:`lyapunov_pair` in modal coordinates: ``W = V X Vᴴ``, ``X_ij = −(V⁻¹QV⁻ᴴ)_ij/(λ_i + λ̄_j)``,
    ``L = V⁻ᴴ Y V⁻¹``, ``Y_ij = −(VᴴRV)_ij/(λ̄_i + λ_j)``."""
    lam, V, Vi = m.lam, m.V, m.Vi
    X = -(Vi @ Q @ Vi.conj().T) / (lam[:, None] + lam.conj()[None, :])
    Y = -(V.conj().T @ R @ V) / (lam.conj()[:, None] + lam[None, :])
    W, L = np.real(V @ X @ V.conj().T), np.real(Vi.conj().T @ Y @ Vi)
    return 0.5 * (W + W.T), 0.5 * (L + L.T)


def h2_cost(P: dict, Kx: np.ndarray, rho: float, modal: Modal | None = None) -> tuple[float, np.ndarray]:
    r"""``J = trace(C_z W C_zᵀ) + ρ trace(K_x W K_xᵀ)`` and ``∂J/∂K_x = 2(ρK_x − B_uᵀL)W``.

    ``W``: controllability Gramian of ``A − B_uK_x`` from ``B_d``; ``L``: observability Gramian of
    ``[C_z; √ρK_x]`` (:func:`lyapunov_pair`, or :func:`lyapunov_pair_modal` with ``modal``).
    """
    Acl = P["A"] - P["Bu"] @ Kx
    Q, R = P["Bd"] @ P["Bd"].T, P["Cz"].T @ P["Cz"] + rho * Kx.T @ Kx
    W, L = lyapunov_pair(Acl, Q, R) if modal is None else lyapunov_pair_modal(modal, Q, R)
    J = float(np.trace(P["Cz"] @ W @ P["Cz"].T) + rho * np.trace(Kx @ W @ Kx.T))
    return J, 2.0 * (rho * Kx - P["Bu"].T @ L) @ W


def damping_constraint(P: dict, Kx: np.ndarray, min_damping: float, beta: float = KS_BETA,
                       eig: tuple | None = None) -> tuple[float, np.ndarray]:
    r"""Smooth maximum ``c = max_k g_k + ln Σ_k e^{β(g_k − max g)}/β`` of ``g_k = ζ_min − ζ_k`` and ``∂c/∂K_x``.

    ``k`` runs over the eigenvalues with ``Im λ ≥ 0`` of ``A − B_uK_x`` (``eig``: their
    ``numpy.linalg.eig``, if already computed); ``c ≥ max_k g_k``, so ``c ≤ 0`` implies every
    ``ζ_k ≥ ζ_min``. With ``λ = a + jb``, ``r = |λ|``: ``∂ζ = (−b² ∂a + ab ∂b)/r³`` and
    ``∂λ_k/∂K_x = −(V⁻¹B_u)_kᵀ V_kᵀ`` (first-order perturbation of a simple eigenvalue).
    """
    lam, V = np.linalg.eig(P["A"] - P["Bu"] @ Kx) if eig is None else eig
    keep = lam.imag >= 0
    left = np.linalg.solve(V, P["Bu"])[keep]            # rows (V⁻¹ B_u)_k
    lam, V = lam[keep], V[:, keep]
    a, b, r = lam.real, lam.imag, np.abs(lam)
    g = min_damping + a / r
    gm = float(np.max(g))
    e = np.exp(beta * (g - gm))
    c = gm + float(np.log(np.sum(e))) / beta
    coef = (e / np.sum(e)) * (b * b + 1j * a * b) / r ** 3
    return c, -np.real((left.T * coef) @ V.T)


def peak_constraints(P: dict, Kx: np.ndarray, omega: np.ndarray, bound: np.ndarray,
                     modal: Modal | None = None) -> tuple[np.ndarray, np.ndarray]:
    r"""``‖T_zd(jω)‖_F²/b − 1`` at each ``ω`` and its gradient ``−2 Re[(X Gᴴ C_z R B_u)ᵀ]/b``,

    ``M = jωI − A_cl``, ``X = M⁻¹ B_d``, ``G = C_z X``; ``Gᴴ C_z M⁻¹`` by a solve with ``Mᵀ``, or with
    ``modal`` by ``M⁻¹ = V (jωI − Λ)⁻¹ V⁻¹``.
    """
    n = P["A"].shape[0]
    if modal is None:
        M = 1j * omega[:, None, None] * np.eye(n)[None] - (P["A"] - P["Bu"] @ Kx)[None]
        X = np.linalg.solve(M, np.broadcast_to(P["Bd"], (omega.size,) + P["Bd"].shape))
    else:
        d = 1.0 / (1j * omega[:, None] - modal.lam[None, :])              # (n_ω, n)
        X = modal.V @ (d[:, :, None] * (modal.Vi @ P["Bd"])[None])
    G = P["Cz"] @ X
    val = np.sum(np.abs(G) ** 2, axis=(1, 2)) / bound - 1.0
    if modal is None:
        Yt = np.linalg.solve(np.swapaxes(M, 1, 2), P["Cz"].T @ np.conj(G))      # (Gᴴ C_z M⁻¹)ᵀ, n × nd
    else:
        Yt = modal.Vi.T @ (d[:, :, None] * (modal.V.T @ P["Cz"].T @ np.conj(G)))
    grad = -2.0 * np.real(np.swapaxes(X @ np.swapaxes(Yt, 1, 2) @ P["Bu"], 1, 2)) / bound[:, None, None]
    return val, grad


def force_constraints(P: dict, Kx: np.ndarray, terms: Any, max_force: float,
                      eps: float = 1e-12) -> tuple[np.ndarray, np.ndarray]:
    r"""``û_i/F_max − 1`` (steady-state force bound of :func:`controllers.nlp.peak_force_bound`) and its gradient.

    With ``u = −K_x x`` and ``X = R b`` (``R = (jωI − A_cl)⁻¹``, ``b`` the loaded column):
    ``T_u = −K_x X``, ``∂(T_u)_i/∂K_x = (K_x R B_u − I)_{i,:}ᵀ Xᵀ``; ``|T|`` as ``√(|T|² + ε)``.
    """
    nu, n = Kx.shape
    Acl = P["A"] - P["Bu"] @ Kx
    val, grad = np.zeros(nu), np.zeros((nu, nu, n))
    cases = [(0.0, P["Bd"] @ terms.constant, 1.0)] if np.any(terms.constant) else []
    cases += [(w, P["Bd"][:, k], abs(a)) for k, a, w in terms.sinusoids]
    for w, bvec, amp in cases:
        R = np.linalg.inv(1j * w * np.eye(n) - Acl)
        X = R @ bvec
        T = -Kx @ X
        S = Kx @ R @ P["Bu"] - np.eye(nu)
        mag = np.sqrt(np.abs(T) ** 2 + eps)
        val += amp * mag
        for i in range(nu):
            grad[i] += amp * np.real(np.conj(T[i]) * np.outer(S[i], X)) / mag[i]
    return val / max_force - 1.0, grad / max_force


@dataclass(frozen=True)
class H2Problem:
    """The reduced-space NLP of :func:`h2_design` (numpy data only)."""

    Ps: tuple
    K0: np.ndarray
    scale: np.ndarray
    rho: float
    min_damping: float
    peaks: tuple            # per plant: (ω array, bound array)
    J0: tuple
    max_force: float | None
    terms: Any
    beta: float = KS_BETA

    def gain(self, theta: np.ndarray) -> np.ndarray:
        """``K_x = K_x⁽⁰⁾ + θ ⊙ s`` (``θ`` row-major, ``s`` per column)."""
        return self.K0 + np.reshape(theta, self.K0.shape) * self.scale[None, :]


    def values(self, theta: np.ndarray) -> tuple[float, np.ndarray, np.ndarray, np.ndarray]:
        """``(f, ∇f, g, ∂g/∂θ)``; NaN where a closed loop is unstable (the Lyapunov cost is undefined)."""
        Kx = self.gain(theta)
        ng = len(self.Ps) + sum(w.size for w, _ in self.peaks) + (Kx.shape[0] if self.max_force else 0)
        eigs = [np.linalg.eig(P["A"] - P["Bu"] @ Kx) for P in self.Ps]
        if any(np.max(lam.real) >= 0 for lam, _ in eigs):
            return np.nan, np.full(theta.size, np.nan), np.full(ng, np.nan), np.full((ng, theta.size), np.nan)
        f, gf = 0.0, np.zeros_like(Kx)
        cons: list[Any] = []
        jac: list[np.ndarray] = []
        for P, J0, (w, bnd), eig in zip(self.Ps, self.J0, self.peaks, eigs, strict=True):
            modal = Modal.of(*eig)
            J, G = h2_cost(P, Kx, self.rho, modal)
            f, gf = f + J / J0, gf + G / J0
            c, gc = damping_constraint(P, Kx, self.min_damping, self.beta, eig)
            cons.append([c + MARGIN * 0.1])
            jac.append(gc.reshape(1, -1))
            if w.size:
                v, gv = peak_constraints(P, Kx, w, bnd, modal)
                cons.append(v + MARGIN)
                jac.append(gv.reshape(w.size, -1))
        if self.max_force is not None:
            v, gv = force_constraints(self.Ps[0], Kx, self.terms, self.max_force)
            cons.append(v + MARGIN)
            jac.append(gv.reshape(Kx.shape[0], -1))
        s = np.tile(self.scale, Kx.shape[0])
        return f, gf.ravel() * s, np.concatenate(cons), np.vstack(jac) * s[None, :]


def feasible(f: float, g: np.ndarray) -> bool:
    """Every constraint of :meth:`H2Problem.values` met: its value ≤ the smallest margin it carries
    (IPOPT's tolerance, 1e-8, is below the margins, so IPOPT's converged point passes)."""
    return bool(np.isfinite(f) and np.all(g <= 0.1 * MARGIN))


class _Tracked:
    """Caches the last point (IPOPT asks for values and gradients separately) and keeps the best
    feasible point seen, checked by :meth:`H2Problem.values` itself."""

    def __init__(self, prob: H2Problem) -> None:
        self.prob = prob
        self.x: np.ndarray | None = None
        self.out: tuple = ()
        self.best: tuple[float, np.ndarray] | None = None

    def __call__(self, x: np.ndarray) -> tuple:
        if self.x is None or not np.array_equal(x, self.x):
            self.x, self.out = x.copy(), self.prob.values(x)
            f, _, g, _ = self.out
            if feasible(f, g) and (self.best is None or f < self.best[0]):
                self.best = (float(f), x.copy())
        return self.out


def _check_args(min_damping: float, control_weight: float, max_force: float | None, gain_bound: float,
                peak_reduction_db: float | None, peak_band: float, peak_points: int) -> None:
    if not (0 <= min_damping < 0.9):
        raise InputError("min_damping", f"must be in [0, 0.9), got {min_damping}")
    if not (np.isfinite(control_weight) and control_weight > 0):
        raise InputError("control_weight", f"must be > 0 m^2/N^2, got {control_weight}")
    if max_force is not None and (not np.isfinite(max_force) or max_force <= 0):
        raise InputError("max_force", f"must be > 0 N, got {max_force}")
    if not (np.isfinite(gain_bound) and gain_bound > 0):
        raise InputError("gain_bound", f"must be > 0, got {gain_bound}")
    if peak_reduction_db is not None and not (np.isfinite(peak_reduction_db) and 0 <= peak_reduction_db <= 200):
        raise InputError("peak_reduction_db", f"must be in [0, 200] dB or None, got {peak_reduction_db}")
    if not (0 < peak_band < 0.5) or int(peak_points) < 1:
        raise InputError("peak_band", f"need 0 < peak_band < 0.5 and peak_points >= 1, got {peak_band}, {peak_points}")


def design_plants(plant: Plant, robust: Sequence[Plant]) -> tuple[list, list]:
    """``(measurements, [split(p) for p in plant + robust])``; InputError on mismatched signals or feedthrough."""
    meas = platform_measurements(plant)
    plants = [plant] + list(robust)
    for i, p in enumerate(plants[1:]):
        if p.controls != plant.controls or p.disturbances != plant.disturbances or \
                [m for m in p.measurements if m.startswith("s_")] != meas:
            raise InputError(f"robust[{i}]", "must have the same controls, disturbances and sensors as the plant")
    Ps = [split(p, meas) for p in plants]
    for P in Ps:
        if np.any(P["Dzd"]) or np.any(P["Dzu"]) or np.any(P["Dyd"]):
            raise InputError("performance", "the H2 design needs performance and measured outputs without feedthrough")
    return meas, Ps


def peak_targets(Ps: Sequence[dict], peak_reduction_db: float | None, band: float, points: int) -> tuple:
    """Per plant ``(ω, b)``: the constrained frequencies (1/s) and bounds on ``‖T_zd‖_F²`` (m²/N²)."""
    out = []
    offs = np.linspace(-band, band, int(points)) if int(points) > 1 else np.zeros(1)
    for P in Ps:
        if peak_reduction_db is None:
            out.append((np.zeros(0), np.zeros(0)))
            continue
        pk = open_loop_peaks(P, band)
        out.append((np.array([wk * (1 + o) for wk, _ in pk for o in offs]),
                    np.array([(s * 10 ** (-peak_reduction_db / 20)) ** 2 for _, s in pk for _ in offs])))
    return tuple(out)


def _infeasible(prob: H2Problem, x: np.ndarray, status: str, peak_reduction_db: float | None) -> InputError:
    Kx = prob.gain(x)
    zs = min(min_damping_ratio(P["A"] - P["Bu"] @ Kx) for P in prob.Ps)
    what = f"every closed-loop damping ratio >= {prob.min_damping:g}"
    if peak_reduction_db is not None:
        what += f", every resonance peak {peak_reduction_db:g} dB lower"
    if prob.max_force is not None:
        what += f", actuator forces <= {prob.max_force:g} N"
    return InputError("max_force" if prob.max_force is not None else "min_damping",
                      f"no static state feedback within the gain bounds meets {what} on every plant "
                      f"(IPOPT: {status}; last point: min damping {zs:.4f})")


def h2_design(plant: Plant, robust: Sequence[Plant] = (), min_damping: float = 0.10,
              control_weight: float = DEFAULT_CONTROL_WEIGHT, max_force: float | None = None, loads: Any = None,
              peak_reduction_db: float | None = None, peak_band: float = 0.03, peak_points: int = 5,
              gain_bound: float = 3.0, max_iter: int = 100) -> Design:
    r"""Robust H2 static output feedback ``u = −K y`` on platform-point sensors (module docstring).

    Parameters
    ----------
    plant : Plant
        With sensors ``("platform_point", "platform_point_rate")`` at three non-collinear points and
        performance outputs without feedthrough (e.g. ``performance=("points",)``, m). The plant's
        own open loop (with its structural damping) is the reference of the peak constraints.
    robust : sequence of Plant
        Further plants (same signals), e.g. other shell masses; all share the gain and constraints.
    min_damping : float
        Smallest damping ratio allowed for every closed-loop eigenvalue of every plant.
    control_weight : float
        ``ρ`` in m²/N² (force penalty of the H2 objective).
    max_force : float, optional
        Limit (N) on each actuator's steady-state peak force under ``loads`` (nominal plant).
    loads : Loads, optional
        Loads on the disturbance inputs (needed with ``max_force``).
    peak_reduction_db : float or None
        Required reduction (dB, 0 … 200) of every open-loop resonance peak of ``T_zd``, every plant.
    peak_band, peak_points : float, int
        Relative half-width of the band around each resonance and number of constrained frequencies.
    gain_bound : float
        ``|K_x − K_x⁽⁰⁾|_ij ≤ gain_bound · s_j`` with ``s_j`` the largest ``|K_x⁽⁰⁾|`` of column ``j``.
    max_iter : int
        IPOPT iterations.

    Returns
    -------
    Design
        ``structure="static"``, ``objective="h2"``; ``controller`` has no states and ``D = −K``;
        ``status`` is IPOPT's return status (with a note when the best feasible point seen is
        returned instead of IPOPT's last point), ``iterations`` its iteration count.

    Raises
    ------
    InputError
        Missing sensors, bad parameters, or an infeasible problem (one line, no solver output).
    """
    t0 = time.perf_counter()
    _check_args(min_damping, control_weight, max_force, gain_bound, peak_reduction_db, peak_band, peak_points)
    if max_force is not None and loads is None:
        raise InputError("loads", "a force limit needs the loads the forces respond to")
    meas, Ps = design_plants(plant, robust)
    rho = float(control_weight)
    K0, alpha, z_start = warm_start(Ps, rho, min_damping)
    scale = np.maximum(np.max(np.abs(K0), axis=0), 1e-12 * np.max(np.abs(K0)))
    terms = load_terms(loads, plant.disturbances) if loads is not None else None
    prob = H2Problem(tuple(Ps), K0, scale, rho, float(min_damping),
                     peak_targets(Ps, peak_reduction_db, peak_band, peak_points),
                     tuple(h2_cost(P, K0, rho)[0] for P in Ps), max_force, terms)
    fun = _Tracked(prob)
    bound = np.full(K0.size, float(gain_bound))
    res = ipopt_minimize(fun, np.zeros(K0.size), -bound, bound, max_iter=max_iter)
    status = res.status
    f_end, _, g_end, _ = prob.values(res.x)
    if feasible(f_end, g_end):
        x = res.x
    elif fun.best is not None:
        x = fun.best[1]
        status += " (IPOPT's last point infeasible: returned the best feasible point it evaluated)"
    else:
        raise _infeasible(prob, res.x, status, peak_reduction_db)
    Kx = prob.gain(x)
    Kmat = Kx @ np.linalg.pinv(Ps[0]["Cy"])
    zetas = [min_damping_ratio(P["A"] - P["Bu"] @ Kx) for P in Ps]
    nd = Ps[0]["Bd"].shape[1]
    forces = peak_force_bound(Ps[0]["A"] - Ps[0]["Bu"] @ Kx, Ps[0]["Bd"], -Kx, np.zeros((K0.shape[0], nd)),
                              plant.disturbances, loads) if loads is not None else np.full(K0.shape[0], np.nan)
    gains = {"K": Kmat.tolist(), "K_state": Kx.tolist(), "K_start": K0.tolist(), "alpha": alpha,
             "unit": "N/m, N.s/m", "control_weight": rho}
    return Design(static_controller(Kmat, meas, plant.controls), "static", "h2", gains, float(min(zetas)),
                  float(min_damping), tuple(h2_norm(P["A"] - P["Bu"] @ Kx, P["Bd"], P["Cz"]) for P in Ps),
                  tuple(float(v) for v in forces), res.iterations, time.perf_counter() - t0, status,
                  float(z_start), success=res.success)
