"""Shared fixtures: a lightly damped 6-DOF (12-state) mechanical system and its FMUs."""
from __future__ import annotations

import control
import numpy as np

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




def zoh_reference(sys: control.StateSpace, x0: np.ndarray, u: np.ndarray, h: float) -> np.ndarray:
    """Outputs sampled like fmpy's co-simulation: y[0] = C x0 + D u0, y[k+1] = C x[k+1] + D u[k].

    Exact ZOH via ``scipy.linalg.expm`` of the augmented matrix [[A, B], [0, 0]] h.
    """
    from scipy.linalg import expm

    A, B, C, D = (np.asarray(M, dtype=float) for M in (sys.A, sys.B, sys.C, sys.D))
    n, m = B.shape
    M = np.zeros((n + m, n + m))
    M[:n, :n], M[:n, n:] = A * h, B * h
    E = expm(M)
    Phi, Gam = E[:n, :n], E[:n, n:]
    x = np.array(x0, dtype=float)
    ys = [C @ x + D @ u[0]]
    for k in range(len(u) - 1):
        x = Phi @ x + Gam @ u[k]
        ys.append(C @ x + D @ u[k])
    return np.array(ys)


def structured_input(t: np.ndarray, u: np.ndarray, names: list[str]) -> np.ndarray:
    dtype = [("time", float)] + [(n, float) for n in names]
    return np.array([tuple([ti, *ui]) for ti, ui in zip(t, u, strict=True)], dtype=dtype)


def piecewise_constant_inputs(n_steps: int, m: int, seed: int = 3) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return rng.normal(scale=10.0, size=(n_steps + 1, m))
