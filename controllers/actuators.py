r"""Actuators and sensors of the hung solid (issue 5).

Two kinds of actuator:

* :class:`JointActuator` — a generalised force on one released coordinate ``ξ_a`` of a chain's
  joint (e.g. the paper's prismatic joints ``B_i``), optionally with its own parallel stiffness
  ``k_a`` and viscous damping ``c_a`` (a real strut).
* :class:`PointActuator` — a force on the solid at a point along a direction.

Sign conventions (SI units). ``u > 0`` is the actuator force that *extends* its joint coordinate
(does positive work on ``dξ_a``). The force transmitted through the joint along its screw is
``f = U_aᵀ w = k_a ξ_a + c_a ξ̇_a − u`` (``w = ηF``, the wrench applied by the solid to the chain,
force first), so a free joint (``k_a = c_a = 0``) carries exactly ``f = −u`` — the issue's
``Uᵀ η F = τ`` with ``τ = −u``.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from vibmodel.errors import InputError
from vibmodel.mechanics.chains import signal_name
from vibmodel.mechanics.screws import point_wrench, skew


@dataclass(frozen=True)
class JointActuator:
    """Force actuator on a released joint coordinate of a chain.

    Attributes
    ----------
    chain : str or int
        Chain name (e.g. ``"A1B1C1"``) or 1-based index.
    joint : str
        Joint name within the chain (e.g. ``"B1"``).
    component : int
        Which released coordinate of the joint (0 for one-coordinate joints).
    stiffness : float
        Parallel stiffness ``k_a`` of the strut, N/m (or N·m/rad for a rotation), ≥ 0.
    damping : float
        Parallel viscous damping ``c_a``, N·s/m (or N·m·s/rad), ≥ 0. With ``c_a > 0`` the
        coordinate gets a first-order state; with ``c_a = 0`` it is condensed statically (exact).
    name : str or None
        Actuator name (default: the joint name); signals are ``u_<name>``, ``xi_<name>`` …
    """

    chain: Any
    joint: str
    component: int = 0
    stiffness: float = 0.0
    damping: float = 0.0
    name: str | None = None

    @property
    def label(self) -> str:
        """The actuator's signal-safe name."""
        return signal_name(self.name or str(self.joint))


@dataclass(frozen=True)
class PointActuator:
    """Force actuator on the solid at ``point`` (m, in OXYZ) along ``direction`` (normalised)."""

    name: str
    point: tuple[float, ...]
    direction: tuple[float, ...]

    @property
    def label(self) -> str:
        """The actuator's signal-safe name."""
        return signal_name(self.name)

    def unit_direction(self) -> np.ndarray:
        """Unit direction of the force (raises InputError when zero)."""
        d = np.asarray(self.direction, dtype=float)
        n = float(np.linalg.norm(d))
        if d.shape != (3,) or not np.isfinite(n) or n == 0.0:
            raise InputError(f"actuators.{self.name}.direction", f"must be a non-zero 3-vector, got {self.direction!r}")
        return d / n

    def wrench(self) -> np.ndarray:
        """Wrench at O per newton of ``u`` (eq. 27 form ``[f; P × f]``)."""
        return point_wrench(self.unit_direction(), np.asarray(self.point, dtype=float))

    def point_map(self) -> np.ndarray:
        """Row ``r`` with ``r · Δ`` = displacement of the point along the direction (m)."""
        P = np.asarray(self.point, dtype=float)
        return self.unit_direction() @ np.hstack([-skew(P), np.eye(3)])


def resolve_chain(platform: Any, chain: Any) -> int:
    """0-based index of ``chain`` (name or 1-based index) in ``platform.chains``; InputError if absent."""
    names = [c.name for c in platform.chains]
    if isinstance(chain, (int, np.integer)) and not isinstance(chain, bool):
        if 1 <= int(chain) <= len(names):
            return int(chain) - 1
        raise InputError("actuators.chain", f"chain index must be 1..{len(names)}, got {chain}")
    if chain in names:
        return names.index(chain)
    raise InputError("actuators.chain", f"unknown chain {chain!r}; the platform has {names}")


def joint_column(platform: Any, act: JointActuator) -> tuple[int, int]:
    """``(chain index, column of the chain's U)`` actuated by ``act``; InputError on unknown names."""
    ci = resolve_chain(platform, act.chain)
    chain = platform.chains[ci]
    col = 0
    for j in chain.joints:
        n = j.screws().shape[1]
        if j.name == act.joint:
            if not (0 <= int(act.component) < n):
                raise InputError(f"actuators.{act.label}.component",
                                 f"joint {act.joint!r} has {n} released coordinate(s), got component {act.component}")
            return ci, col + int(act.component)
        col += n
    known = [j.name for j in chain.joints]
    raise InputError(f"actuators.{act.label}.joint",
                     f"unknown joint {act.joint!r} in chain {chain.name!r}; its joints are {known}")


def prismatic_actuators(platform: Any, stiffness: float = 0.0, damping: float = 0.0) -> tuple:
    """One :class:`JointActuator` on every prismatic joint of the elastic chains (the paper's ``B_i``)."""
    acts = []
    for c in platform.chains:
        if c.rigid:
            continue
        for j in c.joints:
            if j.type == "prismatic":
                acts.append(JointActuator(c.name, j.name, 0, stiffness, damping))
    if not acts:
        raise InputError("actuators", "the platform has no prismatic joint in an elastic chain")
    return tuple(acts)
