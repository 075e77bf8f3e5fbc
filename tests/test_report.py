"""The HTML report: rendered by headless Chromium (pixels and DOM), self-contained, its numbers
checked against closed forms; CLI."""
import json
import os
import re
import subprocess
import tempfile
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest
from ci_tools import missing

from vibmodel.cli import main
from vibmodel.presets.paper import paper_case
from vibmodel.report import build_report
from vibmodel.report.html import SECTIONS

CHROMIUM = "/usr/bin/chromium"
FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--no-first-run", "--disable-background-networking",
         "--disable-component-update", "--disable-sync", "--disable-quic"]


def require_chromium():
    if not os.path.exists(CHROMIUM):
        missing(f"headless Chromium at {CHROMIUM} (apt-get install chromium)")


def chromium(*args, timeout=150):
    cmd = [CHROMIUM, *FLAGS, f"--user-data-dir={tempfile.mkdtemp()}", *args]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)


#: every HTML report the project writes: (name, CLI arguments); each is rendered and checked
REPORTS = {
    "case1": ["paper:1", "--loads", "paper:1"],
    "case4_rigid_beats": ["paper:4:rigid", "--loads", "paper:4"],
    "published": ["paper:i:published", "--loads", "paper:1", "--damping", "0.02"],
    "hexapod": None,  # written from the hexapod-config defaults
}


@pytest.fixture(scope="module")
def reports(tmp_path_factory):
    d = tmp_path_factory.mktemp("reports")
    out = {}
    for name, argv in REPORTS.items():
        if argv is None:
            toml = d / "hexapod.toml"
            assert main(["hexapod-config", "-o", str(toml)]) == 0
            argv = [str(toml)]
        path = d / f"{name}.html"
        assert main(["report", *argv, "-o", str(path)]) == 0
        out[name] = path
    return out


class _Dom(HTMLParser):
    """Elements of a DOM dump: tags with attributes and the text inside."""

    def __init__(self):
        super().__init__()
        self.stack, self.elements = [], []

    def handle_starttag(self, tag, attrs):
        el = {"tag": tag, "attrs": dict(attrs), "text": []}
        self.elements.append(el)
        if tag not in ("meta", "img", "br", "input", "link", "path", "line", "rect", "polyline"):
            self.stack.append(el)

    def handle_endtag(self, tag):
        for i in range(len(self.stack) - 1, -1, -1):
            if self.stack[i]["tag"] == tag:
                del self.stack[i:]
                break

    def handle_data(self, data):
        for el in self.stack:
            el["text"].append(data)

    def find(self, tag=None, cls=None, **attrs):
        res = []
        for el in self.elements:
            if tag and el["tag"] != tag:
                continue
            if cls and cls not in (el["attrs"].get("class") or "").split():
                continue
            if all(el["attrs"].get(k.replace("_", "-")) == v for k, v in attrs.items()):
                res.append(el)
        return res


def text(el):
    return " ".join("".join(el["text"]).split())


@pytest.fixture(scope="module")
def doms(reports):
    require_chromium()
    out = {}
    for name, path in reports.items():
        r = chromium("--dump-dom", "--virtual-time-budget=3000", "--enable-logging=stderr", "--v=0",
                     path.resolve().as_uri())
        assert "<svg" in r.stdout, r.stderr[-2000:]
        # the page's scripts ran without an error (Chromium logs uncaught exceptions as CONSOLE lines)
        assert "Uncaught" not in r.stderr, [ln for ln in r.stderr.splitlines() if "CONSOLE" in ln]
        dom = _Dom()
        dom.feed(r.stdout)
        dom.raw = r.stdout
        out[name] = dom
    return out


@pytest.mark.timeout(400)
@pytest.mark.parametrize("name", list(REPORTS))
def test_screenshot_is_not_blank(reports, name, tmp_path):
    require_chromium()
    shot = tmp_path / "shot.png"
    chromium(f"--screenshot={shot}", "--window-size=1200,4000", reports[name].resolve().as_uri())
    assert shot.exists() and shot.stat().st_size > 10000
    import matplotlib.image as mpimg
    img = mpimg.imread(str(shot))[..., :3]
    assert img.std() > 0.05                                  # many colours, not a blank page
    assert (img.mean(axis=2) < 0.3).mean() > 0.001           # dark text/lines
    rows_with_ink = np.flatnonzero((img.mean(axis=2) < 0.9).any(axis=1))
    assert rows_with_ink.max() > 3000                        # content far down: figures were drawn


@pytest.mark.parametrize("name", list(REPORTS))
def test_dom_has_the_promised_figures_and_tables(doms, reports, name):
    dom = doms[name]
    data = json.loads(text(dom.find("script", id="report-data")[0]))
    dof = data["summary"]["dof"]
    for sec in SECTIONS:
        assert dom.find("section", id=sec), sec
    # a dB magnitude axis with a physical unit, and a phase axis in degrees
    db = [text(e) for e in dom.find("text", cls="db-axis")]
    # (the transmissibility diagram is dimensionless: motion per motion)
    assert db and all(re.fullmatch(r"magnitude \(dB re 1 ((rad|m)/(N|\(N·m\))|1)\)", t) for t in db), db
    assert [text(e) for e in dom.find("text", cls="phase-axis")][0] == "phase (deg)"
    # frequency in 1/s and in Hz on every diagram
    bode = dom.find("svg", cls="bode")
    assert bode and all("pulsation ω (1/s)" in text(e) and "frequency f (Hz)" in text(e) for e in bode)
    # labelled resonance markers
    assert any(text(e).startswith("mode ") for e in dom.find("text", cls="resonance-label"))
    # the channel selector offers every input→output pair (6 × 6) plus the default view
    assert len(dom.find("option")) == 36 + 1
    # one mode-shape figure per mode, each with a ghost, a displaced drawing and a caption naming
    # the dominant coordinates
    figs = dom.find("figure", cls="mode-shape")
    assert len(figs) == dof
    assert len(dom.find("svg", cls="mode-svg")) == dof
    assert len(dom.find("g", cls="ghost")) == dof and len(dom.find("g", cls="live")) == dof
    assert all("dominant:" in text(f) for f in figs)
    # the animation script redrew the pictures (its coordinates are unrounded; the static SVG's have 1 decimal)
    live = re.findall(r'<g class="live">(.*?)</g>', dom.raw)
    assert len(live) == dof and all(re.search(r'x1="\d+\.\d{4,}"', g) for g in live)
    # the resonance table has units in its header and in its gains
    tab = dom.find("table", cls="resonance-table")[0]
    head = text(tab)
    assert "(1/s)" in head and "(Hz)" in head and "Q = ω/Δω" in head
    assert re.search(r"\d (rad|m)/(N|\(N·m\))", head)
    # no empty table anywhere
    for t in dom.find("tbody"):
        assert text(t), "empty table"


def test_channel_selector_shows_any_pair(reports):
    """Opening the page at #channel=F_X|delta_Z shows that channel's diagram and hides the default view."""
    require_chromium()
    r = chromium("--dump-dom", "--virtual-time-budget=2000", reports["case1"].resolve().as_uri() + "#channel=F_X%7Cdelta_Z")
    dom = _Dom()
    dom.feed(r.stdout)
    views = {e["attrs"]["data-pair"]: "hidden" in e["attrs"] for e in dom.find("div", cls="bode-view")}
    assert views["F_X|delta_Z"] is False and views["default"] is True
    assert sum(not h for h in views.values()) == 1


@pytest.mark.parametrize("name", list(REPORTS))
def test_no_network_and_no_missing_file(reports, name):
    html = reports[name].read_text(encoding="utf-8")
    assert "Content-Security-Policy" in html and "default-src 'none'" in html
    assert not re.search(r"https?://", html)
    assert not re.search(r"(src|href)\s*=\s*['\"]?\s*//", html, re.I)
    # every link or source is a same-page anchor, a data: URI, or an existing file next to the report
    for ref in re.findall(r"(?<![\w-])(?:src|href)\s*=\s*['\"]([^'\"]*)['\"]", html):
        if ref.startswith(("#", "data:")):
            continue
        assert (reports[name].parent / ref).exists(), ref
    # anchors point at ids that exist
    ids = set(re.findall(r"id='([^']+)'", html))
    for ref in re.findall(r"href='#([^']+)'", html):
        assert ref in ids, ref


def test_numbers_match_closed_forms():
    """Q of an isolated mode with modal damping ζ is 1/(2ζ) and its half-power bandwidth 2ζp
    (single-degree-of-freedom closed form, ζ ≪ 1); the peak gain equals |H| at the peak computed
    from (ηK − ω²ηM + iω·C)⁻¹ with the assembled matrices."""
    import scipy.linalg as sla
    pc = paper_case(1)
    z = 0.005
    rep = build_report(pc.platform(), pc, damping=z)
    model = pc.platform().model()
    d = rep["data"]
    # delta_Z and theta_Z are decoupled single modes in case 1 (blocks {θZ}, {δZ})
    rows = {(r["input"], r["output"]): r for r in d["resonances"]["per_mode"]}
    r = rows[("F_Z", "delta_Z")]
    assert r["Q"] == pytest.approx(1 / (2 * z), rel=2e-3)
    assert r["bandwidth"] == pytest.approx(2 * z * r["eigenpulsation"], rel=2e-3)
    # independent: eigenpulsations and the damped FRF from the assembled pencil
    M, K = np.asarray(model.mass), np.asarray(model.stiffness)
    lam, phi = sla.eigh(K, M)
    p = np.sqrt(lam)
    assert sorted(d["modes"]["eigenpulsations"]) == pytest.approx(sorted(p), rel=1e-9)
    C = M @ phi @ np.diag(2 * z * p) @ phi.T @ M
    w = r["peak_frequency"]
    H = np.linalg.solve(K - w**2 * M + 1j * w * C, np.eye(6))   # coordinates = Δ for all elastic; η maps F to ηF
    from vibmodel.mechanics.screws import ETA
    Hw = H @ ETA
    assert r["peak_gain"] == pytest.approx(abs(Hw[5, 2]), rel=1e-6)
    assert r["unit"] == "m/N"
    assert d["summary"]["damping"] == z


def test_beating_window_covers_three_periods(reports):
    d = json.loads(re.search(r"<script type='application/json' id='report-data'>(.*?)</script>",
                             reports["case4_rigid_beats"].read_text(encoding="utf-8")).group(1))
    periods = [b["period"] for b in d["beating"]["predicted"]["beats"] if b["observable"]]
    assert periods, "case 4 with chain 1 rigid beats (forcing 40π near mode 1)"
    assert d["time_histories"]["t_end"] >= 3 * max(periods)
    assert d["beating"]["agree"]
    html = reports["case4_rigid_beats"].read_text(encoding="utf-8")
    assert "envelope" in html and "alt='beating outputs with envelopes'" in html


def test_mode_shapes_are_consistent_with_the_chains():
    """Along every chain, bar deformations and joint motions add up to the platform's motion at the
    chain's platform point, and the base end stays put (eqs. 10-12, 24)."""
    import vibmodel
    from vibmodel.report.modeshape import chain_segments, point_displacement
    for plat in (vibmodel.paper_platform(0.2, (0.03, 0.01, 0.02)),
                 vibmodel.paper_platform(0.2, (0.03, 0.01, 0.02), rigid_chain=1), vibmodel.hexapod_platform()):
        md = plat.model().modes()
        for k in range(md.dof):
            delta = md.shapes_delta[:, k]
            for chain in plat.chains:
                segs = chain_segments(chain, delta)
                top = point_displacement(delta, np.asarray(chain.bars[0].start))
                assert np.allclose(segs[0].ua, top, rtol=1e-8, atol=1e-10 * np.abs(top).max())
                assert np.allclose(segs[-1].ub, 0, atol=1e-9 * np.abs(top).max())
                for a, b in zip(segs, segs[1:], strict=False):    # a bar without a joint between keeps contact
                    if not any(np.allclose(j.at, b.a) for j in chain.joints):
                        assert np.allclose(a.ub, b.ua, atol=1e-9 * np.abs(top).max())


def test_json_and_rigid(capsys, tmp_path):
    out = tmp_path / "r.html"
    assert main(["report", "paper:4:rigid", "--loads", "paper:4", "-o", str(out), "--json",
                 "--beat-window", "30", "--damping", "0.02"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert {"summary", "reading", "modes", "mode_shapes", "resonances", "bode", "time_histories", "beating"} <= set(d)
    assert d["summary"]["dof"] == 4 and d["reading"]["reading"] == "consistent"
    assert d["beating"]["agree"]
    assert all(not r["infinite"] for r in d["resonances"]["rows"])
    assert d["time_histories"]["damping"] == 0.02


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


def test_style_module_builds_a_self_contained_page():
    from vibmodel.report.style import page, section, table
    html = page("t", [section("a", "A", table(["x (m)"], [[1.0]]))], data={"x": [1.0]})
    assert "<section id='a'>" in html and "report-data" in html and "default-src 'none'" in html
    with pytest.raises(ValueError):
        table(["x"], [])
    assert Path(__file__).exists()


def test_beat_window_of_a_report_with_bar_mass_counts_the_quasi_static_modes():
    """The report's time histories and beats of a platform whose bars have mass come from its quasi-static
    model: the default 60 s window must pass the sample limit, although the strut modes reach 1e7 1/s."""
    from dataclasses import replace

    import vibmodel
    from vibmodel.commands.common import MAX_RECORD_SAMPLES
    from vibmodel.commands.report import beat_window
    from vibmodel.presets.paper import parse_loads_spec

    steel = replace(vibmodel.hexapod_platform(density=7850.0, flexure=(1.2e8, 1.2e8, 1.2e8, 33.0, 33.0, 236.0),
                                              actuator_stiffness=2e6), strut_order=2)
    model = steel.model()
    w_full = float(np.max(model.modes().eigenpulsations))
    w_quasi = float(np.max(model.quasi_static.modes().eigenpulsations))
    assert 60.0 * 8 * w_full / np.pi > MAX_RECORD_SAMPLES > 60.0 * 8 * w_quasi / np.pi
    assert beat_window(model, parse_loads_spec("paper:1"), 60.0) == 60.0     # the report's default, given
