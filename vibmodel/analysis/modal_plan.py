r"""The exact forced response of the modes as a plan of exponentials (the closed form of :mod:`.response`).

The equations ``M q̈ + C q̇ + K q = G u(t)`` (eqs. 17, 25; ``G = U_rᵀ η B_w``) with classical damping
decouple in the mass-normalised modes ``q = Φ η`` (``Φᵀ M Φ = I``, ``Φᵀ K Φ = diag(p_k²)``):

    η̈_k + c_k η̇_k + p_k² η_k = φ_kᵀ G u(t),    c_k = 2 ζ_k p_k  (modal)  or  α + β p_k² (Rayleigh).

Each ``u_i(t)`` is a constant plus sinusoids (eq. 29), i.e. a sum of ``Im(a e^{s t})`` with
``s ∈ {0, ±iω}``. With ``λ_1, λ_2`` the roots of ``λ² + c_k λ + p_k² = 0``, the response from rest
to ``e^{s t}`` is the divided difference

    R(s, t) = (E(λ_1) − E(λ_2)) / (λ_1 − λ_2),    E(λ) = ∫_0^t e^{λ(t−τ)} e^{sτ} dτ = t e^{λt} φ₁((s − λ) t),

with ``φ₁(z) = (e^z − 1)/z``. Written with ``φ₁`` the formula has no cancellation when ``s`` is close
to (or equal to) a root — the exact undamped resonance ``ω = p_k`` gives the secular ``t·cos`` term
``E = t e^{iωt}`` — and far from the roots it is split into a steady part ``∝ e^{st}`` and a
transient ``∝ e^{λt}``. So every output is ``Im(Y e^{st})`` over one set of exponents (forcing
``0, iω_j`` and the modes' roots), plus rare pointwise terms: :func:`modal_plan` builds ``Y`` for all
modes and harmonics at once, :func:`evaluate_plan` streams it over the time grid in chunks of
:data:`CHUNK` points (temporaries independent of the grid's length; on equally spaced chunks one
table of ``e^{s k h}`` is reused, so a chunk costs one real matrix product).
Repeated roots (undamped mechanism modes ``p = 0``: ``q̈ = g``, a polynomial in ``t``; critical
damping) use ``R = t² e^{λt} φ₂((s−λ)t)``, ``φ₂(z) = (e^z − 1 − z)/z²``.
"""
from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import partial
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import InputError
from .modal import ModalSystem, forcing_phasors

if TYPE_CHECKING:
    from ..system import Loads

#: a pointwise term ``t ↦ (z, ż)`` of the modal response (complex arrays shaped like ``t``)
Term = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]

#: |s − λ|·t_max below which the cancellation-free φ₁ form is used for a (mode, frequency) pair
NEAR_RESONANCE = 1.0


def phi1(z: Any) -> np.ndarray:
    """``φ₁(z) = (e^z − 1)/z`` (``φ₁(0) = 1``), accurate for small ``|z|`` (complex expm1)."""
    z = np.asarray(z, dtype=complex)
    small = np.abs(z) < 1e-30
    zz = np.where(small, 1.0, z)
    return np.where(small, 1.0 + 0.5 * z, np.expm1(zz) / zz)


def phi2(z: Any) -> np.ndarray:
    """``φ₂(z) = (e^z − 1 − z)/z²`` (``φ₂(0) = 1/2``), by its Taylor series for ``|z| < 0.5``."""
    z = np.asarray(z, dtype=complex)
    small = np.abs(z) < 0.5
    # series Σ z^j / (j+2)!, 18 terms: truncation < 0.5^18/20! ≈ 1e-24
    ser = np.zeros_like(z)
    term = np.full_like(z, 0.5)
    for j in range(18):
        ser = ser + term
        term = term * z / (j + 3)
    zz = np.where(small, 1.0, z)
    return np.where(small, ser, (np.expm1(zz) - zz) / zz**2)


#: time points evaluated per chunk: temporaries are O(CHUNK · terms), independent of ``len(t)``
CHUNK = 4096
#: a chunk counts as equally spaced when no time deviates from ``t_c + k h`` by more than this many
#: ulps of the largest time (the evaluation time then differs from ``t`` by round-off only)
UNIFORM_ULPS = 8.0
#: multiply-adds per chunk product kept below OpenBLAS's threading threshold (4 · 65536): a tiny
#: product split over threads was measured 40× slower on the loaded 2-core machine
SERIAL_PRODUCT = 200_000


@dataclass(frozen=True)
class ModalPlan:
    r"""The exact modal response as a sum of exponentials plus a few pointwise terms.

    ``η(t) = Im(A e^{s t}) + Im Σ z_i(t) e_{k_i}``, ``η̇(t) = Im(A_d e^{s t}) + Im Σ ż_i(t) e_{k_i}``.

    Attributes
    ----------
    s : ndarray (m,) complex
        Exponents (1/s): the forcing ``0, iω_j`` first, then the roots ``λ`` of the excited modes
        (one of each complex-conjugate pair).
    A, Ad : ndarray (n, m) complex
        Coefficients of ``e^{s t}`` in ``η`` and ``η̇``.
    n_forcing : int
        Number of leading exponents that are forcing exponents (shared with the inputs ``u``).
    special : tuple of (int, callable)
        ``(k, f)`` with ``f(t) → (z, ż)``: near-resonant, near-repeated and repeated-root terms of
        mode ``k`` (cancellation-free φ-function forms, evaluated pointwise).
    """

    s: np.ndarray
    A: np.ndarray
    Ad: np.ndarray
    n_forcing: int
    special: tuple = ()


def _near_forced(c: complex, lam: complex, D: complex, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``c E`` and ``c λ E`` with ``E = t e^{λt} φ₁(D t)`` (no cancellation for small ``|D| t``)."""
    E = t * np.exp(lam * t) * phi1(D * t)
    return c * E, (c * lam) * E


def _near_free(x0: float, v0: float, ck: float, kk: float, l1: complex, l2: complex,
               t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Free response of a mode with close roots: ``h = t e^{λ2 t} φ₁((λ1−λ2) t)``, ``g = ḣ + c h``."""
    e2 = np.exp(l2 * t)
    f1 = phi1((l1 - l2) * t)
    h = t * e2 * f1
    hd = e2 * (1 + l1 * t * f1)
    return 1j * (x0 * (hd + ck * h) + v0 * h), 1j * (-kk * x0 * h + v0 * hd)


def _repeated(lam: complex, s: np.ndarray, a_row: np.ndarray, tmax: float, x0: float, v0: float, ck: float,
              t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Mode with a double root ``λ`` (``p = 0`` undamped, or critical damping): ``R = t² e^{λt} φ₂``."""
    el = np.exp(lam * t)
    Z = np.zeros(t.shape, dtype=complex)
    Zd = np.zeros(t.shape, dtype=complex)
    for sj, a in zip(s, a_row, strict=True):
        if a == 0:
            continue
        D = sj - lam
        if abs(D) * tmax >= NEAR_RESONANCE:
            es = np.exp(sj * t)
            Z += a * (es - el * (1 + D * t)) / D**2
            Zd += a * (sj * es - lam * el * (1 + D * t) - D * el) / D**2
        else:
            w = D * t
            Z += a * (t**2 * el * phi2(w))
            Zd += a * (el * (t * phi1(w) + lam * t**2 * phi2(w)))
    if x0 != 0 or v0 != 0:
        h = t * el
        hd = el * (1 + lam * t)
        Z += 1j * (x0 * (hd + ck * h) + v0 * h)
        Zd += 1j * (-(lam.real ** 2) * x0 * h + v0 * hd)
    return Z, Zd


def modal_plan(ms: ModalSystem, loads: Loads, tmax: float, eta0: Any = None, deta0: Any = None) -> ModalPlan:
    r"""Decompose the exact modal response (module docstring) into exponentials, all modes at once.

    Far from resonance (``|s − λ| t_max ≥ 1``) the divided difference splits into a steady part
    ``a/((s−λ1)(s−λ2)) e^{st}`` and transients ``∝ e^{λ t}``; the other pairs, near-equal roots and
    repeated roots become pointwise φ-function terms (:attr:`ModalPlan.special`).

    Parameters
    ----------
    ms : ModalSystem
    loads : vibmodel.system.Loads
    tmax : float
        Largest time of the grid, s (decides which pairs are near-resonant).
    eta0, deta0 : array_like, optional
        Initial modal coordinates and rates (default: rest).
    """
    n = ms.n
    lam1, lam2, rep = ms.roots()
    s, Af = forcing_phasors(ms, loads)
    x0 = np.zeros(n) if eta0 is None else np.asarray(eta0, dtype=float)
    v0 = np.zeros(n) if deta0 is None else np.asarray(deta0, dtype=float)
    reg = ~rep
    dl = np.where(reg, lam1 - lam2, 1.0)
    P, Pd, Q, Qd, special = _forced_terms(s, Af, lam1, lam2, reg, dl, tmax)
    special += _free_terms(Q, Qd, x0, v0, ms.c, ms.p**2, lam1, lam2, reg, dl, tmax)
    for k in np.flatnonzero(rep):
        if np.any(Af[k] != 0) or x0[k] != 0 or v0[k] != 0:
            special.append((int(k), partial(_repeated, complex(lam1[k]), s, Af[k].copy(), tmax, float(x0[k]),
                                            float(v0[k]), float(ms.c[k]))))
    _merge_conjugates(Q, Qd, reg, lam1, lam2)
    exps, A, Ad = _columns(s, P, Pd, Q, Qd, lam1, lam2)
    return ModalPlan(exps, A, Ad, s.size, tuple(special))


def _forced_terms(s: np.ndarray, Af: np.ndarray, lam1: np.ndarray, lam2: np.ndarray, reg: np.ndarray, dl: np.ndarray,
                  tmax: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, list]:
    """The forced response from rest: coefficients ``P, Pd`` of ``e^{s t}``, ``Q, Qd`` (2 × n) of
    ``e^{λ1 t}, e^{λ2 t}`` for the pairs far from resonance, and the near-resonant pairs' special terms."""
    n = lam1.size
    P = np.zeros((n, s.size), dtype=complex)
    Pd = np.zeros((n, s.size), dtype=complex)
    Q = np.zeros((2, n), dtype=complex)
    Qd = np.zeros((2, n), dtype=complex)
    special = []
    for r, (lam, sig) in enumerate(((lam1, 1.0 / dl), (lam2, -1.0 / dl))):
        D = s[None, :] - lam[:, None]
        active = reg[:, None] & (Af != 0)
        far = active & (np.abs(D) * tmax >= NEAR_RESONANCE)
        f = np.where(far, Af * sig[:, None] / np.where(far, D, 1.0), 0.0)
        P += f
        Pd += f * lam[:, None]
        Q[r] = -f.sum(axis=1)
        Qd[r] = -(f * lam[:, None]).sum(axis=1)
        for k, j in zip(*np.nonzero(active & ~far), strict=True):
            special.append((int(k), partial(_near_forced, complex(Af[k, j] * sig[k]), complex(lam[k]), complex(D[k, j]))))
    return P, Pd, Q, Qd, special


def _free_terms(Q: np.ndarray, Qd: np.ndarray, x0: np.ndarray, v0: np.ndarray, c: np.ndarray, kk: np.ndarray,
                lam1: np.ndarray, lam2: np.ndarray, reg: np.ndarray, dl: np.ndarray, tmax: float) -> list:
    """Add the free response of distinct roots to ``Q, Qd`` (in place); the special terms of close roots.

    ``η = η0 g + v0 h``, ``η̇ = −p² η0 h + v0 ḣ`` with ``h = (e1 − e2)/dl`` (``Im(i x) = Re x``)."""
    free = reg & ((x0 != 0) | (v0 != 0))
    far_free = free & (np.abs(dl) * tmax >= NEAR_RESONANCE)
    ch = (1.0 / dl, -1.0 / dl)
    chd = (lam1 / dl, -lam2 / dl)
    for r in range(2):
        Q[r] += np.where(far_free, 1j * (x0 * (chd[r] + c * ch[r]) + v0 * ch[r]), 0.0)
        Qd[r] += np.where(far_free, 1j * (-kk * x0 * ch[r] + v0 * chd[r]), 0.0)
    return [(int(k), partial(_near_free, float(x0[k]), float(v0[k]), float(c[k]), float(kk[k]),
                             complex(lam1[k]), complex(lam2[k]))) for k in np.flatnonzero(free & ~far_free)]


def _merge_conjugates(Q: np.ndarray, Qd: np.ndarray, reg: np.ndarray, lam1: np.ndarray, lam2: np.ndarray) -> None:
    """A conjugate pair needs one exponent: ``Im(q2 e^{λ̄1 t}) = −Im(q̄2 e^{λ1 t})`` (in place)."""
    pair = reg & (lam1.imag != 0) & (lam2 == np.conj(lam1))
    Q[0] = np.where(pair, Q[0] - np.conj(Q[1]), Q[0])
    Qd[0] = np.where(pair, Qd[0] - np.conj(Qd[1]), Qd[0])
    Q[1] = np.where(pair, 0.0, Q[1])
    Qd[1] = np.where(pair, 0.0, Qd[1])


def _columns(s: np.ndarray, P: np.ndarray, Pd: np.ndarray, Q: np.ndarray, Qd: np.ndarray, lam1: np.ndarray,
             lam2: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(exponents, A, Ad)``: the forcing exponents, then one column per distinct root with a term."""
    n = lam1.size
    exps, colsA, colsAd = list(s), list(P.T), list(Pd.T)
    index: dict = {}
    for r, lam in enumerate((lam1, lam2)):
        for k in np.flatnonzero((Q[r] != 0) | (Qd[r] != 0)):
            key = complex(lam[k])
            if key not in index:                    # equal roots (degenerate modes) share a column
                index[key] = len(exps)
                exps.append(key)
                colsA.append(np.zeros(n, dtype=complex))
                colsAd.append(np.zeros(n, dtype=complex))
            colsA[index[key]][k] += Q[r, k]
            colsAd[index[key]][k] += Qd[r, k]
    A = np.column_stack(colsA) if colsA else np.zeros((n, 0), dtype=complex)
    Ad = np.column_stack(colsAd) if colsAd else np.zeros((n, 0), dtype=complex)
    return np.asarray(exps, dtype=complex), A, Ad


def checked_times(t: Any) -> np.ndarray:
    t = np.asarray(t, dtype=float).ravel()
    if t.size == 0:
        raise InputError("t", "must contain at least one time")
    if not np.all(np.isfinite(t)) or np.any(t < 0):
        raise InputError("t", f"times must be finite and >= 0, got min {np.nanmin(t)}")
    return t


def evaluate_plan(s: np.ndarray, Y: np.ndarray, t: np.ndarray, special: Sequence[tuple[np.ndarray, np.ndarray | None, Term]] = (),
                  chunk: int = CHUNK) -> np.ndarray:
    r"""``Im(Y e^{s t})`` plus special terms, on the grid ``t``, in chunks of ``chunk`` points.

    On an equally spaced chunk ``t = t_c + k h`` the exponentials are ``e^{s t_c} · e^{s k h}``: the
    table ``e^{s k h}`` is computed once and every chunk is one real matrix product; other chunks
    evaluate ``e^{s t}`` directly. Memory besides the result: O(``chunk`` · len(s)).

    Parameters
    ----------
    s : ndarray (m,) complex
        Exponents, 1/s.
    Y : ndarray (R, m) complex
        Coefficients per output row.
    t : ndarray (N,)
        Times, s (any order).
    special : sequence of (ndarray (R,), ndarray (R,) or None, callable)
        ``(a, b, f)`` with ``f(t) → (z, ż)``: adds ``Im(a z + b ż)``.
    chunk : int
        Points per chunk at most (fewer when the chunk's product would reach :data:`SERIAL_PRODUCT`).

    Returns
    -------
    ndarray (R, N)
    """
    N, m = t.size, s.size
    out = np.empty((Y.shape[0], N))
    chunk = max(256, min(chunk, SERIAL_PRODUCT // max(1, 2 * m * Y.shape[0])))
    h = (t[-1] - t[0]) / (N - 1) if N > 1 else 0.0
    tol = UNIFORM_ULPS * np.finfo(float).eps * max(float(t.max()), 1e-300)      # t ≥ 0 (validated)
    ramp = h * np.arange(min(chunk, N))
    table = None
    Yr, Yi = Y.real, Y.imag
    for a in range(0, N, chunk):
        tc = t[a:a + chunk]
        nc = tc.size
        if m == 0:
            out[:, a:a + nc] = 0.0
        elif h > 0 and np.max(np.abs(tc - (tc[0] + ramp[:nc]))) <= tol:
            if table is None:
                E = np.exp(np.outer(s, ramp))
                table = np.vstack([E.imag, E.real])            # Im(c E) = Re c · Im E + Im c · Re E
            Yc = Y * np.exp(s * tc[0])
            out[:, a:a + nc] = np.hstack([Yc.real, Yc.imag]) @ table[:, :nc]
        else:
            E = np.exp(np.outer(s, tc))
            out[:, a:a + nc] = Yr @ E.imag + Yi @ E.real
        for ca, cb, f in special:
            z, zd = f(tc)
            acc = np.multiply.outer(ca, z)
            if cb is not None:
                acc += np.multiply.outer(cb, zd)
            out[:, a:a + nc] += acc.imag
    return out


def modal_response(ms: ModalSystem, loads: Loads, t: Any, eta0: Any = None, deta0: Any = None,
                   rates: bool = True) -> tuple[np.ndarray, np.ndarray | None]:
    """Modal coordinates ``η(t)`` and ``η̇(t)`` (exact), shape (n, len(t)).

    Parameters
    ----------
    ms : ModalSystem
    loads : vibmodel.system.Loads
    t : array_like
        Times ≥ 0, s (any grid, any order).
    eta0, deta0 : array_like, optional
        Initial modal coordinates and rates (default: rest).
    rates : bool
        Also compute ``η̇``.
    """
    t = checked_times(t)
    n = ms.n
    plan = modal_plan(ms, loads, float(t.max()), eta0, deta0)
    eye, zero = np.eye(n), np.zeros((n, n))
    Ceta = np.vstack([eye, zero]) if rates else eye
    Cdeta = np.vstack([zero, eye]) if rates else zero
    out = evaluate_plan(plan.s, Ceta @ plan.A + Cdeta @ plan.Ad, t,
                        [(Ceta[:, k], Cdeta[:, k], f) for k, f in plan.special])
    return (out[:n], out[n:]) if rates else (out, None)
