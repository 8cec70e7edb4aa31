"""``ballast report``: the page, driven in a real headless Chromium (Debian's package)."""

from __future__ import annotations

import io
import json
import subprocess
import sys
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("plotly", reason="needs the 'report' extra")

from offline_browser import ARGS, CHROMIUM, offline, require_chromium  # noqa: E402

import ballast  # noqa: E402
from ballast.model.packages import resolve_uri  # noqa: E402
from ballast.output.io import write_plan  # noqa: E402
from ballast.report import write_report  # noqa: E402

BIN = Path(sys.executable).parent


def _browser():
    require_chromium()
    sync_api = pytest.importorskip("playwright.sync_api", reason="needs the 'report' extra")
    return sync_api


@contextmanager
def _offline_page(sync_api, path, height: int = 1000):
    """A page of ``path`` loaded from file:// in headless chromium, every other request
    blocked and recorded: yields (page, requests, console errors)."""
    with sync_api.sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        page = browser.new_page(viewport={"width": 1280, "height": height})
        requests, errors = offline(page)
        page.goto(path.as_uri(), wait_until="load")
        try:
            yield page, requests, errors
        finally:
            browser.close()


@pytest.fixture(scope="module")
def reports(tmp_path_factory):
    """Reports of a particle plan with its MuJoCo verification, and of a URDF robot's."""
    out = {}
    root = tmp_path_factory.mktemp("reports")
    for name in ("emergency-stop", "tiago-estop", "paper-fast", "tray-carry", "paper"):
        if name == "tiago-estop":
            pytest.importorskip("pinocchio", reason="needs the 'urdf' extra")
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
    with _offline_page(sync_api, reports[name], height=1400) as (page, requests, errors):
        page.wait_for_selector("#robot-view .gl-container canvas", timeout=20000)
        page.wait_for_timeout(1500)
        scene = page.locator("#robot-view")
        first = _pixels(scene.screenshot())
        assert first.std() > 10.0  # drawn, not a blank area
        rail = page.locator("#robot-view .slider-rail-rect").bounding_box()
        page.mouse.click(rail["x"] + 0.8 * rail["width"], rail["y"] + rail["height"] / 2)
        # the slider's label moves with the frame: wait for it (a loaded machine draws late)
        page.wait_for_function(
            "() => !document.querySelector('#robot-view .slider-group text.slider-label')"
            ".textContent.includes('t = 0.00')", timeout=20_000)
        page.wait_for_timeout(1000)
        second = _pixels(scene.screenshot())
        label = page.locator("#robot-view .slider-group text.slider-label").first.text_content()
    assert np.abs(first - second).mean() > 0.05  # the robot moved
    assert "t = 0.00" not in label
    assert requests == []
    assert errors == [], errors


# the units a person reads, to SI: the test's own table, not ballast.labels'
UNITS = {"mm": 1e-3, "m": 1.0, "ms": 1e-3, "s": 1.0, "N": 1.0, "deg": np.pi / 180, "N m": 1.0,
         "m/s²": 1.0, "m/s³": 1.0, "": 1.0, "rad": 1.0, "mrad": 1e-3, "µrad": 1e-6,
         "nrad": 1e-9}


def _parse(text: str):
    """(SI value, half of the last digit shown in SI) of "0.035 mm", or the text itself
    for yes / no / — and words."""
    text = text.strip()
    if text in ("yes", "no"):
        return text == "yes", 0.0
    if text == "—":
        return None, 0.0
    number, _, unit = text.partition(" ")
    try:
        value = float(number)
    except ValueError:
        return text, 0.0
    mantissa = number.lower().split("e")[0]
    decimals = len(mantissa.split(".")[1]) if "." in mantissa else 0
    exponent = int(number.lower().split("e")[1]) if "e" in number.lower() else 0
    assert unit in UNITS, f"unknown unit in {text!r}"
    return value * UNITS[unit], 0.5 * 10.0 ** (exponent - decimals) * UNITS[unit]


def _agree(shown: str, value) -> bool:
    got, half = _parse(shown)
    if isinstance(value, bool) or value is None or isinstance(value, str):
        return got == value
    if not np.isfinite(value):
        return got is None
    return abs(got - value) <= half * (1 + 1e-9) + 1e-15


def _cells(page, selector):
    return dict(page.eval_on_selector_all(
        selector, "tds => tds.map(td => [td.dataset.key, td.textContent])"))


@pytest.mark.parametrize("name", ["emergency-stop", "tiago-estop", "tray-carry"])
def test_the_tables_shown_with_units_equal_the_json(reports, name):
    """Every number of summary.json and verify.json is on the page with a unit, to the
    digits shown: "0.035 mm" is 3.5e-5 m ± 0.0005 mm; booleans read yes / no."""
    sync_api = _browser()
    folder = reports[name].parent
    summary = json.loads((folder / "summary.json").read_text())
    with _offline_page(sync_api, reports[name]) as (page, _, _):
        shown = _cells(page, "#summary td[data-key]")
        verify_shown = _cells(page, "#verify td[data-key]")
        labels = page.eval_on_selector_all("#summary th", "ths => ths.map(t => t.textContent)")
    scalars = {k: v for k, v in summary.items() if not isinstance(v, dict | list)}
    assert scalars and set(scalars) <= set(shown)
    for key, value in scalars.items():
        assert _agree(shown[key], value), (key, shown[key], value)
    assert "ZMP − corrected target, max (residual)" in labels  # names spelled out
    assert shown["residual"].endswith(" mm") and shown["seconds"].endswith(("ms", " s"))
    if (folder / "verify.json").is_file():
        verify = json.loads((folder / "verify.json").read_text())
        for side in ("frozen", "compensated"):
            for key, value in verify[side].items():
                assert _agree(verify_shown[f"{side}.{key}"], value), (side, key)


def test_each_section_is_there_exactly_when_its_data_is(reports):
    """fastest: paper-fast only; the world task: tray-carry only (a level-3 world task);
    physical limits: every plan (all compute wheel loads); MuJoCo: where verify.json is."""
    expect = {"paper-fast": {"fastest", "limits"}, "tray-carry": {"world-task", "limits"},
              "tiago-estop": {"limits"}, "paper": {"limits"},
              "emergency-stop": {"limits", "verify"}}
    for name, sections in expect.items():
        text = reports[name].read_text()
        present = {s for s in ("fastest", "world-task", "limits", "verify")
                   if f"id='section-{s}'" in text}
        assert present == sections, name


def _open(sync_api, path, script=None):
    """Load a page (:func:`_offline_page`); returns (requests, console errors, the value of
    ``script``)."""
    with _offline_page(sync_api, path) as (page, requests, errors):
        page.wait_for_timeout(1000)
        value = page.evaluate(script) if script else None
    return requests, errors, value


@pytest.mark.urdf
def test_tiago_is_drawn_with_its_meshes(reports):
    """The 3D view's triangles: TIAGo's visual meshes (decimated), thousands of faces,
    not sticks; and the moving part's vertices change between frames."""
    sync_api = _browser()
    requests, errors, value = _open(sync_api, reports["tiago-estop"], """async () => {
        const gd = document.getElementById('robot-view');
        const meshes = () => gd._fullData.filter(t => t.type === 'mesh3d');
        const faces = meshes().reduce((n, t) => n + t.i.length, 0);
        const arm = () => Array.from(meshes().find(t => t.name === 'compensated arm').x);
        const first = arm();
        const f = gd._transitionData._frames;
        await Plotly.animate(gd, [f[Math.floor(f.length / 2)].name], {mode: 'immediate',
            frame: {duration: 0, redraw: true}, transition: {duration: 0}});
        const later = arm();
        let moved = 0;
        for (let k = 0; k < first.length; k++) moved = Math.max(moved, Math.abs(first[k] - later[k]));
        return [meshes().length, faces, moved];
    }""")
    assert requests == [] and errors == [], errors
    n_meshes, faces, moved = value
    assert n_meshes >= 3 and faces > 5000
    assert moved > 1e-3  # [m]: the arm moves between the first and last frame


def _run_sweep(tmp_path):
    from test_sweep import _sweep_file

    path = _sweep_file(tmp_path, payloads=(0.0, 60.0), decels="[1.0, 3.0, 6.0]")
    out = tmp_path / "sweep"
    done = subprocess.run([str(BIN / "ballast"), "sweep", str(path), "--out", str(out),
                           "--workers", "1"], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    return out


def test_the_sweep_report_maps_each_outcome_with_units_and_its_boundary(tmp_path):
    """A sweep directory's page: one cell per combination, green (outcome 0) exactly where
    results.parquet says feasible; each hover names its row's values with their units; the
    boundary line has one segment per pair of neighbouring cells, one feasible and one not;
    no request, no error."""
    import pyarrow.parquet as pq

    sync_api = _browser()
    out = _run_sweep(tmp_path)
    page_path = write_report(out)
    rows = pq.read_table(out / "results.parquet").to_pylist()
    requests, errors, value = _open(sync_api, page_path, """() => {
        const gd = document.querySelector('[id^=sweep-map]')._fullData;
        const t = gd[0], line = gd[1];
        return [Array.from(t.x), Array.from(t.y), Array.from(t.z, r => Array.from(r)), t.text,
                Array.from(line.x), document.querySelector('#sweep-outcomes').textContent];
    }""")
    assert requests == [] and errors == [], errors
    xs, ys, z, text, line_x, outcomes = value
    assert len(xs) * len(ys) == len(rows)
    feasible = {}
    for row in rows:
        i, j = ys.index(row["motion.max_decel"]), xs.index(row["payload.mass"])
        feasible[i, j] = row["feasible"]
        assert (z[i][j] < 1.0) == row["feasible"]
        hover = text[i][j]
        assert f"payload.mass [kg] = {row['payload.mass']:g}" in hover
        assert f"motion.max_decel [m/s²] = {row['motion.max_decel']:g}" in hover
        assert ("feasible: yes" if row["feasible"] else "feasible: no") in hover
    pairs = sum(feasible[i, j] != feasible[i + di, j + dj] for (i, j) in feasible
                for di, dj in ((0, 1), (1, 0)) if (i + di, j + dj) in feasible)
    assert len(line_x) == 3 * pairs  # each segment: two ends and a break
    assert any(not f for f in feasible.values()) and any(feasible.values())  # the test can see a border
    assert f"{sum(feasible.values())}" in outcomes


def test_the_comparison_of_two_runs_draws_both_and_their_difference(reports):
    """paper against tray-carry's page: both runs' ZMP and degree on the same axes, and the
    summaries' numbers and their difference, units parsed, equal the two JSON files'."""
    sync_api = _browser()
    a, b = reports["paper"].parent, reports["paper-fast"].parent
    page_path = write_report(a, other=b)
    requests, errors, value = _open(sync_api, page_path, """() => {
        const gd = document.getElementById('compare-plot')._fullData;
        const rows = [...document.querySelectorAll('#compare tr')].slice(1).map(
            tr => [...tr.querySelectorAll('td')].map(td => [td.dataset.key || '', td.textContent]));
        return [gd.length, gd.map(t => t.y.length), rows];
    }""")
    assert requests == [] and errors == [], errors
    n_traces, lengths, rows = value
    sa, sb = (json.loads((d / "summary.json").read_text()) for d in (a, b))
    assert n_traces == 6 and lengths[:3] == [sa["samples"]] * 3 and lengths[3:] == [sb["samples"]] * 3
    checked = 0
    for (key, va), (_, vb), (_, diff) in rows:
        x, y = sa.get(key), sb.get(key)
        assert _agree(va, x) and _agree(vb, y), key
        if isinstance(x, int | float) and isinstance(y, int | float) and not isinstance(x, bool):
            got, half = _parse(diff)
            assert abs(got - (y - x)) <= half * (1 + 1e-9) + 1e-15, key
            checked += 1
    assert checked > 10


def test_an_estop_analysis_gets_a_page(tmp_path):
    """The e-stop page: min degree against trigger time for every response, and each
    response's hardest tip-free deceleration with its unit, equal to estop.json."""
    from ballast.estop.analysis import analyse, write_estop
    from ballast.estop.responses import EStop

    sync_api = _browser()
    drive = ballast.plan(ballast.load_scenario("paper-estop"))
    write_estop(analyse(drive, EStop(4.0, 30.0, 0.02), 12, find_decel=True), drive,
                tmp_path / "estop", figures=False)
    page_path = write_report(tmp_path / "estop")
    record = json.loads((tmp_path / "estop" / "estop.json").read_text())
    requests, errors, value = _open(sync_api, page_path, """() => [
        document.getElementById('estop-plot')._fullData.filter(t => t.type === 'scatter')
            .map(t => [t.name, t.x.length]),
        Object.fromEntries([...document.querySelectorAll('table[id^=estop-] td[data-key]')]
            .map(td => [td.closest('table').id + '/' + td.dataset.key, td.textContent]))]""")
    assert requests == [] and errors == [], errors
    traces, cells = value
    assert {n for n, _ in traces} == set(record["responses"]) and all(k == 12 for _, k in traces)
    for response, numbers in record["responses"].items():
        shown = cells[f"estop-{response}/hardest_decel"]
        assert shown.endswith("m/s²") and _agree(shown, numbers["hardest_decel"])
    # each response's worst trigger planned (worst/<response>/) has its own page, linked
    text = page_path.read_text()
    for response in record["responses"]:
        assert (tmp_path / "estop" / "worst" / response / "report.html").is_file()
        assert f"href='worst/{response}/report.html'" in text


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


OTHERS = sorted((Path(__file__).parents[1] / "scenarios_urdf").glob("*.toml")) + sorted(
    (Path(__file__).parents[1] / "scenarios").glob("*.toml"))


@pytest.mark.parametrize("path", OTHERS, ids=[p.stem for p in OTHERS])
def test_reports_of_scenario_files_written_by_others_open_and_agree(path, tmp_path):
    """Scenario files not written for ballast's built-ins (PR2's and TIAGo Pro's URDFs,
    particle robots): the page is under 15 MB, opens with no request and no console error,
    draws its robot, and its summary table agrees with summary.json."""
    if "urdf" in path.parent.name:
        pytest.importorskip("pinocchio", reason="needs the 'urdf' extra")
    sync_api = _browser()
    plan = ballast.plan(ballast.load_scenario(str(path)))
    folder = write_plan(plan, tmp_path / path.stem, figures=False)
    page_path = write_report(folder)
    assert page_path.stat().st_size < 15e6
    requests, errors, value = _open(sync_api, page_path, """() => [
        document.getElementById('robot-view')._fullData.length,
        Object.fromEntries([...document.querySelectorAll('#summary td[data-key]')]
            .map(td => [td.dataset.key, td.textContent]))]""")
    assert requests == [] and errors == [], errors
    n_traces, shown = value
    assert n_traces >= 8
    summary = json.loads((folder / "summary.json").read_text())
    for key, value in summary.items():
        if not isinstance(value, dict | list):
            assert _agree(shown[key], value), (key, shown[key], value)


def test_the_fastest_drive_section_draws_the_four_drives_and_their_times(reports):
    """paper-fast's section: the four speed profiles of SPEC §10 recomputed from the limits
    found, each ending at rest at the path's length, and the drive times of summary.json."""
    sync_api = _browser()
    folder = reports["paper-fast"].parent
    summary = json.loads((folder / "summary.json").read_text())
    requests, errors, value = _open(sync_api, reports["paper-fast"], """() => [
        document.getElementById('fastest-plot')._fullData.filter(t => t.x.length > 1)
            .map(t => [t.name, Array.from(t.x).at(-1), Array.from(t.y).at(-1)]),
        Object.fromEntries([...document.querySelectorAll('#fastest td[data-key]')]
            .map(td => [td.dataset.key, td.textContent]))]""")
    assert requests == [] and errors == [], errors
    traces, cells = value
    assert len(traces) == 4
    length = float(np.hypot(*np.subtract(summary["scenario_spec"]["motion"]["goal"],
                                         summary["scenario_spec"]["motion"]["start"])))
    for name, s_end, v_end in traces:
        assert abs(s_end - length) < 5e-3 and abs(v_end) < 1e-2, name
    for key in ("duration", "duration_limits", "duration_frozen", "duration_frozen_toppra"):
        assert _agree(cells[key], summary[key]), key


@pytest.mark.urdf
def test_an_unreadable_visual_falls_back_to_collision_shapes_then_to_sticks(tmp_path):
    """A link whose visual mesh is not a mesh is drawn by its collision box (12 triangles,
    the box's size); links with no shape at all leave the arm to the sticks."""
    pytest.importorskip("pinocchio", reason="needs the 'urdf' extra")
    pytest.importorskip("trimesh", reason="needs the 'report' extra")
    from test_properties_rigid import random_robot

    from ballast.model import build_model
    from ballast.report.shapes import robot_parts

    urdf, robot, motion = random_robot(3)
    (tmp_path / "broken.stl").write_text("not a mesh")
    box = ('<visual><geometry><mesh filename="broken.stl"/></geometry></visual>'
           '<collision><origin xyz="0 0 0.1"/><geometry><box size="0.1 0.2 0.3"/></geometry>'
           '</collision>')
    with_box = urdf.replace('<link name="l0">', f'<link name="l0">{box}', 1)
    for text, name in ((with_box, "box.urdf"), (urdf, "bare.urdf")):
        (tmp_path / name).write_text(text)
        data = {"name": "r", "robot": {**robot, "urdf": name}, "motion": motion,
                "solver": {"dt": 0.01, "rest": 0.2}}
        sc = ballast.scenario_from_dict(data, "r.toml", base_dir=tmp_path)
        model = build_model(sc)
        moving = [p for p in robot_parts(model, resolve_uri(sc.robot.urdf)) if p.moving]
        if name == "box.urdf":
            assert len(moving) == 1 and len(moving[0].faces) == 12
            extent = moving[0].vertices.max(axis=0) - moving[0].vertices.min(axis=0)
            assert np.allclose(extent, [0.1, 0.2, 0.3])
        else:
            assert moving == []  # the page draws this arm as sticks


def test_particle_bodies_are_spheres_of_their_mass_at_their_place():
    """The paper's robot: one sphere per moving body, of radius (3 m / (4 π 1000 kg/m³))^⅓,
    centred on the body's particle when posed by the kinematics."""
    pytest.importorskip("trimesh", reason="needs the 'report' extra")
    from ballast.model import build_model
    from ballast.report.shapes import pose_parts, robot_parts

    model = build_model(ballast.load_scenario("paper"))
    parts = robot_parts(model)
    spheres = [p for p in parts if p.color == "#4c78a8"]
    masses = model.body_mass[1:]
    assert len(spheres) == int((masses > 0).sum())
    kin = model.forward(model.q0[None] + 0.3)
    posed = pose_parts(model, kin, spheres, urdf=False)[0]
    start = 0
    for part, mass, centre in zip(spheres, masses[masses > 0], kin.particles[0, 1:][masses > 0],
                                  strict=True):
        v = posed[start:start + len(part.vertices)]
        start += len(part.vertices)
        radius = (3 * mass / (4 * np.pi * 1000.0)) ** (1 / 3)
        assert np.allclose(np.linalg.norm(v - centre, axis=1), radius, rtol=1e-9)


def test_the_limits_plots_keep_every_bins_extremes():
    """A long trace is thinned to its per-bin minimum and maximum: the global extremes and
    each bin's stay, in time order, in at most 3002 points."""
    from ballast.report.sections import MAX_POINTS, _envelope

    rng = np.random.default_rng(5)
    t = np.arange(20_011) * 1e-3
    y = np.cumsum(rng.normal(size=t.size))
    thin = _envelope(t, y)
    assert len(thin["x"]) <= MAX_POINTS + 2 and np.all(np.diff(thin["x"]) > 0)
    assert thin["y"].min() == y.min() and thin["y"].max() == y.max()
    edges = np.linspace(0, t.size, MAX_POINTS // 2 + 1).astype(int)
    for a, b in zip(edges[:-1], edges[1:], strict=True):
        inside = (thin["x"] >= t[a]) & (thin["x"] <= t[b - 1])
        assert thin["y"][inside].min() == y[a:b].min() and thin["y"][inside].max() == y[a:b].max()
    short = _envelope(t[:100], y[:100])
    assert np.array_equal(short["y"], y[:100])


@pytest.mark.urdf
def test_a_long_tiago_plan_stays_under_15_mb(tmp_path):
    """tiago-estop with 8 s of rest on each side (19 171 samples): the meshes' frames and the
    thinned limits' plots keep the page under 15 MB."""
    pytest.importorskip("pinocchio", reason="needs the 'urdf' extra")
    sc = ballast.load_scenario("tiago-estop")
    sc = sc.model_copy(update={"solver": sc.solver.model_copy(update={"rest": 8.0})})
    plan = ballast.plan(sc)
    assert plan.samples > 19_000
    page = write_report(write_plan(plan, tmp_path / "long", figures=False))
    assert page.stat().st_size < 15e6


def test_an_online_run_gets_its_section_with_the_numbers_of_online_json(tmp_path):
    """``ballast online`` then ``ballast report``: the online section's table names the four
    arms with online.json's minimum degrees, to the digits shown; a plain plan has none."""
    import re
    from importlib import resources

    from ballast.cli import main

    text = resources.files("ballast.scenario").joinpath("builtin",
                                                       "paper-online.toml").read_text()
    text = re.sub(r"(?m)^dt = .*$", "dt = 0.005", text)
    text = re.sub(r"(?m)^rest = .*$", "rest = 0.5", text)
    path = tmp_path / "short.toml"
    path.write_text(text)
    out = tmp_path / "run"
    assert main(["online", str(path), "--horizon", "0.8", "--no-figures", "--out", str(out)]) == 0
    assert main(["report", str(out)]) == 0
    page = (out / "report.html").read_text()
    assert page.count("id='section-online'") == 1
    record = json.loads((out / "online.json").read_text())
    arms = {"online": record} | record["compare"]
    shown = dict(re.findall(r"<tr><th>(\w+)</th><td data-key='min_degree'>([-0-9.]+)</td>",
                            page))
    assert set(shown) == {"frozen", "preview", "online", "offline"}
    for name, value in shown.items():
        assert abs(float(value) - arms[name]["min_degree"]) <= 0.0005, name
    plain = tmp_path / "plain"
    assert main(["plan", str(path), "--no-figures", "--out", str(plain)]) == 0
    assert main(["report", str(plain)]) == 0
    assert "section-online" not in (plain / "report.html").read_text()


def test_a_sweep_over_words_draws_them_at_their_positions(tmp_path):
    """A sweep may vary a field of words (``motion.kind``): its map puts them at 0, 1, ...
    with the words as tick labels, each cell's hover naming them (it raised on ':g')."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    from ballast.report.other import sweep_page

    rows = [{"payload.mass": m, "motion.kind": k, "feasible": m < 50.0, "min_degree": 0.4,
             "min_degree_free": 0.3, "reason": "" if m < 50.0 else "slip"}
            for m in (0.0, 60.0) for k in ("path", "s-curve")]
    (tmp_path / "results.parquet").mkdir()
    pq.write_table(pa.Table.from_pylist(rows), tmp_path / "results.parquet" / "part-0.parquet")
    (tmp_path / "sweep.json").write_text(json.dumps(
        {"source": "words", "fields": ["payload.mass", "motion.kind"], "combinations": 4}))
    page = sweep_page(tmp_path)
    assert '"ticktext":["path","s-curve"]' in page.replace(" ", "")
    assert page.count("motion.kind = s-curve") == 2 and page.count("motion.kind = path") == 2
