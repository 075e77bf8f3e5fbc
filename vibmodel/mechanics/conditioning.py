r"""Conditioning of an assembly: what double precision can resolve, checked before it is trusted.

Every assembled model carries a :class:`Condition` (reported by ``vibmodel modes --json`` as
``condition``):

* ``geometry_scale`` — the largest distance of a point of the platform (bar end, joint, centre of
  mass) from the centre of mass, divided by the shortest elastic bar. Coordinates are rounded to
  ``ε·|x|`` (ε = 2.2·10⁻¹⁶), so at a scale ``s`` a bar's geometry is known to about ``ε·s``
  relative; beyond :data:`GEOMETRY_SCALE_LIMIT` (10⁸, i.e. ~10⁻⁸ relative) the input is refused.
* ``gyration_ratio`` — the radius of gyration ``√(J/m)`` against the platform's extent. A body
  whose mass and inertia disagree by many orders (``mass = 1e-35`` with ``J = 0.0125``) has
  eigenpulsations spread over ~``1/ratio`` decades, more than the state space and the responses can
  resolve; outside ``[10⁻⁶, 10⁶]`` it is refused, naming ``body.mass`` (or ``body.inertia`` when
  the principal moments alone differ by more than :data:`INERTIA_RATIO_LIMIT`).
* ``compliance_ratios`` — for each elastic chain, the ratio of the largest to the smallest
  eigenvalue of the compliance it shows to the wrenches it carries (in length-scaled screw
  coordinates, the matrix whose Cholesky factor gives the chain's stiffness factor). Beyond
  :data:`COMPLIANCE_RATIO_LIMIT` (10¹²) the stiff directions lose more than ~4 digits and the
  chain is refused, naming its bars.
* ``mass_condition`` — the condition number of the mass matrix in length-scaled coordinates.

All checks are O(number of chains) and run before anything is factorised, so no NaN or infinity
ever reaches LAPACK (whose error handler would print on stdout).

Each chain's stiffness factor is computed about the chain's own first point and only then carried
to the centre of mass (:func:`chain_factor`), so a chain far from the body keeps its digits: its
compliance is never formed with huge lever arms.
"""
from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np

from ..errors import InputError
from .chains import Chain, _bar_frame, _farthest, cholesky_lower, closed_form_basis, length_from_farthest

if TYPE_CHECKING:  # platform.py calls this module: a type-only reference keeps the import one-way
    from .platform import Platform

GEOMETRY_SCALE_LIMIT = 1e8
GYRATION_LIMIT = 1e6
INERTIA_RATIO_LIMIT = 1e12
COMPLIANCE_RATIO_LIMIT = 1e12
#: absolute limit on coordinates (m): squares and cubes of lengths must stay finite
COORDINATE_LIMIT = 1e100


class NumericalRangeError(InputError):
    """An input lies outside what double precision can resolve (a kind of :class:`InputError`)."""


@dataclass(frozen=True)
class Condition:
    """Conditioning figures of an assembly (dimensionless; see the module documentation).

    Attributes
    ----------
    geometry_scale : float
        Largest point distance from the centre of mass / shortest elastic bar length.
    gyration_ratio : tuple of 2 floats
        ``(√(J_min/m) / r_min, √(J_max/m) / r_max)``: radii of gyration against the nearest and the
        farthest chain attachment point (m/m).
    inertia_ratio : float
        Largest / smallest principal central moment of inertia.
    mass_condition : float
        Condition number of ``diag(J, m ℓ²)`` (ℓ the platform's characteristic length).
    compliance_ratios : tuple of float or None
        Per chain (``None`` for rigid chains or chains that carry no wrench).
    """

    geometry_scale: float
    gyration_ratio: tuple
    inertia_ratio: float
    mass_condition: float
    compliance_ratios: tuple

    def to_dict(self) -> dict:
        """JSON-ready dictionary."""
        return {"geometry_scale": float(self.geometry_scale),
                "gyration_ratio": [float(v) for v in self.gyration_ratio],
                "inertia_ratio": float(self.inertia_ratio),
                "mass_condition": float(self.mass_condition),
                "compliance_ratios": [None if r is None else float(r) for r in self.compliance_ratios]}


def _points(platform: Platform) -> list:
    """``(path, point)`` for every point of the platform."""
    out = [("body.centre", platform.body.centre)]
    for i, ch in enumerate(platform.chains):
        for j, b in enumerate(ch.bars):
            out.append((f"chains[{i}].bars[{j}].from", b.start))
            out.append((f"chains[{i}].bars[{j}].to", b.end))
        for j, jt in enumerate(ch.joints):
            out.append((f"chains[{i}].joints[{j}].at", jt.at))
    return out


def _raw_points(platform: Platform) -> list:
    """The points of :func:`_points` in the same order, without their paths (the checks' fast path)."""
    out = [platform.body.centre]
    for ch in platform.chains:
        for b in ch.bars:
            out.append(b.start)
            out.append(b.end)
        out += [jt.at for jt in ch.joints]
    return out


def _point_path(platform: Platform, k: int) -> str:
    """The path of the ``k``-th point of :func:`_points` (built alone: the paths are rarely needed)."""
    if k == 0:
        return "body.centre"
    k -= 1
    for i, ch in enumerate(platform.chains):
        nb = 2 * len(ch.bars)
        if k < nb:
            return f"chains[{i}].bars[{k // 2}].{'to' if k % 2 else 'from'}"
        k -= nb
        if k < len(ch.joints):
            return f"chains[{i}].joints[{k}].at"
        k -= len(ch.joints)
    raise IndexError(k)    # pragma: no cover - k comes from _raw_points


def check_coordinates(platform: Platform, points: list | None = None) -> None:
    """Raise :class:`NumericalRangeError` for a coordinate that is not finite or beyond ±1e100 m
    (``points``: :func:`_raw_points` of the platform when the caller has them)."""
    flat = list(itertools.chain.from_iterable(_raw_points(platform) if points is None else points))
    try:        # min/max run in C; fsum turns a NaN or an infinity into a non-finite sum
        if math.isfinite(math.fsum(flat)) and -COORDINATE_LIMIT <= min(flat) and max(flat) <= COORDINATE_LIMIT:
            return
    except (OverflowError, TypeError, ValueError):
        pass
    for path, p in _points(platform):
        for k, v in enumerate(p):
            if not (math.isfinite(v) and abs(v) <= COORDINATE_LIMIT):
                raise NumericalRangeError(f"{path}[{k}]", f"must be finite and within ±{COORDINATE_LIMIT:g} m, got {v!r}")


def geometry_scale(platform: Platform, points: list | None = None) -> tuple[float, str, str]:
    """``(scale, farthest point's path, shortest bar's path)``; see :class:`Condition` (``points``:
    :func:`_raw_points` of the platform when the caller has them)."""
    c = platform.body.centre
    pts = _raw_points(platform) if points is None else points
    dist = list(map(math.dist, pts, itertools.repeat(c, len(pts))))      # in C: no Python loop per point
    far = max(dist)
    far_path = _point_path(platform, dist.index(far) if far > 0 else 0)   # the first farthest point
    short, short_path = math.inf, ""
    for i, ch in enumerate(platform.chains):
        if ch.rigid:
            continue
        lengths = [math.dist(b.end, b.start) for b in ch.bars]           # Bar.length
        L = min(lengths)
        if L < short:
            short, short_path = L, f"chains[{i}].bars[{lengths.index(L)}]"
    if not math.isfinite(short):                       # only rigid chains: the joints' spread
        short = max(far, 1e-300) * 1e-3
    return far / short if far > 0 else 1.0, far_path, short_path


def _geometry_culprit(platform: Platform, scale: float, far_path: str, short_path: str) -> tuple[str, str]:
    """Blame the shortest bar when it is the odd one out (much shorter than the typical bar), else the
    farthest point."""
    lengths = sorted(b.length for ch in platform.chains if not ch.rigid for b in ch.bars)
    limit = f"double precision resolves at most {GEOMETRY_SCALE_LIMIT:g}"
    if short_path and lengths:
        typical, short = lengths[len(lengths) // 2], lengths[0]
        far = scale * short
        if typical / short > far / typical:
            return short_path, (f"is {short:.3g} m long, {scale:.3g} times shorter than the platform's extent "
                                f"{far:.3g} m; {limit}")
    return far_path, f"lies {scale:.3g} times the shortest bar ({short_path or 'none'}) from the centre of mass; {limit}"


def _attach_distances(platform: Platform) -> tuple[float, float]:
    c = platform.body.centre
    d = [math.dist(ch.bars[0].start, c) for ch in platform.chains]
    positive = [v for v in d if v > 0]
    return (min(positive), max(positive)) if positive else (0.0, 0.0)


def _mass_figures(platform: Platform, figures: tuple | None = None) -> tuple[tuple, float, float]:
    """``(gyration ratios, inertia ratio, mass condition)`` (see :class:`Condition`); ``figures``:
    ``(geometry scale, r_min, r_max, characteristic length)`` of the platform when the caller has them
    (:func:`_centred_geometry`'s, or the general checks'), else the attachment distances and the
    characteristic length are computed here."""
    body = platform.body
    (j00, j01, j02), (j10, j11, j12), (j20, j21, j22) = body.inertia
    if j01 == 0 and j02 == 0 and j10 == 0 and j12 == 0 and j20 == 0 and j21 == 0:   # principal axes: the moments
        J = sorted((float(j00), float(j11), float(j22)))
    else:
        Jm = np.asarray(body.inertia, dtype=float)
        big = float(np.max(np.abs(Jm))) or 1.0
        J = [float(v) * big for v in np.linalg.eigvalsh(Jm / big)]
    m = float(body.mass)
    if figures is None:
        r_min, r_max = _attach_distances(platform)
        length = platform.characteristic_length()
    else:
        _, r_min, r_max, length = figures
    ell = max(length, r_max)
    # ratios of square roots: no intermediate overflows for any finite positive m, J (5e-324 included)
    lo = math.sqrt(J[0]) / math.sqrt(m) / r_min if r_min > 0 else 1.0
    hi = math.sqrt(J[-1]) / math.sqrt(m) / r_max if r_max > 0 else 1.0
    diag = J + [m * ell * ell]
    smallest = min(diag)
    spread = max(diag) / smallest if smallest > 0 else math.inf
    return (lo, hi), J[-1] / J[0] if J[0] > 0 else math.inf, spread


def _reduced_compliance(chain: Chain) -> tuple[np.ndarray, np.ndarray]:
    """``(B, Bᵀ C B)``: the carried-wrench basis ``B = D N`` and the compliance it sees (symmetrised)."""
    D, N = chain.constraint_basis_scaled()
    B = D[:, None] * N
    Cr = B.T @ chain.compliance() @ B
    return B, 0.5 * (Cr + Cr.T)


def _ratio2(a: float, b: float, d: float) -> float:
    """Eigenvalue ratio of the symmetric ``[[a, b], [b, d]]`` in closed form:
    ``λ = (a + d)/2 ± √(((a − d)/2)² + b²)``, the small one as ``det/λ_max``."""
    hi = 0.5 * (a + d) + math.hypot(0.5 * (a - d), b)
    lo = (a * d - b * b) / hi if hi > 0 else 0.0
    return hi / lo if lo > 0 else math.inf


def _small_factor(B: list, c: list) -> tuple[list | None, float]:
    """``(G, ratio)`` for ``m ≤ 2`` carried wrenches from the columns of ``B`` (m 6-tuples) and
    ``Cr = Bᵀ C B`` (nested lists), in floats: the ratio of :func:`_ratio`, the Cholesky factor
    ``Cr = Lc Lcᵀ`` and the columns of ``G = B Lc⁻ᵀ`` by forward substitution (the formulas LAPACK
    applies at this size, without its per-call cost). ``G`` is None when the ratio exceeds the limit."""
    if len(c) == 1:
        a = c[0][0]
        ratio = 1.0 if a > 0 else math.inf
        if not ratio <= COMPLIANCE_RATIO_LIMIT:
            return None, ratio
        l11 = math.sqrt(a)
        a0, a1, a2, a3, a4, a5 = B[0]
        return [(a0 / l11, a1 / l11, a2 / l11, a3 / l11, a4 / l11, a5 / l11)], ratio
    a, b, d = c[0][0], 0.5 * (c[0][1] + c[1][0]), c[1][1]      # symmetrised
    ratio = _ratio2(a, b, d)
    if not ratio <= COMPLIANCE_RATIO_LIMIT:
        return None, ratio
    l11 = math.sqrt(a)
    l21 = b / l11
    s22 = d - l21 * l21
    if not s22 > 0:    # pragma: no cover - excluded by the ratio test
        raise np.linalg.LinAlgError("matrix is not positive definite")
    l22 = math.sqrt(s22)
    a0, a1, a2, a3, a4, a5 = B[0]
    b0, b1, b2, b3, b4, b5 = B[1]
    g0, g1, g2, g3, g4, g5 = a0 / l11, a1 / l11, a2 / l11, a3 / l11, a4 / l11, a5 / l11
    return [(g0, g1, g2, g3, g4, g5), ((b0 - l21 * g0) / l22, (b1 - l21 * g1) / l22, (b2 - l21 * g2) / l22,
                                       (b3 - l21 * g3) / l22, (b4 - l21 * g4) / l22, (b5 - l21 * g5) / l22)], ratio


def carried_factor(chain: Chain, B: list, origin: tuple[float, float, float],
                   lengths: tuple | None = None) -> tuple[list | None, float]:
    r"""``(G, ratio)`` of :func:`_small_factor` for the closed-form carried-wrench columns ``B`` (m ≤ 2
    6-tuples) of ``chain`` about ``origin``, with ``Cr = Bᵀ C B`` summed bar by bar in floats:
    ``Σ_b yᵀ c_b y`` with ``y = T_bᵀ B`` (eqs. 7, 9) — the chain's compliance ``C`` is never formed, so
    no large lever-arm terms are added to small ones. The bar frames
    (:func:`~vibmodel.mechanics.chains._bar_frame`), compliance entries
    (:func:`~vibmodel.mechanics.bars.compliance_coefficients`) are written inline, the same expressions
    (so the same bits) without a call per bar; the factor is :func:`_small_factor`'s. ``lengths``: the bars'
    lengths of :meth:`~vibmodel.mechanics.chains.Chain.geometry` when the caller has them."""
    two = len(B) == 2
    c00 = c01 = c11 = 0.0
    o0, o1, o2 = origin
    b0, b1, b2, b3, b4, b5 = B[0]
    e0, e1, e2, e3, e4, e5 = B[1] if two else B[0]
    if lengths is None:
        lengths = chain.geometry()[2]
    for i, bar in enumerate(chain.bars):        # not zip(..., strict=True): its keyword costs a slow call
        if bar.rigid:
            continue
        length = lengths[i]
        s, e = bar.start, bar.end
        r0, r1, r2 = float(s[0]) - o0, float(s[1]) - o1, float(s[2]) - o2
        mat, sec = bar.material, bar.section
        hint = None if sec is None else sec.y
        a, b, c = float(e[0] - s[0]), float(e[1] - s[1]), float(e[2] - s[2])
        n = math.sqrt(a * a + b * b + c * c)
        if hint is not None or not 0.0 < n < math.inf:
            (x0, x1, x2), (y0, y1, y2), (z0, z1, z2) = _bar_frame(s, e, hint)     # raises for a degenerate axis
        else:                                                                       # _bar_frame's expressions
            x0, x1, x2 = a / n, b / n, c / n
            y0, y1 = -x1, x0                                                        # e_Z × x
            n = math.sqrt(y0 * y0 + y1 * y1)        # = |(y0, y1, 0)|, the same float (+ 0·0 changes no sum)
            if n < 1e-12:
                y0, y1, y2 = -x1 * x0, 1.0 - x1 * x1, -x1 * x2
                n = math.sqrt(y0 * y0 + y1 * y1 + y2 * y2)
                y0, y1, y2 = y0 / n, y1 / n, y2 / n
            else:
                y0, y1, y2 = y0 / n, y1 / n, 0.0                                    # 0/n
            z0, z1, z2 = x1 * y2 - x2 * y1, x2 * y0 - x0 * y2, x0 * y1 - x1 * y0
        if mat is None or sec is None:
            bar.stiffness_properties()                        # raises, naming the missing property
        L = length if bar.stiffness_length is None else float(bar.stiffness_length)   # effective_length
        # compliance_coefficients(E, G, A, Ix, Iy, Iz, L), its expressions
        E = mat.E
        EIy, EIz = E * sec.Iy, E * sec.Iz
        L2, L3 = L * L, L * L * L
        f0, f1, f2, f3 = L / (mat.G * sec.Ix), L / EIy, L / EIz, L / (E * sec.A)
        f4, f5, f6, f7 = L3 / (3 * EIz), L3 / (3 * EIy), L2 / (2 * EIy), L2 / (2 * EIz)
        u0 = b0 + b4 * r2 - b5 * r1        # β + φ × r
        u1 = b1 + b5 * r0 - b3 * r2
        u2 = b2 + b3 * r1 - b4 * r0
        p0, p1, p2 = x0 * u0 + x1 * u1 + x2 * u2, y0 * u0 + y1 * u1 + y2 * u2, z0 * u0 + z1 * u1 + z2 * u2
        p3, p4, p5 = x0 * b3 + x1 * b4 + x2 * b5, y0 * b3 + y1 * b4 + y2 * b5, z0 * b3 + z1 * b4 + z2 * b5
        c00 += (f0 * p0 * p0 + f1 * p1 * p1 + f2 * p2 * p2 + f3 * p3 * p3 + f4 * p4 * p4 + f5 * p5 * p5
                + 2.0 * f6 * p1 * p5 - 2.0 * f7 * p2 * p4)
        if two:
            u0 = e0 + e4 * r2 - e5 * r1
            u1 = e1 + e5 * r0 - e3 * r2
            u2 = e2 + e3 * r1 - e4 * r0
            v0, v1, v2 = x0 * u0 + x1 * u1 + x2 * u2, y0 * u0 + y1 * u1 + y2 * u2, z0 * u0 + z1 * u1 + z2 * u2
            v3, v4, v5 = x0 * e3 + x1 * e4 + x2 * e5, y0 * e3 + y1 * e4 + y2 * e5, z0 * e3 + z1 * e4 + z2 * e5
            c01 += (f0 * p0 * v0 + f1 * p1 * v1 + f2 * p2 * v2 + f3 * p3 * v3 + f4 * p4 * v4 + f5 * p5 * v5
                    + f6 * (p1 * v5 + p5 * v1) - f7 * (p2 * v4 + p4 * v2))
            c11 += (f0 * v0 * v0 + f1 * v1 * v1 + f2 * v2 * v2 + f3 * v3 * v3 + f4 * v4 * v4 + f5 * v5 * v5
                    + 2.0 * f6 * v1 * v5 - 2.0 * f7 * v2 * v4)
    return _small_factor(B, [[c00, c01], [c01, c11]] if two else [[c00]])


def _ratio(Cr: np.ndarray) -> float:
    if Cr.shape[0] == 1:
        return 1.0 if Cr[0, 0] > 0 else math.inf
    if Cr.shape[0] == 2:
        return _ratio2(float(Cr[0, 0]), float(Cr[0, 1]), float(Cr[1, 1]))
    ev = np.linalg.eigvalsh(Cr)
    return float(ev[-1] / ev[0]) if ev[0] > 0 else math.inf


def compliance_ratio(chain: Chain) -> float | None:
    """Largest / smallest eigenvalue of ``Bᵀ C B`` (the compliance the chain shows to the wrenches
    it carries, length-scaled), ``None`` for a rigid chain or one that carries no wrench."""
    if chain.rigid or chain.mobility() == 6:
        return None
    return _ratio(_reduced_compliance(chain)[1])


def _local(chain: Chain, origin: Sequence[float]) -> Chain:
    """The chain with ``origin`` moved to (0, 0, 0)."""
    o = tuple(float(v) for v in origin)
    mv = lambda p: (p[0] - o[0], p[1] - o[1], p[2] - o[2])  # noqa: E731
    return replace(chain, bars=tuple(replace(b, start=mv(b.start), end=mv(b.end)) for b in chain.bars),
                   joints=tuple(replace(j, at=mv(j.at)) for j in chain.joints))


def chain_factor(chain: Chain) -> tuple[np.ndarray, float | None]:
    r"""Stiffness factor ``G`` at the coordinate origin (``ηK_chain = G Gᵀ``) and the compliance ratio.

    As ``Chain.stiffness_factor`` (``G = B Lc⁻ᵀ`` with ``Bᵀ C B = Lc Lcᵀ``), but for a chain far from
    the origin (farther than ten times its own extent) computed about the chain's first point ``p``
    — its compliance and scaling length are then those of the chain itself — and carried to the
    origin with the wrench transform ``G_0 = T(I, p)⁻ᵀ G_p`` (eq. 9's change of point), which
    applies the lever arm once instead of adding huge compliances to small ones.
    A chain whose ratio exceeds :data:`COMPLIANCE_RATIO_LIMIT` gets an empty factor (the caller
    raises, naming it).
    """
    cols, ratio, _ = chain_factor_basis(chain)
    return (np.array(cols).T.copy() if cols else np.zeros((6, 0))), ratio


def chain_factor_basis(chain: Chain, geometry: tuple | None = None) -> tuple[list, float | None, list | None]:
    """``(columns of G, ratio, B)``: :func:`chain_factor` with ``G`` as a list of 6-tuples and, when
    the closed form of :func:`~vibmodel.mechanics.chains.closed_form_basis` applied about the origin,
    the scaled carried-wrench basis ``B`` it used (columns), else None. ``geometry``: the chain's
    :meth:`~vibmodel.mechanics.chains.Chain.geometry` when the caller has it.

    With the closed form, ``Bᵀ C B`` is summed bar by bar in floats
    (:func:`carried_factor`) and no SVD nor 6×6 compliance is computed;
    otherwise the chain's SVD basis and compliance are used.
    """
    p = chain.bars[0].start
    farthest, _, lengths, first = chain.geometry() if geometry is None else geometry
    far = first > 10.0 * max(lengths)       # |p| (math.dist from O: math.hypot(*p)'s float) against the longest bar
    origin = (float(p[0]), float(p[1]), float(p[2])) if far else (0.0, 0.0, 0.0)
    length = _farthest(chain, origin) if far else length_from_farthest(farthest)   # characteristic_length
    B = closed_form_basis(chain, origin, length)
    if B is not None:
        G, ratio = carried_factor(chain, B, origin, lengths)
        if G is None:
            return [], ratio, None
    else:
        local = _local(chain, p) if far else chain
        D, _, N = local._bases
        if N.shape[1] == 0:
            return [], None, None
        Bm = D[:, None] * N
        Cr = Bm.T @ local.compliance() @ Bm
        if N.shape[1] <= 2:                                 # one or two carried wrenches: closed forms in floats
            G, ratio = _small_factor([tuple(col) for col in Bm.T.tolist()], Cr.tolist())
            if G is None:
                return [], ratio, None
        else:
            Cr = 0.5 * (Cr + Cr.T)
            ratio = _ratio(Cr)
            if not ratio <= COMPLIANCE_RATIO_LIMIT:
                return [], ratio, None
            Lc = cholesky_lower(Cr)
            G = [tuple(col) for col in np.linalg.solve(Lc, Bm.T).tolist()]
    if far:     # G_0 = T(I, p)⁻ᵀ G_p = [g_top + p × g_bottom; g_bottom]
        o0, o1, o2 = origin
        G = [(g0 + o1 * g5 - o2 * g4, g1 + o2 * g3 - o0 * g5, g2 + o0 * g4 - o1 * g3, g3, g4, g5)
             for g0, g1, g2, g3, g4, g5 in G]
        B = None
    return G, ratio, B


def check_compliance(platform: Platform, ratios: Sequence[float | None]) -> None:
    """Raise :class:`NumericalRangeError` naming the first chain whose compliance ratio is too large."""
    for i, (ch, r) in enumerate(zip(platform.chains, ratios, strict=True)):
        if r is not None and not (r <= COMPLIANCE_RATIO_LIMIT):
            raise NumericalRangeError(
                f"chains[{i}].bars", f"the compliances of chain {ch.name[:80]!r} differ by {r:.3g} between the "
                f"wrenches it carries (limit {COMPLIANCE_RATIO_LIMIT:g}): double precision cannot resolve its "
                "stiffness; check its sections, materials and lengths")




def chain_geometries(platform: Platform) -> tuple | None:
    """Each chain's :meth:`~vibmodel.mechanics.chains.Chain.geometry`, in platform order, or None when a
    point is not a 3-vector of numbers (the general checks then raise their own, field-named errors)."""
    try:
        return tuple([ch.geometry() for ch in platform.chains])
    except (TypeError, ValueError):
        return None


def _centred_geometry(platform: Platform, geometries: Sequence[tuple] | None = None) -> tuple[float, float, float, float] | None:
    """``(geometry scale, r_min, r_max, characteristic length)`` from the chains'
    :meth:`~vibmodel.mechanics.chains.Chain.geometry` (``geometries``: :func:`chain_geometries`, when
    the caller has them) when the centre of mass is at O (distances from the centre are then distances
    from O) and every point is certainly within range; else None (the general checks then decide, and
    name the culprit).

    The certificate: every distance from O finite (their sum is) and at most 1e99 m, so every
    coordinate is finite and within ±1e100 m (``|x_k| ≤ |x|``, with a decade of margin for the rounding
    of ``math.dist``) — what :func:`check_coordinates` asks. The figures are then the same floats as
    :func:`geometry_scale` and :func:`_attach_distances` compute (the same ``math.dist`` calls; the
    maxima and minima of finite values do not depend on the order)."""
    if any(platform.body.centre):
        return None
    if geometries is None:
        geometries = chain_geometries(platform)
        if geometries is None:              # a point that is not numbers
            return None
    return _centred_figures(platform.chains, geometries)


def _centred_figures(chains: Sequence[Chain], geometries: Sequence[tuple]) -> tuple[float, float, float, float] | None:
    """:func:`_centred_geometry` of a platform centred at O, from its ``chains`` and their geometry passes."""
    far, total, short = 0.0, 0.0, math.inf
    r_min, r_max = math.inf, 0.0            # of the positive attachment distances
    for ch, (f, t, lengths, first) in zip(chains, geometries, strict=True):
        if first is None:
            return None
        total += t
        if f > far:                         # far = max(far, f), without the call (the same comparison)
            far = f
        if first > 0:
            if first < r_min:
                r_min = first
            if first > r_max:
                r_max = first
        if not ch.rigid:
            shortest = min(lengths)
            if shortest < short:            # short = min(short, shortest)
                short = shortest
    if not (math.isfinite(total) and far <= 1e99):
        return None
    if not math.isfinite(short):                       # only rigid chains: the joints' spread
        short = max(far, 1e-300) * 1e-3
    scale = far / short if far > 0 else 1.0
    if not scale <= GEOMETRY_SCALE_LIMIT:
        return None
    if r_max == 0.0:                        # no positive distance
        r_min = 0.0
    return scale, r_min, r_max, max(far, 1e-3)


def check_platform(platform: Platform, geometries: Sequence[tuple] | None = None) -> tuple[float, tuple, float, float, float]:
    """Checks that need no factorisation; returns ``(geometry_scale, gyration, inertia_ratio, mass_cond,
    length)``, ``length`` the platform's characteristic length (m). ``geometries``: the chains'
    :func:`chain_geometries`, when the caller has them.

    Raises
    ------
    NumericalRangeError
        Naming the field: a coordinate beyond ±1e100 m, a geometry scale beyond 1e8 (the farthest
        point), radii of gyration outside 1e±6 of the attachment distances (``body.mass``) or
        principal moments spread beyond 1e12 (``body.inertia``).
    """
    figures = _centred_geometry(platform, geometries)     # (scale, r_min, r_max, length)
    if figures is None:
        points = _raw_points(platform)
        check_coordinates(platform, points)
        scale, far_path, short_path = geometry_scale(platform, points)
        if not scale <= GEOMETRY_SCALE_LIMIT:
            raise NumericalRangeError(*_geometry_culprit(platform, scale, far_path, short_path))
        figures = (scale, *_attach_distances(platform), platform.characteristic_length())
    scale = figures[0]
    gyr, inertia_ratio, mass_cond = _mass_figures(platform, figures)
    if not inertia_ratio <= INERTIA_RATIO_LIMIT:
        raise NumericalRangeError("body.inertia", f"principal moments differ by {inertia_ratio:.3g} "
                                                  f"(limit {INERTIA_RATIO_LIMIT:g})")
    if not (1.0 / GYRATION_LIMIT <= gyr[0] and gyr[1] <= GYRATION_LIMIT):
        bad = gyr[0] if gyr[0] < 1.0 / GYRATION_LIMIT else gyr[1]
        raise NumericalRangeError("body.mass", f"{platform.body.mass!r} kg gives a radius of gyration √(J/m) "
                                               f"{bad:.3g} times the distance of the chain attachments (allowed "
                                               f"1e-6 … 1e6): mass and inertia disagree beyond what double "
                                               "precision resolves")
    return scale, gyr, inertia_ratio, mass_cond, figures[3]


def require_finite(path: str, what: str, *arrays: np.ndarray) -> None:
    """Raise :class:`NumericalRangeError` at ``path`` unless every entry of the float ``arrays`` is finite."""
    for a in arrays:
        # x · 0 is ±0 for a finite x and NaN for ±∞ or NaN (IEEE 754): the sum is finite exactly when all are
        if not math.isfinite(np.vdot(a, _ZEROS_36 if a.size == 36 else np.zeros(a.size))):
            raise NumericalRangeError(path, f"{what} overflow the double range (non-finite values)")


_ZEROS_36 = np.zeros(36)         # a 6×6 matrix's worth (read-only)
_ZEROS_36.setflags(write=False)
