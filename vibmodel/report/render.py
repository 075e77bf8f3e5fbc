r"""The platform report laid out as one self-contained HTML document (:mod:`vibmodel.report.style`):
one section per part of :func:`vibmodel.report.html.build_report`'s content, the channel selector's
script and the embedded JSON.
"""
from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from ..io import atomic_write_text
from . import modeshape
from .live import live_parts
from .style import esc, figure, page, png_img, section, table
from .transmissibility import transmissibility_html


def _fmt(v: Any, spec: str = ".4g", none: str = "—") -> str:
    return none if v is None else format(v, spec)


def _summary_html(d: dict) -> str:
    s = d["summary"]
    z = s["damping"]
    damp = ("none (undamped, as the paper)" if not z else
            f"{100 * z:g} % of critical in every mode" + (" (report default; --damping overrides)"
                                                          if s["damping_is_default"] else ""))
    rows = [["name", s["name"]], ["situation", s["situation"]], ["degrees of freedom", s["dof"]],
            ["coordinates", ", ".join(f"{c} ({u})" for c, u in zip(s["coordinates"], s["units"], strict=True))],
            ["shell mass (kg)", s["mass"]],
            ["chains", ", ".join(f"{c['name']}{' (rigid)' if c['rigid'] else ''}" for c in s["chains"])],
            ["structural damping", damp], ["loads", s["loads"]["name"]]]
    return section("summary", "Model summary", table(["field", "value"], rows, left=2))


def _modes_html(d: dict) -> str:
    md, z, shapes = d["modes"], d["summary"]["damping"], d["mode_shapes"]["modes"]
    deg = {i: g for g in md["degenerate"] for i in g}
    rows = []
    for i, (p, f) in enumerate(zip(md["eigenpulsations"], md["frequencies_hz"], strict=True)):
        dom = ", ".join(f"{n} ({100 * s:.0f} %)" for n, s in shapes[i]["dominant"])
        rows.append([i + 1, f"{p:.6g}", f"{f:.5g}", f"{p * math.sqrt(max(1 - z * z, 0)):.6g}",
                     ("with " + ", ".join(str(j + 1) for j in deg[i] if j != i)) if i in deg else "no", dom])
    blocks = "; ".join("{" + ", ".join(b) + "}" for b in md["blocks"])
    mech = (f"<p>Mechanism (zero-frequency) motions: {md['mechanism_dof']}.</p>" if md["mechanism_dof"] else
            "<p>No mechanism: every eigenpulsation is non-zero.</p>")
    body = (table(["mode", "p, undamped (1/s)", "f, undamped (Hz)", f"p√(1−ζ²), ζ = {100 * z:g} % (1/s)",
                   "degenerate", "dominant coordinates (share of kinetic energy)"], rows, left=1)
            + f"<p>Decoupled blocks (coordinates that no mass or stiffness term couples): {esc(blocks)}.</p>" + mech)
    return section("modes", "Modes", body)


def _shapes_html(d: dict, svgs: list[str]) -> str:
    ms = d["mode_shapes"]
    figs = [figure(svg, modeshape.mode_caption(m["mode"], m["eigenpulsation"],
                                               [(n, s) for n, s in m["dominant"]], m["block"]), cls="mode-shape")
            for m, svg in zip(ms["modes"], svgs, strict=True)]
    intro = ("<p>Each picture shows the platform (blue) and its chains (orange; rigid chains dark grey) displaced "
             "in the mode, over the undeformed structure (grey, dashed). Every mode is drawn at one scale rule: "
             f"its largest point displacement is {100 * ms['drawn_fraction']:g} % of the structure's size "
             f"({ms['size_m']:.3g} m). Bars are drawn straight between their displaced ends. The pictures "
             "oscillate; drag one to turn the view. <button id='mode-play' type='button'>pause</button></p>")
    return section("mode-shapes", "Mode shapes", intro + "<div class='grid'>" + "".join(figs) + "</div>")


def _resonances_html(d: dict) -> str:
    r = d["resonances"]
    z = r["damping"]
    rows = []
    for x in r["per_mode"]:
        inf = x["peak_gain"] is None
        rows.append([",".join(str(m + 1) for m in x["modes"]), f"{x['eigenpulsation']:.5g}",
                     f"{x['eigenpulsation'] / (2 * math.pi):.4g}", f"{x['input']} → {x['output']}",
                     _fmt(x["peak_frequency"], ".5g"),
                     "∞ (undamped)" if inf else f"{x['peak_gain']:.4g} {x['unit']}",
                     "∞" if inf else f"{x['peak_gain_db']:.1f}", _fmt(x["bandwidth"], ".3g", "0" if inf else "—"),
                     _fmt(x["Q"], ".1f", "∞" if inf else "—"), "∞" if not z else f"{1 / (2 * z):.1f}"])
    body = ("<p>One row per mode, on the channel where its peak stands highest above the channel's static level "
            f"(the mode's largest share of a channel's static compliance). Damping ζ = {100 * z:g} % in every mode. Every channel's rows are in the JSON "
            f"({len(r['participation'])} channel/mode participations).</p>")
    body += (table(["mode(s)", "p, undamped (1/s)", "f (Hz)", "channel", "peak ω (1/s)", "peak gain",
                    "peak (dB re 1 unit)", "half-power bandwidth Δω (1/s)", "Q = ω/Δω", "1/(2ζ)"], rows, left=0,
                   cls="resonance-table")
             if rows else "<p>No resonance: the platform has no non-zero eigenpulsation.</p>")
    m = r["forcing_margins"]
    if m:
        body += "<h3>Forcing margins</h3>" + table(
            ["forcing ω (1/s)", "nearest p (1/s)", "mode", "gap (1/s)", "relative gap"],
            [[f"{x['omega']:.5g}", f"{x['nearest_eigenpulsation']:.5g}", x["mode"] + 1, f"{x['gap']:+.4g}",
              f"{x['relative_gap']:+.2%}"] for x in m])
    return section("resonances", "Resonances", body)


def _bode_html(d: dict, svgs: dict) -> str:
    chosen = d["bode"]["default_pairs"]
    opts = "<option value='default' selected>default view</option>" + "".join(
        f"<option value='{esc(k)}'>{esc(lbl)}</option>" for k, (lbl, _) in svgs["pairs"].items())
    explain = ("<p class='note'>Default view: for each mode, the channel where its peak stands highest above the "
               "channel's static level (the same channels as "
               "the resonance table: " + esc(", ".join(f"{i} → {o}" for i, o in dict.fromkeys(map(tuple, chosen))))
               + "), so every resonance appears once at its clearest; one diagram per unit. Choose any of the "
               f"{len(svgs['pairs'])} input → output channels (wrench at O → displacement at O) below (or open the "
               "page with #channel=F_X|delta_X). Magnitude in dB "
               "re 1 channel unit, phase in degrees; bottom axis pulsation ω (1/s), top axis frequency (Hz); "
               "triangles mark the damped peaks, dotted lines the resonances.</p>")
    sel = f"<p><label>channel: <select id='bode-select'>{opts}</select></label></p>"
    default = "<div class='bode-view' data-pair='default'>" + "".join(figure(s) for s in svgs["default"]) + "</div>"
    pairs = "".join(f"<div class='bode-view' data-pair='{esc(k)}' hidden>{figure(s)}</div>"
                    for k, (_, s) in svgs["pairs"].items())
    return section("bode", "Bode diagrams", explain + sel + default + pairs)


#: page script of the channel selector; ``#channel=<input>|<output>`` in the address opens that channel
BODE_JS = """
(function(){var s=document.getElementById('bode-select');if(!s)return;
function show(){document.querySelectorAll('.bode-view').forEach(function(v){v.hidden=(v.dataset.pair!==s.value);});}
s.addEventListener('change',show);
var h=decodeURIComponent(location.hash||'');
if(h.indexOf('#channel=')===0){var k=h.slice(9);if(s.querySelector('option[value="'+k+'"]')){s.value=k;show();}}})();
"""


def _time_html(d: dict, figs: dict) -> str:
    th = d["time_histories"]
    zr = ("undamped, as the paper's Section 6.9 (give --damping to damp the responses too)" if not th["damping"]
          else f"ζ = {100 * th['damping']:g} % in every mode")
    return section("time-histories", "Time histories",
                   f"<p>Closed-form response (modal superposition) to the loads from rest, {zr}, "
                   f"0 ≤ t ≤ {th['t_end']:.4g} s"
                   + (" (long enough for 3 beat periods)" if d["beating"]["predicted"]["beating"] else "") + ".</p>"
                   + png_img(figs["time_histories"], "time histories"))


def _beating_html(d: dict, figs: dict) -> str:
    b = d["beating"]
    pb = [x for x in b["predicted"]["beats"] if x["observable"]]
    body = (f"<p>Beating predicted: <b>{'yes' if pb else 'no'}</b>. A linear model beats only when two close "
            "frequencies (forcing pulsations or eigenpulsations) reach one output with comparable amplitudes; "
            f"predicted and detected beats {'agree' if b['agree'] else 'DISAGREE'} over a "
            f"{b['predicted']['window']:g} s record.</p>")
    if pb:
        body += "<h3>Predicted</h3>" + table(
            ["output", "ω₁ (1/s)", "ω₂ (1/s)", "sources", "beat period (s)", "depth"],
            [[x["output"], f"{x['omega1']:.5g}", f"{x['omega2']:.5g}", " + ".join(x["sources"]), f"{x['period']:.4g}",
              f"{x['depth']:.3f}"] for x in pb])
    det = b["detected"]["beats"]
    if det:
        body += "<h3>Detected (spectral pairs + Hilbert envelope)</h3>" + table(
            ["output", "beat period (s)", "envelope period (s)", "depth"],
            [[x["output"], f"{x['period']:.4g}", _fmt(x["envelope_period"]), f"{x['depth']:.3f}"] for x in det])
    elif pb:
        body += "<p>No beat was detected in the sampled response.</p>"
    if "beating" in figs:
        body += figure(png_img(figs["beating"], "beating outputs with envelopes"),
                       "Beating outputs over ≥ 3 beat periods; red: the envelope of the beating pair.")
    return section("beating", "Beating", body)


def render_html(report: dict) -> str:
    """The report as one HTML document (inline CSS/SVG/JS, data: images, embedded JSON; no external references).

    With ``report["live"]`` (:func:`vibmodel.report.live.live_data`) the page also holds the live section:
    the WebAssembly model, its sliders and plots (:mod:`vibmodel.report.live`)."""
    d, figs, svg = report["data"], report["figures"], report["svg"]
    s = d["summary"]
    reading = section("reading", "Reading", f"<p><b>{esc(d['reading']['reading'])}</b>: {esc(d['reading']['note'])}</p>")
    live = report.get("live")
    live_html, live_script = live_parts(live) if live else ("", "")
    parts = [_summary_html(d), *([live_html] if live else []), reading, _modes_html(d), _shapes_html(d, svg["shapes"]),
             _resonances_html(d), _bode_html(d, svg["bode"]), transmissibility_html(d["transmissibility"], svg["transmissibility"], d.get("struts")),
             _time_html(d, figs), _beating_html(d, figs)]
    return page(f"vibmodel report — {s['name']}", parts,
                subtitle=f"{s['situation']}, {d['reading']['reading']} reading, {s['dof']} degrees of freedom",
                scripts=(BODE_JS, modeshape.ANIMATION_JS, *([live_script] if live else [])), data=d,
                wasm=bool(live))


def write_report(path: Any, report: dict) -> Path:
    """Write the HTML atomically; returns the path."""
    return atomic_write_text(path, render_html(report))
