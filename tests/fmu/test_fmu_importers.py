"""Independent importers: Reference-FMUs' fmusim (built from ../shared/third_party) co-simulates
both FMUs like fmpy (1e-12 of each channel's peak) and integrates model exchange with CVode to its
tolerance, with no warning; fmpy's validator reports nothing."""
from __future__ import annotations

import subprocess

import fmpy
import numpy as np
import pytest
from _fmu_helpers import structured_input
from _tools import missing, shared_third_party
from fmpy.validation import validate_fmu
from scipy.linalg import expm

U0 = 1.5


@pytest.fixture(scope="session")
def fmusim(tmp_path_factory) -> str:
    script = shared_third_party() / "build-fmusim.sh"
    if not script.is_file():
        missing(str(script))
    out = tmp_path_factory.mktemp("fmusim")
    proc = subprocess.run(["bash", str(script), str(out)], capture_output=True, text=True, timeout=600)
    if proc.returncode != 0:
        missing(f"fmusim build (apt libsundials-dev libminizip-dev libxml2-dev zlib1g-dev): {proc.stderr[-500:]}")
    return str(out / "fmusim")


def read_csv(path) -> tuple[list[str], np.ndarray]:
    lines = path.read_text().strip().splitlines()
    names = [n.strip('"') for n in lines[0].split(",")]
    return names, np.array([[float(v) for v in line.split(",")] for line in lines[1:]])


def run_fmusim(exe, fmu_path, tmp_path, kind, inputs, extra=()):
    inp = tmp_path / "in.csv"
    inp.write_text("time," + ",".join(inputs) + "\n" + "\n".join(
        f"{t}," + ",".join([str(U0)] * len(inputs)) for t in (0.0, 2.0)) + "\n")
    out = tmp_path / f"out-{kind}.csv"
    proc = subprocess.run([exe, "--interface-type", kind, "--output-interval", "0.01", "--stop-time", "1",
                           "--input-file", str(inp), "--output-file", str(out), "--log-level", "warning",
                           *extra, str(fmu_path)], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "warning" not in (proc.stdout + proc.stderr).lower(), proc.stdout + proc.stderr
    return read_csv(out)


@pytest.mark.parametrize("version", [2, 3])
def test_fmusim_cs_equals_fmpy(fmusim, fmus, six_dof, version, tmp_path):
    names, data = run_fmusim(fmusim, fmus[version], tmp_path, "cs", list(six_dof.input_labels))
    t = np.arange(101) * 0.01
    u = np.full((101, six_dof.ninputs), U0)
    res = fmpy.simulate_fmu(fmus[version], stop_time=1.0, output_interval=0.01,
                            input=structured_input(t, u, list(six_dof.input_labels)), output=names[1:])
    ref = np.column_stack([res[n] for n in names[1:]])
    assert data[:, 1:].shape == ref.shape
    err = np.max(np.abs(data[:, 1:] - ref), axis=0) / np.max(np.abs(ref), axis=0)
    assert err.max() <= 1e-12, err


@pytest.mark.parametrize("version", [2, 3])
def test_fmusim_me_cvode_matches_exact(fmusim, fmus, six_dof, x_start, version, tmp_path):
    names, data = run_fmusim(fmusim, fmus[version], tmp_path, "me", list(six_dof.input_labels),
                             ("--solver", "cvode", "--tolerance", "1e-10"))
    A, B, C, D = (np.asarray(M) for M in (six_dof.A, six_dof.B, six_dof.C, six_dof.D))
    n, m = B.shape
    M = np.zeros((n + m, n + m))
    M[:n, :n], M[:n, n:] = A, B
    u = np.full(m, U0)
    ref = np.array([C @ (E[:n, :n] @ x_start + E[:n, n:] @ u) + D @ u
                    for E in (expm(M * t) for t in data[:, 0])])
    err = np.max(np.abs(data[:, 1:] - ref), axis=0) / np.max(np.abs(ref), axis=0)
    assert err.max() <= 1e-5, err      # CVode (relative tolerance 1e-10; fmusim sets its absolute tolerance)


@pytest.mark.parametrize("version", [2, 3])
def test_fmpy_validate_reports_nothing(fmus, version):
    assert validate_fmu(fmus[version]) == []
