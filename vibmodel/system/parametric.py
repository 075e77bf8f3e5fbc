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

Parameter paths are those of the one grammar the sweeps share, :mod:`vibmodel.system.paths`
(resolved to start values and field keys by :mod:`vibmodel.system.parameters`): the body's mass,
inertia and centre, the bars' sections, stiffness lengths and moduli, and ``damping.zeta|alpha|beta``;
``*`` links every addressed field to one parameter. A platform with real struts (bar mass, joint
springs) is built by :mod:`vibmodel.system.parametric_struts` from its strut assembly, which adds the
material densities and the joint springs to the tunable fields; joint dashpots are not tunable (the
parametric model's damping is modal).
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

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
from .parameters import ParameterInfo, TunableParameter, resolve_parameters
from .parametric_struts import strut_matrices
from .state_space import ABSOLUTE_OUTPUTS, OUTPUT_GROUPS, PointLoad, PointOutput, generalized_inputs
from .symbolic import cholesky, forward, sparse_constant

#: the contract's output names, in order
OUTPUT_NAMES = ("M", "F", "G", "Cq", "Cv", "Ca", "zeta", "alpha", "beta", "checks")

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
        return {k: np.array(out[k], dtype=float) for k in self.function.name_out()}


# ------------------------------------------------------------------ the symbolic build
def _fields(params: Sequence[TunableParameter], p: Any) -> tuple[dict, list, list]:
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
        P = sparse_constant(ca, T if B is None else T.T @ B)
        c = _local_compliance(ca, bar, ci, bi, vals)
        C += ca.mtimes(ca.mtimes(P, c), P.T) if B is None else ca.mtimes(ca.mtimes(P.T, c), P)
    return 0.5 * (C + C.T)


def _chain_factor(ca: Any, chain: Chain, ci: int, vals: dict) -> tuple[Any, Any, list, list]:
    """``(G_O, C_O, checks, labels)``: stiffness factor at O (``ηK_chain = G_O G_Oᵀ``, eq. 12) and
    compliance at O of an elastic chain, both SX; computed about the chain's first point ``p`` (its
    own lever arms, as :func:`~vibmodel.mechanics.chain_factor.chain_factor_basis`), carried to O."""
    p = np.asarray(chain.bars[0].start, dtype=float)
    local = chain.about(chain.bars[0].start)
    Cp = _chain_compliance(ca, local, ci, vals)
    T = screw_transform(np.eye(3), p)                     # Δ_O = T Δ_p, C_O = T C_p Tᵀ
    C_O = ca.mtimes(ca.mtimes(sparse_constant(ca, T), Cp), sparse_constant(ca, T.T))
    if local.mobility() == 6:
        return ca.SX(6, 0), C_O, [], []
    D, N = local.constraint_basis_scaled()
    B = D[:, None] * N
    r = B.shape[1]
    Bc = sparse_constant(ca, B)
    Cr = _chain_compliance(ca, local, ci, vals, B)
    L, pivots = cholesky(ca, 0.5 * (Cr + Cr.T), r)
    Gp = forward(ca, L, Bc.T, r).T                       # G_p = B L⁻ᵀ: G_p G_pᵀ = B (Bᵀ C B)⁻¹ Bᵀ
    G_O = ca.mtimes(sparse_constant(ca, screw_transform_inverse(np.eye(3), p).T), Gp)
    label = (f"chains[{ci}] ({chain.name}): the compliance it shows to the wrenches it carries is not finite and "
             "positive definite (the chain would leave a mechanism, or its compliance overflows)")
    return G_O, C_O, pivots, [label] * r


def _joint_rows(ca: Any, chain: Chain, C_O: Any, K_O: Any) -> Any:
    """Joint motions ``ξ = U⁺ (Δ − C ηK Δ)`` (eq. 24; rigid chain ``U⁺ Δ``), rows (n_released × 6), SX."""
    U = chain.joint_screws()
    D = scaling(chain.characteristic_length())
    P = np.linalg.pinv(D[:, None] * U, rcond=RANK_TOL) * D[None, :]     # least squares in scaled screws
    if chain.rigid:
        return sparse_constant(ca, P)
    return ca.mtimes(sparse_constant(ca, P), ca.SX.eye(6) - ca.mtimes(C_O, K_O))


def _damping(ca: Any, damping: Any, vals: dict) -> tuple[Any, Any, Any]:
    """``(ζ, α, β)`` as SX: the tunable ones from ``vals``, the others the damping spec's constants."""
    d = parse_damping(damping)
    if d.kind == "modal" and len(set(d.zeta)) > 1:
        raise InputError("damping", "a parametric FMU has one modal damping ratio for every mode; "
                                    f"got one per mode {list(d.zeta)}")
    zeta = d.zeta[0] if d.kind == "modal" else 0.0
    return (ca.SX(vals.get(("zeta",), zeta)), ca.SX(vals.get(("alpha",), d.alpha)),
            ca.SX(vals.get(("beta",), d.beta)))


def _joint_blocks(ca: Any, model: Model, U: Any, chain_data: dict) -> tuple[list, list]:
    """Output blocks and names of the ``joints`` group: each chain's joint motions (eq. 24)."""
    n = model.dof
    blocks: list = []
    names: list = []
    for ci, chain in enumerate(model.platform.chains):
        k = chain.joint_screws().shape[1]
        if not k:
            continue
        C_O, G_O = chain_data.get(ci, (None, None))
        J = _joint_rows(ca, chain, C_O, None if G_O is None else ca.mtimes(G_O, G_O.T))
        blocks.append((ca.mtimes(J, U), ca.SX(k, n), ca.SX(k, n)))
        names += [f"joint_{lab}" for lab in chain.coordinate_labels()]
    return blocks, names


def _wrench_blocks(ca: Any, model: Model, U: Any, chain_data: dict) -> tuple[list, list]:
    """Output blocks and names of the ``chain_wrenches`` group: ``η K_chain U q`` of each elastic chain."""
    Z6 = ca.SX(6, model.dof)
    blocks: list = []
    names: list = []
    for ci, chain in enumerate(model.platform.chains):
        if chain.rigid:
            continue
        _, G_O = chain_data[ci]
        Kc = ca.mtimes(G_O, G_O.T)
        blocks.append((ca.mtimes(ca.mtimes(sparse_constant(ca, ETA), Kc), U), Z6, Z6))
        names += [signal_name(f"{chain.name}_{s}") for s in WRENCH_LABELS]
    return blocks, names


def _output_rows(ca: Any, model: Model, groups: Sequence[str], chain_data: dict) -> tuple[list, list]:
    """``[(Cq, Cv, Ca), …]`` blocks and names of the output groups, as :func:`statespace` orders them."""
    n = model.dof
    U = sparse_constant(ca, model.U)
    Z6 = ca.SX(6, n)
    motion = {"displacement": ((U, Z6, Z6), ""), "rate": ((Z6, U, Z6), "_dot"), "acceleration": ((Z6, Z6, U), "_ddot"),
              "absolute_acceleration": ((Z6, Z6, U), "")}
    blocks: list = []
    names: list = []
    for g in groups:
        if g in motion:
            block, suffix = motion[g]
            blocks.append(block)
            names += list(ABSOLUTE_OUTPUTS) if g == "absolute_acceleration" else [f"{s}{suffix}" for s in DELTA_LABELS]
        elif g == "coordinates":
            blocks.append((ca.SX.eye(n), ca.SX(n, n), ca.SX(n, n)))
            names += list(model.coordinates)
        else:
            more, more_names = (_joint_blocks if g == "joints" else _wrench_blocks)(ca, model, U, chain_data)
            blocks += more
            names += more_names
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
    groups = _output_groups(outputs)
    paths = _parameter_paths(parameters)
    model = platform.model()                       # validates the nominal platform; gives U and the coordinates
    params = resolve_parameters(platform, paths, damping)
    p = ca.SX.sym("p", sum(prm.info.size for prm in params))
    vals, checks, labels = _fields(params, p)
    zeta, alpha, beta = _damping(ca, damping, vals)
    body_mass = _body_mass(ca, platform, vals)
    if model.struts is not None:           # real struts: the strut assembly's terms, rescaled
        _strut_limits(params, groups)
        chain_data: dict = {}
        M, F, Bb = strut_matrices(ca, model, vals, checks, labels, body_mass)
    else:
        U = sparse_constant(ca, model.U)
        M = ca.mtimes(ca.mtimes(U.T, body_mass), U)
        Bb = ca.mtimes(U.T, body_mass)     # B_b = Uᵀ ηM: only the platform has mass
        chain_data, factors = _chain_factors(ca, platform, vals, checks, labels)
        F = ca.mtimes(U.T, ca.horzcat(*factors)) if factors else ca.SX(model.dof, 0)
    G, E = _load_columns(ca, model, inputs, Bb)
    if E.any() and "absolute_acceleration" not in groups:     # as statespace: base motion adds them
        groups.append("absolute_acceleration")
    blocks, names = _output_rows(ca, model, groups, chain_data)
    for block, block_names in _point_rows(ca, np.asarray(model.U), points, "rate" in groups):
        blocks.append(block)
        names += block_names
    Cq, Cv, Ca = (ca.vertcat(*[b[k] for b in blocks]) for k in range(3))
    chk = ca.vertcat(*checks) if checks else ca.SX(0, 1)
    outs = [ca.densify(X) for X in (M, F, G, Cq, Cv, Ca, zeta, alpha, beta, chk)]
    out_names = list(OUTPUT_NAMES)
    D0 = _feedthrough(names, E)
    if D0 is not None:                     # the absolute accelerations: relative plus the base's own
        outs.append(ca.densify(ca.SX(ca.DM(D0))))
        out_names.append("D0")
    fn = ca.Function("vibmodel_parametric", [p], outs, ["p"], out_names)
    return ParametricBuild(fn, tuple(prm.info for prm in params), tuple(labels), tuple(model.coordinates),
                           tuple(names))


def _load_columns(ca: Any, model: Model, inputs: Any, Bb: Any) -> tuple[Any, np.ndarray]:
    """``(G, E)`` of :func:`~vibmodel.system.state_space.generalized_inputs` (the same inputs, in the same
    order), the base accelerations' columns ``−B_b`` taken from the symbolic ``Bb`` (they depend on the
    masses); ``E`` (6 × m) the base acceleration per unit input."""
    G0, _, _, E = generalized_inputs(model, inputs)
    G = ca.SX(ca.DM(G0))
    for j in np.flatnonzero(E[0] == 1.0):          # each base block starts with base_theta_X_ddot
        G[:, int(j):int(j) + 6] = -Bb
    return G, E


def _feedthrough(names: Sequence[str], E: np.ndarray) -> np.ndarray | None:
    """``D0`` (ny × m): ``E`` on the rows of the absolute accelerations ``abs_*_ddot``; None when zero."""
    rows = [names.index(s) for s in ABSOLUTE_OUTPUTS if s in names]
    if not rows or not np.any(E):
        return None
    D0 = np.zeros((len(names), E.shape[1]))
    D0[rows] = E
    return D0


def _strut_limits(params: Sequence[TunableParameter], groups: Sequence[str]) -> None:
    """Refuse what the strut build does not hold: stiffness lengths (a bar with mass has its own) and
    the joint-motion and chain-wrench outputs (their static recovery depends on the values)."""
    for prm in params:
        if any(len(key) == 3 and key[2] == "L" for key in prm.targets):
            raise InputError(prm.info.name, "a stiffness length cannot be tuned in a platform with joint springs or "
                                            "bar mass: tune the section or the modulus")
    for g in groups:
        if g in ("joints", "chain_wrenches"):
            raise InputError("outputs", f"the {g!r} outputs of a platform with joint springs or bar mass cannot be "
                                        "parametric: export a plain FMU, or drop them")


def _output_groups(outputs: str | Sequence[str]) -> list[str]:
    groups = [outputs] if isinstance(outputs, str) else list(outputs)
    for i, g in enumerate(groups):
        if g not in OUTPUT_GROUPS:
            raise InputError(f"outputs[{i}]", f"unknown output group {g!r}; expected one of {list(OUTPUT_GROUPS)}")
    return groups


def _parameter_paths(parameters: str | Sequence[str]) -> Sequence[str]:
    """The paths of ``parameters`` (a sequence, or one comma-separated string); refuses none."""
    if isinstance(parameters, str):
        parameters = [s for s in parameters.split(",") if s.strip()]
    if not parameters:
        raise InputError("parameters", "no parameter path given")
    return parameters


def _body_mass(ca: Any, platform: Platform, vals: dict) -> Any:
    """The solid's mass matrix ``ηM`` at O (eq. 14) from the tunable mass, inertia and centre, SX 6×6."""
    body = platform.body
    m = vals.get(("m",), float(body.mass))
    J = [[vals.get(("J", i, j), float(body.inertia[i][j])) for j in range(3)] for i in range(3)]
    J = [[0.5 * (J[i][j] + J[j][i]) for j in range(3)] for i in range(3)]      # the symmetric part (as config)
    c = [vals.get(("c", k), float(body.centre[k])) for k in range(3)]
    return ca.vertcat(*[ca.horzcat(*[ca.SX(v) if isinstance(v, float) else v for v in row])
                        for row in mass_matrix_entries(m, J, c)])


def _chain_factors(ca: Any, platform: Platform, vals: dict, checks: list, labels: list) -> tuple[dict, list]:
    """``({chain: (C_O, G_O)}, [G_O, …])`` of the elastic chains; their pivot checks appended to ``checks``."""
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
    return chain_data, factors


def _point_rows(ca: Any, U: np.ndarray, points: Sequence[PointOutput], rates: bool) -> list[tuple[tuple, list]]:
    """``[((Cq, Cv, Ca), names), …]`` of the point outputs (``Δ = U x``): displacement, and velocity with ``rates``."""
    n = U.shape[1]
    out = []
    for pt in points:
        Tp = np.hstack([-skew(np.asarray(pt.point, dtype=float)), np.eye(3)]) @ U
        out.append(((sparse_constant(ca, Tp), ca.SX(3, n), ca.SX(3, n)), [f"{pt.name}_d{a}" for a in "XYZ"]))
        if rates:
            out.append(((ca.SX(3, n), sparse_constant(ca, Tp), ca.SX(3, n)), [f"{pt.name}_v{a}" for a in "XYZ"]))
    return out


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
