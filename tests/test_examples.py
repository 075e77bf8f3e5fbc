"""Every script in examples/ runs and writes what its docstring promises (so the examples cannot rot)."""
import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"

CASES = {
    "rigid_limit.py": (["{out}/rigid_limit.png"], ["rigid_limit.png"]),
    "forced_vibrations.py": (["{out}"], [f"case{k}_{tag}.png" for k in range(1, 8) for tag in ("elastic", "rigid")]),
    "fmu_paper_cases.py": (["{out}"], [f"case{k}.{ext}" for k in range(1, 8) for ext in ("fmu", "csv", "png")]),
    "parameter_studies.py": (["{out}"], ["d1_sweep.csv", "d1_sweep.png", "figure9_consistent.png"]),
    "active_damping.py": (["{out}"], ["bode.svg", "controller.fmu", "plant.fmu"]),
    "parametric_doe.py": (["{out}"], ["parametric.fmu", "doe.csv", "doe.png"]),
    "real_struts.py": (["-o", "{out}/transmissibility.png"], ["transmissibility.png"]),
    "calibrate_hexapod.py": (["{out}"], ["hexapod.toml", "frf.csv", "updated.toml", "calibration.html"]),
}


def test_every_example_is_covered():
    assert sorted(p.name for p in EXAMPLES.glob("*.py")) == sorted(CASES)


@pytest.mark.timeout(300)
@pytest.mark.parametrize("script", sorted(CASES))
def test_example_runs(script, tmp_path):
    args, files = CASES[script]
    out = tmp_path / "out"
    out.mkdir()
    r = subprocess.run([sys.executable, str(EXAMPLES / script), *(a.format(out=out) for a in args)],
                       capture_output=True, text=True, cwd=tmp_path)
    assert r.returncode == 0, r.stderr[-3000:]
    for name in files:
        assert (out / name).stat().st_size > 100, name
