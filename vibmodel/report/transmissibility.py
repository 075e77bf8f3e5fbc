"""The report's transmissibility section: rigid base motion → the platform's absolute motion.

The six direct channels ``T_θXθX … T_δZδZ`` of :func:`vibmodel.analysis.transfer.transmissibility`
(dimensionless), on a grid around the model's modes, with the platform modes and the strut modes
marked (a strut mode caps the isolation band and any active-damping bandwidth).
"""
from __future__ import annotations

from typing import Any

import numpy as np

from ..analysis.transfer import transmissibility
from ..mechanics.screws import DELTA_LABELS
from .style import figure, section
from .svgplot import PALETTE, Curve, Marker, bode_svg

#: strut modes marked at most (the lowest ones; the rest are listed in the modes table)
MAX_STRUT_MARKERS = 6


def transmissibility_data(model: Any, md: Any, damping: float | None) -> dict:
    """``{"omega", "channels", "T", "markers"}``: the direct channels of ``T(ω)`` on a grid from a twentieth
    of the lowest non-zero mode to three times the highest platform mode (1/s)."""
    p = np.asarray(md.eigenpulsations)
    kinds = md.labels
    platform = [float(x) for x, k in zip(p, kinds, strict=True) if k == "platform" and x > 0]
    struts = sorted(float(x) for x, k in zip(p, kinds, strict=True) if k.startswith("strut"))
    nonzero = [x for x in platform + struts if x > 0]
    lo = 0.05 * min(nonzero) if nonzero else 1.0
    hi = 3.0 * max(platform + struts[:MAX_STRUT_MARKERS] or [1.0])
    omega = np.geomspace(lo, hi, 800)
    T = transmissibility(model, omega, damping=damping)
    diag = np.stack([T[:, k, k] for k in range(6)], axis=1)
    markers = [("platform", w) for w in sorted(set(np.round(platform, 9)))]
    markers += [("strut", w) for w in struts[:MAX_STRUT_MARKERS]]
    return {"omega": omega, "channels": list(DELTA_LABELS), "T": diag, "markers": markers,
            "first_strut": struts[0] if struts else None}


def transmissibility_svg(d: dict) -> str:
    """The direct channels as one Bode diagram (dB re 1), platform and strut modes marked."""
    curves = [Curve(f"base {c} → {c}", d["T"][:, k], PALETTE[k % len(PALETTE)]) for k, c in enumerate(d["channels"])]
    marks = [Marker(w, "strut" if kind == "strut" else "", None, "#b22" if kind == "strut" else "#555")
             for kind, w in d["markers"]]
    return bode_svg(d["omega"], curves, "1", marks, title="transmissibility, base → platform (absolute)")


def transmissibility_json(d: dict) -> dict:
    """JSON-ready summary: the grid, |T| of the direct channels, the marked modes (1/s)."""
    return {"omega": [float(w) for w in d["omega"]], "channels": d["channels"],
            "magnitude": [[float(abs(v)) for v in row] for row in d["T"].T],
            "markers": [{"kind": k, "omega": float(w)} for k, w in d["markers"]],
            "first_strut_mode": d["first_strut"]}


def transmissibility_html(d: dict, svg: str, struts: dict | None = None) -> str:
    """The report section (with the lowest modes of a model whose bars have mass, when given)."""
    first = d.get("first_strut_mode")
    note = ("<p class='note'>Rigid base motion (a screw about O, rotation first) to the platform's absolute "
            "motion, the six direct channels, dimensionless: <i>T</i>(ω) = I + ω² U (K − ω²M + iωC)⁻¹ B<sub>b</sub>, "
            "<i>T</i>(0) = I. Grey dotted lines: platform modes; red: strut modes"
            + (f" (the first at {first:.4g} 1/s, {first / (2 * np.pi):.4g} Hz)" if first else " (none: massless bars)")
            + ".</p>")
    rows = (struts or {}).get("rows", [])
    table = ""
    if rows:
        body = "".join(f"<tr><td>{k + 1}</td><td>{r['omega']:.6g}</td><td>{r['hz']:.6g}</td><td>{r['kind']}</td></tr>"
                       for k, r in enumerate(rows))
        dof = (struts or {}).get("dof")
        table = (f"<p class='note'>Bars with mass: the model has {dof} coordinates; its lowest modes "
                 "(the resonances, Bode diagrams and time histories above use the platform's quasi-static model: "
                 "massless bars, joint springs kept):</p><table><tr><th>#</th><th>p (1/s)</th><th>f (Hz)</th>"
                 f"<th>kind</th></tr>{body}</table>")
    return section("transmissibility", "Transmissibility", note + figure(svg) + table)
