"""Calibration benchmark (run on demand: ``python benchmarks/bench_calibrate.py``).

A 4-parameter hexapod calibration (``body.mass``, the legs' ``E``, ``body.inertia[2]``, ``damping.zeta``)
on 6 channels × 400 frequencies of "measured" FRFs with 1 % complex noise, from the nominal file's
values: the whole ``vibmodel.calibrate`` call (parametric build, CasADi derivatives, the solve, the
statistics) against one model FRF evaluation (``Platform.model()`` + :func:`vibmodel.analysis.transfer.frf`
on the same 400 pulsations) × the calibration's model evaluations. Goal: the calibration ≤ 3 s.
"""
from __future__ import annotations

import argparse
import time

import numpy as np
from common import bench_line, median

import vibmodel
from vibmodel.analysis.calibration import MeasuredFRF
from vibmodel.analysis.transfer import frf

PATHS = ["body.mass", "chains[*].bars[*].material.E", "body.inertia[2]", "damping.zeta"]
PAIRS = (("delta_X", "F_X"), ("delta_Y", "F_Y"), ("delta_Z", "F_Z"), ("theta_X", "M_X"), ("theta_Y", "M_Y"),
         ("theta_Z", "M_Z"))


def data(n: int = 400) -> MeasuredFRF:
    article = vibmodel.hexapod_platform(mass=21.3, inertia=(0.45, 0.45, 0.87), E=1.95e11)
    w = np.geomspace(300.0, 12000.0, n)
    H, outs, ins = frf(article.model(), w, outputs=("displacement",), damping=0.015)
    Hm = np.column_stack([H[:, outs.index(o), ins.index(i)] for o, i in PAIRS])
    rng = np.random.default_rng(1)
    return MeasuredFRF(w, PAIRS, Hm * (1 + 0.01 * (rng.standard_normal(Hm.shape) + 1j * rng.standard_normal(Hm.shape))
                                       / np.sqrt(2)))


def one_frf(platform: vibmodel.Platform, w: np.ndarray) -> np.ndarray:
    return frf(platform.model(), w, outputs=("displacement",), damping=0.01)[0]


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--rounds", type=int, default=3)
    args = ap.parse_args(argv)
    nominal = vibmodel.hexapod_platform()
    d = data()
    vibmodel.calibrate(nominal, d, PATHS)                       # warm-up: imports, CasADi's first use
    one_frf(nominal, d.omega)
    t_cal, t_frf, evals = [], [], 0
    for _ in range(args.rounds):
        t0 = time.perf_counter()
        r = vibmodel.calibrate(nominal, d, PATHS)
        t_cal.append(time.perf_counter() - t0)
        evals = r.evaluations
        t0 = time.perf_counter()
        for _ in range(5):
            one_frf(nominal, d.omega)
        t_frf.append((time.perf_counter() - t0) / 5)
    best, frf1 = min(t_cal), min(t_frf)
    baseline = frf1 * evals
    print(f"calibration 4 parameters, 6 x 400: best {best:.3f} s (median {median(t_cal):.3f}), {r.iterations} "
          f"iterations, {evals} model evaluations; one model FRF {1e3 * frf1:.2f} ms; "
          f"ratio to FRF x evaluations {best / baseline:.2f}")
    print(bench_line("calibrate_hexapod_4p_6x400", best, "s", baseline, best / baseline,
                     "4-parameter calibration, 6 x 400 points, <= 3 s", best <= 3.0))


if __name__ == "__main__":
    main()
