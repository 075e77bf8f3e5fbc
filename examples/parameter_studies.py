"""Parameter studies (docs/method.md §10): a sweep, mode tracking, the paper's figures, Monte Carlo and Dask.

Run: ``python examples/parameter_studies.py [OUT_DIR]`` (about 15 s; starts a 2-worker local Dask cluster).
"""
import sys
from pathlib import Path

import numpy as np

import vibmodel
from vibmodel.analysis.montecarlo import LogNormal, Uniform, monte_carlo
from vibmodel.presets.paper import PAPER_OMEGA, paper_figure
from vibmodel.commands.sweep import write_figure, write_sweep


def main():
    out = Path(sys.argv[1] if len(sys.argv) > 1 else "parameter_studies_out")

    # 1. one sweep: diameter of chain 1 of the paper's case (iv), modes tracked by shape continuity
    base = vibmodel.paper_platform(0.2, (0.03, 0.01, 0.02))
    sw = vibmodel.sweep(base, "chains[0].bars[*].section.circle", np.geomspace(0.001, 0.05, 200), tracking="mac")
    write_sweep(sw, out, "d1_sweep")
    print("d1 = 0.05 m:", np.round(sw.eigenpulsations[-1], 2), "1/s")

    # 2. the paper's Figure 9 (shell mass, J ∝ m), both situations, all four diameter families
    write_figure(paper_figure(9, "consistent", points=100), out, "figure9_consistent")

    # 3. Monte Carlo: 5 % scatter on the diameters and ±10 % on the mass -> resonance risk for ω = 20π…50π
    mc = monte_carlo(base, {"chains[0].bars[*].section.circle": LogNormal(0.03, 0.05),
                            "chains[1].bars[*].section.circle": LogNormal(0.01, 0.05),
                            "chains[2].bars[*].section.circle": LogNormal(0.02, 0.05),
                            "body.mass": Uniform(9.0, 11.0)}, forcing=PAPER_OMEGA, n=100_000, seed=2022, scale_inertia=True, band=0.05)
    print("mean p:", np.round(mc.mean, 2), " P(some p within ±5 % of a forcing):", round(mc.risk, 4))

    # 4. the same Monte Carlo on a Dask cluster: identical samples
    from distributed import Client, LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, dashboard_address=None) as cluster, Client(cluster) as client:
        mc2 = monte_carlo(base, {"chains[0].bars[*].section.circle": LogNormal(0.03, 0.05),
                                 "chains[1].bars[*].section.circle": LogNormal(0.01, 0.05),
                                 "chains[2].bars[*].section.circle": LogNormal(0.02, 0.05),
                                 "body.mass": Uniform(9.0, 11.0)}, forcing=PAPER_OMEGA, n=100_000, seed=2022, scale_inertia=True,
                          band=0.05, executor=client.get_executor())
    print("Dask == local:", np.array_equal(mc.samples, mc2.samples))
    print("wrote", out)


if __name__ == "__main__":  # Dask worker processes re-import this file
    main()
