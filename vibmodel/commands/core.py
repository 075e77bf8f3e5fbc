"""Core sub-commands: ``paper-config``, ``hexapod-config``, ``modes``, ``static``; and the one parser
of the platform argument (a TOML file or a ``paper:`` preset) that every command uses."""
from __future__ import annotations

import argparse
import inspect
import json
import sys
from typing import Any

import numpy as np

from .. import config
from ..errors import InputError, quote
from ..io import atomic_write_text
from ..mechanics.platform import DELTA_LABELS
from ..presets.hexapod import hexapod_platform
from ..presets.paper import PUBLISHED, paper_case, paper_platform
from .common import ANGLE, LENGTH, MASS, MODULUS, PLATFORM_HELP, WRENCH, Real, Reals, add_command, check_output_file

#: the readings of the paper's example
READINGS = ("consistent", "published")


def _paper_options(spec: str, parts: list[str]) -> tuple[str | None, int | None]:
    """``(reading, rigid chain)`` from the options after the case of a ``paper:`` spec."""
    reading: str | None = None
    rigid: int | None = None
    for p in parts:
        if p in READINGS:
            if reading is not None and reading != p:
                raise InputError("FILE", f"{quote(spec)} names two readings ({reading}, {p})")
            reading = p
        elif p == "rigid":
            rigid = 1
        elif p.startswith("rigid") and p[5:].isdigit():
            if p[5:] not in ("1", "2", "3"):
                raise InputError("FILE", f"{quote(p)} in {quote(spec)}: the rigid chain must be 1..3, got {p[5:]}")
            rigid = int(p[5:])
        else:
            raise InputError("FILE", f"unknown paper option {quote(p)} in {quote(spec)}; expected consistent, published, "
                                     "rigid or rigid1..rigid3")
    return reading, rigid


def paper_geometry(case: str, spec: str) -> tuple[float, tuple[float, ...]]:
    """``(l, (d1, d2, d3))`` in m of a Section 6 case ``i``..``iv`` or a load case ``1``..``7``."""
    if case in PUBLISHED:
        spec_: dict[str, Any] = PUBLISHED[case]
        return float(spec_["l"]), tuple(spec_["d"])
    if case.isdigit() and 1 <= int(case) <= 7:
        pc = paper_case(case)
        return float(pc.l), tuple(pc.d)
    if not case:
        raise InputError("FILE", f"{quote(spec)} names no case; expected paper:<case> with <case> one of "
                                 f"{', '.join(PUBLISHED)} or a load case 1..7, e.g. paper:iv")
    raise InputError("FILE", f"unknown paper case {quote(case)} in {quote(spec)}; expected one of "
                             f"{', '.join(PUBLISHED)} or a load case 1..7")


def load_platform(spec: str, reading: str | None = None) -> Any:
    """A platform from a file path, or a paper preset ``paper:<case>[:<reading>][:rigid[<k>]]``.

    ``<case>`` is a Section 6 case ``i``–``iv`` or a load case ``1``–``7`` (its geometry);
    ``<reading>`` is ``consistent`` (default) or ``published``; ``rigid<k>`` makes chain ``k`` rigid
    (``rigid`` alone: chain 1). ``reading`` (the ``--reading`` option) applies to a preset and must
    not contradict a reading written in ``spec``. Examples: ``paper:iv``, ``paper:1:published:rigid``.
    A problem in a platform file is reported with the file's name in front of the field path.
    """
    if not spec.strip():
        raise InputError("FILE", "is empty; give a platform file (TOML) or a preset paper:<case>")
    if not spec.startswith("paper:"):
        try:
            return config.load(spec)
        except InputError as exc:
            if exc.path == spec:  # already names the file (not found, not UTF-8, …)
                raise
            where = f"{spec}: {exc.path}" if exc.path else spec
            raise InputError(where, " ".join(exc.message.split())) from None
    parts = spec.split(":")[1:]
    l, d = paper_geometry(parts[0] if parts else "", spec)
    rd, rigid = _paper_options(spec, parts[1:])
    if reading is not None and rd is not None and reading != rd:
        raise InputError("--reading", f"{quote(reading)} conflicts with the reading {quote(rd)} written in {quote(spec)}; give one")
    return paper_platform(l, d, rigid_chain=rigid, reading=rd or reading or "consistent")


def load_model(spec: str, reading: str | None = None, strut_order: int | None = None) -> tuple[Any, Any]:
    """``(platform, model)``: :func:`load_platform`'s platform, assembled, and its one conditioning verdict
    required (:attr:`Model.verdict <vibmodel.mechanics.platform.Model.verdict>`) — every command that
    analyses a platform comes through here, so they all accept a model or all refuse it with the same
    field-named reason.

    Raises
    ------
    InputError
        From the file, the assembly's checks or the verdict, naming the field.
    """
    platform = load_platform(spec, reading)
    model = platform.model(strut_order=strut_order)
    model.verdict.require()
    return platform, model


def _write_or_print(text: str, output: str | None) -> None:
    if output:
        check_output_file(output)
        atomic_write_text(output, text)
        print(f"wrote {output}")
    else:
        sys.stdout.write(text)


def _cmd_paper_config(args: argparse.Namespace) -> int:
    d, E, G = args.d, args.E, args.G
    plat = paper_platform(args.l, d if len(d) == 3 else d * 3, rigid_chain=args.rigid_chain, reading=args.reading,
                          m=args.m, E=E if len(E) == 3 else E * 3, G=G if len(G) == 3 else G * 3)
    _write_or_print(config.dumps(plat), args.output)
    return 0


def hexapod_defaults() -> dict[str, Any]:
    """The keyword defaults of :func:`vibmodel.presets.hexapod.hexapod_platform` (the CLI's defaults)."""
    return {k: v.default for k, v in inspect.signature(hexapod_platform).parameters.items()
            if v.default is not inspect.Parameter.empty}


def _cmd_hexapod_config(args: argparse.Namespace) -> int:
    plat = hexapod_platform(base_radius=args.base_radius, platform_radius=args.platform_radius, height=args.height,
                            base_half_angle=np.radians(args.base_half_angle),
                            platform_half_angle=np.radians(args.platform_half_angle),
                            legs=args.legs, strut_diameter=args.strut_diameter, mass=args.mass,
                            actuator_stiffness=args.actuator_stiffness, actuator_damping=args.actuator_damping,
                            flexure=args.flexure, density=args.density)
    _write_or_print(config.dumps(plat), args.output)
    return 0


def _format_modes(md: Any) -> str:
    lines = [f"situation: {md.situation}   reading: {md.reading}   dof: {md.dof}   mechanism_dof: {md.mechanism_dof}",
             f"{'mode':>4} {'p (1/s)':>14} {'f (Hz)':>12}"]
    for i, (p, f) in enumerate(zip(md.eigenpulsations, md.frequencies, strict=True), 1):
        lines.append(f"{i:>4} {p:>14.6g} {f:>12.6g}")
    lines.append("decoupled blocks: " + "  ".join("{" + ", ".join(b) + "}" for b in md.blocks))
    if md.degenerate:
        lines.append("degenerate modes: " + "  ".join("(" + ", ".join(str(i + 1) for i in g) + ")" for g in md.degenerate))
    return "\n".join(lines) + "\n"


def _cmd_modes(args: argparse.Namespace) -> int:
    _, model = load_model(args.file)
    md = model.modes()
    if md.mechanism_dof:
        print(f"vibmodel modes: warning: the platform is a mechanism with {md.mechanism_dof} zero-frequency "
              f"motion(s)", file=sys.stderr)
    if args.json:
        d = md.to_dict()
        d["mechanism_motions"] = [[float(v) for v in z] for z in model.mechanism.T]
        d["redundant_joints"] = {c.name: c.redundancy() for c in model.platform.chains if c.redundancy()}
        d["condition"] = model.condition.to_dict() if model.condition is not None else None
        d["verdict"] = model.verdict.to_dict()
        print(json.dumps(d, indent=2, allow_nan=False))
    else:
        sys.stdout.write(_format_modes(md))
    return 0


#: wrench components and their units (force first)
WRENCH_UNITS = (("F_X", "N"), ("F_Y", "N"), ("F_Z", "N"), ("M_X", "N·m"), ("M_Y", "N·m"), ("M_Z", "N·m"))


def format_static(res: Any, model: Any) -> str:
    """Text of a static result: displacement at O, each chain's wrench and joint motions, with units."""
    units = ("rad",) * 3 + ("m",) * 3
    lines = ["platform displacement at O:"]
    lines += [f"  {k:<8} = {v:+.6e} {u}" for k, v, u in zip(DELTA_LABELS, res.delta, units, strict=True)]
    lines.append("chain wrenches at O (carried by each chain):")
    head = "".join(f"{n + ' (' + u + ')':>16}" for n, u in WRENCH_UNITS)
    lines.append(f"  {'chain':<10}{head}")
    for name, w in res.chain_wrenches.items():
        lines.append(f"  {name:<10}" + "".join(f"{float(v):>+16.6e}" for v in w))
    if res.rigid_reaction is not None:
        lines.append(f"  {'rigid':<10}" + "".join(f"{float(v):>+16.6e}" for v in res.rigid_reaction))
    lines.append("joint motions (eq. 24):")
    for chain in model.platform.chains:
        xi = res.joint_motions.get(chain.name)
        if xi is None:
            continue
        for label, unit, v in zip(chain.coordinate_labels(), chain.coordinate_units(), xi, strict=True):
            lines.append(f"  {label:<24} = {float(v):+.6e} {unit}")
    return "\n".join(lines) + "\n"


def _cmd_static(args: argparse.Namespace) -> int:
    _, model = load_model(args.file)
    res = model.static(np.array(args.wrench))
    if args.json:
        print(json.dumps(res.to_dict(), indent=2, allow_nan=False))
    else:
        sys.stdout.write(format_static(res, model))
    return 0


def register_paper_config(sub: Any) -> None:
    """Add ``paper-config``."""
    p = add_command(sub, "paper-config", "vibmodel paper-config --l 0.2 --d 0.03,0.01,0.02 --rigid-chain 1 -o case_iv_b.toml",
                    _cmd_paper_config)
    p.add_argument("--l", type=LENGTH, default=0.2, help="characteristic length l, m")
    p.add_argument("--d", type=Reals(LENGTH, (1, 3)), default="0.01,0.01,0.01", help="bar diameters d1,d2,d3 (or one for all), m")
    p.add_argument("--rigid-chain", type=int, choices=(1, 2, 3), default=None,
                   help="make chain 1, 2 or 3 rigid (default: all elastic)")
    p.add_argument("--reading", choices=READINGS, default="consistent",
                   help="consistent: geometric bar lengths; published: the paper's swapped stiffness lengths")
    p.add_argument("--m", type=MASS, default=10.0, help="shell mass, kg")
    p.add_argument("--E", type=Reals(MODULUS, (1, 3)), default="2.1e11", help="Young's modulus (or E1,E2,E3 per chain), Pa")
    p.add_argument("--G", type=Reals(MODULUS, (1, 3)), default="8e10", help="shear modulus (or G1,G2,G3 per chain), Pa")
    p.add_argument("-o", "--output", help="output file (default: stdout)")


def register_hexapod_config(sub: Any) -> None:
    """Add ``hexapod-config``."""
    d = hexapod_defaults()
    p = add_command(sub, "hexapod-config", "vibmodel hexapod-config --height 0.5 --legs SPS -o hexapod.toml\nvibmodel modes hexapod.toml",
                    _cmd_hexapod_config,
                    details="The defaults are those of the Python API vibmodel.hexapod_platform(): "
                            "a non-singular hexapod with six non-zero eigenpulsations.")
    p.add_argument("--base-radius", type=LENGTH, default=d["base_radius"], help="base joint circle radius, m")
    p.add_argument("--platform-radius", type=LENGTH, default=d["platform_radius"],
                   help="platform joint circle radius, m")
    p.add_argument("--height", type=LENGTH, default=d["height"], help="platform height above the base, m")
    p.add_argument("--base-half-angle", type=ANGLE, default=round(float(np.degrees(d["base_half_angle"])), 9),
                   help="half-separation of each base joint pair, degrees")
    p.add_argument("--platform-half-angle", type=ANGLE,
                   default=round(float(np.degrees(d["platform_half_angle"])), 9),
                   help="half-separation of each platform joint pair, degrees")
    p.add_argument("--legs", choices=("UPS", "SPS"), default=d["legs"],
                   help="base joint universal (UPS) or spherical (SPS)")
    p.add_argument("--strut-diameter", type=LENGTH, default=d["strut_diameter"], help="piston-rod diameter, m")
    p.add_argument("--mass", type=MASS, default=d["mass"], help="platform mass, kg")
    p.add_argument("--actuator-stiffness", type=Real("N/m", 0.0, 1e13, lo_open=True), default=None,
                   help="make every leg's mid-stroke prismatic joint an actuated strut of this stiffness k_a, N/m, in "
                   "series with the bars (what vibmodel damp --structure iff|iff-hpf|dvf|inertial actuates; "
                   "default: locked legs, no actuator)")
    p.add_argument("--actuator-damping", type=Real("N.s/m", 0.0, 1e13), default=0.0,
                   help="the actuated strut's own damper, N.s/m (with --actuator-stiffness)")
    p.add_argument("--flexure", type=Reals(Real("N.m/rad or N/m", 0.0, 1e13), (6,)), default=None,
                   metavar="KT,KB,KB,KA,KS,KS",
                   help="flexure joints at both leg ends instead of the universal/spherical joints: stiffnesses "
                   "torsion, bending, bending (N.m/rad), axial, shear, shear (N/m) (default: ideal joints)")
    p.add_argument("--density", type=Real("kg/m3", 0.0, 1e5), default=0.0,
                   help="density of the legs' steel, kg/m3 (default 0: massless legs)")
    p.add_argument("-o", "--output", help="output file (default: stdout)")


def register_modes(sub: Any) -> None:
    """Add ``modes``."""
    p = add_command(sub, "modes", "vibmodel modes paper:iv\nvibmodel modes platform.toml --json", _cmd_modes)
    p.add_argument("file", help=PLATFORM_HELP)
    p.add_argument("--json", action="store_true", help="print machine-readable JSON on stdout")


def register_static(sub: Any) -> None:
    """Add ``static``."""
    p = add_command(sub, "static", "vibmodel static paper:i --wrench 0,0,-10,0,0,0", _cmd_static)
    p.add_argument("file", help=PLATFORM_HELP)
    p.add_argument("--wrench", type=WRENCH, required=True, metavar="FX,FY,FZ,MX,MY,MZ",
                   help="the wrench at O: forces in N, moments in N·m")
    p.add_argument("--json", action="store_true", help="print machine-readable JSON on stdout")
