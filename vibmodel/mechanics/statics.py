r"""Statics (eqs. 20–22): ``K_r q = U_rᵀ η F``, ``Δ = U_r q``; chain wrenches and joint motions."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from ..errors import InputError, MechanismError
from .modes import Modes
from .screws import DELTA_LABELS, ETA, Vector


class _Chains(Protocol):
    @property
    def chains(self) -> tuple: ...
    def rigid_chains(self) -> tuple: ...


class StaticModel(Protocol):
    """What :func:`static` reads of a :class:`~vibmodel.mechanics.platform.Model` (a structural type:
    platform.py calls this module, so this module does not import platform.py back)."""

    @property
    def U(self) -> np.ndarray: ...
    @property
    def mechanism(self) -> np.ndarray: ...
    @property
    def mechanism_dof(self) -> int: ...
    @property
    def chain_stiffness(self) -> tuple: ...
    @property
    def platform(self) -> _Chains: ...
    @property
    def struts(self) -> Any: ...
    def modes(self) -> Modes: ...
    def generalized_load(self, wrench: Vector) -> np.ndarray: ...


@dataclass(frozen=True)
class StaticResult:
    """Static response to a wrench at O.

    Attributes
    ----------
    delta : ndarray (6,)
        Platform displacement ``[θ; δ]`` at O (rad, m).
    coordinates : ndarray (n,)
        Generalised coordinates ``q`` (eq. 20).
    chain_wrenches : dict
        Chain name → wrench ``[F; M]`` at O carried by each elastic chain (N, N·m).
    rigid_reaction : ndarray (6,) or None
        With rigid chains, the wrench they carry together, ``F − Σ F_elastic`` (eq. 16); with one
        rigid chain it is that chain's wrench ``F_D``.
    joint_motions : dict
        Chain name → joint coordinates ``ξ`` (eq. 24), in the chain's coordinate order.
    """

    delta: np.ndarray
    coordinates: np.ndarray
    chain_wrenches: dict
    joint_motions: dict
    rigid_reaction: np.ndarray | None = None

    def to_dict(self) -> dict:
        """JSON-ready dictionary."""
        return {
            "delta": dict(zip(DELTA_LABELS, map(float, self.delta), strict=True)),
            "coordinates": [float(v) for v in self.coordinates],
            "chain_wrenches": {k: [float(x) for x in v] for k, v in self.chain_wrenches.items()},
            "joint_motions": {k: [float(x) for x in v] for k, v in self.joint_motions.items()},
            "rigid_reaction": None if self.rigid_reaction is None else [float(x) for x in self.rigid_reaction],
        }


def _solve_unit(model: StaticModel, F: np.ndarray) -> np.ndarray:
    """``q`` for the wrench ``F`` (``|F| ≤ 1``) by modal superposition, ``q = Σ φ_j φ_jᵀ U_rᵀηF / p_j²``.

    The mass-normalised shapes and eigenpulsations come from the factored Jacobi SVD (see
    :func:`vibmodel.mechanics.modes.modes`), which keeps every ``p_j`` to high relative accuracy; a
    Cholesky factorisation of the assembled ``K_r = G Gᵀ`` would lose the soft directions of a
    platform whose chains differ in stiffness by more than ~1e16 (and fail outright).
    """
    md = model.modes()
    p = md.eigenpulsations
    g = md.shapes.T @ model.generalized_load(F)
    return md.shapes @ ((g / p) / p)


def _mechanism_error(model: StaticModel) -> MechanismError:
    """The error naming each zero-stiffness motion of ``model`` by its non-negligible components
    (scaled to a largest entry of 1)."""
    free = "; ".join(
        "[" + ", ".join(f"{lab}={v:+.3g}" for lab, v in zip(DELTA_LABELS, z / np.max(np.abs(z)), strict=True) if abs(v) > 1e-9) + "]"
        for z in model.mechanism.T)
    return MechanismError(f"the platform is a mechanism with {model.mechanism_dof} free motion(s): {free}",
                          free_motions=np.array(model.mechanism))


def _chain_wrenches(model: StaticModel, delta: np.ndarray, s: float) -> list[tuple[str, np.ndarray]]:
    """``(name, wrench)`` of each elastic chain in order: ``η K_chain Δ`` (N, N·m), evaluated on ``Δ / s`` and
    scaled back by ``s``."""
    return [(chain.name, s * (ETA @ (S @ (delta / s))))
            for chain, S in zip(model.platform.chains, model.chain_stiffness, strict=True) if S is not None]


def _joint_motions(model: StaticModel, q: np.ndarray, delta: np.ndarray, s: float) -> dict:
    """Each chain's joint motions (rad, m), evaluated on ``q / s`` or ``Δ / s`` and scaled back by ``s``."""
    if model.struts is None:
        return {c.name: s * c.joint_motions(delta / s) for c in model.platform.chains}
    # springs in the joints: the assembly's own static recovery
    return {c.name: s * (X @ (q / s)) for c, X in zip(model.platform.chains, model.struts.joint_recovery, strict=True)}


def static(model: StaticModel, wrench: Vector) -> StaticResult:
    """Static displacement under the wrench ``F = [FX FY FZ MX MY MZ]`` at O (eqs. 20–22).

    Raises
    ------
    MechanismError
        If the model has zero-stiffness motions (they are named in the message).
    InputError
        If ``wrench`` is not 6 finite numbers.
    """
    F = np.asarray(wrench, dtype=float)
    if F.shape != (6,) or not np.all(np.isfinite(F)):
        raise InputError("wrench", f"must be 6 finite numbers [FX FY FZ MX MY MZ], got {np.ravel(F).tolist()}")
    if model.mechanism_dof:
        raise _mechanism_error(model)
    # linear in F: solve for F / s (s its largest entry) and scale back, so that a wrench of 1e308
    # either gives representable results or a clear error, never inf − inf = NaN
    s = float(np.max(np.abs(F))) or 1.0
    with np.errstate(over="ignore", invalid="ignore"):
        q = s * _solve_unit(model, F / s)
        delta = model.U @ q
        named = _chain_wrenches(model, delta, s)
        wrenches = dict(named)
        total = sum((w for _, w in named), np.zeros(6))   # every chain's, even one whose name another repeats
        reaction = F - total if model.platform.rigid_chains() else None
        joints = _joint_motions(model, q, delta, s)
    parts = [q, delta, *wrenches.values(), *joints.values()] + ([] if reaction is None else [reaction])
    if not all(np.all(np.isfinite(a)) for a in parts):
        raise InputError("wrench", f"gives displacements or chain wrenches beyond the double range "
                                   f"(largest entry {s:.3g}); scale the load down")
    return StaticResult(delta, q, wrenches, joints, reaction)
