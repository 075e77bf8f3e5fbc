"""``vibmodel fmu`` (platform → validated FMU) and ``vibmodel simulate`` (FMU under the paper's loads, in fmpy)."""
from __future__ import annotations

import argparse
import io as _io
import json
import zipfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from scipy.linalg import expm

from ..errors import InputError
from ..exporting import build_platform_fmu, fmu_parameters, parse_set_values, simulate_fmu_loads
from ..io import atomic_write_bytes, atomic_write_text, is_stream
from ..presets.paper import paper_case, paper_platform, parse_loads_spec, platform_point_loads
from .common import (
    DAMPING,
    DURATION,
    INPUTS_HELP,
    MAX_SAMPLES,
    PLATFORM_HELP,
    STEP,
    add_command,
    check_implied,
    check_output_file,
    naming,
    write_via_file,
)
from .core import load_model


def write_csv(path: str | Path, result: Any) -> Path:
    """Write a structured result array as CSV (header = field names), atomically."""
    names = result.dtype.names
    lines = [",".join(names)] + [",".join(repr(float(row[n])) for n in names) for row in result]
    return atomic_write_text(path, "\n".join(lines) + "\n")


def plot_result(result: Any, path: str | Path, title: str = "", field: str = "--plot") -> Path:
    """θ and δ time histories of a simulation result → PNG (atomic)."""

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    for ax, prefix, unit in ((axes[0], "theta_", "rad"), (axes[1], "delta_", "m")):
        for name in result.dtype.names:
            if name.startswith(prefix) and not name.endswith("_dot"):
                ax.plot(result["time"], result[name], label=name)
        ax.set_ylabel(unit)
        ax.legend(loc="upper right", fontsize=8)
        ax.grid(True, alpha=0.3)
    axes[1].set_xlabel("t (s)")
    axes[0].set_title(title)
    buf = _io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, bbox_inches="tight")
    plt.close(fig)
    return atomic_write_bytes(path, buf.getvalue(), field)


def _cmd_fmu(args: argparse.Namespace) -> int:
    check_output_file(args.output, "-o/--output")
    if not args.output.endswith(".fmu") and not is_stream(args.output):
        raise InputError("-o/--output", f"must end in .fmu, got {args.output!r}")
    platform, model = load_model(args.file)
    inputs: Any = platform_point_loads(platform) if args.inputs == "paper-points" else args.inputs.split(",")
    parameters = parse_parameter_list(args.parameters)

    def build(tmp: Path) -> tuple[Any, list[str]]:
        _, sys_ = build_platform_fmu(platform, tmp, fmi_version=int(args.fmi), damping=args.damping, inputs=inputs,
                                     parameters=parameters, model=model)
        tunable = sorted(k for k, v in fmu_parameters(tmp).items() if v.variability == "tunable") if parameters else []
        return sys_, tunable

    with naming("--parameters", parameters or ()):
        sys_, tunable = write_via_file(args.output, build)
    path = Path(args.output)
    info: dict[str, Any] = {"fmu": str(path), "fmi_version": int(args.fmi), "inputs": list(sys_.input_labels),
                            "outputs": list(sys_.output_labels), "states": len(sys_.state_labels)}
    if parameters:
        info["parameters"] = tunable
    tail = f", {len(info['parameters'])} tunable parameters" if parameters else ""
    print(json.dumps(info, indent=2) if args.json else f"wrote {path} (FMI {args.fmi}, {info['states']} states{tail})")
    return 0


def parse_parameter_list(text: str | None) -> list[str] | None:
    """``"PATH[,PATH…]"`` → the parameter paths (commas inside ``[…]`` do not split); ``None`` if not given."""
    if text is None:
        return None
    out, depth, cur = [], 0, ""
    for ch in text:
        depth += (ch == "[") - (ch == "]")
        if ch == "," and depth == 0:
            out.append(cur.strip())
            cur = ""
        else:
            cur += ch
    out.append(cur.strip())
    if not all(out):
        raise InputError("--parameters", f"expected PATH[,PATH...] without empty entries, got {text!r}")
    return out


def _check_fmu_file(path: str) -> None:
    """Raise :class:`InputError` unless ``path`` is an existing FMU (a zip archive)."""
    p = Path(path)
    if not p.is_file():
        raise InputError("FMU", f"file not found: {path}")
    if not zipfile.is_zipfile(p):
        hint = " (a platform file? build the FMU first: vibmodel fmu FILE -o OUT.fmu)" if p.suffix == ".toml" else ""
        raise InputError("FMU", f"{path} is not an FMU (not a zip archive){hint}")


def _cmd_simulate(args: argparse.Namespace) -> int:
    if args.step > args.t_end:
        raise InputError("--step", f"must not exceed --t-end ({args.t_end:g} s), got {args.step:g} s")
    check_implied("--step", args.t_end / args.step, MAX_SAMPLES, "samples (--t-end / --step)")
    _check_fmu_file(args.fmu)
    check_output_file(args.output, "-o/--output")
    if args.plot:
        check_output_file(args.plot, "--plot")
    case = parse_loads_spec(args.loads)
    start_values = parse_set_values(args.fmu, args.set or [])
    res = simulate_fmu_loads(args.fmu, case.loads, args.t_end, args.step, start_values=start_values)
    write_csv(args.output, res)
    if args.plot:
        plot_result(res, args.plot, title=f"{Path(args.fmu).name}: paper load case {case.case}")
    print(f"wrote {args.output} ({len(res)} rows)" + (f" and {args.plot}" if args.plot else ""))
    return 0


def register_fmu(sub: Any) -> None:
    """Add ``fmu``."""
    p = add_command(sub, "fmu", "vibmodel fmu paper:i -o platform.fmu --inputs paper-points --damping 0.01", _cmd_fmu)
    p.add_argument("file", help=PLATFORM_HELP)
    p.add_argument("-o", "--output", required=True, help="the .fmu to write (its folder must exist)")
    p.add_argument("--fmi", choices=("2", "3"), default="2", help="FMI version")
    p.add_argument("--damping", type=DAMPING, default=None, metavar="ZETA",
                   help="modal damping ratio ζ of every mode, dimensionless (default: undamped)")
    p.add_argument("--inputs", choices=("wrench", "paper-points", "base", "wrench,base"), default="wrench",
                   help=INPUTS_HELP)
    p.add_argument("--parameters", metavar="PATH[,PATH...]", default=None,
                   help="platform-file fields to expose as tunable FMI parameters (the FMU rebuilds its model "
                        "when they change; starts: the file's values; SI units: kg, kg.m2, m, m2, m4, Pa; "
                        "'damping.zeta' dimensionless), e.g. "
                        "'body.mass,body.inertia,chains[0].bars[*].section.circle,materials.steel.E,damping.zeta' "
                        "(default: none, a plain FMU)")
    p.add_argument("--json", action="store_true", help="print the FMU's signals as JSON on stdout")


def register_simulate(sub: Any) -> None:
    """Add ``simulate``."""
    p = add_command(sub, "simulate", "vibmodel fmu paper:1 -o p.fmu --inputs paper-points\n"
                    "vibmodel simulate p.fmu --loads paper:1 --t-end 2 -o p.csv --plot p.png", _cmd_simulate)
    p.add_argument("fmu", help="an FMU written by 'vibmodel fmu'")
    p.add_argument("--loads", required=True, metavar="paper:N", help="the paper's load case N = 1..7 (eq. 29)")
    p.add_argument("--t-end", type=DURATION, default=1.0, help="end time, s")
    p.add_argument("--step", type=STEP, default=1e-3, help="communication step (fmpy's output_interval), s")
    p.add_argument("-o", "--output", required=True, help="result CSV (time in s, signals in SI units)")
    p.add_argument("--plot", help="also write a PNG of θ (rad) and δ (m)")
    p.add_argument("--set", action="append", metavar="NAME=VALUE", default=None,
                   help="set a parameter of a parametric FMU (FMI variable name, SI units of that variable, "
                        "e.g. body.mass=12 or 'chains[0].bars[*].section.circle=0.012', FMI 2 "
                        "'body.inertia[1,1]=0.05', an FMI 3 array all entries row-major: body.centre=0,0,0.01); "
                        "repeatable (default: the FMU's start values)")


def step_fmu(out: Path, log: Callable[[str], None], progress: Callable[[int, int], None] | None = None) -> dict:
    """Demo stage: build the paper platform's FMUs (FMI 2 and 3), co-simulate load case 1 in fmpy,
    and compare with the exact ZOH recursion of the same state space with the same sampled inputs.
    ``progress(done, 4)`` follows the two builds and the two simulations."""
    case = paper_case(1)
    plat = paper_platform(case.l, case.d)
    summary = {}
    for version in (2, 3):
        path, sys_ = build_platform_fmu(plat, out / f"paper_case1_fmi{version}.fmu", fmi_version=version,
                                        inputs=platform_point_loads(plat))
        if progress:
            progress(2 * version - 3, 4)
        h = 1e-3
        res = simulate_fmu_loads(path, case.loads, 1.0, h)
        if progress:
            progress(2 * version - 2, 4)
        write_csv(out / f"paper_case1_fmi{version}.csv", res)
        # independent check: exact ZOH recursion with the same sampled inputs
        n, m = sys_.A.shape[0], sys_.B.shape[1]
        E = expm(np.block([[sys_.A, sys_.B], [np.zeros((m, n + m))]]) * h)
        u = case.loads.evaluate(res["time"], list(sys_.input_labels))
        x, err, scale = np.zeros(n), 0.0, 0.0
        for k in range(res.size):
            y = sys_.C @ x
            got = np.array([res[name][k] for name in sys_.output_labels])
            err, scale = max(err, float(np.abs(got - y).max())), max(scale, float(np.abs(y).max()))
            x = E[:n, :n] @ x + E[:n, n:] @ u[:, k]
        summary[f"fmi{version}"] = {"fmu": path.name, "rel_error_vs_exact_zoh": err / scale}
        log(f"FMU (FMI {version}): fmpy co-simulation of load case 1 matches the exact ZOH solution to {err / scale:.1e}")
    plot_result(res, out / "paper_case1_fmu.png", title="paper case 1, FMU co-simulated in fmpy")
    return summary
