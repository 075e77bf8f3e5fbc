r"""Actuated struts of a real-strut platform: the plant of integral force feedback and DVF (issue 21).

An **actuated strut** is a prismatic joint with a spring ``k_a`` (its ``Joint.stiffness``) and a force
actuator ``u`` in parallel; a joint damper ``c_a`` (``Joint.damping``) is kept as the strut's own loss.
Each strut carries two collocated sensors:

* a **force sensor** (load cell in series) reading the axial force the strut carries, in tension,
  ``N = k_a x + c_a ẋ − u`` (N);
* a **relative-velocity sensor** on the joint coordinate.

Conventions (SI). ``x`` (m) is the strut's **extension**: the joint coordinate ``ξ`` oriented so that
``x > 0`` moves the chain's body end away from its base end (``x = s ξ``, ``s = sign(a · e)`` with ``a``
the joint axis and ``e`` from the chain's base end to its body end; ``s = +1`` for an axis normal to
``e``). ``u > 0`` extends the strut (it does the work ``u dx``).

The maps are the model's own, exact (:class:`vibmodel.mechanics.struts.StrutAssembly`): a force ``f``
on chain ``c``'s joint coordinates loads ``q`` with ``joint_recovery[c]ᵀ f`` and moves them by
``joint_recovery[c] q + joint_compliance[c] f``. With ``R`` the actuated rows (times ``s``) and ``C_a``
the actuated block of the compliance (non-zero where the joint sits between massless bars, which
were condensed), the open loop is

    M q̈ + C q̇ + K q = Rᵀ u + G d,      x = R q + C_a u,      N = k_a (R q + C_a u) + c_a R q̇ − u,

``K`` holding ``k_a`` already (the joint's spring), ``C`` the joint dampers plus the structural damping
(modal ratio ζ on the modes with every ``u = 0``), ``G d`` the optional wrench / base-motion inputs of
:func:`vibmodel.statespace`. The state space has the states ``q, q̇`` of the model and the outputs
``N_<a>`` (N), ``x_<a>`` (m), ``v_<a>`` (m/s) and the platform motion ``theta_X … delta_Z``.

``v_<a> = R q̇`` is the strut's rate **at frozen actuator forces**: the true ``ẋ = R q̇ + C_a u̇``, equal
to ``v`` where the joint coordinate carries mass (``C_a = 0``, bars with density on both sides) —
with massless bars ``ẋ`` contains ``u̇`` and is no proper output. Velocity feedback on the true ``ẋ``
is realised exactly on ``v`` by :func:`controllers.iff.dvf_controller`.
"""
from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import control
import numpy as np
import scipy.linalg as sla

from vibmodel.errors import InputError
from vibmodel.mechanics.chains import signal_name
from vibmodel.mechanics.platform import Model
from vibmodel.mechanics.screws import DELTA_LABELS, DELTA_UNITS
from vibmodel.system.state_space import generalized_inputs

from .strut_geometry import extension_sign, platform_end_rows

#: default structural damping ratio of every open-loop mode (the ``vibmodel damp`` default)
STRUCTURAL_DAMPING = 0.005
#: relative size below which a pulsation squared counts as zero (mechanisms, lost static stiffness)
ZERO_RTOL = 1e-10


@dataclass(frozen=True)
class StrutActuator:
    """One actuated strut: where it sits and its own spring and damper.

    Attributes
    ----------
    chain, joint : int
        0-based chain index and joint index within the chain.
    row : int
        Row of the joint coordinate in ``model.struts.joint_recovery[chain]``.
    label : str
        Signal name part: ``u_<label>``, ``N_<label>``, ``x_<label>``, ``v_<label>``.
    stiffness, damping : float
        ``k_a`` (N/m) and ``c_a`` (N·s/m) of the joint.
    sign : float
        ``x = sign · ξ`` (+1 or −1, module docstring).
    """

    chain: int
    joint: int
    row: int
    label: str
    stiffness: float
    damping: float
    sign: float


def _sprung_prismatic(model: Model) -> list[tuple[int, int, int]]:
    """``(chain, joint, row)`` of every prismatic joint of the platform (any stiffness)."""
    out = []
    for ci, ch in enumerate(model.platform.chains):
        row = 0
        for ji, j in enumerate(ch.joints):
            if j.type == "prismatic":
                out.append((ci, ji, row))
            row += j.freedoms()
    return out


def _match(model: Model, spec: Any, i: int, candidates: list) -> tuple[int, int, int]:
    """The candidate named by ``spec``: a joint name, ``"chain.joint"``, or an object with
    ``chain`` (name or 1-based index) and ``joint`` (name) such as :class:`controllers.JointActuator`."""
    chains = model.platform.chains
    if isinstance(spec, str):
        cname, _, jname = spec.rpartition(".")
    else:
        c = getattr(spec, "chain", None)
        if isinstance(c, (int, np.integer)) and not isinstance(c, bool):
            c = chains[int(c) - 1].name if 1 <= int(c) <= len(chains) else f"#{c}"
        cname, jname = str(c), str(getattr(spec, "joint", ""))
    hits = [t for t in candidates if chains[t[0]].joints[t[1]].name == jname
            and (not cname or chains[t[0]].name == cname)]
    if len(hits) != 1:
        names = [f"{chains[c].name}.{chains[c].joints[j].name}" for c, j, _ in candidates]
        what = "is ambiguous (name the chain: chain.joint)" if hits else "names no prismatic joint"
        raise InputError(f"actuators[{i}]", f"{spec!r} {what}; the prismatic joints are {names}")
    return hits[0]


def strut_actuators(model: Model, actuators: Sequence[Any] | None = None) -> tuple[StrutActuator, ...]:
    """The actuated struts of ``model``: every prismatic joint with a spring (``actuators=None``), or the
    named ones (joint names, ``"chain.joint"``, or :class:`controllers.JointActuator`).

    Raises
    ------
    InputError
        No such joint, a joint without stiffness (``chains[c].joints[j].stiffness``), or a model without
        real struts.
    """
    if not isinstance(model, Model):
        raise InputError("model", f"must be a vibmodel Model, got {type(model).__name__}")
    if model.struts is None:
        raise InputError("actuators", "the platform has no joint with stiffness: give each actuated prismatic "
                         "joint its actuator stiffness (Joint.stiffness, N/m)")
    picked = _picked_joints(model, actuators)
    chains = model.platform.chains
    names = [chains[c].joints[j].name or f"j{j}" for c, j, _ in picked]
    # a joint name shared by several picked struts gets its chain's name as a prefix
    labels = [signal_name(nm if names.count(nm) == 1 else f"{chains[c].name}_{nm}")
              for (c, _, _), nm in zip(picked, names, strict=True)]
    return tuple(_strut_actuator(model, c, j, row, label) for (c, j, row), label in zip(picked, labels, strict=True))


def _picked_joints(model: Model, actuators: Sequence[Any] | None) -> list[tuple[int, int, int]]:
    """``(chain, joint, row)`` of the actuated prismatic joints: every one with a spring
    (``actuators=None``), or each named one, once."""
    cands = _sprung_prismatic(model)
    chains = model.platform.chains
    if actuators is None:
        picked = [t for t in cands if float(chains[t[0]].joints[t[1]].spring_matrix()[0, 0]) > 0.0]
        if not picked:
            raise InputError("actuators", "the platform has no prismatic joint with stiffness (an actuator is a "
                             "prismatic joint with its k_a as Joint.stiffness)")
        return picked
    picked = [_match(model, s, i, cands) for i, s in enumerate(actuators)]
    if not picked:
        raise InputError("actuators", "must name at least one prismatic joint")
    if len(set(picked)) != len(picked):
        raise InputError("actuators", "names the same joint twice")
    return picked


def _strut_actuator(model: Model, c: int, j: int, row: int, label: str) -> StrutActuator:
    """The actuator on joint ``j`` of chain ``c`` (``row``: its coordinate among the chain's massless
    ones), with its stiffness ``k_a`` (N/m, checked > 0 and finite) and damping (N·s/m)."""
    chains = model.platform.chains
    jt = chains[c].joints[j]
    k = float(jt.spring_matrix()[0, 0])
    if not (k > 0.0 and math.isfinite(k)):
        raise InputError(f"chains[{c}].joints[{j}].stiffness", f"an actuated strut needs k_a > 0 N/m, got {k}")
    return StrutActuator(c, j, row, label, k, float(jt.damper_matrix()[0, 0]), extension_sign(chains[c], jt))


def strut_maps(model: Model, acts: Sequence[StrutActuator]) -> tuple[np.ndarray, np.ndarray]:
    """``(R, C_a)``: the extensions ``x = R q + C_a u`` (m) of the actuated struts (module docstring)."""
    assert model.struts is not None
    na = len(acts)
    R = np.zeros((na, model.dof))
    Ca = np.zeros((na, na))
    for i, a in enumerate(acts):
        R[i] = a.sign * np.asarray(model.struts.joint_recovery[a.chain])[a.row]
        for k, b in enumerate(acts):
            if b.chain == a.chain:      # chains share no massless coordinate: the compliance is per chain
                Ca[i, k] = a.sign * b.sign * float(np.asarray(model.struts.joint_compliance[a.chain])[a.row, b.row])
    return R, 0.5 * (Ca + Ca.T)


def undamped_modes(M: np.ndarray, K: np.ndarray, scale: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """``(ω, Φ)``: eigenpulsations (1/s, ascending, zero for mechanisms: ``ω² ≤ 1e-10 scale``, ``scale`` the
    largest ``ω²`` unless given) and mass-normalised shapes."""
    lam, V = sla.eigh(0.5 * (K + K.T), 0.5 * (M + M.T))
    top = (float(np.max(np.abs(lam))) if lam.size else 0.0) if scale is None else scale
    lam = np.where(lam > ZERO_RTOL * top, lam, 0.0)
    return np.sqrt(lam), V


def modal_damping_matrix(M: np.ndarray, K: np.ndarray, zeta: float) -> np.ndarray:
    """``C = M Φ diag(2 ζ ω_k) Φᵀ M`` (N·s/m …): ratio ``zeta`` on every undamped mode of ``(M, K)``."""
    if not zeta:
        return np.zeros_like(M)
    w, V = undamped_modes(M, K)
    MV = M @ V
    C = (MV * (2.0 * zeta * w)[None, :]) @ MV.T
    return 0.5 * (C + C.T)


@dataclass(frozen=True)
class StrutPlant:
    """The open loop of :func:`strut_plant` (SI; module docstring for the equations).

    Attributes
    ----------
    model : Model
        The nominal model (body mass scale 1).
    actuators : tuple of StrutActuator
    mass, stiffness, damping : ndarray (n, n)
        ``M`` (the body's mass and inertia times ``scale``), ``K``, ``C`` (joint dampers + structural).
    R : ndarray (na, n)
    Ca : ndarray (na, na)
    G : ndarray (n, m)
        Generalised load per unit disturbance input.
    disturbances, disturbance_units : tuple of str
    zeta : float
        Structural modal damping ratio.
    scale : float
        Body mass and inertia factor of this plant.
    """

    model: Model = dataclasses.field(repr=False)
    actuators: tuple
    mass: np.ndarray = dataclasses.field(repr=False)
    stiffness: np.ndarray = dataclasses.field(repr=False)
    damping: np.ndarray = dataclasses.field(repr=False)
    R: np.ndarray = dataclasses.field(repr=False)
    Ca: np.ndarray = dataclasses.field(repr=False)
    G: np.ndarray = dataclasses.field(repr=False)
    base_acceleration: np.ndarray = dataclasses.field(repr=False)
    disturbances: tuple = ()
    disturbance_units: tuple = ()
    zeta: float = STRUCTURAL_DAMPING
    scale: float = 1.0

    @property
    def k(self) -> np.ndarray:
        """``k_a`` of every strut, N/m."""
        return np.array([a.stiffness for a in self.actuators])

    @property
    def c(self) -> np.ndarray:
        """``c_a`` of every strut, N·s/m."""
        return np.array([a.damping for a in self.actuators])

    @property
    def controls(self) -> tuple:
        return tuple(f"u_{a.label}" for a in self.actuators)

    @property
    def forces(self) -> tuple:
        return tuple(f"N_{a.label}" for a in self.actuators)

    @property
    def rates(self) -> tuple:
        return tuple(f"v_{a.label}" for a in self.actuators)

    @property
    def extensions(self) -> tuple:
        return tuple(f"x_{a.label}" for a in self.actuators)

    @cached_property
    def matrices(self) -> dict:
        """``A, Bu, Bd`` of the states ``[q, q̇]`` and the sensor rows ``(C, D_u)`` of ``N``, ``x``, ``v`` and
        ``a`` (the platform-end velocity along each strut, ``J U q̇``)."""
        n = self.mass.shape[0]
        cho = sla.cho_factor(self.mass)
        MiK, MiC = sla.cho_solve(cho, self.stiffness), sla.cho_solve(cho, self.damping)
        A = np.block([[np.zeros((n, n)), np.eye(n)], [-MiK, -MiC]])
        Bu = np.vstack([np.zeros((n, len(self.actuators))), sla.cho_solve(cho, self.R.T)])
        Bd = np.vstack([np.zeros((n, self.G.shape[1])), sla.cho_solve(cho, self.G)])
        k, c, Z = self.k, self.c, np.zeros_like(self.R)
        JU = self.J @ np.asarray(self.model.U)
        return dict(A=A, Bu=Bu, Bd=Bd, a=(np.hstack([Z, JU]), np.zeros_like(self.Ca)),
                    N=(np.hstack([k[:, None] * self.R, c[:, None] * self.R]), k[:, None] * self.Ca - np.eye(len(k))),
                    x=(np.hstack([self.R, Z]), self.Ca), v=(np.hstack([Z, self.R]), np.zeros_like(self.Ca)))

    @cached_property
    def J(self) -> np.ndarray:
        """``J`` (na × 6): platform-end velocity along each strut per platform twist (:mod:`controllers.strut_geometry`)."""
        chains = self.model.platform.chains
        return platform_end_rows(chains, [(a.chain, chains[a.chain].joints[a.joint], a.sign) for a in self.actuators])

    @property
    def absolute_rates(self) -> tuple:
        return tuple(f"va_{a.label}" for a in self.actuators)

    @property
    def performance(self) -> tuple:
        """The platform displacement outputs ``theta_X … delta_Z`` (rad, m)."""
        return tuple(DELTA_LABELS)

    @cached_property
    def force_feedback_blocks(self) -> tuple[np.ndarray, np.ndarray]:
        """``(A₀, A₁)`` with the closed loop of ``ẇ = N − ω_c w``, ``u = g w`` equal to
        ``A₀ + g A₁ − ω_c E_w`` (``E_w`` the identity on ``w``): ``A₀ = [[A, 0], [C_N, 0]]``,
        ``A₁ = [[0, B_u], [0, D_Nu]]`` — the closed loop is affine in ``g``."""
        m = self.matrices
        nx, na = m["A"].shape[0], len(self.actuators)
        A0 = np.block([[m["A"], np.zeros((nx, na))], [m["N"][0], np.zeros((na, na))]])
        A1 = np.block([[np.zeros((nx, nx)), m["Bu"]], [np.zeros((na, nx)), m["N"][1]]])
        return A0, A1

    @cached_property
    def sys(self) -> control.StateSpace:
        """Named ``control.StateSpace``: inputs ``disturbances + u_*``, outputs ``N_*, x_*, v_*, va_*`` and
        ``theta_X … delta_Z`` (``va_*``: the platform-end velocity along each strut relative to the base)."""
        m = self.matrices
        U = np.asarray(self.model.U)
        C = np.vstack([m["N"][0], m["x"][0], m["v"][0], m["a"][0], np.hstack([U, np.zeros_like(U)])])
        Du = np.vstack([m["N"][1], m["x"][1], m["v"][1], m["a"][1], np.zeros((6, len(self.actuators)))])
        D = np.hstack([np.zeros((C.shape[0], self.G.shape[1])), Du])
        coords = list(self.model.coordinates)
        return control.ss(m["A"], np.hstack([m["Bd"], m["Bu"]]), C, D,
                          inputs=list(self.disturbances) + list(self.controls),
                          outputs=list(self.forces) + list(self.extensions) + list(self.rates) + list(self.absolute_rates)
                          + list(DELTA_LABELS),
                          states=coords + [f"{s}_dot" for s in coords], name="strut_plant")

    @property
    def units(self) -> dict:
        """SI unit of every input and output of :attr:`sys`."""
        out = dict(zip(self.disturbances, self.disturbance_units, strict=True))
        out.update({s: "N" for s in self.controls + self.forces})
        out.update({s: "m" for s in self.extensions})
        out.update({s: "m/s" for s in self.rates + self.absolute_rates})
        out.update(dict(zip(DELTA_LABELS, DELTA_UNITS, strict=True)))
        return out

    def scaled(self, factor: float) -> StrutPlant:
        """The same plant with the body's mass and inertia times ``factor`` (about its centre of mass), its
        structural damping re-applied to its own modes (the model is not rebuilt: the body's share of
        ``M`` is ``Uᵀ ηM_body U``)."""
        if not (math.isfinite(factor) and factor > 0):
            raise InputError("mass_scales", f"every factor must be > 0, got {factor}")
        U = np.asarray(self.model.U)
        Mb = U.T @ self.model.platform.body.mass_matrix()
        M = self.mass + (factor - self.scale) * (Mb @ U)
        M = 0.5 * (M + M.T)
        G = self.G - (factor - self.scale) * (Mb @ self.base_acceleration)
        C = _joint_damping(self.model) + modal_damping_matrix(M, self.stiffness, self.zeta)
        return dataclasses.replace(self, mass=M, damping=C, G=G, scale=float(factor))


def _joint_damping(model: Model) -> np.ndarray:
    return np.zeros((model.dof, model.dof)) if model.struts is None else np.asarray(model.struts.damping)


def strut_plant(model: Model, actuators: Sequence[Any] | None = None, damping: float | None = STRUCTURAL_DAMPING,
                inputs: Any = None) -> StrutPlant:
    r"""The open loop of a platform's actuated struts (module docstring), exact.

    Parameters
    ----------
    model : Model
        ``Platform.model()`` of a platform with sprung prismatic joints (``Joint.stiffness`` = ``k_a``).
    actuators : sequence, optional
        Which prismatic joints are actuated (joint names, ``"chain.joint"`` or ``JointActuator``);
        default every prismatic joint with a spring.
    damping : float or None
        Structural modal damping ratio ζ of every open-loop mode (the modes with ``u = 0``), added to the
        joints' own dampers.
    inputs : None, "wrench", "base" or a list
        Disturbance inputs as :func:`vibmodel.statespace` takes them (None: the actuators only).

    Returns
    -------
    StrutPlant
    """
    acts = strut_actuators(model, actuators)
    zeta = 0.0 if damping is None else float(damping)
    if not (math.isfinite(zeta) and 0.0 <= zeta < 1.0):
        raise InputError("damping", f"must be a modal damping ratio in [0, 1), got {damping!r}")
    R, Ca = strut_maps(model, acts)
    M, K = np.asarray(model.mass), np.asarray(model.stiffness)
    names: list[str] = []
    units: list[str] = []
    if inputs is None:
        G, E = np.zeros((model.dof, 0)), np.zeros((6, 0))
    else:
        G, names, units, E = generalized_inputs(model, inputs)
    C = _joint_damping(model) + modal_damping_matrix(M, K, zeta)
    return StrutPlant(model, acts, M, K, C, R, Ca, G, E, tuple(names), tuple(units), zeta, 1.0)


def force_free_stiffness(plant: StrutPlant, fraction: float | np.ndarray = 1.0) -> np.ndarray:
    r"""Stiffness (SI) of the platform with a fraction ``φ`` of every strut's ``k_a`` cancelled by its
    actuator (``u = φ k_a x``): ``K − Rᵀ D (I − C_a D)⁻¹ R``, ``D = diag(φ k_a)``.

    ``φ = 1``: the struts force-free (``N = 0``, the IFF zeros, the static stiffness pure IFF leaves);
    ``φ = g/(g + ω_c)``: the static stiffness with IFF through a high-pass.
    """
    D = np.diag(np.broadcast_to(np.asarray(fraction, dtype=float), plant.k.shape) * plant.k)
    S = np.eye(len(plant.k)) - plant.Ca @ D
    X = np.linalg.lstsq(S, plant.R, rcond=1e-12)[0]
    Kz = plant.stiffness - plant.R.T @ D @ X
    return 0.5 * (Kz + Kz.T)


def iff_zeros(plant: StrutPlant) -> np.ndarray:
    """Pulsations (1/s, ascending) of the platform with the actuated struts force-free (``k_a`` removed):
    the zeros of the collocated ``N/u`` the IFF root locus ends at."""
    w = undamped_modes(plant.mass, plant.stiffness)[0]
    top = float(w[-1]) ** 2 if w.size else 0.0      # "zero" relative to the open loop's scale
    return undamped_modes(plant.mass, force_free_stiffness(plant), top)[0]
