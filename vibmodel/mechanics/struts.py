r"""Real struts: chains whose bars have mass or whose joints have springs and dampers.

The paper's condensation (eq. 12) holds for massless bars and ideal joints. With a density on a
material or a ``stiffness``/``damping`` on a joint the chain keeps its own coordinates:

* ``Δ`` — the platform's displacement screw at O;
* for every chain, the joint coordinates ``ξ`` of all its released freedoms, and, between two elastic
  bars of the chain, the screw at O of the rigid piece that joins them;
* the bubble amplitudes of every bar with mass (:mod:`vibmodel.mechanics.beam`).

Every node is a screw about O, so a rigid motion is the same screw everywhere and a rigid bar simply
passes its screw on. Walking a chain from the body: the screw drops by ``U_J ξ_J`` across each joint
(``U_J``: its released screws, eq. 11); an elastic bar joins the screw at its start to the screw at its
end through its element (the cantilever of eqs. 6–9 in relative form for a massless bar, the beam
p-element for a bar with mass); the base is 0. A chain without an elastic bar is a kinematic
constraint, ``Δ = Σ U_J ξ_J`` (eq. 22), resolved by a null-space basis (one rigid chain: its joint
coordinates themselves). Joint springs add ``½ ξᵀ S ξ``, dampers ``ξ̇ᵀ D ξ̇``; the body adds ``ηM``.

Coordinates that carry no mass are condensed statically (exact: they have no inertia), leaving the
platform coordinates first and the chains' internal coordinates after them. Base motion is written in
coordinates relative to the rigidly moving base, so it enters as the inertia load ``−B_b Δ̈_b``,
``B_b = Pᵀ M R`` with ``R`` the rigid-body field of ``Δ_b``.

Where each joint sits matters once bars have mass: a joint is placed at the chain's bar-boundary point
(first bar's start, the junctions, last bar's end) nearest to its ``at`` (ties: the body side).
"""
from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
import scipy.linalg as sla

from ..errors import InputError, LockedError
from .bars import Bar, rigidities
from .beam import beam_element, bubbles_for, factor_fields
from .body import Body
from .chains import Chain, signal_name
from .conditioning import NumericalRangeError
from .screws import DELTA_LABELS, DELTA_UNITS, screw_transform_inverse
from .strut_condensation import (
    free_motions,
    internal_zeros,
    massive_split,
    sqrt_psd,
    static_response,
)


class PlatformLike(Protocol):
    """What the assembly reads of a :class:`~vibmodel.mechanics.platform.Platform` (a structural type:
    platform.py calls this module)."""

    @property
    def body(self) -> Body: ...
    @property
    def chains(self) -> tuple: ...
    def characteristic_length(self) -> float: ...


def needs_strut_model(chains: Sequence[Chain]) -> bool:
    """True when a bar has mass or a joint a spring, a damper or the flexure type (the paper's condensation
    does not apply). Plain attribute tests first: this runs on every ``Platform.model()``."""
    for ch in chains:
        for j in ch.joints:
            if j.type == "flexure" or ((j.stiffness or j.damping) and j.is_sprung()):
                return True
    return has_bar_mass(chains)


def has_bar_mass(chains: Sequence[Chain]) -> bool:
    """True when an elastic bar of an elastic chain has a material of positive density (rigid bars are
    massless)."""
    for ch in chains:
        if not ch.rigid:
            for b in ch.bars:
                if not b.rigid and b.material is not None and b.material.density > 0:
                    return True
    return False


def damped_joints(chains: Sequence[Chain]) -> list[str]:
    """The paths (``chains[i].joints[j]``) of the joints that carry a dashpot."""
    return [f"chains[{ci}].joints[{ji}]" for ci, ch in enumerate(chains) for ji, j in enumerate(ch.joints)
            if j.damping and np.any(j.damper_matrix())]


def joint_slots(chain: Chain) -> list[int]:
    """For each joint, the index of the bar-boundary point it sits at (0: first bar's start, ``k``: the
    end of bar ``k − 1``), the nearest to its ``at`` (ties: the body side)."""
    bars = chain.bars
    points = [bars[0].start] + [b.end for b in bars] if bars else [(0.0, 0.0, 0.0)]
    out = []
    for j in chain.joints:
        d = [math.dist(p, j.at) for p in points]
        out.append(int(np.argmin(d)))
    return out


@dataclass
class _Space:
    """Bookkeeping of the redundant coordinate vector ``z`` while a platform is assembled."""

    size: int = 6                               # Δ comes first
    labels: list = field(default_factory=list)
    units: list = field(default_factory=list)
    owners: list = field(default_factory=list)  # -1 for Δ, else the chain's index
    owner: int = -1                             # the chain being walked

    def take(self, n: int, labels: Sequence[str], units: Sequence[str]) -> np.ndarray:
        idx = np.arange(self.size, self.size + n)
        self.size += n
        self.labels += list(labels)
        self.units += list(units)
        self.owners += [self.owner] * n
        return idx


@dataclass(frozen=True)
class EnergyTerm:
    """A quadratic-form contribution ``½ (A z)ᵀ X (A z)``; ``A`` given as ``{z indices: block}``
    (:func:`compact` gives it as a matrix)."""

    rows: dict                          # {index tuple: (k, len) block}
    matrix: np.ndarray                  # (k, k)
    kind: str                           # "K", "M" or "C"
    owner: int                          # chain index, or -1 for the body
    rigid: np.ndarray | None = None     # mass terms: (k, 6), the term's coordinates under a rigid motion Δ_b
    factor: np.ndarray | None = None    # stiffness terms: (k, r) with matrix = factor factorᵀ
    # what scales it (a parametric build): stiffness terms one (key, nominal) per factor column, a
    # column being √(coefficient) times a constant; mass terms ((key, nominal, part), …), matrix = Σ part;
    # key None: a constant
    tags: tuple = ()


def _screw_form(size: int, base: dict) -> np.ndarray:
    """A (6, size) linear form from ``{index_array: (6, len) block}``."""
    F = np.zeros((6, size))
    for idx, block in base.items():
        F[:, list(idx)] += block
    return F


def _chain_terms(ch: Chain, ci: int, space: _Space, omega_max: float | None, order: int | None,
                 path: str, massless: bool) -> tuple[list, dict, dict | None]:
    """The energy terms of one chain and its joint-coordinate indices, built on ``space``; for a chain
    without an elastic bar, its constraint ``{ξ indices: U}`` (``Δ = Σ U ξ``) instead of bar terms."""
    xi, across = _joint_coordinates(ch, space)
    terms = _joint_terms(ch, ci, xi)
    elastic = [i for i, b in enumerate(ch.bars) if not (ch.rigid or b.rigid)]
    if not elastic:
        return terms, xi, {idx: U for group in across.values() for idx, U in group}
    # segment s lies between elastic bars s and s + 1 (s = 0: the body side, s = m: the base side)
    m = len(elastic)
    spans = [(0, elastic[0])] + [(elastic[s - 1] + 1, elastic[s]) for s in range(1, m)] + [(elastic[-1] + 1, len(ch.bars))]
    drops = [_joint_sum(across, lo, hi) for lo, hi in spans]
    free: list[dict] = [{}] + [{tuple(space.take(6, [signal_name(f"{ch.name}_n{s}_{c}") for c in DELTA_LABELS], DELTA_UNITS)):
                      np.eye(6)} for s in range(1, m)]
    for k, bi in enumerate(elastic):                     # bar k joins segment k's bottom to segment k+1's top
        start = _combine({(0, 1, 2, 3, 4, 5): np.eye(6)}, drops[0], -1.0) if k == 0 else free[k]
        end = drops[m] if k == m - 1 else _combine(free[k + 1], drops[k + 1], 1.0)
        terms += _bar_terms(ch.bars[bi], (ci, bi), space, start, end, omega_max, order, f"{path}.bars[{bi}]",
                            massless, f"{ch.name}_bar{bi}")
    return terms, xi, None


def _joint_coordinates(ch: Chain, space: _Space) -> tuple[dict, dict]:
    """Each joint's coordinate indices in ``space``, and per bar boundary the (indices, screws ``U_J``) of
    the joints that sit there (:func:`joint_slots`)."""
    xi: dict = {}
    across: dict = {}
    for k, (j, slot) in enumerate(zip(ch.joints, joint_slots(ch), strict=True)):
        labels = [signal_name(f"{ch.name}_{j.name or f'j{k}'}_{c}") for c in j.coordinate_labels()]
        xi[k] = space.take(j.freedoms(), labels, j.coordinate_units())
        across.setdefault(slot, []).append((tuple(xi[k]), j.screws()))
    return xi, across


def _joint_terms(ch: Chain, ci: int, xi: dict) -> list:
    """The joints' springs (``½ ξᵀ S ξ``) and dampers as energy terms."""
    terms = []
    for k, j in enumerate(ch.joints):
        S, D = j.spring_matrix(), j.damper_matrix()
        if np.any(S):
            factor, tags = _spring_factor(S, ci, k)
            terms.append(EnergyTerm({tuple(xi[k]): np.eye(len(xi[k]))}, S, "K", ci, factor=factor, tags=tags))
        if np.any(D):
            terms.append(EnergyTerm({tuple(xi[k]): np.eye(len(xi[k]))}, D, "C", ci))
    return terms


def _spring_factor(S: np.ndarray, ci: int, k: int) -> tuple[np.ndarray, tuple]:
    """A factor of a joint's spring matrix and its tags: a diagonal one column per sprung freedom (key
    ``("joint", chain, joint, freedom)``), a full matrix its symmetric square root (constant)."""
    d = np.diag(S)
    if np.array_equal(S, np.diag(d)):
        idx = np.flatnonzero(d)
        F = np.zeros((S.shape[0], idx.size))
        F[idx, np.arange(idx.size)] = np.sqrt(d[idx])
        return F, tuple((("joint", ci, k, int(i)), float(d[i])) for i in idx)
    F = sqrt_psd(S)
    return F, ((None, 1.0),) * F.shape[1]


def _massless_bar_factor(bar: Bar, ci: int, bi: int) -> tuple[np.ndarray, tuple]:
    """A factor of a massless bar's relative stiffness ``K = C⁻¹`` (``C = T c Tᵀ``, eq. 9) by the blocks of
    its local compliance ``c`` (torsion, axial, the two bending planes), each scaled by one rigidity."""
    c = bar.local_compliance()
    rigidity = rigidities(*bar.stiffness_properties()[:6])
    Tinv_t = np.linalg.inv(bar.transform()).T
    cols, tags = [], []
    for block, key in (((0,), "GJ"), ((3,), "EA"), ((1, 5), "EIy"), ((2, 4), "EIz")):
        kb = np.linalg.inv(c[np.ix_(block, block)])
        Lb = np.linalg.cholesky(0.5 * (kb + kb.T))
        emb = np.zeros((6, len(block)))
        emb[list(block)] = Lb
        cols.append(Tinv_t @ emb)
        tags += [(("bar", ci, bi, key), float(rigidity[key]))] * len(block)
    return np.hstack(cols), tuple(tags)


def _joint_sum(across: dict, lo: int, hi: int) -> dict:
    """``Σ U_J ξ_J`` over the joints at the boundaries ``lo … hi``, as a linear form."""
    out: dict = {}
    for b in range(lo, hi + 1):
        for idx, U in across.get(b, []):
            out[idx] = out.get(idx, 0) + U
    return out


def _combine(a: dict, b: dict, sign: float) -> dict:
    """The linear form ``a + sign · b``."""
    out = dict(a)
    for idx, blk in b.items():
        out[idx] = out.get(idx, 0) + sign * blk
    return out


def _bar_terms(bar: Bar, at: tuple[int, int], space: _Space, start: dict, end: dict, omega_max: float | None,
               order: int | None, path: str, massless: bool, prefix: str = "bar") -> list:
    """Stiffness (and mass) terms of one elastic bar (``at``: its chain and bar indices) between the
    screw forms ``start`` and ``end``."""
    ci, bi = at
    assert bar.material is not None and bar.section is not None
    rho = 0.0 if massless else float(bar.material.density)
    if rho <= 0.0:
        try:    # relative form ½ (X_a − X_b)ᵀ K (X_a − X_b)
            factor, tags = _massless_bar_factor(bar, ci, bi)
        except np.linalg.LinAlgError:   # coefficients tens of decades apart (E = 1e251 beside G = 8e10)
            raise NumericalRangeError(path, "its compliance coefficients (material, section, length) cannot be "
                                            "inverted in double precision") from None
        K = factor @ factor.T
        return [EnergyTerm(_combine(start, end, -1.0), 0.5 * (K + K.T), "K", ci, factor=factor, tags=tags)]
    if bar.stiffness_length is not None:
        raise InputError(f"{path}.stiffness_length", "cannot be combined with a material density")
    E, G, A, Ix, Iy, Iz, L = bar.stiffness_properties()
    n = order if order is not None else bubbles_for(E, G, A, Ix, Iy, Iz, rho, L, omega_max or 0.0)
    el = beam_element(E, G, A, Ix, Iy, Iz, rho, L, n)
    R = bar.rotation()
    Ta, Tb = screw_transform_inverse(R, bar.start), screw_transform_inverse(R, bar.end)
    names = [signal_name(f"{prefix}_{field}{j + 1}") for field in ("u", "phi", "v", "w") for j in range(n)]
    bub = tuple(space.take(4 * n, names, ["1"] * (4 * n)))
    local: dict = {}
    for idx, blk in start.items():
        local[idx] = np.vstack([Ta @ blk, np.zeros((6 + 4 * n, blk.shape[1]))])
    for idx, blk in end.items():
        prev = local.get(idx, np.zeros((12 + 4 * n, blk.shape[1])))
        local[idx] = prev + np.vstack([np.zeros((6, blk.shape[1])), Tb @ blk, np.zeros((4 * n, blk.shape[1]))])
    local[bub] = np.vstack([np.zeros((12, 4 * n)), np.eye(4 * n)])
    rigid = np.vstack([Ta, Tb, np.zeros((4 * n, 6))])      # a rigid motion: the node screws in local axes
    rigidity = rigidities(E, G, A, Ix, Iy, Iz, rho)
    ktags = tuple((("bar", ci, bi, f), float(rigidity[f])) for f in factor_fields(n))
    mtags = tuple((("bar", ci, bi, f), float(rigidity[f]), part) for f, part in zip(("rhoA", "rhoIp"), el.inertia,
                                                                                  strict=True))
    return [EnergyTerm(local, el.stiffness, "K", ci, factor=el.factor, tags=ktags), EnergyTerm(local, el.mass, "M", ci, rigid,
                                                                                    tags=mtags)]


def compact(term: EnergyTerm) -> tuple[np.ndarray, np.ndarray]:
    """The term's map on the coordinates it touches: ``(columns, A)`` with ``A`` of shape (k, len(columns))."""
    cols = sorted({c for idx in term.rows for c in idx})
    where = {c: i for i, c in enumerate(cols)}
    A = np.zeros((term.matrix.shape[0], len(cols)))
    for idx, blk in term.rows.items():
        A[:, [where[c] for c in idx]] += blk
    return np.array(cols, dtype=int), A


@dataclass(frozen=True)
class StrutAssembly:
    """The assembled strut model (SI units), before it becomes a :class:`~vibmodel.mechanics.platform.Model`.

    Attributes
    ----------
    coordinates, units : tuple of str
        Platform coordinates first (``theta_X … delta_Z``, or a rigid chain's joint coordinates), then
        the chains' internal coordinates that carry mass.
    platform_dof : int
        How many of ``coordinates`` are the platform's.
    U : ndarray (6, n)
        ``Δ = U q``.
    mass, stiffness, damping : ndarray (n, n)
        ``M q̈ + D q̇ + K q = Uᵀ η F − B_b Δ̈_b``; ``damping`` holds the joint dampers (zero without).
    base_inertia : ndarray (n, 6)
        ``B_b``.
    kinetic : tuple of (str, ndarray (n, k))
        ``("body", L_0), ("<chain>", L_c) …`` with ``M = Σ L Lᵀ``: who carries the kinetic energy.
    joint_recovery : tuple of ndarray
        For each chain, the static map from ``q`` to its joint coordinates ``ξ`` (rad, m).
    joint_compliance : tuple of ndarray
        For each chain, the static feedthrough of forces on its joint coordinates to those coordinates
        (m/N, rad/(N·m)): non-zero where a joint coordinate carries no mass and was condensed. A force
        ``f`` on chain ``c``'s joint coordinates loads ``q`` with ``joint_recovery[c]ᵀ f`` (virtual work) and
        moves them by ``joint_recovery[c] q + joint_compliance[c] f``.
    factor : ndarray (n, r)
        ``stiffness = factor factorᵀ``, exact (the elements' own strain factors, condensed).
    internal_zeros : int
        Independent motions of the chains' internal coordinates, the platform held, without strain
        energy (zero-frequency modes that are not platform mechanisms).
    """

    coordinates: tuple
    units: tuple
    platform_dof: int
    U: np.ndarray
    mass: np.ndarray
    stiffness: np.ndarray
    damping: np.ndarray
    base_inertia: np.ndarray
    kinetic: tuple
    joint_recovery: tuple
    joint_compliance: tuple
    factor: np.ndarray
    internal_zeros: int
    mechanism: np.ndarray | None = None


@dataclass
class _Quadratics:
    """The summed energy terms in the redundant coordinates ``z`` (then in ``w``, ``z = P w``)."""

    K: np.ndarray
    M: np.ndarray
    C: np.ndarray
    Rb: np.ndarray                      # base-motion inertia ``Pᵀ M R``
    Gz: np.ndarray                      # strain factor, ``K = Gz Gzᵀ``
    owners: dict                        # owner → [(A, X)]: each mass term's map and matrix

    def reduced(self, P: np.ndarray) -> _Quadratics:
        """The same terms in the coordinates ``w`` of ``z = P w``."""
        return _Quadratics(P.T @ self.K @ P, P.T @ self.M @ P, P.T @ self.C @ P, P.T @ self.Rb, P.T @ self.Gz,
                           {o: [(A @ P, X) for A, X in v] for o, v in self.owners.items()})


def assemble_struts(platform: PlatformLike, omega_max: float | None = None, order: int | None = None,
                    massless: bool = False) -> StrutAssembly:
    """Assemble ``platform`` with its bars' mass and its joints' springs and dampers (module docstring).

    ``omega_max`` (1/s): the highest pulsation the p-elements must resolve (:func:`bubbles_for`);
    ``order``: a fixed number of bubbles per field instead; ``massless``: ignore every density and
    damper (the quasi-static model: statics, mechanisms, the platform modes that choose the
    discretisation).
    """
    space, terms, xis, constraints = _walk_chains(platform, omega_max, order, massless)
    q = _sum_terms(terms, space.size)
    P, p_labels, p_units, p_dof = _constraint_basis(platform, constraints, space)
    used = {c for _, drop in constraints for idx in drop for c in idx}
    internal = [c for c in range(6, space.size) if c not in used]
    labels = p_labels + [space.labels[c] for c in internal]
    units = p_units + [space.units[c] for c in internal]
    owner = [-1] * len(p_labels) + [space.owners[c] for c in internal]
    U = np.zeros((6, len(labels)))
    U[:, :p_dof] = np.eye(6) if P is None else P[:6, :p_dof]
    if P is not None:
        q = q.reduced(P)
    xi_maps = [_xi_map(xi, space.size, P) for xi in xis]
    mech = free_motions(q.Gz, U) if massless else None
    if massless:                       # the quasi-static model: statics and mechanisms, no dampers
        q.C = np.zeros_like(q.C)
    return _condensed(mech, platform, (labels, units, owner), p_dof, U, q, xi_maps)


@dataclass(frozen=True)
class StrutStructure:
    """The energy terms of a strut assembly and the maps of its condensation, for a parametric build
    (:mod:`vibmodel.system.parametric_struts`) that rescales each term by its tags.

    Attributes
    ----------
    terms : tuple of EnergyTerm
        In the redundant coordinates ``z`` (the body's mass first).
    kept : ndarray (nz, n)
        ``z`` of each kept coordinate (those of :class:`StrutAssembly`, platform first), the massless
        directions at rest.
    free : ndarray (nz, k)
        ``z`` of each massless direction (condensed statically).
    platform_dof : int
    """

    terms: tuple
    kept: np.ndarray
    free: np.ndarray
    platform_dof: int


def strut_structure(platform: PlatformLike, omega_max: float | None = None, order: int | None = None,
                    massless: bool = False) -> StrutStructure:
    """The terms and condensation maps :func:`assemble_struts` uses for the same arguments."""
    space, terms, _, constraints = _walk_chains(platform, omega_max, order, massless)
    q = _sum_terms(terms, space.size)
    P, _, _, p_dof = _constraint_basis(platform, constraints, space)
    if P is not None:
        q = q.reduced(P)
    B, Z = massive_split(q.M, p_dof)
    if P is None:
        return StrutStructure(tuple(terms), B, Z, p_dof)
    return StrutStructure(tuple(terms), P @ B, P @ Z, p_dof)


def _walk_chains(platform: PlatformLike, omega_max: float | None, order: int | None,
                 massless: bool) -> tuple[_Space, list, list, list]:
    """Every chain's coordinates and energy terms (the body's mass first), their joint-coordinate
    indices, and the rigid chains' constraints ``(chain index, {ξ indices: U})``."""
    space = _Space(6, list(DELTA_LABELS), list(DELTA_UNITS), [-1] * 6)
    terms: list = [EnergyTerm({(0, 1, 2, 3, 4, 5): np.eye(6)}, platform.body.mass_matrix(), "M", -1, np.eye(6))]
    constraints, xis = [], []
    for ci, ch in enumerate(platform.chains):
        space.owner = ci
        t, xi, cons = _chain_terms(ch, ci, space, omega_max, order, f"chains[{ci}]", massless)
        terms += t
        xis.append(xi)
        if cons is not None:
            constraints.append((ci, cons))
    return space, terms, xis, constraints


def _sum_terms(terms: list, nz: int) -> _Quadratics:
    """Every term's quadratic form scattered into the (nz, nz) matrices, with the base-motion inertia and
    the strain factor."""
    q = _Quadratics(np.zeros((nz, nz)), np.zeros((nz, nz)), np.zeros((nz, nz)), np.zeros((nz, 6)),
                    np.zeros((nz, 0)), {})
    factors = []
    for term in terms:
        cols, A = compact(term)
        X = {"K": q.K, "M": q.M, "C": q.C}[term.kind]
        X[np.ix_(cols, cols)] += A.T @ term.matrix @ A
        if term.kind == "M":
            Afull = np.zeros((A.shape[0], nz))
            Afull[:, cols] = A
            q.owners.setdefault(term.owner, []).append((Afull, term.matrix))
            q.Rb[cols] += A.T @ (term.matrix @ term.rigid)
        if term.factor is not None:
            g = np.zeros((nz, term.factor.shape[1]))
            g[cols] = A.T @ term.factor
            factors.append(g)
    if factors:
        q.Gz = np.hstack(factors)
    return q


def _constraint_basis(platform: PlatformLike, constraints: list,
                      space: _Space) -> tuple[np.ndarray | None, list, list, int]:
    """The null-space map ``z = P w`` of the rigid chains' constraints ``Δ = Σ U ξ`` (None: no constraint),
    the labels and units of the platform's coordinates (first in ``w``), and how many move the platform."""
    if not constraints:
        return None, list(DELTA_LABELS), list(DELTA_UNITS), 6
    cols = [0, 1, 2, 3, 4, 5] + [c for _, drop in constraints for idx in drop for c in idx]
    if len(constraints) == 1 and _single_rigid(constraints[0][1]):     # one rigid chain: its ξ themselves
        idx = cols[6:]
        N = np.vstack([np.hstack(list(constraints[0][1].values())), np.eye(len(idx))])
        labels, units, moving = [space.labels[c] for c in idx], [space.units[c] for c in idx], len(idx)
    else:
        N, moving = _moving_first(_null_space(platform, constraints, cols, space), platform.characteristic_length())
        if N.shape[1] == 0:
            names = ", ".join(platform.chains[ci].name for ci, _ in constraints)
            raise LockedError(f"the rigid chain(s) {names} leave the solid no admissible motion: it is locked")
        labels = [f"q{i + 1}" for i in range(moving)] + [f"idle{i + 1}" for i in range(N.shape[1] - moving)]
        units = ["1"] * N.shape[1]
    others = [c for c in range(space.size) if c not in set(cols)]
    P = np.zeros((space.size, N.shape[1] + len(others)))
    P[np.ix_(cols, range(N.shape[1]))] = N
    P[others, N.shape[1] + np.arange(len(others))] = 1.0
    return P, labels, units, moving


def _null_space(platform: PlatformLike, constraints: list, cols: list, space: _Space) -> np.ndarray:
    """Basis of ``{(Δ, ξ): Δ = Σ U ξ for every rigid chain}`` on the columns ``cols`` (by an SVD of the
    dimensionless rows: translations divided by the platform's length ℓ; rank tolerance 1e-9)."""
    rows = []
    where = {c: k for k, c in enumerate(cols)}
    for _, drop in constraints:
        row = np.zeros((6, len(cols)))
        row[:, :6] = np.eye(6)
        for idx, U in drop.items():
            row[:, [where[c] for c in idx]] -= U
        rows.append(row)
    ell = platform.characteristic_length()
    scale = np.array([1.0] * 3 + [1.0 / ell] * 3 + [1.0 / ell if space.units[c] == "m" else 1.0 for c in cols[6:]])
    rowscale = np.tile([1.0, 1.0, 1.0, 1.0 / ell, 1.0 / ell, 1.0 / ell], len(constraints))
    _, s, Vt = np.linalg.svd(np.vstack(rows) / scale[None, :] * rowscale[:, None])   # ẑ = z · scale
    r = int(np.sum(s > 1e-9 * max(1.0, s[0])))
    return (Vt[r:].T) * (1.0 / scale)[:, None]


def _moving_first(N: np.ndarray, ell: float) -> tuple[np.ndarray, int]:
    """``N`` rotated so that its first columns move the platform and the rest leave Δ at rest (a rigid
    chain's redundant joint motions), and how many move it."""
    if N.shape[1] == 0:
        return N, 0
    _, sd, Vt = np.linalg.svd(N[:6] * np.array([1.0, 1.0, 1.0, 1.0 / ell, 1.0 / ell, 1.0 / ell])[:, None])
    moving = int(np.sum(sd > 1e-9 * max(1.0, sd[0]))) if sd.size else 0
    N = N @ Vt.T
    N[:6, moving:] = 0.0                       # exactly at rest (rounding aside)
    return N, moving


def _single_rigid(drop: dict) -> bool:
    """One rigid chain whose released screws are independent (its ξ are then the coordinates); False for a
    chain that releases nothing (the null space then finds the platform locked, as without bar mass)."""
    if not drop:
        return False
    U = np.hstack(list(drop.values()))
    return U.shape[1] <= 6 and np.linalg.matrix_rank(U, tol=1e-9 * max(1.0, np.abs(U).max())) == U.shape[1]


def _xi_map(xi: dict, nz: int, P: np.ndarray | None) -> np.ndarray:
    idx = [c for k in sorted(xi) for c in xi[k]]
    S = np.zeros((len(idx), nz))
    S[np.arange(len(idx)), idx] = 1.0
    return S if P is None else S @ P


def _condensed(mechanism: np.ndarray | None, platform: PlatformLike, names: tuple, p_dof: int, U: np.ndarray,
               q: _Quadratics, xi_maps: list) -> StrutAssembly:
    """Static condensation of the massless directions ``Z`` (exact: they carry no inertia), ``q → B q + Z s(q)``."""
    labels, units, owner = names
    B, Z = massive_split(q.M, p_dof)
    kept_labels, kept_units = _kept_names(B, p_dof, labels, units)
    T, flex, factor = static_response(q, B, Z)
    sym = lambda A: 0.5 * (A + A.T)  # noqa: E731
    kinetic = tuple((("body" if o < 0 else platform.chains[o].name),
                     np.hstack([(A @ T).T @ sqrt_psd(X) for A, X in v])) for o, v in sorted(q.owners.items()))
    Kr = sym(factor @ factor.T)
    kept_owner = [owner[int(np.argmax(np.abs(B[:, k])))] for k in range(B.shape[1])]
    return StrutAssembly(tuple(kept_labels), tuple(kept_units), p_dof, U @ T, sym(T.T @ q.M @ T), Kr,
                         sym(T.T @ q.C @ T), T.T @ q.Rb, kinetic, tuple(S_xi @ T for S_xi in xi_maps),
                         tuple(sym(S_xi @ flex @ S_xi.T) for S_xi in xi_maps), factor,
                         internal_zeros(Kr, p_dof, kept_owner), mechanism)


def _kept_names(B: np.ndarray, p_dof: int, labels: list, units: list) -> tuple[list, list]:
    """Labels and units of the kept coordinates: their own when ``B`` selects coordinates, ``r<k>`` for
    combinations (massive directions of a mass-singular group)."""
    if np.all((B == 0.0) | (B == 1.0)):
        kept = [int(np.flatnonzero(B[:, k])[0]) for k in range(B.shape[1])]
        return [labels[i] for i in kept], [units[i] for i in kept]
    extra = B.shape[1] - p_dof
    return labels[:p_dof] + [f"r{k + 1}" for k in range(extra)], units[:p_dof] + ["1"] * extra


def platform_pulsation_max(assembly: StrutAssembly) -> float:
    """The highest eigenpulsation (1/s) of a quasi-static (massless-bar) assembly."""
    w = sla.eigh(assembly.stiffness, assembly.mass, eigvals_only=True)
    return float(math.sqrt(max(float(w[-1]), 0.0))) if w.size else 0.0
