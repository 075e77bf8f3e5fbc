"""Core sub-commands: ``paper-config``, ``modes``, ``static``, ``hexapod-config``."""
from __future__ import annotations

import json
import sys

import numpy as np

from ..errors import InputError, quote


def _floats(text: str, name: str, n=None) -> tuple:
    try:
        vals = tuple(float(x) for x in text.split(","))
    except ValueError:
        raise InputError(name, f"must be comma-separated numbers, got {quote(text)}") from None
    if n is not None and len(vals) not in (1, n):
        raise InputError(name, f"needs 1 or {n} values, got {len(vals)}")
    return vals


def load_platform(spec: str, reading=None):
    """A platform from a file path, or a paper preset ``paper:<case>[:<reading>][:rigid[<k>]]``.

    ``<case>`` is a Section 6 case ``i``–``iv`` or a load case ``1``–``7`` (its geometry);
    ``<reading>`` is ``consistent`` (default, or ``reading``) or ``published``; ``rigid<k>`` makes
    chain ``k`` rigid (``rigid`` alone: chain 1). Examples: ``paper:iv``, ``paper:1:published:rigid``.
    """
    from .. import config
    from ..presets.paper import PUBLISHED, paper_platform
    if not spec.startswith("paper:"):
        return config.load(spec)
    parts = spec.split(":")[1:]
    case = parts[0] if parts and parts[0] else "i"
    if case in PUBLISHED:
        l, d = PUBLISHED[case]["l"], PUBLISHED[case]["d"]
    elif case.isdigit():
        from ..loads import paper_case
        pc = paper_case(case)
        l, d = pc.l, pc.d
    else:
        raise InputError("FILE", f"unknown paper case {quote(case)} in {quote(spec)}; expected one of "
                                 f"{list(PUBLISHED)} or a load case 1..7")
    rd, rigid = reading or "consistent", None
    for p in parts[1:]:
        if p in ("consistent", "published"):
            rd = p
        elif p == "rigid":
            rigid = 1
        elif p.startswith("rigid") and p[5:] in ("1", "2", "3"):
            rigid = int(p[5:])
        else:
            raise InputError("FILE", f"unknown paper option {quote(p)} in {quote(spec)}")
    return paper_platform(l, d, rigid_chain=rigid, reading=rd)


def _write_or_print(text: str, output) -> None:
    from ..io import atomic_write_text
    if output:
        atomic_write_text(output, text)
    else:
        sys.stdout.write(text)


def _cmd_paper_config(args) -> int:
    from .. import config
    from ..presets.paper import paper_platform
    d = _floats(args.d, "--d", 3)
    E = _floats(args.E, "--E", 3)
    G = _floats(args.G, "--G", 3)
    plat = paper_platform(args.l, d if len(d) == 3 else d * 3, rigid_chain=args.rigid_chain, reading=args.reading,
                          m=args.m, E=E if len(E) == 3 else E * 3, G=G if len(G) == 3 else G * 3)
    _write_or_print(config.dumps(plat), args.output)
    return 0


def _cmd_hexapod_config(args) -> int:
    from .. import config
    from ..presets.hexapod import hexapod_platform
    plat = hexapod_platform(base_radius=args.base_radius, platform_radius=args.platform_radius, height=args.height,
                            base_half_angle=np.radians(args.base_half_angle),
                            platform_half_angle=np.radians(args.platform_half_angle),
                            legs=args.legs, strut_diameter=args.strut_diameter, mass=args.mass)
    _write_or_print(config.dumps(plat), args.output)
    return 0


def _format_modes(md) -> str:
    lines = [f"situation: {md.situation}   reading: {md.reading}   dof: {md.dof}   mechanism_dof: {md.mechanism_dof}",
             f"{'mode':>4} {'p (1/s)':>14} {'f (Hz)':>12}"]
    for i, (p, f) in enumerate(zip(md.eigenpulsations, md.frequencies), 1):
        lines.append(f"{i:>4} {p:>14.6g} {f:>12.6g}")
    lines.append("decoupled blocks: " + "  ".join("{" + ", ".join(b) + "}" for b in md.blocks))
    if md.degenerate:
        lines.append("degenerate modes: " + "  ".join("(" + ", ".join(str(i + 1) for i in g) + ")" for g in md.degenerate))
    return "\n".join(lines) + "\n"


def _cmd_modes(args) -> int:
    model = load_platform(args.file).model()
    md = model.modes()
    if md.mechanism_dof:
        print(f"vibmodel modes: warning: the platform is a mechanism with {md.mechanism_dof} zero-frequency "
              f"motion(s)", file=sys.stderr)
    if args.json:
        d = md.to_dict()
        d["mechanism_motions"] = [[float(v) for v in z] for z in model.mechanism.T]
        d["redundant_joints"] = {c.name: c.redundancy() for c in model.platform.chains if c.redundancy()}
        d["condition"] = model.condition.to_dict() if model.condition is not None else None
        print(json.dumps(d, indent=2, allow_nan=False))
    else:
        sys.stdout.write(_format_modes(md))
    return 0


def _cmd_static(args) -> int:
    model = load_platform(args.file).model()
    F = _floats(args.wrench, "--wrench")
    if len(F) != 6:
        raise InputError("--wrench", f"needs 6 values FX,FY,FZ,MX,MY,MZ, got {len(F)}")
    res = model.static(np.array(F))
    if args.json:
        print(json.dumps(res.to_dict(), indent=2, allow_nan=False))
    else:
        for k, v in res.to_dict()["delta"].items():
            print(f"{k:>8} = {v:+.6e}")
    return 0


def register(sub) -> None:
    p = sub.add_parser("paper-config", help="write the paper's platform as a platform file")
    p.add_argument("--l", type=float, default=0.2, help="characteristic length l, m (default 0.2)")
    p.add_argument("--d", default="0.01,0.01,0.01", help="bar diameters d1,d2,d3, m")
    p.add_argument("--rigid-chain", type=int, choices=(1, 2, 3), default=None, help="1-based rigid chain")
    p.add_argument("--reading", choices=("consistent", "published"), default="consistent")
    p.add_argument("--m", type=float, default=10.0, help="shell mass, kg")
    p.add_argument("--E", default="2.1e11", help="Young's modulus (or E1,E2,E3), Pa")
    p.add_argument("--G", default="8e10", help="shear modulus (or G1,G2,G3), Pa")
    p.add_argument("-o", "--output", help="output file (default: stdout)")
    p.set_defaults(func=_cmd_paper_config)

    p = sub.add_parser("hexapod-config", help="write a 6-6 Gough–Stewart hexapod as a platform file")
    p.add_argument("--base-radius", type=float, default=0.5)
    p.add_argument("--platform-radius", type=float, default=0.3)
    p.add_argument("--height", type=float, default=0.6)
    p.add_argument("--base-half-angle", type=float, default=10.0, help="degrees")
    p.add_argument("--platform-half-angle", type=float, default=50.0, help="degrees")
    p.add_argument("--legs", choices=("UPS", "SPS"), default="UPS")
    p.add_argument("--strut-diameter", type=float, default=0.02)
    p.add_argument("--mass", type=float, default=20.0)
    p.add_argument("-o", "--output")
    p.set_defaults(func=_cmd_hexapod_config)

    p = sub.add_parser("modes", help="eigenpulsations, frequencies, shapes, decoupled blocks")
    p.add_argument("file", help="platform file, or paper:<case>[:published][:rigid<k>] (case i-iv or 1-7)")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=_cmd_modes)

    p = sub.add_parser("static", help="static displacement, chain wrenches and joint motions under a wrench at O")
    p.add_argument("file")
    p.add_argument("--wrench", required=True, help="FX,FY,FZ,MX,MY,MZ in N and N.m")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=_cmd_static)
