"""``vibmodel report FILE [--loads paper:N] -o report.html [--json]``: the self-contained HTML report."""
from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

from ..report.html import step_report  # noqa: F401  (the demo stage)
from .response import _damping, add_platform_load_arguments, load_platform


def register(sub) -> None:
    p = sub.add_parser("report", help="self-contained HTML report: modes, resonances, Bode, responses, beating")
    add_platform_load_arguments(p)
    p.add_argument("-o", "--output", default="report.html", help="HTML file to write (default report.html)")
    p.add_argument("--t-end", type=float, default=1.0, help="time-history length, s (default 1)")
    p.add_argument("--beat-window", type=float, default=60.0, help="record length for beating, s (default 60)")
    p.add_argument("--json", action="store_true", help="print the report's data as JSON on stdout")
    p.set_defaults(func=_cmd)


def _cmd(args) -> int:
    from ..errors import InputError
    from ..presets.paper import parse_loads_spec
    from ..report import build_report, write_report
    for name, v in (("--t-end", args.t_end), ("--beat-window", args.beat_window)):
        if not np.isfinite(v) or v <= 0:
            raise InputError(name, f"must be > 0, got {v}")
    tty = sys.stderr.isatty()
    progress = (lambda m: print(f"report: {m} ...", file=sys.stderr, flush=True)) if tty else None
    platform = load_platform(args.file, args.reading)
    case = parse_loads_spec(args.loads)
    rep = build_report(platform, case, damping=_damping(args.damping), t_end=args.t_end,
                       beat_window=args.beat_window, progress=progress)
    write_report(Path(args.output), rep)
    if args.json:
        print(json.dumps(rep["data"], indent=1, default=float))
    else:
        print(f"wrote {args.output}")
    return 0
