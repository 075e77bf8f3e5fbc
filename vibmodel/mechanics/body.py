r"""The rigid solid (the platform, "shell"): mass, inertia tensor, centre of mass."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .screws import Vector, skew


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
        m = self.mass
        S = skew(self.centre)
        J = np.asarray(self.inertia, dtype=float)
        return np.block([[J - m * S @ S, m * S], [-m * S, m * np.eye(3)]])
