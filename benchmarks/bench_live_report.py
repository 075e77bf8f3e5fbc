"""Live report (issue 23): one slider step in the system Chromium -- the WebAssembly rebuild of the
parametric model plus the redraw of the eigenpulsation table, the Bode and transmissibility plots and the
mode-shape data -- against the 50 ms goal; the paper's platform and the hexapod, 40 keyboard steps each,
timed in the page by ``performance.now()`` (``window.vibmodel.lastUpdateMs``).  Prints BENCH lines."""
from __future__ import annotations

import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parent / "tests"))

GOAL_MS = 50.0
STEPS = 40


def slider_times(browser: object, html: Path) -> tuple[list[float], list[float]]:
    """``(update ms, rebuild ms)`` of STEPS keyboard steps of the first slider."""
    page = browser.new_page(viewport={"width": 1200, "height": 1400})   # type: ignore[attr-defined]
    page.goto(html.as_uri())
    page.wait_for_function("window.vibmodel && window.vibmodel.loaded", timeout=30000)
    page.locator("#live-s0").focus()
    update, rebuild = [], []
    for _ in range(STEPS):
        page.keyboard.press("ArrowRight")
        update.append(page.evaluate("window.vibmodel.lastUpdateMs"))
        rebuild.append(page.evaluate("window.vibmodel.lastRebuildMs"))
    page.close()
    return update, rebuild


def main() -> None:
    from common import bench_line, median
    from live_tools import HEXAPOD_PATHS, PAPER_PATHS, platform_files
    from playwright.sync_api import sync_playwright

    from vibmodel.cli import main as cli
    tmp = Path(tempfile.mkdtemp())
    files = platform_files(tmp)
    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path="/usr/bin/chromium", args=["--no-sandbox", "--headless"])
        for name, paths in (("paper", PAPER_PATHS), ("hexapod", HEXAPOD_PATHS)):
            html = tmp / f"{name}.html"
            assert cli(["report", str(files[name]), "--live", paths, "-o", str(html)]) == 0
            update, rebuild = slider_times(browser, html)
            t, r = median(update), median(rebuild)
            print(bench_line(f"live_report_update_{name}", t, "ms", GOAL_MS, t / GOAL_MS,
                             f"a slider step rebuilds and redraws within {GOAL_MS:g} ms (median of {STEPS}; "
                             f"rebuild alone {r:.2f} ms, page {html.stat().st_size / 1e6:.2f} MB)", t < GOAL_MS))
        browser.close()


if __name__ == "__main__":
    main()
