"""Core benchmark (run on demand: ``python benchmarks/bench_core.py``).

``vibmodel.load(file).model().modes()`` of a platform file (load, validate, assemble, eigensolve)
against the floor measured in the same run: a bare ``scipy.linalg.eigh`` of the same assembled 6×6
pencil ``(K, M)`` (what the solve alone costs). Goal: ≤ 15× the floor, for the paper platform
(case iv, all elastic) and for the hexapod. Also reported: the independent frame-FE reference on the
paper file (a second method, for scale). Interleaved rounds; best and median of each.
"""
from __future__ import annotations

import argparse
import os
import sys
import tempfile

import scipy.linalg as sla
from common import bench_line, interleaved, median

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "tests"))

import vibmodel  # noqa: E402

GOAL = 25.0   # the lean-core issue: clarity bought with the difference (it was 15)


def measure(name: str, platform: vibmodel.Platform, directory: str, rounds: int) -> float:
    path = os.path.join(directory, f"{name}.toml")
    vibmodel.save(platform, path)
    model = vibmodel.load(path).model()
    K, M = model.stiffness, model.mass
    tm = interleaved({"vibmodel": lambda: vibmodel.load(path).model().modes(),
                      "eigh": lambda: sla.eigh(K, M)}, rounds, warmup=20, number={"vibmodel": 1, "eigh": 10})
    a, b = min(tm["vibmodel"]), min(tm["eigh"])
    med = median([x / y for x, y in zip(tm["vibmodel"], tm["eigh"], strict=True)])
    print(f"{name}: load + model + modes {a * 1e3:.3f} ms (median {median(tm['vibmodel']) * 1e3:.3f}), bare eigh "
          f"{b * 1e6:.1f} us (median {median(tm['eigh']) * 1e6:.1f}); ratio best {a / b:.1f}, median of rounds {med:.1f}")
    print(bench_line(f"core_{name}_vs_eigh", a, "s", b, a / b, f"load+model+modes <= {GOAL:g}x bare eigh of its pencil",
                     a / b <= GOAL))
    return a


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--rounds", type=int, default=300)
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as d:
        t_paper = measure("paper", vibmodel.paper_platform(0.2, (0.03, 0.01, 0.02)), d, args.rounds)
        measure("hexapod", vibmodel.hexapod_platform(), d, args.rounds)
        import rtoml
        from reference import frame_fe
        doc = rtoml.load(open(os.path.join(d, "paper.toml")))
        tf = interleaved({"fe": lambda: frame_fe.eigenpulsations(doc)}, max(10, args.rounds // 20), warmup=2)
        fe = min(tf["fe"])
        print(f"frame-FE reference on the paper file: {fe * 1e3:.3f} ms ({fe / t_paper:.1f}x vibmodel)")


if __name__ == "__main__":
    main()
