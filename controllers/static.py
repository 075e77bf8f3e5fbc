r"""Full static output feedback ``u = −K y`` on the collocated (frozen-force) joint rates.

Its diagonal special case is velocity feedback ``u_i = −g_i ẏ_i``; the joint damper of
:mod:`controllers.decentralised` is *not* a static gain (it is first order), so "static ≥
decentralised" is a measured fact, not implied by the structure. Starts (deterministic): the best
diagonal gain of a coordinate scan and the best 3 of 200 random matrices (fixed seed, scale
``√(g_i g_j)``, ``g_i = H_ii/ω_ref``), each refined by trust-region rounds
(:func:`controllers.nlp.refine`); the best result is kept.
"""
from __future__ import annotations

import numpy as np

from vibmodel.errors import InputError

from .nlp import AffineParam, Problem, Refined, coordinate_search, refine, static_matrices
from .result import Outcome


def refine_static(prob: Problem, K0: np.ndarray, max_iter: int) -> tuple[np.ndarray, Refined]:
    """:func:`controllers.nlp.refine` of ``u = −K y`` around ``K0``, scaled by its row × column magnitudes."""
    nu, ny = K0.shape
    A0 = np.abs(K0)
    Sk = np.sqrt(np.outer(np.max(A0, axis=1), np.max(A0, axis=0)))
    Sk = np.maximum(Sk, 1e-6 * np.max(Sk))
    par = AffineParam(static_matrices(np.zeros((nu, ny)), nu, ny), [1, 1, 1, -Sk])
    r = refine(prob, par, par.theta(static_matrices(K0, nu, ny)), -1e6, 1e6, max_iter=max_iter)
    return -par(r.theta)[3], r


def _diagonal_start(prob: Problem, nu: int, ny: int, grid: np.ndarray) -> np.ndarray:
    def score(logg: np.ndarray) -> float:
        return prob.evaluate(static_matrices(np.diag(np.exp(logg)), nu, ny))[1]

    common = min(grid, key=lambda v: score(np.full(nu, v)))
    return np.exp(coordinate_search(score, np.full(nu, common), grid))


def _random_starts(prob: Problem, g: np.ndarray, gref: np.ndarray | None, nu: int, ny: int, n_random: int,
                   seed: int, spread: tuple) -> list:
    S = np.sqrt(np.outer(g, g[:ny] if ny == nu else np.full(ny, np.exp(np.mean(np.log(g))))))
    gr = S if gref is None else np.sqrt(np.outer(gref, gref[:ny] if ny == nu else
                                                 np.full(ny, np.exp(np.mean(np.log(gref))))))
    rng = np.random.default_rng(seed)
    return [gr * rng.standard_normal((nu, ny)) * 10 ** rng.uniform(*spread) for _ in range(int(n_random))]


def _best_refined(prob: Problem, starts: list, max_iter: int) -> tuple[tuple[np.ndarray, Refined] | None, int]:
    """The best refinement of the feasible ``starts`` (lowest score; the first of equals) and the
    iterations spent on all of them."""
    best: tuple[np.ndarray, Refined] | None = None
    iters = 0
    for K0 in starts:
        K, r = refine_static(prob, K0, max_iter)
        iters += r.iterations
        if best is None or r.score < best[1].score:
            best = (K, r)
    return best, iters


def _no_feasible_start(prob: Problem, cands: list, z_best: float) -> InputError:
    """The error of a design none of whose ``cands`` meets the limits (``z_best``: their best damping)."""
    what = f"damping >= {prob.min_damping:g}" if prob.objective == "h2" else "stability"
    if prob.max_force is not None:
        what += f" and forces <= {prob.max_force:g} N"
    return InputError("min_damping" if prob.max_force is None else "max_force",
                      f"no static gain of the {len(cands)} scanned/random starts gives {what} on every plant "
                      f"(best damping among them {z_best:.4g}); relax the limit")


def design_static(prob: Problem, nu: int, ny: int, grid: np.ndarray, max_iter: int, gref: np.ndarray | None = None,
                  n_random: int = 200, n_starts: int = 3, seed: int = 0, spread: tuple = (-3.0, 0.0)) -> Outcome:
    """The best refined static gain over the deterministic starts (module docstring)."""
    def ev(K: np.ndarray) -> tuple[bool, float, float]:
        return prob.evaluate(static_matrices(K, nu, ny))

    g = _diagonal_start(prob, nu, ny, grid)
    K_diag = np.diag(g) if nu == ny else np.eye(nu, ny) * g[:, None]
    cands = [K_diag] + _random_starts(prob, g, gref, nu, ny, n_random, seed, spread)
    scored = sorted((ev(K)[1], i) for i, K in enumerate(cands[1:], 1))
    n_keep = int(n_starts) if prob.objective == "min-damping" else min(int(n_starts), 1)
    starts = [K_diag] + [cands[i] for s, i in scored[:n_keep] if np.isfinite(s)]
    best, iters = _best_refined(prob, [K0 for K0 in starts if ev(K0)[0]], max_iter)
    if best is None:
        raise _no_feasible_start(prob, cands, max(ev(K)[2] for K in cands))
    K, r = best
    return Outcome(static_matrices(K, nu, ny), {"K": K.tolist(), "unit": "N.s/m"}, iters, r.status, ev(K_diag)[2],
                   certificate=None if prob.objective == "min-damping" else prob.min_damping)
