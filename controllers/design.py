r"""Controller design with CasADi (``casadi.Opti`` + IPOPT), issue 5.

Structures (``u`` actuator forces, ``y`` the collocated measurements ``xi_<a>_dot`` / ``v_<p>``):

* ``"decentralised"`` — one gain ``g_i > 0`` per actuator, ``u_i = −g_i ξ̇_i`` with ``ξ̇_i`` the *true*
  joint rate. For a statically condensed joint (``ξ = H⁻¹(U_aᵀK_fΔ + u)``, see
  :mod:`controllers.plant`) this law reads ``Γ H⁻¹ u̇ + u = −Γ ẏ₀`` with ``ẏ₀`` the measured rate at
  frozen force, i.e. the strictly proper controller ``ẋ_c = −H Γ⁻¹ x_c − H ẏ₀``, ``u = x_c`` — exactly
  a viscous damper ``c_a = g_i`` in the joint (Preumont's integral-force-feedback root locus, poles
  from the free-joint to the locked-joint frequencies). For a point actuator ``u_i = −g_i v_i``.
* ``"static"`` — a full output-feedback matrix, ``u = −K y`` on the measured (frozen-force) joint
  rates. Its diagonal special case is velocity feedback ``u_i = −g_i ẏ_i``; the joint damper of
  ``"decentralised"`` is *not* a static gain (it is first order), so "static ≥ decentralised" is a
  measured fact here, not implied by the structure. Starts: the best diagonal gain of a coordinate
  scan and the best 3 of 200 random matrices (fixed seed, scale ``√(g_i g_j)``, ``g_i = H_ii/ω_ref``).
* ``"dynamic"`` — a proper controller of order ``n_c`` (default: one state per actuator),
  ``ẋ_c = A_c x_c + B_c y``, ``u = C_c x_c + D_c y``, all four matrices free. It contains both other
  structures exactly: the static gain is realised as ``D_c = −K`` with ``C_c = 0`` (the controller
  states, at ``−3·|λ|_max`` or at the decentralised controller's poles, are then unobservable), the
  joint dampers as themselves (padded with such states). Starts: those realisations of the static
  and decentralised designs of the same objective (or ``warm_start``), so it is never worse.

Static, dynamic and decentralised-H2 designs are solved by trust-region rounds (:func:`_refine`):
each round re-initialises every eigenpair at the current best controller (balanced by a diagonal
similarity), bounds the scaled variables to ``|θ − θ_c| ≤ r`` (``r = 3``, shrunk by 4 after a round
without progress), runs IPOPT (exact Hessian, ``expand=True``, adaptive μ, ≤ 60 iterations), and
keeps the best iterate checked with numpy (eigenvalues, force bound, Lyapunov H2).

Objectives:

* ``"min-damping"`` — maximise ``t`` subject to ``ζ_k ≥ t`` for every closed-loop eigenvalue. The
  eigenpairs are NLP variables tied to ``A_cl(θ)`` by the smooth equations ``(A_cl − λ_k I) v_k = 0``,
  ``cᴴ v_k = 1`` (real and imaginary parts), so the max–min is an ordinary smooth NLP (epigraph
  form) — no eigen-decomposition inside CasADi (``eig_symbolic`` is limited to 3×3) and exact, not a
  conservative bound. It is well posed where the eigenvalues stay simple; the result is checked
  afterwards with ``numpy.linalg.eigvals`` / ``control.damp``.
* ``"h2"`` — minimise ``Σ_plants trace(C_z W C_zᵀ)`` with ``A_cl W + W A_clᵀ + B_cl B_clᵀ = 0`` as a
  linear equality constraint on ``W`` (the squared H2 norm from the disturbances to the
  performance outputs, normalised by the initial value), subject to ``ζ_k ≥ min_damping``.

Constraints: gain bounds, a force limit ``û_i ≤ F_max`` with ``û_i = Σ_k |T_{u_i d}(jω_k) F_k| +
|T_{u_i d}(0) F_0|`` (the peak of the steady-state response to the loads, a sum of harmonic
amplitudes), and robustness: several plants (same signals) share the controller and every one must
satisfy the damping constraints. Initial guesses are deterministic (a coarse gain scan, fixed-seed
random matrices, realisations of the simpler designs, or pole placement for a full-order
controller); a design never returns a result worse than its start.
"""
from __future__ import annotations

import contextlib
import os
import time
from dataclasses import dataclass, field

import casadi as ca
import control
import numpy as np
import scipy.linalg as sla

from vibmodel.errors import InputError
from vibmodel.presets.paper import PAPER_OMEGA

from .closedloop import closed_loop_matrices, split

STRUCTURES = ("decentralised", "static", "dynamic")
OBJECTIVES = ("min-damping", "h2")
#: padding poles of a controller realised at a higher order: this factor × the fastest plant pole (1/s)
FAST_POLE_FACTOR = 3.0


@dataclass(frozen=True)
class HarmonicLoads:
    """Loads as constants plus sinusoids on named disturbance inputs (eq. 29 form).

    Attributes
    ----------
    constant : dict
        ``{input: value}`` (N).
    sinusoids : tuple of (input, amplitude N, ω 1/s)
    """

    constant: dict
    sinusoids: tuple

    def frequencies(self) -> tuple:
        return tuple(sorted({float(w) for _, _, w in self.sinusoids}))


def paper_loads(omega=PAPER_OMEGA, F0=(1.0, 2.0, 3.0)) -> HarmonicLoads:
    """Eq. (29): ``F1 = F01 sin ω1t``, ``F2 = F02(1 + sin ω2t)``, ``F3 = F03(1 + sin ω3t + sin ω4t)``."""
    w1, w2, w3, w4 = omega
    return HarmonicLoads({"F2": F0[1], "F3": F0[2]},
                         (("F1", F0[0], w1), ("F2", F0[1], w2), ("F3", F0[2], w3), ("F3", F0[2], w4)))


@dataclass(frozen=True)
class Design:
    """Result of :func:`design`.

    Attributes
    ----------
    controller : control.StateSpace
        Inputs the measurements, outputs the actuator forces ``u_*`` (named).
    structure, objective : str
    gains : dict
        Decentralised gains ``g_i`` (N·s/m), or the matrices (``K`` or ``Ac Bc Cc``) as lists.
    min_damping_ratio : float
        Smallest closed-loop damping ratio over the design plants (from the eigenvalues).
    certificate : float
        The epigraph variable ``t`` at the solution (equals ``min_damping_ratio`` at convergence).
    h2 : tuple
        H2 norm of disturbance → performance for each design plant.
    peak_force : tuple
        ``û_i`` (N) for the nominal plant, steady-state bound under the loads.
    iterations : int
        IPOPT iterations. ``solve_time`` (s) is the whole design time.
    """

    controller: control.StateSpace
    structure: str
    objective: str
    gains: dict
    min_damping_ratio: float
    certificate: float
    h2: tuple
    peak_force: tuple
    iterations: int
    solve_time: float
    status: str
    initial_min_damping: float = 0.0

    def to_dict(self) -> dict:
        return dict(structure=self.structure, objective=self.objective, gains=self.gains,
                    min_damping_ratio=self.min_damping_ratio, certificate=self.certificate,
                    h2=list(self.h2), peak_force=list(self.peak_force), iterations=self.iterations,
                    solve_time=self.solve_time, status=self.status,
                    initial_min_damping=self.initial_min_damping,
                    controller=dict(A=np.asarray(self.controller.A).tolist(), B=np.asarray(self.controller.B).tolist(),
                                    C=np.asarray(self.controller.C).tolist(), D=np.asarray(self.controller.D).tolist(),
                                    inputs=list(self.controller.input_labels),
                                    outputs=list(self.controller.output_labels)))

    def plot(self, plant, ax=None):
        """Closed-loop poles of ``plant`` with this controller in the s-plane (returns the axes)."""
        import matplotlib.pyplot as plt
        from .closedloop import closed_loop
        ax = ax or plt.figure().gca()
        ev = np.linalg.eigvals(np.asarray(closed_loop(plant, self.controller).A))
        ax.plot(ev.real, ev.imag, "x")
        ax.set_xlabel("Re s (1/s)")
        ax.set_ylabel("Im s (1/s)")
        ax.grid(True)
        return ax


# ---------------------------------------------------------------------------------------------
def min_damping_ratio(A) -> float:
    """Smallest damping ratio ``−Re λ / |λ|`` of the eigenvalues of ``A`` (real poles: ±1)."""
    ev = np.linalg.eigvals(np.asarray(A, dtype=float))
    ev = ev[np.abs(ev) > 1e-9 * max(1.0, np.max(np.abs(ev)))]
    return float(np.min(-ev.real / np.abs(ev))) if ev.size else 1.0


def collocated_measurements(plant) -> list:
    """For each control ``u_<a>``: ``xi_<a>_dot`` (joint) or ``v_<a>`` (point) — must be measured."""
    from .actuators import JointActuator
    out = []
    for u, a in zip(plant.controls, plant.actuators):
        name = f"xi_{a.label}_dot" if isinstance(a, JointActuator) else f"v_{a.label}"
        if name not in plant.measurements:
            raise InputError("sensors", f"collocated feedback of {u} needs the measurement {name!r}; "
                             f"build the plant with sensors=('joint_rate',) or ('point_rate',)")
        out.append(name)
    return out


class _Param:
    """Decentralised parametrisation ``θ = log(g/g_ref) → (A_c, B_c, C_c, D_c)`` (joint dampers, point velocity feedback)."""

    def __init__(self, structure, plant, meas, order, omega_ref, bounds):
        from .actuators import JointActuator
        self.structure = structure
        self.nu = len(plant.controls)
        self.ny = len(meas)
        H = np.asarray(plant.actuator_stiffness, dtype=float)
        self.joint = [isinstance(a, JointActuator) for a in plant.actuators]
        for i, (a, j) in enumerate(zip(plant.actuators, self.joint)):
            if j and H[i, i] <= 0:
                raise InputError(f"actuators.{a.label}", "decentralised joint feedback needs an undamped joint "
                                 "actuator (statically condensed coordinate)")
        self.H = H
        mref = float(np.max(np.abs(np.diag(plant.model.mass)))) if plant.model is not None else 1.0
        self.gref = np.array([H[i, i] / omega_ref if j else mref * omega_ref for i, j in enumerate(self.joint)])
        self.omega_ref = omega_ref
        lo, hi = bounds
        self.lo, self.hi = lo, hi
        self.order = order
        self.n = self.nu      # one gain per actuator (static / dynamic: see _Affine)

    # decentralised ---------------------------------------------------------------------------
    def decentralised(self, g, lib=np):
        """Controller matrices for gains ``g`` (numpy or casadi)."""
        J = [i for i, j in enumerate(self.joint) if j]
        nc = len(J)
        Hj = self.H[np.ix_(J, J)]
        if lib is np:
            g = np.asarray(g, dtype=float)
            Ac = -Hj @ np.diag(1.0 / g[J]) if nc else np.zeros((0, 0))
            Bc = np.zeros((nc, self.ny)); Cc = np.zeros((self.nu, nc)); Dc = np.zeros((self.nu, self.ny))
            for k, i in enumerate(J):
                Bc[:, i] = -Hj[:, k]
                Cc[i, k] = 1.0
            for i in range(self.nu):
                if not self.joint[i]:
                    Dc[i, i] = -g[i]
            return Ac, Bc, Cc, Dc
        Ac = ca.mtimes(ca.DM(-Hj), ca.diag(ca.vertcat(*[1.0 / g[i] for i in J]))) if nc else ca.DM(0, 0)
        Bc = ca.DM.zeros(nc, self.ny); Cc = ca.DM.zeros(self.nu, nc)
        for k, i in enumerate(J):
            Bc[:, i] = -Hj[:, k]
            Cc[i, k] = 1.0
        Dc = ca.MX.zeros(self.nu, self.ny) if isinstance(g, ca.MX) else ca.SX.zeros(self.nu, self.ny)
        for i in range(self.nu):
            if not self.joint[i]:
                Dc[i, i] = -g[i]
        return Ac, Bc, Cc, Dc

    def matrices(self, theta, lib=np):
        """``(A_c, B_c, C_c, D_c)`` for the parameter vector ``θ``."""
        if self.structure == "decentralised":
            g = (np.exp(theta) if lib is np else ca.exp(theta)) * self.gref
            return self.decentralised(g, lib)
        raise ValueError(f"_Param parametrises the decentralised structure only, got {self.structure!r}")

    def gains(self, theta) -> dict:
        th = np.asarray(theta, dtype=float).ravel()
        if self.structure == "decentralised":
            return {"g": (np.exp(th) * self.gref).tolist(), "unit": "N.s/m"}
        raise ValueError(f"_Param parametrises the decentralised structure only, got {self.structure!r}")


def _cl_casadi(P, Ac, Bc, Cc, Dc):
    A, Bd, Bu, Cy, Cz = (ca.DM(P[k]) for k in ("A", "Bd", "Bu", "Cy", "Cz"))
    Dyd, Dzu = ca.DM(P["Dyd"]), ca.DM(P["Dzu"])
    top = ca.horzcat(A + Bu @ Dc @ Cy, Bu @ Cc)
    bot = ca.horzcat(Bc @ Cy, Ac)
    Acl = ca.vertcat(top, bot) if Ac.shape[0] else top[:, :A.shape[0]]
    Bcl = ca.vertcat(ca.DM(P["Bd"]) + Bu @ Dc @ Dyd, Bc @ Dyd) if Ac.shape[0] else Bd + Bu @ Dc @ Dyd
    Cu = ca.horzcat(Dc @ Cy, Cc) if Ac.shape[0] else Dc @ Cy
    Du = Dc @ Dyd
    nc = Ac.shape[0]
    Czcl = ca.horzcat(Cz, ca.DM.zeros(Cz.shape[0], nc)) + Dzu @ Cu
    return Acl, Bcl, Czcl, Cu, Du


def _np(x):
    return np.asarray(ca.DM(x), dtype=float) if not isinstance(x, np.ndarray) else x


def _vech_lower(n):
    return [(i, j) for j in range(n) for i in range(j, n)]


def _rotated(A, s):
    c = ca.sqrt(1 - s * s) if not isinstance(s, float) else np.sqrt(1 - s * s)
    if isinstance(A, np.ndarray):
        return np.block([[c * A, -s * A], [s * A, c * A]])
    return ca.vertcat(ca.horzcat(c * A, -s * A), ca.horzcat(s * A, c * A))


@contextlib.contextmanager
def _quiet():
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


def _harmonic_gain(Acl, Bcl, Cu, Du, w):
    """``T(jω) = Cu (jωI − A)⁻¹ B + Du`` as (real, imag) casadi expressions (ω = 0: real only)."""
    n = Acl.shape[0]
    if w == 0:
        X = ca.solve(-Acl, Bcl)
        return Cu @ X + Du, ca.DM.zeros(Du.shape)
    I = ca.DM.eye(n)
    Mbig = ca.vertcat(ca.horzcat(-Acl, -w * I), ca.horzcat(w * I, -Acl))
    X = ca.solve(Mbig, ca.vertcat(Bcl, ca.DM.zeros(Bcl.shape)))
    Xr, Xi = X[:n, :], X[n:, :]
    return Cu @ Xr + Du, Cu @ Xi


def peak_force_bound(Acl, Bcl, Cu, Du, disturbances, loads: HarmonicLoads) -> np.ndarray:
    """Numeric ``û_i = Σ_k |T_{u_i d_k}(jω_k)| F_k + |T_{u d}(0) F_0|_i`` (N), see module docstring."""
    Acl, Bcl, Cu, Du = (np.asarray(x, dtype=float) for x in (Acl, Bcl, Cu, Du))
    dist = list(disturbances)
    total = np.zeros(Cu.shape[0])
    f0 = np.array([loads.constant.get(d, 0.0) for d in dist])
    if np.any(f0):
        total += np.abs((Cu @ np.linalg.solve(-Acl, Bcl) + Du) @ f0)
    for name, amp, w in loads.sinusoids:
        if name not in dist:
            raise InputError("loads", f"unknown disturbance {name!r}; the plant has {dist}")
        k = dist.index(name)
        T = Cu @ np.linalg.solve(1j * w * np.eye(Acl.shape[0]) - Acl, Bcl[:, k]) + Du[:, k]
        total += np.abs(T) * abs(amp)
    return total


def _h2(Acl, Bcl, Cz):
    W = sla.solve_continuous_lyapunov(Acl, -Bcl @ Bcl.T)
    return float(np.sqrt(max(np.trace(Cz @ W @ Cz.T), 0.0)))


def _add_eigen_constraints(opti, Acl, A0, omega_ref, t_var):
    r"""Track every closed-loop eigenpair as NLP variables: ``(A − λI) v = 0``, ``cᴴ v = 1``.

    For a complex pair ``λ = ω_r(σ + jω)``, ``v = v_r + j v_i`` (real and imaginary parts as
    variables) the constraints are smooth where the eigenvalue is simple, and the damping ratio
    ``ζ = −σ/√(σ² + ω²) ≥ t`` enters as a smooth inequality; real eigenvalues get ``σ ≤ −t·|σ|``
    (i.e. ``σ < 0``). No eigen-decomposition is done inside CasADi.
    """
    w, V = np.linalg.eig(A0)
    N = A0.shape[0]
    An = Acl / omega_ref
    for k in range(N):
        lam = w[k] / omega_ref
        if lam.imag < 0:
            continue
        v0 = V[:, k]
        v0 = v0 / v0[np.argmax(np.abs(v0))]
        c = np.conj(v0) / np.vdot(v0, v0).real
        if lam.imag > 1e-9 * max(1.0, abs(lam)):
            sg, om = opti.variable(), opti.variable()
            vr, vi = opti.variable(N), opti.variable(N)
            opti.set_initial(sg, lam.real); opti.set_initial(om, lam.imag)
            opti.set_initial(vr, v0.real); opti.set_initial(vi, v0.imag)
            opti.subject_to(An @ vr - sg * vr + om * vi == 0)
            opti.subject_to(An @ vi - sg * vi - om * vr == 0)
            cr, ci = ca.DM(c.real).T, ca.DM(c.imag).T
            # cᴴ... with c = conj(v0)/|v0|²:  Σ c_k v_k = 1  (complex)
            opti.subject_to(cr @ vr - ci @ vi == 1)
            opti.subject_to(cr @ vi + ci @ vr == 0)
            opti.subject_to(om >= 0)
            opti.subject_to(-sg >= t_var * ca.sqrt(sg * sg + om * om))
        else:
            sg = opti.variable()
            vr = opti.variable(N)
            v0 = np.real(v0)
            opti.set_initial(sg, lam.real); opti.set_initial(vr, v0)
            opti.subject_to(An @ vr - sg * vr == 0)
            opti.subject_to(ca.DM(v0 / (v0 @ v0)).T @ vr == 1)
            opti.subject_to(sg <= -1e-6)


def _force_expr(Acl, Bcl, Cu, Du, disturbances, loads):
    """Vector of ``û_i`` (casadi) — the steady-state peak bound of each actuator force (N)."""
    dist = list(disturbances)
    f0 = np.array([loads.constant.get(d, 0.0) for d in dist])
    tot = 0
    if np.any(f0):
        Tr, _ = _harmonic_gain(Acl, Bcl, Cu, Du, 0.0)
        tot = tot + ca.sqrt((Tr @ ca.DM(f0)) ** 2 + 1e-12)
    for name, amp, w in loads.sinusoids:
        if name not in dist:
            raise InputError("loads", f"unknown disturbance {name!r}; the plant has {dist}")
        k = dist.index(name)
        Tr, Ti = _harmonic_gain(Acl, Bcl[:, k], Cu, Du[:, k], float(w))
        tot = tot + abs(amp) * ca.sqrt(Tr ** 2 + Ti ** 2 + 1e-12)
    return tot


def _h2_expr(opti, P, Acl, Bcl, Czcl, A0n, cl0):
    r"""``trace(C W Cᵀ) / J₀`` with ``A W + W Aᵀ + B Bᵀ = 0`` as a linear equality on ``W`` (balanced)."""
    if np.any(P["Dzd"]) or np.any(P["Dzu"]):
        raise InputError("performance", "the H2 objective needs performance outputs without feedthrough")
    N = A0n.shape[0]
    _, (sc_, _) = sla.matrix_balance(A0n, permute=False, separate=True)
    Tinv, T = ca.DM(np.diag(1.0 / sc_)), ca.DM(np.diag(sc_))
    Ab0 = np.diag(1 / sc_) @ A0n @ np.diag(sc_)
    Bb0 = np.diag(1 / sc_) @ cl0[1]
    Cb0 = cl0[2] @ np.diag(sc_)
    W0 = sla.solve_continuous_lyapunov(Ab0, -Bb0 @ Bb0.T)
    J0 = max(float(np.trace(Cb0 @ W0 @ Cb0.T)), 1e-300)
    widx = _vech_lower(N)
    wv = opti.variable(len(widx))
    opti.set_initial(wv, [W0[i, j] / J0 for i, j in widx])
    Wm = ca.MX(N, N)
    rows, cols = zip(*widx)
    Wl = ca.MX.zeros(N, N)
    for k, (i, j) in enumerate(widx):
        Wl[i, j] = wv[k]
    Wm = Wl + Wl.T - ca.diag(ca.diag(Wl))
    Ab = Tinv @ Acl @ T
    Bb = Tinv @ Bcl
    Ew = Ab @ Wm + Wm @ Ab.T + (Bb @ Bb.T) / J0
    opti.subject_to(ca.vertcat(*[Ew[i, j] for i, j in widx]) == 0)
    Cb = Czcl @ T
    return ca.trace(Cb @ Wm @ Cb.T)



# ---------------------------------------------------------------------------------------------
# Trust-region rounds: static matrix, dynamic controller, decentralised H2
# ---------------------------------------------------------------------------------------------
def _balanced_eigen_constraints(opti, Acl, A0, omega_ref, t_var):
    """:func:`_add_eigen_constraints` on the diagonally balanced closed loop ``T⁻¹ A T``.

    States of very different units (m, m/s, N) give badly scaled eigenvectors; the balancing
    similarity (``scipy.linalg.matrix_balance`` of the start, fixed during a round) leaves the
    eigenvalues unchanged.
    """
    _, (sc, _) = sla.matrix_balance(A0, permute=False, separate=True)
    Ab0 = (A0 * sc[None, :]) / sc[:, None]
    Ab = ca.DM(np.diag(1.0 / sc)) @ Acl @ ca.DM(np.diag(sc))
    _add_eigen_constraints(opti, Ab, Ab0, omega_ref, t_var)


def _evaluate(Ps, mats, objective, min_damping, max_force, loads, disturbances):
    """Numpy check of a controller: ``(feasible, score, ζ_min)``; score is minimised
    (``−ζ_min`` for min-damping, ``Σ_p ‖T_zd‖²_H2`` for h2, both over every plant)."""
    zs, J = [], 0.0
    for i, P in enumerate(Ps):
        Acl, Bcl, Czcl, _, Cu, Du = closed_loop_matrices(P, *mats)
        if not np.all(np.isfinite(Acl)):
            return False, np.inf, -np.inf
        ev = np.linalg.eigvals(Acl)
        if np.max(ev.real) >= 0:
            return False, np.inf, min_damping_ratio(Acl)
        zs.append(min_damping_ratio(Acl))
        if i == 0 and max_force is not None and \
                np.max(peak_force_bound(Acl, Bcl, Cu, Du, disturbances, loads)) > max_force * (1 + 1e-9):
            return False, np.inf, min(zs)
        if objective == "h2":
            J += _h2(Acl, Bcl, Czcl) ** 2
    z = min(zs)
    if objective == "h2":
        return z >= min_damping - 1e-9, (J if z >= min_damping - 1e-9 else np.inf), z
    return True, -z, z


def _refine(Ps, matrices, theta0, lo, hi, objective, min_damping, max_force, loads, disturbances,
            omega_ref, radius=3.0, rounds=8, max_iter=60, tol=1e-4, hessian="exact", ipopt_tol=1e-8,
            acceptable_tol=1e-5):
    r"""Improve ``θ`` by trust-region rounds of the eigenpair NLP (CasADi/IPOPT).

    Each round re-initialises the eigenpairs at the current best controller (so no eigenpair can
    drift onto another across rounds), bounds ``|θ − θ_c| ≤ r`` (elementwise, ``θ`` scaled so that
    ``r = 1`` is a change of the order of the start's own gains), solves, and keeps the best
    iterate checked with numpy (:func:`_evaluate`); ``r`` shrinks by 4 after a round without
    progress. Returns ``(θ, score, ζ_min, iterations, status)``; never worse than ``θ₀``.
    """
    theta0 = np.asarray(theta0, dtype=float).ravel()
    lo = np.broadcast_to(np.asarray(lo, dtype=float), theta0.shape)
    hi = np.broadcast_to(np.asarray(hi, dtype=float), theta0.shape)
    ok, s0, z0 = _evaluate(Ps, matrices(theta0), objective, min_damping, max_force, loads, disturbances)
    if not ok:
        raise InputError("design", "internal: the start of the refinement is infeasible")
    best = dict(theta=theta0, score=s0, z=z0)
    iters, status, r = 0, "start", float(radius)
    n_rounds = 0
    for _ in range(int(rounds)):
        n_rounds += 1
        centre = best["theta"]
        opti = ca.Opti()
        th = opti.variable(theta0.size)
        opti.set_initial(th, centre)
        opti.subject_to(opti.bounded(np.maximum(lo, centre - r), th, np.minimum(hi, centre + r)))
        mats = matrices(th, ca)
        mats_c = matrices(centre)
        t_var = opti.variable()
        if objective == "h2":
            opti.subject_to(t_var == min_damping)
        else:
            opti.set_initial(t_var, best["z"])
        cost = 0
        for ip, P in enumerate(Ps):
            Acl, Bcl, Czcl, Cu, Du = _cl_casadi(P, *[m if isinstance(m, (ca.MX, ca.SX)) else ca.DM(m) for m in mats])
            cl0 = closed_loop_matrices(P, *mats_c)
            _balanced_eigen_constraints(opti, Acl, cl0[0], omega_ref, t_var)
            if max_force is not None and ip == 0:
                opti.subject_to(_force_expr(Acl, Bcl, Cu, Du, disturbances, loads) <= max_force)
            if objective == "h2":
                cost = cost + _h2_expr(opti, P, Acl, Bcl, Czcl, cl0[0], cl0)
        opti.minimize(cost if objective == "h2" else -t_var)
        round_best = dict(best)

        def keep(_i, th=th, opti=opti, rb=round_best):
            x = np.asarray(opti.debug.value(th), dtype=float).ravel()
            okx, sx, zx = _evaluate(Ps, matrices(x), objective, min_damping, max_force, loads, disturbances)
            if okx and sx < rb["score"]:
                rb.update(theta=x, score=sx, z=zx)

        opti.callback(keep)
        opti.solver("ipopt", {"print_time": False, "error_on_fail": False, "expand": True},
                    {"print_level": 0, "sb": "yes", "max_iter": int(max_iter), "tol": float(ipopt_tol),
                     "acceptable_tol": float(acceptable_tol), "acceptable_iter": 5, "mu_strategy": "adaptive",
                     "hessian_approximation": hessian})
        with _quiet():
            try:
                opti.solve()
            except RuntimeError:
                pass
        try:
            st = opti.stats()
            keep(0)
        except RuntimeError:   # the solver stopped before its first iterate (e.g. a NaN at the start)
            st = {"return_status": "solver_error"}
        iters += int(st.get("iter_count", 0))
        status = str(st.get("return_status", "unknown"))
        gain = best["score"] - round_best["score"]
        if gain > tol * max(abs(best["score"]), 1e-12):
            best = round_best
        else:
            best = round_best if gain > 0 else best
            r /= 4.0
            if r < radius / 20.0:
                break
    return best["theta"], best["score"], best["z"], iters, f"{status} (last of {n_rounds} rounds; best checked iterate)"


class _Affine:
    """``θ → (A_c, B_c, C_c, D_c) = M_ref + S ⊙ θ`` (blocks in that order, column-major)."""

    def __init__(self, refs, scales):
        self.refs = [np.asarray(m, dtype=float) for m in refs]
        self.scales = [np.broadcast_to(np.asarray(s, dtype=float), m.shape).copy() for m, s in zip(self.refs, scales)]
        self.sizes = [m.size for m in self.refs]
        self.n = int(sum(self.sizes))

    def __call__(self, theta, lib=np):
        out, k = [], 0
        for m, s, sz in zip(self.refs, self.scales, self.sizes):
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

    def theta(self, mats):
        """Inverse map (where the scale is non-zero)."""
        return np.concatenate([np.divide(np.asarray(M, float) - m, s, out=np.zeros_like(m), where=s != 0).ravel("F")
                               for M, m, s in zip(mats, self.refs, self.scales)])


def _static_mats(K, nu, ny):
    return np.zeros((0, 0)), np.zeros((0, ny)), np.zeros((nu, 0)), -np.asarray(K, dtype=float)


def _refine_static(Ps, K0, objective, min_damping, max_force, loads, dist, omega_ref, **kw):
    """:func:`_refine` of ``u = −K y`` around ``K0``, scaled by its row × column magnitudes: ``(K, score, ζ, it, status)``."""
    nu, ny = K0.shape
    A0 = np.abs(K0)
    Sk = np.sqrt(np.outer(np.max(A0, axis=1), np.max(A0, axis=0)))
    Sk = np.maximum(Sk, 1e-6 * np.max(Sk))
    par = _Affine(_static_mats(np.zeros((nu, ny)), nu, ny), [1, 1, 1, -Sk])
    th, sc, z, it, st = _refine(Ps, par, par.theta(_static_mats(K0, nu, ny)), -1e6, 1e6, objective, min_damping,
                                max_force, loads, dist, omega_ref, **kw)
    return -par(th)[3], sc, z, it, st


def _static_design(Ps, nu, ny, objective, min_damping, max_force, loads, dist, omega_ref, grid, max_iter,
                   n_random=200, n_starts=3, seed=0, spread=(-3.0, 0.0), gref=None):
    """Full static output feedback ``u = −K y``: ``(K, score, ζ, iterations, status, ζ_start)``.

    Starts (deterministic): the best diagonal gain of a coordinate-sweep scan, and the best
    ``n_starts`` of ``n_random`` random matrices (fixed seed) scaled by it, screened with numpy;
    each is refined by :func:`_refine`; the best result is returned.
    """
    def ev(K):
        return _evaluate(Ps, _static_mats(K, nu, ny), objective, min_damping, max_force, loads, dist)

    g = np.full(nu, np.exp(grid[len(grid) // 2]))
    sq = lambda gg: (ev(np.diag(gg))[1])  # noqa: E731  (minimised)
    g = np.full(nu, np.exp(min(grid, key=lambda v: sq(np.full(nu, np.exp(v))))))
    for _ in range(3):
        for i in range(nu):
            def f(v, i=i):
                gg = g.copy(); gg[i] = np.exp(v)
                return sq(gg)
            g[i] = np.exp(min(grid, key=f))
    K_diag = np.diag(g) if nu == ny else np.eye(nu, ny) * g[:, None]
    S = np.sqrt(np.outer(g, g[:ny] if ny == nu else np.full(ny, np.exp(np.mean(np.log(g))))))
    gr = S if gref is None else np.sqrt(np.outer(gref, gref[:ny] if ny == nu else np.full(ny, np.exp(np.mean(np.log(gref))))))
    rng = np.random.default_rng(seed)
    cands = [K_diag]
    for _ in range(int(n_random)):
        cands.append(gr * rng.standard_normal((nu, ny)) * 10 ** rng.uniform(*spread))
    scored = sorted(((ev(K)[1], i) for i, K in enumerate(cands[1:], 1)))
    n_keep = int(n_starts) if objective == "min-damping" else min(int(n_starts), 1)
    starts = [K_diag] + [cands[i] for s, i in scored[:n_keep] if np.isfinite(s)]
    z_start = ev(K_diag)[2]
    best = None
    iters = 0
    for K0 in starts:
        if not ev(K0)[0]:
            continue
        K, sc, z, it, st = _refine_static(Ps, K0, objective, min_damping, max_force, loads, dist, omega_ref,
                                          max_iter=max_iter)
        iters += it
        if best is None or sc < best[1]:
            best = (K, sc, z, st)
    if best is None:
        z_best = max(ev(K)[2] for K in cands)
        what = f"damping >= {min_damping:g}" if objective == "h2" else "stability"
        if max_force is not None:
            what += f" and forces <= {max_force:g} N"
        raise InputError("min_damping" if max_force is None else "max_force",
                         f"no static gain of the {len(cands)} scanned/random starts gives {what} on every plant "
                         f"(best damping among them {z_best:.4g}); relax the limit")
    return best[0], best[1], best[2], iters, best[3], z_start


def _balanced_realisation(Ac, Bc, Cc):
    """Diagonal similarity making each state's row of ``B_c`` and column of ``C_c`` equally large."""
    rb = np.max(np.abs(Bc), axis=1) if Bc.size else np.ones(Ac.shape[0])
    cc = np.max(np.abs(Cc), axis=0) if Cc.size else np.ones(Ac.shape[0])
    d = np.where((rb > 0) & (cc > 0), np.sqrt(np.divide(cc, rb, out=np.ones_like(rb), where=rb > 0)), 1.0)
    return (Ac * d[:, None]) / d[None, :], Bc * d[:, None], Cc / d[None, :]


def _dynamic_design(Ps, starts, objective, min_damping, max_force, loads, dist, omega_ref, max_iter):
    """Refine the two best feasible ``starts`` (controller matrix tuples of the same order), keep the better."""
    scored = []
    for mats in starts:
        ok, sc, z = _evaluate(Ps, mats, objective, min_damping, max_force, loads, dist)
        if ok:
            scored.append((sc, z, mats))
    if not scored:
        raise InputError("min_damping" if max_force is None else "max_force",
                         "no starting controller (decentralised / static realised) meets the constraints")
    z0 = min(scored, key=lambda s_: s_[0])[1]
    best, iters = None, 0
    for _, _, mats in sorted(scored, key=lambda s_: s_[0])[:2]:      # the two best starts
        out = _refine_dynamic(Ps, mats, objective, min_damping, max_force, loads, dist, omega_ref, max_iter)
        iters += out[3]
        if best is None or out[1] < best[1]:
            best = out
    return best[0], best[1], best[2], iters, best[4], z0


def _refine_dynamic(Ps, mats, objective, min_damping, max_force, loads, dist, omega_ref, max_iter):
    """:func:`_refine` of ``(A_c, B_c, C_c, D_c)`` around ``mats`` (balanced, scaled by its own magnitudes)."""
    Ac, Bc, Cc, Dc = (np.asarray(m, dtype=float) for m in mats)
    Ac, Bc, Cc = _balanced_realisation(Ac, Bc, Cc)
    a = np.maximum(np.abs(np.diag(Ac)), 1e-3 * max(np.max(np.abs(Ac)), omega_ref))
    sA = np.sqrt(np.outer(a, a))
    m = np.maximum(np.max(np.abs(Bc), axis=1), np.max(np.abs(Cc), axis=0))
    m = np.where(m > 0, m, np.sqrt(a * max(np.max(np.abs(Dc)), 1e-12)))
    sB = np.repeat(m[:, None], Bc.shape[1], axis=1)
    sC = np.repeat(m[None, :], Cc.shape[0], axis=0)
    dmag = np.max(np.abs(Dc)) if np.any(Dc) else np.max(m * m / a)
    par = _Affine((Ac, Bc, Cc, Dc), (sA, sB, sC, np.full(Dc.shape, dmag)))
    th, sc, z, it, st = _refine(Ps, par, np.zeros(par.n), -1e3, 1e3, objective, min_damping, max_force, loads,
                                dist, omega_ref, max_iter=max_iter)
    return par(th), sc, z, it, st


def placement_controller(P: dict, target: float, observer_factor: float = 1.5, observer_damping: float = 0.3):
    r"""Full-order observer-based controller (deterministic initial guess of the full-order design).

    State feedback places every open-loop mode ``ω_k`` at damping ``target`` (same ``|λ|``); the
    observer poles sit at ``observer_factor · ω_k`` with damping ``observer_damping``
    (``scipy.signal.place_poles``). Returns ``(A_c, B_c, C_c)`` with ``u = C_c x_c``.
    """
    import warnings
    from scipy.signal import place_poles
    A, Bu, Cy = P["A"], P["Bu"], P["Cy"]
    ev = np.linalg.eigvals(A)
    om = np.sort(np.abs(ev[ev.imag > 0]))
    if 2 * om.size != A.shape[0]:
        raise InputError("structure", "full-order placement needs an open loop made of oscillatory modes only")
    def pair(z, f=1.0):
        r = f * om * (-z + 1j * np.sqrt(1 - z * z))
        return np.concatenate([r, np.conj(r)])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            K = place_poles(A, Bu, pair(target)).gain_matrix
            L = place_poles(A.T, Cy.T, pair(observer_damping, observer_factor)).gain_matrix.T
        except ValueError as exc:
            raise InputError("actuators", f"pole placement impossible (uncontrollable/unobservable mode?): {exc}") from None
    return A - Bu @ K - L @ Cy, L, -K


def design(plant, structure="decentralised", objective="min-damping", order=None, min_damping=0.02,
           max_force=None, loads=None, robust=(), gain_bounds=(1e-4, 1e4),
           max_iter=300, target=0.15, warm_start=()) -> Design:
    r"""Design a controller for ``plant`` with CasADi/IPOPT.

    Parameters
    ----------
    plant : Plant
        From :func:`controllers.plant.plant` with collocated rate sensors.
    structure : {"decentralised", "static", "dynamic"}
        Joint dampers / full static matrix on the joint rates / proper dynamic controller
        (module docstring). Every structure works with both objectives.
    objective : {"min-damping", "h2"}
    order : int, optional
        Order of the dynamic controller (default: number of actuators), any ``>= 1``.
    min_damping : float
        For ``"h2"``: the damping ratio every closed-loop mode must keep (stability margin).
    max_force : float, optional
        Limit (N) on every actuator's steady-state peak force under ``loads``.
    loads : HarmonicLoads, optional
        Default: the paper's eq. (29) loads.
    robust : sequence of Plant
        Extra plants (same signals) the controller must also stabilise with the same certificate.
    gain_bounds : (float, float)
        Bounds on each decentralised gain relative to its reference (``H_ii/ω_ref``, or
        ``m ω_ref`` for point actuators) — dimensionless factors.
    target : float
        Damping ratio of the pole-placement initial guess of a full-order dynamic controller.
    max_iter : int
        IPOPT iterations: of the single solve (decentralised min-damping), or per trust-region
        round, capped at 40 (the other designs, up to 8 rounds — 12 for decentralised H2).
    warm_start : sequence of Design
        ``"dynamic"`` only: designs (any structure, same measurements and controls) whose
        controllers are realised at ``order`` and used as the starts instead of the default ones
        (the decentralised and the static design of the same objective, computed here).

    Returns
    -------
    Design

    Raises
    ------
    InputError
        Unknown structure/objective, missing sensors, or an infeasible problem (e.g. a force limit
        no controller of this structure can meet), with a one-line reason.
    """
    t0 = time.perf_counter()
    warm_start = tuple(warm_start)
    if warm_start and structure != "dynamic":
        raise InputError("warm_start", f"is used by the dynamic structure only, got structure={structure!r}")
    for i, w in enumerate(warm_start):
        if not isinstance(w, Design):
            raise InputError(f"warm_start[{i}]", f"must be a Design, got {type(w).__name__}")
    if structure not in STRUCTURES:
        raise InputError("structure", f"must be one of {list(STRUCTURES)}, got {structure!r}")
    if objective not in OBJECTIVES:
        raise InputError("objective", f"must be one of {list(OBJECTIVES)}, got {objective!r}")
    if max_force is not None and (not np.isfinite(max_force) or max_force <= 0):
        raise InputError("max_force", f"must be > 0 N, got {max_force}")
    if not (0 <= min_damping < 0.9):
        raise InputError("min_damping", f"must be in [0, 0.9), got {min_damping}")
    lo, hi = gain_bounds
    if not (0 < lo < hi):
        raise InputError("gain_bounds", f"must satisfy 0 < low < high, got {gain_bounds}")
    loads = loads or paper_loads()
    meas = collocated_measurements(plant)
    plants = [plant] + list(robust)
    Ps = [split(p, meas) for p in plants]
    for i, p in enumerate(plants[1:]):
        if p.controls != plant.controls or p.disturbances != plant.disturbances:
            raise InputError(f"robust[{i}]", "must have the same controls and disturbances as the plant")
    ev0 = np.linalg.eigvals(Ps[0]["A"])
    omega_ref = float(np.exp(np.mean(np.log(np.abs(ev0[np.abs(ev0) > 1e-9]))))) if np.any(np.abs(ev0) > 1e-9) else 1.0
    if structure == "dynamic":
        order = len(plant.controls) if order is None else int(order)
        if order < 1:
            raise InputError("order", f"must be >= 1, got {order}")
    par = _Param("decentralised", plant, meas, order, omega_ref, gain_bounds)

    # -- deterministic initial guess: coarse scan of the decentralised gains ----------------
    def zeta_of(P, mats):
        return min_damping_ratio(closed_loop_matrices(P, *mats)[0])

    def score(theta):
        mats = par.matrices(theta)
        if max_force is not None:
            Acl, Bcl, _, _, Cu, Du = closed_loop_matrices(Ps[0], *mats)
            if np.max(np.linalg.eigvals(Acl).real) >= 0 or \
                    np.max(peak_force_bound(Acl, Bcl, Cu, Du, plant.disturbances, loads)) > max_force:
                return -1.0
        return min(zeta_of(P, mats) for P in Ps)

    grid = np.log(np.logspace(np.log10(lo), np.log10(hi), 8 * int(round(np.log10(hi / lo))) + 1))
    common = max(grid, key=lambda v: score(np.full(par.nu, v)))
    theta_d = np.full(par.nu, common)
    for _ in range(3):  # coordinate sweeps
        for i in range(par.nu):
            def sc(v, i=i):
                t = theta_d.copy(); t[i] = v
                return score(t)
            theta_d[i] = max(grid, key=sc)
    z_init = score(theta_d)
    theta0 = theta_d
    if structure != "decentralised":
        return _design_static_dynamic(plant, Ps, meas, par, theta_d, structure, objective, order, min_damping,
                                      max_force, loads, robust, gain_bounds, omega_ref, grid, max_iter, target, t0,
                                      warm_start)
    if z_init <= 0 and max_force is not None:
        raise InputError("max_force", f"no {structure} controller of the initial scan keeps every actuator force "
                         f"below {max_force:g} N under the loads while stabilising every plant: the limit is too low")
    if z_init <= 0:
        raise InputError("actuators", "no gain of this structure stabilises every plant with positive damping: "
                         "some mode is uncontrollable or unobservable from the collocated actuators")

    if objective == "h2":
        if z_init < min_damping:
            raise InputError("min_damping", f"no decentralised gain of the scan reaches damping {min_damping:g} on "
                             f"every plant (best {z_init:.4g})")
        def h2score(t):
            return _evaluate(Ps, par.matrices(t), "h2", min_damping, max_force, loads, plant.disturbances)[1]
        theta_h = theta_d.copy()
        for _ in range(3):  # coordinate sweeps of the H2 over the same grid (feasible points only)
            for i in range(par.nu):
                def sch(v, i=i):
                    t = theta_h.copy(); t[i] = v
                    return h2score(t)
                v = min(grid, key=sch)
                if np.isfinite(sch(v)) and sch(v) < h2score(theta_h):
                    theta_h[i] = v
        theta, _, _, iters, status, = _refine(Ps, par.matrices, theta_h, np.log(lo), np.log(hi), "h2", min_damping,
                                              max_force, loads, plant.disturbances, omega_ref,
                                              max_iter=min(int(max_iter), 40), rounds=12, tol=1e-8,
                                              ipopt_tol=1e-10, acceptable_tol=1e-7)
        return _finish(plant, Ps, meas, par.matrices(theta), structure, objective, par.gains(theta), min_damping,
                       loads, iters, status, z_init, t0)
    # -- the NLP --------------------------------------------------------------------------------
    opti = ca.Opti()
    th = opti.variable(par.n)
    opti.set_initial(th, theta0)
    if structure == "decentralised":
        opti.subject_to(opti.bounded(np.log(lo), th, np.log(hi)))
    else:
        opti.subject_to(opti.bounded(-1e3, th, 1e3))
    mats = par.matrices(th, lib=ca)
    t_var = opti.variable()
    s_fixed = objective == "h2"
    opti.set_initial(t_var, min_damping if s_fixed else z_init)
    mats0 = par.matrices(theta0)
    h2_terms = []
    for P in Ps:
        Acl, Bcl, Czcl, Cu, Du = _cl_casadi(P, *[m if isinstance(m, (ca.MX, ca.SX)) else ca.DM(m) for m in mats])
        A0n = closed_loop_matrices(P, *mats0)[0]
        _add_eigen_constraints(opti, Acl, A0n, omega_ref, t_var)
        if max_force is not None:
            opti.subject_to(_force_expr(Acl, Bcl, Cu, Du, plant.disturbances, loads) <= max_force)
        if objective == "h2":
            h2_terms.append(_h2_expr(opti, P, Acl, Bcl, Czcl, A0n, closed_loop_matrices(P, *mats0)))
    if s_fixed:
        opti.subject_to(t_var == min_damping)
    if objective == "h2":
        opti.minimize(sum(h2_terms))
    else:
        opti.minimize(-t_var)
    opti.solver("ipopt", {"print_time": False, "error_on_fail": False},
                {"print_level": 0, "sb": "yes", "max_iter": int(max_iter), "tol": 1e-8,
                 "acceptable_tol": 1e-6, "mu_strategy": "adaptive"})
    with _quiet():
        try:
            sol = opti.solve()
            ok_call = True
        except RuntimeError:
            ok_call = False
    stats = opti.stats()
    status = str(stats.get("return_status", "unknown"))
    iters = int(stats.get("iter_count", 0))
    theta = np.asarray(opti.debug.value(th), dtype=float).ravel()
    success = bool(stats.get("success", False)) or status in ("Solve_Succeeded", "Solved_To_Acceptable_Level")
    if not success:
        if status in ("Infeasible_Problem_Detected", "Restoration_Failed", "Local_Infeasibility") or max_force is not None:
            msg = f"no {structure} controller meets the constraints (IPOPT: {status})"
            if max_force is not None:
                mats_i = par.matrices(theta0)
                Acl, Bcl, _, _, Cu, Du = closed_loop_matrices(Ps[0], *mats_i)
                f_i = peak_force_bound(Acl, Bcl, Cu, Du, plant.disturbances, loads)
                msg += f"; the force limit {max_force:g} N is too low (the initial design needs {np.max(f_i):.3g} N)"
            raise InputError("max_force" if max_force is not None else "design", msg)
        if status not in ("Maximum_Iterations_Exceeded", "Search_Direction_Becomes_Too_Small"):
            raise InputError("design", f"the optimisation failed (IPOPT: {status})")
    mats_f = par.matrices(theta)
    if objective == "min-damping" and min(min_damping_ratio(closed_loop_matrices(P, *mats_f)[0]) for P in Ps) < z_init:
        theta, status = np.asarray(theta0, dtype=float), status + " (kept the initial guess: better)"
        mats_f = par.matrices(theta)
    zetas, h2s = [], []
    for P in Ps:
        Acl, Bcl, Czcl, _, Cu, Du = closed_loop_matrices(P, *mats_f)
        zetas.append(min_damping_ratio(Acl))
        h2s.append(_h2(Acl, Bcl, Czcl) if np.max(np.linalg.eigvals(Acl).real) < 0 else float("inf"))
    Acl, Bcl, _, _, Cu, Du = closed_loop_matrices(Ps[0], *mats_f)
    fpk = peak_force_bound(Acl, Bcl, Cu, Du, plant.disturbances, loads)
    if min(zetas) <= 0:
        raise InputError("design", f"the optimised controller does not stabilise every plant (IPOPT: {status})")
    Ac, Bc, Cc, Dc = mats_f
    nc = Ac.shape[0]
    K = control.ss(Ac, Bc, Cc, Dc, inputs=meas, outputs=list(plant.controls),
                   states=[f"xc_{i}" for i in range(nc)], name="controller") if nc else \
        control.ss(np.zeros((0, 0)), np.zeros((0, len(meas))), np.zeros((len(plant.controls), 0)), Dc,
                   inputs=meas, outputs=list(plant.controls), name="controller")
    return Design(K, structure, objective, par.gains(theta), float(min(zetas)), float(opti.debug.value(t_var)),
                  tuple(h2s), tuple(float(v) for v in fpk), iters, time.perf_counter() - t0, status, float(z_init))


def _finish(plant, Ps, meas, mats_f, structure, objective, gains, certificate, loads, iters, status, z_init, t0):
    """Check the final controller with numpy and wrap it in a :class:`Design`."""
    zetas, h2s = [], []
    for P in Ps:
        Acl, Bcl, Czcl, _, Cu, Du = closed_loop_matrices(P, *mats_f)
        zetas.append(min_damping_ratio(Acl))
        h2s.append(_h2(Acl, Bcl, Czcl) if np.max(np.linalg.eigvals(Acl).real) < 0 else float("inf"))
    if min(zetas) <= 0:
        raise InputError("design", f"the optimised controller does not stabilise every plant (IPOPT: {status})")
    Acl, Bcl, _, _, Cu, Du = closed_loop_matrices(Ps[0], *mats_f)
    fpk = peak_force_bound(Acl, Bcl, Cu, Du, plant.disturbances, loads)
    Ac, Bc, Cc, Dc = (np.asarray(m, dtype=float) for m in mats_f)
    nc = Ac.shape[0]
    K = control.ss(Ac, Bc, Cc, Dc, inputs=meas, outputs=list(plant.controls),
                   states=[f"xc_{i}" for i in range(nc)], name="controller") if nc else \
        control.ss(np.zeros((0, 0)), np.zeros((0, len(meas))), np.zeros((len(plant.controls), 0)), Dc,
                   inputs=meas, outputs=list(plant.controls), name="controller")
    cert = float(min(zetas)) if objective == "min-damping" else float(certificate)
    return Design(K, structure, objective, gains, float(min(zetas)), cert, tuple(h2s),
                  tuple(float(v) for v in fpk), int(iters), time.perf_counter() - t0, status, float(z_init))


def _design_static_dynamic(plant, Ps, meas, par, theta_d, structure, objective, order, min_damping, max_force,
                           loads, robust, gain_bounds, omega_ref, grid, max_iter, target, t0, warm_start=()):
    """The full static matrix and the dynamic controller (see :func:`design`)."""
    nu, ny = len(plant.controls), len(meas)
    dist = plant.disturbances
    it_cap = min(int(max_iter), 40)
    if structure == "static":
        K, _, _, iters, status, z0 = _static_design(Ps, nu, ny, objective, min_damping, max_force, loads, dist,
                                                    omega_ref, grid, it_cap, gref=par.gref)
        return _finish(plant, Ps, meas, _static_mats(K, nu, ny), "static", objective,
                       {"K": K.tolist(), "unit": "N.s/m"}, min_damping, loads, iters, status, z0, t0)
    # dynamic: start from the decentralised and the static optimum (same objective), realised at this order
    kw = dict(min_damping=min_damping, max_force=max_force, loads=loads, robust=robust, gain_bounds=gain_bounds,
              max_iter=max_iter)
    nx = Ps[0]["A"].shape[0]
    p_fast = FAST_POLE_FACTOR * float(np.max(np.abs(np.linalg.eigvals(Ps[0]["A"]))))
    starts, iters = [], 0
    if warm_start:
        given = list(warm_start)
    else:
        given = []
        for stc in ("static", "decentralised"):
            try:
                given.append(design(plant, stc, objective, **kw))
            except InputError:
                pass
        iters += sum(g.iterations for g in given)
    for i, g in enumerate(given):
        c = g.controller
        if list(c.input_labels) != list(meas) or list(c.output_labels) != list(plant.controls):
            raise InputError(f"warm_start[{i}]", f"controller signals must be {meas} -> {list(plant.controls)}")
        nc = c.nstates
        Ac0, Bc0, Cc0, Dc0 = (np.asarray(m, dtype=float).reshape(sh) for m, sh in (
            (c.A, (nc, nc)), (c.B, (nc, ny)), (c.C, (nu, nc)), (c.D, (nu, ny))))
        if nc > order:
            continue
        k = order - nc      # extra fast, unobservable states: the same controller at this order
        scale = np.max(np.abs(Bc0)) if nc else np.max(np.abs(Dc0))
        b = np.sqrt(p_fast * max(scale, 1e-12))
        E = np.array([[1.0 if j == r % ny else 0.0 for j in range(ny)] for r in range(k)]).reshape(k, ny)
        starts.append((sla.block_diag(Ac0, -p_fast * np.eye(k)), np.vstack([Bc0, b * E]),
                       np.hstack([Cc0, np.zeros((nu, k))]), Dc0))
    stat = [m for m in starts if not np.any(m[2])]
    dyn = [m for m in starts if np.any(m[2])]
    for ms in stat:
        for md in dyn:   # the static gain with in-band controller poles ready to be used (C_c = 0: same loop)
            starts.append((md[0], md[1], np.zeros_like(md[2]), ms[3]))
    if order == nx:
        try:
            Ac0, Bc0, Cc0 = placement_controller(Ps[0], target)
            starts.append((Ac0, Bc0, Cc0, np.zeros((nu, ny))))
        except InputError:
            pass
    mats, _, _, it, status, z0 = _dynamic_design(Ps, starts, objective, min_damping, max_force, loads, dist,
                                                 omega_ref, it_cap)
    Ac, Bc, Cc, Dc = mats
    gains = {"Ac": Ac.tolist(), "Bc": Bc.tolist(), "Cc": Cc.tolist(), "Dc": Dc.tolist()}
    return _finish(plant, Ps, meas, mats, "dynamic", objective, gains, min_damping, loads, iters + it, status, z0, t0)
