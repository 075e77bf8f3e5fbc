"""Benchmark of the exported LTI FMU (run on demand: ``python benchmarks/bench_fmu.py``).

1. Native cost of one fmi2DoStep for a 12-state model at a cached step size
   (small C harness that dlopens the FMU binary).
2. fmpy end-to-end, 1e5 co-simulation steps: this FMU vs the same model packaged
   with pythonfmu vs ``control.forced_response`` on the same grid.
"""
from __future__ import annotations

import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path

import numpy as np
import control
import fmpy
from fmpy import read_model_description

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests" / "fmu"))

import fmu  # noqa: E402
from _fmu_helpers import mechanical_system, structured_input  # noqa: E402

N_STEPS = 100_000
H = 1e-4

C_HARNESS = r"""
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
#include "fmi2Functions.h"
static void logger(fmi2ComponentEnvironment e, fmi2String n, fmi2Status s, fmi2String c, fmi2String m, ...) {}
static double now(void) { struct timespec t; clock_gettime(CLOCK_MONOTONIC, &t); return t.tv_sec + 1e-9 * t.tv_nsec; }
int main(int argc, char **argv) {
    void *h = dlopen(argv[1], RTLD_NOW);
    fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
    long n = atol(argv[3]), k;
    double t0, t1, hstep = atof(argv[4]);
    fmi2InstantiateTYPE *inst = dlsym(h, "fmi2Instantiate");
    fmi2SetupExperimentTYPE *setup = dlsym(h, "fmi2SetupExperiment");
    fmi2EnterInitializationModeTYPE *enter = dlsym(h, "fmi2EnterInitializationMode");
    fmi2ExitInitializationModeTYPE *exit_ = dlsym(h, "fmi2ExitInitializationMode");
    fmi2DoStepTYPE *step = dlsym(h, "fmi2DoStep");
    fmi2SetRealTYPE *set = dlsym(h, "fmi2SetReal");
    fmi2FreeInstanceTYPE *freei = dlsym(h, "fmi2FreeInstance");
    fmi2Component c = inst("bench", fmi2CoSimulation, argv[2], "", &cb, 0, 0);
    fmi2ValueReference vr[6] = {1, 2, 3, 4, 5, 6};
    double u[6] = {1, 2, 3, 4, 5, 6};
    setup(c, 0, 0, 0, 0, 0); enter(c); exit_(c);
    set(c, vr, 6, u);
    step(c, 0.0, hstep, 1);                     /* fill the cache */
    t0 = now();
    for (k = 0; k < n; k++) step(c, 0.0, hstep, 1);
    t1 = now();
    printf("%.6e\n", (t1 - t0) / n);
    t0 = now();
    for (k = 0; k < n; k++) { set(c, vr, 6, u); step(c, 0.0, hstep, 1); }
    t1 = now();
    printf("%.6e\n", (t1 - t0) / n);
    freei(c);
    return 0;
}
"""

PYTHONFMU_SLAVE = '''
import numpy as np
from pythonfmu import Fmi2Causality, Fmi2Slave, Real

A = np.array({A})
B = np.array({B})
C = np.array({C})
D = np.array({D})


class LTIPy(Fmi2Slave):
    """The same LTI model, integrated exactly (ZOH, cached per step) in Python."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.u = np.zeros(B.shape[1])
        self.x = np.zeros(A.shape[0])
        self.y = np.zeros(C.shape[0])
        self._h = None
        for i in range(B.shape[1]):
            setattr(self, f"u{{i}}", 0.0)
            self.register_variable(Real(f"u{{i}}", causality=Fmi2Causality.input))
        for i in range(C.shape[0]):
            setattr(self, f"y{{i}}", 0.0)
            self.register_variable(Real(f"y{{i}}", causality=Fmi2Causality.output))

    def do_step(self, current_time, step_size):
        from scipy.linalg import expm
        if self._h != step_size:
            n, m = B.shape
            M = np.zeros((n + m, n + m)); M[:n, :n] = A * step_size; M[:n, n:] = B * step_size
            E = expm(M); self._Phi, self._Gam = E[:n, :n], E[:n, n:]; self._h = step_size
        u = np.array([getattr(self, f"u{{i}}") for i in range(B.shape[1])])
        self.x = self._Phi @ self.x + self._Gam @ u
        y = C @ self.x + D @ u
        for i, v in enumerate(y):
            setattr(self, f"y{{i}}", float(v))
        return True
'''


def native_step_cost(path: Path, tmp: Path) -> tuple[float, float]:
    md = read_model_description(path)
    unzip = fmpy.extract(str(path))
    src = tmp / "bench.c"
    src.write_text(C_HARNESS)
    exe = tmp / "bench"
    subprocess.run(["gcc", "-O2", "-I", str(fmu.fmi_headers_dir()), str(src), "-o", str(exe), "-ldl"], check=True)
    binary = Path(unzip) / "binaries" / "linux64" / f"{md.coSimulation.modelIdentifier}.so"
    out = subprocess.run([str(exe), str(binary), md.guid, "2000000", repr(H)], capture_output=True, text=True,
                         check=True).stdout.split()
    return float(out[0]), float(out[1])


def build_pythonfmu(sys_: control.StateSpace, tmp: Path) -> Path | None:
    script = tmp / "ltipy.py"
    mat = lambda M: np.asarray(M).tolist()
    script.write_text(PYTHONFMU_SLAVE.format(A=mat(sys_.A), B=mat(sys_.B), C=mat(sys_.C), D=mat(sys_.D)))
    proc = subprocess.run([sys.executable, "-m", "pythonfmu", "build", "-f", str(script), "-d", str(tmp)],
                          capture_output=True, text=True)
    path = tmp / "LTIPy.fmu"
    return path if proc.returncode == 0 and path.exists() else None


def fmpy_run(path: Path, inputs: np.ndarray, names: list[str], outputs: list[str]) -> float:
    t = np.arange(len(inputs)) * H
    sig = structured_input(t, inputs, names)
    t0 = time.perf_counter()
    fmpy.simulate_fmu(str(path), stop_time=t[-1], output_interval=H, input=sig, output=outputs)
    return time.perf_counter() - t0


def main() -> None:
    sys_ = mechanical_system()
    rng = np.random.default_rng(0)
    u = rng.normal(size=(N_STEPS + 1, sys_.ninputs))
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        path = fmu.export(sys_, tmp / "six_dof.fmu", fmi_version=2)
        per_step, per_set_step = native_step_cost(path, tmp)
        t_fmu = fmpy_run(path, u, list(sys_.input_labels), list(sys_.output_labels))
        pyfmu = build_pythonfmu(sys_, tmp)
        t_py = (fmpy_run(pyfmu, u, [f"u{i}" for i in range(6)], [f"y{i}" for i in range(7)])
                if pyfmu else float("nan"))
        t = np.arange(N_STEPS + 1) * H
        t0 = time.perf_counter()
        control.forced_response(sys_, T=t, U=u.T)
        t_ctrl = time.perf_counter() - t0
    print(f"12-state model, native fmi2DoStep at a cached step size: {per_step * 1e9:.0f} ns "
          f"(with fmi2SetReal of 6 inputs: {per_set_step * 1e9:.0f} ns)")
    print(f"\nfmpy end-to-end, {N_STEPS:.0e} steps of {H} s:")
    print(f"{'runner':<40}{'time [s]':>10}{'ratio':>10}")
    for name, value in (("this FMU (C runtime) via fmpy", t_fmu), ("pythonfmu FMU via fmpy", t_py),
                        ("control.forced_response (no FMI)", t_ctrl)):
        print(f"{name:<40}{value:>10.3f}{value / t_fmu:>10.2f}")


if __name__ == "__main__":
    main()
