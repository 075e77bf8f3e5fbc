r"""The hung solid: assembly of chains (eq. 15), rigid-chain motion space (eqs. 22–25), the model.

``Platform`` is the description (body + chains). ``Platform.model()`` returns a ``Model``: the
reduced, symmetric mass and stiffness matrices in the generalised coordinates, the map ``U_r`` from
those coordinates to the platform displacement ``Δ``, and the chain stiffnesses. Analyses
(modes, statics, state space) are functions of the ``Model`` only.
"""
from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace
from functools import cached_property

import numpy as np
from scipy.linalg import lapack

from ..errors import InputError, LockedError
from .body import Body, at_positive_origin
from .chain_factor import chain_factor_basis
from .chains import RANK_TOL, Chain, length_from_farthest, scaling, svd_full
from .conditioning import (
    Condition,
    chain_geometries,
    check_compliance,
    check_platform,
    require_finite,
    require_positive_mass,
)
from .modes import Modes, modes
from .screws import (
    DELTA_LABELS,
    DELTA_UNITS,
    ETA,
    IDENTITY6,
    WRENCH_LABELS,
    WRENCH_UNITS,
    Vector,
    screw_transform,
    screw_transform_inverse,
)
from .statics import StaticResult, static
from .strut_modes import strut_modes
from .struts import (
    StrutAssembly,
    assemble_struts,
    damped_joints,
    has_bar_mass,
    needs_strut_model,
    platform_pulsation_max,
)
from .verdict import Verdict, verdict

__all__ = ["Platform", "Model", "assemble", "translated", "intersect_motion_spaces", "DELTA_LABELS", "DELTA_UNITS",
           "WRENCH_LABELS", "WRENCH_UNITS"]

_FLOAT64 = np.dtype(np.float64)
#: read-only constants a model may hold (it never writes them; the identity ``U`` of an all-elastic model
#: is screws.IDENTITY6): the empty mechanism basis
_NO_MECHANISM = np.zeros((6, 0))
_NO_MECHANISM.setflags(write=False)
_ORIGIN = np.zeros(3)                   # the reference point of a model centred at O
_ORIGIN.setflags(write=False)


@dataclass(frozen=True)
class Platform:
    """A rigid solid hung from the base by kinematic chains.

    Attributes
    ----------
    body : Body
    chains : tuple of Chain
    name : str
    reading : str
        ``"consistent"``, ``"published"`` or ``"custom"`` — which reading of the paper built it
        (informational).
    strut_order : int or None
        Polynomial order of the bars with mass (beam p-elements); ``None``: chosen per bar so that
        every mode below five times the highest platform mode is converged to 1e-6.
    """

    body: Body
    chains: tuple
    name: str = "platform"
    reading: str = "custom"
    strut_order: int | None = None

    def characteristic_length(self) -> float:
        """Largest chain characteristic length, m (scales rotations against translations)."""
        return length_of_geometries([c.geometry() for c in self.chains])

    def rigid_chains(self) -> tuple:
        """The chains flagged rigid."""
        return tuple(c for c in self.chains if c.rigid)

    def elastic_chains(self) -> tuple:
        """The elastic chains."""
        return tuple(c for c in self.chains if not c.rigid)

    def model(self, strut_order: int | None = None) -> Model:
        """Assemble the :class:`Model` (eqs. 15, 22–25).

        Examples
        --------
        >>> import vibmodel
        >>> model = vibmodel.paper_platform(0.2).model()
        >>> model.dof, model.coordinates[:3]
        (6, ('theta_X', 'theta_Y', 'theta_Z'))
        >>> vibmodel.paper_platform(0.2, rigid_chain=1).model().dof      # one rigid chain: its joint motions
        4

        ``strut_order`` (bars with mass only): bubbles per field of every bar's beam p-element instead
        of the automatic choice (``Platform.strut_order``, else resolved up to 5× the highest
        platform mode).
        """
        if needs_strut_model(self.chains):
            return strut_model(self, strut_order if strut_order is not None else self.strut_order)
        return assemble(self)


@dataclass(frozen=True)
class Model:
    r"""Assembled linear model ``M_r q̈ + K_r q = U_rᵀ η F``, ``Δ = U_r q``.

    Attributes
    ----------
    platform : Platform
    coordinates : tuple of str
        Names of the generalised coordinates ``q`` (``theta_X … delta_Z`` when all chains are
        elastic; the rigid chain's joint coordinates with one rigid chain; ``q1 …`` with several).
    units : tuple of str
        SI units of ``coordinates``.
    U : ndarray (6, n)
        ``Δ = U q``: identity (all elastic) or the rigid-chain motion basis ``U_r`` (eq. 22).
    mass : ndarray (n, n)
        ``U_rᵀ ηM U_r`` (symmetric positive definite), kg, kg·m, kg·m².
    stiffness : ndarray (n, n)
        ``U_rᵀ ηK U_r`` with ``ηK = Σ_elastic ηK_chain`` (symmetric PSD), SI.
    eta_M, eta_K : ndarray (6, 6)
        Full symmetric screw matrices at O (``ηK`` of the elastic chains only).
    chain_columns : tuple of int or None
        Number of factor columns (wrenches carried) of each chain in platform order (``None`` for
        rigid chains); chain ``i``'s columns of ``chain_factor`` follow those of the chains before it.
    chain_factor : ndarray (6, r)
        ``[G_1 G_2 …]``: the elastic chains' stiffness factors side by side, about ``reference_point``.
    chain_stiffness : tuple of ndarray (property)
        ``ηK_chain = G_i G_iᵀ`` at O of each chain in platform order (``None`` for rigid chains),
        formed from ``chain_factor`` when first asked for (a model that never needs them does not
        keep 36 numbers per chain).
    mechanism : ndarray (6, k)
        Basis (in Δ) of the zero-stiffness motions left free by all chains together.
    stiffness_factor : ndarray (n, r)
        ``G_r = U_rᵀ [G_1 G_2 …]`` with ``stiffness = G_r G_rᵀ`` (the chains' factors side by side).
    reference_point : ndarray (3,)
        The point about which the model was assembled (the centre of mass), m.
    ref_mass, ref_factor, ref_to_coordinates : ndarray
        The same model in well-conditioned coordinates ``q̃`` (``q = ref_to_coordinates q̃``):
        mass and stiffness factor assembled about the centre of mass, so that analyses keep their
        digits however far the platform is from O. All elastic: ``q̃ = Δ`` at the centre of mass.
    condition : Condition or None
        The assembly's conditioning figures (geometry scale, gyration and inertia ratios, mass
        condition, each chain's compliance ratio; see :mod:`vibmodel.mechanics.conditioning`).
    struts : StrutAssembly or None
        Set when bars have mass or joints have springs or dampers (:mod:`vibmodel.mechanics.struts`):
        the joint dampers, the base-motion inertia, who carries the kinetic energy, the joint
        recovery; ``None`` for the paper's idealisation.
    quasi_static : Model or None
        With ``struts``: the same platform with massless bars (statics, mechanisms).
    """

    platform: Platform
    coordinates: tuple
    units: tuple
    U: np.ndarray
    mass: np.ndarray
    stiffness: np.ndarray
    eta_M: np.ndarray
    eta_K: np.ndarray
    chain_columns: tuple
    chain_factor: np.ndarray
    mechanism: np.ndarray
    stiffness_factor: np.ndarray
    reference_point: np.ndarray
    ref_mass: np.ndarray
    ref_factor: np.ndarray
    ref_to_coordinates: np.ndarray
    condition: Condition | None = None
    struts: StrutAssembly | None = None
    quasi_static: Model | None = None

    @property
    def dof(self) -> int:
        """Number of generalised coordinates."""
        return len(self.coordinates)

    @cached_property
    def chain_stiffness(self) -> tuple:
        """``ηK_chain`` at O of each chain in platform order, N/m, N, N·m/rad (``None`` for rigid
        chains): ``G_i G_iᵀ`` carried from the reference point ``c`` with ``T(I, c)⁻ᵀ`` (eq. 9)."""
        c = self.reference_point
        wrench_to_O = None if not c.any() else screw_transform_inverse(np.eye(3), c).T
        out = _chain_stiffnesses(self.chain_columns, np.ascontiguousarray(self.chain_factor.T), wrench_to_O)
        for K in out:
            if K is not None:
                K.setflags(write=False)
        return out

    @property
    def situation(self) -> str:
        """``"all elastic"``, ``"rigid chain <name>"`` or ``"rigid chains <names>"``."""
        rig = [c.name for c in self.platform.rigid_chains()]
        if not rig:
            return "all elastic"
        return ("rigid chain " if len(rig) == 1 else "rigid chains ") + ", ".join(rig)

    @property
    def mechanism_dof(self) -> int:
        """Number of independent zero-stiffness motions."""
        return self.mechanism.shape[1]

    def generalized_load(self, wrench: Vector) -> np.ndarray:
        """``U_rᵀ η F`` for a wrench ``F = [F; M]`` at O (N, N·m) — eqs. (23), (25)."""
        return self.U.T @ (ETA @ np.asarray(wrench, dtype=float))

    def modes(self, **kwargs: float) -> Modes:
        """Eigenpulsations and mode shapes (eqs. 17–19); see :func:`vibmodel.mechanics.modes.modes`.

        Examples
        --------
        The paper's case (i) in the published reading (Section 6, 1/s, descending) and its decoupled
        coordinate groups:

        >>> import vibmodel
        >>> modes = vibmodel.paper_platform(0.2, reading="published").model().modes()
        >>> [round(float(p), 2) for p in modes.eigenpulsations]
        [30.27, 25.36, 25.36, 10.51, 8.87, 8.87]
        >>> modes.blocks
        (('theta_X', 'delta_Y'), ('theta_Y', 'delta_X'), ('theta_Z',), ('delta_Z',))
        """
        if not kwargs:
            return self._modes
        return modes(self, **kwargs) if self.struts is None else strut_modes(self, **kwargs)

    @cached_property
    def _modes(self) -> Modes:
        """The default :meth:`modes`, computed once (its arrays read-only: a model's results cannot change
        behind its back), shared by the verdict and every analysis."""
        md = modes(self) if self.struts is None else strut_modes(self)
        for a in (md.eigenpulsations, md.shapes, md.shapes_delta):
            a.setflags(write=False)
        return md

    @cached_property
    def verdict(self) -> Verdict:
        """The one conditioning verdict every command consults before analysing the model (see
        :mod:`vibmodel.mechanics.verdict`): whether statics, responses, reports and FMUs can all trust it,
        else the field to blame. ``model.verdict.require()`` raises the refusal."""
        return verdict(self)

    def static(self, wrench: Vector) -> StaticResult:
        """Static response to a wrench ``[FX FY FZ MX MY MZ]`` at O (N, N·m; eqs. 20–22); see
        :func:`vibmodel.mechanics.statics.static`.

        Examples
        --------
        10 N downwards at O: the solid sinks, the three chains share the load equally.

        >>> import vibmodel
        >>> result = vibmodel.paper_platform(0.2).model().static([0.0, 0.0, -10.0, 0.0, 0.0, 0.0])
        >>> bool(result.delta[5] < 0)
        True
        >>> [round(float(w[2]), 6) for w in result.chain_wrenches.values()]
        [-3.333333, -3.333333, -3.333333]
        """
        return static(self if self.quasi_static is None else self.quasi_static, wrench)

    def dynamic_matrix(self) -> np.ndarray:
        """Coefficient matrix ``M_r⁻¹ K_r`` of ``q̈ + M_r⁻¹ K_r q = …`` (Appendix C), by a solve."""
        return np.linalg.solve(self.mass, self.stiffness)


def intersect_motion_spaces(chains: Sequence[Chain], length: float) -> np.ndarray:
    """Orthonormal (scaled) basis, returned in Δ, of ``∩ span U_i`` over ``chains``.

    ``Δ ∈ span U_i`` ⇔ ``(D_i N_i)ᵀ Δ = 0`` with each chain's own scaled constraint basis; in the
    platform's scaled coordinates ``Δ̂ = D Δ`` these rows are ``(D_i N_i)ᵀ D⁻¹`` (all O(1)).
    """
    D = scaling(length)
    rows = []
    for c in chains:
        B = c.carried_wrench_basis()
        if B.shape[1]:
            rows.append(B.T / D[None, :])
    if not rows:
        return np.eye(6)
    A = rows[0] if len(rows) == 1 else np.concatenate(rows)
    if A.shape[0] > A.shape[1]:      # many chains: R of A = QR has A's right singular vectors, in O(rows) memory
        A = np.asarray(np.linalg.qr(A, mode="r"))
    if A.shape[0] == 6:              # full rank (the usual case) needs the singular values only
        s = lapack.dgesdd(A.T, compute_uv=0)[1]
        if s[5] > RANK_TOL * max(1.0, s[0]):
            return np.zeros((6, 0))
    Vt, s = svd_full(A.T)                                 # right singular vectors of A: left ones of Aᵀ
    Vt = Vt.T
    r = int(np.sum(s > RANK_TOL * max(1.0, s[0])))
    basis = Vt[r:].T
    return basis / D[:, None]


def length_of_geometries(geometries: Sequence[tuple]) -> float:
    """:meth:`Platform.characteristic_length` (m) from its chains' geometry passes
    (:meth:`~vibmodel.mechanics.chains.Chain.geometry`): the largest chain length, at least 1e-3 m."""
    return max([length_from_farthest(g[0]) for g in geometries] + [1e-3])


def _factored(chains: Sequence[Chain], geometries: Sequence[tuple] | None = None) -> tuple[tuple, tuple, list, tuple]:
    """``(factored, ratios, columns, sizes)``: :func:`~vibmodel.mechanics.chain_factor.chain_factor_basis`
    of every elastic chain (None for rigid ones), their compliance ratios, all their factor columns in
    platform order, and each chain's number of columns (None for rigid chains; 0 for an elastic chain
    that got none) — one pass (``geometries``: the chains' geometry passes, when the caller has them)."""
    factored: list = []
    ratios: list = []
    columns: list = []
    sizes: list = []
    for i, ch in enumerate(chains):
        if ch.rigid:
            factored.append(None)
            ratios.append(None)
            sizes.append(None)
        else:
            f = chain_factor_basis(ch, None if geometries is None else geometries[i])
            factored.append(f)
            ratios.append(f.ratio)
            columns += f.columns
            sizes.append(len(f.columns))
    return tuple(factored), tuple(ratios), columns, tuple(sizes)


def _chain_stiffnesses(sizes: Sequence, Gt: np.ndarray, wrench_to_O: np.ndarray | None) -> tuple:
    """``ηK_chain = G Gᵀ`` at O of every chain (None for rigid ones, whose ``sizes`` entry is None)
    from the stacked factor columns ``Gt`` (``G_cᵀ``, ``sizes[i]`` rows per chain), one batched
    product when every chain carries the same number of wrenches."""
    first = sizes[0]
    if wrench_to_O is None and first and None not in sizes and len(set(sizes)) == 1:
        Gs = Gt.reshape(len(sizes), first, 6)
        K = np.matmul(Gs.transpose(0, 2, 1), Gs)
        return tuple([K[i] for i in range(len(sizes))])   # indexing makes the views faster than iterating
    out: list = []
    at = 0
    for size in sizes:
        if size is None:
            out.append(None)
            continue
        g = Gt[at:at + size].T
        at += size
        if wrench_to_O is not None:
            g = wrench_to_O @ g
        out.append(g @ g.T)
    return tuple(out)


#: the full-rank certificate of :func:`full_rank_certain` asks σ_min ≥ this · max(1, σ_max): a thousand
#: times RANK_TOL, far beyond the rounding of the LU and of the SVD it replaces (~1e-13 σ_max)
FULL_RANK_MARGIN = 1e-6


def full_rank_certain(rows: list, f2: float) -> bool:
    r"""True when the 6×6 matrix ``A`` of the six ``rows`` (6-tuples; ``f2 = ‖A‖_F²``) certainly has
    ``σ_min(A) ≥`` :data:`FULL_RANK_MARGIN` · ``max(1, σ_max(A))`` — so that the SVD rank test
    ``s_6 > RANK_TOL · max(1, s_1)`` certainly passes — from one LU factorisation (LAPACK ``dgetrf``,
    partial pivoting), without an SVD.

    ``|det A| = Π σ_i ≤ σ_min σ_max⁵`` and ``σ_max ≤ ‖A‖_F``, so ``σ_min ≥ |det A| / ‖A‖_F⁵``; the
    computed ``|Π u_ii|`` is the determinant of ``A + E`` with ``‖E‖ ≲ 6·32·γ₆‖A‖_F ≈ 1e-12 ‖A‖_F``
    (growth factor ≤ 2⁵ at this size), far inside the margin. False means "not certain", never
    "rank deficient": the caller then decides by the SVD, as before.
    """
    lu, _, info = lapack.dgetrf(rows)
    if info != 0:                                  # an exactly zero pivot: leave it to the SVD
        return False
    u0, u1, u2, u3, u4, u5 = lu.diagonal().tolist()
    det = abs(u0 * u1 * u2 * u3 * u4 * u5)
    norm = math.sqrt(f2)
    return det >= FULL_RANK_MARGIN * max(1.0, norm) * f2 * f2 * norm


def _mechanism(chains: Sequence[Chain], factored: Sequence, length: float) -> np.ndarray:
    """:func:`intersect_motion_spaces` of all ``chains``, deciding the usual full rank (no mechanism)
    from the closed-form carried-wrench bases the chain factors used (``factored[i].basis``) where they
    exist — by :func:`full_rank_certain` when they are six wrenches, else by the singular values; a
    rank-deficient (or uncertain) stack is decided again by :func:`intersect_motion_spaces` itself."""
    square, f2 = [], 0.0              # the rows below up to rounding, (D_c N)ᵀ D⁻¹: moments × ℓ; and ‖·‖_F²
    for f in factored:
        if f is None or f.basis is None:     # a rigid chain, or a basis from the SVD: the general route
            break
        for b0, b1, b2, b3, b4, b5 in f.basis:
            b3, b4, b5 = b3 * length, b4 * length, b5 * length
            f2 += b0 * b0 + b1 * b1 + b2 * b2 + b3 * b3 + b4 * b4 + b5 * b5
            square.append((b0, b1, b2, b3, b4, b5))
    else:
        if len(square) == 6 and full_rank_certain(square, f2):
            return _NO_MECHANISM
    inv = 1.0 / length
    rows: list = []
    for ch, f in zip(chains, factored, strict=True):
        B = None if f is None else f.basis
        if B is None:
            rows += (ch.carried_wrench_basis().T * scaling(inv)[None, :]).tolist()    # (D_c N)ᵀ D⁻¹, D⁻¹ = diag(1, ℓ)
        else:
            rows += [(b0, b1, b2, b3 / inv, b4 / inv, b5 / inv) for b0, b1, b2, b3, b4, b5 in B]
    if len(rows) >= 6:
        s = lapack.dgesdd(np.array(rows).T, compute_uv=0)[1]
        if s[5] > RANK_TOL * max(1.0, s[0]):
            return np.zeros((6, 0))
    return intersect_motion_spaces(chains, length)


def _rigid_coordinates(platform: Platform, length: float) -> tuple[np.ndarray, tuple[str, ...], tuple[str, ...]]:
    rigid = platform.rigid_chains()
    if not rigid:
        return np.eye(6), DELTA_LABELS, DELTA_UNITS
    if len(rigid) == 1 and rigid[0].redundancy() == 0:
        c = rigid[0]
        U = c.joint_screws()
        labels, units = tuple(c.coordinate_labels()), tuple(c.coordinate_units())
    else:
        U = intersect_motion_spaces(rigid, length)
        labels = tuple(f"q{i + 1}" for i in range(U.shape[1]))
        units = tuple("1" for _ in labels)
    if U.shape[1] == 0:
        names = ", ".join(c.name for c in rigid)
        raise LockedError(f"the rigid chain(s) {names} leave the solid no admissible motion: it is locked")
    return U, labels, units


def translated(platform: Platform, shift: Vector) -> Platform:
    """The same platform with every point moved by ``shift`` (m): bars, joints, centre of mass."""
    t = tuple(float(v) for v in np.asarray(shift, dtype=float).reshape(3))
    chains = tuple(c.translated(t) for c in platform.chains)
    centre = platform.body.centre
    body = replace(platform.body, centre=tuple(float(centre[k]) + t[k] for k in range(3)))
    return replace(platform, chains=chains, body=body)


def _about_centre(platform: Platform, at_centre: bool) -> tuple[Platform, np.ndarray, tuple | None, float,
                                                               tuple[float, tuple, float, float]]:
    """``(local, c, geometries, length, figures)``: the platform checked by
    :func:`~vibmodel.mechanics.conditioning.check_platform` (``figures``: its geometry scale, gyration
    ratios, inertia ratio and mass condition), its centre of mass ``c`` (m), the platform moved so that
    ``c`` is at O (itself when ``at_centre``), the moved chains' geometry passes and characteristic
    length (m). Raises the checks' :class:`~vibmodel.errors.InputError` naming the field."""
    centre = platform.body.centre
    geometries = chain_geometries(platform) if at_centre else None     # one pass per chain, handed on
    scale, gyration, inertia_ratio, mass_condition, length = check_platform(platform, geometries)
    figures = (scale, gyration, inertia_ratio, mass_condition)
    if at_centre:   # the read-only origin when the centre is (+0, +0, +0) to the bit (else the same values)
        c = _ORIGIN if at_positive_origin(centre) else np.array(centre, dtype=float)
        return platform, c, geometries, length, figures
    c = np.array(centre, dtype=float)
    local = translated(platform, -c)
    geometries = tuple([ch.geometry() for ch in local.chains])
    return local, c, geometries, length_of_geometries(geometries), figures


def _rigid_reduction(U_c: np.ndarray, M_c: np.ndarray, G_c: np.ndarray, T: np.ndarray | None) -> tuple:
    """``(U, M_r, G_r, K_r)`` with rigid chains: ``Δ_O = U q`` (``U = T U_c``), ``M_r = U_cᵀ M_c U_c``
    (symmetrised), ``G_r = U_cᵀ G_c``, ``K_r = G_r G_rᵀ`` — the reduced matrices about the centre."""
    Mr = U_c.T @ M_c @ U_c
    Gr = U_c.T @ G_c
    return (U_c if T is None else T @ U_c), 0.5 * (Mr + Mr.T), Gr, Gr @ Gr.T


def assemble(platform: Platform) -> Model:
    """Build the :class:`Model` of ``platform`` (eqs. 15, 22–25).

    Everything is assembled about the centre of mass ``c`` (where ``ηM`` is block-diagonal and the
    lever arms are those of the platform itself), then carried to O with the screw transform
    ``T = T(I, c)``: ``Δ_O = T Δ_c``, ``ηK_O = T⁻ᵀ ηK_c T⁻¹``. Results therefore do not depend on
    where the file puts O. With the centre at O (the usual case) ``T = I`` and the transforms are
    skipped, so the matrices are exactly those assembled about the centre.

    Raises
    ------
    LockedError
        If the rigid chains leave no admissible motion.
    """
    at_centre = not any(platform.body.centre)
    local, c, geometries, length, figures = _about_centre(platform, at_centre)
    M_c = local.body.mass_matrix()
    # each chain factored about its own first point (chain_factor.chain_factor_basis), then carried to c
    factored, ratios, columns, columns_of = _factored(local.chains, geometries)
    if 0 in columns_of:     # a chain with a factor has its compliance ratio within the limit: nothing to refuse
        check_compliance(platform, ratios)
    G_c = (np.array(columns) if columns else np.zeros((0, 6))).T.copy()    # all chains' columns, one array
    rigid = None in factored                              # a rigid chain has no factor (_factored)
    U_c, labels, units = _rigid_coordinates(local, length) if rigid else (None, DELTA_LABELS, DELTA_UNITS)
    mechanism = _mechanism(local.chains, factored, length)
    if at_centre:
        T, eta_M, G_O = None, M_c, G_c
    else:
        T, Tinv = screw_transform(np.eye(3), c), screw_transform_inverse(np.eye(3), c)
        eta_M, G_O = Tinv.T @ M_c @ Tinv, Tinv.T @ G_c    # w_O = T⁻ᵀ w_c
        mechanism = T @ mechanism
    if not (at_centre and _symmetric3(local.body.inertia)):   # else ηM = M_c is symmetric to the bit already
        eta_M = 0.5 * (eta_M + eta_M.T)
    eta_K = G_O @ G_O.T
    if rigid:
        U, Mr, Gr, Kr = _rigid_reduction(np.array(U_c, dtype=float), M_c, G_c, T)
        ref_mass, Q = Mr, np.eye(Mr.shape[0])
    else:               # q = Δ at O (one read-only identity); q̃ = Δ at c
        U, Mr, Gr, Kr = IDENTITY6, eta_M, G_O, eta_K
        ref_mass, Q = (eta_M, U) if T is None else (0.5 * (M_c + M_c.T), T)
    ref_factor = Gr if rigid else G_c
    U, Mr, Kr, eta_M, eta_K, mechanism, Gr, c, ref_mass, ref_factor, Q, G_c = map(
        _frozen, (U, Mr, Kr, eta_M, eta_K, mechanism, Gr, c, ref_mass, ref_factor, Q, G_c))
    # Kr = Gr Grᵀ in floats: a NaN or infinite entry of Gr makes a diagonal entry Σ g² of Kr non-finite,
    # so Kr's check covers Gr (same error, same message)
    require_finite("chains", "the assembled mass and stiffness matrices", Mr, Kr, ref_mass, ref_factor, U, Q)
    condition = Condition(*figures, ratios)
    return Model(platform, labels, units, U, Mr, Kr, eta_M, eta_K, columns_of, G_c, mechanism, Gr, c,
                 ref_mass, ref_factor, Q, condition)


def _symmetric3(J: Sequence) -> bool:
    """The 3×3 nested sequence ``J`` is exactly symmetric."""
    return bool(J[0][1] == J[1][0] and J[0][2] == J[2][0] and J[1][2] == J[2][1])


def _frozen(a: np.ndarray) -> np.ndarray:
    """A read-only float array (a Model's arrays cannot be changed behind its back): ``a`` itself when
    the assembly made it and nothing else holds it writable, else a copy."""
    flags = a.flags                                       # one flags object (each access makes one)
    if a.dtype is _FLOAT64 or a.dtype == np.float64:
        if flags.owndata and flags.writeable:
            a.setflags(write=False)
            return a
        if not flags.writeable and a.base is None:
            return a                                      # frozen already (an array shared by two fields)
    out = np.array(a, dtype=float)
    out.setflags(write=False)
    return out


#: the band the p-elements resolve by default, in multiples of the highest platform pulsation
STRUT_BAND = 5.0


def strut_model(platform: Platform, order: int | None = None) -> Model:
    """The :class:`Model` of a platform whose bars have mass or whose joints have springs or dampers.

    The quasi-static model (massless bars) comes first: it gives the statics, the mechanisms and the
    highest platform pulsation ``p_max``; the bars' p-elements then resolve every wave up to
    ``STRUT_BAND · p_max`` unless ``order`` fixes their bubbles per field.
    """
    condition = Condition(*check_platform(platform)[:4], ())
    quasi = replace(_strut_arrays(platform, assemble_struts(platform, massless=True), None), condition=condition)
    dampers = damped_joints(platform.chains)
    if not has_bar_mass(platform.chains):
        if not dampers:
            return quasi
        band = None                # massless bars: only the dampers differ from the quasi-static model
    else:
        assert quasi.struts is not None
        band = STRUT_BAND * platform_pulsation_max(quasi.struts) if order is None else None
    try:
        model = _strut_arrays(platform, assemble_struts(platform, omega_max=band, order=order), quasi)
    except InputError as exc:
        if exc.path != "damping" or not dampers:
            raise
        raise InputError(f"{dampers[0]}.damping", exc.message) from None
    return replace(model, condition=condition)



def _strut_arrays(platform: Platform, a: StrutAssembly, quasi: Model | None) -> Model:
    """A :class:`Model` from a :class:`~vibmodel.mechanics.struts.StrutAssembly` (its arrays read-only)."""
    if quasi is None:             # the quasi-static model: the chains' factors and the mechanisms are its own
        factors = _chain_factors(platform)
        cols = [f for f in factors if f is not None]
        chain_factor = np.hstack(cols) if cols else np.zeros((6, 0))
        columns = tuple(None if f is None else f.shape[1] for f in factors)
        eta_K = chain_factor @ chain_factor.T
        mech = a.mechanism if a.mechanism is not None else np.zeros((6, 0))
    else:                         # the model with bar mass: the same statics, taken from the quasi-static one
        chain_factor, columns, eta_K, mech = quasi.chain_factor, quasi.chain_columns, quasi.eta_K, quasi.mechanism
    arrays = [_frozen(x) for x in (a.U, a.mass, a.stiffness, platform.body.mass_matrix(), eta_K, chain_factor, mech,
                                   a.factor, np.zeros(3), np.eye(a.mass.shape[0]))]
    U, M, K, eta_M, eta_K, chain_factor, mech, G, c, Q = arrays
    require_finite("chains", "the assembled mass and stiffness matrices", M, K)
    require_positive_mass(platform.chains, a.coordinates, M)
    return Model(platform, a.coordinates, a.units, U, M, K, eta_M, eta_K, columns, chain_factor, mech, G, c, M, G, Q,
                 None, a, quasi)



def _chain_factors(platform: Platform) -> list:
    """Each elastic chain's stiffness factor at O, ``ηK_chain = G Gᵀ`` (6, r), from its own quasi-static
    assembly (bars massless, springs in; the exact strain factor, condensed); None for a chain without
    an elastic bar (a kinematic constraint, as a rigid chain)."""
    out: list = []
    for ch in platform.chains:
        if ch.rigid or all(b.rigid for b in ch.bars):
            out.append(None)
            continue
        out.append(assemble_struts(replace(platform, chains=(ch,)), massless=True).factor)
    return out
