"""Design time and IPOPT iterations of every controller design on case (iv) (issue 5).

Run: ``python benchmarks/bench_controllers.py``. Prints one table: design, wall time (s), IPOPT
iterations and status, smallest closed-loop damping ratio, smallest resonance-peak reduction (dB);
time ratios are against the decentralised min-damping design measured in the same run. Then the
seven paper load cases (peak / RMS reduction, actuator force peaks) for the default design.
"""
from __future__ import annotations

import time

import numpy as np

from controllers import closed_loop, design, h2_design, paper_performance_points, plant
from controllers.verify import peak_reductions, time_responses
from vibmodel import paper_platform

CASE_IV = dict(l=0.2, d=(0.03, 0.01, 0.02))
PTS = paper_performance_points(0.2)


def mk(sensors, m=10.0):
    return plant(paper_platform(**CASE_IV, m=m).model(), sensors=sensors, performance=("points",),
                 points=PTS, damping=0.005)


def min_peak(p, K):
    ol = p.sys[list(p.performance), list(p.disturbances)]
    cl = closed_loop(p, K)[list(p.performance), list(p.disturbances)]
    return min(r["reduction_db"] for r in peak_reductions(ol, cl, p.model.modes().eigenpulsations))


def main():
    jr = {m: mk(("joint_rate",), m) for m in (5.0, 10.0, 20.0)}
    pp = {m: mk(("platform_point", "platform_point_rate"), m) for m in (5.0, 10.0, 20.0)}
    runs = [
        ("decentralised, min-damping (joint rate)", lambda: design(jr[10.0], "decentralised", "min-damping"), jr[10.0]),
        ("decentralised, min-damping, robust 5-20 kg",
         lambda: design(jr[10.0], "decentralised", "min-damping", robust=[jr[5.0], jr[20.0]]), jr[10.0]),
        ("decentralised, h2 (zeta >= 0.5 %)", lambda: design(jr[10.0], "decentralised", "h2", min_damping=0.005), jr[10.0]),
        ("decentralised, h2 (zeta >= 0.5 %), gains <= 1e2 H/w_ref",
         lambda: design(jr[10.0], "decentralised", "h2", min_damping=0.005, gain_bounds=(1e-3, 1e2)), jr[10.0]),
        ("static 3x3 on joint rates, min-damping", lambda: design(jr[10.0], "static", "min-damping"), jr[10.0]),
        ("static 3x3 on joint rates, h2 (zeta >= 0.5 %)",
         lambda: design(jr[10.0], "static", "h2", min_damping=0.005), jr[10.0]),
        ("dynamic order 3, min-damping (starts: static + decentralised)",
         lambda: design(jr[10.0], "dynamic", "min-damping", order=3), jr[10.0]),
        ("dynamic order 3, h2 (zeta >= 0.5 %)",
         lambda: design(jr[10.0], "dynamic", "h2", order=3, min_damping=0.005), jr[10.0]),
        ("H2 static on A-points, nominal, zeta >= 10 %", lambda: h2_design(pp[10.0], min_damping=0.10), pp[10.0]),
        ("H2 static on A-points, robust, zeta >= 10 %, peaks 18 dB (default)",
         lambda: h2_design(pp[10.0], robust=[pp[5.0], pp[20.0]], min_damping=0.10, peak_reduction_db=18.0), pp[10.0]),
    ]
    rows, base, default = [], None, None
    for name, fn, p in runs:
        t0 = time.perf_counter()
        try:
            d = fn()
        except Exception as exc:  # noqa: BLE001 - a benchmark reports and goes on
            rows.append((name, time.perf_counter() - t0, None, f"failed: {exc}", None, None, None))
            continue
        dt = time.perf_counter() - t0
        base = base or dt
        rows.append((name, dt, d.iterations, d.status, d.min_damping_ratio, min_peak(p, d.controller), d.h2[0]))
        default = d
    print(f"{'design':70s} {'time s':>7s} {'ratio':>6s} {'iter':>5s} {'min zeta':>9s} {'H2':>10s} {'min peak dB':>11s}  status")
    for name, dt, it, st, z, pk, h in rows:
        its = "-" if it is None else str(it)
        zs = "-" if z is None else f"{z:.4f}"
        pks = "-" if pk is None else f"{pk:.1f}"
        hs = "-" if h is None else f"{h:.4e}"
        print(f"{name:70s} {dt:7.2f} {dt / base:6.2f} {its:>5s} {zs:>9s} {hs:>10s} {pks:>11s}  {st}")
    print("\nseven paper load cases, default design (0.5 s from rest, A-point motion):")
    print(f"{'case':>4s} {'peak red. dB':>12s} {'RMS red. dB':>11s}  force peaks (N)")
    for r in time_responses(pp[10.0], pp[10.0], default.controller, t_end=0.5, dt=2e-4):
        print(f"{r['case']:4d} {r['peak_reduction_db']:12.1f} {r['rms_reduction_db']:11.1f}  "
              + " ".join(f"{f:.2f}" for f in r["force_peak"]))


if __name__ == "__main__":
    main()
