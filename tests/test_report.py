"""The HTML report: every section, no network references, renders in headless Chromium; CLI."""
import json
import os
import re
import subprocess
import tempfile
from pathlib import Path

import numpy as np
import pytest

from vibmodel.cli import main
from vibmodel.presets.paper import paper_case
from vibmodel.report import build_report, render_html
from vibmodel.report.html import SECTIONS

CHROMIUM = "/usr/bin/chromium"


@pytest.fixture(scope="module")
def html_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("report") / "report.html"
    assert main(["report", "paper:1", "--loads", "paper:1", "-o", str(path)]) == 0
    return path


def test_sections_and_self_contained(html_file):
    text = html_file.read_text(encoding="utf-8")
    for sec in SECTIONS:
        assert f"id='{sec}'" in text, sec
    assert not re.search(r"(src|href)\s*=\s*['\"]?\s*(https?:)?//", text, re.I)
    assert "http://" not in text and "https://" not in text
    assert text.count("data:image/png;base64,") >= 2
    assert "consistent" in text and "Decoupled blocks" in text and "Forcing margins" in text


@pytest.mark.timeout(180)
def test_renders_in_headless_chromium(html_file, tmp_path):
    assert os.path.exists(CHROMIUM), "headless Chromium is required (apt-get install chromium)"
    shot = tmp_path / "shot.png"
    cmd = [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
           "--disable-background-networking", "--disable-component-update", "--disable-sync",
           f"--user-data-dir={tempfile.mkdtemp()}", f"--screenshot={shot}", "--window-size=1200,3000",
           html_file.resolve().as_uri()]
    subprocess.run(cmd, capture_output=True, timeout=150)
    assert shot.exists() and shot.stat().st_size > 10000
    import matplotlib.image as mpimg
    img = mpimg.imread(str(shot))[..., :3]
    # non-blank: many distinct colours, dark text on the page, and content far down (figures)
    assert img.std() > 0.05
    assert (img.mean(axis=2) < 0.3).mean() > 0.001
    rows_with_ink = np.flatnonzero((img.mean(axis=2) < 0.9).any(axis=1))
    assert rows_with_ink.max() > 1500


def test_json_and_rigid(capsys, tmp_path):
    out = tmp_path / "r.html"
    assert main(["report", "paper:4:rigid", "--loads", "paper:4", "-o", str(out), "--json",
                 "--beat-window", "30", "--damping", "0.02"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert set(SECTIONS) - {"time-histories"} <= set(d) and "time_histories" in d
    assert d["summary"]["dof"] == 4 and d["reading"]["reading"] == "consistent"
    assert d["beating"]["agree"]
    assert all(not r["infinite"] for r in d["resonances"]["rows"])


def test_response_cli(capsys, tmp_path):
    png = tmp_path / "f.png"
    assert main(["response", "paper:3", "--loads", "paper:3", "--t-end", "0.2", "--points", "101",
                 "-o", str(png), "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert len(d["t"]) == 101 and "theta_X" in d["outputs"]
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_response_cli_with_platform_file(capsys, tmp_path):
    from vibmodel.config import save
    f = tmp_path / "p.toml"
    save(paper_case(1).platform(), f)
    assert main(["response", str(f), "--loads", "paper:1", "--t-end", "0.1", "--points", "11"]) == 0
    assert "delta_Z" in capsys.readouterr().out


@pytest.mark.parametrize("argv,field", [
    (["response", "paper:1", "--loads", "paper:8"], "loads.case"),
    (["response", "paper:1", "--loads", "case1"], "--loads"),
    (["response", "paper:1", "--damping", "-0.1"], "--damping"),
    (["response", "paper:1", "--t-end", "-1"], "--t-end"),
    (["report", "paper:1:stiff", "-o", "x.html"], "FILE"),
])
def test_cli_bad_input(argv, field, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert field in err and len(err.strip().splitlines()) == 1
