"""``vibmodel report FILE [--loads paper:N] [--damping ZETA] -o report.html [--json]``: the self-contained HTML report."""
from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path
from typing import Any

import numpy as np

from ..presets.paper import parse_loads_spec
from ..report import build_report, write_report
from ..report.html import DEFAULT_DAMPING, step_report  # noqa: F401  (step_report: the demo stage)
from ..report.live import live_data, with_default_pairs
from .common import DAMPING, DURATION, MAX_RECORD_SAMPLES, PLATFORM_HELP, add_command, check_implied, check_output_file
from .response import load_platform


def register(sub: Any) -> None:
    """Register ``report``."""
    p = add_command(sub, "report", "vibmodel report paper:iv --loads paper:4 -o report_iv.html\n"
                    "vibmodel report platform.toml --damping 0.02 -o report.html --json > report.json",
                    _cmd,
                    details=f"Bode diagrams and resonances use {100 * DEFAULT_DAMPING:g} % modal damping unless "
                            "--damping is given (an undamped model has infinite peaks); the responses\n"
                            "(time histories, beating) are undamped, as in the paper, unless --damping is given.")
    p.add_argument("file", help=PLATFORM_HELP)
    p.add_argument("--loads", default="paper:1", metavar="paper:N",
                   help="load case of the responses: the paper's eq. 29 loads of load case N = 1..7")
    p.add_argument("--damping", type=DAMPING, default=None, metavar="ZETA",
                   help=f"modal damping ratio ζ of every mode, dimensionless; 0 = undamped (default: "
                        f"{DEFAULT_DAMPING:g} for Bode and resonances, responses undamped)")
    p.add_argument("--reading", choices=("consistent", "published"), default=None,
                   help="reading of a paper: preset (default: the one in FILE, else consistent)")
    p.add_argument("-o", "--output", default="report.html", help="HTML file to write (its folder must exist)")
    p.add_argument("--t-end", type=DURATION, default=1.0,
                   help="shortest time-history length, s (extended to 3 beat periods when a beat is predicted)")
    p.add_argument("--beat-window", type=DURATION, default=60.0, help="record length for the beating analysis, s")
    p.add_argument("--json", action="store_true", help="also print the report's numbers as JSON on stdout")
    p.add_argument("--live", default=None, metavar="PATHS",
                   help="comma-separated parameter paths of the parametric FMU (body.mass, "
                        "'chains[0].bars[*].section.circle', damping.zeta, …): the page embeds the model "
                        "compiled to WebAssembly and a slider per parameter (docs/report.md, Live report)")


def check_beat_window(platform: Any, case: Any, window: float) -> None:
    """Refuse, before anything is allocated, a ``--beat-window`` (s) whose records exceed
    :data:`~vibmodel.commands.common.MAX_RECORD_SAMPLES`: the report samples the beat record at π / (4 ω_max)
    and the time histories (at most as long) at π / (8 ω_max), ω_max the largest of the
    eigenpulsations and the load pulsations (1/s; at least 1). With bars of mass the records are those of
    the quasi-static model (the report's time histories and beats), so its pulsations count."""
    model = platform.model()
    model = model.quasi_static if model.quasi_static is not None else model
    w = [float(np.max(model.modes().eigenpulsations, initial=0.0))]
    w += [float(x) for x in np.ravel(case.loads.frequencies)]
    check_implied("--beat-window", window * 8 * max(max(w), 1.0) / math.pi, MAX_RECORD_SAMPLES,
                  "time-history samples (--beat-window × 8 ω_max / π)")


def _cmd(args: argparse.Namespace) -> int:
    check_output_file(args.output)
    tty = sys.stderr.isatty()
    progress = (lambda m: print(f"report: {m} ...", file=sys.stderr, flush=True)) if tty else None
    platform = load_platform(args.file, args.reading)
    case = parse_loads_spec(args.loads)
    check_beat_window(platform, case, args.beat_window)
    given = args.damping
    zeta = DEFAULT_DAMPING if given is None else given
    live = live_data(platform, args.live, zeta) if args.live is not None else None
    rep = build_report(platform, case, damping=DEFAULT_DAMPING if given is None else given,
                       response_damping=given, t_end=args.t_end, beat_window=args.beat_window, progress=progress)
    if live is not None:
        rep["live"] = with_default_pairs(live, rep["data"].get("bode", {}).get("default_pairs", ()))
    write_report(Path(args.output), rep)
    if args.json:
        print(json.dumps(rep["data"], indent=1))
    print(f"wrote {args.output}", file=sys.stderr if args.json else sys.stdout)
    return 0
