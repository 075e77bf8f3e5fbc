"""Run every benchmark script, collect its BENCH lines, and write the table of docs/benchmarks.md.

Usage::

    python benchmarks/run_all.py [--rounds 3] [--only core,sweep] [--write docs/benchmarks.md]

Each ``benchmarks/bench_*.py`` runs ``--rounds`` times (each run already compares its measurement
with a baseline measured in the same process); for every BENCH name the table gives the minimum and
median over the runs of the value and the ratio, the baseline, and the machine load (``uptime``
load averages) before and after. All BENCH lines of the first round are printed verbatim.
"""
from __future__ import annotations

import argparse
import datetime
import os
import platform
import re
import shlex
import statistics
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
BENCH_RE = re.compile(r"^BENCH (.*)$")
FIELD_RE = re.compile(r'(\w+)=("([^"]*)"|\S+)')
MARK_BEGIN = "<!-- run_all:begin -->"
MARK_END = "<!-- run_all:end -->"


@dataclass(frozen=True)
class Bench:
    """One parsed BENCH line."""

    script: str
    name: str
    value: float
    unit: str
    baseline: float
    ratio: float
    goal: str
    ok: bool
    line: str


def parse_line(script: str, line: str) -> Bench | None:
    """A :class:`Bench` from one output line, or ``None`` if it is not a (well-formed) BENCH line."""
    m = BENCH_RE.match(line.strip())
    if not m:
        return None
    f = {k: (q if q != "" or v.startswith('"') else v) for k, v, q in FIELD_RE.findall(m.group(1))}
    try:
        return Bench(script, f["name"], float(f["value"]), f["unit"], float(f["baseline"]), float(f["ratio"]),
                     f.get("goal", ""), f.get("pass", "no") == "yes", line.strip())
    except (KeyError, ValueError):
        return None


def load_average() -> str:
    """The 1/5/15-minute load averages (``os.getloadavg``, what ``uptime`` prints)."""
    return "/".join(f"{x:.2f}" for x in os.getloadavg())


def run_script(path: Path, args: list[str]) -> tuple[list[Bench], str, int]:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT)] + ([env["PYTHONPATH"]] if env.get("PYTHONPATH") else []))
    proc = subprocess.run([sys.executable, str(path), *args], capture_output=True, text=True, env=env, cwd=ROOT)
    benches = [b for b in (parse_line(path.stem, ln) for ln in proc.stdout.splitlines()) if b is not None]
    return benches, proc.stdout + proc.stderr, proc.returncode


def fmt(x: float) -> str:
    return f"{x:.3g}"


def table(results: dict[str, list[Bench]]) -> str:
    """Markdown table: one row per BENCH name, min/median over the runs."""
    rows = ["| script | benchmark | value min / median | baseline min / median | ratio min / median | goal | "
            "pass (runs) |", "|---|---|---|---|---|---|---|"]
    for name, bs in results.items():
        v = [b.value for b in bs]
        base = [b.baseline for b in bs]
        r = [b.ratio for b in bs]
        unit = bs[0].unit
        ok = sum(b.ok for b in bs)
        rows.append(f"| {bs[0].script} | `{name}` | {fmt(min(v))} / {fmt(statistics.median(v))} {unit} | "
                    f"{fmt(min(base))} / {fmt(statistics.median(base))} | {fmt(min(r))} / {fmt(statistics.median(r))} | "
                    f"{bs[0].goal} | {'yes' if ok == len(bs) else 'no'} ({ok}/{len(bs)}) |")
    return "\n".join(rows)


def write_doc(path: Path, block: str) -> None:
    """Replace the generated block of ``path`` (between the run_all markers), atomically."""
    text = path.read_text() if path.exists() else f"# Benchmarks\n\n{MARK_BEGIN}\n{MARK_END}\n"
    if MARK_BEGIN not in text:
        text = text.rstrip() + f"\n\n{MARK_BEGIN}\n{MARK_END}\n"
    head, rest = text.split(MARK_BEGIN, 1)
    tail = rest.split(MARK_END, 1)[1] if MARK_END in rest else ""
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(f"{head}{MARK_BEGIN}\n{block}\n{MARK_END}{tail}")
    os.replace(tmp, path)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=3, help="runs of every script")
    ap.add_argument("--only", default="", help="comma-separated script stems (core, sweep, ...) to run")
    ap.add_argument("--script-args", action="append", default=[],
                    help="extra arguments for one script, e.g. 'sweep:--rounds 9' (repeatable)")
    ap.add_argument("--write", default="", help="markdown file whose run_all block is replaced")
    args = ap.parse_args(argv)
    scripts = sorted(HERE.glob("bench_*.py"))
    if args.only:
        keep = {s.strip() for s in args.only.split(",")}
        scripts = [s for s in scripts if s.stem.removeprefix("bench_") in keep or s.stem in keep]
    extra: dict[str, list[str]] = {}
    for spec in args.script_args:
        stem, _, rest = spec.partition(":")
        extra.setdefault(stem.removeprefix("bench_"), []).extend(shlex.split(rest))
    load_before = load_average()
    start = datetime.datetime.now(datetime.UTC)
    results: dict[str, list[Bench]] = {}
    first_lines: list[str] = []
    failures: list[str] = []
    for r in range(args.rounds):
        for s in scripts:
            benches, out, rc = run_script(s, extra.get(s.stem.removeprefix("bench_"), []))
            if rc != 0 or not benches:
                failures.append(f"{s.name} (round {r + 1}): exit {rc}, {len(benches)} BENCH lines")
                print(out, file=sys.stderr)
            for b in benches:
                results.setdefault(b.name, []).append(b)
                if r == 0:
                    first_lines.append(b.line)
                    print(b.line, flush=True)
    load_after = load_average()
    end = datetime.datetime.now(datetime.UTC)
    meta = (f"Generated by `python benchmarks/run_all.py --rounds {args.rounds}` from {start:%Y-%m-%d %H:%M}"
            f" to {end:%H:%M} UTC on {platform.node() or 'this machine'} ({os.cpu_count()} CPUs, Python "
            f"{platform.python_version()}); load average (1/5/15 min) {load_before} before, {load_after} after.")
    block = "\n".join([meta, "", table(results), "", "BENCH lines of round 1:", "", "```",
                       *first_lines, "```"] + ([f"\nFailed runs: {'; '.join(failures)}"] if failures else []))
    print("\n" + block)
    if args.write:
        write_doc(ROOT / args.write if not os.path.isabs(args.write) else Path(args.write), block)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
