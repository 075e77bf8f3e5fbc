"""``vibmodel fmu`` (platform → validated FMU) and ``vibmodel simulate`` (FMU under the paper's loads, in fmpy)."""
from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..exporting import build_platform_fmu, simulate_fmu_loads
from ..presets.paper import paper_case, paper_platform, parse_loads_spec, platform_point_loads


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


def _cmd_fmu(args) -> int:
    from .core import load_platform
    damping = None
    if args.damping is not None:
        if not np.isfinite(args.damping) or args.damping < 0:
            raise InputError("--damping", f"must be >= 0, got {args.damping}")
        damping = args.damping
    platform = load_platform(args.file)
    inputs = platform_point_loads(platform) if args.inputs == "paper-points" else args.inputs
    path, sys_ = build_platform_fmu(platform, args.output, fmi_version=int(args.fmi), damping=damping, inputs=inputs)
    info = {"fmu": str(path), "fmi_version": int(args.fmi), "inputs": list(sys_.input_labels),
            "outputs": list(sys_.output_labels), "states": len(sys_.state_labels)}
    print(json.dumps(info, indent=2) if args.json else f"wrote {path} (FMI {args.fmi}, {info['states']} states)")
    return 0


def _cmd_simulate(args) -> int:
    if not Path(args.fmu).is_file():
        raise InputError("FMU", f"file not found: {args.fmu}")
    case = parse_loads_spec(args.loads)
    res = simulate_fmu_loads(args.fmu, case.loads, args.t_end, args.step)
    write_csv(args.output, res)
    if args.plot:
        plot_result(res, args.plot, title=f"{Path(args.fmu).name}: paper load case {case.case}")
    print(f"wrote {args.output} ({len(res)} rows)")
    return 0


def register(sub) -> None:
    p = sub.add_parser("fmu", help="export the platform as a validated FMU (co-simulation + model exchange)")
    p.add_argument("file", help="platform file (or paper:<case>[:published][:rigid<k>])")
    p.add_argument("-o", "--output", required=True, help="output .fmu")
    p.add_argument("--fmi", choices=("2", "3"), default="2")
    p.add_argument("--damping", type=float, default=None, help="modal damping ratio ζ for every mode")
    p.add_argument("--inputs", choices=("wrench", "paper-points"), default="wrench")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=_cmd_fmu)

    p = sub.add_parser("simulate", help="co-simulate an FMU in fmpy under the paper's harmonic loads")
    p.add_argument("fmu")
    p.add_argument("--loads", required=True, help="paper:N (N = 1..7)")
    p.add_argument("--t-end", type=float, default=1.0, help="s")
    p.add_argument("--step", type=float, default=1e-3, help="communication step, s (fmpy's output_interval)")
    p.add_argument("-o", "--output", required=True, help="result CSV")
    p.add_argument("--plot", help="PNG of θ and δ")
    p.set_defaults(func=_cmd_simulate)


def step_fmu(out: Path, log) -> dict:
    """Demo stage: build the paper platform's FMUs (FMI 2 and 3), co-simulate load case 1 in fmpy,
    and compare with the exact ZOH recursion of the same state space with the same sampled inputs."""
    from scipy.linalg import expm
    case = paper_case(1)
    plat = paper_platform(case.l, case.d)
    summary = {}
    for version in (2, 3):
        path, sys_ = build_platform_fmu(plat, out / f"paper_case1_fmi{version}.fmu", fmi_version=version,
                                        inputs=platform_point_loads(plat))
        h = 1e-3
        res = simulate_fmu_loads(path, case.loads, 1.0, h)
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
