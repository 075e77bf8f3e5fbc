r"""Free vibrations: eigenpulsations, mass-normalised shapes, decoupled blocks, degeneracy, mechanisms.

The symmetric generalised eigenproblem ``K_r φ = p² M_r φ`` (eqs. 17–19, 25) is solved in its
factored form: with ``K_r = G Gᵀ`` (each chain's factor, see ``Chain.stiffness_factor``) and
``M_r = L Lᵀ``, the eigenpulsations are the singular values of ``L⁻¹ G`` — computed by a Jacobi
SVD, which keeps every eigenpulsation to high *relative* accuracy even when one chain is 10¹⁰
times stiffer than the others. Zero-stiffness motions (mechanisms) are found
geometrically, as the intersection of all chains' motion spaces, and come out as exact zeros.
"""
from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol

import numpy as np
import scipy.linalg as sla
from scipy.linalg import lapack

from .chains import cholesky_lower
from .conditioning import NumericalRangeError
from .screws import IDENTITY6

if TYPE_CHECKING:  # matplotlib is imported by plot() alone
    from matplotlib.axes import Axes


class _Reading(Protocol):
    @property
    def reading(self) -> str: ...


class ModalModel(Protocol):
    """What :func:`modes` reads of a :class:`~vibmodel.mechanics.platform.Model` (a structural type:
    platform.py calls this module, so this module does not import platform.py back)."""

    @property
    def mass(self) -> np.ndarray: ...
    @property
    def stiffness(self) -> np.ndarray: ...
    @property
    def dof(self) -> int: ...
    @property
    def mechanism_dof(self) -> int: ...
    @property
    def ref_mass(self) -> np.ndarray: ...
    @property
    def ref_factor(self) -> np.ndarray: ...
    @property
    def ref_to_coordinates(self) -> np.ndarray: ...
    @property
    def U(self) -> np.ndarray: ...
    @property
    def coordinates(self) -> tuple: ...
    @property
    def situation(self) -> str: ...
    @property
    def platform(self) -> _Reading: ...

DEGENERACY_RTOL = 1e-6
COUPLING_RTOL = 1e-9


@dataclass(frozen=True)
class Modes:
    """Result of :func:`modes`.

    Attributes
    ----------
    eigenpulsations : ndarray (n,)
        ``p`` in 1/s, descending (as in the paper); zeros for mechanism motions.
    shapes : ndarray (n, n)
        Mass-normalised shapes in the generalised coordinates (columns, same order).
    shapes_delta : ndarray (6, n)
        The same shapes as platform displacements ``Δ = U_r φ`` (rad, m).
    coordinates : tuple of str
    blocks : tuple of tuple of str
        Decoupled groups of coordinates (connected components of the coupling of ``M_r`` and ``K_r``).
    degenerate : tuple of tuple of int
        Groups of mode indices (into ``eigenpulsations``) with equal eigenpulsations (rtol 1e-6).
    mechanism_dof : int
        Number of zero-stiffness motions.
    situation : str
    reading : str
    kinds : tuple of str
        Per mode: ``"platform"``, ``"strut <chain>"`` (a mode whose kinetic energy is mostly in that
        chain's bars) or ``"zero"`` (a motion without strain energy). Empty: every mode is a platform
        mode but the mechanism motions (see :attr:`labels`).
    """

    eigenpulsations: np.ndarray
    shapes: np.ndarray
    shapes_delta: np.ndarray
    coordinates: tuple
    blocks: tuple
    degenerate: tuple
    mechanism_dof: int
    situation: str = ""
    reading: str = ""
    kinds: tuple = ()

    @property
    def labels(self) -> tuple:
        """:attr:`kinds`, or for the paper's idealisation ``"platform"`` for each mode and ``"zero"`` for
        the mechanism motions (the last ``mechanism_dof`` modes)."""
        if self.kinds:
            return tuple(self.kinds)
        n, k = len(self.eigenpulsations), self.mechanism_dof
        return ("platform",) * (n - k) + ("zero",) * k

    @property
    def frequencies(self) -> np.ndarray:
        """Frequencies ``p / 2π`` in Hz, descending."""
        return self.eigenpulsations / (2 * np.pi)

    @property
    def dof(self) -> int:
        """Number of generalised coordinates."""
        return len(self.coordinates)

    def to_dict(self) -> dict:
        """JSON-ready dictionary (lists of floats)."""
        return {
            "eigenpulsations": [float(p) for p in self.eigenpulsations],
            "frequencies_hz": [float(f) for f in self.frequencies],
            "dof": self.dof,
            "coordinates": list(self.coordinates),
            "shapes": [[float(v) for v in row] for row in self.shapes],
            "shapes_delta": [[float(v) for v in row] for row in self.shapes_delta],
            "blocks": [list(b) for b in self.blocks],
            "degenerate": [list(g) for g in self.degenerate],
            "mechanism_dof": int(self.mechanism_dof),
            "situation": self.situation,
            "reading": self.reading,
            "kinds": list(self.labels),
        }

    def plot(self, ax: Axes | None = None) -> Axes:
        """Stem plot of the eigenpulsations (1/s) by mode index; returns the matplotlib Axes."""
        import matplotlib.pyplot as plt
        if ax is None:
            _, ax = plt.subplots()
        idx = np.arange(1, self.dof + 1)
        ax.stem(idx, self.eigenpulsations)
        ax.set_xlabel("mode index (descending)")
        ax.set_ylabel("eigenpulsation p (1/s)")
        ax.set_title(f"{self.situation} ({self.reading} reading)" if self.reading else self.situation)
        return ax


def coupling_blocks(matrices: Sequence[np.ndarray], labels: Sequence[str],
                    rtol: float = COUPLING_RTOL) -> tuple[tuple[str, ...], ...]:
    """Connected components of the coupling pattern of symmetric ``matrices``.

    Entry ``(i, j)`` couples ``i`` and ``j`` when ``|X_ij| > rtol · sqrt(|X_ii X_jj|)`` (or, for a
    zero diagonal, ``rtol · max|X|``) in any of the matrices. Blocks are ordered by their first
    coordinate, each in coordinate order.
    """
    n = len(labels)
    if n == 0:
        return ()
    pairs = _pair_links(matrices, n, rtol)
    if pairs is None:
        rows = _links(matrices, n, rtol)
        pairs = [(i, j) for i in range(n) for j in range(i + 1, n) if rows[i][j] or rows[j][i]]
    root = list(range(n))               # each coordinate's block, named by its smallest member
    for i, j in pairs:
        a, b = root[i], root[j]
        if a != b:
            lo, hi = (a, b) if a < b else (b, a)
            root = [lo if r == hi else r for r in root]
    blocks: dict[int, list] = {}
    for i, r in enumerate(root):
        blocks.setdefault(r, []).append(labels[i])
    return tuple(tuple(b) for b in blocks.values())


def _pair_links(matrices: Sequence[np.ndarray], n: int, rtol: float) -> list | None:
    """The coupled pairs ``(i, j)``, ``i < j``, of :func:`coupling_blocks` for the usual pair
    ``(M, K)`` of ``n × n`` arrays with nonzero diagonals, in floats; else None (see :func:`_links`).

    At the model's size (n ≤ 6) a pass over nested lists costs a fraction of the dozen array calls
    :func:`_links` makes; the tests are the same expressions, ``|X_ij| > rtol · (√|X_ii| √|X_jj|)``
    (either triangle), so the decisions are identical."""
    if len(matrices) != 2:
        return None
    M, K = matrices
    if not (isinstance(M, np.ndarray) and isinstance(K, np.ndarray) and M.shape == K.shape == (n, n)):
        return None
    m, k = M.tolist(), K.tolist()
    dm = [math.sqrt(abs(m[i][i])) for i in range(n)]
    dk = [math.sqrt(abs(k[i][i])) for i in range(n)]
    if 0.0 in dm or 0.0 in dk:          # a zero diagonal entry: the general rule (scale by max|X|)
        return None
    out = []
    for i in range(n):
        mi, ki, dmi, dki = m[i], k[i], dm[i], dk[i]
        for j in range(i + 1, n):
            tm, tk = rtol * (dmi * dm[j]), rtol * (dki * dk[j])
            if abs(mi[j]) > tm or abs(ki[j]) > tk or abs(m[j][i]) > tm or abs(k[j][i]) > tk:
                out.append((i, j))
    return out


def _links(matrices: Sequence[np.ndarray], n: int, rtol: float) -> list:
    """The coupling pattern of :func:`coupling_blocks` (rows of booleans), with arrays."""
    A = np.abs(np.array(matrices, dtype=float).reshape(-1, n, n))   # all matrices at once: few array calls
    d = np.sqrt(A.diagonal(axis1=1, axis2=2))
    scale = d[:, :, None] * d[:, None, :]
    if not scale.all():
        top = A.max(axis=(1, 2))
        fill = np.where(top > 0, top, 1.0)[:, None, None]
        scale = np.where(scale == 0, fill, scale)
    adj = (A > rtol * scale).any(axis=0)
    adj[range(n), range(n)] = True
    return adj.tolist()                 # a few coordinates: plain Python graph search beats array calls


def degenerate_groups(values: Sequence[float] | np.ndarray, rtol: float = DEGENERACY_RTOL) -> tuple[tuple[int, ...], ...]:
    """Groups (size ≥ 2) of indices of a descending array whose consecutive values agree to ``rtol``."""
    groups, current = [], [0] if len(values) else []
    for i in range(1, len(values)):
        a, b = values[i - 1], values[i]
        if abs(a - b) <= rtol * max(abs(a), abs(b)) or (a == 0 and b == 0):
            current.append(i)
        else:
            if len(current) > 1:
                groups.append(tuple(current))
            current = [i]
    if len(current) > 1:
        groups.append(tuple(current))
    return tuple(groups)


def _left_singular(W: np.ndarray, nonzero: bool | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Singular values (descending, length n) and a full orthonormal set of left singular vectors
    (n × n) of ``W`` (n × r), by LAPACK's preconditioned Jacobi SVD ``dgejsv``, which keeps high
    relative accuracy for column-graded matrices (Demmel & Veselić 1992; Drmač & Veselić 2008).
    ``nonzero``: whether ``W`` has a nonzero entry, when the caller knows."""
    n, r = W.shape
    if r == 0 or not (W.any() if nonzero is None else nonzero):
        return np.zeros(n), np.eye(n)
    # only the vectors used are computed (JOBV/JOBU = 'N', coded 3 by SciPy): half the cost of both sets
    if n >= r:
        sva, u, _, work, _, info = lapack.dgejsv(W, jobv=3)
        left = u if u.shape[1] == r else u[:, :r]
    else:
        sva, _, v, work, _, info = lapack.dgejsv(W.T, jobu=3)
        left = v
    if info != 0:  # pragma: no cover - LAPACK failure fallback
        left, sva, _ = np.linalg.svd(W, full_matrices=False)
        work = np.ones(2)
    scale, unscale = work.tolist()[:2]       # σ = sva · work[0]/work[1]; the ratio is 1 unless dgejsv rescaled
    sigma = sva                              # one value per column of left (r ≤ n, or n of the transpose)
    if scale != unscale:
        sigma = sigma * (scale / unscale)
    if left.shape[1] < n:
        left = np.hstack([left, sla.null_space(left.T)])
        sigma = np.concatenate([sigma, np.zeros(n - sigma.size)])
    return sigma, left


def check_resolved(W: np.ndarray, sigma: np.ndarray, mechanism_dof: int, rows: list | None = None) -> None:
    """Raise :class:`~vibmodel.errors.InputError` unless ``W`` is finite and every non-mechanism
    eigenpulsation in ``sigma`` (descending before the mechanism zeros) is positive and finite
    (``rows``: ``W.tolist()`` when the caller has it).

    The conditioning checks of the assembly make this unreachable for validated inputs; it is the
    last guard that keeps "a zero the mechanism count does not know" and NaN out of every output.
    """
    if not _all_finite(W, rows):
        raise NumericalRangeError("chains", "stiffness and mass give non-finite modal matrices (overflow)")
    _check_values(sigma, mechanism_dof)


def _all_finite(W: np.ndarray, rows: list | None = None) -> bool:
    """Every entry of the small 2-D array ``W`` (``rows``: ``W.tolist()`` when the caller has it) is
    finite: an exact sum (``math.fsum``) of its entries is finite exactly when each is (a NaN or an
    infinity makes it non-finite); when the finite sum itself overflows, or both infinities occur
    (``fsum`` raises), the entries are tested one by one."""
    try:
        return math.isfinite(math.fsum(itertools.chain.from_iterable(W.tolist() if rows is None else rows)))
    except (OverflowError, ValueError):
        return bool(np.isfinite(W).all())


_NO_VALUES = np.zeros(0)
_NO_VALUES.setflags(write=False)


def _check_values(sigma: np.ndarray, mechanism_dof: int, sv: list | None = None) -> None:
    """The eigenpulsation part of :func:`check_resolved` (``sv``: ``sigma.tolist()`` when the caller has it)."""
    if sv is None:
        sv = sigma.tolist()
    if sv and min(sv) > 0.0 and math.isfinite(sum(sv)):   # the usual case, in floats (a NaN makes the sum NaN)
        return
    elastic = np.sort(sigma)[::-1][: sigma.size - mechanism_dof] if sigma.size else sigma
    if elastic.size and not (np.all(np.isfinite(elastic)) and elastic.min() > 0):
        raise NumericalRangeError("chains", f"{int(np.sum(~(elastic > 0)))} eigenpulsation(s) are not resolved in "
                                            "double precision (zero although no motion is free): the chains' "
                                            "stiffnesses differ too much")


def _largest_is_negative(col: list) -> bool:
    """The first of the largest-magnitude entries of the finite ``col`` is negative (``max(col,
    key=abs) < 0``, from one ``max`` and one ``min`` without a key function: a tie between ``a`` and
    ``−a`` goes to the first in ``col``; a zero column is not negative)."""
    hi, lo = max(col), min(col)
    if hi != -lo:
        return -lo > hi
    return hi != 0.0 and col.index(lo) < col.index(hi)


#: row k: −1.0 in the columns j whose bit ``1 << j`` is set in k, else 1.0 (n ≤ 6 coordinates): the
#: signs of :func:`modes` as a read-only row instead of an array made from a list at each call
_SIGN_ROWS = np.array([[-1.0 if k >> j & 1 else 1.0 for j in range(6)] for k in range(64)])
_SIGN_ROWS.setflags(write=False)


def _is_identity(Q: np.ndarray) -> bool:
    """``Q`` is bit for bit the 6×6 identity (the all-elastic model assembled at the centre of mass)."""
    return Q is IDENTITY6 or (Q.shape == (6, 6) and Q.tobytes() == _EYE_BYTES)


_EYE_BYTES = np.eye(6).tobytes()


def modes(model: ModalModel, degeneracy_rtol: float = DEGENERACY_RTOL, coupling_rtol: float = COUPLING_RTOL) -> Modes:
    """Eigenpulsations and mass-normalised mode shapes of ``model`` (eqs. 17–19; 25 with a rigid chain).

    Parameters
    ----------
    model : Model
        The assembled model (any object with the attributes of :class:`ModalModel`).
    degeneracy_rtol : float
        Relative gap below which eigenpulsations are reported as degenerate.
    coupling_rtol : float
        Relative size below which a matrix entry is treated as zero when finding decoupled blocks.

    Returns
    -------
    Modes
    """
    M, K = model.mass, model.stiffness
    n = model.dof
    k = model.mechanism_dof
    # In the well-conditioned coordinates q̃ (about the centre of mass): K̃ = G Gᵀ, M̃ = L Lᵀ;
    # p_j are the singular values of L⁻¹ G, shapes φ̃ = L⁻ᵀ u_j, and q = Q q̃.
    L = cholesky_lower(model.ref_mass)
    # L⁻¹ by LAPACK dtrtri (unblocked at this size): a multi-column triangular solve (dtrtrs → BLAS trsm)
    # can take milliseconds on a loaded machine (threaded kernel), a triangular inverse and products do not
    Linv, info = lapack.dtrtri(L, lower=1)
    if info != 0:  # pragma: no cover - L is a Cholesky factor of a checked positive definite matrix
        raise np.linalg.LinAlgError("singular mass factor")
    # ndarray.dot: the same BLAS products as @, without the matmul ufunc's dispatch (a few µs cold)
    W = Linv.dot(model.ref_factor)
    rows = W.tolist()
    check_resolved(W, _NO_VALUES, k, rows)       # never hand LAPACK a NaN (its XERBLA prints on stdout)
    sigma, left = _left_singular(W, any(map(any, rows)))
    if k:
        sigma[n - k:] = 0.0   # mechanism motions are known geometrically: exact zeros
    sv = sigma.tolist()
    _check_values(sigma, k, sv)
    Q = model.ref_to_coordinates
    phi = Linv.T.dot(left)
    if not _is_identity(Q):
        phi = Q.dot(phi)
    if sv != sorted(sv, reverse=True):          # dgejsv's order is descending already (sv is finite)
        order = sorted(range(len(sv)), key=lambda i: -sv[i])  # stable, descending
        sigma, phi = sigma[order], phi[:, order]
        sv = sigma.tolist()
    # Deterministic sign: each column's largest-magnitude component (the first of equal ones) positive;
    # a zero largest component keeps its sign.
    flip = 0
    for j, col in enumerate(phi.T.tolist()):
        if _largest_is_negative(col):
            flip |= 1 << j
    if flip:
        phi *= _SIGN_ROWS[flip, :n]   # one broadcast product (x·1.0 = x, x·(−1.0) = −x exactly)
    return Modes(
        eigenpulsations=sigma,
        shapes=phi,
        shapes_delta=phi.copy() if _is_identity(model.U) else model.U.dot(phi),
        coordinates=tuple(model.coordinates),
        blocks=coupling_blocks([M, K], model.coordinates, coupling_rtol),
        degenerate=degenerate_groups(sv, degeneracy_rtol),
        mechanism_dof=k,
        situation=model.situation,
        reading=model.platform.reading,
    )
