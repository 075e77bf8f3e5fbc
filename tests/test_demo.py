"""The main job (README's first command) runs end to end and its outputs hold what they claim."""
import json
import subprocess
import sys

import numpy as np
import pytest


@pytest.mark.timeout(600)
def test_demo_main_job(tmp_path):
    out = tmp_path / "out"
    r = subprocess.run([sys.executable, "-m", "vibmodel.cli", "demo", "-o", str(out)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr[-3000:]
    summary = json.loads((out / "summary.json").read_text())
    # the published reading is within the paper's tolerance (0.5 %; 1 % for the noted low modes)
    assert summary["paper_tables"]["published_max_rel_dev"] < 0.01
    # the rigid limit: gap ∝ 1/s (two decades of s -> two decades of gap)
    rows = summary["rigid_limit"]["rows"]
    gaps = np.array([row["max_rel_gap_low4"] for row in rows[:6]])
    assert np.all(np.abs(gaps[:-1] / gaps[1:] / 100 - 1) < 0.05)
    # the FMUs co-simulated in fmpy equal the exact ZOH recursion
    for v in ("fmi2", "fmi3"):
        assert summary["fmu"][v]["rel_error_vs_exact_zoh"] < 1e-8
        assert (out / summary["fmu"][v]["fmu"]).stat().st_size > 10_000
    for name in ("report.html", "paper_tables.md", "rigid_limit.md", "paper_case1_fmu.png"):
        assert (out / name).stat().st_size > 200, name
    html = (out / "report.html").read_text()
    assert "http://" not in html and "https://" not in html
    # active damping stage: every closed-loop mode of case (iv) at least 10 % damped
    assert summary["damping"]["worst_case_min_damping_ratio"] >= 0.10
