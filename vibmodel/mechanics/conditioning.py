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

The compliance ratios themselves are computed with each chain's stiffness factor
(:mod:`vibmodel.mechanics.chain_factor`); this module holds the limits, the figures and the checks.
"""
from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from ..errors import InputError
from .body import Body
from .chains import Chain, signal_name


class PlatformView(Protocol):
    """What the checks read of a :class:`~vibmodel.mechanics.platform.Platform`: its body, its chains
    and its characteristic length (a structural type, so that this module, which platform.py calls,
    does not import platform.py back)."""

    @property
    def body(self) -> Body: ...

    @property
    def chains(self) -> tuple: ...

    def characteristic_length(self) -> float: ...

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


def _points(platform: PlatformView) -> list:
    """``(path, point)`` for every point of the platform."""
    out = [("body.centre", platform.body.centre)]
    for i, ch in enumerate(platform.chains):
        for j, b in enumerate(ch.bars):
            out.append((f"chains[{i}].bars[{j}].from", b.start))
            out.append((f"chains[{i}].bars[{j}].to", b.end))
        for j, jt in enumerate(ch.joints):
            out.append((f"chains[{i}].joints[{j}].at", jt.at))
    return out


def _raw_points(platform: PlatformView) -> list:
    """The points of :func:`_points` in the same order, without their paths (the checks' fast path)."""
    out = [platform.body.centre]
    for ch in platform.chains:
        for b in ch.bars:
            out.append(b.start)
            out.append(b.end)
        out += [jt.at for jt in ch.joints]
    return out


def _point_path(platform: PlatformView, k: int) -> str:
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


def check_coordinates(platform: PlatformView, points: list | None = None) -> None:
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


def geometry_scale(platform: PlatformView, points: list | None = None) -> tuple[float, str, str]:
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


def _geometry_culprit(platform: PlatformView, scale: float, far_path: str, short_path: str) -> tuple[str, str]:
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


def _attach_distances(platform: PlatformView) -> tuple[float, float]:
    c = platform.body.centre
    d = [math.dist(ch.bars[0].start, c) for ch in platform.chains]
    positive = [v for v in d if v > 0]
    return (min(positive), max(positive)) if positive else (0.0, 0.0)


def _mass_figures(platform: PlatformView, figures: tuple | None = None) -> tuple[tuple, float, float]:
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


def check_compliance(platform: PlatformView, ratios: Sequence[float | None]) -> None:
    """Raise :class:`NumericalRangeError` naming the first chain whose compliance ratio is too large."""
    for i, (ch, r) in enumerate(zip(platform.chains, ratios, strict=True)):
        if r is not None and not (r <= COMPLIANCE_RATIO_LIMIT):
            raise NumericalRangeError(
                f"chains[{i}].bars", f"the compliances of chain {ch.name[:80]!r} differ by {r:.3g} between the "
                f"wrenches it carries (limit {COMPLIANCE_RATIO_LIMIT:g}): double precision cannot resolve its "
                "stiffness; check its sections, materials and lengths")


def chain_geometries(platform: PlatformView) -> tuple | None:
    """Each chain's :meth:`~vibmodel.mechanics.chains.Chain.geometry`, in platform order, or None when a
    point is not a 3-vector of numbers (the general checks then raise their own, field-named errors)."""
    try:
        return tuple([ch.geometry() for ch in platform.chains])
    except (TypeError, ValueError):
        return None


def _centred_geometry(platform: PlatformView, geometries: Sequence[tuple] | None = None) -> tuple[float, float, float, float] | None:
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


def check_platform(platform: PlatformView, geometries: Sequence[tuple] | None = None) -> tuple[float, tuple, float, float, float]:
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


def require_positive_mass(chains: Sequence[Chain], labels: Sequence[str], M: np.ndarray) -> None:
    """Every kept coordinate of a strut assembly carries mass (that is why it is kept): a diagonal entry of
    ``M`` (kg, kg·m²) that is not positive is rounding — bars whose inertia about O is computed with lever
    arms too long for double precision — refused naming the chain that owns the coordinate (``chains``
    when a combination of coordinates is lost)."""
    bad = np.flatnonzero(~(np.diag(M) > 0.0))
    if not bad.size:
        return
    label = labels[int(bad[0])]
    where = next((f"chains[{ci}]" for ci, ch in enumerate(chains) if label.startswith(signal_name(ch.name) + "_")),
                 "chains")
    raise NumericalRangeError(where, f"the mass matrix about O loses the coordinate {label!r} to rounding (diagonal "
                                     f"{float(M[bad[0], bad[0]]):.3g}): a chain is too far from O for double precision; "
                                     "move the origin O closer to the platform")
