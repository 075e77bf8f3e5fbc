r"""Model → ``control.StateSpace`` with named signals (their names and units: README, "Conventions").

The second-order equations ``M q̈ + C q̇ + K q = U_rᵀ η B_w u`` (eqs. 17, 25) become

    x = [q; q̇],   A = [[0, I], [−M⁻¹K, −M⁻¹C]],   B = [[0], [M⁻¹ U_rᵀ η B_w]],

with ``M⁻¹`` applied by Cholesky solves. ``B_w`` maps the inputs to the wrench at O: identity for
``inputs="wrench"`` (``F_X … M_Z``), or one column ``[f; P × f + c]`` per :class:`PointLoad` (eq. 27).
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import scipy.linalg as sla

from ..errors import InputError
from ..mechanics.chains import signal_name
from ..mechanics.platform import Model
from ..mechanics.screws import DELTA_LABELS, DELTA_UNITS, ETA, WRENCH_LABELS, WRENCH_UNITS, point_wrench, skew, unit
from .damping import DampingSpec, damping_matrix

if TYPE_CHECKING:
    import control

OUTPUT_GROUPS = ("displacement", "rate", "acceleration", "absolute_acceleration", "coordinates", "joints",
                 "chain_wrenches")
#: the inputs of rigid base motion (rad/s², m/s²) and the outputs of the platform's absolute acceleration
BASE_INPUTS = tuple(f"base_{s}_ddot" for s in DELTA_LABELS)
ABSOLUTE_OUTPUTS = tuple(f"abs_{s}_ddot" for s in DELTA_LABELS)
BASE_UNITS = ("rad/s2", "rad/s2", "rad/s2", "m/s2", "m/s2", "m/s2")


@dataclass(frozen=True)
class PointLoad:
    """A named load of unit amplitude applied to the solid at ``point`` along ``direction``.

    Attributes
    ----------
    name : str
        Input name (e.g. ``"F1"``).
    point : tuple
        Application point in OXYZ, m.
    direction : tuple
        Force direction (normalised); the input is the force magnitude in N.
    moment : tuple or None
        Optional couple direction (N·m per unit input) added to the force.
    """

    name: str
    point: tuple
    direction: tuple
    moment: tuple | None = None

    def wrench(self) -> np.ndarray:
        """Wrench at O per unit input (eq. 27)."""
        return point_wrench(unit(self.direction, f"load {self.name} direction"), self.point, self.moment)


@dataclass(frozen=True)
class PointOutput:
    """A named point of the solid whose displacement (and rate/acceleration) is an output."""

    name: str
    point: tuple


def base_inertia(model: Model) -> np.ndarray:
    r"""``B_b`` (n × 6) of ``M q̈ + C q̇ + K q = Uᵀ η F − B_b Δ̈_b``: the inertia load of a rigid base motion
    ``Δ_b`` (rad, m) on coordinates relative to the moving base — ``Uᵀ ηM`` for massless bars (only the
    platform has mass), ``Pᵀ M R`` with the bars' own mass (see :mod:`vibmodel.mechanics.struts`)."""
    if model.struts is not None:
        return np.asarray(model.struts.base_inertia)
    return np.asarray(model.U).T @ np.asarray(model.eta_M)


def _input_kinds(inputs: object) -> list:
    """``inputs`` as a list of ``"wrench"``, ``"base"`` and PointLoad items."""
    if isinstance(inputs, str):
        if inputs not in ("wrench", "base"):
            raise InputError("inputs", f"must be 'wrench', 'base' or a list of PointLoad / 'wrench' / 'base', "
                                       f"got {inputs!r}")
        return [inputs]
    items = list(inputs)  # type: ignore[call-overload]
    if not items:
        raise InputError("inputs", "must not be empty")
    for i, it in enumerate(items):
        if not (isinstance(it, PointLoad) or it in ("wrench", "base")):
            raise InputError(f"inputs[{i}]", f"must be a PointLoad, 'wrench' or 'base', got {it!r}")
    return items


def generalized_inputs(model: Model, inputs: object) -> tuple[np.ndarray, list[str], list[str], np.ndarray]:
    r"""``(G, names, units, E)``: generalised load per unit input (n × m) — ``Uᵀ η B_w`` for loads (eq. 25),
    ``−B_b`` for the base accelerations ``base_theta_X_ddot … base_delta_Z_ddot`` — and ``E`` (6 × m), the
    base acceleration per unit input (the absolute acceleration is ``U q̈ + E u``)."""
    items = _input_kinds(inputs)
    loads = [it for it in items if isinstance(it, PointLoad)]
    cols, names, units, E = [], [], [], []
    wrench_to_q = np.asarray(model.U).T @ ETA
    for it in items:
        if it == "wrench":
            cols.append(wrench_to_q)
            names += list(WRENCH_LABELS)
            units += list(WRENCH_UNITS)
            E.append(np.zeros((6, 6)))
        elif it == "base":
            cols.append(-base_inertia(model))
            names += list(BASE_INPUTS)
            units += list(BASE_UNITS)
            E.append(np.eye(6))
        elif it is loads[0]:
            Bw, nm, un = input_matrix(model, loads)
            cols.append(wrench_to_q @ Bw)
            names += nm
            units += un
            E.append(np.zeros((6, len(nm))))
    if len(set(names)) != len(names):
        raise InputError("inputs", f"input names must be unique, got {names}")
    return np.hstack(cols), names, units, np.hstack(E)


def input_matrix(model: Model | None, inputs: str | Sequence[PointLoad]) -> tuple[np.ndarray, list[str], list[str]]:
    """``(B_w, names, units)``: wrench at O per unit of each input (6 × n_inputs)."""
    if isinstance(inputs, str):
        if inputs != "wrench":
            raise InputError("inputs", f"must be 'wrench' or a list of PointLoad, got {inputs!r}")
        return np.eye(6), list(WRENCH_LABELS), list(WRENCH_UNITS)
    loads = list(inputs)
    if not loads:
        raise InputError("inputs", "must not be empty")
    cols, names, units = [], [], []
    for i, ld in enumerate(loads):
        if not isinstance(ld, PointLoad):
            raise InputError(f"inputs[{i}]", f"must be a PointLoad, got {type(ld).__name__}")
        cols.append(ld.wrench())
        names.append(ld.name)
        units.append("N")
    if len(set(names)) != len(names):
        raise InputError("inputs", f"input names must be unique, got {names}")
    return np.column_stack(cols), names, units


#: output rows ``y = Cq q + Cv q̇ + D u`` of one group: ``(Cq, Cv, D, names)``
OutputRows = tuple[np.ndarray, np.ndarray, np.ndarray, list[str]]


def _rows(Cq: np.ndarray, labels: Sequence[str], ni: int, Cv: np.ndarray | None = None,
          D: np.ndarray | None = None) -> OutputRows:
    k, n = Cq.shape
    return (Cq, np.zeros((k, n)) if Cv is None else Cv, np.zeros((k, ni)) if D is None else D, list(labels))


def output_rows(model: Model, group: str, A: np.ndarray, B: np.ndarray, E: np.ndarray | None = None) -> list[OutputRows]:
    """The output rows of ``group`` (see :func:`statespace`) for the state matrices ``A``, ``B``.

    Accelerations use the second block row of ``A`` and ``B`` (``q̈ = A₂₁ q + A₂₂ q̇ + B₂ u``), absolute
    ones add the base acceleration ``E u``; joint motions are eq. 24 (``ξ = J Δ``; with real struts the
    assembly's own recovery); chain wrenches ``η K_chain Δ`` (force first).
    """
    n, ni = model.dof, B.shape[1]
    U = np.asarray(model.U)
    if group in ("acceleration", "absolute_acceleration"):
        base = np.zeros((6, ni)) if E is None or group == "acceleration" else E
        names = [f"{s}_ddot" for s in DELTA_LABELS] if group == "acceleration" else list(ABSOLUTE_OUTPUTS)
        return [_rows(U @ A[n:, :n], names, ni, Cv=U @ A[n:, n:], D=U @ B[n:] + base)]
    simple = {"displacement": lambda: [_rows(U, DELTA_LABELS, ni)],
              "rate": lambda: [_rows(np.zeros((6, n)), [f"{s}_dot" for s in DELTA_LABELS], ni, Cv=U)],
              "coordinates": lambda: [_rows(np.eye(n), model.coordinates, ni)],
              "joints": lambda: _joint_rows(model, ni)}
    if group in simple:
        return simple[group]()
    return [_rows(ETA @ Sk @ U, [signal_name(f"{chain.name}_{s}") for s in WRENCH_LABELS], ni)
            for chain, Sk in zip(model.platform.chains, model.chain_stiffness, strict=True) if Sk is not None]


def _joint_rows(model: Model, ni: int) -> list[OutputRows]:
    """Every chain's joint motions (rad, m): eq. 24, or the real-strut assembly's static recovery."""
    U = np.asarray(model.U)
    if model.struts is not None:
        maps = list(zip(model.platform.chains, model.struts.joint_recovery, strict=True))
    else:
        maps = [(chain, chain.joint_motion_matrix() @ U) for chain in model.platform.chains]
    return [_rows(X, [f"joint_{lab}" for lab in chain.coordinate_labels()], ni) for chain, X in maps if X.shape[0]]


def point_rows(model: Model, points: Sequence[PointOutput], rate: bool, ni: int) -> list[OutputRows]:
    """Displacement (m) and, with ``rate``, velocity (m/s) rows of named points of the solid:
    ``δ_P = δ_O + θ × P = δ_O − skew(P) θ``."""
    out = []
    for p in points:
        Tp = np.hstack([-skew(np.asarray(p.point, dtype=float)), np.eye(3)]) @ np.asarray(model.U)
        out.append(_rows(Tp, [f"{p.name}_d{a}" for a in "XYZ"], ni))
        if rate:
            out.append(_rows(np.zeros_like(Tp), [f"{p.name}_v{a}" for a in "XYZ"], ni, Cv=Tp))
    return out


def _output_groups(outputs: str | Sequence[str]) -> list[str]:
    """``outputs`` as a new list of group names, each checked to be one of OUTPUT_GROUPS."""
    groups = [outputs] if isinstance(outputs, str) else list(outputs)
    for i, g in enumerate(groups):
        if g not in OUTPUT_GROUPS:
            raise InputError(f"outputs[{i}]", f"unknown output group {g!r}; expected one of {list(OUTPUT_GROUPS)}")
    return groups


def _first_order(M: np.ndarray, K: np.ndarray, C: np.ndarray, G: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(A, B)`` of ``M q̈ + C q̇ + K q = G u`` in the states ``[q, q̇]``: ``A = [[0, I], [−M⁻¹K, −M⁻¹C]]``,
    ``B = [[0], [M⁻¹G]]``."""
    n = M.shape[0]
    try:
        cho = sla.cho_factor(M)
        Minv = lambda X: sla.cho_solve(cho, X)  # noqa: E731 — solves, never an inverse
    except np.linalg.LinAlgError:   # bars with mass beside a light body: the pencil's unit-diagonal scaling,
        d = 1.0 / np.sqrt(np.diag(M))     # as the modes take it (strut_modes), keeps M positive definite
        chs = sla.cho_factor(M * d[:, None] * d[None, :])
        Minv = lambda X: d[:, None] * sla.cho_solve(chs, d[:, None] * X)  # noqa: E731
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv(K), -Minv(C)]])
    B = np.vstack([np.zeros((n, G.shape[1])), Minv(G)])
    return A, B


def _stacked_outputs(blocks: Sequence[OutputRows]) -> tuple[np.ndarray, np.ndarray, list[str]]:
    """``(C, D, names)`` of the output rows ``blocks`` stacked (``C`` on ``[q, q̇]``); at least one output,
    no name twice."""
    rows_C = [np.hstack([Cq, Cv]) for Cq, Cv, _, _ in blocks]
    rows_D = [Dm for _, _, Dm, _ in blocks]
    names = [name for _, _, _, labels in blocks for name in labels]
    if not rows_C:
        raise InputError("outputs", "must request at least one output")
    if len(set(names)) != len(names):
        raise InputError("outputs", "duplicate output names; check point names")
    return np.vstack(rows_C), np.vstack(rows_D), names


def statespace(model: Model, inputs: str | Sequence[PointLoad] = "wrench",
               outputs: str | Sequence[str] = ("displacement", "rate"), damping: DampingSpec = None,
               points: Sequence[PointOutput] = ()) -> control.StateSpace:
    r"""Continuous-time state space of the hung solid with named signals.

    Parameters
    ----------
    model : Model
    inputs : "wrench", "base", or a sequence of PointLoad, "wrench" and "base"
        ``"wrench"``: the 6 components ``F_X F_Y F_Z M_X M_Y M_Z`` of the wrench at O (N, N·m).
        ``"base"``: the rigid base accelerations ``base_theta_X_ddot … base_delta_Z_ddot`` (rad/s², m/s²,
        about O); the motion outputs are then relative to the base, and the platform's absolute
        accelerations ``abs_theta_X_ddot …`` are added to the outputs. Mixed lists combine them.
    outputs : sequence of str
        Groups among ``"displacement"`` (``theta_X … delta_Z``, rad / m), ``"rate"`` (``*_dot``),
        ``"acceleration"`` (``*_ddot``, with the ``D`` feedthrough), ``"absolute_acceleration"``
        (``abs_*_ddot``: relative plus base acceleration), ``"coordinates"`` (the
        generalised coordinates ``q``), ``"joints"`` (every chain's joint motions, eq. 24) and
        ``"chain_wrenches"`` (each elastic chain's wrench ``K_chain Δ``, force first).
    damping : None, float, sequence, dict or Damping
        ``None``: undamped (the paper). A float ζ or one ζ per mode: modal damping. ``{"alpha":…,
        "beta":…}`` or ``("rayleigh", α, β)``: Rayleigh damping.
    points : sequence of PointOutput
        Extra outputs: displacement ``<name>_dX …`` (m) and, if ``"rate"`` is requested,
        velocity ``<name>_vX …`` (m/s) of named points of the solid.

    Returns
    -------
    control.StateSpace
        States ``q`` then ``q̇`` (names ``<coordinate>`` and ``<coordinate>_dot``).

    Examples
    --------
    The paper's case (i) under its point loads ``F1 F2 F3`` (eq. 27), 1 % modal damping; the poles'
    magnitudes are the undamped eigenpulsations (1/s):

    >>> import control, numpy as np, vibmodel
    >>> from vibmodel.presets.paper import paper_point_loads
    >>> model = vibmodel.paper_platform(0.2, reading="published").model()
    >>> sys = vibmodel.statespace(model, inputs=paper_point_loads(0.2), damping=0.01)
    >>> sys.input_labels, sys.nstates, sys.output_labels[:2]
    (['F1', 'F2', 'F3'], 12, ['theta_X', 'theta_Y'])
    >>> [round(float(w), 2) for w in np.sort(np.abs(control.poles(sys)))[::-2]]
    [30.27, 25.36, 25.36, 10.51, 8.87, 8.87]
    """
    if not isinstance(model, Model):
        raise InputError("model", f"must be a vibmodel Model, got {type(model).__name__}")
    outputs = _output_groups(outputs)
    C = damping_matrix(model, damping)
    G, in_names, _, E = generalized_inputs(model, inputs)     # generalised load per input, eq. (25)
    if E.any() and "absolute_acceleration" not in outputs:
        outputs.append("absolute_acceleration")
    A, B = _first_order(model.mass, model.stiffness, C, G)
    blocks = [r for g in outputs for r in output_rows(model, g, A, B, E)]
    blocks += point_rows(model, points, "rate" in outputs, G.shape[1])
    Cy, Dy, names = _stacked_outputs(blocks)
    states = list(model.coordinates) + [f"{c}_dot" for c in model.coordinates]
    import control  # deliberately lazy: python-control takes ~1 s to import (docs/architecture.md)
    sys_ = control.ss(A, B, Cy, Dy, inputs=in_names, outputs=names,
                      states=states, name=signal_name(model.platform.name))
    # the metadata protocol of fmu.export: units and descriptions travel with the system
    sys_.signal_units = signal_units(model, sys_)
    sys_.signal_descriptions = signal_descriptions(model, sys_, inputs)
    return sys_


def signal_descriptions(model: Model, sys: control.StateSpace, inputs: str | Sequence[PointLoad] = "wrench") -> dict[str, str]:
    """Human descriptions of every input, output and state of a system built by :func:`statespace`.

    Point loads say their point (m) and direction; wrench inputs their component at O.
    """
    out = _motion_and_wrench_descriptions()
    if not isinstance(inputs, str):
        for ld in (it for it in inputs if isinstance(it, PointLoad)):
            d = ", ".join(f"{v:g}" for v in unit(ld.direction, f"load {ld.name} direction"))
            p = ", ".join(f"{float(v):g}" for v in ld.point)
            out[ld.name] = f"point load {ld.name}: force along ({d}) at the point ({p}) m"
    for c in model.coordinates:
        out[c] = f"generalised coordinate {c}"
        out[f"{c}_dot"] = f"rate of the generalised coordinate {c}"
    for name in sys.output_labels:
        if name not in out:
            out[name] = _output_description(name)
    names = set(sys.input_labels) | set(sys.output_labels) | set(sys.state_labels)
    return {k: v for k, v in out.items() if k in names}


def _motion_and_wrench_descriptions() -> dict[str, str]:
    """Descriptions of the solid's motion signals (and their rates) and of the wrench inputs at O."""
    out: dict[str, str] = {}
    axes = {"theta": "rotation of the solid about", "delta": "displacement of O along"}
    for s in DELTA_LABELS:
        kind, axis = s.split("_")
        out[s] = f"{axes[kind]} {axis}"
        out[f"{s}_dot"] = f"rate of the {axes[kind]} {axis}"
        out[f"{s}_ddot"] = f"acceleration of the {axes[kind]} {axis}"
        out[f"abs_{s}_ddot"] = f"absolute acceleration of the {axes[kind]} {axis}"
        out[f"base_{s}_ddot"] = f"acceleration of the base's {axes[kind].replace('the solid', 'the base')} {axis}"
    for s in WRENCH_LABELS:
        out[s] = f"{'force' if s.startswith('F') else 'moment'} {s[-1]} of the wrench at O"
    return out


def _output_description(name: str) -> str:
    """The description of a point, joint or chain-wrench output, from its name."""
    if name[-3:-1] in ("_d", "_v"):
        what = "displacement" if name[-2] == "d" else "velocity"
        return f"{what} of the point {name[:-3]} along {name[-1]}"
    if name.startswith("joint_"):
        return f"joint motion {name[6:]}"
    return f"chain wrench component {name}"


def signal_units(model: Model, sys: control.StateSpace) -> dict:
    """Units of every input, output and state of a system built by :func:`statespace` (for FMUs)."""
    units = dict(zip(WRENCH_LABELS, WRENCH_UNITS, strict=True))
    units.update(dict(zip(DELTA_LABELS, DELTA_UNITS, strict=True)))
    for s, u in zip(DELTA_LABELS, DELTA_UNITS, strict=True):
        units[f"{s}_dot"] = f"{u}/s"
        units[f"{s}_ddot"] = f"{u}/s2"
        units[f"abs_{s}_ddot"] = units[f"base_{s}_ddot"] = f"{u}/s2"
    for c, u in zip(model.coordinates, model.units, strict=True):
        units[c] = u
        units[f"{c}_dot"] = "1/s" if u == "1" else f"{u}/s"
    for chain in model.platform.chains:
        for lab, u in zip(chain.coordinate_labels(), chain.coordinate_units(), strict=True):
            units[f"joint_{lab}"] = u
        for s, u in zip(WRENCH_LABELS, WRENCH_UNITS, strict=True):
            units[signal_name(f"{chain.name}_{s}")] = u
    out = {}
    for name in list(sys.input_labels) + list(sys.output_labels) + list(sys.state_labels):
        if name in units:
            out[name] = units[name]
        elif name.endswith(("_dX", "_dY", "_dZ")):
            out[name] = "m"
        elif name.endswith(("_vX", "_vY", "_vZ")):
            out[name] = "m/s"
        elif name in sys.input_labels:
            out[name] = "N"
    return out
