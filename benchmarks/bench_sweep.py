"""Benchmark of the batched sweep kernel (issue 6). Run on demand: ``python benchmarks/bench_sweep.py``.

Measures, in one run on the paper platform (case iv, all elastic), diameter d1 swept:
1. the per-configuration loop over ``Platform.model().modes()`` (baseline);
2. the batched kernel, one thread, solver "svd" (default) and "eigh";
3. the batched kernel on 2 threads (``ThreadPoolExecutor(2)``);
4. peak memory of 10⁶ configurations streamed in chunks (subprocess, ``ru_maxrss``).
Prints configurations/s and the ratios against the baseline.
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

import vibmodel
from vibmodel.analysis.sweep import sweep

PATH = "chains[0].bars[*].section.circle"


def rate(fn, n, repeat=3):
    best = np.inf
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t)
    return n / best


def memory_child(n: int) -> None:
    base = vibmodel.paper_platform(0.2, (0.03, 0.01, 0.02))
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    t = time.perf_counter()
    sw = sweep(base, PATH, np.linspace(0.001, 0.05, n), chunk_size=16384)
    el = time.perf_counter() - t
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    print(json.dumps({"n": n, "seconds": el, "peak_rss_mib": peak / 1024, "rss_before_mib": before / 1024,
                      "result_mib": sw.eigenpulsations.nbytes / 2**20}))


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=200_000, help="configurations for the batched rate")
    ap.add_argument("--n-loop", type=int, default=400, help="configurations for the modes() loop")
    ap.add_argument("--n-memory", type=int, default=1_000_000)
    ap.add_argument("--memory-child", type=int, default=0, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.memory_child:
        memory_child(args.memory_child)
        return {}
    base = vibmodel.paper_platform(0.2, (0.03, 0.01, 0.02))
    v_loop = np.linspace(0.001, 0.05, args.n_loop)
    v = np.linspace(0.001, 0.05, args.n)
    r_loop = rate(lambda: sweep(base, PATH, v_loop, method="loop"), args.n_loop, repeat=1)
    r1 = rate(lambda: sweep(base, PATH, v), args.n)
    import vibmodel.analysis.batched as bt
    kernel, st = bt.compile_kernel(base), None
    from vibmodel.analysis.sweep import apply_values_state, resolve
    st = apply_values_state(bt.base_state(base), kernel, resolve(base, PATH), v)
    r_eigh = rate(lambda: bt.eigenpulsations(kernel, st, solver="eigh"), args.n)
    with ThreadPoolExecutor(2) as ex:
        r2 = rate(lambda: sweep(base, PATH, v, executor=ex, chunk_size=8192), args.n)
    child = subprocess.run([sys.executable, __file__, "--memory-child", str(args.n_memory)],
                           capture_output=True, text=True, check=True)
    mem = json.loads(child.stdout.strip().splitlines()[-1])
    out = {"loop_modes_per_s": r_loop, "batched_1thread_per_s": r1, "batched_eigh_1thread_per_s": r_eigh,
           "batched_2threads_per_s": r2, "speedup_1thread": r1 / r_loop, "speedup_2threads": r2 / r_loop,
           "memory": mem}
    print(f"per-configuration modes() loop : {r_loop:12,.0f} configurations/s (baseline)")
    print(f"batched, 1 thread, svd         : {r1:12,.0f} configurations/s  ({r1 / r_loop:,.0f}x)")
    print(f"batched, 1 thread, eigh        : {r_eigh:12,.0f} configurations/s  ({r_eigh / r_loop:,.0f}x, kernel only)")
    print(f"batched, 2 threads, svd        : {r2:12,.0f} configurations/s  ({r2 / r_loop:,.0f}x)   goal >= 1e5/s, >= 50x")
    print(f"1e6 streamed: {mem['seconds']:.1f} s, peak RSS {mem['peak_rss_mib']:.0f} MiB (goal < 2048 MiB; "
          f"result array {mem['result_mib']:.0f} MiB)")
    return out


if __name__ == "__main__":
    main()
