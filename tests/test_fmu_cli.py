"""``vibmodel fmu`` / ``vibmodel simulate``: the platform FMU in fmpy under the paper's loads equals
the exact ZOH solution of the python-control model with the same sampled inputs."""
import subprocess
import sys

import numpy as np
import pytest
from scipy.linalg import expm

import vibmodel
from vibmodel.presets.paper import paper_case, paper_point_loads
from vibmodel.system import statespace


def run(*args):
    return subprocess.run([sys.executable, "-m", "vibmodel.cli", *args], capture_output=True, text=True)


def _zoh_reference(sys_, u, h):
    """x_{k+1} = Φ x_k + Γ u_k with [Φ Γ] from expm([[A, B], [0, 0]] h) — independent of the FMU."""
    n, m = sys_.A.shape[0], sys_.B.shape[1]
    E = expm(np.block([[sys_.A, sys_.B], [np.zeros((m, n + m))]]) * h)
    Phi, Gam = E[:n, :n], E[:n, n:]
    x = np.zeros(n)
    ys = []
    for k in range(u.shape[1]):
        ys.append(sys_.C @ x + sys_.D @ u[:, k])
        x = Phi @ x + Gam @ u[:, k]
    return np.array(ys)


@pytest.mark.parametrize("fmi,inputs", [("2", "paper-points"), ("3", "wrench")])
def test_fmu_cli_simulation_is_exact_zoh(tmp_path, fmi, inputs):
    fmu_path, csv = tmp_path / "p.fmu", tmp_path / "r.csv"
    r = run("fmu", "paper:i", "-o", str(fmu_path), "--fmi", fmi, "--inputs", inputs, "--damping", "0.01")
    assert r.returncode == 0, r.stderr
    h = 2e-3
    r = run("simulate", str(fmu_path), "--loads", "paper:1", "--t-end", "0.5", "--step", str(h), "-o", str(csv),
            "--plot", str(tmp_path / "r.png"))
    assert r.returncode == 0, r.stderr
    data = np.genfromtxt(csv, delimiter=",", names=True)
    model = vibmodel.paper_platform(0.2, (0.01,) * 3).model()
    loads = paper_case(1).loads
    ins = paper_point_loads(0.2) if inputs == "paper-points" else "wrench"
    sys_ = statespace(model, inputs=ins, damping=0.01)
    t = data["time"]
    u_pts = loads.evaluate(t, ["F1", "F2", "F3"])
    u = u_pts if inputs == "paper-points" else np.column_stack([p.wrench() for p in paper_point_loads(0.2)]) @ u_pts
    ref = _zoh_reference(sys_, u, h)
    for j, name in enumerate(sys_.output_labels):
        scale = np.abs(ref[:, j]).max()
        assert np.abs(data[name] - ref[:, j]).max() <= 1e-10 * scale, name
    assert (tmp_path / "r.png").stat().st_size > 10_000


def test_fmu_cli_bad_input(tmp_path):
    r = run("fmu", "paper:i", "-o", str(tmp_path / "x.fmu"), "--damping", "-0.1")
    assert r.returncode == 2 and "--damping" in r.stderr and not (tmp_path / "x.fmu").exists()
    r = run("simulate", str(tmp_path / "missing.fmu"), "--loads", "paper:1", "-o", str(tmp_path / "r.csv"))
    assert r.returncode == 2 and "not found" in r.stderr
