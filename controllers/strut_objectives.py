r"""Closed loops of the strut structures with their inputs and outputs: transmissibility, compliance, H2.

The closed loop of :func:`controllers.root_locus.closed_loop_matrix` with disturbance columns:
the plant ``ẋ = A x + B_u u + B_d d``, the sensor ``y = C_y x + D_yu u + D_yd d`` and the controller
``ẋ_c = A_c x_c + B_c y``, ``u = C_c x_c + D_c y`` give, with ``E = I − D_c D_yu`` and
``u = F_x x + F_c x_c + F_d d`` (``F_• = E⁻¹ D_c …``, ``F_c = E⁻¹ C_c``),

    ẋ = (A + B_u F_x) x + B_u F_c x_c + (B_d + B_u F_d) d,
    ẋ_c = B_c (C_y + D_yu F_x) x + (A_c + B_c D_yu F_c) x_c + B_c (D_yd + D_yu F_d) d.

Disturbances (SI): a wrench at ``O`` (``F_X … M_Z``, N and N·m) and a rigid base motion. The base
enters as its acceleration twist ``Δ̈_b`` (the plant's coordinates are relative to the base) and, for
the ``inertial`` structure only, as its velocity ``V_b`` in the sensor (``v_a`` is absolute:
``J (U q̇ + V_b)``). At ``s = jω``, ``Δ̈_b = −ω² Δ_b`` and ``V_b = jω Δ_b``, so the transmissibility
from base to platform motion is ``T(jω) = I + U Q(jω)``, ``Q`` the response of ``q`` per ``Δ_b``.

Scalar figures are dimensionless or in one unit by a length ``L`` (the mean distance of the strut
platform ends from ``O``, m): rotations are measured as ``L θ`` and moments as ``M/L``, i.e. the
6 × 6 matrices are compared as ``S T S⁻¹`` with ``S = diag(L, L, L, 1, 1, 1)``.

* **transmissibility** objective: the peak over a band of ``σ_max(S T(jω) S⁻¹)`` (dimensionless);
* **h2** objective: the H2 norm from the wrench (moments ``/L``) to the platform velocity twist
  (rotations ``× L``), (m/s)/N·√s, normalised by the open loop's. Velocity, not displacement: pure IFF
  leaves zero-frequency poles (the lost static stiffness) whose displacement never returns, while
  their velocity decays; those poles are unobservable in the velocity and are left out (modal
  Lyapunov solution).
"""
from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np
import scipy.linalg as sla

from vibmodel.errors import InputError
from vibmodel.mechanics.screws import ETA

from .root_locus import controller_matrices, measurement
from .struts import StrutPlant

BASE_PREFIX = "base_"
OBJECTIVES = ("min-damping", "h2", "transmissibility")


@dataclass(frozen=True)
class LoopIO:
    """Closed loop ``ẋ = A x + B_w w + B_a Δ̈_b + B_v V_b`` with the platform rows ``C_q`` (``U q``) and
    ``C_v`` (``U q̇``); ``B_a``/``B_v`` are None when the plant has no base inputs."""

    A: np.ndarray
    Bw: np.ndarray
    Ba: np.ndarray | None
    Bv: np.ndarray | None
    Cq: np.ndarray
    Cv: np.ndarray


def length_scale(plant: StrutPlant) -> float:
    """``L`` (m): the mean distance of the struts' platform ends from ``O`` (1 m if they sit at ``O``)."""
    J = plant.J
    r = float(np.mean(np.linalg.norm(J[:, :3], axis=1))) if J.size else 0.0
    return r if r > 0 else 1.0


def base_columns(plant: StrutPlant) -> np.ndarray | None:
    """The generalised load per unit base acceleration (n × 6), or None without base inputs."""
    idx = [i for i, d in enumerate(plant.disturbances) if d.startswith(BASE_PREFIX)]
    return plant.G[:, idx] if len(idx) == 6 else None


def _closed(plant: StrutPlant, meas: str, ctrl: tuple,
            cols: list[tuple[np.ndarray, np.ndarray]]) -> tuple[np.ndarray, list[np.ndarray]]:
    """``A_cl`` and, for each ``(B_d, D_yd)``, the closed-loop input matrix (module docstring); ``meas`` the
    sensor key of :attr:`StrutPlant.matrices`, ``ctrl`` the controller's ``(A_c, B_c, C_c, D_c)``."""
    m = plant.matrices
    A, Bu = m["A"], m["Bu"]
    Cy, Dyu = m[meas]
    Ac, Bc, Cc, Dc = ctrl
    E = np.eye(Dc.shape[0]) - Dc @ Dyu
    Fx, Fc = np.linalg.solve(E, Dc @ Cy), np.linalg.solve(E, Cc)
    Acl = np.block([[A + Bu @ Fx, Bu @ Fc], [Bc @ (Cy + Dyu @ Fx), Ac + Bc @ Dyu @ Fc]])
    out = []
    for Bd, Dyd in cols:
        Fd = np.linalg.solve(E, Dc @ Dyd)
        out.append(np.vstack([Bd + Bu @ Fd, Bc @ (Dyd + Dyu @ Fd)]))
    return Acl, out


def controller_key(K: control.StateSpace, plant: StrutPlant) -> tuple[str, tuple]:
    """``(sensor key, (A_c, B_c, C_c, D_c))`` of a named controller reading ``N_*``, ``v_*`` or ``va_*``."""
    ins = tuple(K.input_labels)
    keys = {plant.forces: "N", plant.rates: "v", plant.absolute_rates: "a"}
    if ins not in keys or tuple(K.output_labels) != plant.controls:
        raise InputError("controller", f"must read {list(plant.forces)}, {list(plant.rates)} or "
                         f"{list(plant.absolute_rates)} and drive {list(plant.controls)}, got {list(ins)}")
    nx, na = K.nstates, len(ins)
    mats = (np.asarray(K.A, dtype=float).reshape(nx, nx), np.asarray(K.B, dtype=float).reshape(nx, na),
            np.asarray(K.C, dtype=float).reshape(na, nx), np.asarray(K.D, dtype=float).reshape(na, na))
    return keys[ins], mats


def loop_io(plant: StrutPlant, structure: str | None, gain: float = 0.0, corner: float | None = None,
            controller: control.StateSpace | None = None) -> LoopIO:
    """:class:`LoopIO` of ``plant`` under ``structure`` (None: the open loop, unless ``controller``, any named
    controller on the strut sensors, is given)."""
    n = plant.mass.shape[0]
    cho = sla.cho_factor(plant.mass)
    U = np.asarray(plant.model.U)
    lift = lambda G: np.vstack([np.zeros((n, G.shape[1])), sla.cho_solve(cho, G)])  # noqa: E731
    na = len(plant.actuators)
    cols = [(lift(U.T @ ETA), np.zeros((na, 6)))]
    Gb = base_columns(plant)
    if Gb is not None:
        cols += [(lift(Gb), np.zeros((na, 6))), (np.zeros((2 * n, 6)), plant.J)]
    if structure is None and controller is None:
        A = plant.matrices["A"]
        mats = [c[0] for c in cols]
    else:
        key, ctrl = controller_key(controller, plant) if controller is not None else \
            (measurement(str(structure)), controller_matrices(plant, str(structure), gain, corner))
        if key != "a" and Gb is not None:
            cols[-1] = (cols[-1][0], np.zeros((na, 6)))     # only the geophone sees the base velocity
        A, mats = _closed(plant, key, ctrl, cols)
    nx = A.shape[0]
    Cq = np.zeros((6, nx))
    Cv = np.zeros((6, nx))
    Cq[:, :n], Cv[:, n:2 * n] = U, U
    return LoopIO(A, mats[0], mats[1] if Gb is not None else None, mats[2] if Gb is not None else None, Cq, Cv)


def _modal(A: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    lam, V = np.linalg.eig(A)
    return lam, V, np.linalg.solve(V, np.eye(A.shape[0]))


def _response(lam: np.ndarray, V: np.ndarray, Vi: np.ndarray, C: np.ndarray, B: np.ndarray,
              omega: np.ndarray) -> np.ndarray:
    """``C (jωI − A)⁻¹ B`` (n_ω × rows × cols) from the eigen-decomposition ``A = V Λ V⁻¹``."""
    CV, ViB = C @ V, Vi @ B
    d = 1.0 / (1j * omega[:, None] - lam[None, :])
    return np.einsum("ik,wk,kj->wij", CV, d, ViB)


def transmissibility(io: LoopIO, omega: np.ndarray) -> np.ndarray:
    """``T(jω)`` (n_ω × 6 × 6, complex): platform motion screw per base motion screw (rad/rad, m/m …)."""
    if io.Ba is None or io.Bv is None:
        raise InputError("inputs", "the transmissibility needs the base-motion inputs: strut_plant(model, "
                         "inputs=['wrench', 'base'])")
    lam, V, Vi = _modal(io.A)
    w = np.asarray(omega, dtype=float)
    Ha = _response(lam, V, Vi, io.Cq, io.Ba, w)
    Hv = _response(lam, V, Vi, io.Cq, io.Bv, w)
    return np.eye(6)[None] - (w**2)[:, None, None] * Ha + 1j * w[:, None, None] * Hv


def compliance(io: LoopIO, omega: np.ndarray) -> np.ndarray:
    """Platform displacement per wrench at ``O`` (n_ω × 6 × 6): rad and m per N and N·m."""
    lam, V, Vi = _modal(io.A)
    return _response(lam, V, Vi, io.Cq, io.Bw, np.asarray(omega, dtype=float))


def scaled_peak(H: np.ndarray, L: float) -> tuple[float, int]:
    """``(max over ω of σ_max(S H S⁻¹), its index)`` (module docstring)."""
    S = np.array([L, L, L, 1.0, 1.0, 1.0])
    sv = np.linalg.svd(S[None, :, None] * H / S[None, None, :], compute_uv=False)[:, 0]
    k = int(np.argmax(sv))
    return float(sv[k]), k


def h2_velocity(io: LoopIO, L: float, w_zero: float) -> float:
    """H2 norm of wrench → platform velocity (scaled, module docstring); ``inf`` if unstable or if a
    zero-frequency pole shows in the velocity."""
    S = np.array([L, L, L, 1.0, 1.0, 1.0])
    B = io.Bw @ np.diag([1.0, 1.0, 1.0, L, L, L])     # wrench columns F_X … M_Z: moments per unit M/L
    C = S[:, None] * io.Cv
    lam, V, Vi = _modal(io.A)
    CV, ViB = C @ V, Vi @ B
    zero = np.abs(lam) <= w_zero
    scale = float(np.linalg.norm(CV) * np.linalg.norm(ViB)) or 1.0
    if np.any(zero) and np.linalg.norm(CV[:, zero] @ ViB[zero]) > 1e-8 * scale:
        return float("inf")
    lam, CV, ViB = lam[~zero], CV[:, ~zero], ViB[~zero]
    if lam.size and float(np.max(lam.real)) >= 0.0:
        return float("inf")
    X = -(ViB @ ViB.conj().T) / (lam[:, None] + lam.conj()[None, :])
    return float(np.sqrt(max(np.real(np.trace(CV @ X @ CV.conj().T)), 0.0)))


def default_band(pulsations: np.ndarray) -> tuple[float, float]:
    """Default transmissibility band (1/s): a third of the lowest to three times the highest non-zero
    open-loop pulsation."""
    w = pulsations[pulsations > 0]
    if not w.size:
        raise InputError("band", "the open loop has no non-zero pulsation to centre the band on")
    return float(w.min()) / 3.0, 3.0 * float(w.max())


def band_grid(band: tuple[float, float], per_decade: int = 120) -> np.ndarray:
    """Log grid over ``band`` (1/s)."""
    lo, hi = band
    if not (np.isfinite(lo) and np.isfinite(hi) and 0 < lo < hi):
        raise InputError("band", f"must be two pulsations 0 < low < high (1/s), got {band}")
    return np.logspace(np.log10(lo), np.log10(hi), max(20, int(np.ceil(np.log10(hi / lo) * per_decade)) + 1))


@dataclass(frozen=True)
class Criterion:
    """What the one-gain search maximises over the robust set (larger is better):

    * ``min-damping``: the worst smallest damping ratio (zero-frequency poles aside);
    * ``h2``: ``−max_p H2_p / H2_p⁽⁰⁾`` (the H2 of :func:`h2_velocity`, ``⁽⁰⁾`` the open loop);
    * ``transmissibility``: ``−max_p`` peak of :func:`scaled_peak` of ``T`` over ``omega`` (1/s).
    """

    objective: str
    w_zero: float
    L: float
    omega: np.ndarray
    h2_open: tuple

    def cost(self, p: StrutPlant, k: int, structure: str, gain: float, corner: float | None) -> float:
        """Plant ``p`` (index ``k`` in the set): its figure (smaller is better) for ``h2``/``transmissibility``."""
        io = loop_io(p, structure, gain, corner)
        if self.objective == "h2":
            return h2_velocity(io, self.L, self.w_zero) / self.h2_open[k]
        if float(np.max(np.linalg.eigvals(io.A).real)) > self.w_zero:
            return float("inf")         # an unstable loop has no transmissibility
        return scaled_peak(transmissibility(io, self.omega), self.L)[0]


def criterion(plants: list[StrutPlant], objective: str, w_zero: float, band: tuple[float, float] | None,
              pulsations: np.ndarray) -> Criterion:
    """The :class:`Criterion` of ``objective`` on ``plants`` (checks the inputs it needs)."""
    if objective not in OBJECTIVES:
        raise InputError("objective", f"must be one of {list(OBJECTIVES)}, got {objective!r}")
    L = length_scale(plants[0])
    omega = np.zeros(0)
    h2: tuple[float, ...] = ()
    if objective == "transmissibility":
        if base_columns(plants[0]) is None:
            raise InputError("objective", "transmissibility needs a plant with base inputs: strut_plant(model, "
                             "inputs=['wrench', 'base'])")
        omega = band_grid(band if band is not None else default_band(pulsations))
    elif objective == "h2":
        h2 = tuple(h2_velocity(loop_io(p, None), L, w_zero) for p in plants)
    return Criterion(objective, w_zero, L, omega, h2)
