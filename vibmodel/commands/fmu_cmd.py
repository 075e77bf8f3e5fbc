"""``vibmodel fmu`` (platform → validated FMU) and ``vibmodel simulate`` (FMU under the paper's loads, in fmpy)."""
from __future__ import annotations

import argparse
import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InputError
from ..mechanics.platform import DELTA_LABELS, WRENCH_LABELS


def platform_point_loads(platform):
    """The paper's point loads generalised to any platform with ≥ 3 chains (eq. 27):
    ``F1`` along X at chain 1's body point, ``F2`` along Y at chain 2's, ``F3`` along Z at chain 3's."""
    from ..statespace import PointLoad
    if len(platform.chains) < 3:
        raise InputError("--inputs", f"paper-points needs at least 3 chains, the platform has {len(platform.chains)}")
    dirs = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))
    return tuple(PointLoad(f"F{i + 1}", tuple(platform.chains[i].bars[0].start), dirs[i]) for i in range(3))


def signal_descriptions(sys_) -> dict:
    """Human descriptions of the standard signals (they travel into the FMU's model description)."""
    words = {"theta": "rotation about", "delta": "displacement along"}
    out = {}
    for name in sys_.output_labels:
        base = name.removesuffix("_ddot").removesuffix("_dot")
        if base in DELTA_LABELS:
            kind, axis = base.split("_")
            suffix = " (rate)" if name.endswith("_dot") and not name.endswith("_ddot") else \
                (" (acceleration)" if name.endswith("_ddot") else "")
            out[name] = f"platform {words[kind]} {axis} at O{suffix}"
    for name in sys_.input_labels:
        if name in WRENCH_LABELS:
            out[name] = f"{'force' if name.startswith('F') else 'moment'} {name[-1]} of the wrench at O"
        else:
            out[name] = f"point load {name}"
    return out


def build_platform_fmu(platform, path, fmi_version=2, damping=None, inputs="wrench", outputs=("displacement", "rate")):
    """Platform → state space → FMU at ``path`` (validated by fmpy); returns ``(path, sys)``."""
    from fmpy.validation import validate_fmu

    import fmu

    from ..statespace import signal_units, statespace
    model = platform.model()
    ins = platform_point_loads(platform) if inputs == "paper-points" else inputs
    sys_ = statespace(model, inputs=ins, outputs=outputs, damping=damping)
    path = fmu.export(sys_, path, fmi_version=fmi_version, model_name=f"vibmodel {platform.name}",
                      units=signal_units(model, sys_), descriptions=signal_descriptions(sys_),
                      description=f"{platform.name}; {model.situation}; {platform.reading} reading")
    problems = validate_fmu(str(path))
    if problems:
        Path(path).unlink(missing_ok=True)
        raise InputError("fmu", "fmpy validation failed: " + "; ".join(problems))
    return Path(path), sys_


def fmu_input_table(fmu_inputs, loads, t):
    """Input values for an FMU whose inputs are point loads (``F1 F2 F3``) or the wrench (``F_X … M_Z``)."""
    names = list(fmu_inputs)
    if set(loads.input_names) <= set(names):
        return loads.evaluate(t, names)
    if set(names) <= set(WRENCH_LABELS) and loads.point_loads:
        u = loads.evaluate(t, [p.name for p in loads.point_loads])
        Bw = np.column_stack([p.wrench() for p in loads.point_loads])
        w = Bw @ u
        return np.array([w[WRENCH_LABELS.index(n)] for n in names])
    raise InputError("--loads", f"the loads act on {list(loads.input_names)}, the FMU's inputs are {names}")


def simulate_fmu_loads(fmu_path, loads, t_end: float, step: float):
    """Co-simulate the FMU in fmpy from rest under ``loads`` with communication step ``step`` (s).

    Inputs are sampled at the step starts and held over each step (fmpy's behaviour; the FMU's
    step is exact for such inputs). Returns fmpy's structured result array.
    """
    import fmpy
    if not (np.isfinite(t_end) and t_end > 0):
        raise InputError("--t-end", f"must be > 0, got {t_end}")
    if not (np.isfinite(step) and 0 < step <= t_end):
        raise InputError("--step", f"must be in (0, t-end], got {step}")
    md = fmpy.read_model_description(str(fmu_path))
    ins = [v.name for v in md.modelVariables if v.causality == "input"]
    outs = [v.name for v in md.modelVariables if v.causality == "output"]
    n = int(round(t_end / step))
    t = np.arange(n + 1) * step
    u = fmu_input_table(ins, loads, t)
    table = np.zeros(t.size, dtype=[("time", np.float64)] + [(name, np.float64) for name in ins])
    table["time"] = t
    for name, row in zip(ins, u, strict=True):
        table[name] = row
    return fmpy.simulate_fmu(str(fmu_path), start_time=0.0, stop_time=float(t[-1]), output_interval=step,
                             input=table, output=outs, fmi_type="CoSimulation")


def write_csv(path, result) -> Path:
    """Write a structured result array as CSV (header = field names), atomically."""
    from ..io import atomic_write_text
    names = result.dtype.names
    lines = [",".join(names)] + [",".join(repr(float(row[n])) for n in names) for row in result]
    return atomic_write_text(path, "\n".join(lines) + "\n")


def plot_result(result, path, title=""):
    """θ and δ time histories of a simulation result → PNG (atomic)."""
    import io as _io

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..io import atomic_write_bytes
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
    return atomic_write_bytes(path, buf.getvalue())


def _check_output_folder(path: str, option: str) -> None:
    """Raise :class:`InputError` unless the folder that is to hold ``path`` exists."""
    folder = Path(path).resolve().parent
    if not folder.is_dir():
        raise InputError(option, f"folder {str(folder)!r} of {path!r} does not exist; create it first")


def _cmd_fmu(args: argparse.Namespace) -> int:
    from .core import load_platform
    _check_output_folder(args.output, "-o/--output")
    if not args.output.endswith(".fmu"):
        raise InputError("-o/--output", f"must end in .fmu, got {args.output!r}")
    path, sys_ = build_platform_fmu(load_platform(args.file), args.output, fmi_version=int(args.fmi),
                                    damping=args.damping, inputs=args.inputs)
    info = {"fmu": str(path), "fmi_version": int(args.fmi), "inputs": list(sys_.input_labels),
            "outputs": list(sys_.output_labels), "states": len(sys_.state_labels)}
    print(json.dumps(info, indent=2) if args.json else f"wrote {path} (FMI {args.fmi}, {info['states']} states)")
    return 0


def _check_fmu_file(path: str) -> None:
    """Raise :class:`InputError` unless ``path`` is an existing FMU (a zip archive)."""
    import zipfile
    p = Path(path)
    if not p.is_file():
        raise InputError("FMU", f"file not found: {path}")
    if not zipfile.is_zipfile(p):
        hint = " (a platform file? build the FMU first: vibmodel fmu FILE -o OUT.fmu)" if p.suffix == ".toml" else ""
        raise InputError("FMU", f"{path} is not an FMU (not a zip archive){hint}")


def _cmd_simulate(args: argparse.Namespace) -> int:
    from ..loads import parse_loads_spec
    _check_fmu_file(args.fmu)
    _check_output_folder(args.output, "-o/--output")
    if args.plot:
        _check_output_folder(args.plot, "--plot")
    case = parse_loads_spec(args.loads)
    res = simulate_fmu_loads(args.fmu, case.loads, args.t_end, args.step)
    write_csv(args.output, res)
    if args.plot:
        plot_result(res, args.plot, title=f"{Path(args.fmu).name}: paper load case {case.case}")
    print(f"wrote {args.output} ({len(res)} rows)" + (f" and {args.plot}" if args.plot else ""))
    return 0


def register(sub: Any) -> None:
    """Register ``fmu`` and ``simulate``."""
    from .common import INPUTS_HELP, PLATFORM_HELP, add_command, nonnegative, positive
    p = add_command(sub, "fmu", "export the platform as a validated FMU (co-simulation + model exchange, FMI 2 or 3)",
                    "vibmodel fmu paper:i -o platform.fmu --inputs paper-points --damping 0.01", _cmd_fmu)
    p.add_argument("file", help=PLATFORM_HELP)
    p.add_argument("-o", "--output", required=True, help="the .fmu to write (its folder must exist)")
    p.add_argument("--fmi", choices=("2", "3"), default="2", help="FMI version")
    p.add_argument("--damping", type=nonnegative, default=None,
                   help="modal damping ratio ζ of every mode, dimensionless (default: undamped)")
    p.add_argument("--inputs", choices=("wrench", "paper-points"), default="wrench", help=INPUTS_HELP)
    p.add_argument("--json", action="store_true", help="print the FMU's signals as JSON on stdout")

    p = add_command(sub, "simulate", "co-simulate an FMU in fmpy under the paper's harmonic loads (eq. 29)",
                    "vibmodel fmu paper:1 -o p.fmu --inputs paper-points\n"
                    "vibmodel simulate p.fmu --loads paper:1 --t-end 2 -o p.csv --plot p.png", _cmd_simulate)
    p.add_argument("fmu", help="an FMU written by 'vibmodel fmu'")
    p.add_argument("--loads", required=True, metavar="paper:N", help="the paper's load case N = 1..7 (eq. 29)")
    p.add_argument("--t-end", type=positive, default=1.0, help="end time, s")
    p.add_argument("--step", type=positive, default=1e-3, help="communication step (fmpy's output_interval), s")
    p.add_argument("-o", "--output", required=True, help="result CSV (time in s, signals in SI units)")
    p.add_argument("--plot", help="also write a PNG of θ (rad) and δ (m)")


def step_fmu(out: Path, log: Callable[[str], None], progress: Callable[[int, int], None] | None = None) -> dict:
    """Demo stage: build the paper platform's FMUs (FMI 2 and 3), co-simulate load case 1 in fmpy,
    and compare with the exact ZOH recursion of the same state space with the same sampled inputs.
    ``progress(done, 4)`` follows the two builds and the two simulations."""
    from scipy.linalg import expm

    from ..loads import paper_case
    from ..presets.paper import paper_platform
    case = paper_case(1)
    plat = paper_platform(case.l, case.d)
    summary = {}
    for version in (2, 3):
        path, sys_ = build_platform_fmu(plat, out / f"paper_case1_fmi{version}.fmu", fmi_version=version,
                                        inputs="paper-points")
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
