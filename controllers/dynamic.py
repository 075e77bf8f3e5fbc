r"""Dynamic output feedback of order ``n_c``: ``ẋ_c = A_c x_c + B_c y``, ``u = C_c x_c + D_c y``, all four free.

It contains both other structures exactly: the static gain is realised as ``D_c = −K`` with
``C_c = 0`` (the controller states, at ``−3·|λ|_max`` or at the decentralised controller's poles,
are then unobservable), the joint dampers as themselves (padded with such states). Starts: those
realisations of the static and decentralised designs of the same objective (or ``warm_start``),
and for a full-order controller a pole-placement design, so the result is never worse than them.
"""
from __future__ import annotations

import warnings
from collections.abc import Sequence
from typing import Any

import numpy as np
import scipy.linalg as sla
from scipy.signal import place_poles

from vibmodel.errors import InputError

from .nlp import AffineParam, Matrices, Problem, refine
from .result import Design, Outcome

#: padding poles of a controller realised at a higher order: this factor × the fastest plant pole (1/s)
FAST_POLE_FACTOR = 3.0


def realise(controller: Any, order: int, ny: int, nu: int, p_fast: float) -> Matrices | None:
    """``controller`` (a ``control.StateSpace``) at ``order`` states: extra fast states at ``−p_fast``
    driven by ``y`` but not seen by ``u`` (the same input–output map); None if it has more states."""
    nc = controller.nstates
    if nc > order:
        return None
    Ac0, Bc0, Cc0, Dc0 = (np.asarray(m, dtype=float).reshape(sh) for m, sh in (
        (controller.A, (nc, nc)), (controller.B, (nc, ny)), (controller.C, (nu, nc)), (controller.D, (nu, ny))))
    k = order - nc
    scale = np.max(np.abs(Bc0)) if nc else np.max(np.abs(Dc0))
    b = np.sqrt(p_fast * max(scale, 1e-12))
    E = np.array([[1.0 if j == r % ny else 0.0 for j in range(ny)] for r in range(k)]).reshape(k, ny)
    return (sla.block_diag(Ac0, -p_fast * np.eye(k)), np.vstack([Bc0, b * E]),
            np.hstack([Cc0, np.zeros((nu, k))]), Dc0)


def placement_controller(P: dict, target: float, observer_factor: float = 1.5,
                         observer_damping: float = 0.3) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    r"""Full-order observer-based controller (deterministic start of the full-order design).

    State feedback places every open-loop mode ``ω_k`` at damping ``target`` (same ``|λ|``); the
    observer poles sit at ``observer_factor · ω_k`` with damping ``observer_damping``
    (``scipy.signal.place_poles``). Returns ``(A_c, B_c, C_c)`` with ``u = C_c x_c``.
    """
    A, Bu, Cy = P["A"], P["Bu"], P["Cy"]
    ev = np.linalg.eigvals(A)
    om = np.sort(np.abs(ev[ev.imag > 0]))
    if 2 * om.size != A.shape[0]:
        raise InputError("structure", "full-order placement needs an open loop made of oscillatory modes only")

    def pair(z: float, f: float = 1.0) -> np.ndarray:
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


def dynamic_starts(given: Sequence[Design], P0: dict, meas: Sequence[str], controls: Sequence[str], order: int,
                   target: float) -> list:
    """The start matrices of order ``order``: each design of ``given`` realised (InputError on other
    signals), each static gain with each dynamic start's in-band poles, and pole placement at full order."""
    nu, ny, nx = len(controls), len(meas), P0["A"].shape[0]
    p_fast = FAST_POLE_FACTOR * float(np.max(np.abs(np.linalg.eigvals(P0["A"]))))
    starts = []
    for i, g in enumerate(given):
        c = g.controller
        if list(c.input_labels) != list(meas) or list(c.output_labels) != list(controls):
            raise InputError(f"warm_start[{i}]", f"controller signals must be {list(meas)} -> {list(controls)}")
        m = realise(c, order, ny, nu, p_fast)
        if m is not None:
            starts.append(m)
    stat = [m for m in starts if not np.any(m[2])]
    dyn = [m for m in starts if np.any(m[2])]
    for ms in stat:
        for md in dyn:   # the static gain with in-band controller poles ready to be used (C_c = 0: same loop)
            starts.append((md[0], md[1], np.zeros_like(md[2]), ms[3]))
    if order == nx:
        try:
            Ac0, Bc0, Cc0 = placement_controller(P0, target)
            starts.append((Ac0, Bc0, Cc0, np.zeros((nu, ny))))
        except InputError:
            pass
    return starts


def balanced_realisation(Ac: np.ndarray, Bc: np.ndarray, Cc: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Diagonal similarity making each state's row of ``B_c`` and column of ``C_c`` equally large."""
    rb = np.max(np.abs(Bc), axis=1) if Bc.size else np.ones(Ac.shape[0])
    cc = np.max(np.abs(Cc), axis=0) if Cc.size else np.ones(Ac.shape[0])
    d = np.where((rb > 0) & (cc > 0), np.sqrt(np.divide(cc, rb, out=np.ones_like(rb), where=rb > 0)), 1.0)
    return (Ac * d[:, None]) / d[None, :], Bc * d[:, None], Cc / d[None, :]


def refine_dynamic(prob: Problem, mats: Matrices, max_iter: int) -> tuple[Matrices, Any]:
    """:func:`controllers.nlp.refine` of ``(A_c, B_c, C_c, D_c)`` around ``mats`` (balanced, scaled by its magnitudes)."""
    Ac, Bc, Cc, Dc = (np.asarray(m, dtype=float) for m in mats)
    Ac, Bc, Cc = balanced_realisation(Ac, Bc, Cc)
    a = np.maximum(np.abs(np.diag(Ac)), 1e-3 * max(np.max(np.abs(Ac)), prob.omega_ref))
    sA = np.sqrt(np.outer(a, a))
    m = np.maximum(np.max(np.abs(Bc), axis=1), np.max(np.abs(Cc), axis=0))
    m = np.where(m > 0, m, np.sqrt(a * max(np.max(np.abs(Dc)), 1e-12)))
    sB = np.repeat(m[:, None], Bc.shape[1], axis=1)
    sC = np.repeat(m[None, :], Cc.shape[0], axis=0)
    dmag = np.max(np.abs(Dc)) if np.any(Dc) else np.max(m * m / a)
    par = AffineParam((Ac, Bc, Cc, Dc), (sA, sB, sC, np.full(Dc.shape, dmag)))
    r = refine(prob, par, np.zeros(par.n), -1e3, 1e3, max_iter=max_iter)
    return par(r.theta), r


def design_dynamic(prob: Problem, starts: Sequence[Matrices], max_iter: int, iterations_before: int = 0) -> Outcome:
    """Refine the two best feasible ``starts`` (same order) and keep the better (module docstring)."""
    scored = []
    for mats in starts:
        ok, sc, z = prob.evaluate(mats)
        if ok:
            scored.append((sc, z, mats))
    if not scored:
        raise InputError("min_damping" if prob.max_force is None else "max_force",
                         "no starting controller (decentralised / static realised) meets the constraints")
    z0 = min(scored, key=lambda s_: s_[0])[1]
    best: tuple[Matrices, Any] | None = None
    iters = iterations_before
    for _, _, mats in sorted(scored, key=lambda s_: s_[0])[:2]:      # the two best starts
        out = refine_dynamic(prob, mats, max_iter)
        iters += out[1].iterations
        if best is None or out[1].score < best[1].score:
            best = out
    assert best is not None
    mats_f, r = best
    Ac, Bc, Cc, Dc = mats_f
    gains = {"Ac": Ac.tolist(), "Bc": Bc.tolist(), "Cc": Cc.tolist(), "Dc": Dc.tolist()}
    return Outcome(mats_f, gains, iters, r.status, z0,
                   certificate=None if prob.objective == "min-damping" else prob.min_damping)
