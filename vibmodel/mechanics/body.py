r"""The rigid solid (the platform, "shell"): mass, inertia tensor, centre of mass."""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .screws import Vector


@dataclass(frozen=True)
class Body:
    """Rigid solid.

    Attributes
    ----------
    mass : float
        kg.
    inertia : tuple of 3 tuples
        Central inertia tensor ``J_c`` (3×3, about the centre of mass, axes of OXYZ), kg·m².
    centre : tuple of 3 floats
        Centre of mass ``c`` in OXYZ, m.
    """

    mass: float
    inertia: tuple
    centre: tuple = (0.0, 0.0, 0.0)

    @classmethod
    def from_principal(cls, mass: float, moments: Vector, centre: Vector = (0.0, 0.0, 0.0)) -> Body:
        """Body with a diagonal central inertia ``diag(moments)``."""
        J = np.diag(np.asarray(moments, dtype=float))
        return cls(float(mass), tuple(map(tuple, J)), tuple(map(float, centre)))

    def mass_matrix(self) -> np.ndarray:
        r"""Symmetric screw mass matrix ``ηM`` at O.

        ``ηM = [[J_c − m S², m S], [−m S, m I3]]`` with ``S = skew(c)``, from the kinetic energy with
        ``v_c = δ̇ − S θ̇``; it reduces to the paper's ``diag(J, m I3)`` when ``c = 0``.
        """
        m = float(self.mass)
        c = self.centre
        if at_positive_origin(c):           # the usual centred body
            return _centred_mass_matrix(m, self.inertia)
        return np.array(mass_matrix_entries(m, self.inertia, tuple(float(v) for v in c)), dtype=float)


def at_positive_origin(c: Vector) -> bool:
    """The point ``c`` (3 numbers, m) is (+0, +0, +0) to the bit (``== 0`` alone admits −0.0)."""
    return not any(c) and math.copysign(3.0, c[0]) + math.copysign(2.0, c[1]) + math.copysign(1.0, c[2]) == 6.0


def _centred_mass_matrix(m: float, J: Any) -> np.ndarray:
    r""":func:`mass_matrix_entries` ``(m, J, (+0, +0, +0))`` as an array, written out: with every coordinate
    +0.0 each term of the general expressions reduces to ``z = m·0`` (``J_ii + m (|c|² − c_i²)``),
    ``zz = z·0`` (``J_ij − m c_i c_j``), ``z`` (``m c_k``) or ``nz = (−m)·0`` (``−m c_k``) — the same
    operations on the same floats, so the same bits (signed zeros, and NaN for a non-finite mass, included)."""
    (j00, j01, j02), (j10, j11, j12), (j20, j21, j22) = J
    z = m * 0.0
    zz, nz = z * 0.0, -m * 0.0
    M = np.array([j00 + z, j01 - zz, j02 - zz, 0.0, nz, z,
                  j10 - zz, j11 + z, j12 - zz, z, 0.0, nz,
                  j20 - zz, j21 - zz, j22 + z, nz, z, 0.0,
                  0.0, z, nz, m, 0.0, 0.0,
                  nz, 0.0, z, 0.0, m, 0.0,
                  z, nz, 0.0, 0.0, 0.0, m], dtype=float)
    M.shape = (6, 6)                  # in place (a flat list converts faster than nested ones; M owns its data)
    return M


def mass_matrix_entries(m: Any, J: Any, c: Any) -> list[list[Any]]:
    r"""The 36 entries (rows of 6) of the screw mass matrix ``ηM`` at O of :meth:`Body.mass_matrix`.

    ``ηM = [[J_c − m S², m S], [−m S, m I3]]``, ``S = skew(c)``: mass ``m`` (kg), central inertia ``J``
    (3 rows of 3, kg·m²), centre ``c`` (3, m). Plain products and sums, so floats or symbolic (CasADi)
    scalars pass through (the parametric FMU builds its mass matrix with this same function).
    """
    c0, c1, c2 = c
    (j00, j01, j02), (j10, j11, j12), (j20, j21, j22) = J
    cc = c0 * c0 + c1 * c1 + c2 * c2
    # J − m S² = J + m (|c|² I − c cᵀ); m S with S v = c × v
    return [
        [j00 + m * (cc - c0 * c0), j01 - m * c0 * c1, j02 - m * c0 * c2, 0.0, -m * c2, m * c1],
        [j10 - m * c1 * c0, j11 + m * (cc - c1 * c1), j12 - m * c1 * c2, m * c2, 0.0, -m * c0],
        [j20 - m * c2 * c0, j21 - m * c2 * c1, j22 + m * (cc - c2 * c2), -m * c1, m * c0, 0.0],
        [0.0, m * c2, -m * c1, m, 0.0, 0.0],
        [-m * c2, 0.0, m * c0, 0.0, m, 0.0],
        [m * c1, -m * c0, 0.0, 0.0, 0.0, m],
    ]
