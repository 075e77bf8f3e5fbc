"""Response benchmarks (run on demand: ``python benchmarks/bench_response.py``).

1. Closed-form response of load case 4 on 1e6 time points vs ``control.forced_response`` on the
   same grid and outputs (goal: ≥ 10× faster), interleaved rounds, best round of each.
2. Traced peak memory (tracemalloc) of that closed-form response (goal: ≤ 150 MB).
3. FRF of the 6-DOF model on 1e5 frequencies × 6 × 6: modal form vs ``control.frequency_response``
   (goal: ≥ 10× faster).
"""
from __future__ import annotations

import argparse
import tracemalloc
import warnings

import control
import numpy as np
from common import bench_line, interleaved, median

from vibmodel.analysis.frequency import frequency_response
from vibmodel.analysis.response import closed_form, modal_system, simulate
from vibmodel.presets.paper import paper_case
from vibmodel.system import statespace


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--points", type=int, default=1_000_000)
    args = ap.parse_args(argv)
    pc = paper_case(4)
    model = pc.platform().model()
    t = np.linspace(0, 10, args.points)
    ms = modal_system(model, pc.loads.system_inputs(), ("displacement",), None)
    closed_form(model, pc.loads, t, modal=ms)                  # warm-up of the fast side only (fair to it)
    tm = interleaved({"closed form": lambda: closed_form(model, pc.loads, t, modal=ms),
                      "forced_response": lambda: simulate(model, pc.loads, t)}, args.rounds, warmup=0)
    cf, fr = min(tm["closed form"]), min(tm["forced_response"])
    med = median([b / a for a, b in zip(tm["closed form"], tm["forced_response"], strict=True)])
    print(f"response {args.points:.0e} points: closed form {cf:.3f} s (median {median(tm['closed form']):.3f}), "
          f"forced_response {fr:.3f} s (median {median(tm['forced_response']):.3f}); "
          f"speedup best {fr / cf:.1f}x, median of rounds {med:.1f}x")
    print(bench_line("response_1e6_time", cf, "s", fr, fr / cf, "closed form >= 10x faster than forced_response",
                     fr / cf >= 10))
    tracemalloc.start()
    r = closed_form(model, pc.loads, t, modal=ms)
    peak = tracemalloc.get_traced_memory()[1] / 1e6
    tracemalloc.stop()
    res = r.outputs.nbytes / 1e6
    print(f"traced peak {peak:.1f} MB, of which the result {res:.1f} MB")
    print(bench_line("response_1e6_peak_memory", peak, "MB", res, peak / res, "traced peak <= 150 MB", peak <= 150))
    w = np.logspace(0, 3, 100_000)
    msd = modal_system(model, "wrench", ("displacement",), 0.02)
    sys = statespace(model, outputs=("displacement",), damping=0.02)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        tf = interleaved({"modal": lambda: frequency_response(model, w, modal=msd),
                          "control": lambda: control.frequency_response(sys, w)}, args.rounds)
    a, b = min(tf["modal"]), min(tf["control"])
    print(f"FRF 1e5 x 6 x 6: modal {a:.3f} s, control.frequency_response {b:.3f} s, speedup {b / a:.1f}x")
    print(bench_line("frf_1e5_time", a, "s", b, b / a, "modal FRF >= 10x faster than control.frequency_response",
                     b / a >= 10))


if __name__ == "__main__":
    main()
