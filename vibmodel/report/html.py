r"""The platform report: one self-contained HTML file a vibration or control engineer can trust.

:func:`build_report` computes everything (JSON-ready numbers, inline SVG figures, PNG time
histories); :func:`vibmodel.report.render.render_html` lays it out with :mod:`vibmodel.report.style`;
:func:`~vibmodel.report.render.write_report` writes it atomically. Sections (ids): ``summary``, ``reading``, ``modes``, ``mode-shapes``,
``resonances``, ``bode``, ``time-histories``, ``beating``.

The report is computed with a small modal damping, :data:`DEFAULT_DAMPING` (0.5 % of critical in
every mode), because an undamped model has infinite resonance peaks and 0/180° phase steps; the
undamped eigenpulsations are listed beside the damped peaks, and ``damping=0`` gives the undamped
model.
"""
from __future__ import annotations

import base64
import dataclasses
import io
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from ..analysis.beating import compare, detect_beats, predict_beats
from ..analysis.frequency import ForcingMargin, default_grid, frf_matrix, mode_groups, resonances
from ..analysis.response import closed_form, modal_system
from ..io import atomic_write_json, atomic_write_text
from ..presets.paper import paper_case
from ..system import Loads
from . import modeshape
from .beating_table import beating_table
from .render import write_report
from .svgplot import PALETTE, Curve, Marker, bode_svg
from .transmissibility import transmissibility_data, transmissibility_json, transmissibility_svg

#: modal damping ratio of every mode used by the report unless told otherwise (0.5 % of critical)
DEFAULT_DAMPING = 0.005
SECTIONS = ("summary", "reading", "modes", "mode-shapes", "resonances", "bode", "time-histories", "beating")
#: resonances with a smaller share of a channel's static compliance are not marked on its diagram
MARKED_PARTICIPATION = 0.01
#: log-spaced points of the Bode grid (plus dense points around each resonance)
BODE_POINTS = 360

READING_NOTES = {
    "consistent": "Consistent reading (default): every bar's stiffness uses its geometric length (A_iB_i: 2l, "
                  "B_iC_i: l). This is the physical model; the test suite checks it against an independent "
                  "3-D frame finite-element model (docs/model.md).",
    "published": "Published reading: the bar stiffness lengths are swapped (A_iB_i uses l, B_iC_i uses 2l), as the "
                 "paper's Appendix B matrices are; it reproduces the paper's printed eigenpulsations (docs/model.md).",
    "custom": "Custom platform (not one of the paper's two readings).",
}


def _png(fig: Any) -> str:
    import matplotlib.pyplot as plt
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=90, bbox_inches="tight")
    plt.close(fig)
    return base64.b64encode(buf.getvalue()).decode("ascii")


# ----------------------------------------------------------------------------------------------
# channels: units and the default view
# ----------------------------------------------------------------------------------------------
def input_unit(name: str) -> str:
    """SI unit of an input signal: ``N`` for forces (``F_*``, point loads), ``N·m`` for moments (``M_*``)."""
    return "N·m" if name.startswith("M_") else "N"


def channel_unit(out_unit: str, in_unit: str) -> str:
    """``out/in`` with the denominator bracketed when compound: ``m/N``, ``rad/(N·m)``."""
    den = f"({in_unit})" if ("·" in in_unit or "/" in in_unit) else in_unit
    return f"{out_unit}/{den}"


def _driving_point(inp: str, out: str) -> bool:
    """True for a force and the displacement along it, or a moment and the rotation about it."""
    return len(inp) == 3 and len(out) > 6 and inp[-1] == out[-1] and (inp[0] == "F") == out.startswith("delta")


def per_mode_rows(res: Any, groups: list[tuple[int, ...]]) -> list[Any]:
    """For each mode group, the resonance row of the channel where that mode dominates.

    Dominance is the mode's participation in the pair's quasi-static compliance (1 = the pair
    sees only this mode); ties go to driving-point pairs, then to the larger residue.
    """
    chosen = []
    for g in groups:
        rows = [r for r in res.rows if tuple(r.modes) == tuple(g)]
        if rows:
            chosen.append(max(rows, key=lambda r: (round(r.participation, 6), _driving_point(r.input, r.output),
                                                   r.residue)))
    return chosen


def bode_grid(p: np.ndarray, zeta: np.ndarray) -> np.ndarray:
    """Pulsations (1/s): a log grid a decade around the eigenpulsations, dense across every resonance."""
    w = [default_grid(p, BODE_POINTS)]
    for pk, z in zip(p, zeta, strict=True):
        if pk > 0:
            half = max(6 * (z if np.isfinite(z) else 0.0), 0.01)
            w.append(pk * (1 + half * np.linspace(-1, 1, 31)))
    return np.unique(np.concatenate(w))


# ----------------------------------------------------------------------------------------------
# building blocks of build_report
# ----------------------------------------------------------------------------------------------
def _mode_groups(md: Any) -> list[tuple[int, ...]]:
    return [g for g in mode_groups(md.eigenpulsations, md.degenerate) if md.eigenpulsations[g[0]] > 0]


def _block_of(dominant: list[tuple[str, float]], blocks: tuple) -> list[str] | None:
    names = {n for n, _ in dominant}
    for b in blocks:
        if names and names <= set(b):
            return list(b)
    return None


def _mode_shapes(platform: Any, model: Any, md: Any) -> dict:
    """Per mode: scaled drawing, dominant coordinates, its block; one drawing scale for all modes."""
    all_segs = [modeshape.mode_segments(platform, md.shapes_delta[:, k]) for k in range(md.dof)]
    size = modeshape.structure_size(all_segs[0]) if all_segs else 1.0
    all_segs = [modeshape.scaled(s, size) for s in all_segs]
    box = modeshape.drawing_box(all_segs)
    modes = []
    for k, segs in enumerate(all_segs):
        dom = modeshape.dominant_coordinates(md.shapes[:, k], np.asarray(model.mass), md.coordinates)
        modes.append({"mode": k + 1, "eigenpulsation": float(md.eigenpulsations[k]),
                      "dominant": [[n, s] for n, s in dom], "block": _block_of(dom, md.blocks),
                      "svg": modeshape.shape_svg(segs, box, k + 1), "anim": modeshape.animation_data(segs)})
    return {"size": size, "drawn_fraction": modeshape.DRAWN_FRACTION, "modes": modes}


def _bode(model: Any, damping: float | None, md: Any) -> dict:
    """FRFs of every wrench → displacement pair, the resonance rows and the default view's rows.

    The participations of every pair come from the undamped modal residues (cheap and damping-free);
    the damped peak, half-power bandwidth and Q are searched only on the channels the table shows.
    """

    ms = modal_system(model, "wrench", ("displacement",), damping)
    grid = bode_grid(ms.p, ms.zeta)
    every = resonances(model, modal=dataclasses.replace(ms, c=np.zeros_like(ms.c)), omega=grid[:2])
    units = dict(zip(DISPLACEMENT_NAMES, ("rad",) * 3 + ("m",) * 3, strict=True))
    groups = _mode_groups(md)
    pairs = list(dict.fromkeys((r.input, r.output) for r in per_mode_rows(every, groups)))
    res = resonances(model, modal=ms, pairs=pairs, omega=grid[:2])
    chosen = per_mode_rows(res, groups)
    H = frf_matrix(ms, grid)
    return {"ms": ms, "grid": grid, "H": H, "every": every, "res": res, "units": units, "groups": groups,
            "chosen": chosen}


def grid_peak(omega: np.ndarray, h: np.ndarray, p: float, zeta: float) -> float | None:
    """Largest ``|h|`` on the grid within ``p (1 ± 3ζ)`` (1/s); ``None`` when undamped."""
    if not zeta or not np.isfinite(zeta):
        return None
    band = np.abs(omega - p) <= 3 * zeta * p
    return float(np.abs(h[band]).max()) if band.any() else None


DISPLACEMENT_NAMES = ("theta_X", "theta_Y", "theta_Z", "delta_X", "delta_Y", "delta_Z")


def _q(r: Any) -> float | None:
    """Quality factor ``ω_peak / Δω`` (half-power) of a resonance row; ``None`` if unbounded or unknown."""
    if r.infinite or r.bandwidth is None or not np.isfinite(r.bandwidth) or r.bandwidth <= 0:
        return None
    return float(r.peak_frequency / r.bandwidth)


def _row_dict(r: Any, units: dict) -> dict:
    d = r.to_dict()
    d["unit"] = channel_unit(units.get(r.output, ""), input_unit(r.input))
    d["peak_gain_db"] = None if d["peak_gain"] is None else 20 * math.log10(d["peak_gain"])
    d["Q"] = _q(r)
    return d


def _bode_svgs(b: dict) -> dict:
    """Inline SVG Bode diagrams: the default view (one diagram per unit) and one per channel."""
    ms, grid, H, units = b["ms"], b["grid"], b["H"], b["units"]
    label = {g: "mode " + ",".join(str(k + 1) for k in g) for g in b["groups"]}
    ins, outs = list(ms.input_names), list(ms.output_names)

    def h(i: str, o: str) -> np.ndarray:
        return H[outs.index(o), ins.index(i)]

    def markers(rows: list[Any]) -> list[Marker]:
        out, seen = [], set()
        for r in rows:
            g = tuple(r.modes)
            z = float(ms.zeta[g[0]])
            gain = grid_peak(grid, h(r.input, r.output), r.eigenpulsation, z)
            w = r.eigenpulsation * math.sqrt(max(1 - 2 * z * z, 0.0))
            out.append(Marker(w, "" if g in seen else label[g], gain))
            seen.add(g)
        return out

    def marked(i: str, o: str) -> list[Any]:
        return [r for r in b["every"].rows if r.input == i and r.output == o and r.participation >= MARKED_PARTICIPATION]

    by_unit: dict[str, list[Any]] = {}
    for r in b["chosen"]:
        by_unit.setdefault(channel_unit(units[r.output], input_unit(r.input)), []).append(r)
    default = []
    for unit, chosen in by_unit.items():
        pairs = list(dict.fromkeys((r.input, r.output) for r in chosen))
        curves = [Curve(f"{i} → {o}", h(i, o), PALETTE[k % len(PALETTE)]) for k, (i, o) in enumerate(pairs)]
        rows = [r for i, o in pairs for r in marked(i, o)]
        default.append(bode_svg(grid, curves, unit, markers(rows), title=f"default view, channels in {unit}"))
    per_pair = {}
    for i in ins:
        for o in outs:
            unit = channel_unit(units[o], input_unit(i))
            per_pair[f"{i}|{o}"] = (f"{i} → {o} ({unit})",
                                    bode_svg(grid, [Curve(f"{i} → {o}", h(i, o))], unit, markers(marked(i, o)),
                                             title=f"{i} → {o}"))
    return {"default": default, "pairs": per_pair}


def _beat_window(pred: Any, t_end: float, beat_window: float) -> float:
    """Time-history length (s): ``t_end``, or at least 3.2 of the longest observable beat period; never
    longer than the beat record (``beat_window``), whose length bounds the samples (docs/robustness.md)."""
    periods = [b.period for b in pred.beats if b.observable and np.isfinite(b.period)]
    return float(min(max(t_end, 3.2 * max(periods)) if periods else t_end, beat_window))


def pair_component(t: np.ndarray, y: np.ndarray, lo: float, hi: float) -> tuple[np.ndarray, np.ndarray]:
    """``(component, envelope)``: the part of ``y`` in the band ``lo < ω < hi`` (1/s) and its Hilbert envelope.

    The analytic signal is formed by an FFT mask over the uniform record ``t`` (s).
    """
    x = np.asarray(y, dtype=float) - float(np.mean(y))
    X = np.fft.fft(x)
    w = np.abs(np.fft.fftfreq(x.size, float(t[1] - t[0])) * 2 * np.pi)
    f = np.fft.fftfreq(x.size)
    z = np.fft.ifft(np.where((w > lo) & (w < hi) & (f > 0), 2 * X, 0))
    return z.real, np.abs(z)


def _beat_figure(resp: Any, pred: Any) -> str | None:
    """PNG (base64) of the beating outputs: signal, the beating pair's component and its envelope;
    ``None`` when no beat is observable."""
    import matplotlib.pyplot as plt
    best: dict[str, Any] = {}
    for bt in pred.beats:
        if bt.observable and (bt.output not in best or bt.depth > best[bt.output].depth):
            best[bt.output] = bt
    if not best:
        return None
    shown = list(best.values())[:4]
    fig, axes = plt.subplots(len(shown), 1, figsize=(8.5, 2.4 * len(shown)), sharex=True, squeeze=False)
    for ax, bt in zip(axes[:, 0], shown, strict=True):
        y = resp[bt.output]
        gap = max(bt.omega2 - bt.omega1, 1e-9)
        comp, env = pair_component(resp.t, y, bt.omega1 - gap, bt.omega2 + gap)
        ax.plot(resp.t, y - np.mean(y), lw=0.5, color="0.7", label=f"{bt.output} (mean removed)")
        ax.plot(resp.t, comp, lw=0.7, color="#0072b2", label=f"its ω = {bt.omega1:.4g}/{bt.omega2:.4g} 1/s pair")
        ax.plot(resp.t, env, color="#d55e00", lw=1.3, label=f"envelope, beat period {bt.period:.3g} s")
        ax.plot(resp.t, -env, color="#d55e00", lw=1.3)
        for k in range(1, int(resp.t[-1] / bt.period) + 1):
            ax.axvline(k * bt.period, color="0.5", ls=":", lw=0.8)
        ax.set_ylabel(resp.units.get(bt.output, ""))
        ax.legend(loc="upper right", fontsize="small", ncol=3)
        ax.grid(True, alpha=0.3)
    axes[-1, 0].set_xlabel("t (s)   (dotted: multiples of the beat period)")
    return _png(fig)


# ----------------------------------------------------------------------------------------------
# the report
# ----------------------------------------------------------------------------------------------
def record_pulsation(full: Any, loads: Loads) -> float:
    """``ω_max`` (1/s, at least 1) by which the report samples its time records: the highest eigenpulsation of
    the platform (of the quasi-static model when bars have mass: the strut modes are not in the records) or of
    the loads. The beat record has ``window · 4 ω_max / π`` samples, the time histories at most twice as many
    per second over at most the same window (:func:`build_report`)."""
    model = full if full.quasi_static is None else full.quasi_static
    p = model.modes().eigenpulsations
    top = float(np.max(p, initial=0.0))
    return max(top, float(np.max(loads.frequencies, initial=0.0)), 1.0)


def build_report(platform: Any, case: Any = None, damping: float | None = DEFAULT_DAMPING, t_end: float = 1.0,
                 beat_window: float = 60.0, progress: Callable[[str], None] | None = None,
                 response_damping: float | None = None, model: Any = None) -> dict:
    """Compute the report's content.

    Parameters
    ----------
    platform : Platform
    case : vibmodel.presets.paper.PaperLoadCase or vibmodel.system.Loads, optional
        Loads for the time histories and the beating analysis (default: the paper's load case 1, eq. 29).
    damping : float or None
        Modal damping ratio ζ of every mode (dimensionless) for the frequency-domain results (Bode,
        resonances); default :data:`DEFAULT_DAMPING` (0.5 %); ``0`` or ``None``: undamped.
    response_damping : float or None
        Modal damping ratio of the time histories and the beating analysis; default ``None``:
        undamped, as the paper's Section 6.9 (damping makes the free components, and so their beats,
        die out).
    t_end : float
        Shortest length of the plotted time histories, s (extended to 3.2 beat periods when a beat is predicted).
    beat_window : float
        Record length for the beating analysis (predicted and detected), s.
    progress : callable, optional
        Called with a short message before each stage.
    model : Model, optional
        ``platform.model()`` when the caller has it (the CLI, which consulted its verdict first).

    Returns
    -------
    dict
        ``data`` (JSON-ready numbers), ``figures`` (name → base64 PNG), ``svg`` (inline figures),
        ``objects`` (result objects).
    """
    import matplotlib
    matplotlib.use("Agg")
    say = progress or (lambda msg: None)
    zeta = float(damping) if damping else 0.0
    if case is None:
        case = paper_case(1)
    loads = case if isinstance(case, Loads) else case.loads
    say("model and modes")
    full, full_md, model, md = _models(platform, model)
    outs = ("coordinates",) if platform.rigid_chains() else ("displacement",)
    zr = float(response_damping) if response_damping else 0.0
    ms = modal_system(model, loads.system_inputs(), outs, zr or None)
    say("mode shapes")
    shapes = _mode_shapes(platform, model, md)
    say("resonances and Bode diagrams")
    b = _bode(model, zeta or None, md)
    svgs = _bode_svgs(b)
    say("transmissibility")
    trans = transmissibility_data(full, full_md, zeta or None)
    say("beating")
    pmax = record_pulsation(full, loads)
    pred, det = _beats(model, loads, ms, beat_window, pmax)
    say("time histories")
    t_win = _beat_window(pred, t_end, beat_window)
    h = min(np.pi / (8 * pmax), t_win / 2000)
    t = np.arange(0.0, t_win + h / 2, h)
    resp = closed_form(model, loads, t, modal=ms)
    figs = _response_figures(resp, pred, f"{loads.name}, {model.situation} ({platform.reading} reading), "
                                         f"ζ = {100 * zr:g} %")
    data = {
        "summary": _summary(platform, model, loads, zeta, damping == DEFAULT_DAMPING),
        "reading": {"reading": platform.reading, "note": READING_NOTES.get(platform.reading, "")},
        "modes": md.to_dict(),
        "mode_shapes": {"size_m": shapes["size"], "drawn_fraction": shapes["drawn_fraction"],
                        "modes": [{k: v for k, v in m.items() if k != "svg"} for m in shapes["modes"]]},
        "resonances": _resonance_data(b, md, loads, zeta),
        "bode": _bode_data(b),
        "time_histories": _time_data(resp, zr),
        "beating": _beating_data(pred, det, float(t[-1])),
        "transmissibility": transmissibility_json(trans),
        "struts": _strut_table(full, full_md),
    }
    return {"data": _finite(data), "figures": figs, "svg": {"bode": svgs, "shapes": [m["svg"] for m in shapes["modes"]],
                                                           "transmissibility": transmissibility_svg(trans)},
            "objects": {"resonances": b["res"], "predicted": pred, "detected": det}}


def _models(platform: Any, full: Any = None) -> tuple[Any, Any, Any, Any]:
    """``(full, its modes, model, its modes)``: with bars of mass, the resonances, Bode diagrams, time
    histories and beats of the platform come from the quasi-static ``model`` (massless bars, springs
    kept), the strut modes from the ``full`` one (their table and the transmissibility section); ``full``:
    ``platform.model()`` when the caller has it."""
    full = platform.model() if full is None else full
    full_md = full.modes()
    if full.quasi_static is None:
        return full, full_md, full, full_md
    return full, full_md, full.quasi_static, full.quasi_static.modes()


def _strut_table(full: Any, md: Any, limit: int = 24) -> dict:
    """The lowest modes of the model with bar mass (1/s, Hz, kind), or an empty table without."""
    if full.quasi_static is None:
        return {"rows": [], "dof": full.dof}
    order = np.argsort(md.eigenpulsations)[:limit]
    return {"dof": full.dof, "rows": [{"omega": float(md.eigenpulsations[i]), "hz": float(md.eigenpulsations[i]) / (2 * math.pi),
                                       "kind": md.labels[i]} for i in order]}


def _time_data(resp: Any, zr: float) -> dict:
    names = resp.output_names
    return {"t_end": float(resp.t[-1]), "damping": zr, "outputs": list(names),
            "units": {n: resp.units.get(n, "") for n in names},
            "max_abs": {n: float(np.max(np.abs(resp.outputs[i]))) for i, n in enumerate(names)}}


def _beating_data(pred: Any, det: Any, shown: float) -> dict:
    """Predicted and detected beats, whether they agree, and the window shown (s)."""
    cmp_ = compare(pred, det)
    return {"predicted": pred.to_dict(), "detected": det.to_dict(), "agree": not cmp_["missed"] and not cmp_["spurious"],
            "missed": len(cmp_["missed"]), "spurious": len(cmp_["spurious"]), "window_shown_s": shown}


def _response_figures(resp: Any, pred: Any, title: str) -> dict[str, str]:
    """The time histories' PNG, and the beating one when a beat is predicted."""
    axes = resp.plot(title=title)
    figs = {"time_histories": _png(axes[0].figure)}
    beat_png = _beat_figure(resp, pred)
    if beat_png:
        figs["beating"] = beat_png
    return figs


def _summary(platform: Any, model: Any, loads: Loads, zeta: float, default_damping: bool) -> dict:
    return {"name": platform.name, "situation": model.situation, "dof": model.dof,
            "coordinates": list(model.coordinates), "units": list(model.units), "mass": float(platform.body.mass),
            "chains": [{"name": c.name, "rigid": bool(c.rigid)} for c in platform.chains],
            "damping": zeta, "damping_is_default": default_damping, "loads": loads.to_dict()}


def _beats(model: Any, loads: Loads, ms: Any, window: float, pmax: float) -> tuple[Any, Any]:
    """Predicted beats, and those detected in the exact response over ``window`` (s) sampled at
    ``π/(4 p_max)``."""
    pred = predict_beats(model, loads, window=window, modal=ms)
    tb = np.arange(0.0, window, np.pi / (4 * pmax))
    long = closed_form(model, loads, tb, modal=ms)
    return pred, detect_beats(tb, long.outputs, long.output_names)


def _resonance_data(b: dict, md: Any, loads: Loads, zeta: float) -> dict:
    units = b["units"]
    return {"damping": zeta, "rows": [_row_dict(r, units) for r in b["res"].rows],
            "participation": [{"input": r.input, "output": r.output, "modes": list(r.modes),
                               "participation": float(r.participation)} for r in b["every"].rows],
            "per_mode": [_row_dict(r, units) for r in b["chosen"]],
            "forcing_margins": [m.to_dict() for m in _margins(md, loads)]}


def _bode_data(b: dict) -> dict:
    """The Bode channels of every input/output pair: unit, magnitude (dB) and phase (deg), rounded."""
    units = b["units"]
    H, ins, out_names = b["H"], list(b["ms"].input_names), list(b["ms"].output_names)
    return {"default_pairs": [[r.input, r.output] for r in b["chosen"]],
            "omega": [float(f"{w:.6g}") for w in b["grid"]],
            "channels": {f"{i}|{o}": {"unit": channel_unit(units[o], input_unit(i)),
                                      "magnitude_db": _rounded(20 * np.log10(np.abs(H[out_names.index(o), ins.index(i)])
                                                                             + 1e-300)),
                                      "phase_deg": _rounded(np.degrees(np.angle(H[out_names.index(o), ins.index(i)])))}
                         for i in ins for o in out_names}}


def _rounded(v: np.ndarray) -> list[float | None]:
    return [float(f"{x:.5g}") if np.isfinite(x) else None for x in v]


def _finite(obj: Any) -> Any:
    """``obj`` with every non-finite float replaced by ``None`` (strict JSON)."""
    if isinstance(obj, dict):
        return {k: _finite(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_finite(v) for v in obj]
    if isinstance(obj, (float, np.floating)):
        return float(obj) if np.isfinite(obj) else None
    if isinstance(obj, np.integer):
        return int(obj)
    return obj


def _margins(md: Any, loads: Any) -> list[Any]:
    p = md.eigenpulsations
    pos = np.flatnonzero(p > 0)
    out = []
    for w in loads.frequencies if pos.size else ():
        j = int(pos[np.argmin(np.abs(p[pos] - w))])
        out.append(ForcingMargin(float(w), float(p[j]), j, float(w - p[j]), float((w - p[j]) / p[j])))
    return out


def step_report(out: Any, log: Callable[[str], None], progress: Callable[[int, int], None] | None = None) -> dict:
    """Demo stage: the report of the paper's load case 1 (consistent reading, the default; the
    published reading's report is written alongside) and the seven-case beating table.

    ``progress(done, total)`` is called after each of its 2 reports and 28 beating-table runs.
    """
    out = Path(out)
    pc = paper_case(1)
    summary = {}
    total = 2 + 28
    for k, reading in enumerate(("consistent", "published")):
        rep = build_report(pc.platform(reading=reading), pc)
        name = "report.html" if reading == "consistent" else "report_published.html"
        write_report(out / name, rep)
        summary[reading] = name
        if progress:
            progress(k + 1, total)
    rows, md = beating_table(progress=(lambda k: progress(2 + k, total)) if progress else None)
    atomic_write_json(out / "beating_table.json", rows)
    atomic_write_text(out / "beating_table.md", md)
    agree = all(r["agree"] for r in rows)
    log(f"report: wrote report.html (case 1, consistent) and the seven-case beating table "
        f"({sum(r['beating'] for r in rows)} of {len(rows)} runs beat; predicted/detected agree: {agree})")
    return {"report": summary["consistent"], "report_published": summary["published"],
            "beating_table": "beating_table.md", "beating_agree": agree}
