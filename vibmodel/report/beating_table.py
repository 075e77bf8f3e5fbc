"""The paper's seven load cases: does the response beat, in which outputs, with which period."""
from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from ..analysis.beating import compare, detect_beats, predict_beats
from ..analysis.response import closed_form
from ..presets.paper import paper_case


def beating_table(readings: Sequence[str] = ("consistent", "published"), window: float = 60.0,
                  progress: Callable[[int], None] | None = None) -> tuple:
    """Predicted and detected beats of the seven load cases, both situations (a) and (b).

    ``window`` is the record length (s); ``progress(k)`` is called after the ``k``-th run (of
    ``7 × 2 × len(readings)``).

    Returns
    -------
    rows : list of dict
    markdown : str
    """
    rows = []
    lines = ["| case | l (m) | d (m) | situation | reading | beats? | outputs | beat periods (s) | pairs ω₁/ω₂ (1/s) | detected agrees |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for reading in readings:
        for case in range(1, 8):
            for rigid in (None, 1):
                row, outputs = _case_row(case, rigid, reading, window)
                rows.append(row)
                if progress:
                    progress(len(rows))
                lines.append(_markdown_row(row, outputs))
    return rows, "\n".join(lines) + "\n"


def _case_row(case: int, rigid: int | None, reading: str, window: float) -> tuple[dict, list[str]]:
    """The row of one load case and situation: predicted beats and whether detection on the exact
    response over ``window`` (s) agrees; and the outputs that beat."""
    pc = paper_case(case)
    model = pc.platform(rigid_chain=rigid, reading=reading).model()
    outs = ("displacement",) if rigid is None else ("coordinates",)
    pred = predict_beats(model, pc.loads, outputs=outs, window=window)
    pmax = max(float(model.modes().eigenpulsations.max()), float(pc.loads.frequencies.max()))
    t = np.arange(0.0, window, np.pi / (4 * pmax))
    r = closed_form(model, pc.loads, t, outputs=outs)
    det = detect_beats(t, r.outputs, r.output_names)
    c = compare(pred, det)
    beats = [b for b in pred.beats if b.observable]
    pairs = sorted({(round(b.omega1, 2), round(b.omega2, 2)) for b in beats})
    row = {"case": case, "l": pc.l, "d": list(pc.d), "situation": "a" if rigid is None else "b",
           "reading": reading, "beating": bool(beats), "outputs": list(pred.outputs()),
           "periods": sorted({round(b.period, 4) for b in beats}), "pairs": [list(p) for p in pairs],
           "agree": not c["missed"] and not c["spurious"],
           "detected_periods": sorted({round(b.period, 4) for b in det.beats})}
    return row, list(pred.outputs())


def _markdown_row(row: dict, outputs: Sequence[str]) -> str:
    situation = "(a) all elastic" if row["situation"] == "a" else "(b) chain 1 rigid"
    return (f"| {row['case']} | {row['l']:g} | {', '.join(f'{v:g}' for v in row['d'])} | {situation} | "
            f"{row['reading']} | {'yes' if row['beating'] else 'no'} | {', '.join(outputs) or '—'} | "
            f"{', '.join(f'{p:.3f}' for p in row['periods']) or '—'} | "
            f"{', '.join(f'{a:g}/{b:g}' for a, b in row['pairs']) or '—'} | {'yes' if row['agree'] else 'NO'} |")
