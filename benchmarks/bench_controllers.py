"""Damping-design speed and quality on case (iv) (issue 14 item 4).

Run: ``python benchmarks/bench_controllers.py [--rounds N] [--all]``. Prints ``BENCH`` lines:

* ``damp_default_design`` — median wall time (s) of the default ``vibmodel damp paper:iv`` design
  (robust H2 static feedback, 5/10/20 kg, ζ ≥ 10 %, peaks 18 dB), the plants built beforehand;
  baseline: ``control.lqr`` of the nominal plant (the unconstrained optimum of the same cost),
  timed in the same run; goal ≤ 5 s with an IPOPT success status in every round;
* ``damp_zeta_min_worst`` — the smallest closed-loop damping ratio over 5/10/20 kg (``control.damp``),
  baseline the figure of the pre-rewrite design pinned in ``tests/reference/damping_468e1cf.json``;
  goal ≥ 0.10 and not below the baseline;
* ``damp_ipopt_iterations`` — IPOPT iterations of the default design, baseline the pinned design's.

* ``iff_hexapod_design`` — median wall time (s) of an IFF design (``controllers.design_struts``: plant,
  robust set 0.5/1/2, gain search, root locus) of the ``hexapod-config`` hexapod with sprung
  actuators (``k_a = 1e7`` N/m), the model built beforehand; baseline: the closed-loop eigenvalue
  computations the design needs (its ``evaluations`` plus its root-locus gains, each a
  ``numpy.linalg.eigvals`` of the closed-loop matrix), timed in the same run; goal ≤ 2 s and ≤ 3×.

``--all`` also prints the table of every structure × objective of ``controllers.design``.
``--iff`` runs the IFF benchmark alone.
"""
from __future__ import annotations

import argparse
import json
import statistics
import time
from pathlib import Path
from typing import Any

import control
import numpy as np

from controllers import closed_loop, design, h2_design, lqr_gain, plant
from controllers.closedloop import split
from controllers.h2 import platform_measurements
from controllers.verify import peak_reductions
from vibmodel import paper_platform
from vibmodel.presets.paper import eq29_loads, paper_output_points, paper_point_loads

CASE_IV = dict(l=0.2, d=(0.03, 0.01, 0.02))
MASSES = (5.0, 10.0, 20.0)
LOADS = eq29_loads(0.2)
PINNED = Path(__file__).resolve().parents[1] / "tests" / "reference" / "damping_468e1cf.json"


def mk(sensors: tuple, m: float = 10.0) -> Any:
    return plant(paper_platform(**CASE_IV, m=m).model(), sensors=sensors, performance=("points",),
                 points=paper_output_points(0.2), disturbances=paper_point_loads(0.2), damping=0.005)


def bench(name: str, value: float, unit: str, baseline: float, goal: str, ok: bool) -> None:
    print(f'BENCH name={name} value={value:.6g} unit={unit} baseline={baseline:.6g} ratio={value / baseline:.6g} '
          f'goal="{goal}" pass={"yes" if ok else "no"}', flush=True)


def default_design(pp: dict) -> Any:
    return h2_design(pp[10.0], robust=[pp[5.0], pp[20.0]], min_damping=0.10, peak_reduction_db=18.0, loads=LOADS)


def main_benchmarks(rounds: int) -> Any:
    pp = {m: mk(("platform_point", "platform_point_rate"), m) for m in MASSES}
    P = split(pp[10.0], platform_measurements(pp[10.0]))
    times, lqr_times, designs = [], [], []
    for _ in range(rounds):          # interleaved: the baseline sees the same machine load
        t0 = time.perf_counter()
        lqr_gain(P, 1e-8)
        lqr_times.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        designs.append(default_design(pp))
        times.append(time.perf_counter() - t0)
    d = designs[-1]
    same = all(np.array_equal(np.asarray(x.controller.D), np.asarray(d.controller.D)) for x in designs)
    ok = all(x.success for x in designs) and same
    t_med = statistics.median(times)
    print(f"# design times (s): {', '.join(f'{t:.2f}' for t in times)}; min {min(times):.2f}; statuses "
          f"{sorted({x.status for x in designs})}; identical gains in every round: {same}")
    bench("damp_default_design", t_med, "s", statistics.median(lqr_times),
          "<= 5 s, IPOPT success every round (baseline: control.lqr of the nominal plant)", t_med <= 5.0 and ok)
    ref = json.loads(PINNED.read_text())
    zs = {m: float(np.min(control.damp(closed_loop(p, d.controller), doprint=False)[1])) for m, p in pp.items()}
    print("# zeta_min by mass: " + ", ".join(f"{m:g} kg {z:.4f}" for m, z in zs.items()) + "; pinned 468e1cf: "
          + ", ".join(f"{m} kg {z:.4f}" for m, z in ref["min_damping_ratio_by_mass"].items()))
    z_ref = min(ref["min_damping_ratio_by_mass"].values())
    bench("damp_zeta_min_worst", min(zs.values()), "1", z_ref, ">= 0.10 at 5/10/20 kg and >= the 468e1cf design",
          min(zs.values()) >= max(0.10, z_ref))
    bench("damp_ipopt_iterations", d.iterations, "count", ref["iterations"],
          "fewer than the 468e1cf design (which stopped at its iteration limit)", d.iterations < ref["iterations"])
    return pp, d


def min_peak(p: Any, K: Any) -> float:
    ol = p.sys[list(p.performance), list(p.disturbances)]
    cl = closed_loop(p, K)[list(p.performance), list(p.disturbances)]
    return min(r["reduction_db"] for r in peak_reductions(ol, cl, p.model.modes().eigenpulsations))


def structure_table() -> None:
    jr = {m: mk(("joint_rate",), m) for m in MASSES}
    runs = [
        ("decentralised, min-damping", lambda: design(jr[10.0], "decentralised", "min-damping")),
        ("decentralised, min-damping, robust 5-20 kg",
         lambda: design(jr[10.0], "decentralised", "min-damping", robust=[jr[5.0], jr[20.0]])),
        ("decentralised, h2 (zeta >= 0.5 %)", lambda: design(jr[10.0], "decentralised", "h2", min_damping=0.005)),
        ("static 3x3, min-damping", lambda: design(jr[10.0], "static", "min-damping")),
        ("static 3x3, h2 (zeta >= 0.5 %)", lambda: design(jr[10.0], "static", "h2", min_damping=0.005)),
        ("dynamic order 3, min-damping", lambda: design(jr[10.0], "dynamic", "min-damping", order=3)),
        ("dynamic order 3, h2 (zeta >= 0.5 %)", lambda: design(jr[10.0], "dynamic", "h2", order=3, min_damping=0.005)),
    ]
    print(f"# {'design (joint rates)':46s} {'time s':>7s} {'iter':>5s} {'min zeta':>9s} {'H2':>10s} {'peak dB':>8s}  status")
    for name, fn in runs:
        t0 = time.perf_counter()
        d = fn()
        dt = time.perf_counter() - t0
        print(f"# {name:46s} {dt:7.2f} {d.iterations:5d} {d.min_damping_ratio:9.4f} {d.h2[0]:10.4e} "
              f"{min_peak(jr[10.0], d.controller):8.1f}  {d.status}", flush=True)


def iff_benchmark(rounds: int) -> Any:
    """``iff_hexapod_design`` (module docstring); also prints the model time and the design's figures."""
    from controllers import design_struts, strut_plant
    from controllers.root_locus import closed_loop_matrix, controller_matrices
    from vibmodel.commands.core import hexapod_defaults
    from vibmodel.presets.hexapod import hexapod_platform
    t0 = time.perf_counter()
    model = hexapod_platform(**{**hexapod_defaults(), "actuator_stiffness": 1e7}).model()
    t_model = time.perf_counter() - t0
    times, base = [], []
    for _ in range(rounds):          # interleaved: the baseline sees the same machine load
        t0 = time.perf_counter()
        d = design_struts(strut_plant(model), "iff")
        times.append(time.perf_counter() - t0)
        P = strut_plant(model)
        A = closed_loop_matrix(P, "iff", controller_matrices(P, "iff", d.gain))
        n = d.evaluations + len(d.root_locus.gains)
        t0 = time.perf_counter()
        for _ in range(n):
            np.linalg.eigvals(A)
        base.append(time.perf_counter() - t0)
    t_med, b_med = statistics.median(times), statistics.median(base)
    print(f"# IFF hexapod: model {t_model:.3f} s (not in the design time); designs (s) "
          f"{', '.join(f'{t:.3f}' for t in times)}; {d.evaluations} + {len(d.root_locus.gains)} closed-loop eigvals; "
          f"gain {d.gain:.6g} 1/s, worst-case zeta {d.worst_case_min_damping_ratio:.4f}, "
          f"{len(d.zero_frequency_poles)} zero-frequency poles")
    bench("iff_hexapod_design", t_med, "s", b_med, "<= 2 s and <= 3x its closed-loop eigenvalue computations",
          t_med <= 2.0 and t_med <= 3.0 * b_med)
    return d


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=5, help="rounds of the default design (default: 5)")
    ap.add_argument("--all", action="store_true", help="also time every structure x objective")
    ap.add_argument("--iff", action="store_true", help="run the IFF benchmark only")
    args = ap.parse_args()
    if args.iff:
        iff_benchmark(args.rounds)
        return
    main_benchmarks(args.rounds)
    iff_benchmark(args.rounds)
    if args.all:
        structure_table()


if __name__ == "__main__":
    main()
