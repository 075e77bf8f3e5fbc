"""Memory of a model against the number of chains (issue 13: linear, ≤ 2 KiB per chain beyond a base).

    python benchmarks/bench_memory.py [--small 500] [--large 2000]

Platforms made of copies of the paper's three chains (two bars, a spherical and a prismatic joint
each). Measured with ``tracemalloc`` (NumPy reports its buffers to it):

* ``retained``: bytes still allocated after ``loads(text).model()`` with the file text already in
  memory — what a model costs while it is kept;
* ``peak``: the traced peak of ``loads → model → modes`` (parsed TOML and temporaries included).

Per-chain figures are differences between the large and the small platform divided by the number
of extra chains, so the base (interpreter, imports) cancels; the baseline printed is the small
platform's per-chain average.
"""
from __future__ import annotations

import argparse
import gc
import sys
import tracemalloc

from common import bench_line

import vibmodel
from vibmodel import config


def platform_text(n: int) -> str:
    """A ``vibmodel/1`` file with ``n`` chains (the paper's three, repeated, renamed)."""
    doc = config.to_dict(vibmodel.paper_platform(0.2, (0.01, 0.01, 0.01)))
    chains = []
    for k in range(n):
        c = {**doc["chains"][k % 3], "name": f"c{k}"}
        c["joints"] = [{**j, "name": f"J{k}_{i}"} for i, j in enumerate(c["joints"])]
        chains.append(c)
    doc["chains"] = chains
    import rtoml
    return rtoml.dumps(doc)


def measure(n: int) -> tuple[int, int]:
    """``(retained, peak)`` bytes for ``n`` chains."""
    text = platform_text(n)
    gc.collect()
    tracemalloc.start()
    model = config.loads(text).model()
    gc.collect()
    retained, _ = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    del model
    gc.collect()
    tracemalloc.start()
    config.loads(text).model().modes()
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    return retained, peak


def main(argv: list[str] | None = None) -> int:
    """Print the per-chain memory figures and their BENCH lines."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--small", type=int, default=500)
    ap.add_argument("--large", type=int, default=2000)
    a = ap.parse_args(argv)
    r0, p0 = measure(a.small)
    r1, p1 = measure(a.large)
    extra = a.large - a.small
    ret, pk = (r1 - r0) / extra, (p1 - p0) / extra
    print(f"retained: {r0} B for {a.small} chains, {r1} B for {a.large}: {ret:.0f} B per extra chain")
    print(f"peak:     {p0} B for {a.small} chains, {p1} B for {a.large}: {pk:.0f} B per extra chain")
    print(bench_line("model_memory_per_chain", ret, "B", r0 / a.small, ret / (r0 / a.small),
                     "retained model memory <= 2048 B per chain beyond a base", ret <= 2048))
    print(bench_line("peak_memory_per_chain", pk, "B", p0 / a.small, pk / (p0 / a.small),
                     "load+assemble+modes peak grows linearly: <= 16384 B per chain", pk <= 16384))
    return 0


if __name__ == "__main__":
    sys.exit(main())
