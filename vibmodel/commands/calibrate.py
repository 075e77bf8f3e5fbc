"""``vibmodel calibrate``: update a platform file's parameters from measured FRFs (docs/calibration.md).

Every output is computed before any is written (the updated file, the report), each written atomically:
a bad input leaves no file behind.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
from typing import Any

from ..analysis.calibration import calibrate, read_measured, read_modes_csv, updated_text
from ..errors import InputError, quote
from ..io import atomic_write_text
from ..report.calibration import calibration_report
from .common import DAMPING, PLATFORM_HELP, Count, Real, add_command, check_output_file, naming
from .core import load_platform

EXAMPLE = ("vibmodel calibrate hexapod.toml --measured frf.csv "
           "--parameters 'body.mass,chains[*].bars[*].material.E,damping.zeta' -o updated.toml --json\n"
           "vibmodel calibrate hexapod.toml --measured test.uff --uff-nodes 1,1 --parameters body.mass "
           "--bounds body.mass=10:40 --report calibration.html")
DETAILS = ("Weighted least squares on the FRF residual relative to |measured| (a floor at --floor times each "
           "channel's peak), exact derivatives (CasADi through the model build, closed forms after), trust-region "
           "Levenberg–Marquardt with bounds; standard errors, 95 % intervals (Student t) and correlations from the "
           "Jacobian and the residual variance. Measured data: CSV 'frequency_hz,<output>/<input>.re,"
           "<output>/<input>.im,…' in SI, or UFF dataset 58 (.uff/.unv); natural frequencies: CSV "
           "'mode,frequency_hz[,theta_X…delta_Z]'.")
WEIGHT = Real("dimensionless", 0.0, 1e6)
FLOOR = Real("dimensionless", 0.0, 1.0, lo_open=True)


def register(sub: Any) -> None:
    """Register ``calibrate``."""
    p = add_command(sub, "calibrate", EXAMPLE, _run, DETAILS)
    p.add_argument("file", help=PLATFORM_HELP)
    p.add_argument("--measured", default=None, help="measured FRFs: CSV (SI units) or UFF dataset 58 (.uff, .unv)")
    p.add_argument("--modes", default=None, help="measured natural frequencies: CSV mode,frequency_hz[,shape "
                                                 "components theta_X … delta_Z]")
    p.add_argument("--parameters", required=True, help="comma-separated parameter paths (docs/sweeps.md; "
                                                       "'[*]' links fields into one parameter)")
    p.add_argument("--bounds", action="append", default=[], metavar="PATH=LO:HI",
                   help="bounds of a parameter in its SI unit (repeatable)")
    p.add_argument("--damping", type=DAMPING, default=0.01, metavar="ZETA",
                   help="modal damping ratio of every mode: the start of damping.zeta, or fixed when not fitted")
    p.add_argument("--uff-nodes", default="1,1", metavar="RESPONSE,REFERENCE",
                   help="UFF node numbers of the platform's reference point O (response, reference)")
    p.add_argument("--mode-weight", type=WEIGHT, default=1.0,
                   help="weight of a natural frequency's relative error against one FRF point's")
    p.add_argument("--floor", type=FLOOR, default=1e-3, help="FRF weight floor, relative to each channel's peak")
    p.add_argument("--max-iterations", type=Count(1, 10_000, "model evaluations"), default=100,
                   help="most model evaluations of the solver")
    p.add_argument("-o", "--out", default=None, help="write the updated platform file (TOML)")
    p.add_argument("--report", default=None, help="write an HTML report (measured vs model, residuals, "
                                                  "sensitivities)")
    p.add_argument("--json", action="store_true", help="print the result as JSON on stdout")


def parse_bounds(items: list[str]) -> dict[str, tuple[float, float]]:
    """``PATH=LO:HI`` items as ``{path: (lo, hi)}``; an :class:`InputError` naming ``--bounds`` otherwise."""
    out: dict[str, tuple[float, float]] = {}
    for it in items:
        path, eq, rng = it.rpartition("=")
        lo_t, colon, hi_t = rng.partition(":")
        try:
            lo, hi = float(lo_t), float(hi_t)
        except ValueError:
            lo = hi = math.nan
        if not (eq and colon and path.strip()) or math.isnan(lo) or math.isnan(hi):
            raise InputError("--bounds", f"expected PATH=LO:HI with numbers LO, HI, got {quote(it)}")
        if not lo < hi:
            raise InputError("--bounds", f"{path.strip()}: needs LO < HI, got {quote(rng)}")
        out[path.strip()] = (lo, hi)
    return out


def _nodes(text: str) -> tuple[int, int]:
    parts = text.split(",")
    if len(parts) != 2 or not all(p.strip().isdigit() and len(p.strip()) <= 9 for p in parts):
        raise InputError("--uff-nodes", f"expected two node numbers RESPONSE,REFERENCE, got {quote(text)}")
    return int(parts[0]), int(parts[1])


def _read_data(args: argparse.Namespace) -> tuple[Any, Any]:
    """The measured FRFs and natural frequencies the options name (a file that cannot be read: named by its
    option; a bad line: ``measured: line N: …``)."""
    if args.measured is None and args.modes is None:
        raise InputError("--measured", "give measured FRFs (--measured), natural frequencies (--modes), or both")
    nodes = _nodes(args.uff_nodes)
    with naming("--measured", [args.measured or ""]):
        measured = read_measured(args.measured, nodes) if args.measured else None
    with naming("--modes", [args.modes or ""]):
        modes = read_modes_csv(args.modes) if args.modes else None
    return measured, modes


def _fit(args: argparse.Namespace, platform: Any, measured: Any, modes: Any, paths: list[str]) -> Any:
    bounds = parse_bounds(args.bounds)
    try:
        with naming("--parameters", paths):
            return calibrate(platform, measured, paths, modes=modes, bounds=bounds, damping=args.damping,
                             mode_weight=args.mode_weight, floor=args.floor, max_iterations=args.max_iterations)
    except InputError as e:
        if e.path != "bounds":
            raise
        raise InputError("--bounds", e.message) from None


def _run(args: argparse.Namespace) -> int:
    for path, option in ((args.out, "-o/--out"), (args.report, "--report")):
        if path:
            check_output_file(path, option)
    paths = [s.strip() for s in args.parameters.split(",") if s.strip()]
    if not paths:
        raise InputError("--parameters", "no parameter path given")
    parse_bounds(args.bounds)                       # a malformed bound is refused before any work
    platform = load_platform(args.file)
    measured, modes = _read_data(args)
    result = _fit(args, platform, measured, modes, paths)
    # every output is made before any is written: an error leaves no file behind
    text = updated_text(platform, result, args.measured or args.modes) if args.out else None
    page = calibration_report(result) if args.report else None
    if text is not None:
        atomic_write_text(args.out, text, "-o/--out")
    if page is not None:
        atomic_write_text(args.report, page, "--report")
    _print(result, args.json)
    return 0


def _print(result: Any, as_json: bool) -> None:
    for w in result.warnings:
        print(f"warning: {w}", file=sys.stderr)
    if as_json:
        print(json.dumps(result.to_dict(), allow_nan=False))
        return
    sigma = "undetermined" if not math.isfinite(result.sigma) else f"{result.sigma:.4g}"
    print(f"{result.status} after {result.iterations} iterations; cost {result.cost:.6g} "
          f"(start {result.initial_cost:.6g}); residual std {sigma}")
    for e in result.estimates:
        d = e.to_dict()
        std = "undetermined" if d["std"] is None else f"{e.std:.3g}"
        ci = "undetermined" if d["ci95"][0] is None else f"[{e.ci95[0]:.8g}, {e.ci95[1]:.8g}]"
        print(f"{e.name} = {e.value:.8g} {e.unit}  std {std}  95 % {ci}  (start {e.initial:.8g})")
