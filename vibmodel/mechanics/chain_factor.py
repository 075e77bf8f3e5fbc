r"""A chain's stiffness factor as the assembly builds it: carried-wrench basis, reduced compliance, factor.

``ηK_chain = G Gᵀ`` with ``G = B Lc⁻ᵀ``, ``B = D N`` the (length-scaled) wrenches the chain carries
and ``Bᵀ C B = Lc Lcᵀ`` the compliance it shows to them (docs/method.md; ``Chain.stiffness_factor``
is the plain-matrix version of the same formula). What this module adds, for speed and digits:

* :func:`closed_form_basis` — ``B`` in closed form for a spherical joint plus one or two released
  screws (the usual legs), with certified margins, instead of an SVD;
* :func:`carried_compliance` — ``Bᵀ C B`` summed bar by bar (``Σ_b yᵀ c_b y``, ``y = T_bᵀ B``), so the
  chain's 6×6 compliance, with its large lever-arm terms, is never formed;
* :func:`small_factor` — the Cholesky factor and ``G`` for one or two carried wrenches in floats;
* :func:`chain_factor_basis` — all of it for one chain, computed about the chain's own first point
  when the chain lies far from O and carried back with the wrench transform (eq. 9's change of point).
"""
from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from .bars import compliance_coefficients
from .chains import Chain, cholesky_lower, length_from_farthest
from .conditioning import COMPLIANCE_RATIO_LIMIT
from .joints import Joint
from .screws import unit_floats

_O3 = (0.0, 0.0, 0.0)                   # the origin O, m


# -- closed-form constraint basis --------------------------------------------------------------
#: margins of the closed form (far above RANK_TOL, so the SVD would decide the same rank)
SPHERICAL_DET_MIN = 0.3
GAMMA_SIGMA_MIN = 1e-3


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
    split = _spherical_and_others(chain.joints)
    if split is None:
        return None
    sph, others = split
    inv = 1.0 / length
    o0, o1, o2 = origin
    p = (float(sph.at[0]) - o0, float(sph.at[1]) - o1, float(sph.at[2]) - o2)
    gam = []
    for j in others:
        try:
            rot, tra = _closed_directions(j)
        except ValueError:
            return None
        gam += _gammas(j, rot, tra, p, origin, inv)
    if not 1 <= len(gam) <= 2:
        return None
    forces = _force_directions(gam)
    return None if forces is None else _wrench_columns(p, forces, inv)


def _gammas(j: Joint, rot: list, tra: list, p: tuple, origin: tuple, inv: float) -> list:
    """The vectors ``γ`` of :func:`closed_form_basis` for the joint ``j`` whose unit rotation and
    translation axes are ``rot`` and ``tra`` (``p``: the spherical joint's centre relative to
    ``origin``, m; ``inv = 1/ℓ``, 1/m)."""
    o0, o1, o2 = origin
    p0, p1, p2 = p
    q0, q1, q2 = float(j.at[0]) - o0, float(j.at[1]) - o1, float(j.at[2]) - o2
    d0, d1, d2 = q0 - p0, q1 - p1, q2 - p2
    gam = []
    for a0, a1, a2 in rot:
        w0, w1, w2 = q1 * a2 - q2 * a1, q2 * a0 - q0 * a2, q0 * a1 - q1 * a0      # Q × a
        k = inv / math.sqrt(a0 * a0 + a1 * a1 + a2 * a2 + (w0 * w0 + w1 * w1 + w2 * w2) * inv * inv)
        gam.append(((d1 * a2 - d2 * a1) * k, (d2 * a0 - d0 * a2) * k, (d0 * a1 - d1 * a0) * k))
    return gam + tra


def _wrench_columns(p: tuple, forces: list, inv: float) -> list:
    """The scaled columns ``B = D w`` of the wrenches ``w = Z f = [(P × f)/ℓ; f]`` of the one or two
    ``forces`` through ``p`` (m; ``inv = 1/ℓ``), orthonormalised by Gram-Schmidt."""
    p0, p1, p2 = p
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


def _spherical_and_others(joints: tuple) -> tuple[Joint, list] | None:
    """``(spherical joint, the releasing joints besides it in order)`` when ``joints`` are of the form
    :func:`closed_form_basis` covers, with a certain spherical joint (no axes: the global ones); else None."""
    sph = None
    others = []
    for j in joints:
        t = j.type
        if t in _CLOSED_FORM_OTHERS:
            others.append(j)
        elif t == "spherical":
            if sph is not None:
                return None
            sph = j
        elif t != "clamped":
            return None
    if sph is None or (sph.axes and not _spherical_certain(sph.axes)):
        return None
    return sph, others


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




# -- the compliance the carried wrenches see -------------------------------------------------------
def _local_wrench(axes: tuple, r: tuple, b: tuple) -> tuple:
    """``y = T_bᵀ b``: the scaled carried wrench ``b`` (6-tuple) in the local frame ``axes`` of a bar
    starting at ``r`` (relative to the reference point, m): ``[R ᵀ(β + φ × r); Rᵀ φ]`` (eq. 9)."""
    (x0, x1, x2), (y0, y1, y2), (z0, z1, z2) = axes
    r0, r1, r2 = r
    b0, b1, b2, b3, b4, b5 = b
    u0 = b0 + b4 * r2 - b5 * r1        # β + φ × r
    u1 = b1 + b5 * r0 - b3 * r2
    u2 = b2 + b3 * r1 - b4 * r0
    return (x0 * u0 + x1 * u1 + x2 * u2, y0 * u0 + y1 * u1 + y2 * u2, z0 * u0 + z1 * u1 + z2 * u2,
            x0 * b3 + x1 * b4 + x2 * b5, y0 * b3 + y1 * b4 + y2 * b5, z0 * b3 + z1 * b4 + z2 * b5)


def _quadratic(f: tuple, p: tuple) -> float:
    """``pᵀ c p`` for the local compliance ``c`` of the coefficients ``f`` (eq. 7: its diagonal, the
    ``(1, 5)`` coupling and the negative ``(2, 4)`` one, see ``bars.COMPLIANCE_ENTRIES``)."""
    f0, f1, f2, f3, f4, f5, f6, f7 = f
    p0, p1, p2, p3, p4, p5 = p
    return (f0 * p0 * p0 + f1 * p1 * p1 + f2 * p2 * p2 + f3 * p3 * p3 + f4 * p4 * p4 + f5 * p5 * p5
            + 2.0 * f6 * p1 * p5 - 2.0 * f7 * p2 * p4)


def _bilinear(f: tuple, p: tuple, v: tuple) -> float:
    """``pᵀ c v`` for the local compliance ``c`` of the coefficients ``f`` (see :func:`_quadratic`)."""
    f0, f1, f2, f3, f4, f5, f6, f7 = f
    p0, p1, p2, p3, p4, p5 = p
    v0, v1, v2, v3, v4, v5 = v
    return (f0 * p0 * v0 + f1 * p1 * v1 + f2 * p2 * v2 + f3 * p3 * v3 + f4 * p4 * v4 + f5 * p5 * v5
            + f6 * (p1 * v5 + p5 * v1) - f7 * (p2 * v4 + p4 * v2))


def carried_compliance(chain: Chain, B: list, origin: tuple[float, float, float]) -> list:
    r"""``Cr = Bᵀ C B`` (nested lists, m × m) for the scaled carried-wrench columns ``B`` (m ≤ 2
    6-tuples) of ``chain`` about ``origin`` (m), summed bar by bar: ``Σ_b yᵀ c_b y`` with
    ``y = T_bᵀ B`` (eqs. 7, 9) — the chain's compliance ``C`` is never formed, so no large lever-arm
    terms are added to small ones. Each bar's frame is :meth:`~vibmodel.mechanics.bars.Bar.frame`,
    its compliance :func:`~vibmodel.mechanics.bars.compliance_coefficients`."""
    o0, o1, o2 = origin
    two = len(B) == 2
    c00 = c01 = c11 = 0.0
    for bar in chain.bars:
        if bar.rigid:
            continue
        axes = bar.frame()                                   # raises for a degenerate axis
        f = compliance_coefficients(*bar.stiffness_properties())    # raises, naming a missing property
        s = bar.start
        r = (float(s[0]) - o0, float(s[1]) - o1, float(s[2]) - o2)
        p = _local_wrench(axes, r, B[0])
        c00 += _quadratic(f, p)
        if two:
            v = _local_wrench(axes, r, B[1])
            c01 += _bilinear(f, p, v)
            c11 += _quadratic(f, v)
    return [[c00, c01], [c01, c11]] if two else [[c00]]


# -- the factor ---------------------------------------------------------------------------------
def _ratio2(a: float, b: float, d: float) -> float:
    """Eigenvalue ratio of the symmetric ``[[a, b], [b, d]]`` in closed form:
    ``λ = (a + d)/2 ± √(((a − d)/2)² + b²)``, the small one as ``det/λ_max``."""
    hi = 0.5 * (a + d) + math.hypot(0.5 * (a - d), b)
    lo = (a * d - b * b) / hi if hi > 0 else 0.0
    return hi / lo if lo > 0 else math.inf


def compliance_ratio(Cr: np.ndarray) -> float:
    """Largest / smallest eigenvalue of the symmetric reduced compliance ``Cr`` (∞ when not positive)."""
    if Cr.shape[0] == 1:
        return 1.0 if Cr[0, 0] > 0 else math.inf
    if Cr.shape[0] == 2:
        return _ratio2(float(Cr[0, 0]), float(Cr[0, 1]), float(Cr[1, 1]))
    ev = np.linalg.eigvalsh(Cr)
    return float(ev[-1] / ev[0]) if ev[0] > 0 else math.inf


def small_factor(B: list, c: list) -> tuple[list | None, float]:
    """``(G, ratio)`` for ``m ≤ 2`` carried wrenches from the columns of ``B`` (m 6-tuples) and
    ``Cr = Bᵀ C B`` (nested lists), in floats: the ratio of :func:`compliance_ratio`, the Cholesky
    factor ``Cr = Lc Lcᵀ`` and the columns of ``G = B Lc⁻ᵀ`` by forward substitution (the formulas
    LAPACK applies at this size, without its per-call cost). ``G`` is None when the ratio exceeds
    :data:`~vibmodel.mechanics.conditioning.COMPLIANCE_RATIO_LIMIT`."""
    if len(c) == 1:
        a = c[0][0]
        ratio = 1.0 if a > 0 else math.inf
        if not ratio <= COMPLIANCE_RATIO_LIMIT:
            return None, ratio
        l11 = math.sqrt(a)
        return [tuple(x / l11 for x in B[0])], ratio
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
    g = tuple(x / l11 for x in B[0])
    return [g, tuple((x - l21 * y) / l22 for x, y in zip(B[1], g, strict=True))], ratio


class ChainFactor(NamedTuple):
    """One elastic chain's share of the assembly (:func:`chain_factor_basis`)."""

    #: the columns of the stiffness factor ``G`` at O (``ηK_chain = G Gᵀ``), 6-tuples; empty when the
    #: chain carries no wrench or its compliance ratio exceeds the limit
    columns: list
    #: the compliance ratio of the carried wrenches (None when the chain carries none)
    ratio: float | None
    #: the closed-form scaled carried-wrench basis about O (columns), None when the SVD gave it
    basis: list | None


def _svd_factor(chain: Chain) -> ChainFactor:
    """:class:`ChainFactor` about O from the chain's SVD basis and its 6×6 compliance."""
    B = chain.carried_wrench_basis()
    if B.shape[1] == 0:
        return ChainFactor([], None, None)
    Cr = B.T @ chain.compliance() @ B
    if B.shape[1] <= 2:                                 # one or two carried wrenches: closed forms in floats
        G, ratio = small_factor([tuple(col) for col in B.T.tolist()], Cr.tolist())
    else:
        Cr = 0.5 * (Cr + Cr.T)
        ratio = compliance_ratio(Cr)
        G = None
        if ratio <= COMPLIANCE_RATIO_LIMIT:
            G = [tuple(col) for col in np.linalg.solve(cholesky_lower(Cr), B.T).tolist()]
    return ChainFactor([] if G is None else G, ratio, None)


def _factor_about(chain: Chain, origin: tuple[float, float, float], length: float) -> ChainFactor:
    """:class:`ChainFactor` of ``chain`` about ``origin`` (m; ``length``: its characteristic length
    about that point, m): the closed form where it applies, else the SVD route on the chain moved so
    that ``origin`` is at O."""
    B = closed_form_basis(chain, origin, length)
    if B is None:
        return _svd_factor(chain if origin == _O3 else chain.about(origin))
    G, ratio = small_factor(B, carried_compliance(chain, B, origin))
    return ChainFactor([], ratio, None) if G is None else ChainFactor(G, ratio, B)


def _wrenches_to_origin(G: list, p: tuple) -> list:
    """``G_0 = T(I, p)⁻ᵀ G_p = [g_top + p × g_bottom; g_bottom]``: wrench columns about ``p`` carried to O."""
    o0, o1, o2 = p
    return [(g0 + o1 * g5 - o2 * g4, g1 + o2 * g3 - o0 * g5, g2 + o0 * g4 - o1 * g3, g3, g4, g5)
            for g0, g1, g2, g3, g4, g5 in G]


def chain_factor_basis(chain: Chain, geometry: tuple | None = None) -> ChainFactor:
    r"""The stiffness factor ``G`` of an elastic ``chain`` at O, its compliance ratio and closed-form basis.

    As ``Chain.stiffness_factor`` (``G = B Lc⁻ᵀ`` with ``Bᵀ C B = Lc Lcᵀ``), but for a chain far from
    O (its first point ``p`` farther than ten times its longest bar) computed about ``p`` — its
    compliance and scaling length are then those of the chain itself — and carried to O with the
    wrench transform ``G_0 = T(I, p)⁻ᵀ G_p`` (eq. 9's change of point), which applies the lever arm
    once instead of adding huge compliances to small ones (the basis is then not reported). A chain
    whose ratio exceeds :data:`~vibmodel.mechanics.conditioning.COMPLIANCE_RATIO_LIMIT` gets an empty
    factor (the caller raises, naming it). ``geometry``: the chain's
    :meth:`~vibmodel.mechanics.chains.Chain.geometry` when the caller has it.
    """
    farthest, _, lengths, first = chain.geometry() if geometry is None else geometry
    if not first > 10.0 * max(lengths):      # |p| (math.dist from O) against the longest bar
        return _factor_about(chain, _O3, length_from_farthest(farthest))
    s = chain.bars[0].start
    p = (float(s[0]), float(s[1]), float(s[2]))
    G, ratio, _ = _factor_about(chain, p, chain.length_about(p))
    return ChainFactor(_wrenches_to_origin(G, p), ratio, None)
