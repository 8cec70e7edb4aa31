"""Screenshot of a report's 3D view in headless Chromium, for the README:
``python docs/screenshot_report.py runs/tiago-estop/report.html docs/report-tiago-estop.png``."""

import shutil
import sys
from pathlib import Path

from playwright.sync_api import sync_playwright

ARGS = ["--headless=new", "--no-sandbox", "--disable-gpu", "--use-angle=swiftshader",
        "--enable-unsafe-swiftshader"]


def main(page_path: str, out: str) -> None:
    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=chromium, args=ARGS)
        page = browser.new_page(viewport={"width": 1200, "height": 900})
        page.goto(Path(page_path).resolve().as_uri(), wait_until="load")
        page.wait_for_selector("#robot-view .gl-container canvas", timeout=30000)
        page.wait_for_timeout(2000)
        rail = page.locator("#robot-view .slider-rail-rect").bounding_box()
        page.mouse.click(rail["x"] + 0.55 * rail["width"], rail["y"] + rail["height"] / 2)
        page.wait_for_timeout(2000)
        page.locator("#robot-view").screenshot(path=out)
        browser.close()


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
