"""Real block-diagonal realisation of ``dx/dt = A x + B u`` for exact steps of any size.

``A = V T W`` with ``W = V⁻¹`` and ``T`` block diagonal:

* kind 1, a real eigenvalue ``λ``: the 1×1 block ``[λ]``;
* kind 2, a complex pair ``σ ± iω``: the 2×2 block ``[[σ, ω], [-ω, σ]]``;
* kind 3, a dense block for eigenvalues whose modal form is ill-conditioned (defective or
  nearly defective clusters); the runtime steps it with a scaling-and-squaring Padé
  exponential (Al-Mohy and Higham 2009, exact power norms).

Eigenvalues of kinds 1 and 2 are refined by two Newton steps whose residuals are computed with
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


# ---- error-free transformations (Dekker / Knuth; Ozaki et al. for products), vectorised ----------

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


def _slices(X: np.ndarray, axis: int, n: int) -> list[np.ndarray]:
    """Error-free split ``X = Σ X_k`` (Ozaki, Ogita, Oishi and Rump 2012): each slice's entries share,
    row by row (``axis=1``) or column by column (``axis=0``), one exponent grid coarse enough that a
    product of two slices over ``n`` terms is computed exactly in double precision."""
    beta = int(np.ceil((53 + np.log2(max(n, 2))) / 2))
    out = []
    R = X.copy()
    for _ in range(4):                               # 4 × ~21 bits: every bit of a double (and more)
        mu = np.max(np.abs(R), axis=axis, keepdims=True)
        if not np.any(mu):
            break
        sigma = np.where(mu > 0, 2.0 ** (np.ceil(np.log2(np.where(mu > 0, mu, 1.0))) + beta), 0.0)
        S = (R + sigma) - sigma
        out.append(S)
        R = R - S
    return out or [np.zeros_like(X)]


def _matmul2(A: np.ndarray, V: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``A V`` in doubled precision ``hi + lo``: the exact products of the slices, summed error-free."""
    n = A.shape[1]
    hi = np.zeros((A.shape[0], V.shape[1]))
    lo = np.zeros_like(hi)
    for Ak in _slices(A, 1, n):
        for Vl in _slices(V, 0, n):
            hi, e = _two_sum(hi, Ak @ Vl)             # each product exact (the slices' grids)
            lo = lo + e
    return _two_sum(hi, lo)


def _residuals(A: np.ndarray, lam: np.ndarray, V: np.ndarray) -> np.ndarray:
    """``A v_k − λ_k v_k`` for every column ``v_k`` of ``V`` (complex), the products in doubled precision."""
    ar, ai = _matmul2(A, np.real(V))
    br, bi = _matmul2(A, np.imag(V))
    lr, li = np.real(lam)[None, :], np.imag(lam)[None, :]
    vr, vi = np.real(V), np.imag(V)
    parts_re = [ar, ai, *_two_prod(-lr, vr), *_two_prod(li, vi)]
    parts_im = [br, bi, *_two_prod(-lr, vi), *_two_prod(-li, vr)]

    def total(parts: list[np.ndarray]) -> np.ndarray:
        s, c = np.zeros_like(parts[0]), np.zeros_like(parts[0])
        for x in parts:
            s, e = _two_sum(s, x)
            c = c + e
        return s + c

    return total(parts_re) + 1j * total(parts_im)


def refine_eigenpairs(A: np.ndarray, lam: np.ndarray, V: np.ndarray, which: np.ndarray,
                      W: np.ndarray | None = None) -> tuple[
        np.ndarray, np.ndarray, np.ndarray]:
    """Newton steps on ``(A − λI) v = 0, eᵀv = 1`` for the eigenpairs ``which`` of the complete
    eigen-decomposition ``A V = V diag(λ)``; returns ``(λ_hi, λ_lo, v)`` (1/s), one column per pair.

    Each step solves the bordered Newton system in the eigenbasis (``W = V⁻¹`` once, O(n²) per pair
    instead of one O(n³) factorisation each); the residual is computed in doubled precision, so the
    corrections are accurate to about ``ε²κ²|λ|``: ``λ_hi + λ_lo`` represents the eigenvalue of the
    stored ``A`` far beyond double, and ``v`` is accurate to the working precision even for
    eigenvalues far smaller than ``‖A‖``. A pair whose correction is not small (a cluster, a
    multiple eigenvalue) keeps its double values, as a simple eigenvalue's Newton step would be
    meaningless there; within a cluster of relative width 1e-8 no component is corrected.
    """
    if W is None:
        W = np.linalg.solve(V, np.eye(V.shape[0], dtype=complex))
    hi = lam[which].astype(complex)
    lo = np.zeros_like(hi)
    Vk = V[:, which].astype(complex)
    ok = np.ones(hi.size, dtype=bool)
    for _ in range(2):
        hi, lo, Vk, ok = _newton_all(A, lam, V, W, which, hi, Vk, ok)
    return hi, lo, Vk


def _newton_all(A: np.ndarray, lam: np.ndarray, V: np.ndarray, W: np.ndarray, which: np.ndarray, mu: np.ndarray,
                Vk: np.ndarray, ok: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray,
                                                                          np.ndarray]:
    m = mu.size
    cols = np.arange(m)
    p = np.argmax(np.abs(Vk), axis=0)
    Vk = Vk / Vk[p, cols][None, :]
    rho = W @ _residuals(A, mu, Vk)                   # the residuals in the eigenbasis
    s = (W @ Vk)[which, cols]                          # v ≈ s · V[:, i]
    gap = lam[:, None] - mu[None, :]
    near = np.abs(gap) <= 1e-8 * np.maximum(np.abs(mu)[None, :], 1e-300)
    with np.errstate(divide="ignore", invalid="ignore"):
        X = np.where(near, 0.0, -rho / np.where(near, 1.0, gap))
    dl = rho[which, cols] / s
    # the component along v itself: the normalisation e_pᵀ d = 0
    X[which, cols] = -(V[p, :] * X.T).sum(axis=1) / V[p, which]
    D = V @ X
    small = np.isfinite(dl) & np.all(np.isfinite(D), axis=0) & (np.abs(dl) <= 1e-8 * np.maximum(np.abs(mu), 1e-300)) \
        & (np.linalg.norm(D, axis=0) <= 1e-6 * np.linalg.norm(Vk, axis=0))
    ok = ok & small
    hr, lr = _two_sum(np.real(mu), np.where(ok, np.real(dl), 0.0))
    hi_, li = _two_sum(np.imag(mu), np.where(ok, np.imag(dl), 0.0))
    new_lo = np.where(ok, lr + 1j * li, 0.0)
    return hr + 1j * hi_, new_lo, np.where(ok[None, :], Vk + D, Vk), ok


def _eig_conditions(A: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray | None, np.ndarray]:
    """Eigenvalues, right eigenvectors ``V``, ``W = V⁻¹`` (None when ``V`` is singular) and each eigenvalue's
    condition number ``‖w_i‖ ‖v_i‖``, the left eigenvectors ``w_i`` being the rows of ``W`` (normalised so
    that ``w_iᵀ v_i = 1``)."""
    lam, VR = sla.eig(A)
    try:
        W = np.linalg.solve(VR, np.eye(A.shape[0], dtype=complex))
    except np.linalg.LinAlgError:
        return lam, VR, None, np.full(lam.shape, np.inf)
    cond = np.linalg.norm(W, axis=1) * np.linalg.norm(VR, axis=0)
    return lam, VR, W, np.where(np.isfinite(cond), cond, np.inf)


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


def _modal(A: np.ndarray, lam: np.ndarray | None = None, VR: np.ndarray | None = None,
           W: np.ndarray | None = None) -> tuple[np.ndarray, list[Block]]:
    """Real modal basis of the block ``A`` (all eigenvalues simple and well conditioned); ``lam, VR`` its
    eigen-decomposition and ``W = VR⁻¹`` when already computed."""
    if lam is None or VR is None:
        lam, VR = sla.eig(A)
    n = A.shape[0]
    pairs = _pairs(lam)
    lam_use = np.array([complex(lam[i].real, 0.0) if j is None else lam[i] for i, j in pairs])
    Vuse = VR.astype(complex)
    which = np.array([i for i, _ in pairs], dtype=int)
    for k, (i, j) in enumerate(pairs):
        if j is None:
            Vuse[:, i] = np.real(VR[:, i])
        lam[i] = lam_use[k]
    W = W if W is not None and np.array_equal(Vuse, VR) else None     # real vectors already real: V⁻¹ holds
    hi, lo, Vk = refine_eigenpairs(A, lam, Vuse, which, W) if pairs else (np.zeros(0), np.zeros(0), np.zeros((n, 0)))
    cols: list[np.ndarray] = []
    blocks: list[Block] = []
    for k, (_, j) in enumerate(pairs):
        if j is None:
            v = np.real(Vk[:, k])
            blocks.append(Block(KIND_REAL, 1, (hi[k].real, lo[k].real)))
            cols.append(v / np.linalg.norm(v))
        else:
            v = Vk[:, k] / np.linalg.norm(Vk[:, k])
            # A a = σ a − ω b, A b = ω a + σ b for v = a + i b, λ = σ + i ω
            blocks.append(Block(KIND_PAIR, 2, (hi[k].real, lo[k].real, hi[k].imag, lo[k].imag)))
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
    lam, VR, Winv, cond = _eig_conditions(As)
    bad = cond > EIG_COND_LIMIT
    if not bad.any():
        V, blocks = _modal(As, lam.copy(), VR, Winv)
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
