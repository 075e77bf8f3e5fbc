r"""The model build as a CasADi function of chosen platform parameters (the parametric FMU, issue 10).

:func:`parametric_model` splits the model build of ``Platform.model()`` + ``statespace`` into

* a *structural* part computed here once, in floats, for the platform's geometry: each elastic
  chain's scaled constraint basis ``B = D N`` (about the chain's first point, as
  :func:`vibmodel.mechanics.chain_factor.chain_factor_basis` does for far chains), the screw columns of its
  bars, the rigid-chain motion basis ``U`` of the nominal :class:`~vibmodel.mechanics.platform.Model`,
  the joint screws' pseudo-inverse (eq. 24), the load matrix ``Uᵀ η B_w`` and the point-output rows;
* a *numeric* part written with the same formula functions the numeric model uses
  (:func:`~vibmodel.mechanics.bars.compliance_coefficients`, :func:`~vibmodel.mechanics.bars.circle_properties`,
  :func:`~vibmodel.mechanics.bars.tube_properties`, :func:`~vibmodel.mechanics.body.mass_matrix_entries`)
  and evaluated on CasADi ``SX`` symbols: the chain compliance ``C = Σ T c Tᵀ`` (eqs. 9–10), the
  reduced compliance ``Bᵀ C B = Σ (TᵀB)ᵀ c (TᵀB)`` (each bar's carried wrenches projected on its own
  axes in floats first) and its Cholesky factor ``L Lᵀ`` unrolled (so ``F = Uᵀ [T⁻ᵀ B L⁻ᵀ …]``,
  ``K = F Fᵀ``, eq. 12), the mass matrix ``M = Uᵀ ηM U`` and the output rows.

The result is the function ``p → (M, F, G, Cq, Cv, Ca, zeta, alpha, beta, checks)`` of the
parametric-FMU contract: ``M q̈ + C_d q̇ + F Fᵀ q = G u`` and ``y = Cq q + Cv q̇ + Ca q̈``; the
eigen-decomposition (modal damping, ``omega``) is the FMU runtime's. The whole build is assembled at
O (the numeric model assembles about the centre of mass and carries the result to O; both give the
same matrices to rounding, which the tests check).

Parameter paths (named as the sweep API names them, :mod:`vibmodel.analysis.sweep.paths`):
``body.mass`` (kg), ``body.inertia`` (3×3, kg·m²; ``body.inertia[k]`` a diagonal entry, ``[*]`` all
three linked), ``body.centre`` (3, m; ``body.centre[k]``), ``chains[i].bars[j].section.circle`` (m),
``….section.tube`` (outer, inner diameter, m), ``….section.A`` (m²), ``….section.Ix|Iy|Iz`` (m⁴),
``….stiffness_length`` (m), ``materials.<name>.E|G``, ``chains[i].material.E|G``,
``chains[i].bars[j].material.E|G`` (Pa), ``damping.zeta`` (1), ``damping.alpha`` (1/s),
``damping.beta`` (s); ``*`` for ``i``/``j`` links every addressed field to one parameter.
"""
from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..config import path_indices
from ..errors import InputError
from ..mechanics.bars import (
    COMPLIANCE_ENTRIES,
    COMPLIANCE_SIGNS,
    Bar,
    circle_properties,
    compliance_coefficients,
    tube_properties,
)
from ..mechanics.body import mass_matrix_entries
from ..mechanics.chains import RANK_TOL, Chain, scaling, signal_name
from ..mechanics.platform import Model, Platform
from ..mechanics.screws import DELTA_LABELS, ETA, WRENCH_LABELS, screw_transform, screw_transform_inverse, skew
from .damping import parse_damping
from .state_space import OUTPUT_GROUPS, PointLoad, PointOutput, input_matrix

#: the contract's output names, in order
OUTPUT_NAMES = ("M", "F", "G", "Cq", "Cv", "Ca", "zeta", "alpha", "beta", "checks")

_BAR = re.compile(r"^chains\[(\d+|\*)\]\.bars\[(\d+|\*)\]\.(section\.(?:circle|tube|A|Ix|Iy|Iz)|stiffness_length"
                  r"|material\.(?:E|G))$")
_CHAIN_MATERIAL = re.compile(r"^chains\[(\d+|\*)\]\.material\.(E|G)$")
_MATERIAL = re.compile(r"^materials\.([^.\[\]]+)\.(E|G)$")
_INERTIA = re.compile(r"^body\.inertia(?:\[([0-2]|\*)\])?$")
_CENTRE = re.compile(r"^body\.centre(?:\[([0-2])\])?$")
_STRUCTURAL = re.compile(r"^(chains\[(\d+|\*)\]\.(rigid|joints.*|bars\[(\d+|\*)\]\.(from|to|rigid)|name)"
                         r"|geometry\..*|body\.name|name)$")

KNOWN = ("body.mass", "body.inertia", "body.inertia[k]", "body.centre", "body.centre[k]",
         "chains[i].bars[j].section.circle|tube|A|Ix|Iy|Iz", "chains[i].bars[j].stiffness_length",
         "chains[i].bars[j].material.E|G", "chains[i].material.E|G", "materials.<name>.E|G",
         "damping.zeta", "damping.alpha", "damping.beta")


@dataclass(frozen=True)
class ParameterInfo:
    """One tunable parameter of a parametric model (mirrors ``fmu.Parameter``; vibmodel.system
    does not import fmu).

    Attributes
    ----------
    name : str
        The path, e.g. ``"body.mass"``; the FMI variable's name root.
    shape : tuple of int
        ``()`` scalar, ``(2,)``, ``(3,)`` or ``(3, 3)``.
    start : tuple of float
        The platform's values, row-major.
    unit : str
        FMI unit name (``"kg"``, ``"kg.m2"``, ``"m"``, ``"m2"``, ``"m4"``, ``"Pa"``, ``"1"``, ``"1/s"``, ``"s"``).
    description : str
    rule : str
        ``"positive"``, ``"nonnegative"`` or ``"finite"`` (each scalar is always also finite).
    """

    name: str
    shape: tuple[int, ...]
    start: tuple[float, ...]
    unit: str
    description: str
    rule: str = "positive"

    @property
    def size(self) -> int:
        """Number of scalars."""
        return int(np.prod(self.shape)) if self.shape else 1


@dataclass(frozen=True)
class ParametricBuild:
    """What :func:`parametric_model` returns: the CasADi function and its metadata.

    Attributes
    ----------
    function : casadi.Function
        Input ``p`` (all parameters flattened in order), outputs :data:`OUTPUT_NAMES`.
    parameters : tuple of ParameterInfo
    check_labels : tuple of str
        One message per entry of the output ``checks`` (each must be > 0).
    coordinates : tuple of str
        The generalised coordinates ``q`` (those of the nominal model).
    output_names : tuple of str
        The output signals, in the order of the rows of ``Cq``, ``Cv``, ``Ca``.
    """

    function: Any
    parameters: tuple[ParameterInfo, ...]
    check_labels: tuple[str, ...]
    coordinates: tuple[str, ...]
    output_names: tuple[str, ...]

    def start(self) -> np.ndarray:
        """The start values flattened as the function's input ``p``."""
        return np.array([v for p in self.parameters for v in p.start], dtype=float)

    def evaluate(self, p: Sequence[float] | None = None) -> dict[str, np.ndarray]:
        """The function's outputs at ``p`` (default: the start values) as numpy arrays."""
        x = self.start() if p is None else np.asarray(p, dtype=float)
        out = self.function(p=x)
        return {k: np.array(out[k], dtype=float) for k in OUTPUT_NAMES}


# ------------------------------------------------------------------ resolving parameter paths
@dataclass(frozen=True)
class _Param:
    """A resolved parameter: its metadata and the model fields it sets (keys, see :func:`_fields`)."""

    info: ParameterInfo
    kind: str                                   # scalar, circle, tube, mass, inertia, centre, damping
    targets: tuple = ()                         # field keys (one scalar parameter: all linked)


def _elastic_bar(platform: Platform, ci: int, bi: int, path: str) -> Bar:
    chain = platform.chains[ci]
    bar = chain.bars[bi]
    if chain.rigid or bar.rigid or bar.material is None or bar.section is None:
        raise InputError(path, f"chains[{ci}].bars[{bi}] is rigid (or in a rigid chain): it has no stiffness to tune")
    return bar


def _same(values: Sequence[float], path: str, what: str) -> float:
    """The one value of linked fields; refuse linking fields whose values differ."""
    v0 = float(values[0])
    if any(float(v) != v0 for v in values):
        raise InputError(path, f"links {what} with different values {sorted(set(map(float, values)))}: "
                               "a linked parameter needs one start value")
    return v0


_SECTION_UNITS = {"A": "m2", "Ix": "m4", "Iy": "m4", "Iz": "m4"}


def _bar_parameter(platform: Platform, path: str, pairs: Sequence[tuple[int, int]], what: str) -> _Param:
    """A parameter on bar fields: ``what`` is ``section.circle|tube|A|…``, ``stiffness_length`` or ``E``/``G``."""
    bars = [(ci, bi, _elastic_bar(platform, ci, bi, path)) for ci, bi in pairs]
    if not bars:
        raise InputError(path, "addresses no bar")
    if what in ("E", "G"):
        start = _same([getattr(b.material, what) for _, _, b in bars], path, f"moduli {what}")
        info = ParameterInfo(path, (), (start,), "Pa", f"{'Young' if what == 'E' else 'shear'} modulus {what}")
        return _Param(info, "scalar", tuple((ci, bi, what) for ci, bi, _ in bars))
    if what == "stiffness_length":
        start = _same([b.effective_length for _, _, b in bars], path, "stiffness lengths")
        info = ParameterInfo(path, (), (start,), "m", "stiffness length L of the bar(s)")
        return _Param(info, "scalar", tuple((ci, bi, "L") for ci, bi, _ in bars))
    kind = what.removeprefix("section.")
    if kind in ("circle", "tube"):
        shapes = [b.section.shape for _, _, b in bars if b.section is not None]
        for (ci, bi, _), s in zip(bars, shapes, strict=True):
            if s[0] != kind:
                raise InputError(path, f"chains[{ci}].bars[{bi}] has a {s[0]} section, not a {kind}: "
                                       "tune its own section fields")
        if kind == "circle":
            starts: tuple[float, ...] = (_same([s[1] for s in shapes], path, "diameters"),)
            info = ParameterInfo(path, (), starts, "m", "diameter of the solid circular section(s)")
        else:
            starts = (_same([s[1] for s in shapes], path, "outer diameters"),
                      _same([s[2] for s in shapes], path, "inner diameters"))
            info = ParameterInfo(path, (2,), starts, "m", "outer and inner diameters of the tube section(s)",
                                 rule="nonnegative")
        return _Param(info, kind, tuple((ci, bi, k) for ci, bi, _ in bars for k in ("A", "Ix", "Iy", "Iz")))
    start = _same([getattr(b.section, kind) for _, _, b in bars], path, f"section properties {kind}")
    info = ParameterInfo(path, (), (start,), _SECTION_UNITS[kind], f"section property {kind}")
    return _Param(info, "scalar", tuple((ci, bi, kind) for ci, bi, _ in bars))


def _body_parameter(platform: Platform, path: str) -> _Param | None:
    body = platform.body
    J = [[float(v) for v in row] for row in body.inertia]
    if path == "body.mass":
        return _Param(ParameterInfo(path, (), (float(body.mass),), "kg", "mass of the solid"), "mass", (("m",),))
    if m := _INERTIA.match(path):
        if m.group(1) is None:
            info = ParameterInfo(path, (3, 3), tuple(v for row in J for v in row), "kg.m2",
                                 "central inertia tensor of the solid (axes of OXYZ)", rule="finite")
            return _Param(info, "inertia", tuple(("J", i, j) for i in range(3) for j in range(3)))
        ks = (0, 1, 2) if m.group(1) == "*" else (int(m.group(1)),)
        start = _same([J[k][k] for k in ks], path, "moments of inertia")
        info = ParameterInfo(path, (), (start,), "kg.m2", "diagonal entr" + ("ies" if len(ks) > 1 else "y")
                             + " of the central inertia tensor")
        return _Param(info, "scalar", tuple(("J", k, k) for k in ks))
    if m := _CENTRE.match(path):
        c = [float(v) for v in body.centre]
        if m.group(1) is None:
            info = ParameterInfo(path, (3,), tuple(c), "m", "centre of mass of the solid in OXYZ", rule="finite")
            return _Param(info, "centre", tuple(("c", k) for k in range(3)))
        k = int(m.group(1))
        info = ParameterInfo(path, (), (c[k],), "m", f"coordinate {'XYZ'[k]} of the centre of mass", rule="finite")
        return _Param(info, "scalar", (("c", k),))
    return None


def _damping_parameter(path: str, damping: Any) -> _Param:
    d = parse_damping(damping)
    name = path.removeprefix("damping.")
    if name == "zeta":
        if d.kind == "rayleigh":
            raise InputError(path, "the damping is Rayleigh (alpha, beta): tune damping.alpha / damping.beta")
        z = d.zeta or (0.0,)
        start = _same(list(z), path, "modal damping ratios") if len(z) > 1 else float(z[0])
        info = ParameterInfo(path, (), (start,), "1", "modal damping ratio of every mode", rule="nonnegative")
    else:
        if d.kind == "modal" and any(d.zeta):
            raise InputError(path, "the damping is modal (zeta): tune damping.zeta")
        start = float(getattr(d, name))
        unit, what = ("1/s", "mass-proportional") if name == "alpha" else ("s", "stiffness-proportional")
        info = ParameterInfo(path, (), (start,), unit, f"Rayleigh {what} damping coefficient", rule="nonnegative")
    return _Param(info, "damping", ((name,),))


def resolve_parameter(platform: Platform, path: str, damping: Any = None) -> _Param:
    """Resolve one parameter path; raises :class:`InputError` naming it (unknown or structural)."""
    if not isinstance(path, str) or not path.strip():
        raise InputError("parameters", f"a parameter must be a non-empty path string, got {path!r}")
    p = path.strip()
    nch = len(platform.chains)
    if m := _BAR.match(p):
        pairs = [(ci, bi) for ci in path_indices(m.group(1), nch, "chain", p)
                 for bi in path_indices(m.group(2), len(platform.chains[ci].bars), "bar", p)]
        if m.group(1) == "*" or m.group(2) == "*":      # wildcards skip rigid bars and chains
            pairs = [(ci, bi) for ci, bi in pairs if not (platform.chains[ci].rigid or platform.chains[ci].bars[bi].rigid)]
        what = m.group(3).removeprefix("material.")
        return _bar_parameter(platform, p, pairs, what)
    if m := _CHAIN_MATERIAL.match(p):
        pairs = [(ci, bi) for ci in path_indices(m.group(1), nch, "chain", p) for bi, b in enumerate(platform.chains[ci].bars)
                 if not (b.rigid or platform.chains[ci].rigid)]
        return _bar_parameter(platform, p, pairs, m.group(2))
    if m := _MATERIAL.match(p):
        name = m.group(1)
        pairs = [(ci, bi) for ci, c in enumerate(platform.chains) for bi, b in enumerate(c.bars)
                 if b.material is not None and b.material.name == name and not (b.rigid or c.rigid)]
        if not pairs:
            names = sorted({b.material.name for c in platform.chains for b in c.bars if b.material is not None})
            raise InputError(p, f"no elastic bar uses material {name!r}; materials: {names}")
        return _bar_parameter(platform, p, pairs, m.group(2))
    if (body := _body_parameter(platform, p)) is not None:
        return body
    if p in ("damping.zeta", "damping.alpha", "damping.beta"):
        return _damping_parameter(p, damping)
    if _STRUCTURAL.match(p):
        raise InputError(p, "is a structural parameter (it changes the platform's geometry, joints or rigid "
                            "chains): it cannot be tuned inside an FMU; re-export for each value")
    raise InputError(p, f"unknown parameter path; expected one of {', '.join(KNOWN)}")


def resolve_parameters(platform: Platform, paths: Sequence[str], damping: Any = None) -> tuple[_Param, ...]:
    """Resolve every path; refuse duplicates and two parameters that set the same field."""
    params = tuple(resolve_parameter(platform, p, damping) for p in paths)
    owner: dict = {}
    for prm in params:
        for key in prm.targets:
            if key in owner:
                raise InputError(prm.info.name, f"sets a field that {owner[key]} also sets")
            owner[key] = prm.info.name
    return params                       # (a circle and an A of one bar overlap through the keys A, Ix, Iy, Iz)


# ------------------------------------------------------------------ the symbolic build
def _fields(params: Sequence[_Param], p: Any) -> tuple[dict, list, list]:
    """Field values (floats or SX) of every tunable key, and the checks with their labels."""
    vals: dict = {}
    checks: list = []
    labels: list = []
    k = 0
    for prm in params:
        x = [p[k + i] for i in range(prm.info.size)]
        k += prm.info.size
        name = prm.info.name
        if prm.kind == "circle":
            A, Ix, Iy, Iz = circle_properties(x[0])
            for ci, bi, f in prm.targets:
                vals[(ci, bi, f)] = {"A": A, "Ix": Ix, "Iy": Iy, "Iz": Iz}[f]
        elif prm.kind == "tube":
            A, Ix, Iy, Iz = tube_properties(x[0], x[1])
            for ci, bi, f in prm.targets:
                vals[(ci, bi, f)] = {"A": A, "Ix": Ix, "Iy": Iy, "Iz": Iz}[f]
            checks.append(x[0] - x[1])
            labels.append(f"{name}: the outer diameter must exceed the inner one")
        else:
            for j, key in enumerate(prm.targets):
                vals[key] = x[j] if len(x) == len(prm.targets) else x[0]
        if prm.kind == "inertia":
            c, lab = _inertia_checks(x)
            checks += c
            labels += [f"{name} {t}" for t in lab]
    return vals, checks, labels


def _inertia_checks(x: Sequence[Any]) -> tuple[list, list]:
    """Symmetry, positive definiteness (leading minors) and the triangle inequality of a 3×3 tensor
    (row-major entries ``x``), each as a quantity that must be > 0."""
    J = [[x[3 * i + j] for j in range(3)] for i in range(3)]
    big = abs(J[0][0]) + abs(J[1][1]) + abs(J[2][2])
    checks, labels = [], []
    for i, j in ((0, 1), (0, 2), (1, 2)):
        d = J[i][j] - J[j][i]
        checks.append(1e-15 * big + 1e-12 * abs(J[j][i]) - abs(d))
        labels.append(f"is not symmetric (entries [{i + 1},{j + 1}] and [{j + 1},{i + 1}] differ)")
    # scaled by the trace: the minors of J itself would underflow for tiny (or overflow for huge) moments
    S = [[0.5 * (J[i][j] + J[j][i]) / big for j in range(3)] for i in range(3)]
    checks += _leading_minors(S)
    labels += ["is not positive definite"] * 3
    h = 0.5 * (S[0][0] + S[1][1] + S[2][2]) * (1 + 1e-9)        # principal moments: J_max <= J_1 + J_2
    T = [[(h if i == j else 0.0) - S[i][j] for j in range(3)] for i in range(3)]
    checks += _leading_minors(T)
    labels += ["violates the triangle inequality of principal moments"] * 3
    return checks, labels


def _leading_minors(S: Sequence[Sequence[Any]]) -> list:
    """The three leading principal minors of a symmetric 3×3 matrix (all > 0 ⇔ positive definite)."""
    m2 = S[0][0] * S[1][1] - S[0][1] * S[1][0]
    m3 = (S[0][0] * (S[1][1] * S[2][2] - S[1][2] * S[2][1]) - S[0][1] * (S[1][0] * S[2][2] - S[1][2] * S[2][0])
          + S[0][2] * (S[1][0] * S[2][1] - S[1][1] * S[2][0]))
    return [S[0][0], m2, m3]


def _bar_value(vals: dict, ci: int, bi: int, bar: Bar) -> tuple:
    """``(E, G, A, Ix, Iy, Iz, L)`` of a bar: tunable fields from ``vals``, the others floats."""
    nominal = bar.stiffness_properties()
    return tuple(vals.get((ci, bi, f), v) for f, v in zip(("E", "G", "A", "Ix", "Iy", "Iz", "L"), nominal, strict=True))


def _sparse(ca: Any, X: np.ndarray) -> Any:
    """A float matrix as a sparse CasADi constant (structural zeros cost no instruction)."""
    return ca.sparsify(ca.DM(np.asarray(X, dtype=float)))


def _local_compliance(ca: Any, bar: Bar, ci: int, bi: int, vals: dict) -> Any:
    """Symmetric local compliance ``c = h η`` of an elastic bar (eq. 7), SX 6×6."""
    f = compliance_coefficients(*_bar_value(vals, ci, bi, bar))
    c = ca.SX(6, 6)
    for (i, j), fk, sk in zip(COMPLIANCE_ENTRIES, f, COMPLIANCE_SIGNS, strict=True):
        c[i, j] = fk * sk
        c[j, i] = fk * sk
    return c


def _chain_compliance(ca: Any, chain: Chain, ci: int, vals: dict, B: np.ndarray | None = None) -> Any:
    """Symmetric compliance ``C = Σ_b T_b c_b T_bᵀ`` (eqs. 9–10) of ``chain`` at its own origin, SX 6×6;
    with ``B`` (6 × r, floats) the reduced compliance ``Bᵀ C B = Σ_b (T_bᵀ B)ᵀ c_b (T_bᵀ B)`` (r × r).

    The reduced form projects each bar's carried wrenches on its own axes first (in floats, at export),
    so a leg that carries only its axial force sees its axial compliance alone, not the difference of
    bending terms ~10³ times larger (the numeric model's ``chain_factor.chain_factor_basis`` does the same)."""
    r = 6 if B is None else B.shape[1]
    C = ca.SX(r, r)
    for bi, bar in enumerate(chain.bars):
        if bar.rigid:
            continue
        T = np.array(bar.screw_columns()).T
        P = _sparse(ca, T if B is None else T.T @ B)
        c = _local_compliance(ca, bar, ci, bi, vals)
        C += ca.mtimes(ca.mtimes(P, c), P.T) if B is None else ca.mtimes(ca.mtimes(P.T, c), P)
    return 0.5 * (C + C.T)


def _cholesky(ca: Any, A: Any, n: int) -> tuple[Any, list]:
    """Unrolled lower Cholesky factor of the symmetric SX ``A`` (n×n) and its pivots (each must be > 0)."""
    L = ca.SX(n, n)
    pivots = []
    for j in range(n):
        d = A[j, j] - sum((L[j, k] * L[j, k] for k in range(j)), ca.SX(0))
        pivots.append(d)
        L[j, j] = ca.sqrt(d)
        for i in range(j + 1, n):
            L[i, j] = (A[i, j] - sum((L[i, k] * L[j, k] for k in range(j)), ca.SX(0))) / L[j, j]
    return L, pivots


def _forward(ca: Any, L: Any, Bt: Any, n: int) -> Any:
    """``L⁻¹ Bᵀ`` by forward substitution (L lower triangular SX, n×n)."""
    X = ca.SX(n, Bt.shape[1])
    for i in range(n):
        acc = Bt[i, :]
        for k in range(i):
            acc = acc - L[i, k] * X[k, :]
        X[i, :] = acc / L[i, i]
    return X


def _chain_factor(ca: Any, chain: Chain, ci: int, vals: dict) -> tuple[Any, Any, list, list]:
    """``(G_O, C_O, checks, labels)``: stiffness factor at O (``ηK_chain = G_O G_Oᵀ``, eq. 12) and
    compliance at O of an elastic chain, both SX; computed about the chain's first point ``p`` (its
    own lever arms, as :func:`~vibmodel.mechanics.chain_factor.chain_factor_basis`), carried to O."""
    p = np.asarray(chain.bars[0].start, dtype=float)
    local = chain.about(chain.bars[0].start)
    Cp = _chain_compliance(ca, local, ci, vals)
    T = screw_transform(np.eye(3), p)                     # Δ_O = T Δ_p, C_O = T C_p Tᵀ
    C_O = ca.mtimes(ca.mtimes(_sparse(ca, T), Cp), _sparse(ca, T.T))
    if local.mobility() == 6:
        return ca.SX(6, 0), C_O, [], []
    D, N = local.constraint_basis_scaled()
    B = D[:, None] * N
    r = B.shape[1]
    Bc = _sparse(ca, B)
    Cr = _chain_compliance(ca, local, ci, vals, B)
    L, pivots = _cholesky(ca, 0.5 * (Cr + Cr.T), r)
    Gp = _forward(ca, L, Bc.T, r).T                       # G_p = B L⁻ᵀ: G_p G_pᵀ = B (Bᵀ C B)⁻¹ Bᵀ
    G_O = ca.mtimes(_sparse(ca, screw_transform_inverse(np.eye(3), p).T), Gp)
    label = (f"chains[{ci}] ({chain.name}): the compliance it shows to the wrenches it carries is not finite and "
             "positive definite (the chain would leave a mechanism, or its compliance overflows)")
    return G_O, C_O, pivots, [label] * r


def _joint_rows(ca: Any, chain: Chain, C_O: Any, K_O: Any) -> Any:
    """Joint motions ``ξ = U⁺ (Δ − C ηK Δ)`` (eq. 24; rigid chain ``U⁺ Δ``), rows (n_released × 6), SX."""
    U = chain.joint_screws()
    D = scaling(chain.characteristic_length())
    P = np.linalg.pinv(D[:, None] * U, rcond=RANK_TOL) * D[None, :]     # least squares in scaled screws
    if chain.rigid:
        return _sparse(ca, P)
    return ca.mtimes(_sparse(ca, P), ca.SX.eye(6) - ca.mtimes(C_O, K_O))


def _damping(ca: Any, damping: Any, vals: dict) -> tuple[Any, Any, Any]:
    """``(ζ, α, β)`` as SX: the tunable ones from ``vals``, the others the damping spec's constants."""
    d = parse_damping(damping)
    if d.kind == "modal" and len(set(d.zeta)) > 1:
        raise InputError("damping", "a parametric FMU has one modal damping ratio for every mode; "
                                    f"got one per mode {list(d.zeta)}")
    zeta = d.zeta[0] if d.kind == "modal" else 0.0
    return (ca.SX(vals.get(("zeta",), zeta)), ca.SX(vals.get(("alpha",), d.alpha)),
            ca.SX(vals.get(("beta",), d.beta)))


def _output_rows(ca: Any, model: Model, groups: Sequence[str], chain_data: dict) -> tuple[list, list]:
    """``[(Cq, Cv, Ca), …]`` blocks and names of the output groups, as :func:`statespace` orders them."""
    n = model.dof
    U = _sparse(ca, model.U)
    Z6 = ca.SX(6, n)
    blocks: list = []
    names: list = []
    for g in groups:
        if g == "displacement":
            blocks.append((U, Z6, Z6))
            names += list(DELTA_LABELS)
        elif g == "rate":
            blocks.append((Z6, U, Z6))
            names += [f"{s}_dot" for s in DELTA_LABELS]
        elif g == "acceleration":
            blocks.append((Z6, Z6, U))
            names += [f"{s}_ddot" for s in DELTA_LABELS]
        elif g == "coordinates":
            blocks.append((ca.SX.eye(n), ca.SX(n, n), ca.SX(n, n)))
            names += list(model.coordinates)
        elif g == "joints":
            for ci, chain in enumerate(model.platform.chains):
                k = chain.joint_screws().shape[1]
                if not k:
                    continue
                C_O, G_O = chain_data.get(ci, (None, None))
                J = _joint_rows(ca, chain, C_O, None if G_O is None else ca.mtimes(G_O, G_O.T))
                blocks.append((ca.mtimes(J, U), ca.SX(k, n), ca.SX(k, n)))
                names += [f"joint_{lab}" for lab in chain.coordinate_labels()]
        else:
            for ci, chain in enumerate(model.platform.chains):
                if chain.rigid:
                    continue
                _, G_O = chain_data[ci]
                Kc = ca.mtimes(G_O, G_O.T)
                blocks.append((ca.mtimes(ca.mtimes(_sparse(ca, ETA), Kc), U), Z6, Z6))
                names += [signal_name(f"{chain.name}_{s}") for s in WRENCH_LABELS]
    return blocks, names


def parametric_model(platform: Platform, parameters: Sequence[str], inputs: str | Sequence[PointLoad] = "wrench",
                     outputs: str | Sequence[str] = ("displacement", "rate"), damping: Any = None,
                     points: Sequence[PointOutput] = ()) -> ParametricBuild:
    """The model build of ``platform`` as a CasADi function of the tunable ``parameters``.

    Parameters
    ----------
    platform : Platform
    parameters : sequence of str
        Parameter paths (module documentation); each becomes one input block of ``p``, in order.
    inputs, outputs, damping, points
        As :func:`vibmodel.system.statespace` takes them (the same signals, in the same order).

    Returns
    -------
    ParametricBuild
        ``function(p) → M (n×n, kg…), F (n×r), G (n×nu), Cq, Cv, Ca (ny×n), zeta, alpha, beta, checks``:
        ``M q̈ + C_d q̇ + F Fᵀ q = G u``, ``y = Cq q + Cv q̇ + Ca q̈``, modal damping
        ``c_k = 2 ζ ω_k + α + β ω_k²`` (1/s); ``checks`` must all be > 0.

    Raises
    ------
    InputError
        Naming the path of an unknown or structural parameter, of linked fields that differ, of two
        parameters setting the same field, or the damping when it has one ratio per mode.
    """
    import casadi as ca  # deliberately lazy: CasADi is needed only for parametric FMUs
    groups = [outputs] if isinstance(outputs, str) else list(outputs)
    for i, g in enumerate(groups):
        if g not in OUTPUT_GROUPS:
            raise InputError(f"outputs[{i}]", f"unknown output group {g!r}; expected one of {list(OUTPUT_GROUPS)}")
    if isinstance(parameters, str):
        parameters = [s for s in parameters.split(",") if s.strip()]
    if not parameters:
        raise InputError("parameters", "no parameter path given")
    model = platform.model()                       # validates the nominal platform; gives U and the coordinates
    params = resolve_parameters(platform, parameters, damping)
    n_p = sum(prm.info.size for prm in params)
    p = ca.SX.sym("p", n_p)
    vals, checks, labels = _fields(params, p)
    zeta, alpha, beta = _damping(ca, damping, vals)
    body = platform.body
    m = vals.get(("m",), float(body.mass))
    J = [[vals.get(("J", i, j), float(body.inertia[i][j])) for j in range(3)] for i in range(3)]
    J = [[0.5 * (J[i][j] + J[j][i]) for j in range(3)] for i in range(3)]      # the symmetric part (as config)
    c = [vals.get(("c", k), float(body.centre[k])) for k in range(3)]
    eta_M = ca.vertcat(*[ca.horzcat(*[ca.SX(v) if isinstance(v, float) else v for v in row])
                         for row in mass_matrix_entries(m, J, c)])
    U = _sparse(ca, model.U)
    M = ca.mtimes(ca.mtimes(U.T, eta_M), U)
    chain_data: dict = {}
    factors = []
    for ci, chain in enumerate(platform.chains):
        if chain.rigid:
            continue
        G_O, C_O, piv, lab = _chain_factor(ca, chain, ci, vals)
        chain_data[ci] = (C_O, G_O)
        factors.append(G_O)
        checks += piv
        labels += lab
    F = ca.mtimes(U.T, ca.horzcat(*factors)) if factors else ca.SX(model.dof, 0)
    Bw, _, _ = input_matrix(model, inputs)
    G = ca.SX(ca.DM(np.asarray(model.U).T @ ETA @ Bw))
    blocks, names = _output_rows(ca, model, groups, chain_data)
    n = model.dof
    for pt in points:
        Tp = np.hstack([-skew(np.asarray(pt.point, dtype=float)), np.eye(3)]) @ np.asarray(model.U)
        blocks.append((_sparse(ca, Tp), ca.SX(3, n), ca.SX(3, n)))
        names += [f"{pt.name}_d{a}" for a in "XYZ"]
        if "rate" in groups:
            blocks.append((ca.SX(3, n), _sparse(ca, Tp), ca.SX(3, n)))
            names += [f"{pt.name}_v{a}" for a in "XYZ"]
    Cq, Cv, Ca = (ca.vertcat(*[b[k] for b in blocks]) for k in range(3))
    chk = ca.vertcat(*checks) if checks else ca.SX(0, 1)
    outs = [ca.densify(X) for X in (M, F, G, Cq, Cv, Ca, zeta, alpha, beta, chk)]
    fn = ca.Function("vibmodel_parametric", [p], outs, ["p"], list(OUTPUT_NAMES))
    return ParametricBuild(fn, tuple(prm.info for prm in params), tuple(labels), tuple(model.coordinates),
                           tuple(names))


def state_space_matrices(values: dict[str, np.ndarray]) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray,
                                                                  np.ndarray]:
    """``(A, B, C, D, omega)`` of the contract's build from the function's outputs (numpy reference of
    what the FMU runtime does): ``M = L Lᵀ``, the SVD of ``L⁻¹ F`` gives ``ω`` (1/s, descending) and
    mass-normalised modes ``Φ = L⁻ᵀ V``; ``C_d = M Φ diag(2ζω + α + βω²) Φᵀ M``."""
    M, F, G = values["M"], values["F"], values["G"]
    n = M.shape[0]
    L = np.linalg.cholesky(0.5 * (M + M.T))
    W = np.linalg.solve(L, F) if F.shape[1] else np.zeros((n, 0))
    V, s, _ = np.linalg.svd(W, full_matrices=True) if W.shape[1] else (np.eye(n), np.zeros(0), None)
    omega = np.zeros(n)
    omega[:s.size] = s[:n]
    Phi = np.linalg.solve(L.T, V)
    ck = 2 * float(values["zeta"].ravel()[0]) * omega + float(values["alpha"].ravel()[0]) \
        + float(values["beta"].ravel()[0]) * omega**2
    MPhi = M @ Phi
    Cd = MPhi @ np.diag(ck) @ MPhi.T
    K = F @ F.T
    Minv = lambda X: np.linalg.solve(M, X)  # noqa: E731
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv(K), -Minv(Cd)]])
    B = np.vstack([np.zeros_like(G), Minv(G)])
    Cq, Cv, Ca = values["Cq"], values["Cv"], values["Ca"]
    C = np.hstack([Cq + Ca @ A[n:, :n], Cv + Ca @ A[n:, n:]])
    D = Ca @ B[n:]
    return A, B, C, D, omega
