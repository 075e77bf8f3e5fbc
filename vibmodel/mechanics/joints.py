r"""Kinematic joints and the unit screws of the motions they release (eq. 11).

A joint at point ``P`` releasing a rotation about the unit axis ``a`` contributes the displacement
screw ``[a; P × a]`` at O; a translation along ``a`` contributes ``[0; a]``.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .screws import frame_from_x, unit_floats

#: joint type -> (rotations, translations) it releases
JOINT_TYPES = {
    "spherical": (3, 0),
    "revolute": (1, 0),
    "prismatic": (0, 1),
    "cylindrical": (1, 1),
    "universal": (2, 0),
    "planar": (1, 2),
    "flexure": (3, 3),
    "clamped": (0, 0),
}


#: joint type -> names of its released coordinates (rotations ``theta…`` in rad, translations ``delta…`` in m)
_LABELS = {
    "spherical": ("theta_x", "theta_y", "theta_z"),
    "revolute": ("theta",),
    "prismatic": ("delta",),
    "cylindrical": ("theta", "delta"),
    "universal": ("theta_1", "theta_2"),
    "planar": ("theta_n", "delta_1", "delta_2"),
    "flexure": ("theta_x", "theta_y", "theta_z", "delta_x", "delta_y", "delta_z"),
    "clamped": (),
}


@dataclass(frozen=True, slots=True)
class Joint:
    """A joint of a chain.

    Attributes
    ----------
    type : str
        One of :data:`JOINT_TYPES`.
    at : tuple of 3 floats
        A point of the joint (on its axis), m.
    axes : tuple of 3-tuples
        Unit directions: spherical — three axes (default the global axes); revolute, prismatic,
        cylindrical — one ``axis``; universal — two; planar — one (the normal); clamped — none.
    name : str or None
        Label used in coordinate names (default ``j<index>`` in its chain).
    stiffness : tuple
        Springs on the released freedoms, in the order of :meth:`coordinate_labels` (N·m/rad for
        rotations, N/m for translations): ``()`` none (the ideal joint), one float (the same value on
        every freedom: a spherical joint's ``k·I₃``), one float per freedom, or (flexure only) six rows
        of six floats, a symmetric matrix about the joint centre in its own frame. A zero entry
        leaves that freedom released.
    damping : tuple
        Viscous dampers on the same freedoms, same shapes (N·m·s/rad, N·s/m).

    A ``flexure`` releases all six relative motions of its own frame (``axes``: the flexure axis
    first, optionally a hint for its local y; default the global axes), each held by its stiffness.
    """

    type: str
    at: tuple
    axes: tuple = ()
    name: str | None = None
    stiffness: tuple = ()
    damping: tuple = ()

    def __post_init__(self) -> None:
        if self.type not in JOINT_TYPES:
            raise ValueError(f"unknown joint type {self.type!r}; expected one of {sorted(JOINT_TYPES)}")

    def screws(self) -> np.ndarray:
        """Released unit screws at O, shape ``(6, n)`` (eq. 11's ``U_J = T_J u_J``)."""
        cols = self.screw_columns()
        return np.array(cols, dtype=float).T.reshape(6, len(cols))

    def screw_columns(self) -> list[tuple[float, float, float, float, float, float]]:
        """The columns of :meth:`screws` as 6-tuples of floats: ``[a; P × a]`` for each released
        rotation about the unit axis ``a``, ``[0; a]`` for each translation (no arrays: the
        assembly's hot path)."""
        p0, p1, p2 = (float(v) for v in self.at)
        rot, tra = self._directions()
        cols = [(a0, a1, a2, p1 * a2 - p2 * a1, p2 * a0 - p0 * a2, p0 * a1 - p1 * a0) for a0, a1, a2 in rot]
        return cols + [(0.0, 0.0, 0.0, t0, t1, t2) for t0, t1, t2 in tra]

    def coordinate_labels(self) -> list[str]:
        """Names of the released coordinates (rad for rotations, m for translations)."""
        return list(_LABELS[self.type])

    def coordinate_units(self) -> list[str]:
        """SI units of :meth:`coordinate_labels`."""
        return ["rad" if lab.startswith("theta") else "m" for lab in self.coordinate_labels()]

    def _directions(self) -> tuple[list[tuple[float, float, float]], list[tuple[float, float, float]]]:
        axes = [unit_floats(a, f"{self.type} joint axis") for a in self.axes]
        if self.type == "spherical":
            return (axes if axes else [(1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)]), []
        if self.type == "revolute":
            return axes[:1], []
        if self.type == "prismatic":
            return [], axes[:1]
        if self.type == "cylindrical":
            return axes[:1], axes[:1]
        if self.type == "universal":
            return axes[:2], []
        if self.type == "planar":
            R = frame_from_x(axes[0])
            return [tuple(R[:, 0])], [tuple(R[:, 1]), tuple(R[:, 2])]
        if self.type == "flexure":
            if not axes:
                frame = [(1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)]
            else:
                R = frame_from_x(axes[0], axes[1] if len(axes) > 1 else None)
                frame = [tuple(R[:, k]) for k in range(3)]
            return frame, frame
        return [], []

    def freedoms(self) -> int:
        """Number of released freedoms (columns of :meth:`screws`)."""
        rot, tra = JOINT_TYPES[self.type]
        return rot + tra

    def is_sprung(self) -> bool:
        """True when the joint has a non-zero spring or damper on some freedom."""
        return any(np.any(np.asarray(v, dtype=float) != 0.0) for v in (self.stiffness, self.damping) if len(v))

    def spring_matrix(self) -> np.ndarray:
        """Symmetric spring matrix on the joint coordinates, ``(n, n)``, SI (see ``stiffness``)."""
        return joint_matrix(self.stiffness, self.freedoms())

    def damper_matrix(self) -> np.ndarray:
        """Symmetric damper matrix on the joint coordinates, ``(n, n)``, SI (see ``damping``)."""
        return joint_matrix(self.damping, self.freedoms())

    @staticmethod
    def expected_axes(joint_type: str) -> tuple[int, ...]:
        """Admissible numbers of axes for a joint type (spherical: 0 or 3)."""
        return {"spherical": (0, 3), "revolute": (1,), "prismatic": (1,), "cylindrical": (1,),
                "universal": (2,), "planar": (1,), "flexure": (0, 1, 2), "clamped": (0,)}[joint_type]


def joint_matrix(values: tuple, n: int) -> np.ndarray:
    """The ``(n, n)`` matrix of a joint's ``stiffness`` or ``damping`` field: zero for ``()``, ``v·I`` for
    one number, ``diag(v)`` for ``n`` numbers, the matrix itself for ``n`` rows of ``n`` (symmetrised)."""
    if len(values) == 0:
        return np.zeros((n, n))
    a = np.asarray(values, dtype=float)
    if a.ndim == 1 and a.size == 1:
        return float(a[0]) * np.eye(n)
    if a.shape == (n,):
        return np.diag(a)
    if a.shape == (n, n):
        return 0.5 * (a + a.T)
    raise ValueError(f"joint stiffness/damping must be one number, {n} numbers or {n}×{n}, got shape {a.shape}")
