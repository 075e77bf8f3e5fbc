"""Real-strut benchmark (run on demand: ``python benchmarks/bench_struts.py``).

The default hexapod with steel struts (density 7850 kg/m³) and flexure joints
(236, 33, 33 N·m/rad, 1.2e8, 1e7, 1e7 N/m), its automatic discretisation:

* ``modes()`` against a bare ``scipy.linalg.eigh(K, M)`` of the same assembled pencil — goal ≤ 3×;
* ``transmissibility()`` at 1,000 pulsations against one batched ``numpy.linalg.solve`` of the same
  systems ``(K − ω²M + iωC) X = B_b`` — goal ≤ 3×. The batched solve of all 1,000 systems takes
  minutes at this size, so it is timed on ``--solve-sample`` of them and scaled by 1000/sample (it is
  linear in their number: one LU per system);
* the massless path (``hexapod_platform().model().modes()``) for the lean-core goal, ≤ 25× bare eigh.

Interleaved rounds; best of each.
"""
from __future__ import annotations

import argparse
import os
import sys

import numpy as np
import scipy.linalg as sla
from common import bench_line, interleaved, median

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))

import vibmodel  # noqa: E402
from vibmodel.presets.hexapod import hexapod_platform  # noqa: E402
from vibmodel.system.damping import damping_matrix  # noqa: E402
from vibmodel.system.state_space import base_inertia  # noqa: E402

FLEX = (236.0, 33.0, 33.0, 1.2e8, 1e7, 1e7)
GOAL = 3.0


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--solve-sample", type=int, default=20)
    args = ap.parse_args(argv)
    model = hexapod_platform(density=7850.0, flexure=FLEX).model()
    K, M = model.stiffness, model.mass
    print(f"steel-strut flexure hexapod: {model.dof} coordinates")
    tm = interleaved({"modes": model.modes, "eigh": lambda: sla.eigh(K, M)}, args.rounds)
    a, b = min(tm["modes"]), min(tm["eigh"])
    print(f"modes {a * 1e3:.1f} ms, bare eigh {b * 1e3:.1f} ms (medians {median(tm['modes']) * 1e3:.1f}, "
          f"{median(tm['eigh']) * 1e3:.1f})")
    print(bench_line("struts_modes_vs_eigh", a, "s", b, a / b, f"modes() <= {GOAL:g}x bare eigh of its pencil", a / b <= GOAL))

    omega = np.linspace(1.0, 20000.0, 1000)
    C = damping_matrix(model, 0.01)
    Bb = base_inertia(model)
    sample = omega[:: max(1, omega.size // args.solve_sample)][: args.solve_sample]

    def batched() -> np.ndarray:
        Z = K[None] - sample[:, None, None] ** 2 * M[None] + 1j * sample[:, None, None] * C[None]
        return np.linalg.solve(Z, np.broadcast_to(Bb, (sample.size, *Bb.shape)))

    tt = interleaved({"T": lambda: vibmodel.transmissibility(model, omega, damping=0.01), "solve": batched},
                     max(2, args.rounds // 2))
    t, s = min(tt["T"]), min(tt["solve"]) * omega.size / sample.size
    print(f"transmissibility at {omega.size} pulsations {t * 1e3:.0f} ms; batched solve {s:.1f} s "
          f"(scaled from {sample.size} systems)")
    print(bench_line("struts_transmissibility_vs_solve", t, "s", s, t / s,
                     f"transmissibility() at 1000 pulsations <= {GOAL:g}x one batched solve", t / s <= GOAL))

    light = hexapod_platform()
    lm = light.model()
    tl = interleaved({"vibmodel": lambda: light.model().modes(), "eigh": lambda: sla.eigh(lm.stiffness, lm.mass)},
                     200, warmup=20, number={"vibmodel": 1, "eigh": 10})
    a, b = min(tl["vibmodel"]), min(tl["eigh"])
    print(bench_line("struts_massless_model_modes_vs_eigh", a, "s", b, a / b, "massless model+modes <= 25x bare eigh",
                     a / b <= 25.0))


if __name__ == "__main__":
    main()
