r"""Elements and assembly of the strut reference (:mod:`strut_fe`): classical 3-D Euler–Bernoulli
frame elements with consistent mass, a rigid platform node, joints as exact master–slave releases.

Generalised coordinates ``x``: the platform node's ``[u_c; θ]`` (at its centre of mass), the six
DOFs of every free node, and the coordinates ``q`` of every joint. Every node's FE motion
``[u; θ]`` (global axes, m and rad) is an :class:`Expr` ``A x[cols] + B Δ_b`` of them and of the base
screw ``Δ_b = [θ_b; δ_b]`` about O. Units SI; nothing imports vibmodel.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp

from .strut_spec import PlatformSpec

__all__ = ["skew", "transport", "base_map", "screw_of_centre", "local_stiffness", "local_mass", "Expr",
           "Assembly", "assemble"]


# ----------------------------------------------------------------------------- small maps
def skew(r) -> np.ndarray:
    """``skew(r) @ v == r × v``."""
    x, y, z = (float(v) for v in r)
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def transport(d) -> np.ndarray:
    """Rigid map of FE motions ``[u; θ]`` from a point to the point ``+ d``: ``u' = u + θ × d``."""
    t = np.eye(6)
    t[:3, 3:] = -skew(d)
    return t


def base_map(p) -> np.ndarray:
    """FE motion ``[u; θ]`` at ``p`` of the rigid base screw ``[θ_b; δ_b]`` about O."""
    b = np.zeros((6, 6))
    b[:3, :3] = -skew(p)
    b[:3, 3:] = np.eye(3)
    b[3:, :3] = np.eye(3)
    return b


def screw_of_centre(c) -> np.ndarray:
    """Screw about O ``[θ; δ_O]`` of the platform node's FE motion ``[u_c; θ]``: ``δ_O = u_c + c × θ``."""
    q = np.zeros((6, 6))
    q[:3, 3:] = np.eye(3)
    q[3:, :3] = np.eye(3)
    q[3:, 3:] = skew(c)
    return q


# ----------------------------------------------------------------------------- elements
_SGN = np.array([1.0, -1.0, 1.0, -1.0])      # x–z plane: ry = -dw/dx flips the rotation entries
_XY, _XZ = [1, 5, 7, 11], [2, 4, 8, 10]


def local_stiffness(L, E, G, A, Ix, Iy, Iz) -> np.ndarray:
    """Standard 12×12 local stiffness, DOFs ``[u v w rx ry rz]`` at x = 0 then at x = L (N/m, N, N·m)."""
    k = np.zeros((12, 12))
    for i, j, v in ((0, 0, 1), (6, 6, 1), (0, 6, -1)):
        k[i, j] = k[j, i] = v * E * A / L
        k[i + 3, j + 3] = k[j + 3, i + 3] = v * G * Ix / L
    b = np.array([[12, 6 * L, -12, 6 * L], [6 * L, 4 * L**2, -6 * L, 2 * L**2],
                  [-12, -6 * L, 12, -6 * L], [6 * L, 2 * L**2, -6 * L, 4 * L**2]])
    k[np.ix_(_XY, _XY)] = E * Iz / L**3 * b
    k[np.ix_(_XZ, _XZ)] = E * Iy / L**3 * b * np.outer(_SGN, _SGN)
    return k


def local_mass(L, rho, A, Iy, Iz) -> np.ndarray:
    """12×12 consistent mass (kg, kg·m, kg·m²): linear axial (ρA) and torsion (ρ(Iy+Iz)), cubic
    Hermite transverse (ρA); no rotary inertia of bending."""
    m = np.zeros((12, 12))
    lin = np.array([[2.0, 1.0], [1.0, 2.0]]) * L / 6
    m[np.ix_([0, 6], [0, 6])] = rho * A * lin
    m[np.ix_([3, 9], [3, 9])] = rho * (Iy + Iz) * lin
    h = rho * A * L / 420 * np.array([[156, 22 * L, 54, -13 * L], [22 * L, 4 * L**2, 13 * L, -3 * L**2],
                                      [54, 13 * L, 156, -22 * L], [-13 * L, -3 * L**2, -22 * L, 4 * L**2]])
    m[np.ix_(_XY, _XY)] = h
    m[np.ix_(_XZ, _XZ)] = h * np.outer(_SGN, _SGN)
    return m


# ----------------------------------------------------------------------------- node expressions
@dataclass(frozen=True)
class Expr:
    """A node's FE motion ``A x[cols] + B Δ_b`` (6×k and 6×6)."""

    cols: np.ndarray
    A: np.ndarray
    B: np.ndarray
    free: bool = False          # the node's own six coordinates (A = I, B = 0)

    def moved(self, d) -> Expr:
        """The rigid motion of the same body at the point ``+ d``."""
        t = transport(d)
        return Expr(self.cols, t @ self.A, t @ self.B)

    def plus(self, S: np.ndarray, cols: np.ndarray) -> Expr:
        """This motion plus the joint motion ``S x[cols]``."""
        if not len(cols):
            return self
        return Expr(np.concatenate([self.cols, cols]), np.hstack([self.A, S]), self.B)


def _dense_rows(exprs: list[Expr], n: int) -> tuple[np.ndarray, np.ndarray]:
    a = np.zeros((6 * len(exprs), n))
    b = np.zeros((6 * len(exprs), 6))
    for i, e in enumerate(exprs):
        np.add.at(a[6 * i:6 * i + 6].T, e.cols, e.A.T)
        b[6 * i:6 * i + 6] = e.B
    return a, b


class _Triplets:
    """COO accumulator of a sparse matrix."""

    def __init__(self):
        self.r: list = []
        self.c: list = []
        self.v: list = []

    def add(self, rows, cols, block) -> None:
        rr, cc = np.meshgrid(rows, cols, indexing="ij")
        self.r.append(rr.ravel())
        self.c.append(cc.ravel())
        self.v.append(np.asarray(block, float).ravel())

    def matrix(self, shape) -> sp.csr_matrix:
        if not self.v:
            return sp.csr_matrix(shape)
        return sp.csr_matrix((np.concatenate(self.v), (np.concatenate(self.r), np.concatenate(self.c))), shape)


@dataclass
class Assembly:
    """Assembled matrices in the generalised coordinates (FE units, before any reduction).

    ``K = Kh + Kl`` (massive elements; massless elements and joint springs), ``M``, ``C`` (sparse);
    base couplings ``*g`` (N×6 dense, per unit base screw); sparse factors ``Kh = FhᵀFh``, ``Kl = FlᵀFl``,
    ``C = HlᵀHl``; dense loop-closure rows ``Ac x + Ab Δ_b = 0``; ``G`` the dense rows of the massive
    dependent nodes and of the platform; ``out`` the platform node's rows; ``pinned`` the coordinates
    that are free nodes of massive elements; ``trans`` marks translation coordinates.
    """

    Kh: sp.csr_matrix
    Kl: sp.csr_matrix
    M: sp.csr_matrix
    C: sp.csr_matrix
    Khg: np.ndarray
    Klg: np.ndarray
    Mg: np.ndarray
    Cg: np.ndarray
    Fh: sp.csr_matrix
    Fl: sp.csr_matrix
    Hl: sp.csr_matrix
    Ac: np.ndarray
    Ab: np.ndarray
    G: np.ndarray
    out: np.ndarray
    pinned: np.ndarray
    trans: np.ndarray
    centre: np.ndarray
    length: float


def _psd_factor(K: np.ndarray) -> np.ndarray:
    """Rows ``F`` with ``FᵀF = K`` for a symmetric PSD ``K`` (eigen-decomposition; zero rows dropped)."""
    w, v = np.linalg.eigh(0.5 * (K + K.T))
    keep = w > 0
    return (v[:, keep] * np.sqrt(w[keep])).T


class _Builder:
    def __init__(self, spec: PlatformSpec, n: int):
        self.spec, self.n = spec, n
        self.trans: list[bool] = []
        self.elements: list = []      # (ea, eb, K12, M12 | None, F6x12 | None)
        self.springs: list = []       # (cols, K, C)
        self.closures: list[Expr] = []
        self.massive: list[Expr] = []
        self.pinned: list[int] = []

    def new(self, trans: list[bool]) -> np.ndarray:
        k = len(self.trans)
        self.trans += trans
        return np.arange(k, k + len(trans))

    def free_node(self) -> Expr:
        return Expr(self.new([True] * 3 + [False] * 3), np.eye(6), np.zeros((6, 6)), free=True)

    def joint_columns(self, joints, p) -> tuple[np.ndarray, np.ndarray]:
        """Released relative motions ``S`` at the point ``p`` of the joints there, and their new
        coordinates (a rotation about ``a`` through ``at``: ``[a × (p − at); a]``; a translation ``[a; 0]``)."""
        cols, mats = [], []
        for j in joints:
            S = np.zeros((6, len(j.freedoms)))
            for k, (kind, a) in enumerate(j.freedoms):
                S[:, k] = np.r_[np.cross(a, p - j.at), a] if kind == "r" else np.r_[a, 0.0, 0.0, 0.0]
            c = self.new([kind == "t" for kind, _ in j.freedoms])
            if np.any(j.K) or np.any(j.C):
                self.springs.append((c, j.K, j.C))
            cols.append(c)
            mats.append(S)
        if not cols:
            return np.zeros((6, 0)), np.zeros(0, int)
        return np.hstack(mats), np.concatenate(cols)

    def bar(self, bar, start: Expr, end: Expr | None) -> Expr:
        """Elements of an elastic bar from ``start`` to ``end`` (None: a new free node)."""
        ne = self.n if bar.rho > 0 else 1
        d = (bar.end - bar.start) / ne
        nodes = [start] + [self.free_node() for _ in range(ne - 1)]
        nodes.append(end if end is not None else self.free_node())
        T = sla.block_diag(bar.axes, bar.axes, bar.axes, bar.axes)
        massive = bar.rho > 0
        # the stiffness as K = FᵀF, F = chol(k_ss)ᵀ Λ D: k_ss the local cantilever block (clamped end),
        # Λ to local axes, D the start's motion relative to the rigid motion of the end. In local axes
        # each row of F is one strain (axial, torsion, a bending pair), so energies computed as |F x|²
        # keep their digits (no large axial entries cancelling in a bending mode); a massless bar's
        # stiffness_length enters k_ss only (the geometry stays in D)
        L = bar.length / ne if massive or bar.stiffness_length is None else bar.stiffness_length
        kss = local_stiffness(L, bar.E, bar.G, bar.A, bar.Ix, bar.Iy, bar.Iz)[:6, :6]
        F = np.linalg.cholesky(kss).T @ T[:6, :6] @ np.hstack([np.eye(6), -transport(-d)])
        if massive:
            Me = T.T @ local_mass(bar.length / ne, bar.rho, bar.A, bar.Iy, bar.Iz) @ T
            for e in nodes:
                if e.free:
                    self.pinned += list(e.cols)
                else:
                    self.massive.append(e)
            for a, b in zip(nodes[:-1], nodes[1:], strict=True):
                self.elements.append((a, b, F.T @ F, 0.5 * (Me + Me.T), F))
        else:
            self.elements.append((nodes[0], nodes[1], F.T @ F, None, F))
        return nodes[-1]

    def chain(self, ch, platform: Expr) -> None:
        E = platform.moved(ch.points[0] - self.spec.centre)
        nb = len(ch.bars)
        for b, bar in enumerate(ch.bars):
            S, q = self.joint_columns(ch.joints[b], ch.points[b])
            start = E.plus(S, q)
            end_fixed = None
            if b == nb - 1:
                Sb, qb = self.joint_columns(ch.joints[nb], ch.points[nb])
                end_fixed = Expr(qb, -Sb, base_map(ch.points[nb]))     # base side − end = Sb qb
            if bar.rigid:
                E = start.moved(bar.end - bar.start)
                if end_fixed is not None:      # a loop closes: end (walked) + Sb qb − base = 0
                    self.closures.append(Expr(np.concatenate([E.cols, qb]), np.hstack([E.A, Sb]),
                                              E.B - base_map(ch.points[nb])))
            else:
                E = self.bar(bar, start, end_fixed)

    def build(self) -> Assembly:
        spec = self.spec
        plat = self.free_node()
        for ch in spec.chains:
            self.chain(ch, plat)
        N = len(self.trans)
        kh, kl, m, cc = _Triplets(), _Triplets(), _Triplets(), _Triplets()
        Khg, Klg, Mg, Cg = (np.zeros((N, 6)) for _ in range(4))
        frows: list = []
        hfrows: list = []
        for a, b, Ke, Me, Fe in self.elements:
            cols, inv = np.unique(np.concatenate([a.cols, b.cols]), return_inverse=True)
            Te = np.zeros((12, len(cols)))
            na = len(a.cols)
            np.add.at(Te[:6].T, inv[:na], a.A.T)
            np.add.at(Te[6:].T, inv[na:], b.A.T)
            Be = np.vstack([a.B, b.B])
            if Me is None:
                kl.add(cols, cols, Te.T @ Ke @ Te)
                Klg[cols] += Te.T @ Ke @ Be
                frows.append((cols, Fe @ Te))
            else:
                kh.add(cols, cols, Te.T @ Ke @ Te)
                Khg[cols] += Te.T @ Ke @ Be
                hfrows.append((cols, Fe @ Te))
                m.add(cols, cols, Te.T @ Me @ Te)
                Mg[cols] += Te.T @ Me @ Be
        hrows: list = []
        for cols, Kj, Cj in self.springs:
            kl.add(cols, cols, Kj)
            cc.add(cols, cols, Cj)
            frows.append((cols, _psd_factor(Kj)))
            hrows.append((cols, _psd_factor(Cj)))
        m.add(plat.cols, plat.cols, sla.block_diag(spec.mass * np.eye(3), spec.inertia))
        Ac, Ab = _dense_rows(self.closures, N)
        G, _ = _dense_rows(self.massive + [plat], N)
        out, _ = _dense_rows([plat], N)
        sym = lambda t: (lambda a: 0.5 * (a + a.T))(t.matrix((N, N))).tocsr()  # noqa: E731
        return Assembly(sym(kh), sym(kl), sym(m), sym(cc), Khg, Klg, Mg, Cg, _factor_matrix(hfrows, N),
                        _factor_matrix(frows, N), _factor_matrix(hrows, N), Ac, Ab, G, out, np.array(sorted(set(self.pinned)), int),
                        np.array(self.trans), spec.centre, spec.length_scale)


def _factor_matrix(rows: list, n: int) -> sp.csr_matrix:
    t, i = _Triplets(), 0
    for cols, r in rows:
        t.add(np.arange(i, i + r.shape[0]), cols, r)
        i += r.shape[0]
    return t.matrix((i, n))


def assemble(spec: PlatformSpec, n: int) -> Assembly:
    """Assemble the platform with ``n`` elements per bar with mass (one per massless elastic bar)."""
    return _Builder(spec, n).build()
