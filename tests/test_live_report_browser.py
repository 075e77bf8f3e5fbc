"""The live report in a real browser (issue 23): the system Chromium driven by Playwright opens
``vibmodel report FILE --live PATHS`` from ``file://``. The page loads with no console error and no request
beyond its own file; every slider moves and the table, the Bode and transmissibility plots and the mode-shape
animation redraw; ``window.vibmodel.rebuild`` gives the eigenpulsations of ``vibmodel modes`` of the platform
file edited as text to 1e-10, its FRF and transmissibility equal the Python second-order solves, and a bad
value shows the command line's field error in the page. The update time is measured and printed (its limit
is asserted by benchmarks/bench_live_report.py, not here). A missing browser fails in CI (ci_tools)."""
from __future__ import annotations

import statistics

import numpy as np
import pytest
from ci_tools import need_module, require_tool
from live_tools import (
    HEXAPOD_PATHS,
    PAPER_PATHS,
    RIGID_PATHS,
    cli_error,
    edited_file,
    file_modes,
    platform_files,
    relative_error,
)

from vibmodel.analysis.transfer import frf, transmissibility
from vibmodel.cli import main
from vibmodel.commands.response import load_platform

CHROMIUM = "/usr/bin/chromium"
PATHS = {"paper": PAPER_PATHS, "hexapod": HEXAPOD_PATHS}
ALL_PATHS = {**PATHS, "rigid": RIGID_PATHS}
MAX_BYTES = 3 * 1024 * 1024
ZETA = 0.005                   # the report's default modal damping


@pytest.fixture(scope="module")
def browser():
    sync = need_module("playwright.sync_api")
    exe = require_tool("chromium", CHROMIUM)
    with sync.sync_playwright() as pw:
        b = pw.chromium.launch(executable_path=exe, args=["--no-sandbox", "--headless"])
        yield b
        b.close()


@pytest.fixture(scope="module")
def reports(tmp_path_factory):
    folder = tmp_path_factory.mktemp("live-report")
    files = platform_files(folder, rigid=True)
    out = {}
    for name, src in files.items():
        html = folder / f"{name}.html"
        assert main(["report", str(src), "--live", ALL_PATHS[name], "-o", str(html)]) == 0
        out[name] = (src, html)
    return out


class Page:
    """One opened report, with everything the page logged and requested."""

    def __init__(self, browser, html):
        self.console, self.requests = [], []
        self.page = browser.new_page(viewport={"width": 1200, "height": 1400})
        self.page.on("console", lambda m: self.console.append((m.type, m.text)))
        self.page.on("pageerror", lambda e: self.console.append(("pageerror", str(e))))
        self.page.on("request", lambda r: self.requests.append(r.url))
        self.page.goto(html.as_uri())
        self.page.wait_for_function("window.vibmodel && window.vibmodel.loaded", timeout=30000)

    def js(self, code, arg=None):
        return self.page.evaluate(code, arg)

    def rebuild(self, values):
        return self.js("v => window.vibmodel.rebuild(v)", values)

    def snapshot(self):
        return self.js("""() => ({table: document.querySelector('#live-modes').textContent,
            bode: document.querySelector('#live-bode svg').innerHTML,
            trans: document.querySelector('#live-trans svg').innerHTML,
            shape: JSON.stringify(window.vibmodelModeShapes.modes[1].ua),
            omega: window.vibmodel.state().eigenpulsations})""")


@pytest.fixture(params=sorted(PATHS))
def opened(request, browser, reports):
    src, html = reports[request.param]
    pg = Page(browser, html)
    yield request.param, src, html, pg
    pg.page.close()


def test_page_loads_offline_without_console_errors(opened):
    name, _, html, pg = opened
    assert html.stat().st_size <= MAX_BYTES
    assert [m for m in pg.console if m[0] in ("error", "pageerror")] == []
    assert pg.requests and all(u.startswith(("file:", "data:")) for u in pg.requests)
    assert [u for u in pg.requests if u.startswith("file:")] == [html.as_uri()]
    assert pg.js("document.getElementById('live-error').hidden")
    assert pg.js("document.querySelectorAll('.live-slider').length") == len(pg.js("window.vibmodel.parameters()"))


def test_each_slider_moves_and_the_page_redraws(opened):
    name, _, _, pg = opened
    params = pg.js("window.vibmodel.parameters()")
    for k, prm in enumerate(params):
        pg.js("window.vibmodel.reset()")
        before = pg.snapshot()
        slider = pg.page.locator(f"#live-s{k}")
        slider.focus()
        for _ in range(40):                                  # 4 % of the slider's travel, by the keyboard
            pg.page.keyboard.press("ArrowRight")
        after = pg.snapshot()
        value = float(pg.page.locator(f"#live-n{k}").input_value())
        assert value != prm["start"], prm["name"]
        assert pg.js("document.getElementById('live-error').hidden"), prm["name"]
        assert after["bode"] != before["bode"] and after["trans"] != before["trans"], prm["name"]
        if prm["name"] != "damping.zeta":                    # ζ moves the peaks' height, not the pulsations
            assert after["table"] != before["table"] and after["shape"] != before["shape"], prm["name"]
            assert after["omega"] != before["omega"], prm["name"]
        for w in after["omega"]:                              # the table shows the build's pulsations
            assert f"{w:.6g}"[:5] in after["table"].replace("e+", "e")
    assert [m for m in pg.console if m[0] in ("error", "pageerror")] == []


VALUES = {
    "paper": [{"body.mass": 12.5}, {"chains[0].bars[*].section.circle": 0.0072},
              {"body.mass": 4.0, "chains[0].bars[*].section.circle": 0.02, "damping.zeta": 0.03}],
    "hexapod": [{"body.mass": 14.0}, {"materials.steel.E": 1.1e11, "body.centre[2]": 0.04},
                {"chains[1].bars[1].section.tube[0]": 0.045, "chains[1].bars[1].section.tube[1]": 0.02,
                 "body.centre[1]": -0.03, "body.mass": 25.0}],
}


def test_eigenpulsations_equal_vibmodel_modes_of_the_edited_file(opened, tmp_path):
    name, src, _, pg = opened
    for k, values in enumerate(VALUES[name]):
        r = pg.rebuild(values)
        assert "error" not in r, r
        truth = file_modes(edited_file(src, values, tmp_path / f"{name}{k}.toml"))
        assert relative_error(r["eigenpulsations"], truth) < 1e-10, values
        assert r["eigenpulsations"] == sorted(r["eigenpulsations"])
        assert np.asarray(r["shapes"]).shape == (len(truth), len(truth))


def test_frf_and_transmissibility_equal_the_python_solves(opened, tmp_path):
    name, src, _, pg = opened
    values = VALUES[name][-1]
    w = pg.rebuild(values)["eigenpulsations"]
    omega = [0.3 * w[0], 0.9 * w[0], w[2] * 1.001, 2.0 * w[-1]]
    zeta = values.get("damping.zeta", ZETA)
    model = load_platform(str(edited_file(src, values, tmp_path / "e.toml"))).model()
    got = pg.js("w => window.vibmodel.frf(w)", omega)
    H, outs, ins = frf(model, omega, inputs="wrench", outputs=("displacement",), damping=zeta)
    assert got["outputs"] == list(outs) and got["inputs"] == list(ins)
    Hb = np.asarray(got["re"]) + 1j * np.asarray(got["im"])
    assert np.max(np.abs(Hb - H)) < 1e-9 * np.abs(H).max()
    one = pg.js("w => window.vibmodel.frf(w)", omega[1])
    assert np.allclose(np.asarray(one["re"]) + 1j * np.asarray(one["im"]), H[1], rtol=0, atol=1e-12 * np.abs(H).max())
    T = pg.js("w => window.vibmodel.transmissibility(w)", omega)
    Tb = np.asarray(T["re"]) + 1j * np.asarray(T["im"])
    Tp = np.stack([np.diag(t) for t in transmissibility(model, omega, damping=zeta)])
    assert np.max(np.abs(Tb - Tp) / np.abs(Tp)) < 1e-9


def test_bad_values_show_the_command_lines_field_error(opened, tmp_path, run_cli):
    name, src, _, pg = opened
    want = cli_error(run_cli, edited_file(src, {"body.mass": -1.0}, tmp_path / "bad.toml"))
    assert pg.rebuild({"body.mass": -1.0}) == {"error": want}
    good = pg.js("window.vibmodel.reset().eigenpulsations")
    box = pg.page.locator("#live-n0")                      # the first slider is body.mass in both files
    box.fill("-1")
    box.press("Enter")
    assert pg.page.locator("#live-error").is_visible()
    assert pg.page.locator("#live-error").text_content() == want
    assert pg.js("window.vibmodel.state().eigenpulsations") == good      # the last good model is kept
    assert pg.rebuild({"body.mass": float("nan")})["error"] == "body.mass: must be finite, got nan"
    if name == "hexapod":                                # a vector entry is named as the file indexes it
        want = cli_error(run_cli, edited_file(src, {"body.centre[0]": float("nan")}, tmp_path / "nan.toml"))
        assert pg.rebuild({"body.centre[0]": float("nan")}) == {"error": want}
    if name == "paper":
        err = pg.rebuild({"chains[0].bars[*].section.circle": 1e-7})["error"]
        assert err.startswith("chains[0].bars[*].section.circle: the platform is a mechanism"), err
    assert pg.rebuild({"no.such": 1.0})["error"].startswith("no.such: unknown live parameter")


def test_update_time_is_measured(opened):
    name, _, _, pg = opened
    pg.js("window.vibmodel.reset()")
    slider = pg.page.locator("#live-s0")
    slider.focus()
    times = []
    for _ in range(30):
        pg.page.keyboard.press("ArrowRight")
        times.append(pg.js("window.vibmodel.lastUpdateMs"))
    rebuild = pg.js("window.vibmodel.lastRebuildMs")
    assert all(t > 0 for t in times) and rebuild >= 0
    print(f"\nlive update ({name}): median {statistics.median(times):.1f} ms, max {max(times):.1f} ms "
          f"over 30 slider steps; model rebuild alone {rebuild:.2f} ms")


def test_a_rigid_chain_and_a_failed_check(browser, reports, tmp_path, run_cli):
    """Chain 1 rigid (4 coordinates, no live transmissibility) with the inertia tensor tuned: the
    eigenpulsations follow the edited file, and an inertia breaking the triangle inequality shows the
    command line's words for that file."""
    src, html = reports["rigid"]
    pg = Page(browser, html)
    assert [m for m in pg.console if m[0] in ("error", "pageerror")] == []
    assert pg.js("document.getElementById('live-trans')") is None
    values = {"body.inertia[0][0]": 0.02, "body.inertia[2][2]": 0.03, "chains[1].material.E": 1.5e11}
    r = pg.rebuild(values)
    truth = file_modes(edited_file(src, values, tmp_path / "r.toml"))
    assert len(truth) == 4 and relative_error(r["eigenpulsations"], truth) < 1e-10
    want = cli_error(run_cli, edited_file(src, {"body.inertia[0][0]": 100.0}, tmp_path / "bad.toml"))
    got = pg.rebuild({"body.inertia[0][0]": 100.0})["error"]
    assert want.startswith(got + ", got "), (got, want)
    pg.page.close()
