r"""Collocated controller designs with CasADi (``casadi.Opti`` + IPOPT): the entry point :func:`design`.

Structures (``u`` actuator forces, ``y`` the collocated measurements ``xi_<a>_dot`` / ``v_<p>``):
``"decentralised"`` (:mod:`controllers.decentralised`), ``"static"`` (:mod:`controllers.static`),
``"dynamic"`` (:mod:`controllers.dynamic`). Shared numerical pieces: :mod:`controllers.nlp`.

Static, dynamic and decentralised-H2 designs are solved by trust-region rounds
(:func:`controllers.nlp.refine`): each round re-initialises every eigenpair at the current best
controller (balanced by a diagonal similarity), bounds the scaled variables to ``|θ − θ_c| ≤ r``
(``r = 3``, shrunk by 4 after a round without progress), runs IPOPT (exact Hessian,
``expand=True``, adaptive μ, ≤ 40 iterations a round), and keeps the best iterate checked with
numpy (eigenvalues, force bound, Lyapunov H2).

Objectives:

* ``"min-damping"`` — maximise ``t`` subject to ``ζ_k ≥ t`` for every closed-loop eigenvalue. The
  eigenpairs are NLP variables tied to ``A_cl(θ)`` by the smooth equations ``(A_cl − λ_k I) v_k = 0``,
  ``cᴴ v_k = 1`` (real and imaginary parts), so the max–min is an ordinary smooth NLP (epigraph
  form) — no eigen-decomposition inside CasADi and exact, not a conservative bound. It is well
  posed where the eigenvalues stay simple; the result is checked with ``numpy.linalg.eigvals``.
* ``"h2"`` — minimise ``Σ_plants trace(C_z W C_zᵀ)`` with ``A_cl W + W A_clᵀ + B_cl B_clᵀ = 0`` as a
  linear equality constraint on ``W`` (the squared H2 norm from the disturbances to the
  performance outputs, normalised by the initial value), subject to ``ζ_k ≥ min_damping``.

Constraints: gain bounds, a force limit ``û_i ≤ F_max`` with ``û_i = Σ_k |T_{u_i d}(jω_k) F_k| +
|T_{u_i d}(0) F_0|`` (the peak of the steady-state response to the loads, a sum of harmonic
amplitudes), and robustness: several plants (same signals) share the controller and every one must
satisfy the damping constraints. Initial guesses are deterministic (a coarse gain scan, fixed-seed
random matrices, realisations of the simpler designs, or pole placement for a full-order
controller); a design never returns a result worse than its start.
"""
from __future__ import annotations

import time
from collections.abc import Sequence
from typing import Any

import numpy as np

from vibmodel.errors import InputError
from vibmodel.mechanics.platform import Model

from .actuators import JointActuator
from .closedloop import split
from .decentralised import DecentralisedParam, design_decentralised
from .dynamic import design_dynamic, dynamic_starts
from .iff import StrutDesign, design_struts
from .nlp import Problem
from .plant import Plant
from .result import Design, finish
from .root_locus import STRUT_STRUCTURES
from .static import design_static
from .struts import StrutPlant

STRUCTURES = ("decentralised", "static", "dynamic")
OBJECTIVES = ("min-damping", "h2")


def collocated_measurements(plant: Plant) -> list:
    """For each control ``u_<a>``: ``xi_<a>_dot`` (joint) or ``v_<a>`` (point) — must be measured — or the
    plant's own ``collocated`` measurements."""
    if plant.collocated:
        return list(plant.collocated)
    out = []
    for u, a in zip(plant.controls, plant.actuators, strict=True):
        name = f"xi_{a.label}_dot" if isinstance(a, JointActuator) else f"v_{a.label}"
        if name not in plant.measurements:
            raise InputError("sensors", f"collocated feedback of {u} needs the measurement {name!r}; "
                             f"build the plant with sensors=('joint_rate',) or ('point_rate',)")
        out.append(name)
    return out


def _check_args(structure: str, objective: str, min_damping: float, max_force: float | None, loads: Any,
                gain_bounds: tuple, warm_start: tuple) -> None:
    if warm_start and structure != "dynamic":
        raise InputError("warm_start", f"is used by the dynamic structure only, got structure={structure!r}")
    for i, w in enumerate(warm_start):
        if not isinstance(w, Design):
            raise InputError(f"warm_start[{i}]", f"must be a Design, got {type(w).__name__}")
    if structure not in STRUCTURES:
        raise InputError("structure", f"must be one of {list(STRUCTURES)}, got {structure!r}")
    if objective not in OBJECTIVES:
        raise InputError("objective", f"must be one of {list(OBJECTIVES)}, got {objective!r}")
    if max_force is not None and (not np.isfinite(max_force) or max_force <= 0):
        raise InputError("max_force", f"must be > 0 N, got {max_force}")
    if max_force is not None and loads is None:
        raise InputError("loads", "a force limit needs the loads the forces respond to")
    if not (0 <= min_damping < 0.9):
        raise InputError("min_damping", f"must be in [0, 0.9), got {min_damping}")
    lo, hi = gain_bounds
    if not (0 < lo < hi):
        raise InputError("gain_bounds", f"must satisfy 0 < low < high, got {gain_bounds}")


def _problem(plant: Plant, robust: Sequence[Plant], meas: list, objective: str, min_damping: float,
             max_force: float | None, loads: Any) -> Problem:
    plants = [plant] + list(robust)
    for i, p in enumerate(plants[1:]):
        if p.controls != plant.controls or p.disturbances != plant.disturbances:
            raise InputError(f"robust[{i}]", "must have the same controls and disturbances as the plant")
    Ps = tuple(split(p, meas) for p in plants)
    ev0 = np.linalg.eigvals(Ps[0]["A"])
    big = np.abs(ev0) > 1e-9
    omega_ref = float(np.exp(np.mean(np.log(np.abs(ev0[big]))))) if np.any(big) else 1.0
    return Problem(Ps, objective, float(min_damping), max_force, loads, tuple(plant.disturbances), omega_ref)


def _order(plant: Plant, order: int | None) -> int:
    n = len(plant.controls) if order is None else int(order)
    if n < 1:
        raise InputError("order", f"must be >= 1, got {order}")
    return n


def _design_struts(plant: Plant | StrutPlant, structure: str, objective: str,
                   robust: Sequence[Plant] | Sequence[StrutPlant], mass_scales: Sequence[float] | None,
                   corner: float | None) -> StrutDesign:
    """:func:`design` for a strut structure: check the plants, then :func:`controllers.iff.design_struts`."""
    if not isinstance(plant, (StrutPlant, Model)) or not all(isinstance(r, StrutPlant) for r in robust):
        raise InputError("plant", f"the {structure!r} structure needs a strut plant (controllers.strut_plant), "
                                  f"got {type(plant).__name__}")
    return design_struts(plant, structure, mass_scales=mass_scales,
                         robust=[r for r in robust if isinstance(r, StrutPlant)], corner=corner, objective=objective)


def _joint_plants(plant: Plant | StrutPlant, robust: Sequence[Plant] | Sequence[StrutPlant],
                  structure: str) -> tuple[Plant, list[Plant]]:
    """``(plant, robust)`` checked to be plants of :func:`controllers.plant` (the joint structures)."""
    if isinstance(plant, StrutPlant):
        raise InputError("plant", f"the {structure!r} structure on a strut plant's own sensors (load cells or strut "
                         "rates) is controllers.strut_design(plant, structure, objective, sensors=...)")
    if not isinstance(plant, Plant) or not all(isinstance(r, Plant) for r in robust):
        raise InputError("plant", f"the {structure!r} structure needs a plant of controllers.plant, "
                                  f"got {type(plant).__name__}")
    return plant, [r for r in robust if isinstance(r, Plant)]


def _log_gain_grid(gain_bounds: tuple) -> np.ndarray:
    """Natural logs of the start grid of relative gains: 8 points a decade across ``gain_bounds``."""
    lo, hi = gain_bounds
    return np.log(np.logspace(np.log10(lo), np.log10(hi), 8 * int(round(np.log10(hi / lo))) + 1))


def _default_starts(plant: Plant, objective: str, **kw: Any) -> list[Design]:
    """The default starts of a dynamic design: the static and the decentralised design of the same
    objective (``kw``: their :func:`design` options), those that are feasible."""
    given = []
    for stc in ("static", "decentralised"):
        try:
            given.append(design(plant, stc, objective, **kw))
        except InputError:
            pass
    return given


def design(plant: Plant | StrutPlant, structure: str = "decentralised", objective: str = "min-damping",
           order: int | None = None, min_damping: float = 0.02, max_force: float | None = None, loads: Any = None,
           robust: Sequence[Plant] | Sequence[StrutPlant] = (),
           gain_bounds: tuple = (1e-4, 1e4), max_iter: int = 300, target: float = 0.15,
           warm_start: Sequence[Design] = (), mass_scales: Sequence[float] | None = None,
           corner: float | None = None) -> Any:
    r"""Design a collocated controller for ``plant`` with CasADi/IPOPT.

    Parameters
    ----------
    plant : Plant
        From :func:`controllers.plant` with collocated rate sensors (``joint_rate`` / ``point_rate``).
    structure : {"decentralised", "static", "dynamic", "iff", "iff-hpf", "dvf"}
        Joint dampers / full static matrix on the joint rates / proper dynamic controller
        (module docstring; every one works with both objectives); or, for a
        :class:`controllers.StrutPlant`, one decentralised gain on the actuated struts
        (:func:`controllers.iff.design_struts`: integral force feedback, IFF through a high-pass,
        direct velocity feedback — maximum worst-case smallest damping ratio).
    objective : {"min-damping", "h2"}
    order : int, optional
        Order of the dynamic controller (default: number of actuators), any ``>= 1``.
    min_damping : float
        For ``"h2"``: the damping ratio every closed-loop mode must keep (stability margin).
    max_force : float, optional
        Limit (N) on every actuator's steady-state peak force under ``loads``.
    loads : Loads, optional
        Loads on the plant's disturbance inputs (``vibmodel.system.Loads``), needed with ``max_force``.
    robust : sequence of Plant
        Extra plants (same signals) the controller must also stabilise with the same certificate.
    gain_bounds : (float, float)
        Bounds on each decentralised gain relative to its reference (``H_ii/ω_ref``, or
        ``m ω_ref`` for point actuators) — dimensionless factors.
    max_iter : int
        IPOPT iterations: of the single solve (decentralised min-damping), or per trust-region
        round, capped at 40 (the other designs, up to 8 rounds — 12 for decentralised H2).
    target : float
        Damping ratio of the pole-placement start of a full-order dynamic controller.
    warm_start : sequence of Design
        ``"dynamic"`` only: designs (any structure, same measurements and controls) whose
        controllers are realised at ``order`` and used as the starts instead of the default ones
        (the decentralised and the static design of the same objective, computed here).
    mass_scales : sequence of float, optional
        Strut structures: body mass and inertia factors of the robust set (default 0.5, 1, 2).
    corner : float, optional
        ``iff-hpf``: the high-pass corner ``ω_c`` (1/s); default optimised.

    Returns
    -------
    Design, or StrutDesign for the strut structures

    Raises
    ------
    InputError
        Unknown structure/objective, missing sensors, or an infeasible problem (e.g. a force limit
        no controller of this structure can meet), with a one-line reason.

    Examples
    --------
    Joint dampers on the three prismatic joints of the paper's case (iv), under its point loads, with
    0.5 % structural damping: the least-damped closed-loop mode gets 2.3 % of critical.

    >>> import vibmodel, controllers
    >>> from vibmodel.presets.paper import paper_point_loads
    >>> model = vibmodel.paper_platform(0.2, d=(0.03, 0.01, 0.02)).model()
    >>> p = controllers.plant(model, disturbances=paper_point_loads(0.2), damping=0.005)
    >>> p.controls, p.measurements
    (('u_B1', 'u_B2', 'u_B3'), ('xi_B1_dot', 'xi_B2_dot', 'xi_B3_dot'))
    >>> d = controllers.design(p, "decentralised", "min-damping")
    >>> d.success, round(d.min_damping_ratio, 3), d.gains["unit"], len(d.gains["g"])
    (True, 0.023, 'N.s/m', 3)
    """
    if structure in STRUT_STRUCTURES:
        return _design_struts(plant, structure, objective, robust, mass_scales, corner)
    plant, robust = _joint_plants(plant, robust, structure)
    t0 = time.perf_counter()
    warm_start = tuple(warm_start)
    _check_args(structure, objective, min_damping, max_force, loads, gain_bounds, warm_start)
    meas = collocated_measurements(plant)
    prob = _problem(plant, robust, meas, objective, min_damping, max_force, loads)
    n_c = _order(plant, order) if structure == "dynamic" else 0
    par = DecentralisedParam(plant, len(meas), prob.omega_ref)
    grid = _log_gain_grid(gain_bounds)
    if structure == "decentralised":
        out = design_decentralised(prob, par, gain_bounds, grid, max_iter)
    elif structure == "static":
        out = design_static(prob, len(plant.controls), len(meas), grid, min(int(max_iter), 40), gref=par.gref)
    else:
        given, before = list(warm_start), 0
        if not given:
            given = _default_starts(plant, objective, min_damping=min_damping, max_force=max_force, loads=loads,
                                    robust=robust, gain_bounds=gain_bounds, max_iter=max_iter)
            before = sum(g.iterations for g in given)
        starts = dynamic_starts(given, prob.Ps[0], meas, plant.controls, n_c, target)
        out = design_dynamic(prob, starts, min(int(max_iter), 40), before)
    return finish(plant, prob.Ps, meas, structure, objective, loads, out, t0)
