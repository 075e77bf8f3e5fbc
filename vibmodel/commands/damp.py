"""``vibmodel damp FILE [--actuators joints|points] [--objective h2|min-damping] [--max-force N] -o DIR [--json]``.

Default design (``--objective h2``): robust H2 static feedback on the displacement and velocity of
the platform points ``A1 A2 A3`` (:func:`controllers.h2_design`), every closed-loop mode ≥ 10 %
damping and every resonance peak lowered by ``--peak-reduction-db`` (default 18 dB) for the shell
mass scaled by 0.5, 1 and 2 (5–20 kg for the paper's 10 kg). ``--objective min-damping``: the
decentralised collocated joint-rate feedback (:func:`controllers.design`).
"""
from __future__ import annotations

import base64
import dataclasses
import io
import json
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..io import atomic_write_bytes, atomic_write_json, atomic_write_text

#: mass factors of the robust set (shell mass × 0.5, 1, 2)
MASS_FACTORS = (0.5, 1.0, 2.0)
STRUCTURAL_DAMPING = 0.005


def load_platform(spec: str):
    """A platform file or a ``paper:`` preset; see :func:`vibmodel.commands.core.load_platform`."""
    from .core import load_platform as _load
    return _load(spec)


def scaled_mass(platform, factor: float):
    """The platform with its body's mass and inertia multiplied by ``factor``."""
    b = platform.body
    body = dataclasses.replace(b, mass=b.mass * factor, inertia=tuple(np.asarray(b.inertia, dtype=float) * factor)
                               if not np.isscalar(b.inertia) else b.inertia * factor)
    return dataclasses.replace(platform, body=body)


def _npz(**arrays) -> bytes:
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    return buf.getvalue()


def bode_png(ol, cl, peaks) -> bytes:
    """PNG of σ_max(disturbance → platform motion), open vs closed loop, resonances marked."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from controllers.verify import sigma_max
    w0 = min(r["omega"] for r in peaks)
    w1 = max(r["omega"] for r in peaks)
    om = np.unique(np.concatenate([np.logspace(np.log10(w0 / 3), np.log10(3 * w1), 1500)] +
                                  [np.linspace(0.97 * r["omega"], 1.03 * r["omega"], 61) for r in peaks]))
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.loglog(om, sigma_max(ol, om), label="open loop")
    ax.loglog(om, sigma_max(cl, om), label="closed loop")
    for r in peaks:
        ax.axvline(r["omega"], color="0.8", lw=0.6, zorder=0)
    ax.set_xlabel("ω (1/s)")
    ax.set_ylabel("σ_max, platform point motion per N (m/N)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    buf = io.BytesIO()
    fig.tight_layout()
    fig.savefig(buf, format="png", dpi=110)
    plt.close(fig)
    return buf.getvalue()


def run_damp(platform, out: Path, actuators="joints", objective="h2", max_force=None,
             structural_damping=STRUCTURAL_DAMPING, peak_reduction_db=18.0, min_damping=0.10) -> dict:
    """Design, verify and write the outputs; returns the JSON summary."""
    import control
    from controllers import closed_loop, design, h2_design, paper_performance_points, plant
    from controllers.verify import best_achievable_reduction, damping_table, peak_reductions
    out = Path(out)
    if actuators not in ("joints", "points"):
        raise InputError("actuators", f"must be 'joints' or 'points', got {actuators!r}")
    if objective not in ("h2", "min-damping"):
        raise InputError("objective", f"must be 'h2' or 'min-damping', got {objective!r}")
    model = platform.model()
    pts = paper_performance_points(2 * float(platform.chains[0].joints[0].at[0]) if platform.chains else 0.2)
    kw = dict(actuators=actuators, performance=("points",), points=pts, damping=structural_damping)
    if objective == "h2":
        kw["sensors"] = ("platform_point", "platform_point_rate")
        plants = [plant(scaled_mass(platform, f).model() if f != 1.0 else model, **kw) for f in MASS_FACTORS]
        p = plants[MASS_FACTORS.index(1.0)]
        robust = [q for q, f in zip(plants, MASS_FACTORS) if f != 1.0]
        d = h2_design(p, robust=robust, min_damping=min_damping, max_force=max_force,
                      peak_reduction_db=peak_reduction_db)
    else:
        kw["sensors"] = ("joint_rate",) if actuators == "joints" else ("point_rate",)
        plants = [plant(scaled_mass(platform, f).model() if f != 1.0 else model, **kw) for f in MASS_FACTORS]
        p = plants[MASS_FACTORS.index(1.0)]
        robust = [q for q, f in zip(plants, MASS_FACTORS) if f != 1.0]
        d = design(p, "decentralised", "min-damping", max_force=max_force, robust=robust)
    cl = closed_loop(p, d.controller)
    ol = p.sys[list(p.performance), list(p.disturbances)]
    clz = cl[list(p.performance), list(p.disturbances)]
    omegas = model.modes().eigenpulsations
    peaks = peak_reductions(ol, clz, omegas)
    bound = best_achievable_reduction(p, omegas)
    table = damping_table(cl)
    robust_rows = []
    for q, f in zip(plants, MASS_FACTORS):
        c = closed_loop(q, d.controller)
        pr = peak_reductions(q.sys[list(q.performance), list(q.disturbances)], c[list(q.performance), list(q.disturbances)],
                             q.model.modes().eigenpulsations)
        wn, z, poles = control.damp(c, doprint=False)
        robust_rows.append(dict(mass=float(platform.body.mass * f), min_damping_ratio=float(np.min(z)),
                                max_real_pole=float(np.max(np.real(poles))),
                                min_peak_reduction_db=float(min(r["reduction_db"] for r in pr))))
    K = d.controller
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_bytes(out / "controller.npz", _npz(A=np.asarray(K.A).reshape(K.nstates, K.nstates),
                                                    B=np.asarray(K.B).reshape(K.nstates, K.ninputs),
                                                    C=np.asarray(K.C).reshape(K.noutputs, K.nstates),
                                                    D=np.asarray(K.D), inputs=np.array(K.input_labels),
                                                    outputs=np.array(K.output_labels)))
    atomic_write_bytes(out / "closed_loop.npz", _npz(A=np.asarray(cl.A), B=np.asarray(cl.B), C=np.asarray(cl.C),
                                                     D=np.asarray(cl.D), inputs=np.array(cl.input_labels),
                                                     outputs=np.array(cl.output_labels),
                                                     states=np.array(cl.state_labels)))
    import fmu
    fmu.export(K, out / "controller.fmu", fmi_version=2, model_name="controller",
               description=f"vibmodel active damping controller ({d.structure}, {d.objective})")
    png = base64.b64encode(bode_png(ol, clz, peaks)).decode("ascii")
    rows = "".join(f"<tr><td>{r['wn']:.2f}</td><td>{r['zeta']:.4f}</td></tr>" for r in table)
    prow = "".join(f"<tr><td>{r['omega']:.2f}</td><td>{r['reduction_db']:.1f}</td><td>{b['bound_db']:.1f}</td></tr>"
                   for r, b in zip(peaks, bound))
    rrow = "".join(f"<tr><td>{r['mass']:.2f}</td><td>{r['min_damping_ratio']:.4f}</td>"
                   f"<td>{r['min_peak_reduction_db']:.1f}</td></tr>" for r in robust_rows)
    html = ("<!DOCTYPE html><html><head><meta charset='utf-8'><title>vibmodel damp</title></head><body>"
            f"<section id='damp'><h2>Active damping ({d.structure}, {d.objective}, actuators: {actuators})</h2>"
            f"<p>Smallest closed-loop damping ratio {d.min_damping_ratio:.4f} (robust set); IPOPT {d.iterations} "
            f"iterations, design {d.solve_time:.2f} s, status {d.status}. Open-loop reference: "
            f"{100 * structural_damping:g} % modal structural damping.</p>"
            f"<img alt='open- vs closed-loop Bode' src='data:image/png;base64,{png}'/>"
            f"<h3>Closed-loop poles (nominal)</h3><table><tr><th>ω_n (1/s)</th><th>ζ</th></tr>{rows}</table>"
            "<h3>Resonance peaks of σ_max(F → A-point motion)</h3><table><tr><th>resonance (1/s)</th>"
            f"<th>reduction (dB)</th><th>bound, any controller (dB)</th></tr>{prow}</table>"
            "<h3>Robust set</h3><table><tr><th>shell mass (kg)</th><th>min ζ</th><th>min peak reduction (dB)</th>"
            f"</tr>{rrow}</table></section></body></html>\n")
    atomic_write_text(out / "damp_report.html", html)
    summary = dict(min_damping_ratio=d.min_damping_ratio,
                   closed_loop_poles=[r["pole"] for r in table],
                   peak_reduction_db=[r["reduction_db"] for r in peaks],
                   peak_reduction_bound_db=[b["bound_db"] for b in bound],
                   resonances=[r["omega"] for r in peaks],
                   robust=robust_rows, structure=d.structure, objective=d.objective,
                   iterations=d.iterations, design_time_s=d.solve_time, status=d.status,
                   peak_force=list(d.peak_force), controller_fmu="controller.fmu",
                   structural_damping=structural_damping)
    atomic_write_json(out / "damp.json", summary)
    return summary


def register(sub) -> None:
    p = sub.add_parser("damp", help="design an active-damping controller (CasADi) and verify it")
    p.add_argument("file", help="platform file, or paper:<case>[:published][:rigid<k>] (case i-iv or 1-7)")
    p.add_argument("--actuators", choices=("joints", "points"), default="joints")
    p.add_argument("--objective", choices=("h2", "min-damping"), default="h2")
    p.add_argument("--max-force", type=float, default=None, help="actuator force limit, N")
    p.add_argument("--peak-reduction-db", type=float, default=18.0,
                   help="required reduction of every resonance peak (h2 design), dB")
    p.add_argument("--structural-damping", type=float, default=STRUCTURAL_DAMPING,
                   help="modal structural damping ratio of the plant (open-loop reference), default 0.005")
    p.add_argument("-o", "--output", required=True, help="output folder")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=_cmd)


def _cmd(args) -> int:
    out = Path(args.output)
    if not (0 <= args.structural_damping < 1):
        raise InputError("--structural-damping", f"must be in [0, 1), got {args.structural_damping}")
    s = run_damp(load_platform(args.file), out, args.actuators, args.objective, args.max_force,
                 structural_damping=args.structural_damping, peak_reduction_db=args.peak_reduction_db)
    print(json.dumps(s, indent=2) if args.json else
          f"min damping ratio {s['min_damping_ratio']:.4f}, smallest peak reduction "
          f"{min(s['peak_reduction_db']):.1f} dB; wrote {out}")
    return 0


def step_damping(out: Path, log) -> dict:
    """Demo stage: case (iv), robust H2 design on the B_i joints; outputs in ``out/damping``."""
    from ..presets.paper import paper_platform
    s = run_damp(paper_platform(0.2, (0.03, 0.01, 0.02)), Path(out) / "damping")
    log(f"damping: case (iv) min closed-loop damping {s['min_damping_ratio']:.4f}, "
        f"smallest peak reduction {min(s['peak_reduction_db']):.1f} dB")
    return dict(min_damping_ratio=s["min_damping_ratio"], min_peak_reduction_db=min(s["peak_reduction_db"]),
                design_time_s=s["design_time_s"], folder="damping")
