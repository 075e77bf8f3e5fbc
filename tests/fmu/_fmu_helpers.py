"""Shared fixtures: a lightly damped 6-DOF (12-state) mechanical system and its FMUs."""
from __future__ import annotations

import numpy as np
import control

import fmu

DOF = ("X", "Y", "Z", "RX", "RY", "RZ")


def mechanical_system(seed: int = 7, zeta: float = 0.01) -> control.StateSpace:
    """Random SPD mass and stiffness, modal damping ``zeta``; inputs F_*, outputs q_* and a_X."""
    rng = np.random.default_rng(seed)
    L = rng.normal(size=(6, 6))
    M = L @ L.T + 6 * np.eye(6)
    R = rng.normal(size=(6, 6))
    K = 400.0 * (R @ R.T + 6 * np.eye(6))
    # damping matrix with modal damping zeta: Cd = M Phi diag(2 zeta w) Phi^T M (mass-normalised modes)
    lam, V = np.linalg.eig(np.linalg.solve(M, K))
    V = np.real(V)
    V = V / np.sqrt(np.einsum("ij,jk,ki->i", V.T, M, V))
    w = np.sqrt(np.real(lam))
    Minv = np.linalg.inv(M)
    Cd = M @ V @ np.diag(2 * zeta * w) @ V.T @ M
    A = np.block([[np.zeros((6, 6)), np.eye(6)], [-Minv @ K, -Minv @ Cd]])
    B = np.vstack([np.zeros((6, 6)), Minv])
    C = np.vstack([np.hstack([np.eye(6), np.zeros((6, 6))]), A[6:7]])   # positions and acceleration a_X
    D = np.vstack([np.zeros((6, 6)), B[6:7]])
    return control.ss(A, B, C, D, inputs=[f"F_{d}" for d in DOF],
                      outputs=[f"q_{d}" for d in DOF] + ["a_X"],
                      states=[f"q_{d}" for d in DOF] + [f"v_{d}" for d in DOF], name="six_dof")


def units_for(sys: control.StateSpace) -> dict[str, str]:
    units = {f"F_{d}": ("N" if not d.startswith("R") else "N.m") for d in DOF}
    units.update({f"q_{d}": ("m" if not d.startswith("R") else "rad") for d in DOF})
    units.update({f"v_{d}": ("m/s" if not d.startswith("R") else "rad/s") for d in DOF})
    units["a_X"] = "m/s2"
    return units


