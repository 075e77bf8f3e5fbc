"""Benchmarks of issue 3 (run on demand: ``python benchmarks/bench_response.py``).

1. FRF of the 6-DOF model on 1e5 frequencies × 6 × 6: modal form vs control.frequency_response.
2. Closed-form response on 1e6 time points vs control.forced_response (same grid, same outputs).
Best of a few repeats; ratios printed (goal ≥ 10×).
"""
import time
import warnings

import control
import numpy as np

from vibmodel.analysis.frequency import frequency_response
from vibmodel.analysis.response import closed_form, modal_system, simulate
from vibmodel.presets.paper import paper_case
from vibmodel.system import statespace


def best(f, n=3):
    ts = []
    for _ in range(n):
        t0 = time.perf_counter()
        f()
        ts.append(time.perf_counter() - t0)
    return min(ts)


def main():
    pc = paper_case(1)
    model = pc.platform().model()
    w = np.logspace(0, 3, 100_000)
    ms = modal_system(model, "wrench", ("displacement",), 0.02)
    sys = statespace(model, outputs=("displacement",), damping=0.02)
    t_modal = best(lambda: frequency_response(model, w, modal=ms))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        t_ctrl = best(lambda: control.frequency_response(sys, w), n=2)
    print(f"FRF 1e5 x 6 x 6: modal {t_modal:.3f} s, control.frequency_response {t_ctrl:.3f} s, ratio {t_ctrl / t_modal:.1f}x")
    t = np.linspace(0, 10, 1_000_000)
    msl = modal_system(model, pc.loads.system_inputs(), ("displacement",), None)
    t_cf = best(lambda: closed_form(model, pc.loads, t, modal=msl))
    t_fr = best(lambda: simulate(model, pc.loads, t), n=1)
    print(f"response 1e6 points: closed form {t_cf:.3f} s, forced_response {t_fr:.3f} s, ratio {t_fr / t_cf:.1f}x")


if __name__ == "__main__":
    main()
