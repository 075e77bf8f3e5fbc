"""Real struts: a hexapod with flexure joints and steel struts — its modes and its transmissibility with
and without strut mass, the first strut mode marked.

Run: ``python examples/real_struts.py [-o transmissibility.png]``. Prints the platform and strut modes
and the vertical transmissibility at a few pulsations; writes the plot when ``-o`` is given.
"""
from __future__ import annotations

import argparse

import numpy as np

import vibmodel

#: flexure stiffnesses about / along the leg: torsion, bending, bending (N·m/rad), axial, shear, shear (N/m)
FLEXURE = (236.0, 33.0, 33.0, 1.2e8, 1e7, 1e7)


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("-o", "--output", help="PNG of |T_ZZ| with and without strut mass")
    args = ap.parse_args(argv)
    light = vibmodel.hexapod_platform(flexure=FLEXURE).model()
    steel = vibmodel.hexapod_platform(flexure=FLEXURE, density=7850.0).model()
    modes = steel.modes()
    p, kinds = modes.eigenpulsations[::-1], modes.labels[::-1]
    first_strut = next(x for x, k in zip(p, kinds, strict=True) if k.startswith("strut"))
    print(f"massless struts: {light.dof} coordinates, platform modes (1/s) "
          f"{np.round(np.sort(light.modes().eigenpulsations), 1).tolist()}")
    print(f"steel struts: {steel.dof} coordinates; platform modes (1/s) "
          f"{[round(float(x), 1) for x, k in zip(p, kinds, strict=True) if k == 'platform']}")
    print(f"first strut mode {first_strut:.1f} 1/s ({first_strut / (2 * np.pi):.1f} Hz)")
    omega = np.geomspace(10.0, 20000.0, 1200)
    T_light = vibmodel.transmissibility(light, omega, damping=0.01)[:, 5, 5]
    T_steel = vibmodel.transmissibility(steel, omega, damping=0.01)[:, 5, 5]
    for w in (100.0, 1000.0, 5000.0):
        k = int(np.argmin(np.abs(omega - w)))
        print(f"|T_ZZ| at {omega[k]:8.1f} 1/s: massless {abs(T_light[k]):.4g}, steel {abs(T_steel[k]):.4g}")
    if args.output:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, ax = plt.subplots(figsize=(7, 4))
        ax.semilogx(omega, 20 * np.log10(np.abs(T_light)), label="massless struts")
        ax.semilogx(omega, 20 * np.log10(np.abs(T_steel)), label="steel struts (7850 kg/m³)")
        ax.axvline(first_strut, color="k", ls=":", label=f"first strut mode {first_strut:.0f} 1/s")
        ax.set_xlabel("pulsation ω (1/s)")
        ax.set_ylabel("|T_ZZ| (dB)")
        ax.set_title("vertical transmissibility, base → platform, 1 % modal damping")
        ax.legend()
        fig.tight_layout()
        fig.savefig(args.output, dpi=120)
        print(f"wrote {args.output}")


if __name__ == "__main__":
    main()
