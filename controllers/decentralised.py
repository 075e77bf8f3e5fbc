r"""Decentralised collocated design: one joint damper (or point velocity feedback) per actuator.

``u_i = −g_i ξ̇_i`` with ``ξ̇_i`` the *true* joint rate. For a statically condensed joint
(``ξ = H⁻¹(U_aᵀK_fΔ + u)``, see :mod:`controllers.plant`) this law reads ``Γ H⁻¹ u̇ + u = −Γ ẏ₀``
with ``ẏ₀`` the measured rate at frozen force, i.e. the strictly proper controller
``ẋ_c = −H Γ⁻¹ x_c − H ẏ₀``, ``u = x_c`` — exactly a viscous damper ``c_a = g_i`` in the joint
(Preumont's integral-force-feedback root locus, poles from the free-joint to the locked-joint
frequencies). For a point actuator ``u_i = −g_i v_i``. Parameters ``θ = ln(g/g_ref)``.
"""
from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np

from vibmodel.errors import InputError

from .actuators import JointActuator
from .closedloop import closed_loop_matrices
from .nlp import (
    Problem,
    add_eigen_constraints,
    as_casadi,
    closed_loop_casadi,
    coordinate_search,
    force_expr,
    min_damping_ratio,
    peak_force_bound,
    quiet,
    refine,
)
from .plant import Plant
from .result import Outcome


class DecentralisedParam:
    """``θ = ln(g/g_ref) → (A_c, B_c, C_c, D_c)``: joint dampers and point velocity feedback."""

    def __init__(self, plant: Plant, ny: int, omega_ref: float) -> None:
        H = np.asarray(plant.actuator_stiffness, dtype=float)
        self.joint = [isinstance(a, JointActuator) for a in plant.actuators]
        for i, (a, j) in enumerate(zip(plant.actuators, self.joint, strict=True)):
            if j and H[i, i] <= 0:
                raise InputError(f"actuators.{a.label}", "decentralised joint feedback needs an undamped joint "
                                 "actuator (statically condensed coordinate)")
        self.H, self.nu, self.ny = H, len(plant.controls), ny
        mref = float(np.max(np.abs(np.diag(plant.model.mass)))) if plant.model is not None else 1.0
        self.gref = np.array([H[i, i] / omega_ref if j else mref * omega_ref for i, j in enumerate(self.joint)])

    def controller(self, g: Any, lib: Any = np) -> Any:
        """Controller matrices for gains ``g`` (N·s/m; numpy or CasADi)."""
        J = [i for i, j in enumerate(self.joint) if j]
        nc = len(J)
        Hj = self.H[np.ix_(J, J)]
        Ac: Any
        Bc: Any
        Cc: Any
        Dc: Any
        if lib is np:
            g = np.asarray(g, dtype=float)
            Ac = -Hj @ np.diag(1.0 / g[J]) if nc else np.zeros((0, 0))
            Bc, Cc, Dc = np.zeros((nc, self.ny)), np.zeros((self.nu, nc)), np.zeros((self.nu, self.ny))
        else:
            Ac = ca.mtimes(ca.DM(-Hj), ca.diag(ca.vertcat(*[1.0 / g[i] for i in J]))) if nc else ca.DM(0, 0)
            Bc, Cc = ca.DM.zeros(nc, self.ny), ca.DM.zeros(self.nu, nc)
            Dc = ca.MX.zeros(self.nu, self.ny) if isinstance(g, ca.MX) else ca.SX.zeros(self.nu, self.ny)
        for k, i in enumerate(J):
            Bc[:, i] = -Hj[:, k]
            Cc[i, k] = 1.0
        for i in range(self.nu):
            if not self.joint[i]:
                Dc[i, i] = -g[i]
        return Ac, Bc, Cc, Dc

    def __call__(self, theta: Any, lib: Any = np) -> Any:
        """``(A_c, B_c, C_c, D_c)`` for the parameter vector ``θ``."""
        g = (np.exp(theta) if lib is np else ca.exp(theta)) * self.gref
        return self.controller(g, lib)

    def gains(self, theta: np.ndarray) -> dict:
        """The gains ``g_i`` (N·s/m) of ``θ``."""
        return {"g": (np.exp(np.asarray(theta, dtype=float).ravel()) * self.gref).tolist(), "unit": "N.s/m"}


def scan_start(prob: Problem, par: DecentralisedParam, grid: np.ndarray) -> tuple[np.ndarray, float]:
    """Coarse deterministic scan of the gains (one common value, then coordinate sweeps) maximising
    the worst ζ_min over the plants, force limit as a filter: ``(θ, ζ)``; ζ = −1 where infeasible."""
    def score(theta: np.ndarray) -> float:
        mats = par(theta)
        if prob.max_force is not None:
            Acl, Bcl, _, _, Cu, Du = closed_loop_matrices(prob.Ps[0], *mats)
            if np.max(np.linalg.eigvals(Acl).real) >= 0 or \
                    np.max(peak_force_bound(Acl, Bcl, Cu, Du, prob.disturbances, prob.loads)) > prob.max_force:
                return -1.0
        return min(min_damping_ratio(closed_loop_matrices(P, *mats)[0]) for P in prob.Ps)

    common = max(grid, key=lambda v: score(np.full(par.nu, v)))
    theta = coordinate_search(lambda t: -score(t), np.full(par.nu, common), grid)
    return theta, score(theta)


def _min_damping_nlp(prob: Problem, par: DecentralisedParam, theta0: np.ndarray, z0: float, bounds: tuple,
                     max_iter: int) -> tuple[Any, Any, Any, dict]:
    """One IPOPT solve of ``max t`` s.t. ``ζ_k ≥ t`` for every eigenpair of every plant (epigraph form);
    the last dictionary holds the best iterate checked with numpy (damping and force limit)."""
    opti = ca.Opti()
    th = opti.variable(par.nu)
    opti.set_initial(th, theta0)
    opti.subject_to(opti.bounded(np.log(bounds[0]), th, np.log(bounds[1])))
    mats = par(th, lib=ca)
    mats0 = par(theta0)
    t_var = opti.variable()
    opti.set_initial(t_var, z0)
    for P in prob.Ps:
        Acl, Bcl, _, Cu, Du = closed_loop_casadi(P, *[as_casadi(m) for m in mats])
        add_eigen_constraints(opti, Acl, closed_loop_matrices(P, *mats0)[0], prob.omega_ref, t_var)
        if prob.max_force is not None:
            opti.subject_to(force_expr(Acl, Bcl, Cu, Du, prob.disturbances, prob.loads) <= prob.max_force)
    opti.minimize(-t_var)
    best: dict[str, Any] = dict(theta=np.asarray(theta0, dtype=float), z=z0)

    def keep(_i: int) -> None:
        x = np.asarray(opti.debug.value(th), dtype=float).ravel()
        ok, _, z = prob.evaluate(par(x))
        if ok and z > best["z"]:
            best.update(theta=x, z=z)

    opti.callback(keep)
    opti.solver("ipopt", {"print_time": False, "error_on_fail": False},
                {"print_level": 0, "sb": "yes", "max_iter": int(max_iter), "tol": 1e-8,
                 "acceptable_tol": 1e-6, "mu_strategy": "adaptive"})
    with quiet():
        try:
            opti.solve()
        except RuntimeError:
            pass
    return opti, th, t_var, best


def min_damping_design(prob: Problem, par: DecentralisedParam, theta0: np.ndarray, z0: float, bounds: tuple,
                       max_iter: int) -> Outcome:
    """Maximise the smallest closed-loop damping ratio over the decentralised gains.

    The start is feasible (:func:`scan_start`), so the result is never below it: when IPOPT stops
    without success the best iterate it visited that passes the numpy check is returned, and the
    status says so.
    """
    opti, th, t_var, best = _min_damping_nlp(prob, par, theta0, z0, bounds, max_iter)
    stats = opti.stats()
    status = str(stats.get("return_status", "unknown"))
    success = bool(stats.get("success", False)) or status in ("Solve_Succeeded", "Solved_To_Acceptable_Level")
    theta = np.asarray(opti.debug.value(th), dtype=float).ravel()
    cert = float(opti.debug.value(t_var))
    if not success or not prob.evaluate(par(theta))[0]:
        theta, cert = best["theta"], best["z"]
        status += " (returned the best iterate that passes the numpy check)"
    elif min(min_damping_ratio(closed_loop_matrices(P, *par(theta))[0]) for P in prob.Ps) < z0:
        theta, status = np.asarray(theta0, dtype=float), status + " (kept the initial guess: better)"
    return Outcome(par(theta), par.gains(theta), int(stats.get("iter_count", 0)), status, z0,
                   certificate=cert, success=success)


def h2_design(prob: Problem, par: DecentralisedParam, theta0: np.ndarray, z0: float, bounds: tuple,
              grid: np.ndarray, max_iter: int) -> Outcome:
    """Minimise the H2 norm over the decentralised gains, every mode ζ ≥ ``prob.min_damping``:
    coordinate scan of the H2 on the grid, then trust-region rounds (:func:`controllers.nlp.refine`)."""
    if z0 < prob.min_damping:
        raise InputError("min_damping", f"no decentralised gain of the scan reaches damping {prob.min_damping:g} "
                         f"on every plant (best {z0:.4g})")

    def h2score(t: np.ndarray) -> float:
        return prob.evaluate(par(t))[1]

    theta = theta0.copy()
    for _ in range(3):  # coordinate sweeps of the H2 over the grid (feasible points only)
        for i in range(par.nu):
            def at(v: float, i: int = i) -> float:
                t = theta.copy()
                t[i] = v
                return h2score(t)
            v = min(grid, key=at)
            if np.isfinite(at(v)) and at(v) < h2score(theta):
                theta[i] = v
    r = refine(prob, par, theta, np.log(bounds[0]), np.log(bounds[1]), max_iter=min(int(max_iter), 40), rounds=12,
               tol=1e-8, ipopt_tol=1e-10, acceptable_tol=1e-7)
    return Outcome(par(r.theta), par.gains(r.theta), r.iterations, r.status, z0, certificate=prob.min_damping)


def design_decentralised(prob: Problem, par: DecentralisedParam, bounds: tuple, grid: np.ndarray,
                         max_iter: int) -> Outcome:
    """The decentralised design of ``prob.objective`` from the scan start; InputError when nothing stabilises."""
    theta0, z0 = scan_start(prob, par, grid)
    if z0 <= 0 and prob.max_force is not None:
        raise InputError("max_force", f"no decentralised controller of the initial scan keeps every actuator force "
                         f"below {prob.max_force:g} N under the loads while stabilising every plant: "
                         "the limit is too low")
    if z0 <= 0:
        raise InputError("actuators", "no gain of this structure stabilises every plant with positive damping: "
                         "some mode is uncontrollable or unobservable from the collocated actuators")
    if prob.objective == "h2":
        return h2_design(prob, par, theta0, z0, bounds, grid, max_iter)
    return min_damping_design(prob, par, theta0, z0, bounds, max_iter)

