"""``vibmodel report FILE [--loads paper:N] [--damping ZETA] -o report.html [--json]``: the self-contained HTML report."""
from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path
from typing import Any

from ..presets.paper import parse_loads_spec
from ..report import build_report, write_report
from ..report.html import DEFAULT_DAMPING, record_pulsation, step_report  # noqa: F401  (step_report: the demo stage)
from ..report.live import live_data, with_default_pairs
from .common import DAMPING, DURATION, MAX_RECORD_SAMPLES, PLATFORM_HELP, add_command, check_implied, check_output_file
from .core import load_model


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
                   help="shortest time-history length, s (extended to 3 beat periods when a beat is predicted; at most "
                        "the beat window)")
    p.add_argument("--beat-window", type=DURATION, default=None,
                   help=f"record length for the beating analysis, s (default: {DEFAULT_BEAT_WINDOW:g}, shortened for a "
                        f"model whose highest eigenpulsation would need more than {MAX_RECORD_SAMPLES:,} samples)")
    p.add_argument("--json", action="store_true", help="also print the report's numbers as JSON on stdout")
    p.add_argument("--live", default=None, metavar="PATHS",
                   help="comma-separated parameter paths of the parametric FMU (body.mass, "
                        "'chains[0].bars[*].section.circle', damping.zeta, …): the page embeds the model "
                        "compiled to WebAssembly and a slider per parameter (docs/report.md, Live report)")


#: the beat record's length when ``--beat-window`` is not given, s (shortened for a fast model, see
#: :func:`beat_window`)
DEFAULT_BEAT_WINDOW = 60.0


def beat_window(model: Any, case: Any, window: float | None) -> float:
    """The record length for the beating analysis (s), decided before anything is allocated.

    The report samples its records by ω_max (:func:`~vibmodel.report.html.record_pulsation`): the beat
    record at π / (4 ω_max) and the time histories (at most as long) at π / (8 ω_max), so a window of ``w``
    seconds takes ``w · 8 ω_max / π`` samples, at most :data:`~vibmodel.commands.common.MAX_RECORD_SAMPLES`.
    A ``window`` given (``--beat-window``) beyond that is refused naming the option; without one the
    report takes :data:`DEFAULT_BEAT_WINDOW`, shortened to the limit for a model too fast for it (every
    model the verdict accepts has a report).

    Raises
    ------
    InputError
        Naming ``--beat-window``.
    """
    per_second = 8 * record_pulsation(model, case.loads) / math.pi
    if window is None:
        return min(DEFAULT_BEAT_WINDOW, MAX_RECORD_SAMPLES / per_second)
    check_implied("--beat-window", window * per_second, MAX_RECORD_SAMPLES,
                  "time-history samples (--beat-window × 8 ω_max / π)")
    return window


def _cmd(args: argparse.Namespace) -> int:
    check_output_file(args.output)
    tty = sys.stderr.isatty()
    progress = (lambda m: print(f"report: {m} ...", file=sys.stderr, flush=True)) if tty else None
    platform, model = load_model(args.file, args.reading)
    case = parse_loads_spec(args.loads)
    window = beat_window(model, case, args.beat_window)
    given = args.damping
    zeta = DEFAULT_DAMPING if given is None else given
    live = live_data(platform, args.live, zeta) if args.live is not None else None
    rep = build_report(platform, case, damping=DEFAULT_DAMPING if given is None else given,
                       response_damping=given, t_end=args.t_end, beat_window=window, progress=progress, model=model)
    if live is not None:
        rep["live"] = with_default_pairs(live, rep["data"].get("bode", {}).get("default_pairs", ()))
    write_report(Path(args.output), rep)
    if args.json:
        print(json.dumps(rep["data"], indent=1))
    print(f"wrote {args.output}", file=sys.stderr if args.json else sys.stdout)
    return 0
