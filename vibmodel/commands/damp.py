"""``vibmodel damp FILE [--actuators joints|points] [--objective min-damping|h2] [--max-force N] -o DIR [--json]``."""
from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..io import atomic_write_bytes, atomic_write_json, atomic_write_text


def load_platform(spec: str):
    """A platform from a TOML file or a ``paper:iv`` pseudo-file (consistent reading)."""
    if spec.startswith("paper:"):
        from ..presets.paper import PUBLISHED, paper_platform
        case = spec.split(":", 1)[1]
        if case not in PUBLISHED:
            raise InputError("FILE", f"unknown paper case {case!r}; expected one of {list(PUBLISHED)}")
        return paper_platform(PUBLISHED[case]["l"], PUBLISHED[case]["d"])
    from .. import config
    return config.load(spec)


def run_damp(platform, out: Path, actuators="joints", objective="min-damping", max_force=None,
             structural_damping=0.005) -> dict:
    """Design, verify and write the outputs; returns the JSON summary."""
    import io

    import control
    from controllers import closed_loop, design, paper_performance_points, plant
    from controllers.verify import damping_table, peak_reductions
    model = platform.model()
    l = 2 * float(platform.chains[0].joints[0].at[0]) if platform.chains else 0.2
    sensors = ("joint_rate",) if actuators == "joints" else ("point_rate",)
    p = plant(model, actuators=actuators, sensors=sensors, damping=structural_damping)
    d = design(p, "decentralised", objective, max_force=max_force, min_damping=0.005)
    cl = closed_loop(p, d.controller)
    ol = p.sys[list(p.performance), list(p.disturbances)]
    clz = cl[list(p.performance), list(p.disturbances)]
    peaks = peak_reductions(ol, clz, model.modes().eigenpulsations)
    table = damping_table(cl)
    K = d.controller
    buf = io.BytesIO()
    np.savez(buf, A=np.asarray(K.A), B=np.asarray(K.B), C=np.asarray(K.C), D=np.asarray(K.D),
             inputs=np.array(K.input_labels), outputs=np.array(K.output_labels))
    atomic_write_bytes(out / "controller.npz", buf.getvalue())
    buf = io.BytesIO()
    np.savez(buf, A=np.asarray(cl.A), B=np.asarray(cl.B), C=np.asarray(cl.C), D=np.asarray(cl.D),
             inputs=np.array(cl.input_labels), outputs=np.array(cl.output_labels), states=np.array(cl.state_labels))
    atomic_write_bytes(out / "closed_loop.npz", buf.getvalue())
    fmu_file = None
    try:
        import fmu
        if K.nstates:
            fmu.export(K, out / "controller.fmu", model_name="controller")
            fmu_file = "controller.fmu"
    except (ImportError, AttributeError):
        fmu_file = None
    rows = "".join(f"<tr><td>{r['wn']:.2f}</td><td>{r['zeta']:.4f}</td></tr>" for r in table)
    prow = "".join(f"<tr><td>{r['omega']:.2f}</td><td>{r['reduction_db']:.1f}</td></tr>" for r in peaks)
    html = (f"<section id='damp'><h2>Active damping ({d.structure}, {d.objective})</h2>"
            f"<p>smallest closed-loop damping ratio {d.min_damping_ratio:.4f}; IPOPT {d.iterations} iterations, "
            f"{d.solve_time:.2f} s</p><table><tr><th>ω (1/s)</th><th>ζ</th></tr>{rows}</table>"
            f"<table><tr><th>resonance (1/s)</th><th>peak reduction (dB)</th></tr>{prow}</table></section>\n")
    atomic_write_text(out / "damp_report.html", html)
    summary = dict(min_damping_ratio=d.min_damping_ratio,
                   closed_loop_poles=[r["pole"] for r in table],
                   peak_reduction_db=[r["reduction_db"] for r in peaks],
                   gains=d.gains, iterations=d.iterations, design_time_s=d.solve_time, status=d.status,
                   peak_force=list(d.peak_force), controller_fmu=fmu_file, structural_damping=structural_damping)
    atomic_write_json(out / "damp.json", summary)
    return summary


def register(sub) -> None:
    p = sub.add_parser("damp", help="design an active-damping controller (CasADi) and verify it")
    p.add_argument("file", help="platform TOML file, or paper:i … paper:iv")
    p.add_argument("--actuators", choices=("joints", "points"), default="joints")
    p.add_argument("--objective", choices=("min-damping", "h2"), default="min-damping")
    p.add_argument("--max-force", type=float, default=None, help="actuator force limit, N")
    p.add_argument("-o", "--output", required=True, help="output folder")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=_cmd)


def _cmd(args) -> int:
    out = Path(args.output)
    s = run_damp(load_platform(args.file), out, args.actuators, args.objective, args.max_force)
    print(json.dumps(s, indent=2) if args.json else f"min damping ratio {s['min_damping_ratio']:.4f}; wrote {out}")
    return 0


def step_damping(out: Path, log) -> dict:
    """Demo stage: case (iv) decentralised joint damping; outputs in ``out/damping``."""
    from ..presets.paper import paper_platform
    s = run_damp(paper_platform(0.2, (0.03, 0.01, 0.02)), Path(out) / "damping")
    log(f"damping: case (iv) min closed-loop damping {s['min_damping_ratio']:.4f}")
    return dict(min_damping_ratio=s["min_damping_ratio"], design_time_s=s["design_time_s"], folder="damping")
