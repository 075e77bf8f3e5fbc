r"""Forced responses: exact closed form by modal superposition, and time simulation through python-control.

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
from dataclasses import dataclass, field
from functools import partial
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import InputError
from ..mechanics.screws import ETA
from ..system import input_matrix, modal_damping, signal_units, statespace

if TYPE_CHECKING:
    from ..mechanics.platform import Model
    from ..system import Loads

#: a pointwise term ``t ↦ (z, ż)`` of the modal response (complex arrays shaped like ``t``)
Term = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]

#: |s − λ|·t_max below which the cancellation-free φ₁ form is used for a (mode, frequency) pair
NEAR_RESONANCE = 1.0


# ----------------------------------------------------------------------------------------------
# modal data of a state space
# ----------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class ModalSystem:
    """Modal form of ``vibmodel.statespace(model, inputs, outputs, damping)``.

    Attributes
    ----------
    sys : control.StateSpace
        The state space (states ``q`` then ``q̇``); its ``C``, ``D`` define the outputs.
    p : ndarray (n,)
        Eigenpulsations, 1/s (descending, zeros for mechanism motions).
    c : ndarray (n,)
        Modal damping coefficients ``c_k`` (1/s): ``2 ζ_k p_k`` or ``α + β p_k²``.
    shapes : ndarray (n, n)
        Mass-normalised mode shapes ``Φ`` in ``q``.
    mass : ndarray (n, n)
        ``M_r`` (to project initial states: ``η₀ = Φᵀ M q₀``).
    G : ndarray (n, n_in)
        Generalised load per unit input, ``U_rᵀ η B_w`` (eq. 25).
    Cq, Cv, D : ndarray
        Output matrices: ``y = Cq q + Cv q̇ + D u``.
    degenerate : tuple of tuple of int
        Groups of modes with equal eigenpulsations.
    """

    sys: Any
    p: np.ndarray
    c: np.ndarray
    shapes: np.ndarray
    mass: np.ndarray
    G: np.ndarray
    Cq: np.ndarray
    Cv: np.ndarray
    D: np.ndarray
    degenerate: tuple = ()
    situation: str = ""
    reading: str = ""

    @property
    def n(self) -> int:
        """Number of generalised coordinates."""
        return self.p.size

    @property
    def input_names(self) -> tuple:
        return tuple(self.sys.input_labels)

    @property
    def output_names(self) -> tuple:
        return tuple(self.sys.output_labels)

    @property
    def zeta(self) -> np.ndarray:
        """Modal damping ratios ``c_k / (2 p_k)`` (``nan`` for ``p_k = 0``)."""
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(self.p > 0, self.c / (2 * np.where(self.p > 0, self.p, 1.0)), np.nan)

    def roots(self) -> tuple:
        """``(λ₁, λ₂, repeated)``: roots of ``λ² + c_k λ + p_k² = 0`` per mode (complex arrays)."""
        return _roots(self.p, self.c)

    def output_index(self, names: str | Sequence[str]) -> list:
        """Indices of output ``names``; raises :class:`InputError` for an unknown name."""
        return signal_index(names, self.output_names, "outputs")

    def input_index(self, names: str | Sequence[str]) -> list:
        """Indices of input ``names``; raises :class:`InputError` for an unknown name."""
        return signal_index(names, self.input_names, "inputs")


def signal_index(names: str | Sequence[str], available: Sequence[str], path: str) -> list[int]:
    """Indices of signal ``names`` in ``available``; an unknown name is an :class:`InputError` at ``path[i]``."""
    if isinstance(names, str):
        names = [names]
    out = []
    for i, nm in enumerate(names):
        if nm not in available:
            raise InputError(f"{path}[{i}]", f"unknown signal {nm!r}; available: {list(available)}")
        out.append(list(available).index(nm))
    return out


def modal_system(model: Model, inputs: Any = "wrench", outputs: Sequence[str] = ("displacement",), damping: Any = None,
                 points: Sequence = ()) -> ModalSystem:
    """The :class:`ModalSystem` of ``statespace(model, inputs, outputs, damping, points)``.

    Parameters are those of :func:`vibmodel.system.statespace`.
    """
    sys = statespace(model, inputs=inputs, outputs=outputs, damping=damping, points=points)
    md = model.modes()
    n = model.dof
    p = np.asarray(md.eigenpulsations, dtype=float)
    c = modal_damping(damping, p)
    Bw, _, _ = input_matrix(model, inputs)
    G = model.U.T @ ETA @ Bw
    C = np.asarray(sys.C)
    return ModalSystem(sys=sys, p=p, c=c, shapes=np.asarray(md.shapes), mass=np.asarray(model.mass), G=G,
                       Cq=C[:, :n], Cv=C[:, n:], D=np.asarray(sys.D), degenerate=md.degenerate,
                       situation=model.situation, reading=model.platform.reading)


def _roots(p: np.ndarray, c: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    p = np.asarray(p, dtype=float)
    c = np.asarray(c, dtype=float)
    k = p**2
    disc = c**2 - 4 * k
    scale = np.maximum(c**2, 4 * k)
    repeated = np.abs(disc) <= 1e-14 * np.where(scale > 0, scale, 1.0)
    lam1 = np.empty(p.size, dtype=complex)
    lam2 = np.empty(p.size, dtype=complex)
    under = (disc < 0) & ~repeated
    wd = np.sqrt(np.where(under, -disc, 0.0)) / 2
    lam1[under] = -c[under] / 2 + 1j * wd[under]
    lam2[under] = -c[under] / 2 - 1j * wd[under]
    over = (disc > 0) & ~repeated
    sq = np.sqrt(np.where(over, disc, 0.0))
    l2 = (-c - sq) / 2                               # the larger-magnitude root, no cancellation
    with np.errstate(divide="ignore", invalid="ignore"):
        l1 = np.where(l2 != 0, k / np.where(l2 != 0, l2, 1.0), 0.0)
    lam1[over] = l1[over]
    lam2[over] = l2[over]
    lam1[repeated] = -c[repeated] / 2
    lam2[repeated] = -c[repeated] / 2
    return lam1, lam2, repeated


# ----------------------------------------------------------------------------------------------
# scalar kernels
# ----------------------------------------------------------------------------------------------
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


# ----------------------------------------------------------------------------------------------
# closed form: a plan of exponentials, evaluated in bounded chunks
# ----------------------------------------------------------------------------------------------
#: time points evaluated per chunk: temporaries are O(CHUNK · terms), independent of ``len(t)``
CHUNK = 4096
#: a chunk counts as equally spaced when no time deviates from ``t_c + k h`` by more than this many
#: ulps of the largest time (the evaluation time then differs from ``t`` by round-off only)
UNIFORM_ULPS = 8.0
#: multiply-adds per chunk product kept below OpenBLAS's threading threshold (4 · 65536): a tiny
#: product split over threads was measured 40× slower on the loaded 2-core machine
SERIAL_PRODUCT = 200_000


def _input_phasors(ms: ModalSystem, loads: Loads) -> tuple[np.ndarray, np.ndarray]:
    """Distinct exponents ``s`` and input phasors ``V`` (n_in, len(s)) with ``u(t) = Im(V e^{st})``."""
    c, terms = loads.matrix(ms.input_names)
    n_in = len(ms.input_names)
    s_list, cols = [], []
    if np.any(c != 0):
        s_list.append(0j)
        cols.append(1j * c)                         # Re(b) = Im(i b)
    by_omega: dict = {}
    for j, a, w, ph in terms:
        v = by_omega.setdefault(w, np.zeros(n_in, dtype=complex))
        v[j] += a * np.exp(1j * ph)                 # A sin(ωt+φ) = Im(A e^{iφ} e^{iωt})
    for w in sorted(by_omega):
        s_list.append(1j * w)
        cols.append(by_omega[w])
    if not s_list:
        return np.zeros(0, dtype=complex), np.zeros((n_in, 0), dtype=complex)
    return np.asarray(s_list, dtype=complex), np.column_stack(cols)


def forcing_phasors(ms: ModalSystem, loads: Loads) -> tuple[np.ndarray, np.ndarray]:
    """Distinct exponents ``s`` and modal phasors ``a[k, j]`` with ``η_k ⊃ Im(a_kj R(s_j, t))``."""
    s, V = _input_phasors(ms, loads)
    return s, (ms.shapes.T @ ms.G) @ V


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
    c, kk = ms.c, ms.p**2
    reg = ~rep
    dl = np.where(reg, lam1 - lam2, 1.0)
    P = np.zeros((n, s.size), dtype=complex)       # coefficients of e^{s t}
    Pd = np.zeros((n, s.size), dtype=complex)
    Q = np.zeros((2, n), dtype=complex)             # coefficients of e^{λ1 t}, e^{λ2 t}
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
    # free response: η = η0 g + v0 h, η̇ = −p² η0 h + v0 ḣ with h = (e1 − e2)/dl (Im(i x) = Re x)
    free = reg & ((x0 != 0) | (v0 != 0))
    far_free = free & (np.abs(dl) * tmax >= NEAR_RESONANCE)
    ch = (1.0 / dl, -1.0 / dl)
    chd = (lam1 / dl, -lam2 / dl)
    for r in range(2):
        Q[r] += np.where(far_free, 1j * (x0 * (chd[r] + c * ch[r]) + v0 * ch[r]), 0.0)
        Qd[r] += np.where(far_free, 1j * (-kk * x0 * ch[r] + v0 * chd[r]), 0.0)
    for k in np.flatnonzero(free & ~far_free):
        special.append((int(k), partial(_near_free, float(x0[k]), float(v0[k]), float(c[k]), float(kk[k]),
                                        complex(lam1[k]), complex(lam2[k]))))
    for k in np.flatnonzero(rep):
        if np.any(Af[k] != 0) or x0[k] != 0 or v0[k] != 0:
            special.append((int(k), partial(_repeated, complex(lam1[k]), s, Af[k].copy(), tmax, float(x0[k]),
                                            float(v0[k]), float(c[k]))))
    # a conjugate pair needs one exponent: Im(q2 e^{λ̄1 t}) = −Im(q̄2 e^{λ1 t})
    pair = reg & (lam1.imag != 0) & (lam2 == np.conj(lam1))
    Q[0] = np.where(pair, Q[0] - np.conj(Q[1]), Q[0])
    Qd[0] = np.where(pair, Qd[0] - np.conj(Qd[1]), Qd[0])
    Q[1] = np.where(pair, 0.0, Q[1])
    Qd[1] = np.where(pair, 0.0, Qd[1])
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
    return ModalPlan(np.asarray(exps, dtype=complex), A, Ad, s.size, tuple(special))


def _times(t: Any) -> np.ndarray:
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
    t = _times(t)
    n = ms.n
    plan = modal_plan(ms, loads, float(t.max()), eta0, deta0)
    eye, zero = np.eye(n), np.zeros((n, n))
    Ceta = np.vstack([eye, zero]) if rates else eye
    Cdeta = np.vstack([zero, eye]) if rates else zero
    out = evaluate_plan(plan.s, Ceta @ plan.A + Cdeta @ plan.Ad, t,
                        [(Ceta[:, k], Cdeta[:, k], f) for k, f in plan.special])
    return (out[:n], out[n:]) if rates else (out, None)


@dataclass(frozen=True)
class Response:
    """Time histories of a system's outputs.

    Attributes
    ----------
    t : ndarray (nt,)
        Times, s.
    outputs : ndarray (n_out, nt)
        Output values (units in ``units``).
    output_names : tuple of str
    units : dict
        Unit of every output.
    states : ndarray (2n, nt) or None
        ``[q; q̇]``.
    method : str
        ``"closed form"`` or ``"forced_response"``.
    loads : Loads or None
    situation, reading : str
    """

    t: np.ndarray
    outputs: np.ndarray
    output_names: tuple
    units: dict = field(default_factory=dict)
    states: np.ndarray | None = None
    method: str = "closed form"
    loads: Any = None
    situation: str = ""
    reading: str = ""

    def __getitem__(self, name: str) -> np.ndarray:
        return self.outputs[signal_index(name, self.output_names, "outputs")[0]]

    def to_dict(self, max_points: int | None = None) -> dict:
        """JSON-ready dictionary (optionally decimated to at most ``max_points`` samples)."""
        step = 1 if not max_points or self.t.size <= max_points else int(np.ceil(self.t.size / max_points))
        return {
            "method": self.method, "situation": self.situation, "reading": self.reading,
            "t": self.t[::step].tolist(),
            "outputs": {nm: self.outputs[i, ::step].tolist() for i, nm in enumerate(self.output_names)},
            "units": dict(self.units),
            "loads": self.loads.to_dict() if self.loads is not None else None,
        }

    def plot(self, signals: Sequence[str] | None = None, axes: Any = None, title: str | None = None) -> list:
        """Time histories grouped by unit (one Axes per unit); returns the list of Axes."""
        import matplotlib.pyplot as plt
        names = list(self.output_names) if signals is None else list(signals)
        idx = signal_index(names, self.output_names, "signals")
        groups: dict[str, list] = {}
        for nm, i in zip(names, idx, strict=True):
            groups.setdefault(self.units.get(nm, ""), []).append((nm, i))
        if axes is None:
            fig, axes = plt.subplots(len(groups), 1, sharex=True, figsize=(8, 2.6 * len(groups)), squeeze=False)
            axes = list(axes[:, 0])
        for ax, (unit, members) in zip(axes, groups.items(), strict=False):
            for nm, i in members:
                ax.plot(self.t, self.outputs[i], label=nm, lw=0.8)
            ax.set_ylabel(unit)
            ax.legend(loc="upper right", fontsize="small", ncol=3)
            ax.grid(True, alpha=0.3)
        axes[-1].set_xlabel("t (s)")
        axes[0].set_title(title or f"{self.situation} ({self.reading} reading, {self.method})")
        return axes


def _initial_modal(ms: ModalSystem, x0: Any) -> tuple[np.ndarray | None, np.ndarray | None]:
    if x0 is None:
        return None, None
    x0 = np.asarray(x0, dtype=float).ravel()
    if x0.size != 2 * ms.n:
        raise InputError("x0", f"needs {2 * ms.n} values (q then q_dot), got {x0.size}")
    PM = ms.shapes.T @ ms.mass
    return PM @ x0[:ms.n], PM @ x0[ms.n:]


def closed_form(model: Model, loads: Loads, t: Any, outputs: Sequence[str] = ("displacement",), damping: Any = None,
                x0: Any = None, points: Sequence = (), inputs: Any = None,
                modal: ModalSystem | None = None) -> Response:
    r"""Exact forced response by modal superposition (undamped or classically damped).

    Parameters
    ----------
    model : Model
    loads : vibmodel.system.Loads
        Constants and sinusoids per input (eq. 29).
    t : array_like
        Times ≥ 0 (s); any grid.
    outputs, damping, points : see :func:`vibmodel.system.statespace`
    x0 : array_like, optional
        Initial state ``[q; q̇]`` at ``t = 0`` (default: rest).
    inputs : "wrench" or sequence of PointLoad, optional
        Default: ``loads.system_inputs()``.
    modal : ModalSystem, optional
        Precomputed modal form (skips building the state space).

    Returns
    -------
    Response
    """
    ms = modal if modal is not None else modal_system(
        model, inputs=loads.system_inputs() if inputs is None else inputs, outputs=outputs,
        damping=damping, points=points)
    t = _times(t)
    e0, de0 = _initial_modal(ms, x0)
    rates = bool(np.any(ms.Cv))
    plan = modal_plan(ms, loads, float(t.max()), e0, de0)
    n, n_out = ms.n, ms.Cq.shape[0]
    # one row per output, then (with rates) the states q, q̇: all evaluated in the same pass
    Ceta, Cdeta = ms.Cq @ ms.shapes, ms.Cv @ ms.shapes
    if rates:
        zero = np.zeros_like(ms.shapes)
        Ceta, Cdeta = np.vstack([Ceta, ms.shapes, zero]), np.vstack([Cdeta, zero, ms.shapes])
    Y = Ceta @ plan.A + Cdeta @ plan.Ad
    if np.any(ms.D):
        _, V = _input_phasors(ms, loads)
        Y[:n_out, :plan.n_forcing] += ms.D @ V
    out = evaluate_plan(plan.s, Y, t, [(Ceta[:, k], Cdeta[:, k] if rates else None, f) for k, f in plan.special])
    states = out[n_out:n_out + 2 * n] if rates else None
    return Response(t, out[:n_out], ms.output_names, signal_units(model, ms.sys), states, "closed form", loads,
                    ms.situation, ms.reading)


def simulate(model: Model, loads: Loads, t: Any, outputs: Sequence[str] = ("displacement",), damping: Any = None,
             x0: Any = None, points: Sequence = (), inputs: Any = None) -> Response:
    """Time simulation with ``control.forced_response`` (inputs linearly interpolated between samples).

    ``t`` must be an equally spaced grid starting at 0; the error with respect to the exact response
    is that of the piecewise-linear interpolation of the inputs, ``O(ω² h²)``.
    """
    import control  # deliberately lazy: python-control takes ~1 s to import (docs/architecture.md)
    sys = statespace(model, inputs=loads.system_inputs() if inputs is None else inputs, outputs=outputs,
                     damping=damping, points=points)
    t = np.asarray(t, dtype=float).ravel()
    if t.size < 2:
        raise InputError("t", "needs at least two equally spaced times")
    X0 = np.zeros(sys.nstates) if x0 is None else np.asarray(x0, dtype=float)
    u = loads.evaluate(t, sys.input_labels)
    res = control.forced_response(sys, T=t, U=u, X0=X0)
    return Response(np.asarray(res.time), np.asarray(res.outputs).reshape(sys.noutputs, -1),
                    tuple(sys.output_labels), signal_units(model, sys), np.asarray(res.states), "forced_response",
                    loads, model.situation, model.platform.reading)
