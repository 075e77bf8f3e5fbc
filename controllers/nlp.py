r"""Shared numerical pieces of the controller designs: closed-loop checks in numpy, the CasADi
building blocks of the eigenpair NLP, the trust-region rounds, and IPOPT on a problem whose
values and gradients are computed in numpy.

Everything here is public and used by :mod:`controllers.decentralised`, :mod:`controllers.static`,
:mod:`controllers.dynamic` and :mod:`controllers.h2`; SI units throughout (pulsations in 1/s,
forces in N).
"""
from __future__ import annotations

import contextlib
import os
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np
import scipy.linalg as sla

from vibmodel.errors import InputError

from .closedloop import closed_loop_matrices

Matrices = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]


# ------------------------------------------------------------------------------------- loads
@dataclass(frozen=True)
class LoadTerms:
    """Loads aligned with a plant's disturbance inputs: ``d(t) = f0 + Σ_k amp_k e_{i_k} sin(ω_k t)``.

    Attributes
    ----------
    constant : ndarray
        ``f0`` per disturbance input (N).
    sinusoids : tuple of (int, float, float)
        ``(input index, amplitude N, ω 1/s)``.
    """

    constant: np.ndarray
    sinusoids: tuple[tuple[int, float, float], ...]


def load_terms(loads: Any, disturbances: Sequence[str]) -> LoadTerms:
    """Align ``loads`` with the plant's ``disturbances`` (names); InputError on an unknown input.

    ``loads`` is a :class:`vibmodel.system.Loads` (per input a constant and sinusoids, eq. 29 form)
    or any object with ``constant`` ``{input: N}`` and ``sinusoids`` ``((input, N, 1/s), …)``.
    """
    dist = list(disturbances)

    def index(name: str) -> int:
        if name not in dist:
            raise InputError("loads", f"unknown disturbance {name!r}; the plant has {dist}")
        return dist.index(name)

    f0 = np.zeros(len(dist))
    sins: list[tuple[int, float, float]] = []
    if hasattr(loads, "inputs"):
        for ld in loads.inputs:
            k = index(ld.name)
            f0[k] += float(ld.constant)
            sins.extend((k, float(s.amplitude), float(s.omega)) for s in ld.sinusoids)
    else:
        for name, value in loads.constant.items():
            f0[index(name)] += float(value)
        sins.extend((index(name), float(a), float(w)) for name, a, w in loads.sinusoids)
    return LoadTerms(f0, tuple(sins))


# ------------------------------------------------------------------------------ numpy checks
def min_damping_ratio(A: np.ndarray) -> float:
    """Smallest damping ratio ``−Re λ / |λ|`` of the eigenvalues of ``A`` (real poles: ±1).

    Examples
    --------
    >>> round(min_damping_ratio(np.array([[0.0, 1.0], [-100.0, -2.0]])), 6)
    0.1
    """
    ev = np.linalg.eigvals(np.asarray(A, dtype=float))
    ev = ev[np.abs(ev) > 1e-9 * max(1.0, np.max(np.abs(ev)))]
    return float(np.min(-ev.real / np.abs(ev))) if ev.size else 1.0


def h2_norm(Acl: np.ndarray, Bcl: np.ndarray, Cz: np.ndarray) -> float:
    """H2 norm of ``(A, B, C, 0)`` by the controllability Gramian ``A W + W Aᵀ + B Bᵀ = 0``."""
    W = sla.solve_continuous_lyapunov(Acl, -Bcl @ Bcl.T)
    return float(np.sqrt(max(np.trace(Cz @ W @ Cz.T), 0.0)))


def peak_force_bound(Acl: np.ndarray, Bcl: np.ndarray, Cu: np.ndarray, Du: np.ndarray,
                     disturbances: Sequence[str], loads: Any) -> np.ndarray:
    r"""Steady-state peak bound of each actuator force under ``loads`` (N).

    ``û_i = Σ_k |T_{u_i d_k}(jω_k)| F_k + |T_{u d}(0) f_0|_i`` with ``T = C_u (jωI − A)⁻¹ B + D_u``:
    the largest value the sum of the harmonic responses can take.
    """
    Acl, Bcl, Cu, Du = (np.asarray(x, dtype=float) for x in (Acl, Bcl, Cu, Du))
    terms = load_terms(loads, disturbances)
    total = np.zeros(Cu.shape[0])
    if np.any(terms.constant):
        total += np.abs((Cu @ np.linalg.solve(-Acl, Bcl) + Du) @ terms.constant)
    for k, amp, w in terms.sinusoids:
        T = Cu @ np.linalg.solve(1j * w * np.eye(Acl.shape[0]) - Acl, Bcl[:, k]) + Du[:, k]
        total += np.abs(T) * abs(amp)
    return total


def evaluate(Ps: Sequence[dict], mats: Matrices, objective: str, min_damping: float, max_force: float | None,
             loads: Any, disturbances: Sequence[str]) -> tuple[bool, float, float]:
    """Numpy check of a controller: ``(feasible, score, ζ_min)``; the score is minimised
    (``−ζ_min`` for min-damping, ``Σ_p ‖T_zd‖²_H2`` for h2, both over every plant)."""
    zs, J = [], 0.0
    for i, P in enumerate(Ps):
        Acl, Bcl, Czcl, _, Cu, Du = closed_loop_matrices(P, *mats)
        if not np.all(np.isfinite(Acl)):
            return False, np.inf, -np.inf
        if np.max(np.linalg.eigvals(Acl).real) >= 0:
            return False, np.inf, min_damping_ratio(Acl)
        zs.append(min_damping_ratio(Acl))
        if i == 0 and max_force is not None and \
                np.max(peak_force_bound(Acl, Bcl, Cu, Du, disturbances, loads)) > max_force * (1 + 1e-9):
            return False, np.inf, min(zs)
        if objective == "h2":
            J += h2_norm(Acl, Bcl, Czcl) ** 2
    z = min(zs)
    if objective == "h2":
        return z >= min_damping - 1e-9, (J if z >= min_damping - 1e-9 else np.inf), z
    return True, -z, z


# ----------------------------------------------------------------------- CasADi expressions
@contextlib.contextmanager
def quiet() -> Iterator[None]:
    """Silence anything the native solver writes on the C-level stdout/stderr."""
    fds = []
    try:
        for fd in (1, 2):
            fds.append((fd, os.dup(fd)))
        null = os.open(os.devnull, os.O_WRONLY)
        for fd, _ in fds:
            os.dup2(null, fd)
        os.close(null)
        yield
    finally:
        for fd, saved in fds:
            os.dup2(saved, fd)
            os.close(saved)


def as_casadi(m: Any) -> Any:
    """``m`` unchanged if symbolic, else a ``casadi.DM``."""
    return m if isinstance(m, (ca.MX, ca.SX)) else ca.DM(m)


def closed_loop_casadi(P: dict, Ac: Any, Bc: Any, Cc: Any, Dc: Any) -> tuple[Any, Any, Any, Any, Any]:
    """``(A_cl, B_cl, C_zcl, C_u, D_u)`` as CasADi expressions (see :mod:`controllers.closedloop`)."""
    A, Bd, Bu, Cy, Cz = (ca.DM(P[k]) for k in ("A", "Bd", "Bu", "Cy", "Cz"))
    Dyd, Dzu = ca.DM(P["Dyd"]), ca.DM(P["Dzu"])
    nc = Ac.shape[0]
    top = ca.horzcat(A + Bu @ Dc @ Cy, Bu @ Cc)
    Acl = ca.vertcat(top, ca.horzcat(Bc @ Cy, Ac)) if nc else top[:, :A.shape[0]]
    Bcl = ca.vertcat(Bd + Bu @ Dc @ Dyd, Bc @ Dyd) if nc else Bd + Bu @ Dc @ Dyd
    Cu = ca.horzcat(Dc @ Cy, Cc) if nc else Dc @ Cy
    Czcl = ca.horzcat(Cz, ca.DM.zeros(Cz.shape[0], nc)) + Dzu @ Cu
    return Acl, Bcl, Czcl, Cu, Dc @ Dyd


def harmonic_gain(Acl: Any, Bcl: Any, Cu: Any, Du: Any, w: float) -> tuple[Any, Any]:
    """``T(jω) = C_u (jωI − A)⁻¹ B + D_u`` as (real, imaginary) CasADi expressions (ω = 0: real only)."""
    n = Acl.shape[0]
    if w == 0:
        return Cu @ ca.solve(-Acl, Bcl) + Du, ca.DM.zeros(Du.shape)
    Ident = ca.DM.eye(n)
    Mbig = ca.vertcat(ca.horzcat(-Acl, -w * Ident), ca.horzcat(w * Ident, -Acl))
    X = ca.solve(Mbig, ca.vertcat(Bcl, ca.DM.zeros(Bcl.shape)))
    return Cu @ X[:n, :] + Du, Cu @ X[n:, :]


def force_expr(Acl: Any, Bcl: Any, Cu: Any, Du: Any, disturbances: Sequence[str], loads: Any) -> Any:
    """Vector of ``û_i`` (CasADi), the steady-state peak bound of each actuator force (N)."""
    terms = load_terms(loads, disturbances)
    tot: Any = 0
    if np.any(terms.constant):
        Tr, _ = harmonic_gain(Acl, Bcl, Cu, Du, 0.0)
        tot = tot + ca.sqrt((Tr @ ca.DM(terms.constant)) ** 2 + 1e-12)
    for k, amp, w in terms.sinusoids:
        Tr, Ti = harmonic_gain(Acl, Bcl[:, k], Cu, Du[:, k], w)
        tot = tot + abs(amp) * ca.sqrt(Tr ** 2 + Ti ** 2 + 1e-12)
    return tot


def _complex_pair(opti: Any, An: Any, lam: complex, v0: np.ndarray, t_var: Any) -> None:
    N = v0.size
    c = np.conj(v0) / np.vdot(v0, v0).real
    sg, om = opti.variable(), opti.variable()
    vr, vi = opti.variable(N), opti.variable(N)
    opti.set_initial(sg, lam.real)
    opti.set_initial(om, lam.imag)
    opti.set_initial(vr, v0.real)
    opti.set_initial(vi, v0.imag)
    opti.subject_to(An @ vr - sg * vr + om * vi == 0)
    opti.subject_to(An @ vi - sg * vi - om * vr == 0)
    cr, ci = ca.DM(c.real).T, ca.DM(c.imag).T
    opti.subject_to(cr @ vr - ci @ vi == 1)          # Σ c_k v_k = 1 (complex), c = conj(v0)/|v0|²
    opti.subject_to(cr @ vi + ci @ vr == 0)
    opti.subject_to(om >= 0)
    opti.subject_to(-sg >= t_var * ca.sqrt(sg * sg + om * om))


def _real_eigen(opti: Any, An: Any, lam: complex, v0: np.ndarray) -> None:
    sg, vr = opti.variable(), opti.variable(v0.size)
    v = np.real(v0)
    opti.set_initial(sg, lam.real)
    opti.set_initial(vr, v)
    opti.subject_to(An @ vr - sg * vr == 0)
    opti.subject_to(ca.DM(v / (v @ v)).T @ vr == 1)
    opti.subject_to(sg <= -1e-6)


def add_eigen_constraints(opti: Any, Acl: Any, A0: np.ndarray, omega_ref: float, t_var: Any) -> None:
    r"""Track every closed-loop eigenpair as NLP variables: ``(A − λI) v = 0``, ``cᴴ v = 1``.

    For a complex pair ``λ = ω_r(σ + jω)``, ``v = v_r + j v_i`` (real and imaginary parts as
    variables) the constraints are smooth where the eigenvalue is simple, and the damping ratio
    ``ζ = −σ/√(σ² + ω²) ≥ t`` enters as a smooth inequality; real eigenvalues get ``σ < 0``.
    No eigen-decomposition is done inside CasADi. ``A0`` is the numeric start of ``Acl``.
    """
    w, V = np.linalg.eig(A0)
    An = Acl / omega_ref
    for k in range(A0.shape[0]):
        lam = w[k] / omega_ref
        if lam.imag < 0:
            continue
        v0 = V[:, k] / V[np.argmax(np.abs(V[:, k])), k]
        if lam.imag > 1e-9 * max(1.0, abs(lam)):
            _complex_pair(opti, An, lam, v0, t_var)
        else:
            _real_eigen(opti, An, lam, v0)


def balanced_eigen_constraints(opti: Any, Acl: Any, A0: np.ndarray, omega_ref: float, t_var: Any) -> None:
    """:func:`add_eigen_constraints` on the diagonally balanced closed loop ``T⁻¹ A T``.

    States of very different units (m, m/s, N) give badly scaled eigenvectors; the balancing
    similarity (``scipy.linalg.matrix_balance`` of the start, fixed during a round) leaves the
    eigenvalues unchanged.
    """
    _, (sc, _) = sla.matrix_balance(A0, permute=False, separate=True)
    Ab0 = (A0 * sc[None, :]) / sc[:, None]
    Ab = ca.DM(np.diag(1.0 / sc)) @ Acl @ ca.DM(np.diag(sc))
    add_eigen_constraints(opti, Ab, Ab0, omega_ref, t_var)


def symmetric_variable(opti: Any, W0: np.ndarray) -> tuple[Any, list[tuple[int, int]]]:
    """A symmetric matrix of NLP variables (its lower triangle), initialised at ``W0``."""
    N = W0.shape[0]
    idx = [(i, j) for j in range(N) for i in range(j, N)]
    wv = opti.variable(len(idx))
    opti.set_initial(wv, [W0[i, j] for i, j in idx])
    Wl = ca.MX.zeros(N, N)
    for k, (i, j) in enumerate(idx):
        Wl[i, j] = wv[k]
    return Wl + Wl.T - ca.diag(ca.diag(Wl)), idx


def h2_expr(opti: Any, P: dict, Acl: Any, Bcl: Any, Czcl: Any, cl0: tuple) -> Any:
    r"""``trace(C W Cᵀ)/J₀`` with ``A W + W Aᵀ + B Bᵀ = 0`` as a linear equality on ``W`` (balanced).

    ``cl0`` is the numeric closed loop of the start, :func:`controllers.closedloop.closed_loop_matrices`.
    """
    if np.any(P["Dzd"]) or np.any(P["Dzu"]):
        raise InputError("performance", "the H2 objective needs performance outputs without feedthrough")
    _, (sc, _) = sla.matrix_balance(cl0[0], permute=False, separate=True)
    Tinv, T = ca.DM(np.diag(1.0 / sc)), ca.DM(np.diag(sc))
    Ab0 = np.diag(1 / sc) @ cl0[0] @ np.diag(sc)
    Bb0 = np.diag(1 / sc) @ cl0[1]
    Cb0 = cl0[2] @ np.diag(sc)
    W0 = sla.solve_continuous_lyapunov(Ab0, -Bb0 @ Bb0.T)
    J0 = max(float(np.trace(Cb0 @ W0 @ Cb0.T)), 1e-300)
    Wm, idx = symmetric_variable(opti, W0 / J0)
    Ab, Bb = Tinv @ Acl @ T, Tinv @ Bcl
    Ew = Ab @ Wm + Wm @ Ab.T + (Bb @ Bb.T) / J0
    opti.subject_to(ca.vertcat(*[Ew[i, j] for i, j in idx]) == 0)
    Cb = Czcl @ T
    return ca.trace(Cb @ Wm @ Cb.T)


# ------------------------------------------------------------------------ trust-region rounds
MatrixMap = Callable[..., Matrices]


@dataclass(frozen=True)
class Problem:
    """What the trust-region rounds optimise: plants, objective, limits (numpy data only).

    Attributes
    ----------
    Ps : tuple of dict
        :func:`controllers.closedloop.split` of every design plant (nominal first).
    objective : str
        ``"min-damping"`` or ``"h2"``.
    min_damping : float
        Damping ratio every closed-loop mode keeps (``"h2"``).
    max_force : float or None
        Force limit (N) under ``loads`` on the nominal plant.
    loads : object
        The loads of :func:`load_terms`.
    disturbances : tuple of str
    omega_ref : float
        Reference pulsation (1/s) scaling the eigenvalues.
    """

    Ps: tuple
    objective: str
    min_damping: float
    max_force: float | None
    loads: Any
    disturbances: tuple
    omega_ref: float

    def evaluate(self, mats: Matrices) -> tuple[bool, float, float]:
        """:func:`evaluate` of ``mats`` on this problem."""
        return evaluate(self.Ps, mats, self.objective, self.min_damping, self.max_force, self.loads,
                        self.disturbances)


@dataclass(frozen=True)
class Refined:
    """Result of :func:`refine`: the parameters, their score and ζ_min, IPOPT iterations, status."""

    theta: np.ndarray
    score: float
    zeta: float
    iterations: int
    status: str


def _round_nlp(prob: Problem, matrices: MatrixMap, centre: np.ndarray, lo: np.ndarray, hi: np.ndarray,
               r: float, z_start: float) -> tuple[Any, Any]:
    opti = ca.Opti()
    th = opti.variable(centre.size)
    opti.set_initial(th, centre)
    opti.subject_to(opti.bounded(np.maximum(lo, centre - r), th, np.minimum(hi, centre + r)))
    mats = matrices(th, ca)
    mats_c = matrices(centre)
    t_var = opti.variable()
    if prob.objective == "h2":
        opti.subject_to(t_var == prob.min_damping)
    else:
        opti.set_initial(t_var, z_start)
    cost: Any = 0
    for ip, P in enumerate(prob.Ps):
        Acl, Bcl, Czcl, Cu, Du = closed_loop_casadi(P, *[as_casadi(m) for m in mats])
        cl0 = closed_loop_matrices(P, *mats_c)
        balanced_eigen_constraints(opti, Acl, cl0[0], prob.omega_ref, t_var)
        if prob.max_force is not None and ip == 0:
            opti.subject_to(force_expr(Acl, Bcl, Cu, Du, prob.disturbances, prob.loads) <= prob.max_force)
        if prob.objective == "h2":
            cost = cost + h2_expr(opti, P, Acl, Bcl, Czcl, cl0)
    opti.minimize(cost if prob.objective == "h2" else -t_var)
    return opti, th


def _run_round(prob: Problem, matrices: MatrixMap, opti: Any, th: Any, best: dict, ipopt: dict) -> tuple[dict, dict]:
    round_best = dict(best)

    def keep(_i: int) -> None:
        x = np.asarray(opti.debug.value(th), dtype=float).ravel()
        okx, sx, zx = prob.evaluate(matrices(x))
        if okx and sx < round_best["score"]:
            round_best.update(theta=x, score=sx, z=zx)

    opti.callback(keep)
    opti.solver("ipopt", {"print_time": False, "error_on_fail": False, "expand": True}, ipopt)
    with quiet():
        try:
            opti.solve()
        except RuntimeError:
            pass
    try:
        st = opti.stats()
        keep(0)
    except RuntimeError:   # the solver stopped before its first iterate (e.g. a NaN at the start)
        st = {"return_status": "solver_error"}
    return round_best, st


def refine(prob: Problem, matrices: MatrixMap, theta0: np.ndarray, lo: Any, hi: Any, radius: float = 3.0,
           rounds: int = 8, max_iter: int = 60, tol: float = 1e-4, hessian: str = "exact", ipopt_tol: float = 1e-8,
           acceptable_tol: float = 1e-5) -> Refined:
    r"""Improve ``θ`` by trust-region rounds of the eigenpair NLP (CasADi/IPOPT).

    Each round re-initialises the eigenpairs at the current best controller (so no eigenpair can
    drift onto another across rounds), bounds ``|θ − θ_c| ≤ r`` (elementwise, ``θ`` scaled so that
    ``r = 1`` is a change of the order of the start's own gains), solves, and keeps the best
    iterate checked with numpy (:func:`evaluate`); ``r`` shrinks by 4 after a round without
    progress. Never worse than ``θ₀``. ``matrices(θ, lib)`` maps parameters to ``(A_c, B_c, C_c, D_c)``.
    """
    theta0 = np.asarray(theta0, dtype=float).ravel()
    lo = np.broadcast_to(np.asarray(lo, dtype=float), theta0.shape)
    hi = np.broadcast_to(np.asarray(hi, dtype=float), theta0.shape)
    ok, s0, z0 = prob.evaluate(matrices(theta0))
    if not ok:
        raise InputError("design", "internal: the start of the refinement is infeasible")
    best: dict[str, Any] = dict(theta=theta0, score=s0, z=z0)
    ipopt = {"print_level": 0, "sb": "yes", "max_iter": int(max_iter), "tol": float(ipopt_tol),
             "acceptable_tol": float(acceptable_tol), "acceptable_iter": 5, "mu_strategy": "adaptive",
             "hessian_approximation": hessian}
    iters, status, r, n_rounds = 0, "start", float(radius), 0
    for _ in range(int(rounds)):
        n_rounds += 1
        opti, th = _round_nlp(prob, matrices, best["theta"], lo, hi, r, best["z"])
        round_best, st = _run_round(prob, matrices, opti, th, best, ipopt)
        iters += int(st.get("iter_count", 0))
        status = str(st.get("return_status", "unknown"))
        gain = best["score"] - round_best["score"]
        if gain > tol * max(abs(best["score"]), 1e-12):
            best = round_best
            continue
        best = round_best if gain > 0 else best
        r /= 4.0
        if r < radius / 20.0:
            break
    return Refined(best["theta"], best["score"], best["z"], iters,
                   f"{status} (last of {n_rounds} rounds; best checked iterate)")


class AffineParam:
    """``θ → (A_c, B_c, C_c, D_c) = M_ref + S ⊙ θ`` (blocks in that order, column-major)."""

    def __init__(self, refs: Sequence[np.ndarray], scales: Sequence[Any]) -> None:
        self.refs = [np.asarray(m, dtype=float) for m in refs]
        self.scales = [np.broadcast_to(np.asarray(s, dtype=float), m.shape).copy() for m, s in zip(self.refs, scales, strict=True)]
        self.sizes = [m.size for m in self.refs]
        self.n = int(sum(self.sizes))

    def __call__(self, theta: Any, lib: Any = np) -> Any:
        out, k = [], 0
        for m, s, sz in zip(self.refs, self.scales, self.sizes, strict=True):
            r, c = m.shape
            if lib is np:
                v = np.reshape(np.asarray(theta, dtype=float).ravel()[k:k + sz], (r, c), order="F")
                out.append(m + s * v)
            elif sz == 0:
                out.append(ca.DM(r, c))
            else:
                out.append(ca.DM(m) + ca.DM(s) * ca.reshape(theta[k:k + sz], r, c))
            k += sz
        return tuple(out)

    def theta(self, mats: Sequence[np.ndarray]) -> np.ndarray:
        """Inverse map (where the scale is non-zero)."""
        return np.concatenate([np.divide(np.asarray(M, float) - m, s, out=np.zeros_like(m), where=s != 0).ravel("F")
                               for M, m, s in zip(mats, self.refs, self.scales, strict=True)])


def static_matrices(K: np.ndarray, nu: int, ny: int) -> Matrices:
    """``(A_c, B_c, C_c, D_c)`` of the static gain ``u = −K y`` (no controller state)."""
    return np.zeros((0, 0)), np.zeros((0, ny)), np.zeros((nu, 0)), -np.asarray(K, dtype=float)


def coordinate_search(score: Callable[[np.ndarray], float], x0: np.ndarray, grid: np.ndarray,
                      sweeps: int = 3) -> np.ndarray:
    """Minimise ``score`` one coordinate at a time over ``grid`` (deterministic, ``sweeps`` passes)."""
    x = np.asarray(x0, dtype=float).copy()
    for _ in range(sweeps):
        for i in range(x.size):
            def at(v: float, i: int = i) -> float:
                t = x.copy()
                t[i] = v
                return score(t)
            x[i] = min(grid, key=at)
    return x


# ------------------------------------------------- IPOPT on numpy values and analytic gradients
class _Values(ca.Callback):
    """``θ → (f, g)`` for IPOPT, computed by ``fun`` in numpy (its Jacobian by ``_Jacobian``)."""

    def __init__(self, fun: Callable, n: int, ng: int, fd_hessian: bool) -> None:
        ca.Callback.__init__(self)
        self.fun, self.n, self.ng, self.fd_hessian = fun, n, ng, fd_hessian
        self.construct("values", {})

    def get_n_in(self) -> int:
        return 1

    def get_n_out(self) -> int:
        return 2

    def get_sparsity_in(self, i: int) -> Any:
        return ca.Sparsity.dense(self.n, 1)

    def get_sparsity_out(self, i: int) -> Any:
        return ca.Sparsity.dense(1, 1) if i == 0 else ca.Sparsity.dense(self.ng, 1)

    def eval(self, arg: Any) -> list:
        f, _, g, _ = self.fun(np.asarray(arg[0], dtype=float).ravel())
        return [ca.DM(f), ca.DM(g)]

    def has_jacobian(self) -> bool:
        return True

    def get_jacobian(self, name: str, inames: Any, onames: Any, opts: Any) -> Any:
        o = dict(opts)
        if self.fd_hessian:       # second derivatives: CasADi differences the analytic first ones
            o.update(enable_fd=True, fd_method="forward")
        self.jac_callback = _Jacobian(self.fun, self.n, self.ng, name, o)   # kept alive with its parent
        return self.jac_callback


class _Jacobian(ca.Callback):
    def __init__(self, fun: Callable, n: int, ng: int, name: str, opts: dict) -> None:
        ca.Callback.__init__(self)
        self.fun, self.n, self.ng = fun, n, ng
        self.construct(name, opts)

    def get_n_in(self) -> int:
        return 3

    def get_n_out(self) -> int:
        return 2

    def get_sparsity_in(self, i: int) -> Any:
        return [ca.Sparsity.dense(self.n, 1), ca.Sparsity.dense(1, 1), ca.Sparsity.dense(self.ng, 1)][i]

    def get_sparsity_out(self, i: int) -> Any:
        return ca.Sparsity.dense(1, self.n) if i == 0 else ca.Sparsity.dense(self.ng, self.n)

    def eval(self, arg: Any) -> list:
        _, gf, _, jg = self.fun(np.asarray(arg[0], dtype=float).ravel())
        return [ca.DM(gf.reshape(1, -1)), ca.DM(jg)]


@dataclass(frozen=True)
class IpoptResult:
    """Outcome of :func:`ipopt_minimize`: the final point, IPOPT's own status and iteration count."""

    x: np.ndarray
    status: str
    success: bool
    iterations: int


def ipopt_minimize(fun: Callable[[np.ndarray], tuple], x0: np.ndarray, lbx: np.ndarray, ubx: np.ndarray,
                   max_iter: int = 100, tol: float = 1e-8) -> IpoptResult:
    r"""``min f(x)`` s.t. ``g(x) ≤ 0``, ``lbx ≤ x ≤ ubx`` by IPOPT, with ``fun`` evaluated in numpy.

    ``fun(x)`` returns ``(f, ∇f, g, ∂g/∂x)`` (analytic first derivatives, NaN where the point is
    not admissible, which IPOPT's line search then avoids); the Hessian of the Lagrangian is the
    forward difference of those gradients (CasADi ``enable_fd``), so IPOPT runs its exact-Newton
    iteration. ``fun`` should cache its last point: IPOPT asks for values and gradients separately.
    """
    x0 = np.asarray(x0, dtype=float).ravel()
    _, _, g0, _ = fun(x0)
    values = _Values(fun, x0.size, int(np.size(g0)), True)
    x = ca.MX.sym("x", x0.size)
    f, g = values(x)
    solver = ca.nlpsol("h2", "ipopt", {"x": x, "f": f, "g": g},
                       {"print_time": False, "error_on_fail": False,
                        "ipopt": {"print_level": 0, "sb": "yes", "max_iter": int(max_iter), "tol": float(tol),
                                  "mu_strategy": "adaptive"}})
    with quiet():
        res = solver(x0=x0, lbx=lbx, ubx=ubx, lbg=-np.inf, ubg=0.0)
    st = solver.stats()
    return IpoptResult(np.asarray(res["x"], dtype=float).ravel(), str(st.get("return_status", "unknown")),
                       bool(st.get("success", False)), int(st.get("iter_count", 0)))
