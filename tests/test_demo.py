"""The main job (README's first command) runs end to end, shows its progress, and its outputs hold what they claim."""
import json
import re
import subprocess
import sys

import numpy as np
import pytest


@pytest.fixture(scope="module")
def demo(tmp_path_factory):
    out = tmp_path_factory.mktemp("demo") / "out"
    r = subprocess.run([sys.executable, "-m", "vibmodel.cli", "demo", "-o", str(out)], capture_output=True, text=True,
                       timeout=900)
    assert r.returncode == 0, r.stderr[-3000:]
    return out, r


@pytest.mark.timeout(900)
def test_demo_main_job(demo):
    out, _ = demo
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


def test_demo_announces_every_stage_and_shows_a_bar(demo):
    _, r = demo
    err = r.stderr
    from vibmodel.commands.demo import STAGES
    for k, stage in enumerate(STAGES, 1):
        head = f"[{k}/{len(STAGES)}] {stage.title}:"
        assert head in err, head
        after = err[err.index(head):]
        # the announcement comes first, then a tqdm bar of this stage reaching 100 %
        assert re.search(re.escape(stage.title) + r": +100%\|", after), stage.title


def test_demo_ends_with_report_path_and_summary_table(demo):
    out, r = demo
    lines = r.stdout.strip().splitlines()
    assert lines[0].split()[:3] == ["stage", "time", "result"]
    from vibmodel.commands.demo import STAGES
    for stage in STAGES:
        assert any(ln.startswith(stage.title) for ln in lines), stage.title
    report = next(ln for ln in lines if ln.startswith("report: "))
    assert report.split(": ", 1)[1] == str(out / "report.html")
    # the damping line names the worst-case mass of the robust set and IPOPT's status, as in damp.json
    d = json.loads((out / "damping" / "damp.json").read_text())
    worst = min(d["robust"], key=lambda x: x["min_damping_ratio"])
    start = next(i for i, ln in enumerate(lines) if ln.startswith("active damping"))
    row = " ".join(ln for ln in lines[start:start + 3] if not ln.startswith("sweeps"))
    assert f"{worst['mass']:g} kg" in row and d["status"] in row and "IPOPT" in row, row
