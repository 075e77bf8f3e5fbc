r"""Frequency response (exact modal form), resonance tables and Bode plots.

With the mass-normalised modes ``Φ`` and classical modal damping ``c_k`` (see
:mod:`vibmodel.analysis.response`), the frequency response of the generalised coordinates is

    H_q(ω) = Σ_k φ_k φ_kᵀ G / (p_k² − ω² + i c_k ω),      G = U_rᵀ η B_w   (eqs. 17, 25, 27),

and an output ``y = C_q q + C_v q̇ + D u`` has ``H_y(ω) = (C_q + iω C_v) H_q(ω) + D``. For the wrench
inputs and displacement outputs this equals ``(ηK − ω² ηM)⁻¹ η`` (all chains elastic) and
``U_r (U_rᵀ (ηK − ω² ηM) U_r)⁻¹ U_rᵀ η`` (one rigid chain). All frequencies are pulsations in 1/s
(rad/s), as in python-control.
"""
from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike
from scipy import optimize

from ..errors import InputError
from ..mechanics.platform import Model
from ..system import DampingSpec, Loads, PointLoad, PointOutput, signal_units
from .modal import ModalSystem, modal_system, signal_index

if TYPE_CHECKING:
    from matplotlib.axes import Axes

#: participation below which a mode is not listed for an input/output pair
PARTICIPATION_FLOOR = 1e-9
#: residue (relative to max|C φ|·max|φᵀ G|) below which an input/output pair is treated as decoupled
RESIDUE_RTOL = 1e-9


def check_grid(omega: ArrayLike, path: str = "omega") -> np.ndarray:
    """Validated frequency grid (1/s): non-empty, finite, ≥ 0; raises :class:`InputError` naming ``path``."""
    w = np.asarray(omega, dtype=float).ravel()
    if w.size == 0:
        raise InputError(path, "the frequency grid is empty")
    if not np.all(np.isfinite(w)):
        raise InputError(path, "frequencies must be finite")
    if np.any(w < 0):
        raise InputError(path, f"frequencies must be >= 0 (1/s), got {w.min()}")
    return w


def default_grid(p: np.ndarray, n: int = 2000) -> np.ndarray:
    """A log grid (1/s) from a decade below the lowest non-zero eigenpulsation to one above the highest."""
    p = np.asarray(p, dtype=float)
    pos = p[p > 0]
    if pos.size == 0:
        return np.logspace(-1, 3, n)
    return np.logspace(np.log10(pos.min()) - 1, np.log10(pos.max()) + 1, n)


def _need(model: Model | None) -> Model:
    """The model, required when no precomputed ``modal`` form is given."""
    if model is None:
        raise InputError("model", "needed unless a precomputed modal= system is given")
    return model


def _modal_factors(ms: ModalSystem) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(Aq, Av, Bm)``: ``C_q Φ``, ``C_v Φ``, ``Φᵀ G``."""
    return ms.Cq @ ms.shapes, ms.Cv @ ms.shapes, ms.shapes.T @ ms.G


def frf_matrix(ms: ModalSystem, omega: ArrayLike, out_idx: Sequence[int] | None = None,
               in_idx: Sequence[int] | None = None) -> np.ndarray:
    """FRF array ``H[o, i, w]`` (complex) by the modal sum; vectorised over frequency.

    Undamped poles (``ω = p_k``, ``c_k = 0``) give ``inf``/``nan`` entries.
    """
    w = check_grid(omega)
    Aq, Av, Bm = _modal_factors(ms)
    o = slice(None) if out_idx is None else list(out_idx)
    i = slice(None) if in_idx is None else list(in_idx)
    Aq, Av, Bm, D = Aq[o], Av[o], Bm[:, i], ms.D[o][:, i]
    ny, nu, n = Aq.shape[0], Bm.shape[1], ms.n
    a = ms.p[:, None] ** 2 - w[None, :] ** 2                  # (n, nw): 1/(a + ib) = (a − ib)/(a² + b²)
    b = ms.c[:, None] * w[None, :]
    with np.errstate(divide="ignore", invalid="ignore"):
        den = a * a + b * b
        Rr, Ri = a / den, -b / den
    # residues (n, ny·nu) → H (ny·nu, nw) by real matrix products, contiguous in frequency
    res_q = (Aq[:, :, None] * Bm[None, :, :]).transpose(1, 0, 2).reshape(n, ny * nu).T.copy()
    H = np.empty((ny * nu, w.size), dtype=complex)
    with np.errstate(invalid="ignore"):
        H.real = res_q @ Rr
        H.imag = res_q @ Ri
        if np.any(Av):
            res_v = (Av[:, :, None] * Bm[None, :, :]).transpose(1, 0, 2).reshape(n, ny * nu).T.copy()
            H += (res_v @ Rr + 1j * (res_v @ Ri)) * (1j * w[None, :])
    H = H.reshape(ny, nu, w.size)
    if np.any(D):
        H = H + D[:, :, None]
    return H


@dataclass(frozen=True)
class FrequencyResponse:
    """FRF of a system on a grid.

    Attributes
    ----------
    omega : ndarray (nw,)
        Pulsations, 1/s.
    H : ndarray (n_out, n_in, nw), complex
    input_names, output_names : tuple of str
    eigenpulsations : ndarray
    """

    omega: np.ndarray
    H: np.ndarray
    input_names: tuple
    output_names: tuple
    eigenpulsations: np.ndarray = field(default_factory=lambda: np.zeros(0))
    units: dict = field(default_factory=dict)

    @property
    def magnitude(self) -> np.ndarray:
        return np.abs(self.H)

    @property
    def phase(self) -> np.ndarray:
        """Phase in rad, unwrapped along frequency."""
        return np.unwrap(np.angle(self.H), axis=-1)

    def pair(self, inp: str, out: str) -> np.ndarray:
        """``H`` of one input/output pair."""
        return self.H[signal_index(out, self.output_names, "outputs")[0], signal_index(inp, self.input_names, "inputs")[0]]

    def to_dict(self) -> dict:
        return {"omega": self.omega.tolist(), "inputs": list(self.input_names), "outputs": list(self.output_names),
                "magnitude": np.abs(self.H).tolist(), "phase_deg": np.degrees(self.phase).tolist(),
                "eigenpulsations": [float(v) for v in self.eigenpulsations]}

    def plot(self, pairs: Sequence[tuple[str, str]] | None = None, axes: Sequence[Axes] | None = None,
             title: str | None = None) -> Sequence[Axes]:
        """Bode plot (magnitude and phase vs pulsation, python-control style) of ``pairs`` ((input, output) tuples)."""
        return bode_plot(self, pairs, axes=axes, title=title)


def frequency_response(model: Model | None, omega: ArrayLike | None = None, inputs: str | Sequence[PointLoad] = "wrench",
                       outputs: Sequence[str] = ("displacement",), damping: DampingSpec = None,
                       points: Sequence[PointOutput] = (), modal: ModalSystem | None = None) -> FrequencyResponse:
    """Exact FRF of ``statespace(model, inputs, outputs, damping)`` by modal superposition.

    Parameters
    ----------
    model : Model
    omega : array_like, optional
        Pulsations (1/s); default :func:`default_grid`.
    inputs, outputs, damping, points : see :func:`vibmodel.system.statespace`
    modal : ModalSystem, optional
        Precomputed modal form.

    Returns
    -------
    FrequencyResponse
    """
    ms = modal if modal is not None else modal_system(_need(model), inputs, outputs, damping, points)
    w = default_grid(ms.p) if omega is None else check_grid(omega)
    return FrequencyResponse(w, frf_matrix(ms, w), ms.input_names, ms.output_names, ms.p.copy(),
                             signal_units(model, ms.sys) if model is not None else {})


def bode_plot(fr: FrequencyResponse, pairs: Sequence[tuple[str, str]] | None = None, axes: Sequence[Axes] | None = None,
              title: str | None = None) -> Sequence[Axes]:
    """Magnitude (log-log) and phase (deg, semilog) of chosen pairs; eigenpulsations dotted. Returns the two Axes."""
    import matplotlib.pyplot as plt
    if pairs is None:
        pairs = [(i, o) for i in fr.input_names for o in fr.output_names][:6]
    if axes is None:
        fig, axes = plt.subplots(2, 1, sharex=True, figsize=(8, 6))
    ax_m, ax_p = axes
    for inp, out in pairs:
        h = fr.pair(inp, out)
        line, = ax_m.loglog(fr.omega, np.abs(h), label=f"{inp} → {out}", lw=1)
        ax_p.semilogx(fr.omega, np.degrees(np.unwrap(np.angle(h))), color=line.get_color(), lw=1)
    for p in fr.eigenpulsations:
        if p > 0:
            for ax in axes:
                ax.axvline(p, color="0.6", ls=":", lw=0.8)
    ax_m.set_ylabel("Magnitude")
    ax_p.set_ylabel("Phase [deg]")
    ax_p.set_xlabel("Frequency [rad/sec]")
    for ax in axes:
        ax.grid(True, which="both", alpha=0.3)
    ax_m.legend(fontsize="small")
    ax_m.set_title(title or "Bode plot")
    return axes


# ----------------------------------------------------------------------------------------------
# resonances
# ----------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class ResonanceRow:
    """One resonance of one input/output pair.

    Attributes
    ----------
    input, output : str
    modes : tuple of int
        Mode indices (into the descending eigenpulsations) of this (possibly degenerate) eigenpulsation.
    eigenpulsation : float
        ``p`` (1/s).
    peak_frequency : float
        Pulsation of the local maximum of ``|H|`` (1/s): ``p`` without damping; ``nan`` if masked.
    peak_gain : float
        ``|H|`` at the peak (``inf`` without damping).
    infinite : bool
        True for an undamped resonance (unbounded gain).
    participation : float
        Share of this mode in the pair's quasi-static compliance, ``|r_g|/p_g² / Σ_h |r_h|/p_h²``,
        with the residue ``r_g = Σ_{k∈g} (C_q + i p_g C_v) φ_k φ_kᵀ G``.
    residue : float
        ``|r_g|`` (output unit per input unit, times s⁻²).
    bandwidth : float
        Half-power bandwidth (1/s): width of the band around the peak where ``|H| ≥ peak/√2``
        (0 without damping; ``nan`` if the band is not bounded by the neighbouring modes).
    """

    input: str
    output: str
    modes: tuple
    eigenpulsation: float
    peak_frequency: float
    peak_gain: float
    infinite: bool
    participation: float
    residue: float
    bandwidth: float

    def to_dict(self) -> dict:
        d = dict(self.__dict__)
        d["modes"] = list(self.modes)
        for k in ("peak_gain", "bandwidth", "peak_frequency"):
            v = d[k]
            d[k] = None if (v is None or not np.isfinite(v)) else float(v)
        d["infinite"] = bool(self.infinite)
        return d


@dataclass(frozen=True)
class ForcingMargin:
    """Distance between a forcing pulsation and the nearest eigenpulsation (1/s)."""

    omega: float
    nearest_eigenpulsation: float
    mode: int
    gap: float
    relative_gap: float

    def to_dict(self) -> dict:
        return {k: (int(v) if k == "mode" else float(v)) for k, v in self.__dict__.items()}


@dataclass(frozen=True)
class Resonances:
    """Resonance table of a system (python-control-style result object).

    Attributes
    ----------
    rows : tuple of ResonanceRow
    margins : tuple of ForcingMargin
    eigenpulsations : ndarray
    damped : bool
    situation, reading : str
    """

    rows: tuple
    margins: tuple
    eigenpulsations: np.ndarray
    damped: bool
    situation: str = ""
    reading: str = ""
    frf: FrequencyResponse | None = None

    def to_dict(self) -> dict:
        return {"situation": self.situation, "reading": self.reading, "damped": self.damped,
                "eigenpulsations": [float(v) for v in self.eigenpulsations],
                "rows": [r.to_dict() for r in self.rows], "forcing_margins": [m.to_dict() for m in self.margins]}

    def to_markdown(self, max_rows: int | None = None) -> str:
        """The table as Markdown."""
        lines = ["| input | output | mode(s) | p (1/s) | peak ω (1/s) | peak gain | participation | half-power bandwidth (1/s) |",
                 "|---|---|---|---|---|---|---|---|"]
        for r in self.rows[:max_rows]:
            gain = "∞ (undamped)" if r.infinite else f"{r.peak_gain:.4g}"
            lines.append(f"| {r.input} | {r.output} | {','.join(str(m + 1) for m in r.modes)} | {r.eigenpulsation:.4g} | "
                         f"{r.peak_frequency:.4g} | {gain} | {r.participation:.3f} | {r.bandwidth:.3g} |")
        if self.margins:
            lines += ["", "| forcing ω (1/s) | nearest p (1/s) | mode | gap (1/s) | relative gap |", "|---|---|---|---|---|"]
            for m in self.margins:
                lines.append(f"| {m.omega:.4g} | {m.nearest_eigenpulsation:.4g} | {m.mode + 1} | {m.gap:+.4g} | {m.relative_gap:+.2%} |")
        return "\n".join(lines) + "\n"

    def plot(self, pairs: Sequence[tuple[str, str]] | None = None, axes: Sequence[Axes] | None = None) -> Sequence[Axes]:
        """Bode plot of the pairs (default: the pairs of the first rows) with the peaks marked."""
        if self.frf is None:
            raise InputError("frf", "this Resonances object carries no frequency response to plot")
        if pairs is None:
            seen = []
            for r in self.rows:
                if (r.input, r.output) not in seen:
                    seen.append((r.input, r.output))
            pairs = seen[:4]
        axes = self.frf.plot(pairs, axes=axes, title=f"resonances — {self.situation}")
        for r in self.rows:
            if (r.input, r.output) in pairs and not r.infinite and np.isfinite(r.peak_frequency):
                axes[0].plot([r.peak_frequency], [r.peak_gain], "kv", ms=4)
        return axes


def mode_groups(p: np.ndarray, degenerate: Sequence[Sequence[int]]) -> list[tuple[int, ...]]:
    """Mode-index groups of equal eigenpulsations (every mode in exactly one group), descending p."""
    groups: list[tuple[int, ...]] = []
    used: set[int] = set()
    for g in degenerate:
        groups.append(tuple(g))
        used.update(g)
    groups += [(k,) for k in range(p.size) if k not in used]
    return sorted(groups, key=lambda g: -p[g[0]])


def _pair_mag(ms: ModalSystem, o: int, i: int) -> Callable[[float], float]:
    def f(w: float) -> float:
        return float(np.abs(frf_matrix(ms, np.atleast_1d(w), [o], [i])[0, 0, 0]))
    return f


def resonances(model: Model | None, inputs: str | Sequence[PointLoad] = "wrench", outputs: Sequence[str] = ("displacement",),
               damping: DampingSpec = None, loads: Loads | None = None, pairs: Sequence[tuple[str, str]] | None = None,
               points: Sequence[PointOutput] = (), modal: ModalSystem | None = None,
               omega: ArrayLike | None = None) -> Resonances:
    """Resonance table per input/output pair, and margins of forcing pulsations.

    Parameters
    ----------
    model : Model
    inputs, outputs, damping, points : see :func:`vibmodel.system.statespace`
    loads : Loads, optional
        Forcing pulsations for the margin table (``inputs`` default to ``loads.system_inputs()``).
    pairs : sequence of (input, output), optional
        Default: every pair.
    modal : ModalSystem, optional
    omega : array_like, optional
        Grid of the attached :class:`FrequencyResponse` (for plots).

    Returns
    -------
    Resonances
    """
    if loads is not None and modal is None and inputs == "wrench":
        inputs = loads.system_inputs()
    ms = modal if modal is not None else modal_system(_need(model), inputs, outputs, damping, points)
    p = ms.p
    if pairs is None:
        pairs = [(i, o) for i in ms.input_names for o in ms.output_names]
    Aq, Av, Bm = _modal_factors(ms)
    groups = [g for g in mode_groups(p, ms.degenerate) if p[g[0]] > 0]
    pg = np.array([p[g[0]] for g in groups])
    rows = []
    for inp, out in pairs:
        rows += _pair_rows(ms, (Aq, Av, Bm), groups, pg, inp, out)
    margins = _margins(loads, groups, pg)
    fr = FrequencyResponse(default_grid(p) if omega is None else check_grid(omega), np.zeros((0, 0, 0)),
                           ms.input_names, ms.output_names, p.copy())
    fr = FrequencyResponse(fr.omega, frf_matrix(ms, fr.omega), ms.input_names, ms.output_names, p.copy())
    return Resonances(tuple(rows), tuple(margins), p.copy(), bool(np.any(ms.c > 0)), ms.situation, ms.reading, fr)


def _pair_rows(ms: ModalSystem, factors: tuple[np.ndarray, np.ndarray, np.ndarray], groups: list, pg: np.ndarray,
               inp: str, out: str) -> list[ResonanceRow]:
    """The resonance rows of one input/output pair: each mode group that takes part in its static gain."""
    Aq, Av, Bm = factors
    p = ms.p
    i = ms.input_index([inp])[0]
    o = ms.output_index([out])[0]
    res = np.array([abs(sum((Aq[o, k] + 1j * p[k] * Av[o, k]) * Bm[k, i] for k in g)) for g in groups])
    # round-off floor: a residue below 1e-9 of the largest possible product is a decoupled pair
    floor = RESIDUE_RTOL * np.max(np.abs(Aq[o] + 1j * p * Av[o])) * np.max(np.abs(Bm[:, i]))
    res = np.where(res > floor, res, 0.0)
    stat = res / pg**2 if pg.size else res
    total = stat.sum()
    if total == 0:
        return []
    mag = _pair_mag(ms, o, i)
    part = stat / total
    live = [gi for gi in range(len(groups)) if part[gi] >= PARTICIPATION_FLOOR]
    rows = []
    for n_live, gi in enumerate(live):
        g, pk = groups[gi], pg[gi]
        if np.all(ms.c[list(g)] == 0):
            rows.append(ResonanceRow(inp, out, tuple(g), pk, pk, np.inf, True, part[gi], res[gi], 0.0))
            continue
        lo, hi = _search_band(pg, live, n_live, pk)
        wk, gain, bw = _peak(mag, lo, hi, pk)
        rows.append(ResonanceRow(inp, out, tuple(g), pk, wk, gain, False, part[gi], res[gi], bw))
    return rows


def _search_band(pg: np.ndarray, live: list[int], n_live: int, pk: float) -> tuple[float, float]:
    """The band searched for a peak: up to the geometric midpoints with the neighbouring live modes."""
    lower = pg[live[n_live + 1]] if n_live + 1 < len(live) else 0.0
    upper = pg[live[n_live - 1]] if n_live > 0 else np.inf
    lo = np.sqrt(pk * lower) if lower > 0 else pk / 3
    hi = np.sqrt(pk * upper) if np.isfinite(upper) else pk * 3
    return lo, hi


def _margins(loads: Loads | None, groups: list, pg: np.ndarray) -> list[ForcingMargin]:
    """The margin of each forcing pulsation of ``loads`` to the nearest eigenpulsation."""
    margins = []
    if loads is not None and pg.size:
        for w in loads.frequencies:
            j = int(np.argmin(np.abs(pg - w)))
            margins.append(ForcingMargin(float(w), float(pg[j]), int(groups[j][0]), float(w - pg[j]),
                                         float((w - pg[j]) / pg[j])))
    return margins


def _peak(mag: Callable[[float], float], lo: float, hi: float, pk: float) -> tuple[float, float, float]:
    """Local maximum of ``mag`` in ``(lo, hi)`` and its half-power bandwidth; nan if at the boundary."""
    grid = np.linspace(lo, hi, 801)
    vals = np.array([mag(w) for w in grid])
    j = int(np.argmax(vals))
    if j == 0 or j == grid.size - 1:
        return np.nan, np.nan, np.nan
    r = optimize.minimize_scalar(lambda w: -mag(w), bounds=(grid[j - 1], grid[j + 1]), method="bounded",
                                 options={"xatol": 1e-12 * pk})
    wk, gain = float(r.x), float(-r.fun)
    half = gain / np.sqrt(2)
    f = lambda w: mag(w) - half   # noqa: E731
    try:
        # the band edges: the first crossings on each side of the peak
        left = grid[:j][vals[:j] < half]
        right = grid[j + 1:][vals[j + 1:] < half]
        if left.size == 0 or right.size == 0:
            return wk, gain, np.nan
        w1 = optimize.brentq(f, left[-1], wk, xtol=1e-14 * pk)
        w2 = optimize.brentq(f, wk, right[0], xtol=1e-14 * pk)
    except ValueError:
        return wk, gain, np.nan
    return wk, gain, float(w2 - w1)
