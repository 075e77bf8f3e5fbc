"""Design of experiments against ONE parametric FMU (issue 10) vs re-exporting a plain FMU per point.

1000 points over ``body.mass`` × ``chains[0].bars[*].section.circle`` (40 × 25, paper platform, case i
geometry): the parametric FMU is instantiated once in fmpy; per point it is reset, the two parameters
are set, initialised and co-simulated for ``--steps`` steps of 2 ms under random held inputs (the peak
displacement is kept). The baseline route rebuilds the platform with the point's values, exports and
validates a plain FMU (``build_platform_fmu``), instantiates it and runs the same simulation; it is
timed on ``--reexport`` points spread over the grid (the per-point cost does not depend on the point).
Prints BENCH lines (benchmarks/common.py) and the two accuracies (largest difference between the
routes relative to each channel's peak, on the re-exported points).

Usage: ``python benchmarks/bench_doe.py [--points 1000] [--reexport 20] [--steps 50]``
"""
from __future__ import annotations

import argparse
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import fmpy
import numpy as np
from fmpy.fmi2 import FMU2Slave

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parent))

from common import bench_line  # noqa: E402

import vibmodel  # noqa: E402
from vibmodel.exporting import build_platform_fmu  # noqa: E402
from vibmodel.mechanics.bars import Section  # noqa: E402
from vibmodel.presets.paper import platform_point_loads  # noqa: E402

H = 2e-3
PATHS = ["body.mass", "chains[0].bars[*].section.circle"]


class Runner:
    """One instantiated FMI 2 co-simulation slave; ``run(values, u)`` resets, sets, initialises, steps."""

    def __init__(self, path: Path):
        md = fmpy.read_model_description(str(path))
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.ins = [self.vr[v.name] for v in md.modelVariables if v.causality == "input"]
        self.outs = [self.vr[v.name] for v in md.modelVariables if v.causality == "output"]
        self.s = FMU2Slave(guid=md.guid, unzipDirectory=fmpy.extract(str(path)),
                           modelIdentifier=md.coSimulation.modelIdentifier)
        self.s.instantiate()
        self.fresh = True

    def run(self, values: dict[str, float], u: np.ndarray) -> np.ndarray:
        """Outputs (steps × ny) after each step, from rest, with ``values`` set before initialisation."""
        if not self.fresh:
            self.s.reset()
        self.fresh = False
        if values:
            self.s.setReal([self.vr[k] for k in values], list(values.values()))
        self.s.setupExperiment(startTime=0.0)
        self.s.enterInitializationMode()
        self.s.exitInitializationMode()
        ys = np.empty((len(u), len(self.outs)))
        for k, uk in enumerate(u):
            self.s.setReal(self.ins, list(uk))
            self.s.doStep(currentCommunicationPoint=k * H, communicationStepSize=H)
            ys[k] = self.s.getReal(self.outs)
        return ys

    def close(self) -> None:
        """Terminate and free."""
        self.s.terminate()
        self.s.freeInstance()


def platform_at(base: vibmodel.Platform, mass: float, d: float) -> vibmodel.Platform:
    """The platform with the point's mass (kg) and chain 0's bar diameters (m)."""
    c0 = base.chains[0]
    bars = tuple(replace(b, section=replace(Section.circle(d), y=b.section.y)) for b in c0.bars)
    return replace(base, body=replace(base.body, mass=mass), chains=(replace(c0, bars=bars),) + base.chains[1:])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=1000)
    ap.add_argument("--reexport", type=int, default=20)
    ap.add_argument("--steps", type=int, default=50)
    args = ap.parse_args()
    base = vibmodel.paper_platform(0.2, reading="published")
    inputs = platform_point_loads(base)
    n_m = 40 if args.points >= 1000 else max(2, int(round(np.sqrt(args.points))))
    n_d = max(1, args.points // n_m)
    grid = [(m, d) for m in np.linspace(5.0, 20.0, n_m) for d in np.linspace(0.006, 0.02, n_d)]
    u = np.random.default_rng(5).normal(size=(args.steps, len(inputs)))
    tmp = Path(tempfile.mkdtemp())
    t0 = time.perf_counter()
    path, _ = build_platform_fmu(base, tmp / "param.fmu", damping=0.01, inputs=inputs, parameters=PATHS)
    export_once = time.perf_counter() - t0
    runner = Runner(path)
    peaks = np.empty(len(grid))
    t0 = time.perf_counter()
    for i, (m, d) in enumerate(grid):
        peaks[i] = np.abs(runner.run({PATHS[0]: m, PATHS[1]: d}, u)).max()
    t_param = (time.perf_counter() - t0) / len(grid)
    picks = np.linspace(0, len(grid) - 1, args.reexport).round().astype(int)
    refs = []
    t0 = time.perf_counter()
    for k, i in enumerate(picks):
        m, d = grid[i]
        p, _ = build_platform_fmu(platform_at(base, m, d), tmp / f"re{k}.fmu", damping=0.01, inputs=inputs)
        r = Runner(p)
        refs.append(r.run({}, u))
        r.close()
    t_re = (time.perf_counter() - t0) / len(picks)
    err = 0.0
    for i, y_ref in zip(picks, refs, strict=True):       # accuracy of the one-FMU route, outside the timing
        y = runner.run({PATHS[0]: grid[i][0], PATHS[1]: grid[i][1]}, u)
        err = max(err, float(np.max(np.abs(y - y_ref) / np.abs(y_ref).max(axis=0))))
    t0 = time.perf_counter()
    for m, d in grid[:200]:                              # the model rebuild alone: reset, set, initialise
        runner.run({PATHS[0]: m, PATHS[1]: d}, u[:0])
    t_build = (time.perf_counter() - t0) / 200
    runner.close()
    print(f"# per point: parametric {1e3 * t_param:.3f} ms (of which reset + set + rebuild + initialise "
          f"{1e3 * t_build:.3f} ms), re-export route {1e3 * t_re:.1f} ms")
    print(f"# {len(grid)} points, {args.steps} steps each; parametric FMU exported once in {export_once:.2f} s; "
          f"largest difference between the routes on {len(picks)} points: {err:.2e} of each channel's peak")
    ratio = t_re / t_param
    print(bench_line("doe_point_parametric", t_param, "s", t_re, ratio,
                     "one parametric FMU: >= 10x less time per DOE point than re-exporting", ratio >= 10))
    print(bench_line("doe_routes_agree", err, "1", 1e-11, err / 1e-11,
                     "the two routes agree to 1e-11 of each channel's peak", err < 1e-11))


if __name__ == "__main__":
    main()
