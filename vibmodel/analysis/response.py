r"""Forced responses: exact closed form by modal superposition, and time simulation through python-control.

The equations ``M q̈ + C q̇ + K q = G u(t)`` (eqs. 17, 25; ``G = U_rᵀ η B_w``) with classical damping
decouple in the mass-normalised modes ``q = Φ η`` (``Φᵀ M Φ = I``, ``Φᵀ K Φ = diag(p_k²)``):

    η̈_k + c_k η̇_k + p_k² η_k = φ_kᵀ G u(t),    c_k = 2 ζ_k p_k  (modal)  or  α + β p_k² (Rayleigh).

Each ``u_i(t)`` is a constant plus sinusoids (eq. 29), i.e. a sum of ``Im(a e^{s t})`` with
``s ∈ {0, ±iω}``. With ``λ_1, λ_2`` the roots of ``λ² + c_k λ + p_k² = 0``, the response from rest
to ``e^{s t}`` is the divided difference

    R(s, t) = (E(λ_1) − E(λ_2)) / (λ_1 − λ_2),    E(λ) = ∫_0^t e^{λ(t−τ)} e^{sτ} dτ = t e^{λt} φ₁((s − λ) t),

with ``φ₁(z) = (e^z − 1)/z``. Written with ``φ₁`` the formula has no cancellation when ``s`` is close
to (or equal to) a root — the exact undamped resonance ``ω = p_k`` gives the secular ``t·cos`` term
``E = t e^{iωt}`` — and far from the roots it is split into a steady part ``∝ e^{st}`` and a
transient ``∝ e^{λt}``, evaluated for all modes at once by matrix products (fast on 10⁶ points).
Repeated roots (undamped mechanism modes ``p = 0``: ``q̈ = g``, a polynomial in ``t``; critical
damping) use ``R = t² e^{λt} φ₂((s−λ)t)``, ``φ₂(z) = (e^z − 1 − z)/z²``.
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from ..errors import InputError
from ..mechanics.platform import Model
from ..mechanics.screws import ETA
from ..system import DampingSpec, Loads, PointLoad, PointOutput, input_matrix, modal_damping, signal_units, statespace

if TYPE_CHECKING:
    import control
    from matplotlib.axes import Axes

#: |s − λ|·t_max below which the cancellation-free φ₁ form is used for a (mode, frequency) pair
NEAR_RESONANCE = 1.0


# ----------------------------------------------------------------------------------------------
# modal data of a state space
# ----------------------------------------------------------------------------------------------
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

    sys: control.StateSpace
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

    def output_index(self, names: str | Sequence[str]) -> list[int]:
        """Indices of output ``names``; raises :class:`InputError` for an unknown name."""
        return signal_index(names, self.output_names, "outputs")

    def input_index(self, names: str | Sequence[str]) -> list[int]:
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


def modal_system(model: Model, inputs: str | Sequence[PointLoad] = "wrench", outputs: Sequence[str] = ("displacement",),
                 damping: DampingSpec = None, points: Sequence[PointOutput] = ()) -> ModalSystem:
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


# ----------------------------------------------------------------------------------------------
# scalar kernels
# ----------------------------------------------------------------------------------------------
def phi1(z: ArrayLike) -> np.ndarray:
    """``φ₁(z) = (e^z − 1)/z`` (``φ₁(0) = 1``), accurate for small ``|z|`` (complex expm1)."""
    z = np.asarray(z, dtype=complex)
    small = np.abs(z) < 1e-30
    zz = np.where(small, 1.0, z)
    return np.where(small, 1.0 + 0.5 * z, np.expm1(zz) / zz)


def phi2(z: ArrayLike) -> np.ndarray:
    """``φ₂(z) = (e^z − 1 − z)/z²`` (``φ₂(0) = 1/2``), by its Taylor series for ``|z| < 0.5``."""
    z = np.asarray(z, dtype=complex)
    small = np.abs(z) < 0.5
    # series Σ z^j / (j+2)!, 18 terms: truncation < 0.5^18/20! ≈ 1e-24
    ser = np.zeros_like(z)
    term = np.full_like(z, 0.5)
    for j in range(18):
        ser = ser + term
        term = term * z / (j + 3)
    zz = np.where(small, 1.0, z)
    return np.where(small, ser, (np.expm1(zz) - zz) / zz**2)


# ----------------------------------------------------------------------------------------------
# closed form
# ----------------------------------------------------------------------------------------------
def forcing_phasors(ms: ModalSystem, loads: Loads) -> tuple[np.ndarray, np.ndarray]:
    """Distinct exponents ``s`` and modal phasors ``a[k, j]`` with ``η_k ⊃ Im(a_kj R(s_j, t))``."""
    c, terms = loads.matrix(ms.input_names)
    Phi_G = ms.shapes.T @ ms.G                      # (n, n_in) modal load per unit input
    s_list, cols = [], []
    if np.any(c != 0):
        s_list.append(0j)
        cols.append(1j * (Phi_G @ c))               # Re(b R) = Im(i b R)
    by_omega: dict[float, Any] = {}
    for j, a, w, ph in terms:
        v = np.zeros(len(ms.input_names), dtype=complex)
        v[j] = a * np.exp(1j * ph)                  # A sin(ωt+φ) = Im(A e^{iφ} e^{iωt})
        by_omega[w] = by_omega.get(w, 0) + v
    for w in sorted(by_omega):
        s_list.append(1j * w)
        cols.append(Phi_G @ by_omega[w])
    if not s_list:
        return np.zeros(0, dtype=complex), np.zeros((ms.n, 0), dtype=complex)
    return np.asarray(s_list, dtype=complex), np.column_stack(cols)


def _forced_mode(k: int, l1: complex, l2: complex, e1: np.ndarray, e2: np.ndarray, s: np.ndarray,
                 a_row: np.ndarray, t: np.ndarray, tmax: float, P: np.ndarray, Pd: np.ndarray, Z: _LazyRows,
                 Zd: _LazyRows | None) -> tuple[complex, complex, complex, complex]:
    """Forced part of mode ``k`` (distinct roots): steady coefficients go to ``P``, ``Pd``; near-resonant
    terms (cancellation-free ``E = t e^{λt} φ₁((s−λ)t)``) to ``Z``, ``Zd``; returns the coefficients
    ``(q1, q2, q̇1, q̇2)`` of ``e^{λ1 t}``, ``e^{λ2 t}`` that the steady parts leave."""
    dl = l1 - l2
    q1 = q2 = 0j
    qd1 = qd2 = 0j
    for j, sj in enumerate(s):
        a = a_row[j]
        if a == 0:
            continue
        for r, (lam, e, sig) in enumerate(((l1, e1, 1.0 / dl), (l2, e2, -1.0 / dl))):
            D = sj - lam
            if abs(D) * tmax >= NEAR_RESONANCE:
                f = a * sig / D
                P[k, j] += f
                Pd[k, j] += f * lam
                if r == 0:
                    q1 -= f
                    qd1 -= f * lam
                else:
                    q2 -= f
                    qd2 -= f * lam
            else:
                E = t * e * phi1(D * t)
                Z[k] += (a * sig) * E
                if Zd is not None:
                    Zd[k] += (a * sig * lam) * E
    return q1, q2, qd1, qd2


def modal_response(ms: ModalSystem, loads: Loads, t: ArrayLike, eta0: ArrayLike | None = None,
                   deta0: ArrayLike | None = None, rates: bool = True) -> tuple[np.ndarray, np.ndarray | None]:
    """Modal coordinates ``η(t)`` and ``η̇(t)`` (exact), shape (n, len(t)).

    Parameters
    ----------
    ms : ModalSystem
    loads : vibmodel.system.Loads
    t : array_like
        Times ≥ 0, s (any grid, any order).
    eta0, deta0 : array_like, optional
        Initial modal coordinates and rates (default: rest).
    rates : bool
        Also compute ``η̇``.
    """
    t = np.asarray(t, dtype=float).ravel()
    if t.size == 0:
        raise InputError("t", "must contain at least one time")
    if not np.all(np.isfinite(t)) or np.any(t < 0):
        raise InputError("t", f"times must be finite and >= 0, got min {np.nanmin(t)}")
    n, nt = ms.n, t.size
    tmax = float(t.max()) if nt else 0.0
    lam1, lam2, rep = ms.roots()
    s, A = forcing_phasors(ms, loads)
    eta0 = np.zeros(n) if eta0 is None else np.asarray(eta0, dtype=float)
    deta0 = np.zeros(n) if deta0 is None else np.asarray(deta0, dtype=float)
    Z = _LazyRows(n, nt)                            # η = Im Z (near-resonant / repeated terms only)
    Zd = _LazyRows(n, nt) if rates else None
    Zi = np.zeros((n, nt))                          # Im Z of the e^{λt} terms, accumulated in reals
    Zdi = np.zeros((n, nt)) if rates else None
    Es = np.exp(np.outer(s, t)) if s.size else np.zeros((0, nt), dtype=complex)
    P = np.zeros((n, s.size), dtype=complex)        # coefficients of e^{s t} (steady parts)
    Pd = np.zeros((n, s.size), dtype=complex)
    k_mode = ms.p**2
    for k in range(n):
        l1, l2 = lam1[k], lam2[k]
        if rep[k]:
            _repeated_mode(k, l1, s, A[k], t, tmax, Es, Z, Zd, eta0[k], deta0[k], ms.c[k])
            continue
        dl = l1 - l2
        e1 = np.exp(l1 * t)
        e2 = np.conj(e1) if (l1.imag != 0 and l2 == np.conj(l1)) else np.exp(l2 * t)
        # coefficients of e^{λ1 t}, e^{λ2 t} in Z
        q1, q2, qd1, qd2 = _forced_mode(k, l1, l2, e1, e2, s, A[k], t, tmax, P, Pd, Z, Zd)
        # free response: η = η0 g + v0 h, η̇ = −p² η0 h + v0 ḣ, g = ḣ + c h  (Im(i x) = Re x)
        x0, v0, ck, kk = eta0[k], deta0[k], ms.c[k], k_mode[k]
        if x0 != 0 or v0 != 0:
            if abs(dl) * tmax >= NEAR_RESONANCE:
                # h = (e1 − e2)/dl, ḣ = (λ1 e1 − λ2 e2)/dl
                ch1, ch2 = 1 / dl, -1 / dl
                chd1, chd2 = l1 / dl, -l2 / dl
                q1 += 1j * (x0 * (chd1 + ck * ch1) + v0 * ch1)
                q2 += 1j * (x0 * (chd2 + ck * ch2) + v0 * ch2)
                qd1 += 1j * (-kk * x0 * ch1 + v0 * chd1)
                qd2 += 1j * (-kk * x0 * ch2 + v0 * chd2)
            else:
                f1 = phi1(dl * t)
                h = t * e2 * f1
                hd = e2 * (1 + l1 * t * f1)
                Z[k] += 1j * (x0 * (hd + ck * h) + v0 * h)
                if Zd is not None:
                    Zd[k] += 1j * (-kk * x0 * h + v0 * hd)
        # only Im Z is needed: Im(q e) = Re q · Im e + Im q · Re e (real arithmetic)
        Zi[k] += q1.real * e1.imag + q1.imag * e1.real + q2.real * e2.imag + q2.imag * e2.real
        if Zdi is not None:
            Zdi[k] += qd1.real * e1.imag + qd1.imag * e1.real + qd2.real * e2.imag + qd2.imag * e2.real
    eta = Z.add_imag_to(Zi)
    deta = Zd.add_imag_to(Zdi) if Zd is not None and Zdi is not None else None
    if s.size:
        Er, Ei = Es.real.copy(), Es.imag.copy()
        eta += P.real @ Ei + P.imag @ Er
        if deta is not None:
            deta += Pd.real @ Ei + Pd.imag @ Er
    return eta, deta


class _LazyRows:
    """Complex rows allocated on first use (most modes never need them)."""

    def __init__(self, n: int, nt: int) -> None:
        self.nt = nt
        self.rows: dict[int, np.ndarray] = {}

    def __getitem__(self, k: int) -> np.ndarray:
        if k not in self.rows:
            self.rows[k] = np.zeros(self.nt, dtype=complex)
        return self.rows[k]

    def __setitem__(self, k: int, value: np.ndarray) -> None:
        self.rows[k] = value

    def add_imag_to(self, out: np.ndarray) -> np.ndarray:
        for k, row in self.rows.items():
            out[k] += row.imag
        return out


def _repeated_mode(k: int, lam: complex, s: np.ndarray, a_row: np.ndarray, t: np.ndarray, tmax: float,
                   Es: np.ndarray, Z: _LazyRows, Zd: _LazyRows | None, x0: float, v0: float, ck: float) -> None:
    """Mode with a double root ``λ`` (``p = 0`` undamped, or critical damping)."""
    el = np.exp(lam * t)
    for j, sj in enumerate(s):
        a = a_row[j]
        if a == 0:
            continue
        D = sj - lam
        if abs(D) * tmax >= NEAR_RESONANCE:
            R = (Es[j] - el * (1 + D * t)) / D**2
            Rd = (sj * Es[j] - lam * el * (1 + D * t) - D * el) / D**2
        else:
            w = D * t
            R = t**2 * el * phi2(w)
            Rd = el * (t * phi1(w) + lam * t**2 * phi2(w))
        Z[k] += a * R
        if Zd is not None:
            Zd[k] += a * Rd
    if x0 != 0 or v0 != 0:
        h = t * el
        hd = el * (1 + lam * t)
        Z[k] += 1j * (x0 * (hd + ck * h) + v0 * h)
        if Zd is not None:
            Zd[k] += 1j * (-(lam.real ** 2) * x0 * h + v0 * hd)


@dataclass(frozen=True)
class Response:
    """Time histories of a system's outputs.

    Attributes
    ----------
    t : ndarray (nt,)
        Times, s.
    outputs : ndarray (n_out, nt)
        Output values (units in ``units``).
    output_names : tuple of str
    units : dict
        Unit of every output.
    states : ndarray (2n, nt) or None
        ``[q; q̇]``.
    method : str
        ``"closed form"`` or ``"forced_response"``.
    loads : Loads or None
    situation, reading : str
    """

    t: np.ndarray
    outputs: np.ndarray
    output_names: tuple
    units: dict = field(default_factory=dict)
    states: np.ndarray | None = None
    method: str = "closed form"
    loads: Loads | None = None
    situation: str = ""
    reading: str = ""

    def __getitem__(self, name: str) -> np.ndarray:
        return self.outputs[signal_index(name, self.output_names, "outputs")[0]]

    def to_dict(self, max_points: int | None = None) -> dict:
        """JSON-ready dictionary (optionally decimated to at most ``max_points`` samples)."""
        step = 1 if not max_points or self.t.size <= max_points else int(np.ceil(self.t.size / max_points))
        return {
            "method": self.method, "situation": self.situation, "reading": self.reading,
            "t": self.t[::step].tolist(),
            "outputs": {nm: self.outputs[i, ::step].tolist() for i, nm in enumerate(self.output_names)},
            "units": dict(self.units),
            "loads": self.loads.to_dict() if self.loads is not None else None,
        }

    def plot(self, signals: Sequence[str] | None = None, axes: Sequence[Axes] | None = None,
             title: str | None = None) -> list[Any]:
        """Time histories grouped by unit (one Axes per unit); returns the list of matplotlib Axes."""
        import matplotlib.pyplot as plt
        names = list(self.output_names) if signals is None else list(signals)
        idx = signal_index(names, self.output_names, "signals")
        groups: dict[str, list[tuple[str, int]]] = {}
        for nm, i in zip(names, idx, strict=True):
            groups.setdefault(self.units.get(nm, ""), []).append((nm, i))
        if axes is None:
            _, grid = plt.subplots(len(groups), 1, sharex=True, figsize=(8, 2.6 * len(groups)), squeeze=False)
            axes = list(grid[:, 0])
        axes = list(axes)
        for ax, (unit, members) in zip(axes, groups.items(), strict=False):   # extra Axes stay empty
            for nm, i in members:
                ax.plot(self.t, self.outputs[i], label=nm, lw=0.8)
            ax.set_ylabel(unit)
            ax.legend(loc="upper right", fontsize="small", ncol=3)
            ax.grid(True, alpha=0.3)
        axes[-1].set_xlabel("t (s)")
        axes[0].set_title(title or f"{self.situation} ({self.reading} reading, {self.method})")
        return axes


def _initial_modal(ms: ModalSystem, x0: ArrayLike | None) -> tuple[np.ndarray | None, np.ndarray | None]:
    if x0 is None:
        return None, None
    x0 = np.asarray(x0, dtype=float).ravel()
    if x0.size != 2 * ms.n:
        raise InputError("x0", f"needs {2 * ms.n} values (q then q_dot), got {x0.size}")
    PM = ms.shapes.T @ ms.mass
    return PM @ x0[:ms.n], PM @ x0[ms.n:]


def closed_form(model: Model, loads: Loads, t: ArrayLike, outputs: Sequence[str] = ("displacement",),
                damping: DampingSpec = None, x0: ArrayLike | None = None, points: Sequence[PointOutput] = (),
                inputs: str | Sequence[PointLoad] | None = None, modal: ModalSystem | None = None) -> Response:
    r"""Exact forced response by modal superposition (undamped or classically damped).

    Parameters
    ----------
    model : Model
    loads : vibmodel.system.Loads
        Constants and sinusoids per input (eq. 29).
    t : array_like
        Times ≥ 0 (s); any grid.
    outputs, damping, points : see :func:`vibmodel.system.statespace`
    x0 : array_like, optional
        Initial state ``[q; q̇]`` at ``t = 0`` (default: rest).
    inputs : "wrench" or sequence of PointLoad, optional
        Default: ``loads.system_inputs()``.
    modal : ModalSystem, optional
        Precomputed modal form (skips building the state space).

    Returns
    -------
    Response
    """
    ms = modal if modal is not None else modal_system(
        model, inputs=loads.system_inputs() if inputs is None else inputs, outputs=outputs,
        damping=damping, points=points)
    t = np.asarray(t, dtype=float).ravel()
    e0, de0 = _initial_modal(ms, x0)
    eta, deta = modal_response(ms, loads, t, e0, de0, rates=bool(np.any(ms.Cv)))
    q = ms.shapes @ eta
    y = ms.Cq @ q
    qd = None
    if deta is not None:
        qd = ms.shapes @ deta
        y = y + ms.Cv @ qd
    if np.any(ms.D):
        y = y + ms.D @ loads.evaluate(t, ms.input_names)
    states = np.vstack([q, qd]) if qd is not None else None
    return Response(t, y, ms.output_names, signal_units(model, ms.sys), states, "closed form", loads,
                    ms.situation, ms.reading)


def simulate(model: Model, loads: Loads, t: ArrayLike, outputs: Sequence[str] = ("displacement",),
             damping: DampingSpec = None, x0: ArrayLike | None = None, points: Sequence[PointOutput] = (),
             inputs: str | Sequence[PointLoad] | None = None) -> Response:
    """Time simulation with ``control.forced_response`` (inputs linearly interpolated between samples).

    ``t`` must be an equally spaced grid starting at 0; the error with respect to the exact response
    is that of the piecewise-linear interpolation of the inputs, ``O(ω² h²)``.
    """
    import control  # deliberately lazy: python-control takes ~1 s to import (docs/architecture.md)
    sys = statespace(model, inputs=loads.system_inputs() if inputs is None else inputs, outputs=outputs,
                     damping=damping, points=points)
    t = np.asarray(t, dtype=float).ravel()
    if t.size < 2:
        raise InputError("t", "needs at least two equally spaced times")
    X0 = np.zeros(sys.nstates) if x0 is None else np.asarray(x0, dtype=float)
    u = loads.evaluate(t, sys.input_labels)
    res = control.forced_response(sys, T=t, U=u, X0=X0)
    return Response(np.asarray(res.time), np.asarray(res.outputs).reshape(sys.noutputs, -1),
                    tuple(sys.output_labels), signal_units(model, sys), np.asarray(res.states), "forced_response",
                    loads, model.situation, model.platform.reading)
