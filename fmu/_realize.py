"""Real block-diagonal realisation of ``dx/dt = A x + B u`` for exact steps of any size.

``A = V T W`` with ``W = V⁻¹`` and ``T`` block diagonal:

* kind 1, a real eigenvalue ``λ``: the 1×1 block ``[λ]``;
* kind 2, a complex pair ``σ ± iω``: the 2×2 block ``[[σ, ω], [-ω, σ]]``;
* kind 3, a dense block for eigenvalues whose modal form is ill-conditioned (defective or
  nearly defective clusters); the runtime steps it with a scaling-and-squaring Padé
  exponential (Al-Mohy and Higham 2009, exact power norms).

Eigenvalues of kinds 1 and 2 are refined by one Newton step whose residual is computed with
error-free transformations, and stored as a double-double ``hi + lo``: the runtime's phase ``ω h``
then stays exact even when ``ω h`` is 10⁸ radians, which a plain double eigenvalue cannot give
(its own round-off ``ε |λ|`` is multiplied by ``h``).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

KIND_REAL, KIND_PAIR, KIND_DENSE = 1, 2, 3

#: eigenvalue condition numbers above this go to the dense (kind 3) block
EIG_COND_LIMIT = 1e5
#: largest accepted condition number of the whole transformation V
TRANSFORM_COND_LIMIT = 1e8


@dataclass(frozen=True)
class Block:
    """One diagonal block of ``T``: ``kind``, ``size`` and its parameters.

    ``params`` holds ``(λ_hi, λ_lo)`` for kind 1, ``(σ_hi, σ_lo, ω_hi, ω_lo)`` for kind 2 and
    the row-major dense block (1/s) for kind 3.
    """

    kind: int
    size: int
    params: tuple[float, ...]


@dataclass(frozen=True)
class Realisation:
    """``A = V T W`` (``W = V⁻¹``), with ``T`` given block by block.

    ``cond`` is ``κ₂`` of ``V`` after exact row and column scaling: what round-off in the runtime sees.
    """

    V: np.ndarray
    W: np.ndarray
    blocks: tuple[Block, ...]
    cond: float
    balance: np.ndarray   # S of the balanced matrix S⁻¹ A S (powers of two), for small-step Taylor sums

    def T(self) -> np.ndarray:
        """The block-diagonal matrix ``T`` (1/s), assembled from the blocks (double part only)."""
        n = sum(b.size for b in self.blocks)
        out = np.zeros((n, n))
        k = 0
        for b in self.blocks:
            if b.kind == KIND_REAL:
                out[k, k] = b.params[0]
            elif b.kind == KIND_PAIR:
                s, w = b.params[0], b.params[2]
                out[k:k + 2, k:k + 2] = [[s, w], [-w, s]]
            else:
                out[k:k + b.size, k:k + b.size] = np.reshape(b.params, (b.size, b.size))
            k += b.size
        return out


# ---- error-free transformations (Dekker / Knuth), vectorised ------------------------------------

_SPLIT = 134217729.0  # 2**27 + 1


def _two_sum(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    s = a + b
    bb = s - a
    return s, (a - (s - bb)) + (b - bb)


def _two_prod(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    p = a * b

    def split(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        t = _SPLIT * x
        hi = t - (t - x)
        return hi, x - hi

    ah, al = split(a)
    bh, bl = split(b)
    return p, ((ah * bh - p) + ah * bl + al * bh) + al * bl


def _dot2(terms: list[tuple[np.ndarray, np.ndarray]]) -> tuple[np.ndarray, np.ndarray]:
    """Sum of products ``Σ a_k b_k`` in doubled precision (Ogita–Rump–Oishi Dot2), elementwise."""
    s = np.zeros_like(terms[0][0])
    c = np.zeros_like(s)
    for a, b in terms:
        p, e = _two_prod(a, b)
        s, q = _two_sum(s, p)
        c = c + (q + e)
    hi, lo = _two_sum(s, c)
    return hi, lo


def _residual(A: np.ndarray, lam: complex, v: np.ndarray) -> np.ndarray:
    """``A v − λ v`` for complex ``λ, v`` with the products evaluated in doubled precision."""
    n = A.shape[0]
    vr, vi = np.real(v), np.imag(v)
    lr, li = np.full(n, lam.real), np.full(n, lam.imag)
    re_terms = [(A[:, j], np.full(n, vr[j])) for j in range(n)] + [(-lr, vr), (li, vi)]
    im_terms = [(A[:, j], np.full(n, vi[j])) for j in range(n)] + [(-lr, vi), (-li, vr)]
    rh, rl = _dot2(re_terms)
    ih, il = _dot2(im_terms)
    return (rh + rl) + 1j * (ih + il)


def refine_eigenpair(A: np.ndarray, lam: complex, v: np.ndarray) -> tuple[complex, complex, np.ndarray]:
    """Newton steps on ``(A − λI) v = 0, eᵀv = 1``; returns ``(λ_hi, λ_lo, v)`` (1/s).

    The residual is computed in doubled precision, so the corrections are accurate to about
    ``ε²κ²|λ|``; ``λ_hi + λ_lo`` represents the eigenvalue of the stored ``A`` far beyond double,
    and ``v`` is accurate to the working precision even for eigenvalues far smaller than ``‖A‖``
    (where the eigensolver's backward error ``ε‖A‖`` would spoil it).
    """
    v = np.asarray(v, dtype=complex)
    lo = 0j
    for _ in range(2):
        hi, lo, v = _newton(A, complex(lam), v)
        lam = hi
    return complex(lam), lo, v


def _newton(A: np.ndarray, lam: complex, v: np.ndarray) -> tuple[complex, complex, np.ndarray]:
    n = A.shape[0]
    k = int(np.argmax(np.abs(v)))
    v = v / v[k]
    r = _residual(A, lam, v)
    M = np.zeros((n + 1, n + 1), dtype=complex)
    M[:n, :n] = A - lam * np.eye(n)
    M[:n, n] = -v
    M[n, k] = 1.0
    try:
        d = np.linalg.solve(M, np.concatenate([-r, [0.0]]))
    except np.linalg.LinAlgError:
        return complex(lam), 0j, v
    dl = complex(d[n])
    if not np.isfinite(dl) or abs(dl) > 1e-8 * max(abs(lam), 1e-300) + 1e-300 or not np.all(np.isfinite(d)):
        return complex(lam), 0j, v   # not a simple eigenvalue: keep the double values
    hr, lr_ = _two_sum(np.array(lam.real), np.array(dl.real))
    hi_, li_ = _two_sum(np.array(lam.imag), np.array(dl.imag))
    return complex(float(hr), float(hi_)), complex(float(lr_), float(li_)), v + d[:n]


def _eig_conditions(A: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    lam, VL, VR = sla.eig(A, left=True, right=True)
    num = np.linalg.norm(VL, axis=0) * np.linalg.norm(VR, axis=0)
    den = np.abs(np.einsum("ij,ij->j", VL.conj(), VR))
    with np.errstate(divide="ignore"):
        cond = np.where(den > 0, num / np.maximum(den, 1e-300), np.inf)
    return lam, VR, cond


def _pairs(lam: np.ndarray) -> list[tuple[int, int | None]]:
    """Indices of real eigenvalues ``(i, None)`` and conjugate pairs ``(i, j)`` (Im λ_i > 0)."""
    used: set[int] = set()
    out: list[tuple[int, int | None]] = []
    for i in range(lam.size):
        if i in used:
            continue
        used.add(i)
        if lam[i].imag == 0.0:
            out.append((i, None))
            continue
        rest = [j for j in range(lam.size) if j not in used]
        j = min(rest, key=lambda q: abs(lam[q] - np.conj(lam[i])))
        used.add(j)
        out.append((i, j) if lam[i].imag > 0 else (j, i))
    return out


def _modal(A: np.ndarray) -> tuple[np.ndarray, list[Block]]:
    """Real modal basis of the block ``A`` (all eigenvalues simple and well conditioned)."""
    lam, VR = sla.eig(A)
    n = A.shape[0]
    cols: list[np.ndarray] = []
    blocks: list[Block] = []
    for i, j in _pairs(lam):
        if j is None:
            hi, lo, vc = refine_eigenpair(A, complex(lam[i].real, 0.0), np.real(VR[:, i]).astype(complex))
            v = np.real(vc)
            blocks.append(Block(KIND_REAL, 1, (hi.real, lo.real)))
            cols.append(v / np.linalg.norm(v))
        else:
            hi, lo, vc = refine_eigenpair(A, complex(lam[i]), VR[:, i])
            v = vc / np.linalg.norm(vc)
            # A a = σ a − ω b, A b = ω a + σ b for v = a + i b, λ = σ + i ω
            blocks.append(Block(KIND_PAIR, 2, (hi.real, lo.real, hi.imag, lo.imag)))
            cols += [np.real(v), np.imag(v)]
    V = np.column_stack(cols) if cols else np.zeros((n, 0))
    return V, blocks


def realise(A: np.ndarray) -> Realisation:
    """Block-diagonal realisation ``A = V T W`` of a real square matrix (any, also defective).

    Eigenvalues whose condition number exceeds :data:`EIG_COND_LIMIT` are separated from the
    others by an ordered real Schur form and a Sylvester equation and kept as one dense block;
    the rest is diagonalised (1×1 and 2×2 real blocks).  If the whole transformation is worse
    conditioned than :data:`TRANSFORM_COND_LIMIT`, the balanced matrix is one dense block.
    """
    A = np.asarray(A, dtype=float)
    n = A.shape[0]
    if n == 0:
        return Realisation(np.zeros((0, 0)), np.zeros((0, 0)), (), 1.0, np.ones(0))
    # diagonal balancing by powers of two: exact, and often improves the eigenvector conditioning
    _, (scale, _) = sla.matrix_balance(A, permute=False, separate=True)
    S = np.asarray(scale, dtype=float)
    As = A * (1.0 / S)[:, None] * S[None, :]
    try:
        real = _try_blocks(As)
    except (np.linalg.LinAlgError, ValueError):
        real = None
    if real is not None:
        V, W, blocks = real
        r, Ve = _equilibrate(V, blocks)
        cond = float(np.linalg.cond(Ve))
        if np.isfinite(cond) and cond <= TRANSFORM_COND_LIMIT:
            Sr = S * r
            We = np.linalg.solve(Ve, np.eye(n))
            return Realisation(Sr[:, None] * Ve, We * (1.0 / Sr)[None, :], tuple(blocks), cond, S)
    return Realisation(np.diag(S), np.diag(1.0 / S), (Block(KIND_DENSE, n, tuple(As.ravel())),), 1.0, S)


def _pow2(x: np.ndarray) -> np.ndarray:
    return 2.0 ** np.round(np.log2(np.where(x > 0, x, 1.0)))


def _equilibrate(V: np.ndarray, blocks: list[Block], sweeps: int = 6) -> tuple[np.ndarray, np.ndarray]:
    """Row scaling ``r`` (powers of two) and the rescaled ``V`` with rows and blocks of columns of
    unit size: the conditioning that the runtime's round-off actually sees.

    Rows are the states; scaling them is an exact change of units.  Columns are scaled per block
    (one factor for a pair or a dense block), which keeps ``T`` unchanged.
    """
    r = np.ones(V.shape[0])
    V = V.copy()
    starts = np.cumsum([0] + [b.size for b in blocks])
    for _ in range(sweeps):
        f = _pow2(np.linalg.norm(V, axis=1))
        V /= f[:, None]
        r *= f
        for k0, k1 in zip(starts[:-1], starts[1:], strict=True):
            V[:, k0:k1] /= _pow2(np.array([np.linalg.norm(V[:, k0:k1]) / np.sqrt(k1 - k0)]))[0]
    return r, V


def _try_blocks(As: np.ndarray) -> tuple[np.ndarray, np.ndarray, list[Block]] | None:
    n = As.shape[0]
    lam, _, cond = _eig_conditions(As)
    bad = cond > EIG_COND_LIMIT
    if not bad.any():
        V, blocks = _modal(As)
        W = np.linalg.solve(V, np.eye(n))
        return V, W, blocks
    if bad.all():
        return None
    # eigenvalues to keep together: the ill-conditioned ones (and their conjugates)
    bad_set = lam[bad]

    def is_bad(re: float, im: float) -> bool:
        z = complex(re, im)
        return bool(np.min(np.abs(bad_set - z)) <= 1e-6 * max(1.0, abs(z)) or
                    np.min(np.abs(np.conj(bad_set) - z)) <= 1e-6 * max(1.0, abs(z)))

    T, Q, k = sla.schur(As, output="real", sort=is_bad)
    if k == 0 or k == n:
        return None
    T11, T12, T22 = T[:k, :k], T[:k, k:], T[k:, k:]
    # [[I, X], [0, I]]⁻¹ T [[I, X], [0, I]] = diag(T11, T22) when T11 X − X T22 = −T12
    X = sla.solve_sylvester(T11, -T22, -T12)
    if not np.all(np.isfinite(X)) or np.linalg.norm(X) > 1e6:
        return None
    V22, blocks22 = _modal(T22)
    V = Q @ np.block([[np.eye(k), X @ V22], [np.zeros((n - k, k)), V22]])
    W = np.linalg.solve(V, np.eye(n))
    return V, W, [Block(KIND_DENSE, k, tuple(T11.ravel()))] + blocks22
