r"""One self-contained HTML file (figures embedded as base64 PNG, no external resources).

:func:`build_report` computes everything (a JSON-ready dict plus the figures); :func:`render_html`
turns it into HTML; :func:`write_report` writes it atomically. Sections (ids): ``summary``, ``reading``,
``modes``, ``resonances``, ``bode``, ``time-histories``, ``beating``.
"""
from __future__ import annotations

import base64
import html
import io
from typing import Callable, Optional

import numpy as np

#: resonance rows with a smaller modal participation are left out of the HTML table (kept in JSON)
MIN_PARTICIPATION = 0.01
SECTIONS = ("summary", "reading", "modes", "resonances", "bode", "time-histories", "beating")

READING_NOTES = {
    "consistent": "Consistent reading (default): every bar's stiffness uses its geometric length "
                  "(method.md §7); cross-checked against an independent frame FE model.",
    "published": "Published reading: bar stiffness lengths swapped (A_iB_i uses l, B_iC_i uses 2l), which "
                 "reproduces the paper's printed eigenpulsations (method.md §7).",
    "custom": "Custom platform (not one of the paper's readings).",
}


def _png(fig) -> str:
    import matplotlib.pyplot as plt
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=90, bbox_inches="tight")
    plt.close(fig)
    return base64.b64encode(buf.getvalue()).decode("ascii")


def build_report(platform, case=None, damping=None, t_end: float = 1.0, beat_window: float = 60.0,
                 progress: Optional[Callable[[str], None]] = None) -> dict:
    """Compute the report's content.

    Parameters
    ----------
    platform : Platform
    case : vibmodel.loads.PaperLoadCase or Loads, optional
        Loads for the time histories and the beating analysis (default: the paper's case 1 loads,
        eq. 29, placed with the platform's own ``l`` if it is a paper platform, else ``l = 0.2``).
    damping : see :func:`vibmodel.statespace.statespace`
    t_end : float
        Length of the plotted time histories, s.
    beat_window : float
        Record length for the beating analysis (predicted and detected), s.
    progress : callable, optional
        Called with a short message before each stage.

    Returns
    -------
    dict
        ``data`` (JSON-ready) and ``figures`` (name → base64 PNG).
    """
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from ..analysis.beating import compare, detect_beats, predict_beats
    from ..analysis.frequency import frequency_response, resonances
    from ..analysis.response import closed_form, modal_system
    from ..system import Loads
    from ..presets.paper import paper_case
    say = progress or (lambda msg: None)
    if case is None:
        case = paper_case(1)
    loads = case if isinstance(case, Loads) else case.loads
    say("model and modes")
    model = platform.model()
    md = model.modes()
    rigid = bool(platform.rigid_chains())
    outs = ("coordinates",) if rigid else ("displacement",)
    ms = modal_system(model, loads.system_inputs(), outs, damping)
    figs = {}
    say("resonances")
    res = resonances(model, damping=damping, loads=loads, modal=ms)
    say("Bode plots")
    pairs = []
    for r in sorted(res.rows, key=lambda r: -r.participation):
        if (r.input, r.output) not in pairs:
            pairs.append((r.input, r.output))
        if len(pairs) == 4:
            break
    fr = frequency_response(model, modal=ms)
    if pairs:
        fig, axes = plt.subplots(2, 1, sharex=True, figsize=(8, 6))
        fr.plot(pairs, axes=axes, title=f"Bode — {model.situation}")
        figs["bode"] = _png(fig)
    say("time histories")
    pmax = max(float(md.eigenpulsations.max()), float(loads.frequencies.max()) if loads.frequencies.size else 0.0)
    h = np.pi / (8 * max(pmax, 1.0))
    t = np.arange(0.0, t_end + h / 2, h)
    resp = closed_form(model, loads, t, modal=ms)
    axes = resp.plot(title=f"{loads.name} — {model.situation} ({platform.reading} reading)")
    figs["time_histories"] = _png(axes[0].figure)
    say("beating")
    pred = predict_beats(model, loads, window=beat_window, modal=ms)
    tb = np.arange(0.0, beat_window, np.pi / (4 * max(pmax, 1.0)))
    long = closed_form(model, loads, tb, modal=ms)
    det = detect_beats(tb, long.outputs, long.output_names)
    cmp_ = compare(pred, det)
    data = {
        "summary": {"name": platform.name, "situation": model.situation, "dof": model.dof,
                    "coordinates": list(model.coordinates), "units": list(model.units),
                    "mass": float(platform.body.mass),
                    "chains": [{"name": c.name, "rigid": bool(c.rigid)} for c in platform.chains],
                    "damping": damping if damping is None or isinstance(damping, (int, float, list, dict)) else str(damping),
                    "loads": loads.to_dict()},
        "reading": {"reading": platform.reading, "note": READING_NOTES.get(platform.reading, "")},
        "modes": md.to_dict(),
        "resonances": res.to_dict(),
        "bode": {"pairs": [list(p) for p in pairs]},
        "time_histories": {"t_end": t_end, "outputs": list(resp.output_names),
                           "max_abs": {n: float(np.max(np.abs(resp.outputs[i]))) for i, n in enumerate(resp.output_names)}},
        "beating": {"predicted": pred.to_dict(), "detected": det.to_dict(),
                    "agree": not cmp_["missed"] and not cmp_["spurious"],
                    "missed": len(cmp_["missed"]), "spurious": len(cmp_["spurious"])},
    }
    return {"data": data, "figures": figs, "objects": {"resonances": res, "predicted": pred, "detected": det}}


def _table(header, rows) -> str:
    e = html.escape
    head = "".join(f"<th>{e(str(h))}</th>" for h in header)
    body = "".join("<tr>" + "".join(f"<td>{e(str(c))}</td>" for c in r) + "</tr>" for r in rows)
    return f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


def render_html(report: dict) -> str:
    """The report as one HTML document (inline CSS, base64 images, no external references)."""
    d, figs, e = report["data"], report["figures"], html.escape
    s, md = d["summary"], d["modes"]
    parts = []
    parts.append(f"<section id='summary'><h2>Model summary</h2>" + _table(
        ["field", "value"],
        [["name", s["name"]], ["situation", s["situation"]], ["degrees of freedom", s["dof"]],
         ["coordinates", ", ".join(f"{c} ({u})" for c, u in zip(s["coordinates"], s["units"]))],
         ["mass (kg)", s["mass"]], ["chains", ", ".join(f"{c['name']}{' (rigid)' if c['rigid'] else ''}" for c in s["chains"])],
         ["damping", "none (as in the paper)" if s["damping"] is None else s["damping"]],
         ["loads", d["summary"]["loads"]["name"]]]) + "</section>")
    parts.append(f"<section id='reading'><h2>Reading</h2><p><b>{e(d['reading']['reading'])}</b>: "
                 f"{e(d['reading']['note'])}</p></section>")
    deg = {i: g for g in md["degenerate"] for i in g}
    rows = [[i + 1, f"{p:.6g}", f"{f:.6g}", ("with " + ",".join(str(j + 1) for j in deg[i] if j != i)) if i in deg else ""]
            for i, (p, f) in enumerate(zip(md["eigenpulsations"], md["frequencies_hz"]))]
    parts.append("<section id='modes'><h2>Modes</h2>" + _table(["mode", "p (1/s)", "f (Hz)", "degenerate"], rows)
                 + "<p>Decoupled blocks: " + e("; ".join("{" + ", ".join(b) + "}" for b in md["blocks"]))
                 + f"</p><p>Mechanism (zero-frequency) motions: {md['mechanism_dof']}</p></section>")
    rr = d["resonances"]
    shown = [r for r in rr["rows"] if r["participation"] >= MIN_PARTICIPATION]
    rows = [[r["input"], r["output"], ",".join(str(m + 1) for m in r["modes"]), f"{r['eigenpulsation']:.5g}",
             "" if r["peak_frequency"] is None else f"{r['peak_frequency']:.5g}",
             "∞ (undamped)" if r["infinite"] else ("masked" if r["peak_gain"] is None else f"{r['peak_gain']:.4g}"),
             f"{r['participation']:.3f}", "" if r["bandwidth"] is None else f"{r['bandwidth']:.3g}"] for r in shown]
    mrows = [[f"{m['omega']:.5g}", f"{m['nearest_eigenpulsation']:.5g}", m["mode"] + 1, f"{m['gap']:+.4g}",
              f"{m['relative_gap']:+.2%}"] for m in rr["forcing_margins"]]
    parts.append("<section id='resonances'><h2>Resonances</h2>"
                 f"<p>{len(shown)} of {len(rr['rows'])} input/output/mode rows, those with a modal participation "
                 f"≥ {MIN_PARTICIPATION:.0%} (all rows are in the JSON output).</p>" + _table(
        ["input", "output", "mode(s)", "p (1/s)", "peak ω (1/s)", "peak gain", "participation", "half-power bandwidth (1/s)"], rows)
        + "<h3>Forcing margins</h3>" + _table(["forcing ω (1/s)", "nearest p (1/s)", "mode", "gap (1/s)", "relative gap"], mrows)
        + "</section>")
    img = lambda k: f"<img alt='{k}' src='data:image/png;base64,{figs[k]}'/>" if k in figs else "<p>(no figure)</p>"  # noqa: E731
    parts.append("<section id='bode'><h2>Bode plots</h2>" + img("bode") + "</section>")
    parts.append("<section id='time-histories'><h2>Time histories</h2><p>Closed-form response (modal "
                 f"superposition), 0 ≤ t ≤ {d['time_histories']['t_end']:g} s, from rest.</p>" + img("time_histories") + "</section>")
    b = d["beating"]
    brow = [[x["output"], f"{x['omega1']:.5g}", f"{x['omega2']:.5g}", " + ".join(x["sources"]), f"{x['period']:.4g}",
             f"{x['depth']:.3f}", "yes" if x["observable"] else "no"] for x in b["predicted"]["beats"]]
    drow = [[x["output"], f"{x['period']:.4g}", "" if x["envelope_period"] is None else f"{x['envelope_period']:.4g}",
             f"{x['depth']:.3f}"] for x in b["detected"]["beats"]]
    parts.append("<section id='beating'><h2>Beating</h2>"
                 f"<p>Beating: <b>{'yes' if b['predicted']['beating'] else 'no'}</b>. Predicted and detected "
                 f"{'agree' if b['agree'] else 'DISAGREE'} (window {b['predicted']['window']} s).</p>"
                 "<h3>Predicted</h3>" + _table(["output", "ω₁ (1/s)", "ω₂ (1/s)", "sources", "beat period (s)", "depth", "observable"], brow)
                 + "<h3>Detected (spectral pairs + Hilbert envelope)</h3>"
                 + _table(["output", "beat period (s)", "envelope period (s)", "depth"], drow) + "</section>")
    css = ("body{font-family:sans-serif;margin:2em;max-width:1100px;color:#222}table{border-collapse:collapse;margin:.5em 0}"
           "td,th{border:1px solid #bbb;padding:2px 6px;font-size:13px}th{background:#eee}img{max-width:100%}"
           "section{margin-bottom:2em}h1{color:#234}")
    title = e(f"vibmodel report — {s['name']}")
    return (f"<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'><title>{title}</title><style>{css}</style>"
            f"</head><body><h1>{title}</h1>" + "".join(parts) + "</body></html>\n")


def write_report(path, report: dict):
    """Write the HTML atomically; returns the path."""
    from ..io import atomic_write_text
    return atomic_write_text(path, render_html(report))


def step_report(out, log) -> dict:
    """Demo stage: the report of the paper's load case 1 (consistent reading, the default; the
    published reading's report is written alongside) and the seven-case beating table."""
    from pathlib import Path
    from ..io import atomic_write_json, atomic_write_text
    from ..presets.paper import paper_case
    from .beating_table import beating_table
    out = Path(out)
    pc = paper_case(1)
    summary = {}
    for reading in ("consistent", "published"):
        rep = build_report(pc.platform(reading=reading), pc)
        name = "report.html" if reading == "consistent" else "report_published.html"
        write_report(out / name, rep)
        summary[reading] = name
    rows, md = beating_table()
    atomic_write_json(out / "beating_table.json", rows)
    atomic_write_text(out / "beating_table.md", md)
    agree = all(r["agree"] for r in rows)
    log(f"report: wrote report.html (case 1, consistent) and the seven-case beating table "
        f"({sum(r['beating'] for r in rows)} of {len(rows)} runs beat; predicted/detected agree: {agree})")
    return {"report": summary["consistent"], "report_published": summary["published"],
            "beating_table": "beating_table.md", "beating_agree": agree}
