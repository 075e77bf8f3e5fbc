"""The result of a controller design and its final numpy check (shared by every structure)."""
from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import control
import numpy as np

from vibmodel.errors import InputError

from .closedloop import closed_loop, closed_loop_matrices
from .nlp import Matrices, h2_norm, min_damping_ratio, peak_force_bound
from .plant import Plant


@dataclass(frozen=True)
class Design:
    """Result of :func:`controllers.design` or :func:`controllers.h2_design`.

    Attributes
    ----------
    controller : control.StateSpace
        Inputs the measurements, outputs the actuator forces ``u_*`` (named).
    structure, objective : str
    gains : dict
        Decentralised gains ``g_i`` (N·s/m), or the matrices (``K`` or ``Ac Bc Cc Dc``) as lists.
    min_damping_ratio : float
        Smallest closed-loop damping ratio over the design plants (from the eigenvalues).
    certificate : float
        The damping ratio the optimiser certified (min-damping: the achieved one; h2: the constraint).
    h2 : tuple
        H2 norm of disturbance → performance for each design plant.
    peak_force : tuple
        ``û_i`` (N) for the nominal plant, steady-state bound under the loads (NaN without loads).
    iterations : int
        IPOPT iterations (all solves of the design).
    solve_time : float
        Whole design time, s.
    status : str
        IPOPT's return status of the last solve, with a note on what was returned.
    initial_min_damping : float
        ζ_min of the start.
    success : bool or None
        IPOPT reported success on the returned solve (None: several solves, see ``status``).
    """

    controller: control.StateSpace
    structure: str
    objective: str
    gains: dict
    min_damping_ratio: float
    certificate: float
    h2: tuple
    peak_force: tuple
    iterations: int
    solve_time: float
    status: str
    initial_min_damping: float = 0.0
    success: bool | None = None

    def to_dict(self) -> dict:
        """JSON-ready dictionary (controller matrices as nested lists)."""
        K = self.controller
        return dict(structure=self.structure, objective=self.objective, gains=self.gains,
                    min_damping_ratio=self.min_damping_ratio, certificate=self.certificate,
                    h2=list(self.h2), peak_force=list(self.peak_force), iterations=self.iterations,
                    solve_time=self.solve_time, status=self.status, success=self.success,
                    initial_min_damping=self.initial_min_damping,
                    controller=dict(A=np.asarray(K.A).tolist(), B=np.asarray(K.B).tolist(),
                                    C=np.asarray(K.C).tolist(), D=np.asarray(K.D).tolist(),
                                    inputs=list(K.input_labels), outputs=list(K.output_labels)))

    def plot(self, plant: Plant, ax: Any = None) -> Any:
        """Closed-loop poles of ``plant`` with this controller in the s-plane (returns the axes)."""
        import matplotlib.pyplot as plt
        ax = ax or plt.figure().gca()
        ev = np.linalg.eigvals(np.asarray(closed_loop(plant, self.controller).A))
        ax.plot(ev.real, ev.imag, "x")
        ax.set_xlabel("Re s (1/s)")
        ax.set_ylabel("Im s (1/s)")
        ax.grid(True)
        return ax


def static_controller(K: np.ndarray, measurements: Sequence[str], controls: Sequence[str]) -> control.StateSpace:
    """The named static gain ``u = −K y`` as a state space without states."""
    return control.ss(np.zeros((0, 0)), np.zeros((0, len(measurements))), np.zeros((len(controls), 0)),
                      -np.asarray(K, dtype=float), inputs=list(measurements), outputs=list(controls), name="controller")


def controller_ss(mats: Matrices, measurements: Sequence[str], controls: Sequence[str]) -> control.StateSpace:
    """``(A_c, B_c, C_c, D_c)`` as a named ``control.StateSpace`` (states ``xc_0 …``)."""
    Ac, Bc, Cc, Dc = (np.asarray(m, dtype=float) for m in mats)
    nc = Ac.shape[0]
    if not nc:
        return static_controller(-Dc, measurements, controls)
    return control.ss(Ac, Bc, Cc, Dc, inputs=list(measurements), outputs=list(controls),
                      states=[f"xc_{i}" for i in range(nc)], name="controller")


@dataclass(frozen=True)
class Outcome:
    """What an optimiser hands to :func:`finish`: the controller, its gains and IPOPT's report."""

    mats: Matrices
    gains: dict
    iterations: int
    status: str
    initial_min_damping: float
    certificate: float | None = None
    success: bool | None = None


def finish(plant: Any, Ps: Sequence[dict], meas: Sequence[str], structure: str, objective: str, loads: Any,
           out: Outcome, t0: float) -> Design:
    """Check the final controller with numpy on every plant and wrap it in a :class:`Design`."""
    zetas, h2s = [], []
    for P in Ps:
        Acl, Bcl, Czcl, _, _, _ = closed_loop_matrices(P, *out.mats)
        zetas.append(min_damping_ratio(Acl))
        h2s.append(h2_norm(Acl, Bcl, Czcl) if np.max(np.linalg.eigvals(Acl).real) < 0 else float("inf"))
    if min(zetas) <= 0:
        raise InputError("design", f"the optimised controller does not stabilise every plant (IPOPT: {out.status})")
    Acl, Bcl, _, _, Cu, Du = closed_loop_matrices(Ps[0], *out.mats)
    fpk = peak_force_bound(Acl, Bcl, Cu, Du, plant.disturbances, loads) if loads is not None else \
        np.full(Cu.shape[0], np.nan)
    cert = float(min(zetas)) if out.certificate is None else float(out.certificate)
    return Design(controller_ss(out.mats, meas, plant.controls), structure, objective, out.gains, float(min(zetas)),
                  cert, tuple(h2s), tuple(float(v) for v in fpk), int(out.iterations), time.perf_counter() - t0,
                  out.status, float(out.initial_min_damping), out.success)
