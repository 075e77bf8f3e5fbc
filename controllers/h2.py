r"""Robust H2 static output feedback on platform-motion sensors, optimised with CasADi (issue 5).

Measurements ``y = C_y x``: the displacement and velocity of three non-collinear platform points
(``s_<P>_dX … s_<P>_vZ``, 18 signals). They determine the state ``x = [Δ; Δ̇]`` exactly
(``C_y`` has full column rank), so a static gain ``u = −K y`` is a full state feedback
``u = −K_x x`` with ``K_x = K C_y`` and, conversely, ``K = K_x C_y⁺`` (minimum-norm gain).

Objective — the squared H2 norm from the disturbances ``d`` (the paper's point loads, N) to the
performance ``z`` (platform motion, m) plus an actuator-force penalty ``ρ`` (m²/N²),

    J(K_x) = Σ_p trace([C_z; √ρ K_x] W_p [C_z; √ρ K_x]ᵀ),
    (A_p − B_u,p K_x) W_p + W_p (A_p − B_u,p K_x)ᵀ + B_d,p B_d,pᵀ = 0,

summed over the design plants ``p`` (nominal + robust set), with the Lyapunov equations as linear
equality constraints on the symmetric ``W_p`` (no matrix inverse in the NLP). For the nominal plant
alone and no other constraint the optimum is the LQR gain with ``Q = C_zᵀC_z``, ``R = ρI``
(``control.lqr``); the warm start is the same LQR with a prescribed degree of stability ``α``
(:func:`warm_start`), the smallest that already satisfies the damping constraints.

Constraints (every plant): each closed-loop eigenpair tracked as NLP variables,
``(Ã − λI)v = 0`` with a normalisation, and ``−Re λ ≥ ζ_min |λ|`` (see
:func:`controllers.design._add_eigen_constraints`; exact, smooth while eigenvalues stay simple);
every open-loop resonance ``ω_k`` lowered by ``r`` dB: ``‖T_zd(jω)‖_F ≤ 10^{−r/20} σ̂_k`` at
``n_b`` frequencies of ``ω_k(1 ± b)`` (``σ̂_k`` the open-loop peak of ``σ_max`` in that band;
``‖·‖_F ≥ σ_max``, so this is conservative; ``T(jω)`` by a real 2N×2N solve); optional actuator
force limit ``û_i ≤ F_max`` under the paper's loads (steady-state harmonic bound);
gain bounds ``|K_x − K_x⁽⁰⁾| ≤ b·s`` (column scales ``s`` of the warm start).
"""
from __future__ import annotations

import time

import casadi as ca
import control
import numpy as np
import scipy.linalg as sla

from vibmodel.errors import InputError

from .closedloop import split
from .design import (Design, _add_eigen_constraints, _force_expr, _h2, _harmonic_gain, _quiet,
                     min_damping_ratio, paper_loads, peak_force_bound)

#: default actuator-force penalty ρ (m²/N²): 1 N of force weighs like 0.1 mm of platform motion
DEFAULT_CONTROL_WEIGHT = 1e-8


def platform_measurements(plant) -> list:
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
    *Optimal Control*, §3.5), used as a feasible warm start for the damping constraints.
    """
    A = P["A"] + alpha * np.eye(P["A"].shape[0])
    K, _, _ = control.lqr(A, P["Bu"], P["Cz"].T @ P["Cz"], rho * np.eye(P["Bu"].shape[1]))
    return np.asarray(K, dtype=float)


def warm_start(Ps, rho, min_damping, factors=(0.0, 0.5, 1.0, 1.5, 2.0, 3.0, 4.0)):
    """``(K_x, α, ζ)``: the α-shifted LQR gain with the smallest ``α = f·ω_min`` whose closed loops
    all have damping ≥ ``min_damping`` (else the one with the best worst-case damping)."""
    ev = np.linalg.eigvals(Ps[0]["A"])
    w_min = float(np.min(np.abs(ev)))
    best = None
    for f in factors:
        K = lqr_gain(Ps[0], rho, f * w_min)
        z = min(min_damping_ratio(P["A"] - P["Bu"] @ K) for P in Ps)
        if best is None or z > best[2]:
            best = (K, f * w_min, z)
        if z >= min_damping:
            return K, f * w_min, z
    return best


def _state_scaling(P, omega_ref):
    n = P["A"].shape[0] // 2
    return np.concatenate([np.full(n, omega_ref), np.ones(P["A"].shape[0] - n)])


def _lyap_cost(opti, Acl, Bd, Cw, A0, B0, C0):
    """``trace(C W Cᵀ)/J₀`` with ``A W + W Aᵀ + B Bᵀ = 0`` as equalities on the lower triangle of ``W``."""
    N = A0.shape[0]
    W0 = sla.solve_continuous_lyapunov(A0, -B0 @ B0.T)
    J0 = max(float(np.trace(C0 @ W0 @ C0.T)), 1e-300)
    idx = [(i, j) for j in range(N) for i in range(j, N)]
    wv = opti.variable(len(idx))
    opti.set_initial(wv, [W0[i, j] / J0 for i, j in idx])
    Wl = ca.MX.zeros(N, N)
    for k, (i, j) in enumerate(idx):
        Wl[i, j] = wv[k]
    Wm = Wl + Wl.T - ca.diag(ca.diag(Wl))
    E = Acl @ Wm + Wm @ Acl.T + (Bd @ Bd.T) / J0
    opti.subject_to(ca.vertcat(*[E[i, j] for i, j in idx]) == 0)
    return ca.trace(Cw @ Wm @ Cw.T), J0


def open_loop_peaks(P: dict, band=0.03, n=601):
    """``[(ω_k, σ̂_k)]``: each open-loop resonance (1/s) and the largest ``σ_max(T_zd)`` within ``ω_k(1 ± band)``."""
    A, Bd, Cz = P["A"], P["Bd"], P["Cz"]
    ev = np.linalg.eigvals(A)
    out = []
    for wk in np.sort(np.abs(ev[ev.imag > 0])):
        grid = np.linspace((1 - band) * wk, (1 + band) * wk, n)
        out.append((float(wk), float(max(_sigma(A, Bd, Cz, w) for w in grid))))
    return out


def _sigma(A, B, C, w):
    G = C @ np.linalg.solve(1j * w * np.eye(A.shape[0]) - A, B)
    return np.linalg.svd(G, compute_uv=False)[0]


def _frob2(A, B, C, w):
    G = C @ np.linalg.solve(1j * w * np.eye(A.shape[0]) - A, B)
    return float(np.sum(np.abs(G) ** 2))


def h2_design(plant, robust=(), min_damping=0.10, control_weight=DEFAULT_CONTROL_WEIGHT, max_force=None,
              loads=None, peak_reduction_db=None, peak_band=0.03, peak_points=5, gain_bound=3.0,
              max_iter=100) -> Design:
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
    loads : HarmonicLoads, optional
        Default: the paper's eq. (29) loads (case 1 frequencies).
    peak_reduction_db : float or None
        Required reduction (dB) of every open-loop resonance peak of ``T_zd``, every plant (None: off).
    peak_band, peak_points : float, int
        Relative half-width of the band around each resonance and number of constrained frequencies.
    gain_bound : float
        ``|K_x − K_x⁽⁰⁾|_ij ≤ gain_bound · s_j`` with ``s_j`` the largest ``|K_x⁽⁰⁾|`` of column ``j``.

    Returns
    -------
    Design
        ``structure="static"``, ``objective="h2"``; ``controller`` has no states and ``D = −K``. The
        returned gain is the best IPOPT iterate that satisfies every constraint, checked with numpy.

    Raises
    ------
    InputError
        Missing sensors, bad parameters, or an infeasible problem (one line, no solver output).
    """
    t0 = time.perf_counter()
    if not (0 <= min_damping < 0.9):
        raise InputError("min_damping", f"must be in [0, 0.9), got {min_damping}")
    if not (np.isfinite(control_weight) and control_weight > 0):
        raise InputError("control_weight", f"must be > 0 m^2/N^2, got {control_weight}")
    if max_force is not None and (not np.isfinite(max_force) or max_force <= 0):
        raise InputError("max_force", f"must be > 0 N, got {max_force}")
    if not (np.isfinite(gain_bound) and gain_bound > 0):
        raise InputError("gain_bound", f"must be > 0, got {gain_bound}")
    if peak_reduction_db is not None and not (np.isfinite(peak_reduction_db) and peak_reduction_db >= 0):
        raise InputError("peak_reduction_db", f"must be >= 0 dB or None, got {peak_reduction_db}")
    if not (0 < peak_band < 0.5) or int(peak_points) < 1:
        raise InputError("peak_band", f"need 0 < peak_band < 0.5 and peak_points >= 1, got {peak_band}, {peak_points}")
    loads = loads or paper_loads()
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
    rho = float(control_weight)
    K0, alpha, z_start = warm_start(Ps, rho, min_damping)
    nu, nx = K0.shape
    scale = np.maximum(np.max(np.abs(K0), axis=0), 1e-12 * np.max(np.abs(K0)))
    ev0 = np.linalg.eigvals(Ps[0]["A"])
    omega_ref = float(np.exp(np.mean(np.log(np.abs(ev0)))))
    # frequency constraints: (plant index, ω, bound on ‖T‖_F²)
    fpts = []
    if peak_reduction_db is not None:
        offs = np.linspace(-peak_band, peak_band, int(peak_points)) if int(peak_points) > 1 else np.zeros(1)
        for ip, P in enumerate(Ps):
            for wk, pk in open_loop_peaks(P, peak_band):
                for o in offs:
                    fpts.append((ip, float(wk * (1 + o)), (pk * 10 ** (-peak_reduction_db / 20)) ** 2))

    def check(Kx):
        """Numeric feasibility and objective of a state-feedback gain (numpy only)."""
        zs = [min_damping_ratio(P["A"] - P["Bu"] @ Kx) for P in Ps]
        if min(zs) < min_damping - 1e-9:
            return False, zs, None, np.inf
        frob = [_frob2(Ps[ip]["A"] - Ps[ip]["Bu"] @ Kx, Ps[ip]["Bd"], Ps[ip]["Cz"], w) / b for ip, w, b in fpts]
        if frob and max(frob) > 1 + 1e-9:
            return False, zs, None, np.inf
        Acl0 = Ps[0]["A"] - Ps[0]["Bu"] @ Kx
        f = peak_force_bound(Acl0, Ps[0]["Bd"], -Kx, np.zeros((nu, Ps[0]["Bd"].shape[1])), plant.disturbances, loads)
        if max_force is not None and np.max(f) > max_force * (1 + 1e-9):
            return False, zs, f, np.inf
        J = 0.0
        for P in Ps:
            Acl = P["A"] - P["Bu"] @ Kx
            W = sla.solve_continuous_lyapunov(Acl, -P["Bd"] @ P["Bd"].T)
            Cw = np.vstack([P["Cz"], np.sqrt(rho) * Kx])
            J += float(np.trace(Cw @ W @ Cw.T))
        return True, zs, f, J

    opti = ca.Opti()
    th = opti.variable(nu, nx)
    opti.set_initial(th, np.zeros((nu, nx)))
    opti.subject_to(opti.bounded(-gain_bound, ca.vec(th), gain_bound))
    Kx = ca.DM(K0) + th * ca.repmat(ca.DM(scale).T, nu, 1)
    t_fixed = opti.variable()
    opti.subject_to(t_fixed == min_damping)
    cost = 0
    for ip, P in enumerate(Ps):
        s = _state_scaling(P, omega_ref)
        T, Ti = ca.DM(np.diag(s)), ca.DM(np.diag(1.0 / s))
        A, Bu, Bd, Cz = (ca.DM(P[k]) for k in ("A", "Bu", "Bd", "Cz"))
        Acl = A - Bu @ Kx
        Acl_s = T @ Acl @ Ti                       # x̃ = T x: positions scaled by ω_ref
        A0 = np.diag(s) @ (P["A"] - P["Bu"] @ K0) @ np.diag(1.0 / s)
        _add_eigen_constraints(opti, Acl_s, A0, omega_ref, t_fixed)
        B0 = np.diag(s) @ P["Bd"]
        Cw = ca.vertcat(Cz, np.sqrt(rho) * Kx) @ Ti
        C0 = np.vstack([P["Cz"], np.sqrt(rho) * K0]) @ np.diag(1.0 / s)
        c, _ = _lyap_cost(opti, Acl_s, ca.DM(B0), Cw, A0, B0, C0)
        cost = cost + c
        Czs = Cz @ Ti
        for jp, w, b in fpts:
            if jp != ip:
                continue
            Gr, Gi = _harmonic_gain(Acl_s, ca.DM(B0), Czs, ca.DM.zeros(Cz.shape[0], Bd.shape[1]), w)
            opti.subject_to((ca.sumsqr(Gr) + ca.sumsqr(Gi)) / b <= 1)
        if max_force is not None and ip == 0:
            opti.subject_to(_force_expr(Acl, Bd, -Kx, ca.DM.zeros(nu, Bd.shape[1]), plant.disturbances, loads)
                            <= max_force)
    opti.minimize(cost)
    best = {}
    ok0, _, _, J0 = check(K0)
    if ok0:
        best.update(K=K0, J=J0, it=0)

    def keep_best(i):
        Kx_i = K0 + np.asarray(opti.debug.value(th), dtype=float).reshape(nu, nx) * scale[None, :]
        ok, _, _, J = check(Kx_i)
        if ok and J < best.get("J", np.inf):
            best.update(K=Kx_i, J=J, it=int(i))

    opti.callback(keep_best)
    opti.solver("ipopt", {"print_time": False, "error_on_fail": False},
                {"print_level": 0, "sb": "yes", "max_iter": int(max_iter), "tol": 1e-7,
                 "acceptable_tol": 1e-3, "acceptable_iter": 5, "acceptable_obj_change_tol": 1e-9,
                 "acceptable_constr_viol_tol": 1e-6, "mu_strategy": "adaptive"})
    with _quiet():
        try:
            opti.solve()
        except RuntimeError:
            pass
    stats = opti.stats()
    status = str(stats.get("return_status", "unknown"))
    iters = int(stats.get("iter_count", 0))
    keep_best(iters)
    if "K" not in best:
        _, zs, f, _ = check(K0 + np.asarray(opti.debug.value(th), dtype=float).reshape(nu, nx) * scale[None, :])
        what = f"every closed-loop damping ratio >= {min_damping:g}"
        if peak_reduction_db is not None:
            what += f", every resonance peak {peak_reduction_db:g} dB lower"
        if max_force is not None:
            what += f", actuator forces <= {max_force:g} N"
        raise InputError("max_force" if max_force is not None else "min_damping",
                         f"no static state feedback within the gain bounds meets {what} on every plant "
                         f"(IPOPT: {status}; last iterate: min damping {min(zs):.4f})")
    Kx_f = best["K"]
    if best["it"] != iters:
        status += f" (returned the best feasible iterate, {best['it']})"
    _, zetas, forces, _ = check(Kx_f)
    Cy = Ps[0]["Cy"]
    Kmat = Kx_f @ np.linalg.pinv(Cy)
    h2s = [_h2(P["A"] - P["Bu"] @ Kx_f, P["Bd"], P["Cz"]) for P in Ps]
    K = control.ss(np.zeros((0, 0)), np.zeros((0, len(meas))), np.zeros((nu, 0)), -Kmat,
                   inputs=meas, outputs=list(plant.controls), name="controller")
    gains = {"K": Kmat.tolist(), "K_state": Kx_f.tolist(), "K_start": K0.tolist(), "alpha": alpha,
             "unit": "N/m, N.s/m", "control_weight": rho}
    return Design(K, "static", "h2", gains, float(min(zetas)), float(min_damping), tuple(h2s),
                  tuple(float(v) for v in forces), iters, time.perf_counter() - t0, status, float(z_start))
