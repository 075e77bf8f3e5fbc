r"""The live report (``vibmodel report FILE --live PATHS``): the parametric FMU's C model, compiled to
WebAssembly, rebuilt in the browser as sliders move.

:func:`live_data` gathers what the page needs: the module (:func:`fmu.wasm_module`, the runtime's own
``lti_param.c``), the parametric FMU's tape for ``PATHS`` (wrench at O → displacement at O, the report's
modal damping), one slider per parameter scalar with its unit and bounds (:func:`slider_bounds`), the
Bode channels, the coordinate map of the transmissibility and the linear map from the coordinates to the
mode-shape drawing. :func:`live_section` is the page section; ``live.js`` (beside this module) runs it and
defines ``window.vibmodel`` (docs/report.md, "Live report").
"""
from __future__ import annotations

import base64
from collections.abc import Sequence
from importlib import resources
from typing import Any

import numpy as np

import fmu

from ..errors import InputError
from ..exporting import platform_parameter_file
from ..mechanics.screws import DELTA_LABELS, WRENCH_LABELS
from . import modeshape
from .style import esc, json_data, section

#: slider span of a positive parameter: factors of its start value (a log scale)
POSITIVE_SPAN = (0.2, 5.0)
#: slider span of a nonnegative parameter: [0, factor × start] (or [0, 1] when it starts at 0)
NONNEGATIVE_FACTOR = 5.0
#: half-span of a finite parameter, as a fraction of the structure's size (metres) or of its largest entry
FINITE_FRACTION = 0.2
#: half-span of a finite parameter, as a fraction of its own start value (a diagonal inertia entry stays > 0)
FINITE_SPAN = 0.8


def slider_bounds(rule: str, start: float, scale: float) -> tuple[float, float, bool]:
    """``(low, high, logarithmic)`` of a slider (the number box beside it takes any value).

    Positive: ``start × POSITIVE_SPAN`` on a log scale; nonnegative: ``[0, NONNEGATIVE_FACTOR × start]``
    (``[0, 1]`` from 0); finite: ``start ± max(FINITE_SPAN |start|, scale)``, ``scale`` a typical size of
    the entry (``FINITE_FRACTION`` of its parameter's largest entry, or of the structure's size in metres).
    """
    if rule == "positive":
        return start * POSITIVE_SPAN[0], start * POSITIVE_SPAN[1], True
    if rule == "nonnegative":
        return 0.0, NONNEGATIVE_FACTOR * start if start > 0 else 1.0, False
    half = max(FINITE_SPAN * abs(start), scale) or 1.0
    return start - half, start + half, False


def scalar_names(name: str, shape: tuple[int, ...]) -> list[str]:
    """Names of a parameter's scalars, row-major (the tape's order), indexed as the platform file and the
    command line's messages index them (0-based): ``x``, ``x[i]``, ``x[i][j]`` (``body.centre[2]`` is z)."""
    return [name + "".join(f"[{i}]" for i in k) for k in np.ndindex(*shape)] if shape else [name]


def _sliders(parameters: Sequence[Any], size: float) -> list[dict]:
    """One slider per parameter scalar: name, parameter, unit, rule, start, bounds."""
    out = []
    for p in parameters:
        big = max((abs(v) for v in p.start), default=0.0)
        scale = FINITE_FRACTION * (size if p.unit == "m" else big)
        for name, v in zip(scalar_names(p.name, p.shape), p.start, strict=True):
            lo, hi, log = slider_bounds(p.rule, float(v), scale)
            out.append({"name": name, "parameter": p.name, "unit": p.unit, "rule": p.rule, "start": float(v),
                        "min": lo, "max": hi, "log": log})
    return out


def shape_map(platform: Any, U: np.ndarray) -> dict:
    """The drawing's segments and the linear map from the coordinates ``q`` to their end displacements.

    The map is ``mode_segments`` applied to each unit platform displacement, times ``U`` (so the
    platform's points follow any shape exactly; a chain's inner points use the chain stiffness at the
    file's values, as the static drawing of that mode does).
    Returns ``{"a", "b", "kind", "map": [segment][end][xyz][q], "size"}`` (m).
    """
    unit = [modeshape.mode_segments(platform, e) for e in np.eye(6)]
    segs = unit[0]
    n = U.shape[1]
    disp = np.array([[[s.ua, s.ub] for s in u] for u in unit])           # (6, nseg, 2, 3)
    m = np.einsum("jsex,jq->sexq", disp, U) if n else np.zeros((len(segs), 2, 3, 0))
    return {"a": [list(map(float, s.a)) for s in segs], "b": [list(map(float, s.b)) for s in segs],
            "kind": [s.kind for s in segs], "map": m.tolist(), "size": modeshape.structure_size(segs),
            "drawn_fraction": modeshape.DRAWN_FRACTION}


def _units() -> dict[str, str]:
    out = dict(zip(DELTA_LABELS, ("rad",) * 3 + ("m",) * 3, strict=True))
    out.update({w: ("N·m" if w.startswith("M_") else "N") for w in WRENCH_LABELS})
    return out


def _path_list(paths: str | Sequence[str]) -> list[str]:
    """The parameter paths of ``--live``: a comma-separated string or a sequence, blanks dropped."""
    items = paths.split(",") if isinstance(paths, str) else [str(s) for s in paths]
    return [s.strip() for s in items if s.strip()]


def _pairs(ins: Sequence[str], outs: Sequence[str]) -> list[list[str]]:
    """Every ``[input, output, unit]`` Bode channel (``rad/N``, ``m/(N·m)``, …)."""
    units = _units()
    return [[i, o, f"{units[o]}/({units[i]})" if "·" in units[i] else f"{units[o]}/{units[i]}"]
            for i in ins for o in outs]


def _transmissibility_map(U: np.ndarray) -> dict | None:
    """``{"U", "Uinv"}`` for T = I + ω² U H Uᵀ ηM = U (I + ω² H M) U⁻¹; ``None`` when U is not invertible
    (a rigid chain: the coordinates do not span the six platform motions)."""
    if U.shape[0] != U.shape[1] or np.linalg.matrix_rank(U) < U.shape[0]:
        return None
    return {"U": U.tolist(), "Uinv": np.linalg.inv(U).tolist()}


def live_data(platform: Any, paths: str | Sequence[str], damping: float | None) -> dict:
    """Everything the live section needs (JSON-ready).

    Parameters
    ----------
    platform : Platform
    paths : str or sequence of str
        Parameter paths of the parametric FMU (docs/sweeps.md; a string is split at commas).
    damping : float or None
        Modal damping ratio ζ of every mode (dimensionless), as the report's Bode diagrams use.

    Raises
    ------
    InputError
        ``--live``, naming the path, for a path the parametric FMU refuses, or saying why the parametric
        build cannot represent the platform (bars with mass, joint dampers: what ``vibmodel fmu
        --parameters`` refuses too).
    """
    items = _path_list(paths)
    try:
        tape, build, sys_ = platform_parameter_file(platform, items, damping=damping or None)
    except InputError as exc:
        raise InputError("--live", str(exc)) from None
    except ValueError as exc:      # fmu's refusal: the parametric build cannot represent this platform
        raise InputError("--live", f"the parametric model cannot represent this platform: {exc}") from None
    model = platform.model()
    U = np.asarray(model.U, dtype=float)
    shapes = shape_map(platform, U)
    pairs = _pairs(list(sys_.input_labels), list(build.output_names))
    return {"wasm": base64.b64encode(fmu.wasm_module()).decode("ascii"),
            "tape": base64.b64encode(tape).decode("ascii"), "paths": items,
            "sliders": _sliders(build.parameters, shapes["size"]), "inputs": list(sys_.input_labels),
            "outputs": list(build.output_names), "coordinates": list(build.coordinates), "pairs": pairs,
            "default_pairs": [pairs[0][:2]], "zeta": float(damping or 0.0), "shapes": shapes,
            "check_labels": list(build.check_labels), "dof": int(model.dof),
            "transmissibility": _transmissibility_map(U)}


def with_default_pairs(live: dict, pairs: Sequence[Sequence[str]]) -> dict:
    """``live`` whose Bode channel shown first is the first of ``pairs`` (the report's default view) that
    it has."""
    have = [p[:2] for p in live["pairs"]]
    chosen = [[str(i), str(o)] for i, o in pairs if [i, o] in have]
    return {**live, "default_pairs": chosen or live["default_pairs"]}


def live_js() -> str:
    """The page script (``live.js`` beside this module)."""
    return resources.files(__package__).joinpath("live.js").read_text(encoding="utf-8")


def _slider_row(k: int, s: dict) -> str:
    unit = "" if s["unit"] == "1" else f" ({esc(s['unit'])})"
    return (f"<tr><td><label for='live-s{k}'>{esc(s['name'])}{unit}</label></td>"
            f"<td><input type='range' id='live-s{k}' class='live-slider' data-k='{k}' min='0' max='1000' step='1'>"
            f"</td><td><input type='number' id='live-n{k}' class='live-number' data-k='{k}' step='any' "
            f"value='{s['start']!r}' aria-label='{esc(s['name'])}'></td>"
            f"<td class='live-bounds'>{s['min']:.4g} … {s['max']:.4g}{' (log)' if s['log'] else ''}</td></tr>")


def live_section(live: dict) -> str:
    """The "Live model" section: sliders, error line, eigenpulsation table, Bode and transmissibility plots."""
    rows = "".join(_slider_row(k, s) for k, s in enumerate(live["sliders"]))
    opts = "".join(f"<option value='{k}'>{esc(i)} → {esc(o)} ({esc(u)})</option>"
                   for k, (i, o, u) in enumerate(live["pairs"]))
    trans = ("<div id='live-trans' class='live-plot'></div>" if live["transmissibility"] else
             "<p class='note'>No live transmissibility: with a rigid chain the coordinates do not span "
             "the six platform motions (the static section below has it).</p>")
    note = ("<p class='note'>The model is rebuilt in this page by the parametric FMU's own C runtime, compiled "
            "to WebAssembly (tape interpreter, Cholesky factor of M, Jacobi SVD, modal damping "
            f"ζ = {100 * live['zeta']:g} %). Sliders span 0.2–5× the file's value (log) for positive "
            "parameters, 0–5× for non-negative ones; the number box takes any value. The mode-shape "
            "animations below follow the live model; the other sections stay at the file's values.</p>")
    body = (note + f"<table class='live-params'><tr><th>parameter</th><th></th><th>value</th><th>slider range</th></tr>"
            f"{rows}</table><p><button id='live-reset' type='button'>reset to the file's values</button> "
            "<span id='live-time' class='note'></span></p>"
            "<p id='live-error' class='live-error' role='alert' hidden></p>"
            "<div id='live-modes'></div>"
            f"<p><label>Bode channel: <select id='live-channel'>{opts}</select></label></p>"
            "<div id='live-bode' class='live-plot'></div>" + trans)
    return section("live", "Live model", body)


#: extra style of the live section
LIVE_CSS = (".live-error{color:#b00020;font-weight:600}.live-params td{padding:0.1em 0.6em}"
            ".live-params input[type=number]{width:9em}.live-bounds{color:#5b6575;font-size:0.85em}"
            ".live-plot svg{max-width:100%;height:auto}.live-changed{color:#1f5fa8}")


def live_parts(live: dict) -> tuple[str, str]:
    """``(section HTML, script)`` of the live report; the data travels in the ``live-data`` element."""
    return live_section(live) + f"<style>{LIVE_CSS}</style>" + json_data(live, "live-data"), live_js()

