"""Shared helpers of the benchmark scripts: interleaved timing rounds and the BENCH line format.

Every script prints one line per goal::

    BENCH name=<id> value=<float> unit=<unit> baseline=<float> ratio=<float> goal="<text>" pass=<yes|no>

``benchmarks/run_all.py`` collects them into docs/benchmarks.md.
"""
from __future__ import annotations

import statistics
import time
from collections.abc import Callable


def interleaved(fns: dict[str, Callable[[], object]], rounds: int, warmup: int = 1,
                number: dict[str, int] | None = None) -> dict[str, list[float]]:
    """Wall time (s) per call of every function, rounds interleaved so that a change of machine load
    hits a measurement and its baseline alike. Each round times ``number[name]`` back-to-back calls
    (default 1) and records their mean, so that short calls are timed warm, like long ones."""
    reps = {k: (number or {}).get(k, 1) for k in fns}
    for _ in range(warmup):
        for fn in fns.values():
            fn()
    times: dict[str, list[float]] = {k: [] for k in fns}
    for _ in range(rounds):
        for name, fn in fns.items():
            k = reps[name]
            t0 = time.perf_counter()
            for _ in range(k):
                fn()
            times[name].append((time.perf_counter() - t0) / k)
    return times


def median(xs: list[float]) -> float:
    """Median of a list of floats."""
    return float(statistics.median(xs))


def bench_line(name: str, value: float, unit: str, baseline: float, ratio: float, goal: str, ok: bool) -> str:
    """One BENCH line (the format parsed by run_all.py)."""
    return (f"BENCH name={name} value={value:.6g} unit={unit} baseline={baseline:.6g} ratio={ratio:.6g} "
            f'goal="{goal}" pass={"yes" if ok else "no"}')
