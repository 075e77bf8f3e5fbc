r"""Classical 3-D Euler–Bernoulli frame finite elements of a rigid platform on chains of bars with
mass, joint springs/dampers and a moving base: the independent reference of issue 25.

Nothing here imports vibmodel; the input is plain data (:mod:`strut_spec`, read from the platform
file with ``tomllib``). Units SI throughout.

Model
-----
* Nodal DOFs ``[ux uy uz rx ry rz]`` at node points, global axes (FE ordering, *not* the screw
  ordering). A bar of density ρ > 0 is cut into ``n`` equal elements; a massless elastic bar is one
  element (its static stiffness is exact); a rigid bar is a massless rigid link (no element).
* Element: the standard 12×12 local stiffness (axial ``EA/L``, torsion ``G Ix/L``, bending ``E Iz`` in
  x–y, ``E Iy`` in x–z, ``ry = -dw/dx``) and the consistent mass: axial ``ρA`` and torsion ``ρ(Iy+Iz)``
  with linear shape functions, transverse ``ρA`` with cubic Hermite functions, **no rotary inertia of
  bending**. Local frame: x from bar start to end, y the section's hint projected, else e_Z × x
  (e_Y projected when x ∥ e_Z).
* Platform: one 6-DOF node at the centre of mass, mass ``m``, central inertia ``J``; bar ends on it
  are rigidly attached (master–slave).
* A connection point (first bar's start, junctions, last bar's end) has two sides. The base-side
  node is the body-side node plus ``S q``: ``q`` the coordinates of the joints at that point, ``S``
  their released relative motions at the point (rotation about a unit ``a`` through ``at``:
  ``[a × (p − at); a]``; translation along ``a``: ``[a; 0]``). Every other relative motion is tied
  exactly (the constraint is eliminated by this transformation, no penalty). A joint's spring and
  damper act on its own ``q``. The base side of the last point is the base: its motion is the rigid
  motion of the base screw ``Δ_b = [θ_b; δ_b]`` about O at that point.
* A chain whose last bars are rigid closes a loop (node known twice): that closure is eliminated by
  a null-space basis (SVD), the only rank decision on kinematics besides the two below.
* Massless directions (motions moving no node of a massive element nor the platform, found from
  the kinematic map by an SVD of dimensionless, column-normalised rows) are condensed statically —
  Guyan on exactly massless DOFs is exact — through the factor ``K_light = FᵀF`` of the massless
  elements and joint springs, so a zero-energy massless motion (a massless SPS leg spinning) drops
  out. A massive zero-energy motion (that leg with ρ Ip > 0) is a genuine zero mode.

Outputs: eigenpulsations (``scipy.linalg.eigh`` of the condensed pencil, each refined by its Rayleigh
quotient) and the transmissibility ``T(ω)`` (6×6 complex, platform absolute motion screw about O
``[θX θY θZ δX δY δZ]`` per unit base motion screw) by a direct harmonic solve of the full
undamped-plus-joint-dampers system with iterative refinement. :class:`Reference` extrapolates both
in the element size (Richardson in h², then h⁴) over meshes ``n, 2n, 4n``.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from .strut_assembly import Assembly, assemble, screw_of_centre
from .strut_spec import PlatformSpec, massless

__all__ = ["System", "reduce_system", "eigenpulsations", "transmissibility", "richardson",
           "observed_order", "ModesResult", "Reference"]

RANK_TOL = 1e-10        # relative singular-value threshold of the kinematic and factor rank decisions
ZERO_TOL = 1e-10        # a mode with ω² below ZERO_TOL × cut² is a genuine zero mode



# ----------------------------------------------------------------------------- reduction
def _normalised_svd(A: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, int]:
    """SVD of ``A`` with unit-norm columns: ``(U, s, Vt, 1/norms, rank)`` (zero columns kept as zero,
    so they fall in the null space); the rank uses :data:`RANK_TOL` relative to the largest value."""
    if A.shape[1] == 0:
        return np.zeros((A.shape[0], 0)), np.zeros(0), np.zeros((0, 0)), np.zeros(0), 0
    norms = np.linalg.norm(A, axis=0)
    inv = np.where(norms > 0, 1.0 / np.where(norms > 0, norms, 1.0), 1.0)
    if A.shape[0] == 0:
        return np.zeros((0, 0)), np.zeros(0), np.eye(A.shape[1]), inv, 0
    U, s, Vt = np.linalg.svd(A * inv, full_matrices=True)
    r = int(np.sum(s > RANK_TOL * s[0])) if s.size and s[0] > 0 else 0
    return U, s, Vt, inv, r


def _complement(Y: np.ndarray) -> np.ndarray:
    """Coordinate axes completing the columns of ``Y`` to a basis: all axes but the ``Y.shape[1]`` ones
    a column-pivoted QR of ``Yᵀ`` picks (so the kept coordinates are not mixed, and a stiff spring
    on one of them does not spread its magnitude over the others)."""
    n, m = Y.shape
    if m == 0:
        return np.eye(n)
    _, _, piv = sla.qr(Y.T, pivoting=True, mode="economic")
    return np.eye(n)[:, np.sort(piv[m:])]


def _row_scale(n_rows: int, length: float) -> np.ndarray:
    """Divide the translation rows of 6-row node blocks by the length scale (dimensionless rows)."""
    return np.tile(np.r_[np.full(3, 1.0 / length), np.ones(3)], n_rows // 6)


def _embed(N: int, P: np.ndarray, R: np.ndarray, W: np.ndarray) -> sp.csr_matrix:
    """Sparse ``N × (len(P) + W.shape[1])`` map: identity from the first ``len(P)`` new coordinates to
    ``x_P``, ``W`` from the others to ``x_R``."""
    nP = len(P)
    rr, cc = np.nonzero(W)
    rows = np.r_[P, R[rr]]
    cols = np.r_[np.arange(nP), nP + cc]
    vals = np.r_[np.ones(nP), W[rr, cc]]
    return sp.csr_matrix((vals, (rows, cols)), shape=(N, nP + W.shape[1]))


def _pad(A: sp.spmatrix, n: int) -> sp.csr_matrix:
    return sp.block_diag([A, sp.csr_matrix((n, n))], format="csr") if n else A.tocsr()


@dataclass(frozen=True)
class System:
    """The reduced platform (sparse matrices, dense couplings).

    Eigen: ``Kr = FrᵀFr``, ``Mr`` (massless directions condensed). Harmonic: ``K = FᵀF``, ``M``, ``C`` on the kept
    coordinates and their base couplings ``Kg``, ``Mg``, ``Cg`` (per unit base screw); the platform
    screw about O is ``S (out y + outg Δ_b)``.
    """

    Kr: sp.csr_matrix
    Mr: sp.csr_matrix
    Fr: sp.csr_matrix
    K: sp.csr_matrix
    F: sp.csr_matrix
    M: sp.csr_matrix
    C: sp.csr_matrix
    Kg: np.ndarray
    Mg: np.ndarray
    Cg: np.ndarray
    out: np.ndarray
    outg: np.ndarray
    S: np.ndarray


def reduce_system(a: Assembly) -> System:
    """Eliminate loop closures, split off the massless directions and condense them (module doc)."""
    N = a.M.shape[0]
    P = a.pinned
    R = np.setdiff1d(np.arange(N), P)
    lc = a.length
    D = np.where(a.trans[R], lc, 1.0)               # dimensionless coordinates for rank decisions
    # 1. loop closures Ac x + Ab Δ_b = 0 (x_P never appears in them)
    if a.Ac.shape[0]:
        if np.any(a.Ac[:, P]):
            raise NotImplementedError("a loop closure through a node of a massive element")
        rs = _row_scale(a.Ac.shape[0], lc)[:, None]
        U, s, Vt, inv, r = _normalised_svd(rs * a.Ac[:, R] * D)
        W1 = (D * inv)[:, None] * Vt[r:].T
        X1 = -(D * inv)[:, None] * (Vt[:r].T @ ((U[:, :r].T @ (rs * a.Ab)) / s[:r, None]))
    else:
        W1, X1 = np.diag(D), np.zeros((len(R), 6))
    # 2. massless directions: the null space of the massive nodes' rows (x_P = 0 there)
    g = (_row_scale(a.G.shape[0], lc)[:, None] * a.G[:, R]) @ W1
    _, _, Vt, inv, r = _normalised_svd(g[np.any(g != 0.0, axis=1)])
    Ym = inv[:, None] * Vt[r:].T
    Ws, Wm = W1 @ _complement(Ym), W1 @ Ym
    Ts = _embed(N, P, R, Ws)
    # 3. static condensation of the massless directions through the light factor Kl = FlᵀFl
    Uf, _, Vtf, invf, rf = _normalised_svd(np.asarray(a.Fl[:, R] @ Wm))
    Q = Uf[:, :rf]
    Fs = (a.Fl @ Ts).tocsc()
    nz = np.flatnonzero(np.diff(Fs.indptr))           # the columns the light factor touches
    Fnz = Fs[:, nz].toarray()
    Gnz = Fnz - Q @ (Q.T @ Fnz)
    ns = Ts.shape[1]
    light = sp.coo_matrix(Gnz.T @ Gnz)
    light = sp.csr_matrix((light.data, (nz[light.row], nz[light.col])), shape=(ns, ns))
    Kh_s = (Ts.T @ a.Kh @ Ts).tocsr()
    Mr = (Ts.T @ a.M @ Ts).tocsr()
    Kr = Kh_s + light
    gl = sp.coo_matrix(Gnz)
    Fr = sp.vstack([a.Fh @ Ts, sp.csr_matrix((gl.data, (gl.row, nz[gl.col])), shape=(Gnz.shape[0], ns))])
    # 4. harmonic coordinates: drop the massless directions free of every spring and damper
    N0 = invf[:, None] * Vtf[rf:].T
    _, _, Vth, invh, rh = _normalised_svd(np.asarray(a.Hl[:, R] @ (Wm @ N0)))
    Bm = _complement(N0 @ (invh[:, None] * Vth[rh:].T))     # all but the spring- and damper-free
    nm = Bm.shape[1]
    Th = _embed(N, P, R, np.hstack([Ws, Wm @ Bm]))
    K = _pad(Kh_s, nm) + Th.T @ a.Kl @ Th
    F = sp.vstack([sp.hstack([a.Fh @ Ts, sp.csr_matrix((a.Fh.shape[0], nm))]), a.Fl @ Th]).tocsr()
    M = _pad(Mr, nm)
    C = Th.T @ a.C @ Th
    zero = np.zeros((nm, 6))
    Kg = np.vstack([Ts.T @ (a.Khg + a.Kh[:, R] @ X1), zero]) + Th.T @ (a.Klg + a.Kl[:, R] @ X1)
    Mg = np.vstack([Ts.T @ (a.Mg + a.M[:, R] @ X1), zero])
    Cg = Th.T @ (a.Cg + a.C[:, R] @ X1)
    out = np.asarray((Th.T @ a.out.T).T)
    outg = a.out[:, R] @ X1
    sym = lambda m: (0.5 * (m + m.T)).tocsr()  # noqa: E731
    return System(sym(Kr), sym(Mr), Fr.tocsr(), sym(K), F, sym(M), sym(C), Kg, Mg, Cg, out, outg,
                  screw_of_centre(a.centre))


# ----------------------------------------------------------------------------- solutions
DENSE_MAX = 300          # below this many coordinates the eigenproblem is solved densely


def count_below(K: sp.spmatrix, M: sp.spmatrix, lam: float) -> int:
    """Number of eigenvalues of ``K φ = λ M φ`` below ``lam`` (Sylvester's law of inertia: the
    negative pivots of ``K − lam M = L D Lᵀ``, a SuperLU factorisation with symmetric ordering and no
    pivoting, which is then checked to be symmetric)."""
    lu = spla.splu((K - lam * M).tocsc(), permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                   options={"SymmetricMode": True})
    if not np.array_equal(lu.perm_r, lu.perm_c):
        raise RuntimeError("the inertia count needs a symmetric factorisation")
    return int(np.sum(lu.U.diagonal() < 0))


def _refined(F, M, vec) -> np.ndarray:
    """Rayleigh quotients ``|F φ|² / φᵀMφ`` of the columns of ``vec`` (``K = FᵀF``): each ω² exact to
    second order in its vector's error, so the eigensolver's absolute error eps·λ_max does not reach
    the low modes, and the energy taken from the strains, so it keeps its digits on fine meshes."""
    fv = F @ vec
    return np.einsum("ij,ij->j", fv, fv) / np.einsum("ij,ij->j", vec, M @ vec)


SLICE_MODES = 32          # at most this many modes per shift-invert run


def eigenpulsations(sys_: System, count: int | None = None, upto: float | None = None) -> np.ndarray:
    """Ascending eigenpulsations (1/s) of ``Kr φ = ω² Mr φ``: the lowest ``count`` (all if None), or
    (``upto`` given, 1/s) all of them up to ``upto``.

    Small systems: dense ``scipy.linalg.eigh``. Large ones: the interval is cut into slices of at
    most :data:`SLICE_MODES` modes by Sturm counts (:func:`count_below`), each slice solved by
    shift-invert Lanczos about its centre; every ω² is refined by its Rayleigh quotient.
    """
    K, M = sys_.Kr, sys_.Mr
    n = K.shape[0]
    if n <= DENSE_MAX:
        _, vec = sla.eigh(K.toarray(), M.toarray())
        lam = np.sort(_refined(sys_.Fr, M, vec))
        if upto is not None:
            lam = lam[:int(np.sum(lam <= upto**2 * (1.0 + 1e-9)))]
        return np.sqrt(np.clip(lam if count is None else lam[:count], 0.0, None))
    if upto is None:
        raise ValueError("a large system needs upto")
    top = upto**2 * (1.0 + 1e-9)
    lo = -1e-6 * top
    edges = [(lo, count_below(K, M, lo)), (top, count_below(K, M, top))]
    if edges[0][1]:
        raise RuntimeError("negative eigenvalues: the stiffness is not positive semi-definite")
    i = 0
    while i < len(edges) - 1:        # split any slice holding too many modes
        (a, ca), (b, cb) = edges[i], edges[i + 1]
        if cb - ca > SLICE_MODES:
            m = 0.5 * (a + b)
            edges.insert(i + 1, (m, count_below(K, M, m)))
        else:
            i += 1
    vals = []
    for (a, ca), (b, cb) in zip(edges[:-1], edges[1:], strict=True):
        c = cb - ca
        if c == 0:
            continue
        # the c nearest to the centre are the slice's; a few more Lanczos vectors than the slice holds
        # (a cluster of equal eigenvalues is found one copy after the other, tol = 0 waits for all)
        k = min(c + 6, n - 2)
        lam, vec = spla.eigsh(K.tocsc(), k=k, M=M.tocsc(), sigma=0.5 * (a + b), which="LM", tol=0.0)
        near = np.argsort(np.abs(lam - 0.5 * (a + b)))[:c]
        got = _refined(sys_.Fr, M, vec[:, near])
        slack = 1e-8 * top
        if np.any(got < a - slack) or np.any(got > b + slack):
            raise RuntimeError(f"the eigensolver missed modes in [{a:.6g}, {b:.6g}] (1/s²)")
        vals.append(got)
    lam = np.sort(np.concatenate(vals)) if vals else np.zeros(0)
    return np.sqrt(np.clip(lam, 0.0, None))


def transmissibility(sys_: System, omega) -> np.ndarray:
    """``T(ω)`` (len(omega), 6, 6), complex: platform screw about O per unit base screw about O,
    by a sparse LU of ``K − ω²M + iωC`` with two steps of iterative refinement."""
    omega = np.atleast_1d(np.asarray(omega, float))
    out = np.empty((len(omega), 6, 6), complex)
    for i, w in enumerate(omega):
        Z = (sys_.K - w * w * sys_.M + 1j * w * sys_.C).tocsc()
        f = -(sys_.Kg - w * w * sys_.Mg + 1j * w * sys_.Cg)
        lu = spla.splu(Z)
        x = lu.solve(f)
        D = -w * w * sys_.M + 1j * w * sys_.C
        for _ in range(2):       # residual with the stiffness through its strains (module doc)
            x = x + lu.solve(f - sys_.F.T @ (sys_.F @ x) - D @ x)
        out[i] = sys_.S @ (sys_.out @ x + sys_.outg)
    return out


# ----------------------------------------------------------------------------- convergence
def richardson(values) -> np.ndarray:
    """Extrapolate ``values[0..m-1]`` (meshes h, h/2, …) to h = 0 assuming ``v0 + a h² + b h⁴ + …``
    (m − 1 even powers eliminated)."""
    t = [np.asarray(v) for v in values]
    for k in range(1, len(t)):
        f = 4.0**k
        t = [(f * t[i + 1] - t[i]) / (f - 1.0) for i in range(len(t) - 1)]
    return t[0]


def observed_order(values) -> np.ndarray:
    """``log2(|v1 − v2| / |v2 − v3|)`` of the three finest meshes (nan where differences vanish)."""
    v1, v2, v3 = (np.asarray(v) for v in values[-3:])
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.log2(np.abs(v1 - v2) / np.abs(v2 - v3))


@dataclass(frozen=True)
class ModesResult:
    """Reference eigenpulsations below ``cut`` (1/s, ascending; the ``n_zero`` genuine zero modes
    first, as exact 0), their estimated relative error (the extrapolation over the meshes used against
    the one without the coarsest of them), the observed convergence orders (three finest meshes),
    the meshes used and each mesh's values."""

    omega: np.ndarray
    n_zero: int
    cut: float
    error: np.ndarray
    orders: np.ndarray
    levels: tuple
    per_level: np.ndarray


class Reference:
    """The reference of one platform, extrapolated in the element size h; cached on the instance.

    Meshes ``start, 2·start, 4·start, …`` elements per bar with mass are added until the estimated
    relative error of every mode below :attr:`cut` is at most ``tol`` (or ``max_level`` is reached);
    the extrapolation uses the finest ``depth`` meshes (``depth − 1`` even powers of h eliminated).

    Parameters
    ----------
    spec : PlatformSpec
    start, max_level : int
        Coarsest and finest admissible meshes (elements per bar with mass).
    tol : float
        Target of the estimated relative error of the modes.
    depth : int
        Number of meshes in the extrapolation (3: h², h⁴ eliminated; 4: h⁶ too).
    """

    def __init__(self, spec: PlatformSpec, start: int = 4, max_level: int = 64, tol: float = 5e-8,
                 depth: int = 4):
        self.spec, self.start, self.max_level, self.tol, self.depth = spec, start, max_level, tol, depth
        self._systems: dict = {}
        self._eig: dict = {}

    def system(self, n: int) -> System:
        """The reduced system with ``n`` elements per bar with mass."""
        if n not in self._systems:
            self._systems[n] = reduce_system(assemble(self.spec, n))
        return self._systems[n]

    @cached_property
    def massless_omega(self) -> np.ndarray:
        """Ascending eigenpulsations (1/s) of the same platform with massless bars."""
        return eigenpulsations(reduce_system(assemble(massless(self.spec), 1)))

    @cached_property
    def cut(self) -> float:
        """5 × the highest eigenpulsation of the massless-bar platform, 1/s."""
        return 5.0 * float(np.max(self.massless_omega))

    def below_cut(self, n: int, k: int = 0) -> np.ndarray:
        """Eigenpulsations of mesh ``n`` up to :attr:`cut`, and beyond until there are ``k`` (cached), 1/s."""
        s, upto = self.system(n), self.cut
        if s.Kr.shape[0] <= DENSE_MAX:
            if n not in self._eig:
                self._eig[n] = eigenpulsations(s)           # all of them, once
            return self._eig[n]
        while n not in self._eig or len(self._eig[n]) < k:
            self._eig[n] = eigenpulsations(s, upto=upto)
            upto *= 1.1
        return self._eig[n]

    def _extrapolate(self, levels: list) -> ModesResult:
        use = levels[-self.depth:]
        k = int(np.sum(self.below_cut(use[-1]) <= self.cut))
        per = [self.below_cut(n, k) for n in use]
        cut = self.cut
        if any(len(p) < k for p in per):          # a coarse mesh cannot hold them all: refine
            return ModesResult(per[-1][:k], 0, cut, np.full(k, np.inf), np.full(k, np.nan), tuple(use),
                               np.zeros((0, k)))
        per = np.array([p[:k] for p in per])
        zero = per[-1] ** 2 <= ZERO_TOL * cut**2
        n_zero = int(np.sum(zero))
        if not np.all(zero[:n_zero]):
            raise RuntimeError("the genuine zero modes are not the lowest")
        ext, prev = richardson(per), richardson(per[1:])
        ext[:n_zero] = 0.0
        err = np.zeros_like(ext)
        err[n_zero:] = np.abs(ext[n_zero:] - prev[n_zero:]) / ext[n_zero:]
        return ModesResult(ext, n_zero, cut, err, observed_order(per), tuple(use), per)

    @cached_property
    def _modes(self) -> ModesResult:
        levels = [self.start, 2 * self.start, 4 * self.start]
        while True:
            res = self._extrapolate(levels)
            if np.max(res.error, initial=0.0) <= self.tol or 2 * levels[-1] > self.max_level:
                return res
            levels.append(2 * levels[-1])

    def modes(self) -> ModesResult:
        """Extrapolated eigenpulsations below :attr:`cut`."""
        return self._modes

    def transmissibility_levels(self, omega) -> np.ndarray:
        """``T(ω)`` on each mesh of :meth:`modes`, shape (len(levels), len(omega), 6, 6)."""
        return np.array([transmissibility(self.system(n), omega) for n in self.modes().levels])

    def transmissibility(self, omega) -> tuple[np.ndarray, np.ndarray]:
        """Extrapolated ``T(ω)`` (len(omega), 6, 6) complex, and its estimated relative error per
        pulsation (Frobenius; extrapolation over the meshes against the one without the coarsest)."""
        per = self.transmissibility_levels(omega)
        ext, prev = richardson(per), richardson(per[1:])
        return ext, np.linalg.norm(ext - prev, axis=(1, 2)) / np.linalg.norm(ext, axis=(1, 2))
