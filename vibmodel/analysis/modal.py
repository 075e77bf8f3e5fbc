r"""Modal data of a state space: the mass-normalised modes, modal damping and generalised loads of
``vibmodel.statespace(model, inputs, outputs, damping)``, and the loads as phasors on those modes.

Used by the closed-form responses (:mod:`.modal_plan`, :mod:`.response`), the frequency responses
(:mod:`.frequency`) and the beating analysis (:mod:`.beating`).
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import InputError
from ..mechanics.screws import ETA
from ..system import input_matrix, modal_damping, statespace

if TYPE_CHECKING:
    from ..mechanics.platform import Model
    from ..system import Loads


@dataclass(frozen=True)
class ModalSystem:
    """Modal form of ``vibmodel.statespace(model, inputs, outputs, damping)``.

    Attributes
    ----------
    sys : control.StateSpace
        The state space (states ``q`` then ``q̇``); its ``C``, ``D`` define the outputs.
    p : ndarray (n,)
        Eigenpulsations, 1/s (descending, zeros for mechanism motions).
    c : ndarray (n,)
        Modal damping coefficients ``c_k`` (1/s): ``2 ζ_k p_k`` or ``α + β p_k²``.
    shapes : ndarray (n, n)
        Mass-normalised mode shapes ``Φ`` in ``q``.
    mass : ndarray (n, n)
        ``M_r`` (to project initial states: ``η₀ = Φᵀ M q₀``).
    G : ndarray (n, n_in)
        Generalised load per unit input, ``U_rᵀ η B_w`` (eq. 25).
    Cq, Cv, D : ndarray
        Output matrices: ``y = Cq q + Cv q̇ + D u``.
    degenerate : tuple of tuple of int
        Groups of modes with equal eigenpulsations.
    """

    sys: Any
    p: np.ndarray
    c: np.ndarray
    shapes: np.ndarray
    mass: np.ndarray
    G: np.ndarray
    Cq: np.ndarray
    Cv: np.ndarray
    D: np.ndarray
    degenerate: tuple = ()
    situation: str = ""
    reading: str = ""

    @property
    def n(self) -> int:
        """Number of generalised coordinates."""
        return self.p.size

    @property
    def input_names(self) -> tuple:
        return tuple(self.sys.input_labels)

    @property
    def output_names(self) -> tuple:
        return tuple(self.sys.output_labels)

    @property
    def zeta(self) -> np.ndarray:
        """Modal damping ratios ``c_k / (2 p_k)`` (``nan`` for ``p_k = 0``)."""
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(self.p > 0, self.c / (2 * np.where(self.p > 0, self.p, 1.0)), np.nan)

    def roots(self) -> tuple:
        """``(λ₁, λ₂, repeated)``: roots of ``λ² + c_k λ + p_k² = 0`` per mode (complex arrays)."""
        return _roots(self.p, self.c)

    def output_index(self, names: str | Sequence[str]) -> list:
        """Indices of output ``names``; raises :class:`InputError` for an unknown name."""
        return signal_index(names, self.output_names, "outputs")

    def input_index(self, names: str | Sequence[str]) -> list:
        """Indices of input ``names``; raises :class:`InputError` for an unknown name."""
        return signal_index(names, self.input_names, "inputs")


def signal_index(names: str | Sequence[str], available: Sequence[str], path: str) -> list[int]:
    """Indices of signal ``names`` in ``available``; an unknown name is an :class:`InputError` at ``path[i]``."""
    if isinstance(names, str):
        names = [names]
    out = []
    for i, nm in enumerate(names):
        if nm not in available:
            raise InputError(f"{path}[{i}]", f"unknown signal {nm!r}; available: {list(available)}")
        out.append(list(available).index(nm))
    return out


def modal_system(model: Model, inputs: Any = "wrench", outputs: Sequence[str] = ("displacement",), damping: Any = None,
                 points: Sequence = ()) -> ModalSystem:
    """The :class:`ModalSystem` of ``statespace(model, inputs, outputs, damping, points)``.

    Parameters are those of :func:`vibmodel.system.statespace`.
    """
    sys = statespace(model, inputs=inputs, outputs=outputs, damping=damping, points=points)
    md = model.modes()
    n = model.dof
    p = np.asarray(md.eigenpulsations, dtype=float)
    c = modal_damping(damping, p)
    Bw, _, _ = input_matrix(model, inputs)
    G = model.U.T @ ETA @ Bw
    C = np.asarray(sys.C)
    return ModalSystem(sys=sys, p=p, c=c, shapes=np.asarray(md.shapes), mass=np.asarray(model.mass), G=G,
                       Cq=C[:, :n], Cv=C[:, n:], D=np.asarray(sys.D), degenerate=md.degenerate,
                       situation=model.situation, reading=model.platform.reading)


def _roots(p: np.ndarray, c: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    p = np.asarray(p, dtype=float)
    c = np.asarray(c, dtype=float)
    k = p**2
    disc = c**2 - 4 * k
    scale = np.maximum(c**2, 4 * k)
    repeated = np.abs(disc) <= 1e-14 * np.where(scale > 0, scale, 1.0)
    lam1 = np.empty(p.size, dtype=complex)
    lam2 = np.empty(p.size, dtype=complex)
    under = (disc < 0) & ~repeated
    wd = np.sqrt(np.where(under, -disc, 0.0)) / 2
    lam1[under] = -c[under] / 2 + 1j * wd[under]
    lam2[under] = -c[under] / 2 - 1j * wd[under]
    over = (disc > 0) & ~repeated
    sq = np.sqrt(np.where(over, disc, 0.0))
    l2 = (-c - sq) / 2                               # the larger-magnitude root, no cancellation
    with np.errstate(divide="ignore", invalid="ignore"):
        l1 = np.where(l2 != 0, k / np.where(l2 != 0, l2, 1.0), 0.0)
    lam1[over] = l1[over]
    lam2[over] = l2[over]
    lam1[repeated] = -c[repeated] / 2
    lam2[repeated] = -c[repeated] / 2
    return lam1, lam2, repeated


def input_phasors(ms: ModalSystem, loads: Loads) -> tuple[np.ndarray, np.ndarray]:
    """Distinct exponents ``s`` and input phasors ``V`` (n_in, len(s)) with ``u(t) = Im(V e^{st})``."""
    c, terms = loads.matrix(ms.input_names)
    n_in = len(ms.input_names)
    s_list, cols = [], []
    if np.any(c != 0):
        s_list.append(0j)
        cols.append(1j * c)                         # Re(b) = Im(i b)
    by_omega: dict = {}
    for j, a, w, ph in terms:
        v = by_omega.setdefault(w, np.zeros(n_in, dtype=complex))
        v[j] += a * np.exp(1j * ph)                 # A sin(ωt+φ) = Im(A e^{iφ} e^{iωt})
    for w in sorted(by_omega):
        s_list.append(1j * w)
        cols.append(by_omega[w])
    if not s_list:
        return np.zeros(0, dtype=complex), np.zeros((n_in, 0), dtype=complex)
    return np.asarray(s_list, dtype=complex), np.column_stack(cols)


def forcing_phasors(ms: ModalSystem, loads: Loads) -> tuple[np.ndarray, np.ndarray]:
    """Distinct exponents ``s`` and modal phasors ``a[k, j]`` with ``η_k ⊃ Im(a_kj R(s_j, t))``."""
    s, V = input_phasors(ms, loads)
    return s, (ms.shapes.T @ ms.G) @ V
