"""``vibmodel demo -o DIR``: the main job on built-in defaults.

Reproduces the paper (eigenpulsation tables in both readings) and runs each later stage of the
tool chain. Every stage is a function ``step(out_dir: Path, log) -> dict`` listed in
:data:`STEPS`; the summary of all stages is written to ``DIR/summary.json``.
"""
from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import numpy as np

from ..io import atomic_write_json, atomic_write_text


def step_paper_tables(out: Path, log) -> dict:
    """Eigenpulsations of method.md §7's four cases, both situations, both readings."""
    from ..presets.paper import PUBLISHED, paper_platform
    rows, lines = [], ["| case | situation | reading | eigenpulsations (1/s) | published | max rel. dev. |",
                       "|---|---|---|---|---|---|"]
    for case, spec in PUBLISHED.items():
        for situ, rc in (("a", None), ("b", 1)):
            for reading in ("published", "consistent"):
                p = paper_platform(spec["l"], spec["d"], rigid_chain=rc, reading=reading).model().modes().eigenpulsations
                pub = np.asarray(spec[situ])
                dev = float(np.max(np.abs(p / pub - 1)))
                rows.append(dict(case=case, situation=situ, reading=reading, eigenpulsations=p.tolist(),
                                 published=pub.tolist(), max_rel_dev=dev))
                lines.append(f"| ({case}) | ({situ}) | {reading} | {', '.join(f'{v:.2f}' for v in p)} | "
                             f"{', '.join(f'{v:.2f}' for v in pub)} | {dev:.2%} |")
    atomic_write_json(out / "paper_tables.json", rows)
    atomic_write_text(out / "paper_tables.md", "\n".join(lines) + "\n")
    worst = max(r["max_rel_dev"] for r in rows if r["reading"] == "published")
    log(f"paper tables: published reading within {worst:.2%} of the printed values")
    return {"paper_tables": "paper_tables.md", "published_max_rel_dev": worst}


def step_rigid_limit(out: Path, log) -> dict:
    """method.md §8: scaling chain 1's moduli by s, the four lowest eigenpulsations tend to the
    rigid-chain ones with an error ∝ 1/s (the paper claims they do not)."""
    from ..presets.paper import paper_platform
    l, d = 0.2, (0.03, 0.01, 0.02)
    rigid = paper_platform(l, d, rigid_chain=1).model().modes().eigenpulsations
    rows = []
    for s in 10.0 ** np.arange(0, 15, 2):
        p = paper_platform(l, d, E=(2.1e11 * s, 2.1e11, 2.1e11), G=(8e10 * s, 8e10, 8e10)).model().modes().eigenpulsations
        rows.append({"scale": float(s), "max_rel_gap_low4": float(np.max(np.abs(p[2:] / rigid - 1))),
                     "p_high_over_sqrt_s": [float(v) for v in p[:2] / np.sqrt(s)]})
    lines = ["| s | max rel. gap of the 4 lowest to the rigid chain | p1/√s, p2/√s |", "|---|---|---|"]
    lines += [f"| {r['scale']:.0e} | {r['max_rel_gap_low4']:.3e} | "
              f"{r['p_high_over_sqrt_s'][0]:.4f}, {r['p_high_over_sqrt_s'][1]:.4f} |" for r in rows]
    atomic_write_text(out / "rigid_limit.md", "\n".join(lines) + "\n")
    log(f"rigid limit: gap {rows[1]['max_rel_gap_low4']:.1e} at s=1e2 → {rows[-1]['max_rel_gap_low4']:.1e} at s=1e14 (∝ 1/s)")
    return {"rigid_limit": "rigid_limit.md", "rigid_eigenpulsations": rigid.tolist(), "rows": rows}


from .damp import step_damping  # noqa: E402  (the later stages live beside their commands)
from .fmu_cmd import step_fmu  # noqa: E402
from .report import step_report  # noqa: E402
from .sweep import step_sweeps  # noqa: E402

#: the stages of the main job, in order
STEPS = [step_paper_tables, step_rigid_limit, step_fmu, step_report, step_damping, step_sweeps]


def run_demo(out: Path, log=None) -> dict:
    """Run every stage of :data:`STEPS` into ``out``; returns the combined summary."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    log = log or (lambda msg: None)
    summary = {}
    for step in STEPS:
        t0 = time.perf_counter()
        summary[step.__name__.removeprefix("step_")] = step(out, log)
        log(f"  ({time.perf_counter() - t0:.1f} s)")
    atomic_write_json(out / "summary.json", summary)
    return summary


def register(sub) -> None:
    p = sub.add_parser("demo", help="the main job: reproduce the paper, build and simulate the FMU, write the report")
    p.add_argument("-o", "--output", default="out", help="output folder (default: out)")
    p.add_argument("--json", action="store_true", help="print the summary as JSON on stdout")
    p.set_defaults(func=_cmd_demo)


def _cmd_demo(args) -> int:
    summary = run_demo(Path(args.output), log=lambda m: print(m, file=sys.stderr))
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        print(f"wrote {args.output}/summary.json")
    return 0
