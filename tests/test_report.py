"""``ballast report``: the page, driven in a real headless Chromium (Debian's package)."""

from __future__ import annotations

import io
import json
import os
import shutil

import numpy as np
import pytest

pytest.importorskip("plotly", reason="needs the 'report' extra")

import ballast  # noqa: E402
from ballast.io import write_plan  # noqa: E402
from ballast.report import write_report  # noqa: E402

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
ARGS = ["--headless=new", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
        "--disable-background-networking", "--disable-component-update", "--disable-sync",
        "--use-angle=swiftshader", "--enable-unsafe-swiftshader"]


def _browser():
    if CHROMIUM is None:
        if os.environ.get("CI"):
            pytest.fail("chromium is missing under CI: .ci/run installs Debian's chromium")
        pytest.skip("Debian's chromium is not installed (apt-get install chromium)")
    sync_api = pytest.importorskip("playwright.sync_api", reason="needs the 'report' extra")
    return sync_api


@pytest.fixture(scope="module")
def reports(tmp_path_factory):
    """Reports of a particle plan with its MuJoCo verification, and of a URDF robot's."""
    out = {}
    root = tmp_path_factory.mktemp("reports")
    for name in ("emergency-stop", "tiago-estop"):
        plan = ballast.plan(ballast.load_scenario(name))
        folder = write_plan(plan, root / name, figures=False)
        if name == "emergency-stop":
            pytest.importorskip("mujoco")
            from ballast.sim import verify

            verify(plan).write(folder, figures=False)
        out[name] = write_report(folder)
    return out


def _pixels(png: bytes) -> np.ndarray:
    from PIL import Image

    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=float)


@pytest.mark.parametrize("name", ["emergency-stop", "tiago-estop"])
def test_the_report_loads_offline_draws_and_animates_in_chromium(reports, name):
    """From file://, with every network request blocked and recorded: no request, no
    console error; the 3D view is drawn (its screenshot is not blank); moving the slider
    changes the drawn frame (two screenshots differ)."""
    sync_api = _browser()
    page_path = reports[name]
    with sync_api.sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        page = browser.new_page(viewport={"width": 1280, "height": 1400})
        errors, requests = [], []
        page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
        page.on("pageerror", lambda e: errors.append(str(e)))

        def route(r):
            if r.request.url.startswith("file://"):
                r.continue_()
            else:
                requests.append(r.request.url)
                r.abort()

        page.route("**/*", route)
        page.goto(page_path.as_uri(), wait_until="load")
        page.wait_for_selector("#robot-view .gl-container canvas", timeout=20000)
        page.wait_for_timeout(1500)
        scene = page.locator("#robot-view")
        first = _pixels(scene.screenshot())
        assert first.std() > 10.0  # drawn, not a blank area
        rail = page.locator("#robot-view .slider-rail-rect").bounding_box()
        page.mouse.click(rail["x"] + 0.8 * rail["width"], rail["y"] + rail["height"] / 2)
        page.wait_for_timeout(1500)
        second = _pixels(scene.screenshot())
        label = page.locator("#robot-view .slider-group text.slider-label").first.text_content()
        browser.close()
    assert np.abs(first - second).mean() > 0.05  # the robot moved
    assert "t = 0.00" not in label
    assert requests == []
    assert errors == [], errors


def test_the_summary_table_equals_summary_json(reports):
    sync_api = _browser()
    folder = reports["emergency-stop"].parent
    summary = json.loads((folder / "summary.json").read_text())
    with sync_api.sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        page = browser.new_page()
        page.goto(reports["emergency-stop"].as_uri(), wait_until="load")
        cells = page.eval_on_selector_all(
            "#summary td[data-key]", "tds => tds.map(td => [td.dataset.key, td.textContent])")
        verify_cells = page.eval_on_selector_all(
            "#verify td[data-key]", "tds => tds.map(td => [td.dataset.key, td.textContent])")
        browser.close()
    shown = dict(cells)
    numbers = {k: v for k, v in summary.items() if isinstance(v, int | float)
               and not isinstance(v, bool)}
    assert numbers and set(numbers) <= set(shown)
    for key, value in numbers.items():
        assert float(shown[key]) == value, key
    verify = json.loads((folder / "verify.json").read_text())
    assert float(dict(verify_cells)["compensated.cop_rms"]) == verify["compensated"]["cop_rms"]


def test_the_page_is_one_file_under_15_mb_for_paper(tmp_path):
    plan = ballast.plan(ballast.load_scenario("paper"))
    page = write_report(write_plan(plan, tmp_path / "paper", figures=False))
    from html.parser import HTMLParser

    class Tags(HTMLParser):
        external: list = []

        def handle_starttag(self, tag, attrs):
            attrs = dict(attrs)
            if (tag == "script" and "src" in attrs) or (tag == "link" and "href" in attrs) \
                    or (tag == "img" and not attrs.get("src", "data:").startswith("data:")):
                self.external.append((tag, attrs))

    parser = Tags()
    parser.feed(page.read_text())
    assert page.stat().st_size < 15e6
    assert parser.external == []  # every script, style and image is inlined
