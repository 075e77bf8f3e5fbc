"""Benchmark: load + assemble + modes of the paper platform (issue 2 goal: median < 1 ms in-process).

Baselines measured in the same run: the independent frame-FE reference (tests/reference/frame_fe.py)
on the same platform file, and a bare ``scipy.linalg.eigh`` of the already-assembled 6×6 matrices
(the floor: what a solve alone costs).

Run: python benchmarks/bench_core.py
"""
import os
import statistics
import sys
import time

import numpy as np
import scipy.linalg as sla

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "tests"))

import vibmodel  # noqa: E402
from vibmodel import config  # noqa: E402


def median_time(fn, repeat=400):
    for _ in range(20):
        fn()
    ts = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return statistics.median(ts)


def main():
    import rtoml
    from reference import frame_fe
    text = config.dumps(vibmodel.paper_platform(0.2, (0.03, 0.01, 0.02)))
    doc = rtoml.loads(text)
    model = config.loads(text).model()
    rows = [
        ("load + assemble + modes (vibmodel)", lambda: config.loads(text).model().modes()),
        ("  load + validate only", lambda: config.loads(text)),
        ("  assemble + modes of a loaded Platform", lambda: config.loads(text).model().modes()),
        ("baseline: frame FE reference, same file", lambda: frame_fe.eigenpulsations(doc)),
        ("baseline: bare scipy eigh of assembled K, M", lambda: sla.eigh(model.stiffness, model.mass)),
    ]
    rows[2] = ("  validate parsed dict + assemble + modes", lambda: config.from_dict(doc).model().modes())
    times = [(name, median_time(fn)) for name, fn in rows]
    ref = times[0][1]
    print(f"{'measurement':45s} {'median':>10s} {'ratio to vibmodel':>18s}")
    for name, t in times:
        print(f"{name:45s} {t * 1e3:8.3f} ms {t / ref:18.2f}")
    print(f"goal: load + assemble + modes < 1 ms -> {'met' if ref < 1e-3 else 'NOT met'} ({ref * 1e3:.3f} ms)")


if __name__ == "__main__":
    main()
