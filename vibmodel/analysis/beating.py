r"""Beating: predicted from the closed-form response, and detected in sampled signals.

In a linear model beats come only from pairs of close frequency components: the forcing pulsations
and the (damped) eigenpulsations, whose free components persist in the undamped response from rest.
Two components ``a₁ sin(ν₁t + …) + a₂ sin(ν₂t + …)`` (``a₁ ≥ a₂``) have the envelope
``√(a₁² + a₂² + 2a₁a₂ cos(Δν t + …))``: beat period ``2π/|ν₁ − ν₂|``, modulation depth
``(max − min)/(max + min) = a₂/a₁``.

*Predicted* (:func:`predict_beats`): the components of every output are computed exactly
(forced phasors from the modal FRF; free phasors from the modal initial conditions that cancel the
particular solution at ``t = 0``); degenerate modes are merged into one component. A pair beats in an
output when its relative gap ``|ν₁ − ν₂|/max(ν₁, ν₂)`` is below ``rel_gap`` (10 %), its amplitude
ratio ``a₂/a₁`` is at least ``min_ratio`` and ``a₁`` is at least ``significance`` times the largest
oscillating component of that output.

*Detected* (:func:`detect_beats`): from uniformly sampled values — spectral peaks of the Hann-windowed,
zero-padded FFT (amplitudes from the coherent gain, frequencies by Gaussian interpolation), the same
pair criteria, each candidate confirmed by the Hilbert envelope of the band around the pair (its
modulation depth and its own dominant period). A record must span about three beat periods for the
two peaks to be resolved.
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from ..errors import InputError
from ..mechanics.platform import Model
from ..system import DampingSpec, Loads
from .frequency import frf_matrix
from .modal import ModalSystem, forcing_phasors, modal_system, signal_index

if TYPE_CHECKING:
    from matplotlib.axes import Axes

REL_GAP = 0.10
MIN_RATIO = 0.10
SIGNIFICANCE = 0.05


@dataclass(frozen=True)
class Component:
    """A frequency component of an output: amplitude (at ``t = 0`` for damped free components)."""

    omega: float
    amplitude: float
    source: str        # "forcing" or "mode 3" / "modes 1,2"
    decay: float = 0.0  # 1/s (free components with damping)

    def to_dict(self) -> dict:
        return {"omega": float(self.omega), "amplitude": float(self.amplitude), "source": self.source,
                "decay": float(self.decay)}


@dataclass(frozen=True)
class Beat:
    """A beating pair in one output.

    Attributes
    ----------
    output : str
    omega1, omega2 : float
        The two pulsations (1/s), ``omega1 < omega2``.
    amplitude1, amplitude2 : float
    sources : tuple of str
        Where the components come from (predicted) or ``("spectrum", "spectrum")`` (detected).
    period : float
        ``2π/|ω₂ − ω₁|``, s.
    depth : float
        Modulation depth ``a_min/a_max`` (predicted) or measured from the envelope (detected).
    envelope_period : float
        Period of the Hilbert envelope (detected only; nan for predicted).
    observable : bool
        Predicted: the beat period fits the analysed window at least 3 times and is shorter than the
        decay time ``1/σ`` of a damped free component; detected: always True.
    """

    output: str
    omega1: float
    omega2: float
    amplitude1: float
    amplitude2: float
    sources: tuple[str, str]
    period: float
    depth: float
    envelope_period: float = float("nan")
    observable: bool = True

    @property
    def relative_gap(self) -> float:
        return abs(self.omega2 - self.omega1) / max(self.omega1, self.omega2)

    def to_dict(self) -> dict:
        d = {k: (float(v) if isinstance(v, (float, np.floating)) else v) for k, v in self.__dict__.items()}
        d["sources"] = list(self.sources)
        d["relative_gap"] = float(self.relative_gap)
        d["envelope_period"] = None if not np.isfinite(self.envelope_period) else float(self.envelope_period)
        return d


@dataclass(frozen=True)
class BeatingReport:
    """Beats found in a set of outputs (python-control-style result object).

    Made by :func:`predict_beats` (from the exact components) or :func:`detect_beats` (from samples).

    Attributes
    ----------
    beats : tuple of Beat
    components : dict
        Output name → list of :class:`Component` (the spectrum the decision was made on).
    method : str
        ``"predicted"`` or ``"detected"``.
    window : float
        Length of the analysed (or assumed) record, s (``inf``: unlimited).
    rel_gap, min_ratio, significance : float
        The thresholds.
    resonant : tuple of str
        Outputs with an exact undamped resonance (secular growth, not a beat).
    label : str
    """

    beats: tuple[Beat, ...]
    components: dict[str, list[Component]]
    method: str
    window: float = float("inf")
    rel_gap: float = REL_GAP
    min_ratio: float = MIN_RATIO
    significance: float = SIGNIFICANCE
    resonant: tuple = ()
    label: str = ""

    @property
    def beating(self) -> bool:
        """True if any observable beat was found."""
        return any(b.observable for b in self.beats)

    def outputs(self) -> tuple:
        """Outputs with an observable beat."""
        return tuple(dict.fromkeys(b.output for b in self.beats if b.observable))

    def to_dict(self) -> dict:
        return {"method": self.method, "label": self.label, "beating": self.beating,
                "window": None if not np.isfinite(self.window) else float(self.window),
                "thresholds": {"rel_gap": self.rel_gap, "min_ratio": self.min_ratio, "significance": self.significance},
                "beats": [b.to_dict() for b in self.beats], "resonant_outputs": list(self.resonant),
                "components": {k: [c.to_dict() for c in v] for k, v in self.components.items()}}

    def to_markdown(self) -> str:
        lines = ["| output | ω₁ (1/s) | ω₂ (1/s) | sources | amplitude ratio | beat period (s) | depth | observable |",
                 "|---|---|---|---|---|---|---|---|"]
        for b in self.beats:
            ratio = min(b.amplitude1, b.amplitude2) / max(b.amplitude1, b.amplitude2)
            lines.append(f"| {b.output} | {b.omega1:.4g} | {b.omega2:.4g} | {' + '.join(b.sources)} | {ratio:.3f} | "
                         f"{b.period:.4g} | {b.depth:.3f} | {'yes' if b.observable else 'no (window)'} |")
        if not self.beats:
            lines.append("| (none) | | | | | | | |")
        return "\n".join(lines) + "\n"

    def plot(self, output: str | None = None, ax: Axes | None = None) -> Axes:
        """Stem plot of the components of ``output`` (default: the first beating output) with the pairs marked."""
        import matplotlib.pyplot as plt
        if ax is None:
            _, ax = plt.subplots()
        names = list(self.components)
        if output is None:
            output = self.outputs()[0] if self.outputs() else (names[0] if names else None)
        if output is None:
            return ax
        signal_index(output, names, "output")
        comps = self.components[output]
        if comps:
            ax.stem([c.omega for c in comps], [c.amplitude for c in comps])
        for b in self.beats:
            if b.output == output:
                ax.axvspan(b.omega1, b.omega2, color="tab:red", alpha=0.2)
        ax.set_xlabel("pulsation (1/s)")
        ax.set_ylabel(f"amplitude of {output}")
        ax.set_title(f"{self.method} components — {self.label}")
        return ax


def _check_thresholds(rel_gap: float, min_ratio: float, significance: float) -> None:
    for name, v in (("rel_gap", rel_gap), ("min_ratio", min_ratio), ("significance", significance)):
        if not np.isfinite(v) or not 0 < v <= 1:
            raise InputError(name, f"must be in (0, 1], got {v}")


def _pairs(output: str, comps: Sequence[Component], rel_gap: float, min_ratio: float, significance: float,
           window: float) -> list[Beat]:
    """Beating pairs among ``comps`` (list of Component) of one output."""
    osc = [c for c in comps if c.omega > 0 and np.isfinite(c.amplitude)]
    if len(osc) < 2:
        return []
    top = max(c.amplitude for c in osc)
    out = []
    osc.sort(key=lambda c: c.omega)
    for i in range(len(osc)):
        for j in range(i + 1, len(osc)):
            c1, c2 = osc[i], osc[j]
            gap = (c2.omega - c1.omega) / c2.omega
            if gap >= rel_gap:
                break
            if gap == 0:
                continue
            big, small = max(c1.amplitude, c2.amplitude), min(c1.amplitude, c2.amplitude)
            if big < significance * top or small < min_ratio * big:
                continue
            period = 2 * np.pi / (c2.omega - c1.omega)
            # observable: three periods fit the window, and a decaying component lives a beat period
            life = min(1 / c.decay if c.decay > 0 else np.inf for c in (c1, c2))
            out.append(Beat(output, c1.omega, c2.omega, c1.amplitude, c2.amplitude, (c1.source, c2.source),
                            period, small / big, float("nan"), bool(period * 3 <= window and period <= life)))
    return out


# ----------------------------------------------------------------------------------------------
# predicted
# ----------------------------------------------------------------------------------------------
def _steady_start(ms: ModalSystem, s: np.ndarray, A: np.ndarray, lam1: np.ndarray,
                  lam2: np.ndarray) -> tuple[np.ndarray, np.ndarray, set[int]]:
    """Modal steady state ``η_p(0), η̇_p(0)`` (``η_p = Im Σ a e^{st}/((s−λ1)(s−λ2))``) and the modes
    forced exactly at an undamped resonance (no steady state: secular growth)."""
    n = ms.n
    eta_p0, deta_p0 = np.zeros(n), np.zeros(n)
    resonant_modes: set[int] = set()
    for k in range(n):
        for j, sj in enumerate(s):
            den = (sj - lam1[k]) * (sj - lam2[k])
            if A[k, j] == 0:
                continue
            if abs(den) <= 1e-14 * max(abs(sj) ** 2, abs(lam1[k]) ** 2, 1e-300):
                resonant_modes.add(k)
                continue
            eta_p0[k] += (A[k, j] / den).imag
            deta_p0[k] += (A[k, j] * sj / den).imag
    return eta_p0, deta_p0, resonant_modes


def _free_phasors(ms: ModalSystem, eh: np.ndarray, vh: np.ndarray, lam1: np.ndarray, rep: np.ndarray,
                  skip: set[int]) -> list[tuple[int, float, float, np.ndarray]]:
    """``(mode, ω_d, σ, output phasors)`` of the free vibration of every underdamped mode:
    ``e^{−σt}(A cos ω_d t + B sin ω_d t) = Im((B + iA) e^{iω_d t})``."""
    Aq, Av = ms.Cq @ ms.shapes, ms.Cv @ ms.shapes
    free = []
    for k in range(ms.n):
        if rep[k] or lam1[k].imag <= 0 or k in skip:
            continue
        wd, sig = lam1[k].imag, -lam1[k].real
        Z = (vh[k] + sig * eh[k]) / wd + 1j * eh[k]
        free.append((k, wd, sig, (Aq[:, k] + lam1[k] * Av[:, k]) * Z))
    return free


def _forced_phasors(ms: ModalSystem, loads: Loads, s: np.ndarray) -> list[tuple[float, np.ndarray]]:
    """``(ω, output phasors)`` of the steady response at every forcing pulsation."""
    omegas = [sj.imag for sj in s if sj.imag > 0]
    if not omegas:
        return []
    H = frf_matrix(ms, np.array(omegas))            # (ny, nu, nw)
    _, terms = loads.matrix(ms.input_names)
    forced = []
    for wi, w in enumerate(omegas):
        u = np.zeros(len(ms.input_names), dtype=complex)
        for jj, a, om, ph in terms:
            if om == w:
                u[jj] += a * np.exp(1j * ph)
        forced.append((w, H[:, :, wi] @ u))
    return forced


def _components_of(o: int, forced: list, free: list, merge_rtol: float) -> list[Component]:
    """Components of output ``o``, ascending in ω; free components with equal ω_d (degenerate modes) merged."""
    lst = [Component(float(w), float(abs(Y[o])), "forcing") for w, Y in forced if np.isfinite(Y[o])]
    groups: list[list] = []
    for k, wd, sig, Y in free:
        for g in groups:
            if abs(g[0] - wd) <= merge_rtol * wd:
                g[2].append(k)
                g[3] += Y[o]
                break
        else:
            groups.append([wd, sig, [k], complex(Y[o])])
    for wd, sig, ks, Y in groups:
        src = (f"mode {ks[0] + 1}" if len(ks) == 1 else "modes " + ",".join(str(k + 1) for k in ks))
        lst.append(Component(float(wd), float(abs(Y)), src, float(sig)))
    lst.sort(key=lambda cc: cc.omega)
    return lst


def output_components(ms: ModalSystem, loads: Loads, x0: ArrayLike | None = None,
                      merge_rtol: float = 1e-9) -> tuple[dict[str, list[Component]], list[str]]:
    """Exact frequency components of every output of ``ms`` under ``loads`` (from rest or ``x0``).

    Returns
    -------
    components : dict
        Output name → list of :class:`Component` (forced at each ω; free at each damped
        eigenpulsation ``ω_d = p√(1−ζ²)``, degenerate modes merged).
    resonant : list of str
        Outputs with an exact undamped resonance (``ω = p_k`` excited): secular growth.
    """
    lam1, lam2, rep = ms.roots()
    s, A = forcing_phasors(ms, loads)
    n = ms.n
    Aq, Av = ms.Cq @ ms.shapes, ms.Cv @ ms.shapes
    eta_p0, deta_p0, resonant_modes = _steady_start(ms, s, A, lam1, lam2)
    if x0 is not None:
        x0 = np.asarray(x0, dtype=float)
        PM = ms.shapes.T @ ms.mass
        e0, v0 = PM @ x0[:n], PM @ x0[n:]
    else:
        e0, v0 = np.zeros(n), np.zeros(n)
    free = _free_phasors(ms, e0 - eta_p0, v0 - deta_p0, lam1, rep, resonant_modes)
    forced = _forced_phasors(ms, loads, s)
    comps = {name: _components_of(o, forced, free, merge_rtol) for o, name in enumerate(ms.output_names)}
    scale_out = np.array([max([cc.amplitude for cc in comps[name]] + [0.0]) for name in ms.output_names])
    resonant = [name for o, name in enumerate(ms.output_names)
                if any(abs(Aq[o, k]) + abs(Av[o, k]) > 0 for k in resonant_modes)]
    # drop round-off (decoupled outputs): outputs whose largest component is below 1e-9 of the largest
    # of all outputs (the rule of detect_beats), and components below 1e-9 of their output's largest
    ref = float(scale_out.max()) if scale_out.size else 0.0
    for o, name in enumerate(ms.output_names):
        if scale_out[o] <= 1e-9 * ref:
            comps[name] = []
        else:
            comps[name] = [cc for cc in comps[name] if cc.amplitude > 1e-9 * scale_out[o]]
    return comps, resonant


def predict_beats(model: Model, loads: Loads, outputs: Sequence[str] = ("displacement",), damping: DampingSpec = None,
                  x0: ArrayLike | None = None, window: float = np.inf,
                  rel_gap: float = REL_GAP, min_ratio: float = MIN_RATIO, significance: float = SIGNIFICANCE,
                  modal: ModalSystem | None = None, label: str = "") -> BeatingReport:
    """Beats predicted from the exact frequency components of the response.

    Parameters
    ----------
    model : Model
    loads : Loads
    outputs, damping : see :func:`vibmodel.statespace.statespace`
    x0 : array_like, optional
        Initial state ``[q; q̇]`` (default rest).
    window : float
        Record length (s) against which beats are flagged observable (period ≤ window/3).
    rel_gap, min_ratio, significance : float
        Pair criteria (see module docstring).

    Returns
    -------
    BeatingReport
    """
    _check_thresholds(rel_gap, min_ratio, significance)
    ms = modal if modal is not None else modal_system(model, loads.system_inputs(), outputs, damping)
    comps, resonant = output_components(ms, loads, x0)
    beats = []
    for name, lst in comps.items():
        beats += _pairs(name, lst, rel_gap, min_ratio, significance, window)
    beats.sort(key=lambda b: (-b.period if np.isfinite(b.period) else 0, b.output))
    return BeatingReport(tuple(beats), comps, "predicted", float(window), rel_gap, min_ratio, significance,
                         tuple(resonant), label or f"{ms.situation} ({ms.reading} reading)")


# ----------------------------------------------------------------------------------------------
# detected
# ----------------------------------------------------------------------------------------------
def _uniform(t: ArrayLike, y: ArrayLike) -> tuple[np.ndarray, np.ndarray, float]:
    t = np.asarray(t, dtype=float).ravel()
    y = np.asarray(y, dtype=float)
    if t.size < 16:
        raise InputError("t", f"needs at least 16 samples, got {t.size}")
    dt = np.diff(t)
    h = (t[-1] - t[0]) / (t.size - 1)
    if not np.all(np.isfinite(t)) or h <= 0 or np.max(np.abs(dt - h)) > 1e-6 * h:
        raise InputError("t", "samples must be uniformly spaced and increasing")
    if y.ndim == 1:
        y = y[None, :]
    if y.shape[-1] != t.size:
        raise InputError("y", f"needs {t.size} samples per signal, got {y.shape[-1]}")
    if not np.all(np.isfinite(y)):
        raise InputError("y", "values must be finite")
    return t, y, h


def spectral_peaks(t: ArrayLike, y: ArrayLike, pad: int = 8, floor: float = 0.01) -> list[Component]:
    """Peaks of the Hann-windowed, zero-padded amplitude spectrum of one signal.

    Returns a list of :class:`Component` (pulsation in 1/s by Gaussian interpolation of the three
    top bins, amplitude from the window's coherent gain), ignoring peaks below ``floor`` times the
    largest and those within two resolution cells of 0.
    """
    t, Y, h = _uniform(t, y)
    x = Y[0] - np.mean(Y[0])
    n = x.size
    w = np.hanning(n)
    nfft = int(2 ** np.ceil(np.log2(n * pad)))
    X = np.abs(np.fft.rfft(x * w, nfft)) * 2 / w.sum()
    f = np.fft.rfftfreq(nfft, h)
    T = n * h
    if X.max() == 0:
        return []
    i = np.arange(1, X.size - 1)
    is_peak = (X[i] > X[i - 1]) & (X[i] >= X[i + 1]) & (X[i] >= floor * X.max()) & (f[i] > 2.0 / T)
    out = []
    for k in i[is_peak]:
        a, b, c = np.log(X[k - 1] + 1e-300), np.log(X[k]), np.log(X[k + 1] + 1e-300)
        den = a - 2 * b + c
        d = 0.5 * (a - c) / den if den != 0 else 0.0
        fk = f[k] + d * (f[1] - f[0])
        amp = float(np.exp(b - 0.25 * (a - c) * d))
        out.append(Component(float(2 * np.pi * fk), amp, "spectrum"))
    return out


def band_envelope(t: ArrayLike, y: ArrayLike, lo: float, hi: float) -> np.ndarray:
    """Hilbert envelope of ``y`` restricted to the band ``lo < ω < hi`` (1/s) by an FFT mask."""
    t, Y, h = _uniform(t, y)
    x = Y[0] - np.mean(Y[0])
    X = np.fft.fft(x)
    f = np.fft.fftfreq(x.size, h) * 2 * np.pi
    mask = (f > lo) & (f < hi)
    return np.abs(np.fft.ifft(np.where(mask, 2 * X, 0)))


def _envelope_period(t: np.ndarray, env: np.ndarray) -> tuple[float, float]:
    """(depth, period) of an envelope over its central 80 %."""
    n = env.size
    core = env[n // 10: n - n // 10]
    tc = t[n // 10: n - n // 10]
    if core.size < 16 or core.max() <= 0:
        return 0.0, float("nan")
    depth = float((core.max() - core.min()) / (core.max() + core.min()))
    comps = spectral_peaks(tc, core, pad=8, floor=0.05)
    if not comps:
        return depth, float("nan")
    best = max(comps, key=lambda c: c.amplitude)
    return depth, float(2 * np.pi / best.omega)


def _pair_band(b: Beat, peaks: Sequence[Component]) -> tuple[float, float]:
    """The band (1/s) around a spectral pair: up to its neighbouring peaks, at most one gap beyond it."""
    others = [c.omega for c in peaks if c.omega < b.omega1 or c.omega > b.omega2]
    dw = b.omega2 - b.omega1
    below = [w for w in others if w < b.omega1]
    above = [w for w in others if w > b.omega2]
    lo = max([b.omega1 - dw] + [(w + b.omega1) / 2 for w in below])
    hi = min([b.omega2 + dw] + [(w + b.omega2) / 2 for w in above])
    return lo, hi


def _envelope_confirms(b: Beat, depth: float, tp: float) -> bool:
    """Whether the envelope confirms a spectral pair: depth ≥ half the expected ``a₂/a₁`` and its
    period within 10 % of the spectral one."""
    expected = min(b.amplitude1, b.amplitude2) / max(b.amplitude1, b.amplitude2)
    return bool(depth >= 0.5 * expected and np.isfinite(tp) and abs(tp / b.period - 1) < 0.1)


def detect_beats(t: ArrayLike, y: ArrayLike, names: Sequence[str] | None = None, rel_gap: float = REL_GAP, min_ratio: float = MIN_RATIO,
                 significance: float = SIGNIFICANCE, label: str = "", atol: float = 0.0,
                 batch_rtol: float = 1e-9) -> BeatingReport:
    """Beats detected in uniformly sampled signals (e.g. an FMU's output CSV).

    Parameters
    ----------
    t : array_like (nt,)
        Uniform sample times, s.
    y : array_like (nt,) or (n_signals, nt)
    names : sequence of str, optional
        Signal names (default ``y0, y1, …``).
    rel_gap, min_ratio, significance : float
        The pair criteria of :func:`predict_beats`.
    atol : float
        Signals whose largest spectral peak is at most ``atol`` are ignored.
    batch_rtol : float
        Signals whose largest peak is at most ``batch_rtol`` times the largest of the batch are ignored
        (round-off in decoupled outputs).

    Returns
    -------
    BeatingReport
        ``method="detected"``; each beat carries the spectral period ``2π/Δω`` and the period and
        depth of the band-limited Hilbert envelope, which must confirm it (depth ≥ half the expected
        ``a₂/a₁`` and envelope period within 10 % of the spectral one).
    """
    _check_thresholds(rel_gap, min_ratio, significance)
    t, Y, h = _uniform(t, y)
    names = [f"y{i}" for i in range(Y.shape[0])] if names is None else list(names)
    if len(names) != Y.shape[0]:
        raise InputError("names", f"needs {Y.shape[0]} names, got {len(names)}")
    T = t[-1] - t[0] + h
    comps, beats = {}, []
    all_peaks = [spectral_peaks(t, row) for row in Y]
    tops = [max([c.amplitude for c in pk] + [0.0]) for pk in all_peaks]
    floor = max(atol, batch_rtol * max(tops + [0.0]))
    for name, row, peaks, top in zip(names, Y, all_peaks, tops, strict=True):
        if top <= floor:                           # round-off signal (decoupled output)
            peaks = []
        comps[name] = peaks
        for b in _pairs(name, peaks, rel_gap, min_ratio, significance, np.inf):
            depth, tp = _envelope_period(t, band_envelope(t, row, *_pair_band(b, peaks)))
            if _envelope_confirms(b, depth, tp):
                beats.append(Beat(name, b.omega1, b.omega2, b.amplitude1, b.amplitude2, ("spectrum", "spectrum"),
                                  b.period, depth, tp, True))
    return BeatingReport(tuple(beats), comps, "detected", float(T), rel_gap, min_ratio, significance, (), label)


def compare(predicted: BeatingReport, detected: BeatingReport, rtol: float = 0.02) -> dict:
    """Match observable predicted beats with detected ones (same output, period within ``rtol``).

    Returns a dict with ``matched``, ``missed`` (predicted, not detected) and ``spurious`` lists.
    """
    pred = [b for b in predicted.beats if b.observable]
    det = list(detected.beats)
    matched, missed = [], []
    for b in pred:
        hit = [d for d in det if d.output == b.output and abs(d.period / b.period - 1) <= rtol]
        if hit:
            matched.append((b, hit[0]))
            det.remove(hit[0])
        else:
            missed.append(b)
    return {"matched": matched, "missed": missed, "spurious": det}
