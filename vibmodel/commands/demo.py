"""``vibmodel demo -o DIR``: the main job on built-in defaults.

Reproduces the paper (eigenpulsation tables in both readings) and runs each later stage of the
tool chain. Every stage is a function ``step(out_dir: Path, log) -> dict`` listed in
:data:`STAGES`; each is announced, then runs under a tqdm progress bar (counted in units of work
where the stage reports them, else following the clock); the summary of all stages is written to
``DIR/summary.json`` and printed as a table, with the report's path.
"""
from __future__ import annotations

import argparse
import json
import sys
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..io import atomic_write_json, atomic_write_text, preflight_output
from ..presets.paper import PUBLISHED, paper_platform
from .common import add_command
from .damp import step_damping
from .fmu_cmd import step_fmu
from .report import step_report
from .sweep import step_sweeps


def step_paper_tables(out: Path, log: Callable[[str], None]) -> dict:
    """Eigenpulsations of the paper's four Section 6 cases (i)-(iv), both situations, both readings."""
    rows, lines = [], ["| case | situation | reading | eigenpulsations (1/s) | published | max rel. dev. |",
                       "|---|---|---|---|---|---|"]
    published: dict[str, dict[str, Any]] = PUBLISHED
    for case, spec in published.items():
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


def step_rigid_limit(out: Path, log: Callable[[str], None]) -> dict:
    """Scaling chain 1's moduli by s, the four lowest eigenpulsations tend to the rigid-chain ones
    with an error ∝ 1/s (the paper claims they do not; docs/model.md)."""
    l, d = 0.2, (0.03, 0.01, 0.02)
    rigid = paper_platform(l, d, rigid_chain=1).model().modes().eigenpulsations
    rows: list[dict[str, Any]] = []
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




@dataclass(frozen=True)
class Stage:
    """One stage of the main job.

    Attributes
    ----------
    func : callable
        ``func(out_dir, log) -> dict``; with ``counted``, also ``progress=(done, total)``.
    title : str
        Short name shown in the bar and the summary table.
    what : str
        One line announced before the stage starts.
    typical_s : float
        Typical duration, s (measured on the project's 2-core machine, 2026-12-16; sizes the time-based bar).
    counted : bool
        The stage reports its own progress (units of work); otherwise the bar follows the clock.
    """

    func: Callable[..., dict]
    title: str
    what: str
    typical_s: float
    counted: bool = False


#: the stages of the main job, in order; typical times measured 2026-12-16 on the idle 2-core machine
#: (fresh `pip install .`, `vibmodel demo`: 1.3, 2.4, 4.3 and 2.5 s for the four long stages)
STAGES = (
    Stage(step_paper_tables, "paper tables", "eigenpulsations of the four Section 6 cases, both situations and readings",
          1.0),
    Stage(step_rigid_limit, "rigid limit", "chain 1 stiffened by 1e0..1e14: the rigid chain is the limit", 1.0),
    Stage(step_fmu, "FMU", "build FMI 2 and 3 FMUs (prebuilt runtime, no compiler), co-simulate load case 1 in fmpy", 2.0, counted=True),
    Stage(step_report, "report", "HTML reports of load case 1 and the seven-case beating table", 3.0, counted=True),
    Stage(step_damping, "active damping", "robust H2 design for case (iv) with CasADi/IPOPT, verified", 5.0),
    Stage(step_sweeps, "sweeps", "the paper's Figure 7 (diameter sweep), consistent reading", 3.0),
)
#: the stage functions in order (kept for callers of the former list)
STEPS = [s.func for s in STAGES]


class _ClockBar:
    """Advances a tqdm bar with the clock (for stages that cannot count their work)."""

    def __init__(self, bar: Any, typical_s: float):
        self.bar, self.typical, self.stop = bar, typical_s, threading.Event()
        self.thread = threading.Thread(target=self._run, daemon=True)

    def _run(self) -> None:
        t0 = time.perf_counter()
        while not self.stop.wait(0.25):
            # never reach the end before the stage does: approach 99 % asymptotically
            el = time.perf_counter() - t0
            self.bar.n = round(min(el, self.typical * (1 - 0.01 ** (el / self.typical))), 1)
            self.bar.refresh()

    def __enter__(self) -> _ClockBar:
        self.thread.start()
        return self

    def __exit__(self, *exc: Any) -> None:
        self.stop.set()
        self.thread.join()


def run_stage(stage: Stage, index: int, out: Path, log: Callable[[str], None], stream: Any = None) -> dict:
    """Announce ``stage``, run it under a tqdm progress bar on ``stream`` (stderr), return its summary."""
    from tqdm import tqdm  # the progress bars only: `demo --help` does without
    stream = stream or sys.stderr
    print(f"[{index}/{len(STAGES)}] {stage.title}: {stage.what} (typically {stage.typical_s:g} s) ...",
          file=stream, flush=True)
    if stage.counted:
        with tqdm(total=1, desc=stage.title, unit="step", file=stream, leave=True, mininterval=0.2) as bar:
            def progress(done: int, total: int) -> None:
                bar.total = total
                bar.n = done
                bar.refresh()
            return stage.func(out, log, progress=progress)
    fmt = "{desc}: {percentage:3.0f}%|{bar}| {elapsed} (time-based, typical " + f"{stage.typical_s:g} s)"
    with tqdm(total=stage.typical_s, desc=stage.title, file=stream, leave=True, bar_format=fmt) as bar, \
            _ClockBar(bar, stage.typical_s):
        result = stage.func(out, log)
        bar.n = bar.total
        bar.refresh()
    return result


def damping_line(out: Path) -> str:
    """The damping stage's summary: worst-case shell mass of the robust set and the optimiser's status."""
    path = Path(out) / "damping" / "damp.json"
    try:
        d = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return ""
    robust = d.get("robust") or []
    parts = []
    if "worst_case_mass" in d:
        parts.append(f"worst case: shell mass {d['worst_case_mass']:g} kg")
    elif robust:
        worst = min(robust, key=lambda r: r.get("min_damping_ratio", float("inf")))
        parts.append(f"worst case: shell mass {worst['mass']:g} kg (min ζ {worst['min_damping_ratio']:.3f})")
    if "status" in d:
        its = f", {d['iterations']} iterations" if "iterations" in d else ""
        parts.append(f"optimiser (IPOPT): {d['status']}{its}")
    return "; ".join(parts)


def run_demo(out: Path, log: Callable[[str], None] | None = None, stream: Any = None) -> dict:
    """Run every stage of :data:`STAGES` into ``out``; returns the combined summary (also written to
    ``out/summary.json``), with each stage's result lines and duration under ``_stages``."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    summary: dict[str, Any] = {}
    table = []
    for k, stage in enumerate(STAGES, 1):
        lines: list[str] = []

        def collect(msg: str, lines: list[str] = lines) -> None:
            lines.append(msg)
            if log:
                log(msg)

        t0 = time.perf_counter()
        summary[stage.func.__name__.removeprefix("step_")] = run_stage(stage, k, out, collect, stream)
        if stage.func is step_damping and not any("kg" in ln and "IPOPT" in ln for ln in lines):
            extra = damping_line(out)  # the stage's own line lacks the worst-case mass or the status
            if extra:
                lines.append(extra)
        table.append({"stage": stage.title, "result": lines, "seconds": time.perf_counter() - t0})
    atomic_write_json(out / "summary.json", summary)
    summary["_stages"] = table
    return summary


def summary_table(stages: list[dict]) -> str:
    """The end-of-demo table: stage, result, time."""
    w = max(len(s["stage"]) for s in stages)
    lines = [f"{'stage':<{w}}  {'time':>7}  result", f"{'-' * w}  {'-' * 7}  {'-' * 60}"]
    for s in stages:
        res = s["result"] or ["done"]
        lines.append(f"{s['stage']:<{w}}  {s['seconds']:>6.1f}s  {res[0]}")
        lines += [f"{'':<{w}}  {'':>7}  {r}" for r in res[1:]]
    return "\n".join(lines) + "\n"


def register(sub: Any) -> None:
    """Register ``demo``."""
    p = add_command(sub, "demo", "vibmodel demo -o out\nvibmodel demo -o out --json > summary.json", _cmd_demo,
                    details="Six stages, each announced and shown with a progress bar on stderr; the report's path "
                            "and a summary table go to stdout.")
    p.add_argument("-o", "--output", default="out", help="output folder")
    p.add_argument("--json", action="store_true", help="print the summary as JSON on stdout instead of the table")


def _cmd_demo(args: argparse.Namespace) -> int:
    preflight_output(args.output, "-o/--output", directory=True)
    out = Path(args.output)
    summary = run_demo(out)
    stages = summary.pop("_stages")
    if args.json:
        print(json.dumps(summary, indent=2))
        return 0
    sys.stdout.write(summary_table(stages))
    print(f"\nreport: {out / summary['report']['report']}")
    print(f"summary: {out / 'summary.json'}")
    return 0
