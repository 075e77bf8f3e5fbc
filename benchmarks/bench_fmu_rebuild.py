"""Parametric FMU (issue 10): a tunable parameter change rebuilds the model inside the FMU (tape,
Cholesky, Jacobi SVD, realisation) -- timed against re-exporting a plain FMU of the new values, the
route it replaces.  6 coupled masses, FMI 2, ``fmi2SetReal`` through ctypes.  Prints BENCH lines."""
from __future__ import annotations

import ctypes
import sys
import tempfile
from pathlib import Path

import numpy as np

HERE = Path(__file__).parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parent / "tests"))
sys.path.insert(0, str(HERE.parent / "tests" / "fmu"))


def main() -> None:
    from common import bench_line, interleaved, median
    from test_fmu_parametric import Slave, chain_sys, parametric, random_values

    import fmu
    tmp = Path(tempfile.mkdtemp())
    values = random_values(np.random.default_rng(0), 6)
    path = fmu.export(chain_sys(values), tmp / "p.fmu", parametric=parametric(6, values))
    sl = Slave(str(path), 2)
    sl.init()
    comp, set_real = sl.s.component, sl.s.fmi2SetReal
    vr = (ctypes.c_uint * 1)(sl.vr["k[1]"])
    k1 = values["k"][0]
    vals = [(ctypes.c_double * 1)(k1), (ctypes.c_double * 1)(1.01 * k1)]
    state = [0]

    def rebuild() -> None:
        state[0] ^= 1
        if set_real(comp, vr, 1, vals[state[0]]) != 0:
            raise RuntimeError("fmi2SetReal failed")

    new = dict(values, k=[1.01 * k1, *values["k"][1:]])
    sys_new = chain_sys(new)
    times = interleaved({"rebuild": rebuild, "export": lambda: fmu.export(sys_new, tmp / "plain.fmu")},
                        rounds=7, number={"rebuild": 2000, "export": 3})
    sl.free()
    t_rebuild, t_export = median(times["rebuild"]), median(times["export"])
    ratio = t_rebuild / t_export
    print(bench_line("fmu_parametric_rebuild", 1e6 * t_rebuild, "us", 1e6 * t_export, ratio,
                     "a tunable change (6 modes, rebuilt in the FMU) costs < 1% of re-exporting a plain FMU",
                     ratio < 0.01))


if __name__ == "__main__":
    main()
