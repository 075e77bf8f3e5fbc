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
from dataclasses import dataclass
from functools import cached_property

import numpy as np
from scipy.linalg import lapack

from .bars import COMPLIANCE_ENTRIES, COMPLIANCE_SIGNS, Bar, compliance_coefficients
from .joints import _LABELS, Joint
from .screws import ETA, Vector, frame_axes, unit_floats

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


def _screw_columns(bar: Bar) -> list:
    """The six columns of the bar's screw transform ``T`` (its local unit screws at O), as float tuples:
    ``[a; r × a]`` for the rotations and ``[0; a]`` for the translations along the axes ``a`` of its
    frame (docs/method.md §2), ``r`` its start."""
    s, e = bar.start, bar.end
    axes = frame_axes((e[0] - s[0], e[1] - s[1], e[2] - s[2]), None if bar.section is None else bar.section.y)
    r0, r1, r2 = (float(v) for v in bar.start)
    out = [(a0, a1, a2, r1 * a2 - r2 * a1, r2 * a0 - r0 * a2, r0 * a1 - r1 * a0) for a0, a1, a2 in axes]
    return out + [(0.0, 0.0, 0.0, a0, a1, a2) for a0, a1, a2 in axes]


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
    a chain without points): ``far``, at least 1e-3 m, 1 m without points — :func:`_farthest` about O."""
    return 1.0 if far is None else max(1e-3, far)


def _farthest(chain: Chain, origin: tuple[float, float, float]) -> float:
    """Largest distance of the chain's points (bar ends, joints) from ``origin``, at least 1e-3 m
    (1 m for a chain without points): its characteristic length about ``origin``."""
    pts = [b.start for b in chain.bars] + [b.end for b in chain.bars] + [j.at for j in chain.joints]
    if not pts:
        return 1.0
    return max(1e-3, max(map(math.dist, pts, itertools.repeat(origin, len(pts)))))


# -- closed-form constraint basis --------------------------------------------------------------
#: margins of the closed form (far above RANK_TOL, so the SVD would decide the same rank)
SPHERICAL_DET_MIN = 0.3
GAMMA_SIGMA_MIN = 1e-3


def _cross(a: tuple, b: tuple) -> tuple[float, float, float]:
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _dot(a: tuple, b: tuple) -> float:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _sub(a: Vector, o: tuple) -> tuple[float, float, float]:
    return (float(a[0]) - o[0], float(a[1]) - o[1], float(a[2]) - o[2])


def _unit3(v: tuple) -> tuple[float, float, float]:
    n = math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
    return (v[0] / n, v[1] / n, v[2] / n)


def _spherical_certain(axes: tuple) -> bool:
    """The spherical joint's axes (default: the global ones) span the rotations with a wide margin:
    the determinant of the unit axes is at least :data:`SPHERICAL_DET_MIN` in magnitude."""
    if not axes:
        return True
    if len(axes) != 3:
        return False
    try:
        (a0, a1, a2), (b0, b1, b2), (c0, c1, c2) = ((float(x[0]), float(x[1]), float(x[2])) for x in axes)
    except (TypeError, ValueError):
        return False
    det = a0 * (b1 * c2 - b2 * c1) + a1 * (b2 * c0 - b0 * c2) + a2 * (b0 * c1 - b1 * c0)
    norms = math.hypot(a0, a1, a2) * math.hypot(b0, b1, b2) * math.hypot(c0, c1, c2)
    return abs(det) >= SPHERICAL_DET_MIN * norms and math.isfinite(norms) and norms > 0


def _force_directions(gam: list) -> list | None:
    """Orthonormal basis of the forces ``f`` with ``f · g = 0`` for every ``g`` of ``gam`` (one or two
    3-vectors), or None when ``gam`` is not independent with the margin :data:`GAMMA_SIGMA_MIN`."""
    if len(gam) == 1:
        g0, g1, g2 = gam[0]
        n = math.sqrt(g0 * g0 + g1 * g1 + g2 * g2)
        if not n >= GAMMA_SIGMA_MIN:
            return None
        g0, g1, g2 = g0 / n, g1 / n, g2 / n
        a0, a1, a2 = abs(g0), abs(g1), abs(g2)
        # u = g × e_k for the axis e_k least aligned with g, normalised; then g × u
        if a0 <= a1 and a0 <= a2:
            u0, u1, u2 = 0.0, g2, -g1
        elif a1 <= a2:
            u0, u1, u2 = -g2, 0.0, g0
        else:
            u0, u1, u2 = g1, -g0, 0.0
        n = math.sqrt(u0 * u0 + u1 * u1 + u2 * u2)
        u0, u1, u2 = u0 / n, u1 / n, u2 / n
        return [(u0, u1, u2), (g1 * u2 - g2 * u1, g2 * u0 - g0 * u2, g0 * u1 - g1 * u0)]
    (g0, g1, g2), (h0, h1, h2) = gam
    a, b, d = g0 * g0 + g1 * g1 + g2 * g2, g0 * h0 + g1 * h1 + g2 * h2, h0 * h0 + h1 * h1 + h2 * h2
    hi = 0.5 * (a + d) + math.hypot(0.5 * (a - d), b)          # the Gram matrix's eigenvalues, closed form
    lo = (a * d - b * b) / hi if hi > 0 else 0.0
    if not lo >= GAMMA_SIGMA_MIN * GAMMA_SIGMA_MIN:
        return None
    f0, f1, f2 = g1 * h2 - g2 * h1, g2 * h0 - g0 * h2, g0 * h1 - g1 * h0
    n = math.sqrt(f0 * f0 + f1 * f1 + f2 * f2)
    return [(f0 / n, f1 / n, f2 / n)]


def closed_form_basis(chain: Chain, origin: tuple[float, float, float], length: float) -> list | None:
    r"""The scaled carried-wrench basis ``B = D N`` of ``chain`` about ``origin`` in closed form, as
    columns (6-tuples), or None when the chain is not of the form it covers or its rank is not certain.

    Covered: one spherical joint at ``P`` (it releases the three rotations about ``P``, so the
    orthogonal complement of its scaled screws is ``{Z f = [(P × f)/ℓ; f]}``, forces through ``P``)
    and one or two further released screws (revolute, universal, prismatic, cylindrical joints), each
    of which restricts ``f`` to ``f · γ = 0`` with ``γ = ((Q − P) × a)/(ℓ n)`` for a rotation about
    ``a`` at ``Q`` (``n`` its scaled column's norm) and ``γ = a`` for a translation: ``γ = Zᵀ x`` for the
    normalised scaled column ``x``. When the spherical axes span the rotations with
    |det| ≥ :data:`SPHERICAL_DET_MIN` and the ``γ`` have smallest singular value ≥ :data:`GAMMA_SIGMA_MIN`,
    the normalised screws have σ_min ≳ 1e-5 ≫ RANK_TOL · σ_max, so :func:`span_basis` decides the same
    rank and the basis spans the same space (orthonormal in scaled coordinates, a rotation of the SVD's).
    """
    sph = None
    others = []                         # the releasing joints besides the spherical one, in order
    for j in chain.joints:
        t = j.type
        if t in _CLOSED_FORM_OTHERS:
            others.append(j)
        elif t == "spherical":
            if sph is not None:
                return None
            sph = j
        elif t != "clamped":
            return None
    if sph is None or (sph.axes and not _spherical_certain(sph.axes)):    # no axes: the global ones, certain
        return None
    inv = 1.0 / length
    o0, o1, o2 = origin
    p0, p1, p2 = float(sph.at[0]) - o0, float(sph.at[1]) - o1, float(sph.at[2]) - o2
    gam = []
    for j in others:
        try:
            rot, tra = _closed_directions(j)
        except ValueError:
            return None
        q0, q1, q2 = float(j.at[0]) - o0, float(j.at[1]) - o1, float(j.at[2]) - o2
        d0, d1, d2 = q0 - p0, q1 - p1, q2 - p2
        for a0, a1, a2 in rot:
            w0, w1, w2 = q1 * a2 - q2 * a1, q2 * a0 - q0 * a2, q0 * a1 - q1 * a0      # Q × a
            k = inv / math.sqrt(a0 * a0 + a1 * a1 + a2 * a2 + (w0 * w0 + w1 * w1 + w2 * w2) * inv * inv)
            gam.append(((d1 * a2 - d2 * a1) * k, (d2 * a0 - d0 * a2) * k, (d0 * a1 - d1 * a0) * k))
        gam += tra
    if not 1 <= len(gam) <= 2:
        return None
    forces = _force_directions(gam)
    if forces is None:
        return None
    # w = Z f = [(P × f)/ℓ; f], orthonormalised (Gram-Schmidt on one or two 6-vectors), then B = D w
    f0, f1, f2 = forces[0]
    w0, w1, w2 = (p1 * f2 - p2 * f1) * inv, (p2 * f0 - p0 * f2) * inv, (p0 * f1 - p1 * f0) * inv
    n = math.sqrt(w0 * w0 + w1 * w1 + w2 * w2 + f0 * f0 + f1 * f1 + f2 * f2)
    w0, w1, w2, w3, w4, w5 = w0 / n, w1 / n, w2 / n, f0 / n, f1 / n, f2 / n
    out = [(w0, w1, w2, w3 * inv, w4 * inv, w5 * inv)]
    if len(forces) == 2:
        f0, f1, f2 = forces[1]
        v0, v1, v2 = (p1 * f2 - p2 * f1) * inv, (p2 * f0 - p0 * f2) * inv, (p0 * f1 - p1 * f0) * inv
        t = v0 * w0 + v1 * w1 + v2 * w2 + f0 * w3 + f1 * w4 + f2 * w5
        v0, v1, v2, v3, v4, v5 = v0 - t * w0, v1 - t * w1, v2 - t * w2, f0 - t * w3, f1 - t * w4, f2 - t * w5
        n = math.sqrt(v0 * v0 + v1 * v1 + v2 * v2 + v3 * v3 + v4 * v4 + v5 * v5)
        out.append((v0 / n, v1 / n, v2 / n, v3 / n * inv, v4 / n * inv, v5 / n * inv))
    return out


def _closed_directions(j: Joint) -> tuple[list, list]:
    """``Joint._directions`` of a revolute, universal, prismatic or cylindrical joint (unit axes as
    float triples; the same expressions as :func:`~vibmodel.mechanics.screws.unit_floats`)."""
    axes = []
    for v in j.axes:
        a, b, c = v
        if type(a) is not float or type(b) is not float or type(c) is not float:
            a, b, c = unit_floats(v, f"{j.type} joint axis")
        else:
            n = math.sqrt(a * a + b * b + c * c)
            if not math.isfinite(n) or n == 0.0:
                raise ValueError(f"{j.type} joint axis must be a finite non-zero 3-vector, got {[a, b, c]}")
            a, b, c = a / n, b / n, c / n
        axes.append((a, b, c))
    t = j.type
    if t == "prismatic":
        return [], axes[:1]
    if t == "cylindrical":
        return axes[:1], axes[:1]
    return (axes[:2] if t == "universal" else axes[:1]), []


#: the joints besides one spherical joint that the closed form covers (a clamped joint releases nothing)
_CLOSED_FORM_OTHERS = frozenset({"revolute", "universal", "prismatic", "cylindrical"})


def _bar_frame(s: Vector, e: Vector, hint: Vector | None) -> tuple:
    """:func:`~vibmodel.mechanics.screws.frame_axes` of the bar from ``s`` to ``e``, the usual
    hint-free case inline (the same expressions, so the same bits)."""
    if hint is not None:
        return frame_axes((e[0] - s[0], e[1] - s[1], e[2] - s[2]), hint)
    a, b, c = float(e[0] - s[0]), float(e[1] - s[1]), float(e[2] - s[2])
    n = math.sqrt(a * a + b * b + c * c)
    if not math.isfinite(n) or n == 0.0:
        return frame_axes((a, b, c), None)                   # raises, naming the bar axis
    x0, x1, x2 = a / n, b / n, c / n
    y0, y1, y2 = -x1, x0, 0.0                                # e_Z × x
    if math.sqrt(y0 * y0 + y1 * y1) < 1e-12:
        y0, y1, y2 = -x1 * x0, 1.0 - x1 * x1, -x1 * x2
    n = math.sqrt(y0 * y0 + y1 * y1 + y2 * y2)
    y0, y1, y2 = y0 / n, y1 / n, y2 / n
    return (x0, x1, x2), (y0, y1, y2), (x1 * y2 - x2 * y1, x2 * y0 - x0 * y2, x0 * y1 - x1 * y0)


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

    def geometry(self) -> tuple:
        """``(farthest, total, lengths, first)``: the largest and the sum of the distances from O of the
        chain's points in :func:`_farthest`'s order (bar starts, bar ends, joints; ``None`` and 0 without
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
                labels += [prefix + c for c in _LABELS[j.type]]
            else:
                labels += [signal_name(prefix + c) for c in _LABELS[j.type]]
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

    def motion_basis(self) -> np.ndarray:
        """Orthonormal (in scaled coordinates) basis of ``span U``, returned in unscaled Δ (6 × mobility)."""
        D, rng, _ = self._bases
        return rng / D[:, None]

    def constraint_basis_scaled(self) -> tuple[np.ndarray, np.ndarray]:
        """``(D, N)``: scaling and orthonormal complement ``N`` of ``span(D U)`` (6 × (6 − mobility))."""
        D, _, N = self._bases
        return D, N.copy()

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
            cols += _screw_columns(b)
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
        D, N = self.constraint_basis_scaled()
        if N.shape[1] == 0:
            return np.zeros((6, 0))
        B = D[:, None] * N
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
