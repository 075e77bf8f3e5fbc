"""FMU speed goals (issue 9): native doStep at a cached step vs a hand-written C loop, a new step
size, and a warm-cache export of a 12-state FMU.  Prints BENCH lines (see docs/benchmarks.md)."""
from __future__ import annotations

import subprocess
import sys
import tempfile
import time
from pathlib import Path

import fmpy

HERE = Path(__file__).parent
sys.path.insert(0, str(HERE.parent / "tests" / "fmu"))


def bench(name: str, value: float, unit: str, baseline: float, goal: str, ok: bool) -> None:
    ratio = value / baseline if baseline else float("nan")
    print(f'BENCH name={name} value={value:.4g} unit={unit} baseline={baseline:.4g} ratio={ratio:.3g} '
          f'goal="{goal}" pass={"yes" if ok else "no"}')


def main() -> None:
    from _fmu_helpers import mechanical_system

    import fmu
    sys_ = mechanical_system()
    tmp = Path(tempfile.mkdtemp())
    path = fmu.export(sys_, tmp / "b.fmu", fmi_version=2)       # warms the runtime cache
    times = []
    for k in range(20):
        t0 = time.perf_counter()
        fmu.export(sys_, tmp / f"w{k}.fmu", fmi_version=2)
        times.append(time.perf_counter() - t0)
    export_ms = 1e3 * min(times)   # best of 20: the machine is shared; the minimum is the exporter's cost
    md = fmpy.read_model_description(str(path))
    unz = Path(fmpy.extract(str(path)))
    exe = tmp / "bench"
    subprocess.run(["gcc", "-O2", "-std=gnu99", "-I", str(fmu.fmi_headers_dir()), str(HERE / "bench_fmu_step.c"),
                    "-o", str(exe), "-ldl"], check=True)
    out = subprocess.run([str(exe), str(unz / "binaries" / "linux64" / "b.so"), md.guid,
                          "file://" + str(unz / "resources")], capture_output=True, text=True, check=True).stdout
    r = {line.split()[0]: float(line.split()[1]) for line in out.splitlines()}
    bench("fmu_dostep_cached", r["cached"], "ns", r["loop"], "<= 100 ns and <= 2x a hand-written x<-Phi x+Gamma u loop",
          r["cached"] <= 100 and r["cached"] <= 2 * r["loop"])
    bench("fmu_dostep_new_step", r["new"] / 1e3, "us", r["cached"] / 1e3, "a new step size <= 20 us", r["new"] <= 2e4)
    bench("fmu_export_warm", export_ms, "ms", 50.0, "warm-cache export of a 12-state FMU <= 50 ms", export_ms <= 50)


if __name__ == "__main__":
    main()
