"""``vibmodel response FILE --loads paper:N --t-end T [--json] [-o fig.png]``: closed-form forced response."""
from __future__ import annotations

import argparse
import io
import json
from pathlib import Path
from typing import Any

import numpy as np

from ..analysis.response import closed_form
from ..errors import InputError
from ..io import atomic_write_bytes
from ..presets.paper import parse_loads_spec
from .common import DAMPING, DURATION, PLATFORM_HELP, POINTS, add_command, check_output_file
from .core import load_model
from .core import load_platform as _load

#: limit of the time grid: phase resolution of sin(ω t) in double precision
MAX_PHASE = 1e10


def load_platform(spec: str, reading: str | None = None) -> Any:
    """A platform from a TOML file or a ``paper:`` preset; see :func:`vibmodel.commands.core.load_platform`."""
    return _load(spec, reading=reading)


def add_platform_load_arguments(p: argparse.ArgumentParser) -> None:
    """The platform and load arguments of ``response``: FILE, --loads, --damping, --reading."""
    p.add_argument("file", help=PLATFORM_HELP)
    p.add_argument("--loads", default="paper:1", metavar="paper:N",
                   help="load case: the paper's eq. 29 loads of load case N = 1..7")
    p.add_argument("--damping", type=DAMPING, default=None, metavar="ZETA",
                   help="modal damping ratio ζ of every mode, dimensionless (default: undamped, as the paper)")
    p.add_argument("--reading", choices=("consistent", "published"), default=None,
                   help="reading of a paper: preset (default: the one in FILE, else consistent)")


def register(sub: Any) -> None:
    """Register ``response``."""
    p = add_command(sub, "response", "vibmodel response paper:iv --loads paper:4 --t-end 2 -o response.png", _cmd)
    add_platform_load_arguments(p)
    p.add_argument("--t-end", type=DURATION, default=1.0, help="end time, s")
    p.add_argument("--points", type=POINTS, default=2001, help="number of time points, count")
    p.add_argument("--json", action="store_true", help="print the response as JSON on stdout")
    p.add_argument("-o", "--output", default=None, help="also write a PNG figure of the time histories")


def _cmd(args: argparse.Namespace) -> int:
    if args.output:
        check_output_file(args.output)
    platform, model = load_model(args.file, args.reading)
    case = parse_loads_spec(args.loads)
    outs = ("coordinates",) if platform.rigid_chains() else ("displacement",)
    # beyond ~1e10 rad, sin(ω t) keeps fewer than 6 digits in double precision: refuse, never print noise
    omega = max([float(np.max(model.modes().eigenpulsations, initial=0.0))]
                + [float(w) for w in np.ravel(case.loads.frequencies)])
    if not omega * args.t_end <= MAX_PHASE:
        raise InputError("--t-end", f"{args.t_end!r} s gives phases ω·t up to {omega * args.t_end:.3g} rad; double "
                                    f"precision resolves sin(ω·t) only up to {MAX_PHASE:g} rad")
    t = np.linspace(0.0, args.t_end, args.points)
    r = closed_form(model, case.loads, t, outputs=outs, damping=args.damping)
    if args.output:

        import matplotlib
        matplotlib.use("Agg")
        axes = r.plot(title=f"{case.loads.name} — {model.situation} ({platform.reading} reading)")
        buf = io.BytesIO()
        axes[0].figure.savefig(buf, format="png", dpi=100, bbox_inches="tight")
        atomic_write_bytes(Path(args.output), buf.getvalue())
    if args.json:
        print(json.dumps(r.to_dict(), indent=1))
    else:
        for i, name in enumerate(r.output_names):
            print(f"{name:>24s}  max |.| = {np.max(np.abs(r.outputs[i])):.6e} {r.units.get(name, '')}")
        if args.output:
            print(f"wrote {args.output}")
    return 0
