"""``vibmodel frf`` and ``vibmodel transmissibility`` on platform files: the numbers they write equal an
independent evaluation (python-control's own frequency response of the state space, and T(0) = I), and
bad options are one-line errors naming the option."""
from __future__ import annotations

import csv
import json
import subprocess
import sys

import numpy as np

import vibmodel

FLEX = (236.0, 33.0, 33.0, 1.2e8, 1e7, 1e7)


def run(*args: str, cwd=None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "vibmodel.cli", *args], capture_output=True, text=True, cwd=cwd,
                          timeout=600)


def test_frf_equals_python_control(tmp_path):
    path = tmp_path / "h.toml"
    vibmodel.save(vibmodel.hexapod_platform(flexure=FLEX, actuator_stiffness=4e7), path)
    r = run("frf", str(path), "--input", "F_Z", "--output", "delta_Z", "--points", "40", "--damping", "0.02",
            "-o", str(tmp_path / "frf.csv"), "--plot", str(tmp_path / "frf.png"), "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    rows = list(csv.DictReader(open(tmp_path / "frf.csv")))
    assert len(rows) == 40 and (tmp_path / "frf.png").stat().st_size > 1000
    sys_ = vibmodel.statespace(vibmodel.load(path).model(), outputs=("displacement",), damping=0.02)
    i, o = sys_.input_labels.index("F_Z"), sys_.output_labels.index("delta_Z")
    for w, re, im in zip(out["omega_rad_s"], out["re"], out["im"], strict=True):
        ref = complex(sys_(1j * w)[o, i])
        assert abs(complex(re, im) - ref) <= 1e-7 * abs(ref)     # python-control solves (sI − A) near resonance
    assert np.allclose([float(r["magnitude_db"]) for r in rows], 20 * np.log10(np.hypot(out["re"], out["im"])))


def test_transmissibility_of_a_steel_strut_file_starts_at_identity(tmp_path):
    path = tmp_path / "h.toml"
    vibmodel.save(vibmodel.hexapod_platform(flexure=FLEX, density=7850.0), path)
    assert "density = 7850.0" in path.read_text()
    r = run("transmissibility", str(path), "--omega-min", "1e-3", "--omega-max", "2e4", "--points", "30",
            "--strut-order", "3", "-o", str(tmp_path / "T.csv"), "--plot", str(tmp_path / "T.png"), "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["T0_is_identity"] is True and out["strut_modes"]
    T0 = np.array([[complex(out[f"{a}/base_{b}.re"][0], out[f"{a}/base_{b}.im"][0]) for b in
                    ("theta_X", "theta_Y", "theta_Z", "delta_X", "delta_Y", "delta_Z")]
                   for a in ("theta_X", "theta_Y", "theta_Z", "delta_X", "delta_Y", "delta_Z")])
    assert np.allclose(T0, np.eye(6), atol=1e-9)


def test_bad_options_are_named(tmp_path):
    r = run("frf", "paper:iv", "--input", "F_Q", "--output", "delta_Z")
    assert r.returncode == 2 and "--input" in r.stderr and len(r.stderr.strip().splitlines()) == 1
    r = run("transmissibility", "paper:iv", "--omega-min", "10", "--omega-max", "1")
    assert r.returncode == 2 and "--omega-min" in r.stderr
    r = run("transmissibility", "paper:iv", "--points", "nan")
    assert r.returncode == 2 and "--points" in r.stderr
