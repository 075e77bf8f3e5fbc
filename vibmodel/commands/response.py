"""``vibmodel response FILE --loads paper:N --t-end T [--json] [-o fig.png]``: closed-form forced response."""
from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

from ..errors import InputError


def load_platform(spec: str, reading=None):
    """A platform from a TOML file or a ``paper:`` preset; see :func:`vibmodel.commands.core.load_platform`."""
    from .core import load_platform as _load
    return _load(spec, reading=reading)


def _damping(value):
    if value is None:
        return None
    try:
        z = float(value)
    except ValueError:
        raise InputError("--damping", f"must be a number (modal ratio ζ), got {value!r}") from None
    if not np.isfinite(z) or z < 0:
        raise InputError("--damping", f"must be >= 0, got {z}")
    return z


def add_platform_load_arguments(p) -> None:
    """The arguments ``response`` and ``report`` share: FILE, --loads, --damping, --reading."""
    p.add_argument("file", help="platform file (TOML), or paper:<case>[:published][:rigid<k>] (case i-iv or load case 1-7)")
    p.add_argument("--loads", default="paper:1", help="load case, paper:N with N in 1..7 (default paper:1)")
    p.add_argument("--damping", default=None, help="modal damping ratio ζ (default: undamped, as the paper)")
    p.add_argument("--reading", choices=("consistent", "published"), default=None,
                   help="reading for paper: pseudo-files (default consistent)")


def register(sub) -> None:
    p = sub.add_parser("response", help="closed-form forced response to the paper's loads (eq. 29)")
    add_platform_load_arguments(p)
    p.add_argument("--t-end", type=float, default=1.0, help="end time, s (default 1)")
    p.add_argument("--points", type=int, default=2001, help="number of time points (default 2001)")
    p.add_argument("--json", action="store_true", help="print the response as JSON")
    p.add_argument("-o", "--output", default=None, help="write a PNG figure of the time histories")
    p.set_defaults(func=_cmd)


def _cmd(args) -> int:
    from ..analysis.response import closed_form
    from ..presets.paper import parse_loads_spec
    if not np.isfinite(args.t_end) or args.t_end <= 0:
        raise InputError("--t-end", f"must be > 0, got {args.t_end}")
    if args.points < 2:
        raise InputError("--points", f"must be >= 2, got {args.points}")
    platform = load_platform(args.file, args.reading)
    case = parse_loads_spec(args.loads)
    model = platform.model()
    outs = ("coordinates",) if platform.rigid_chains() else ("displacement",)
    t = np.linspace(0.0, args.t_end, args.points)
    r = closed_form(model, case.loads, t, outputs=outs, damping=_damping(args.damping))
    if args.output:
        import matplotlib
        matplotlib.use("Agg")
        from ..io import atomic_write_bytes
        import io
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
            print(f"wrote {args.output}", file=sys.stderr)
    return 0
