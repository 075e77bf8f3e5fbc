"""Model updating: "measured" FRFs of a hexapod whose mass, leg modulus, yaw inertia and damping differ
from its platform file, with 1 % complex Gaussian noise — recovered by ``vibmodel.calibrate`` with
standard errors and 95 % intervals, then written as an updated platform file and an HTML report.

Run: ``python examples/calibrate_hexapod.py OUT_DIR``. Writes ``hexapod.toml`` (the nominal file),
``frf.csv`` (the measured data, the CSV format of docs/calibration.md), ``updated.toml`` and
``calibration.html``; prints the estimates against the truth.
"""
from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

import vibmodel
from vibmodel.analysis.calibration import MeasuredFRF, updated_text, write_frf_csv
from vibmodel.analysis.transfer import frf
from vibmodel.report.calibration import calibration_report

PATHS = ["body.mass", "chains[*].bars[*].material.E", "body.inertia[2]", "damping.zeta"]
#: the test article: 6 % heavier, 7 % softer legs, 3 % less yaw inertia, 1.5 % damping (the file says 1 %)
TRUTH = {"body.mass": 21.3, "chains[*].bars[*].material.E": 1.95e11, "body.inertia[2]": 0.87, "damping.zeta": 0.015}
PAIRS = (("delta_X", "F_X"), ("delta_Y", "F_Y"), ("delta_Z", "F_Z"), ("theta_X", "M_X"), ("theta_Y", "M_Y"),
         ("theta_Z", "M_Z"))


def measure(n: int = 400, noise: float = 0.01, seed: int = 2026) -> MeasuredFRF:
    """The six direct FRFs of the test article on ``n`` log-spaced pulsations 300–12000 1/s, each value times
    ``1 + noise·(a + ib)/√2`` with ``a``, ``b`` standard normal."""
    article = vibmodel.hexapod_platform(mass=TRUTH["body.mass"], inertia=(0.45, 0.45, TRUTH["body.inertia[2]"]),
                                        E=TRUTH["chains[*].bars[*].material.E"])
    w = np.geomspace(300.0, 12000.0, n)
    H, outs, ins = frf(article.model(), w, outputs=("displacement",), damping=TRUTH["damping.zeta"])
    Hm = np.column_stack([H[:, outs.index(o), ins.index(i)] for o, i in PAIRS])
    rng = np.random.default_rng(seed)
    Hm = Hm * (1 + noise * (rng.standard_normal(Hm.shape) + 1j * rng.standard_normal(Hm.shape)) / np.sqrt(2))
    return MeasuredFRF(w, PAIRS, Hm, "frf.csv")


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("out", type=Path, help="output folder (must exist)")
    args = ap.parse_args(argv)
    nominal = vibmodel.hexapod_platform()
    vibmodel.save(nominal, args.out / "hexapod.toml")
    data = measure()
    (args.out / "frf.csv").write_text(write_frf_csv(data))
    result = vibmodel.calibrate(vibmodel.load(args.out / "hexapod.toml"), args.out / "frf.csv", PATHS,
                                damping=0.01)
    print(f"{result.status} in {result.iterations} iterations, residual std {result.sigma:.4f} "
          f"(noise 0.01/√2 = {0.01 / np.sqrt(2):.4f} per part)")
    for e in result.estimates:
        inside = e.ci95[0] <= TRUTH[e.name] <= e.ci95[1]
        print(f"{e.name:32s} start {e.initial:<10.5g} fitted {e.value:<12.6g} ± {e.std:.2g} (95 % "
              f"[{e.ci95[0]:.6g}, {e.ci95[1]:.6g}]) truth {TRUTH[e.name]:.6g} {'inside' if inside else 'OUTSIDE'}")
    vibmodel.io.atomic_write_text(args.out / "updated.toml", updated_text(nominal, result, "frf.csv"))
    vibmodel.io.atomic_write_text(args.out / "calibration.html", calibration_report(result))


if __name__ == "__main__":
    main()
