r"""Closed loops of the strut structures (IFF, IFF with a high-pass, DVF) and their root locus (numpy).

Laws (SI; ``N`` the strut's tension, ``x`` its extension, :mod:`controllers.struts`):

* ``iff``: ``u = (g/s)·N`` — Preumont's integral force feedback, positive on the tension. Written as the
  brief's ``u = −(g/s)·N_c`` it reads on the load cell's compression ``N_c = −N``. Each strut then acts
  as ``k_a`` in series with a dashpot ``k_a/g`` (``k_a x − u = k_a x · s/(s + g)``): passive, so stable
  for every ``g > 0``; its static stiffness is lost (``N → 0`` at DC).
* ``iff-hpf``: ``u = g/(s + ω_c)·N`` — the strut keeps ``ω_c/(ω_c + g)`` of ``k_a`` at DC.
* ``dvf``: ``u = −c·ẋ`` on the true relative velocity, realised on the frozen-force rate ``v = R q̇`` as
  ``u = −c (I + c C_a s)⁻¹ v`` (``ẋ = v + C_a u̇``); a dashpot ``c`` in parallel with ``k_a``.
* ``inertial``: ``u = −g·v_a``, ``v_a`` the absolute velocity along the strut at its platform end (a
  geophone on the platform; ``g`` in N·s/m). The force ``u`` acts inside the strut, not on the platform:
  the pair is collocated only when nothing elastic with mass or moment stiffness sits between the
  actuator and the sensor (massless two-force legs: then ``M Δ̈ + Jᵀ diag(β g) J Δ̇ + … = 0``, a skyhook
  damper). Strut mass and flexure joints break that, so stability is not guaranteed: the root locus
  and the margins show where it is lost.

Poles of magnitude ≤ ``1e-6 ω_1`` (``ω_1`` the lowest non-zero open-loop pulsation) are
*zero-frequency poles* (pure IFF on struts that alone hold a motion leaves one per lost static
stiffness): reported apart, never counted as damped.
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.optimize import linear_sum_assignment

from vibmodel.errors import InputError

from .struts import StrutPlant, undamped_modes

STRUT_STRUCTURES = ("iff", "iff-hpf", "dvf", "inertial")
#: the structures whose loop is passive (collocated dual pairs): stable for every gain > 0
PASSIVE_STRUCTURES = ("iff", "iff-hpf", "dvf")
#: zero-frequency poles: |λ| below this fraction of the lowest non-zero open-loop pulsation
ZERO_POLE_RTOL = 1e-6

Matrices = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]


def dvf_controller(Ca: np.ndarray, c: float) -> Matrices:
    r"""``(A_c, B_c, C_c, D_c)`` of ``u = −c (I + c C_a s)⁻¹ v``: with ``C_a = W Λ Wᵀ`` (``Λ > 0``) and
    ``P`` the projector on its null space, ``u = −c P v − c W z``, ``ż = (Wᵀ v − z)/(c Λ)``."""
    lam, V = np.linalg.eigh(0.5 * (Ca + Ca.T))
    top = float(np.max(np.abs(lam))) if lam.size else 0.0
    keep = lam > 1e-12 * top if top > 0 else np.zeros(lam.shape, dtype=bool)
    W, L = V[:, keep], lam[keep]
    P = V[:, ~keep] @ V[:, ~keep].T
    inv = 1.0 / (c * L)
    return np.diag(-inv), inv[:, None] * W.T, -c * W, -c * P


def controller_matrices(plant: StrutPlant, structure: str, gain: float, corner: float | None = None) -> Matrices:
    """The controller of ``structure`` (module docstring) with gain ``g`` (1/s) or ``c`` (N·s/m)."""
    na = len(plant.actuators)
    eye = np.eye(na)
    if structure == "iff":
        return np.zeros((na, na)), eye, gain * eye, np.zeros((na, na))
    if structure == "iff-hpf":
        if corner is None or not corner > 0:
            raise InputError("corner", f"iff-hpf needs a corner pulsation > 0 (1/s), got {corner}")
        return -corner * eye, eye, gain * eye, np.zeros((na, na))
    if structure == "dvf":
        return dvf_controller(plant.Ca, gain)
    if structure == "inertial":
        return np.zeros((0, 0)), np.zeros((0, na)), np.zeros((na, 0)), -gain * eye
    raise InputError("structure", f"must be one of {list(STRUT_STRUCTURES)}, got {structure!r}")


def measurement(structure: str) -> str:
    """The sensor a structure feeds back: ``"N"`` (force), ``"v"`` (relative rate) or ``"a"`` (the
    platform-end velocity along the strut)."""
    return {"dvf": "v", "inertial": "a"}.get(structure, "N")


def closed_loop_matrix(plant: StrutPlant, structure: str, ctrl: Matrices) -> np.ndarray:
    r"""``A_cl`` of the plant with ``ẋ_c = A_c x_c + B_c y``, ``u = C_c x_c + D_c y``, ``y = C_y x + D_yu u``
    (``u = (I − D_c D_yu)⁻¹ (C_c x_c + D_c C_y x)``; states ``[q, q̇, x_c]``)."""
    m = plant.matrices
    A, Bu = m["A"], m["Bu"]
    Cy, Dyu = m[measurement(structure)]
    Ac, Bc, Cc, Dc = ctrl
    E = np.eye(Dc.shape[0]) - Dc @ Dyu
    Fx, Fc = np.linalg.solve(E, Dc @ Cy), np.linalg.solve(E, Cc)
    return np.block([[A + Bu @ Fx, Bu @ Fc], [Bc @ (Cy + Dyu @ Fx), Ac + Bc @ Dyu @ Fc]])


def poles(plant: StrutPlant, structure: str, gain: float, corner: float | None = None) -> np.ndarray:
    """Closed-loop poles (1/s) of ``plant`` under ``structure`` with ``gain``."""
    if structure in ("iff", "iff-hpf"):      # affine in g: no controller assembly in the search loop
        if structure == "iff-hpf" and (corner is None or not corner > 0):
            raise InputError("corner", f"iff-hpf needs a corner pulsation > 0 (1/s), got {corner}")
        A0, A1 = plant.force_feedback_blocks
        A = A0 + gain * A1
        if structure == "iff-hpf" and corner is not None:
            na = len(plant.actuators)
            A[-na:, -na:] -= corner * np.eye(na)
        return np.linalg.eigvals(A)
    return np.linalg.eigvals(closed_loop_matrix(plant, structure, controller_matrices(plant, structure, gain, corner)))


def open_loop_pulsations(plant: StrutPlant) -> np.ndarray:
    """Undamped pulsations (1/s, ascending) of the open loop (``u = 0``; zero for mechanisms)."""
    return undamped_modes(plant.mass, plant.stiffness)[0]


def zero_threshold(plant: StrutPlant) -> float:
    """|λ| (1/s) at and below which a pole is a zero-frequency pole (module docstring)."""
    w = open_loop_pulsations(plant)
    w = w[w > 0]
    return ZERO_POLE_RTOL * (float(w[0]) if w.size else 1.0)


def split_zero(lam: np.ndarray, w_zero: float) -> tuple[np.ndarray, np.ndarray]:
    """``(ζ of the other poles, the zero-frequency poles)``; ζ = −Re λ/|λ| (real stable poles: 1)."""
    mag = np.abs(lam)
    zero = mag <= w_zero
    return -lam[~zero].real / mag[~zero], lam[zero]


def min_damping(lam: np.ndarray, w_zero: float) -> float:
    """Smallest damping ratio of ``lam`` without its zero-frequency poles (1.0 when none is left)."""
    z, _ = split_zero(lam, w_zero)
    return float(np.min(z)) if z.size else 1.0


@dataclass(frozen=True)
class RootLocus:
    """Poles against the gain (the chosen gain is one of ``gains``).

    Attributes
    ----------
    structure : str
    gains : ndarray (k,)
        Ascending gains, 1/s (IFF) or N·s/m (DVF).
    poles : ndarray (k, p), complex
        Column ``j`` follows one pole continuously (nearest-neighbour assignment between gains).
    branches : tuple of int
        For each open-loop mode (ascending pulsation), the column of its pole (−1: a mechanism).
    chosen : float
        The design's gain.
    corner : float or None
        ``ω_c`` of ``iff-hpf`` (1/s), held along the locus.
    """

    structure: str
    gains: np.ndarray
    poles: np.ndarray
    branches: tuple
    chosen: float
    corner: float | None = None

    def at_chosen(self) -> np.ndarray:
        """The poles at the chosen gain."""
        return self.poles[int(np.argmin(np.abs(np.log(self.gains / self.chosen))))]

    def to_dict(self) -> dict:
        """JSON-ready: gains, poles as ``[re, im]`` pairs, branches, chosen gain."""
        return dict(structure=self.structure, gains=self.gains.tolist(), chosen=self.chosen, corner=self.corner,
                    branches=list(self.branches),
                    poles=[[[float(v.real), float(v.imag)] for v in row] for row in self.poles])

    def plot(self, ax: Any = None, title: str | None = None) -> Any:
        """The locus in the s-plane (upper half; open-loop poles ×, chosen gain ●); returns the axes."""
        import matplotlib.pyplot as plt
        ax = ax or plt.figure(figsize=(6.4, 4.8)).gca()
        P = self.poles
        keep = np.any(P.imag >= 0, axis=0) & np.all(np.isfinite(P), axis=0)
        lim = 1.5 * float(np.max(np.abs(P[0, [b for b in self.branches if b >= 0]]))) if self.branches else None
        for j in np.flatnonzero(keep):
            ax.plot(P[:, j].real, P[:, j].imag, "-", lw=0.8, color="C0")
        ax.plot(P[0].real, P[0].imag, "x", color="k", label=f"open loop (gain {self.gains[0]:.3g})")
        c = self.at_chosen()
        ax.plot(c.real, c.imag, "o", color="C3", ms=5, label=f"chosen gain {self.chosen:.4g}")
        if lim:     # the right half-plane shown as far as an unstable branch goes (up to the same scale)
            right = float(np.max(P[:, keep].real)) if np.any(keep) else 0.0
            ax.set_xlim(-lim, max(0.05 * lim, min(lim, 1.2 * right)))
            ax.axvline(0.0, color="k", lw=0.6)
            ax.set_ylim(0.0, lim)
        ax.set_xlabel("Re s (1/s)")
        ax.set_ylabel("Im s (1/s)")
        ax.set_title(title or f"root locus, {self.structure}")
        ax.grid(True)
        ax.legend(loc="upper left", fontsize=8)
        return ax


def _track(prev: np.ndarray, new: np.ndarray) -> np.ndarray:
    """``new`` reordered so that ``new[j]`` continues ``prev[j]`` (least total distance)."""
    cost = np.abs(prev[:, None] - new[None, :])
    cost = np.where(np.isfinite(cost), cost, 1e300)
    _, cols = linear_sum_assignment(cost)
    return new[cols]


def root_locus(plant: StrutPlant, structure: str, chosen: float, corner: float | None = None,
               decades: float = 3.0, per_decade: int = 20) -> RootLocus:
    """Poles for gains ``chosen · 10^[−decades, decades]`` (``per_decade`` a decade, ``chosen`` included),
    tracked from the open loop; every mode's branch found by matching the open-loop poles (Im ≥ 0) in
    ascending pulsation."""
    k = int(round(2 * decades * per_decade)) + 1
    gains = np.unique(np.concatenate([chosen * np.logspace(-decades, decades, k), [chosen]]))
    rows = [poles(plant, structure, float(gains[0]), corner)]
    for g in gains[1:]:
        rows.append(_track(rows[-1], poles(plant, structure, float(g), corner)))
    P = np.array(rows)
    open_ = np.linalg.eigvals(plant.matrices["A"])
    w = open_loop_pulsations(plant)
    upper = np.sort_complex(open_[(open_.imag > 0) | ((open_.imag == 0) & (open_.real < -zero_threshold(plant)))])
    upper = upper[np.argsort(np.abs(upper), kind="stable")][: int(np.sum(w > 0))]
    cost = np.abs(upper[:, None] - P[0][None, :])
    _, cols = linear_sum_assignment(cost)
    branches = [-1] * int(np.sum(w == 0)) + [int(c) for c in cols]
    return RootLocus(structure, gains, P, tuple(branches), float(chosen), corner)


def worst_min_damping(plants: Sequence[StrutPlant], structure: str, gain: float, corner: float | None,
                      w_zero: float) -> tuple[float, list[float]]:
    """``(min over plants, per plant)`` of the smallest closed-loop damping ratio (zero poles aside)."""
    per = [min_damping(poles(p, structure, gain, corner), w_zero) for p in plants]
    return float(min(per)), per
