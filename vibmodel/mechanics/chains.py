r"""Kinematic chains: bent-bar compliance (eq. 10), joint release (eq. 12), joint motions (eq. 24).

Numerics. With ``C = Σ C_bar`` the chain's symmetric compliance (``Δ = C ηF`` with
all joints locked) and ``U`` its released screws, joint equilibrium ``Uᵀ η F = 0`` says that
``w = ηF`` lies in the orthogonal complement of ``span U``. With ``N`` an orthonormal basis of that
complement (from an SVD, so redundant joints are handled), eq. (12) becomes the congruent form

    ηK_chain = N (Nᵀ C N)⁻¹ Nᵀ,

which never inverts ``C`` nor adds large and small stiffnesses, so near-rigid chains keep their
digits. To make "orthogonal" meaningful for mixed rotation/translation screws, the computation is
done on screws scaled by a characteristic length ``ℓ`` (``D = diag(I, I/ℓ)``); the result is exact
for any ``ℓ``.
"""
from __future__ import annotations

import itertools
import math
import re
from dataclasses import dataclass, replace
from functools import cached_property

import numpy as np
from scipy.linalg import lapack

from .bars import COMPLIANCE_ENTRIES, COMPLIANCE_SIGNS, compliance_coefficients
from .screws import ETA, Vector

RANK_TOL = 1e-9
_O3 = (0.0, 0.0, 0.0)                   # the origin O, m


def signal_name(text: str) -> str:
    """``text`` with every character outside ``[A-Za-z0-9_]`` replaced by ``_`` (a valid signal name)."""
    if text.isascii() and text.isidentifier():      # already valid (the usual case): no regex
        return text
    out = re.sub(r"[^A-Za-z0-9_]", "_", text)
    return out if out and not out[0].isdigit() else f"_{out}"


def scaling(length: float) -> np.ndarray:
    """Diagonal ``D = diag(1, 1, 1, 1/ℓ, 1/ℓ, 1/ℓ)`` that makes screws dimensionless (``ℓ`` in m)."""
    inv = 1.0 / length
    return np.array([1.0, 1.0, 1.0, inv, inv, inv])


def svd_full(V: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(U, s)`` of the full SVD of a small matrix, by LAPACK ``dgesdd`` called directly (the
    ``numpy.linalg`` wrappers cost more than the factorisation at this size)."""
    u, s, _, info = lapack.dgesdd(V, compute_uv=1, full_matrices=1)
    if info != 0:  # pragma: no cover - LAPACK failure: the slower driver
        u, s, _ = np.linalg.svd(V, full_matrices=True)
    return u, s


def cholesky_lower(A: np.ndarray) -> np.ndarray:
    """Lower Cholesky factor of a small symmetric positive definite matrix (LAPACK ``dpotrf``);
    raises ``numpy.linalg.LinAlgError`` if ``A`` is not positive definite."""
    c, info = lapack.dpotrf(A, lower=1, clean=1)
    if info != 0:
        raise np.linalg.LinAlgError("matrix is not positive definite")
    return c


_ENTRY_ROWS = np.array([p for p, _ in COMPLIANCE_ENTRIES])
_ENTRY_COLS = np.array([q for _, q in COMPLIANCE_ENTRIES])


def _entries_of(n_bars: int) -> tuple[np.ndarray, np.ndarray]:
    """Row and column indices of the compliance entries of ``n_bars`` bars in a block-diagonal matrix."""
    off = 6 * np.arange(n_bars)[:, None]
    return (off + _ENTRY_ROWS).ravel(), (off + _ENTRY_COLS).ravel()


def _flat_entries_of(n_bars: int) -> np.ndarray:
    """Flat indices into the ``(6 n_bars)²`` block-diagonal compliance of the entries ``(i, j)``
    of :func:`_entries_of` followed by their mirror images ``(j, i)``."""
    i, j = _entries_of(n_bars)
    n = 6 * n_bars
    return np.concatenate([i * n + j, j * n + i])


#: the indices for chains of up to 8 bars (constants, so the assembly does not rebuild them)
_FLAT_ENTRIES = tuple(_flat_entries_of(n) for n in range(9))


def _flat_entries(n_bars: int) -> np.ndarray:
    """:func:`_flat_entries_of`, from the table for the usual chain lengths."""
    return _FLAT_ENTRIES[n_bars] if n_bars < len(_FLAT_ENTRIES) else _flat_entries_of(n_bars)


def span_of_columns(cols: list, inv_length: float, tol: float = RANK_TOL) -> tuple[np.ndarray, np.ndarray]:
    """:func:`span_basis` of the screws ``cols`` (6-tuples of floats, translations scaled here by
    ``inv_length`` = 1/ℓ, 1/m): normalised in floats, one LAPACK SVD (the assembly's hot path)."""
    unit = []
    for c0, c1, c2, c3, c4, c5 in cols:
        v = (c0, c1, c2, c3 * inv_length, c4 * inv_length, c5 * inv_length)
        n = math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2] + v[3] * v[3] + v[4] * v[4] + v[5] * v[5])
        if n > 0:
            unit.append((v[0] / n, v[1] / n, v[2] / n, v[3] / n, v[4] / n, v[5] / n))
    if not unit:
        return np.zeros((6, 0)), np.eye(6)
    Uu, s = svd_full(np.array(unit).T)                 # Fortran-ordered (6, k): LAPACK takes it as is
    sv = s.tolist()
    top = tol * sv[0]
    r = sum(1 for x in sv if x > top)
    return Uu[:, :r], Uu[:, r:]


def span_basis(V: np.ndarray, tol: float = RANK_TOL) -> tuple[np.ndarray, np.ndarray]:
    """Orthonormal bases ``(range, complement)`` of the columns of ``V`` (6 × n), by SVD.

    Columns are normalised first, so the rank decision depends only on the angles between the
    (scaled) screws, not on their lengths: ``σ_min ≈ angle/√2`` for two nearly parallel screws, and
    screws closer than ``tol`` are treated as dependent (redundant).
    """
    if V.shape[1] == 0:
        return np.zeros((V.shape[0], 0)), np.eye(V.shape[0])
    norms = np.sqrt(np.einsum("ij,ij->j", V, V))
    if not norms.all():
        V, norms = V[:, norms > 0], norms[norms > 0]
        if V.shape[1] == 0:
            return np.zeros((V.shape[0], 0)), np.eye(V.shape[0])
    Uu, s = svd_full(V / norms)
    r = int(np.count_nonzero(s > tol * s[0]))
    return Uu[:, :r], Uu[:, r:]


def length_from_farthest(far: float | None) -> float:
    """The characteristic length (m) of a chain whose farthest point lies ``far`` m from O (``None``:
    a chain without points): ``far``, at least 1e-3 m, 1 m without points — :meth:`Chain.length_about` O."""
    return 1.0 if far is None else max(1e-3, far)


_NO_POINT = object()                    # stands for "no point" where a point object is compared by identity


def _geometry(bars: tuple, joints: tuple) -> tuple:
    """:meth:`Chain.geometry` of a chain's ``bars`` and ``joints``, in one loop. A point object met again
    (a bar's start that is the previous bar's end, a joint at the first start or the last end: the file
    reader shares them) has the same distance from O, so it is taken instead of computed again (the list
    of distances is the same, in the same order). ``math.dist``, not ``math.hypot(*p)``: a point that is
    not a 3-vector raises its ValueError as before."""
    dist = math.dist
    starts: list = []
    ends: list = []
    lengths: list = []
    end, d = _NO_POINT, 0.0
    for b in bars:
        s = b.start
        starts.append(d if s is end else dist(s, _O3))
        end = b.end
        d = dist(end, _O3)
        ends.append(d)
        lengths.append(dist(end, s))
    first = bars[0].start if bars else _NO_POINT
    out = starts + ends
    for j in joints:
        a = j.at
        out.append(starts[0] if a is first else d if a is end else dist(a, _O3))
    return max(out) if out else None, sum(out), tuple(lengths), starts[0] if starts else None


@dataclass(frozen=True)
class Chain:
    """A kinematic chain from the solid to the base.

    Its bars (in series) give the compliance; its joints release motions (eqs. 10–12).

    Attributes
    ----------
    name : str
    bars : tuple of Bar
        From the body side to the base; the last bar is clamped at its ``end``.
    joints : tuple of Joint
        The released joints (any order: in series their motions add).
    rigid : bool
        ``True``: all bars rigid; the chain then constrains the solid to its joint motions.
    """

    name: str
    bars: tuple
    joints: tuple = ()
    rigid: bool = False

    # -- geometry ---------------------------------------------------------------------------
    def characteristic_length(self) -> float:
        """Largest distance of the chain's points from O (m), at least 1e-3 m; used for scaling."""
        return length_from_farthest(self.geometry()[0])

    def length_about(self, origin: tuple[float, float, float]) -> float:
        """The characteristic length of the chain about ``origin`` (m): the largest distance of its
        points (bar starts, bar ends, joints) from ``origin``, at least 1e-3 m (1 m for a chain
        without points). About O it is :meth:`characteristic_length`."""
        pts = [b.start for b in self.bars] + [b.end for b in self.bars] + [j.at for j in self.joints]
        if not pts:
            return 1.0
        return max(1e-3, max(map(math.dist, pts, itertools.repeat(origin, len(pts)))))

    def translated(self, shift: Vector) -> Chain:
        """The same chain with every point (bar ends, joints) moved by ``shift`` (3 floats, m)."""
        t0, t1, t2 = (float(v) for v in shift)
        mv = lambda p: (float(p[0]) + t0, float(p[1]) + t1, float(p[2]) + t2)  # noqa: E731
        return replace(self, bars=tuple(replace(b, start=mv(b.start), end=mv(b.end)) for b in self.bars),
                       joints=tuple(replace(j, at=mv(j.at)) for j in self.joints))

    def about(self, point: Vector) -> Chain:
        """The chain seen from ``point`` (m): every point moved by ``−point``, so ``point`` is at O."""
        return self.translated([-float(v) for v in point])

    def geometry(self) -> tuple:
        """``(farthest, total, lengths, first)``: the largest and the sum of the distances from O of the
        chain's points in :meth:`length_about`'s order (bar starts, bar ends, joints; ``None`` and 0 without
        points), m — the sum is finite exactly when every point is —, each bar's length ``|end − start|``
        (``Bar.length``'s float), m, and the distance of the first bar's start from O (``None`` without
        bars), m. One pass over the points for the checks, the scaling length and the compliances; not
        cached (the assembly makes it once per chain and hands it on, so a model kept in memory holds
        no copy: ≈ 0.24 KiB a chain)."""
        return _geometry(self.bars, self.joints)

    def joint_screws(self) -> np.ndarray:
        """All released screws side by side, ``U = [U_J1 U_J2 …]`` (6 × n_released), eq. (11)."""
        return self._screws.copy()

    @cached_property
    def _screws(self) -> np.ndarray:
        cols = [j.screws() for j in self.joints]
        return np.hstack(cols) if cols else np.zeros((6, 0))

    def coordinate_labels(self) -> list[str]:
        """``<chain>_<joint>_<component>`` for every column of :meth:`joint_screws`.

        Names are made of letters, digits and ``_`` only, so they are valid python-control and
        FMI signal names (python-control reserves ``.`` for subsystem paths).
        """
        labels = []
        for i, j in enumerate(self.joints):
            prefix = f"{self.name}_{j.name or f'j{i}'}_"
            probe = prefix + "x"
            if probe.isascii() and probe.isidentifier():    # every label is already a valid name
                labels += [prefix + c for c in j.coordinate_labels()]
            else:
                labels += [signal_name(prefix + c) for c in j.coordinate_labels()]
        return labels

    def coordinate_units(self) -> list[str]:
        """SI units of :meth:`coordinate_labels`."""
        return [u for j in self.joints for u in j.coordinate_units()]

    def redundancy(self) -> int:
        """Number of linearly dependent released screws (0 when the joints are independent)."""
        return self._screws.shape[1] - self._bases[1].shape[1]

    def mobility(self) -> int:
        """Number of independent platform motions the chain's joints allow (rank of ``U``)."""
        return self._bases[1].shape[1]


    def constraint_basis_scaled(self) -> tuple[np.ndarray, np.ndarray]:
        """``(D, N)``: scaling and orthonormal complement ``N`` of ``span(D U)`` (6 × (6 − mobility))."""
        D, _, N = self._bases
        return D, N.copy()

    def carried_wrench_basis(self) -> np.ndarray:
        """``B = D N`` (6 × (6 − mobility)): the scaled basis of the wrenches the chain carries, from
        :meth:`constraint_basis_scaled` (a new array; its columns are orthonormal in scaled coordinates)."""
        D, _, N = self._bases
        return D[:, None] * N

    @cached_property
    def _bases(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        length = self.characteristic_length()
        cols = [c for j in self.joints for c in j.screw_columns()]
        rng, N = span_of_columns(cols, 1.0 / length)
        return scaling(length), rng, N

    # -- elasticity -------------------------------------------------------------------------
    def compliance(self) -> np.ndarray:
        """Symmetric bent-bar compliance ``C = Σ K_bar⁻¹ η`` at O (eq. 10), zero if rigid (read-only:
        computed once per chain, which is immutable)."""
        return self._compliance

    def stiffness_factor(self) -> np.ndarray:
        """Factor ``G`` (6 × (6 − mobility)) with ``ηK_chain = G Gᵀ``: ``G = B R⁻¹``, ``BᵀCB = RᵀR``.

        ``B = D N`` spans the wrenches the chain can carry; ``R`` is the Cholesky factor of the
        compliance it shows to them. Keeping the stiffness factored lets the eigen-solver keep
        relative accuracy when chains differ in stiffness by many orders of magnitude. Read-only,
        computed once per chain (which is immutable). Raises ``ValueError`` for a rigid chain (it has
        no finite stiffness).
        """
        return self._stiffness_factor

    @cached_property
    def _compliance(self) -> np.ndarray:
        """See :meth:`compliance`."""
        if self.rigid:
            return np.zeros((6, 6))
        bars = [b for b in self.bars if not b.rigid]
        if not bars:
            return np.zeros((6, 6))
        # Σ_b T_b c_b T_bᵀ (eq. 9) as one product [T_1 T_2 …] diag(c_1, c_2, …) [T_1 T_2 …]ᵀ, the
        # transforms' columns and the compliances' eight entries (eqs. 6–7) computed in floats
        cols: list = []
        vals: list = []
        for b in bars:
            cols += b.screw_columns()
            f = compliance_coefficients(*b.stiffness_properties())
            vals += [fk * sk for fk, sk in zip(f, COMPLIANCE_SIGNS, strict=True)]
        n = 6 * len(bars)
        c = np.zeros(n * n)
        c[_flat_entries(len(bars))] = vals + vals            # (i, j) and (j, i): one scatter
        T = np.array(cols).T
        X = T @ c.reshape(n, n) @ T.T
        out = X + X.T                                        # symmetric to the last bit
        out *= 0.5
        out.setflags(write=False)
        return out

    @cached_property
    def _stiffness_factor(self) -> np.ndarray:
        """See :meth:`stiffness_factor`."""
        if self.rigid:
            raise ValueError(f"chain {self.name!r} is rigid: it has no finite stiffness")
        B = self.carried_wrench_basis()
        if B.shape[1] == 0:
            return np.zeros((6, 0))
        Cr = B.T @ self._compliance @ B
        # numpy's LAPACK calls: scipy's threaded trsm costs milliseconds on tiny matrices under load
        Lc = cholesky_lower(0.5 * (Cr + Cr.T))              # Cr = Lc Lcᵀ
        G = np.linalg.solve(Lc, B.T).T                       # G = B Lc⁻ᵀ, so G Gᵀ = B Cr⁻¹ Bᵀ
        G.setflags(write=False)
        return G

    def stiffness(self) -> np.ndarray:
        """Symmetric released stiffness ``ηK_chain = N (Nᵀ C N)⁻¹ Nᵀ`` (eq. 12), PSD, rank 6 − mobility.

        Raises ``ValueError`` for a rigid chain (it has no finite stiffness).
        """
        G = self.stiffness_factor()
        return G @ G.T

    def wrench(self, delta: Vector) -> np.ndarray:
        """Wrench ``F = K_chain Δ`` carried by the chain (applied to it by the solid at O; the chain
        exerts ``−F`` on the solid), force first, N and N·m."""
        return ETA @ (self.stiffness() @ np.asarray(delta, dtype=float))

    def joint_motion_matrix(self) -> np.ndarray:
        """Linear map ``Δ → ξ`` of the joint coordinates (eq. 24), shape ``(n_released, 6)``.

        ``ξ = U⁺ (Δ − C ηK_chain Δ)`` in least squares (minimum norm if joints are redundant); for a
        rigid chain ``ξ = U⁺ Δ``. Units: rad / m per :meth:`coordinate_labels`.
        """
        U = self.joint_screws()
        if U.shape[1] == 0:
            return np.zeros((0, 6))
        rhs = np.eye(6) if self.rigid else np.eye(6) - self.compliance() @ self.stiffness()
        D = scaling(self.characteristic_length())
        xi, *_ = np.linalg.lstsq(D[:, None] * U, D[:, None] * rhs, rcond=RANK_TOL)
        return xi

    def joint_motions(self, delta: Vector) -> np.ndarray:
        """Joint coordinates ``ξ`` for a platform displacement ``Δ`` (eq. 24); see :meth:`joint_motion_matrix`."""
        return self.joint_motion_matrix() @ np.asarray(delta, dtype=float)
