"""A design of experiments against ONE parametric FMU in fmpy: the paper platform (case i) with its
mass and chain 1's bar diameter tunable, 8 × 8 points; for each point the FMU is reset, the two
parameters are set, and the eigenpulsations ``omega[*]`` (1/s) and the peak vertical displacement
``delta_Z`` (m) under a 1 N step on F1 over 0.1 s are recorded. Writes the FMU, ``doe.csv`` and ``doe.png`` (lowest
eigenpulsation over the grid).

Run: python examples/parametric_doe.py [OUT_DIR]      (default: out/parametric_doe)
"""
import sys
from pathlib import Path

import fmpy
import matplotlib
import numpy as np
from fmpy.fmi2 import FMU2Slave

from vibmodel.exporting import build_platform_fmu
from vibmodel.io import atomic_write_text
from vibmodel.presets.paper import paper_case, platform_point_loads

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

PATHS = ["body.mass", "chains[0].bars[*].section.circle"]


def main(out="out/parametric_doe", h=2e-3, steps=50):
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    platform = paper_case(1).platform()
    path, _ = build_platform_fmu(platform, out / "parametric.fmu", damping=0.01,
                                 inputs=platform_point_loads(platform), parameters=PATHS)
    md = fmpy.read_model_description(str(path))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    omega = [vr[f"omega[{k}]"] for k in range(1, 7)]
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=fmpy.extract(str(path)), modelIdentifier=md.coSimulation.modelIdentifier)
    fmu.instantiate()
    masses, diameters = np.linspace(5.0, 20.0, 8), np.linspace(0.006, 0.02, 8)
    rows = []
    for k, (m, d) in enumerate((m, d) for m in masses for d in diameters):
        if k:
            fmu.reset()                                   # parameters back to their starts, state at rest
        fmu.setReal([vr[PATHS[0]], vr[PATHS[1]]], [m, d])
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        fmu.setReal([vr["F1"]], [1.0])
        peak = 0.0
        for i in range(steps):
            fmu.doStep(currentCommunicationPoint=i * h, communicationStepSize=h)
            peak = max(peak, abs(fmu.getReal([vr["delta_Z"]])[0]))
        rows.append((m, d, *fmu.getReal(omega), peak))
    fmu.terminate()
    fmu.freeInstance()
    header = "mass_kg,diameter_m," + ",".join(f"omega{k}_per_s" for k in range(1, 7)) + ",peak_delta_Z_m"
    atomic_write_text(out / "doe.csv", header + "\n" + "\n".join(",".join(repr(float(v)) for v in r) for r in rows) + "\n")
    low = np.array([r[7] for r in rows]).reshape(len(masses), len(diameters))
    fig, ax = plt.subplots(figsize=(6, 4.5))
    c = ax.contourf(diameters * 1e3, masses, low, 20)
    fig.colorbar(c, label="lowest eigenpulsation (1/s)")
    ax.set_xlabel("chain 1 bar diameter (mm)")
    ax.set_ylabel("platform mass (kg)")
    ax.set_title("one parametric FMU, 64 points, no re-export")
    fig.savefig(out / "doe.png", dpi=100, bbox_inches="tight")
    print(f"{len(rows)} points: {out / 'doe.csv'}, {out / 'doe.png'}")


if __name__ == "__main__":
    main(*sys.argv[1:2])
