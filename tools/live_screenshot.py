"""The screenshot of docs/report.md's "Live report" section: the paper's platform with
``--live 'body.mass,chains[0].bars[*].section.circle,damping.zeta'``, opened in the system Chromium by
Playwright, the shell mass set to 14 kg, the live section saved as docs/figures/live_report.png.

    python tools/live_screenshot.py [OUT.png]
"""
from __future__ import annotations

import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PATHS = "body.mass,chains[0].bars[*].section.circle,damping.zeta"


def main(out: Path) -> None:
    from playwright.sync_api import sync_playwright

    from vibmodel.cli import main as cli
    tmp = Path(tempfile.mkdtemp())
    assert cli(["paper-config", "-o", str(tmp / "paper.toml")]) == 0
    html = tmp / "paper.html"
    assert cli(["report", str(tmp / "paper.toml"), "--live", PATHS, "-o", str(html)]) == 0
    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path="/usr/bin/chromium", args=["--no-sandbox", "--headless"])
        page = browser.new_page(viewport={"width": 1100, "height": 1400})
        page.goto(html.as_uri())
        page.wait_for_function("window.vibmodel && window.vibmodel.loaded", timeout=30000)
        page.evaluate("window.vibmodel.rebuild({'body.mass': 14.0})")
        page.locator("#live").screenshot(path=str(out))
        browser.close()
    print(f"wrote {out}")


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT / "docs" / "figures" / "live_report.png")
