"""Build the paper platform's FMU for each of the seven load cases, co-simulate it in fmpy under the
paper's harmonic loads (eq. 29), and plot θ and δ (all chains elastic, consistent reading).

Run: python examples/fmu_paper_cases.py [OUT_DIR]      (default: out/fmu_cases)
"""
import sys
from pathlib import Path

from vibmodel.commands.fmu_cmd import plot_result, write_csv
from vibmodel.exporting import build_platform_fmu, simulate_fmu_loads
from vibmodel.presets.paper import paper_case


def main(out="out/fmu_cases", t_end=1.0, step=1e-3):
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    for k in range(1, 8):
        case = paper_case(k)
        path, _ = build_platform_fmu(case.platform(), out / f"case{k}.fmu", fmi_version=2,
                                     inputs=case.loads.point_loads)
        res = simulate_fmu_loads(path, case.loads, t_end, step)
        write_csv(out / f"case{k}.csv", res)
        plot_result(res, out / f"case{k}.png",
                    title=f"load case {k}: l = {case.l} m, d = {case.d} m (FMU in fmpy, h = {step} s)")
        print(f"case {k}: {path} -> {out / f'case{k}.png'}")


if __name__ == "__main__":
    main(*sys.argv[1:2])
