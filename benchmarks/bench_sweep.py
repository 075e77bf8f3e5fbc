"""Sweep benchmarks (run on demand: ``python benchmarks/bench_sweep.py``).

On the paper platform (case iv, all elastic), diameter d1 of chain 1 swept over 0.001–0.05 m:

1. ``vibmodel.sweep`` of 20,000 values vs the floor: one batched ``numpy.linalg.eigvalsh`` of the
   same 20,000 already-reduced (whitened) 6×6 matrices (goal: ≤ 2× the floor);
2. accuracy of that sweep against ``Platform.model().modes()`` at 41 of its values (goal ≤ 1e-10);
3. the sweep on 2 threads, configurations per second (goal ≥ 10⁵/s);
4. the sweep vs the per-configuration ``modes()`` loop, configurations per second (goal ≥ 50×);
5. peak RSS of 10⁶ configurations streamed in chunks (subprocess, ``ru_maxrss``; goal < 2048 MiB).
Timings are interleaved rounds; the best round of each is compared.
"""
from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor

import numpy as np
from common import bench_line, interleaved, median

import vibmodel
import vibmodel.analysis.batched as bt
from vibmodel.analysis.sweep import apply_values_state, resolve, sweep

PATH = "chains[0].bars[*].section.circle"
D = (0.03, 0.01, 0.02)


def memory_child(n: int) -> None:
    base = vibmodel.paper_platform(0.2, D)
    t = time.perf_counter()
    sw = sweep(base, PATH, np.linspace(0.001, 0.05, n), chunk_size=16384)
    el = time.perf_counter() - t
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    print(json.dumps({"n": n, "seconds": el, "peak_rss_mib": peak / 1024,
                      "result_mib": sw.eigenpulsations.nbytes / 2**20}))


def reduced_matrices(base: vibmodel.Platform, v: np.ndarray) -> np.ndarray:
    """The whitened reduced stiffness ``K̂`` (N, 6, 6) of every configuration: the floor's input."""
    kernel = bt.compile_kernel(base)
    st = apply_values_state(bt.base_state(base), kernel, resolve(base, PATH), v)
    return np.ascontiguousarray(bt.whitened_stiffness(kernel, st)[0])


def accuracy(base: vibmodel.Platform, v: np.ndarray) -> float:
    sw = sweep(base, PATH, v)
    err = 0.0
    for i, d in enumerate(v):
        ref = vibmodel.paper_platform(0.2, (d, D[1], D[2])).model().modes().eigenpulsations
        err = max(err, float(np.max(np.abs(sw.eigenpulsations[i] / ref - 1))))
    return err


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=20_000, help="configurations of the timed sweep")
    ap.add_argument("--n-loop", type=int, default=400, help="configurations of the modes() loop")
    ap.add_argument("--n-memory", type=int, default=1_000_000)
    ap.add_argument("--rounds", type=int, default=15)
    ap.add_argument("--memory-child", type=int, default=0, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.memory_child:
        memory_child(args.memory_child)
        return
    base = vibmodel.paper_platform(0.2, D)
    v = np.linspace(0.001, 0.05, args.n)
    K = reduced_matrices(base, v)
    tm = interleaved({"sweep": lambda: sweep(base, PATH, v), "floor": lambda: np.linalg.eigvalsh(K)}, args.rounds)
    s, f = min(tm["sweep"]), min(tm["floor"])
    med = median([a / b for a, b in zip(tm["sweep"], tm["floor"], strict=True)])
    print(f"sweep of {args.n} values: {s * 1e3:.1f} ms (median {median(tm['sweep']) * 1e3:.1f}); floor (batched "
          f"eigvalsh of the same reduced 6x6 matrices) {f * 1e3:.1f} ms (median {median(tm['floor']) * 1e3:.1f}); "
          f"ratio best {s / f:.2f}, median of rounds {med:.2f}")
    print(bench_line("sweep_20k_vs_floor", s, "s", f, s / f, "sweep <= 2x batched eigvalsh floor", s / f <= 2))
    err = accuracy(base, np.linspace(0.001, 0.05, 41))
    print(bench_line("sweep_accuracy_vs_modes", err, "rel", 1e-10, err / 1e-10, "max relative error vs modes() <= 1e-10",
                     err <= 1e-10))
    with ThreadPoolExecutor(2) as ex:
        t2 = interleaved({"2 threads": lambda: sweep(base, PATH, v, executor=ex, chunk_size=8192)}, 5)
    r2 = args.n / min(t2["2 threads"])
    print(f"sweep on 2 threads (ThreadPoolExecutor(2), chunks of 8192): {r2:,.0f} configurations/s")
    print(bench_line("sweep_2threads_rate", r2, "configs/s", 1e5, r2 / 1e5, "sweep on 2 threads >= 1e5 configurations/s",
                     r2 >= 1e5))
    v_loop = np.linspace(0.001, 0.05, args.n_loop)
    tl = interleaved({"loop": lambda: sweep(base, PATH, v_loop, method="loop")}, 1, warmup=0)
    r_loop, r_sweep = args.n_loop / min(tl["loop"]), args.n / s
    print(f"modes() loop {r_loop:,.0f} configurations/s, sweep {r_sweep:,.0f}/s")
    print(bench_line("sweep_vs_modes_loop", r_sweep, "configs/s", r_loop, r_sweep / r_loop,
                     "sweep >= 50x the per-configuration modes() loop", r_sweep / r_loop >= 50))
    child = subprocess.run([sys.executable, __file__, "--memory-child", str(args.n_memory)],
                           capture_output=True, text=True, check=True)
    mem = json.loads(child.stdout.strip().splitlines()[-1])
    print(f"1e6 streamed: {mem['seconds']:.1f} s, peak RSS {mem['peak_rss_mib']:.0f} MiB "
          f"(result array {mem['result_mib']:.0f} MiB)")
    print(bench_line("sweep_1e6_peak_rss", mem["peak_rss_mib"], "MiB", 2048, mem["peak_rss_mib"] / 2048,
                     "peak RSS of 1e6 streamed configurations < 2048 MiB", mem["peak_rss_mib"] < 2048))


if __name__ == "__main__":
    main()
