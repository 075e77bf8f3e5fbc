"""The calibration section of a report: measured vs model FRFs before and after, residuals, estimates and
sensitivities (``vibmodel calibrate --report``), as inline SVG and tables in one self-contained page."""
from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..analysis.calibration.data import channel_unit
from .style import esc, figure, page, section, table
from .svgplot import PALETTE, Curve, bode_svg

#: at most this many channels are drawn (all are in the tables and the embedded numbers)
MAX_PLOTS = 12


def _g(x: Any, spec: str = ".5g") -> str:
    return "—" if x is None or (isinstance(x, float) and not math.isfinite(x)) else format(x, spec)


def _unit(o: str, i: str) -> str:
    u = channel_unit(o, i)
    return u.replace(".", "·") if u else "SI"


def _frf_figures(result: Any) -> str:
    d = result.frf
    w = d.omega
    keep = w > 0
    figs = []
    for c, (o, i) in enumerate(d.channels[:MAX_PLOTS]):
        # measured last: drawn on top of the fitted model it should match
        curves = [Curve("model, start", result.H_initial[keep, c], PALETTE[1]),
                  Curve("model, fitted", result.H_final[keep, c], PALETTE[0]),
                  Curve("measured", d.H[keep, c], PALETTE[6])]
        figs.append(figure(bode_svg(w[keep], curves, _unit(o, i), title=f"{i} → {o}"),
                           f"{o}/{i}: measured, model at the start values and at the fitted values"))
    more = len(d.channels) - MAX_PLOTS
    note = f"<p>{more} more channels are in the embedded numbers.</p>" if more > 0 else ""
    return "".join(figs) + note


def _residual_figure(result: Any) -> str:
    d = result.frf
    keep = d.omega > 0
    curves = [Curve(f"{o}/{i}", (result.H_final[keep, c] - d.H[keep, c]) / np.maximum(np.abs(d.H[keep, c]), 1e-300),
                    PALETTE[c % len(PALETTE)]) for c, (o, i) in enumerate(d.channels[:MAX_PLOTS])]
    return figure(bode_svg(d.omega[keep], curves, "1", title="relative residual (model − measured) / |measured|"),
                  "the fitted model's relative residual per channel (dB re 1: −40 dB is 1 %)")


def _estimates_table(result: Any) -> str:
    rows = []
    for e in result.estimates:
        d = e.to_dict()
        rows.append([e.name, e.unit, _g(d["initial"]), _g(d["value"]), _g(d["std"], ".3g"),
                     f"[{_g(d['ci95'][0])}, {_g(d['ci95'][1])}]"])
    return table(["parameter", "unit", "start", "fitted", "std", "95 % interval"], rows,
                 "estimates: standard errors from σ² (JᵀJ)⁻¹, intervals from Student's t")


def _correlation_table(result: Any) -> str:
    names = [e.name for e in result.estimates]
    rows = [[n] + [_g(float(x), ".3f") for x in row] for n, row in zip(names, result.correlation, strict=True)]
    return table(["", *names], rows, "correlation of the estimates")


def _sensitivity_table(result: Any) -> str:
    if result.frf is None or not result.sensitivity.size:
        return "<p>No FRF data: no sensitivity table.</p>"
    names = [e.name for e in result.estimates]
    top = float(np.max(result.sensitivity))
    # below 1e-9 of the largest entry a sensitivity is rounding (a channel a parameter cannot reach): 0
    rows = [[f"{o}/{i}"] + [_g(float(x) if x > 1e-9 * top else 0.0, ".3g") for x in row]
            for (o, i), row in zip(result.frf.channels, result.sensitivity, strict=True)]
    return table(["channel", *names], rows, "sensitivity: RMS relative change of the channel per relative change "
                                            "of the parameter, at the fitted values")


def _summary(result: Any) -> str:
    items = [f"status <b>{esc(result.status)}</b> after {result.iterations} iterations "
             f"({result.evaluations} model evaluations): {esc(result.message)}",
             f"cost ½‖r‖² {result.cost:.6g} (start {result.initial_cost:.6g}); residual std σ = {_g(result.sigma, '.4g')} "
             f"with {result.dof} degrees of freedom",
             f"condition of the normalised information matrix {_g(result.condition, '.3g')}"]
    items += [f"<span class='warn'>warning: {esc(w)}</span>" for w in result.warnings]
    return "<ul>" + "".join(f"<li>{x}</li>" for x in items) + "</ul>"


def calibration_section(result: Any) -> str:
    """The ``<section>`` of a calibration result (trusted HTML)."""
    body = _summary(result) + _estimates_table(result) + _correlation_table(result) + _sensitivity_table(result)
    if result.frf is not None:
        body += _frf_figures(result) + _residual_figure(result)
    return section("calibration", "Calibration", body)


def _numbers(result: Any) -> dict:
    out = result.to_dict()
    if result.frf is not None:
        out["frf"] = {"omega": result.frf.omega.tolist(), "channels": [f"{o}/{i}" for o, i in result.frf.channels],
                      **{f"{k}_{part}": getattr(np.asarray(H), part).tolist()
                         for k, H in (("measured", result.frf.H), ("initial", result.H_initial),
                                      ("fitted", result.H_final)) for part in ("real", "imag")}}
    return out


def calibration_report(result: Any, title: str = "vibmodel calibration") -> str:
    """A complete self-contained HTML page with the calibration section and all its numbers embedded."""
    return page(title, [calibration_section(result)], subtitle=", ".join(result.paths), data=_numbers(result))
