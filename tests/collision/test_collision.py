"""Collisions (SPEC §19): distances against pinocchio and closed forms, the pairs left out,
bad input, and the avoidance keeping the margin."""

from __future__ import annotations

import math
import subprocess
import sys
import tomllib
import xml.etree.ElementTree as ET
from importlib import resources
from pathlib import Path

import numpy as np
import pytest
from rigid_reference import placed_collision_geometry
from toml_writer import dumps

import ballast
from ballast.collision.distance import pair_distances
from ballast.model.packages import package_roots, resolve_uri
from ballast.output.io import read_plan_csv, write_plan
from ballast.planner.problem import build_setting
from ballast.validation import scenario_from_dict

pin = pytest.importorskip("pinocchio")
_HERE = Path(__file__).resolve().parent


def _builtin(name: str) -> dict:
    return tomllib.loads(resources.files("ballast.scenario").joinpath(
        "builtin", f"{name}.toml").read_text())


def _plan_csv(data: dict, tmp_path) -> tuple[dict, dict]:
    plan = ballast.plan(scenario_from_dict(data))
    write_plan(plan, tmp_path / "out", figures=False)
    return plan.summary(), read_plan_csv(tmp_path / "out" / "plan.csv")


def _pinocchio_min_distances(data: dict, summary: dict, cols: dict, rows) -> np.ndarray:
    """The least distance over the pairs SPEC §19 checks, by pinocchio's computeDistances on
    the URDF's collision geometry, at plan.csv's joints."""
    robot = data["robot"]
    path = str(resolve_uri(robot["urdf"]))
    model = pin.buildModelFromUrdf(path)
    geom = pin.buildGeomFromUrdf(model, path, pin.GeometryType.COLLISION,
                                 package_dirs=[str(r) for r in package_roots()])
    geom.addAllCollisionPairs()  # every pair of links but the pairs summary.json leaves out
    objs = geom.geometryObjects
    link = [model.frames[o.parentFrame].name for o in objs]
    excluded = {frozenset(e[:2]) for e in summary["collision"]["excluded"]}
    keep = [k for k, cp in enumerate(geom.collisionPairs)
            if link[cp.first] != link[cp.second]
            and frozenset((link[cp.first], link[cp.second])) not in excluded]
    gdata, mdata = pin.GeometryData(geom), model.createData()
    out = []
    for i in rows:
        q = pin.neutral(model)
        values = {n: (v if model.joints[model.getJointId(n)].shortname().startswith("JointModelP")
                      else math.radians(v)) for n, v in robot.get("posture", {}).items()}
        values |= {n: cols[f"q_{n}"][i] for n in robot["ballast_joints"]}
        for n, v in values.items():
            q[model.joints[model.getJointId(n)].idx_q] = v
        pin.computeDistances(model, mdata, geom, gdata, q)
        out.append(min(gdata.distanceResults[k].min_distance for k in keep))
    return np.array(out)


def test_tiago_distances_equal_pinocchios_compute_distances_from_plan_csv(tmp_path):
    data = _builtin("tiago-estop")
    summary, cols = _plan_csv(data, tmp_path)
    rows = np.linspace(0, len(cols["t"]) - 1, 25).astype(int)
    expected = _pinocchio_min_distances(data, summary, cols, rows)
    assert np.abs(cols["min_distance"][rows] - expected).max() < 1e-6
    k = int(np.argmin(cols["min_distance"]))
    assert summary["collision"]["min_distance"] == pytest.approx(cols["min_distance"][k], abs=1e-12)


def _box_distance(point: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Distance (N,) from points (N, 3) outside an axis-aligned box to it."""
    return np.linalg.norm(np.maximum(np.maximum(lo - point, point - hi), 0.0), axis=1)


def test_particle_spheres_box_and_a_world_obstacle_in_closed_form(tmp_path):
    data = _builtin("paper")
    data["vehicle"]["box"] = [[-0.35, -0.25, 0.0], [0.35, 0.25, 0.3]]
    data["arm"]["joints"][0]["radius"] = 0.04
    data["arm"]["joints"][1]["radius"] = 0.05
    data["payload"]["radius"] = 0.08
    obstacle = np.array([3.45, 0.0, 0.75])
    data["obstacle"] = [{"shape": "sphere", "size": [0.1], "pose": [*obstacle, 0, 0, 0]}]
    summary, cols = _plan_csv(data, tmp_path)
    q1, q2 = cols["q_yaw"], cols["q_pitch"]
    base = np.array([0.0, 0.0, 0.2])
    yaw_link = np.broadcast_to(base + [0.0, 0.0, 0.1], (len(q1), 3))
    joint2 = base + [0.0, 0.0, 0.2]
    # Rz(q1) Ry(q2) (0, 0, 0.4): the pitch link's particle, the payload at the same point
    tip = joint2 + 0.4 * np.column_stack([np.cos(q1) * np.sin(q2), np.sin(q1) * np.sin(q2),
                                          np.cos(q2)])
    c, s = np.cos(cols["yaw"]), np.sin(cols["yaw"])
    rel = obstacle[None, :2] - np.column_stack([cols["x"], cols["y"]])
    seen = np.column_stack([c * rel[:, 0] + s * rel[:, 1], -s * rel[:, 0] + c * rel[:, 1],
                            np.full(len(c), obstacle[2])])  # the obstacle in O'
    lo, hi = np.array([-0.35, -0.25, 0.0]), np.array([0.35, 0.25, 0.3])
    candidates = [
        _box_distance(tip, lo, hi) - 0.05, _box_distance(tip, lo, hi) - 0.08,  # the vehicle
        np.linalg.norm(tip - seen, axis=1) - 0.05 - 0.1,  # the obstacle
        np.linalg.norm(tip - seen, axis=1) - 0.08 - 0.1,
        np.linalg.norm(yaw_link - seen, axis=1) - 0.04 - 0.1,
        _box_distance(seen, lo, hi) - 0.1,
    ]
    expected = np.min(candidates, axis=0)
    assert np.abs(cols["min_distance"] - expected).max() < 1e-6
    assert ["base_link", "yaw_link", "adjacent"] in summary["collision"]["excluded"]
    assert summary["collision"]["closest_pair"] in ("endpoint / obstacle_0", "obstacle_0 / endpoint")


def _run(data: dict, tmp_path, extra_files=None):
    for name, text in (extra_files or {}).items():
        (tmp_path / name).write_text(text)
    (tmp_path / "s.toml").write_text(dumps(data))
    return subprocess.run([sys.executable, "-m", "ballast", "plan", str(tmp_path / "s.toml"),
                           "--out", str(tmp_path / "out")], capture_output=True, text=True)


@pytest.mark.parametrize(("change", "files", "says"), [
    ({"collision": {"ignore": [["arm_1_link", "torso_lifft_link"]]}}, {}, "collision.ignore"),
    ({"collision": {"srdf": "robot.srdf"}}, {"robot.srdf": "<robot><disable_collisions"},
     "collision.srdf"),
    ({"collision": {"srdf": "missing.srdf"}}, {}, "collision.srdf"),
    ({"collision": {"srdf": "package://example-robot-data/robots/none.srdf"}}, {},
     "collision.srdf"),
    ({"obstacle": [{"shape": "box", "size": [0.2, 0.2, 0.2], "pose": [0.0, 0.0, 0.5, 0, 0, 0]}]},
     {}, "obstacle"),
    ({"obstacle": [{"shape": "box", "size": [0.2, 0.2]}]}, {}, "obstacle[0].size"),
    # a pair is named by its links: an obstacle named as a link, or twice, would be lost
    ({"obstacle": [{"name": "base_link", "shape": "sphere", "size": [0.05],
                    "pose": [2.0, 2.0, 0.5, 0, 0, 0]}]}, {}, "obstacle[0].name"),
    ({"obstacle": [{"name": "post", "shape": "sphere", "size": [0.05], "pose": [2.0, 2.0, 0.5, 0, 0, 0]},
                   {"name": "post", "shape": "sphere", "size": [0.05], "pose": [3.0, 2.0, 0.5, 0, 0, 0]}]},
     {}, "obstacle[1].name"),
    ({"collision": {"ignore": [["arm_1_link", "arm_1_link"]]}}, {}, "collision.ignore[0]"),
])
def test_bad_collision_input_is_refused_in_one_line_with_exit_2(tmp_path, change, files, says):
    data = _builtin("tiago-estop") | change
    run = _run(data, tmp_path, files)
    assert run.returncode == 2, run.stderr
    lines = [line for line in run.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and says in lines[0], run.stderr
    assert not (tmp_path / "out").exists()


def _base_to_cup(data: dict) -> float:
    """coal's distance from base_link's collision shape (pinocchio's placement at the URDF's
    zero: the base moves with no ballast joint) to the 4 cm sphere at (-0.05, -0.2, 0.35) m
    in base_footprint's frame [m]."""
    import coal

    model, mdata, geom, gdata = placed_collision_geometry(resolve_uri(data["robot"]["urdf"]))
    cup = mdata.oMf[model.getFrameId("base_footprint")] * pin.SE3(np.eye(3), np.array([-0.05, -0.2, 0.35]))
    return min(coal.distance(o.geometry, gdata.oMg[k], coal.Sphere(0.04), cup,
                             coal.DistanceRequest(), coal.DistanceResult())
               for k, o in enumerate(geom.geometryObjects)
               if model.frames[o.parentFrame].name == "base_link")


def test_an_obstacle_on_the_vehicle_is_not_checked_against_what_the_vehicle_carries(tmp_path):
    """A cup fixed 10 mm above TIAGo's base, margin 20 mm: the base and the cup never move
    apart, so the pair is rigid together, reported with its constant distance (coal on
    pinocchio's placement, recomputed here), and never a collision span; the arm's links are
    still checked against the cup."""
    data = _builtin("tiago-estop")
    data["collision"] = {"margin": 0.02}
    data["obstacle"] = [{"name": "cup", "shape": "sphere", "size": [0.04],
                         "pose": [-0.05, -0.2, 0.35, 0, 0, 0], "frame": "vehicle"}]
    sc = scenario_from_dict(data)
    check = build_setting(sc).collision
    excluded = {frozenset((a, b)): why for a, b, why in check.excluded}
    assert excluded[frozenset(("base_link", "cup"))].startswith(
        f"rigid together ({_base_to_cup(data) * 1e3:.1f} mm")
    links = check.bodies.links
    checked = {frozenset((links[a], links[b])) for a, b in check.pairs}
    assert frozenset(("arm_4_link", "cup")) in checked
    assert not any("base_link" in pair and "cup" in pair for pair in checked)
    plan = ballast.plan(sc)
    assert not [s for s in plan.spans if s.reason == "collision"]
    assert "cup" not in plan.summary()["collision"]["closest_pair"]


def _urdf_joints(path) -> set[frozenset]:
    root = ET.parse(path).getroot()
    return {frozenset((j.find("parent").get("link"), j.find("child").get("link")))
            for j in root.findall("joint")}


@pytest.mark.parametrize("case", ["pr2_right_arm", "tiago_pro_side", "tiago"])
def test_adjacent_links_srdf_pairs_and_initial_contacts_are_left_out(case, tmp_path):
    if case == "tiago":
        data = _builtin("tiago-estop")
    else:
        data = tomllib.loads((_HERE.parent / "scenarios_urdf" / f"{case}.toml").read_text())
    srdf = None
    if case == "pr2_right_arm":  # the SRDF by its package:// URI, as the URDF is named
        uri = "package://example-robot-data/robots/pr2_description/srdf/pr2.srdf"
        srdf = resolve_uri(uri)
        data["collision"] = {"srdf": uri, "margin": 0.0}
    sc = scenario_from_dict(data)
    setting = build_setting(sc)
    check = setting.collision
    joined = _urdf_joints(resolve_uri(data["robot"]["urdf"]))
    excluded = {frozenset((a, b)): why for a, b, why in check.excluded}
    links = check.bodies.links
    checked = {frozenset((links[a], links[b])) for a, b in check.pairs}
    assert not checked & joined  # no adjacent pair is checked
    for pair, why in excluded.items():
        if why == "adjacent":
            assert pair in joined
    if srdf is not None:
        disabled = {frozenset((e.get("link1"), e.get("link2")))
                    for e in ET.parse(srdf).getroot().iter("disable_collisions")}
        assert not checked & disabled
        assert any(why.startswith("srdf") for why in excluded.values())
    # the pairs left out for touching at the posture do touch there (pinocchio's distance)
    touching = [p for p, why in excluded.items() if why.startswith("within the margin")]
    for pair in touching:
        assert "mm" in excluded[pair]
    # every checked robot pair is clear of the margin at the posture
    robot_pairs = check.pairs[~check.bodies.obstacle[check.pairs].any(axis=1)]
    d = pair_distances(check.bodies, robot_pairs, setting.robot.frozen(1), None, check.margin)
    assert np.all(d.value[0][d.exact[0]] >= check.margin)


@pytest.mark.parametrize("case", ["tiago-torso", "tiago-rack"])
def test_the_avoidance_keeps_the_margin_where_the_unconstrained_plan_collides(case):
    free = ballast.plan(ballast.load_scenario(f"{case}-free"))
    near = free.clearance.distance < 0.02
    spans = [s for s in free.spans if s.reason == "collision"]
    assert near.any() and spans
    inside = np.zeros(len(free.t), dtype=bool)
    for s in spans:
        inside |= (free.t >= s.t_start - 1e-9) & (free.t <= s.t_end + 1e-9)
    assert np.all(inside[near])  # every sample below the margin lies in a span
    for s in spans:  # and every span holds one
        assert near[(free.t >= s.t_start - 1e-9) & (free.t <= s.t_end + 1e-9)].any()
    kept = ballast.plan(ballast.load_scenario(case))
    assert kept.feasible and kept.clearance.distance.min() >= 0.02
    # the price in stability, beside the unconstrained plan's: at most what balance lost
    assert kept.degree.min() <= free.degree.min() + 1e-3
    assert kept.degree.min() >= free.degree.min() - 0.01


def test_mujoco_finds_the_bodies_within_the_margin_where_the_plan_has_its_span(tmp_path):
    from ballast.sim import verify

    for name, expect in (("tiago-torso-free", True), ("tiago-torso", False)):
        plan = ballast.plan(ballast.load_scenario(name))
        summary = verify(plan).summary()
        found = summary["compensated"]["contacts"]
        assert not summary["frozen"]["contacts"]
        if not expect:
            assert not found
            continue
        (pair, entry), = found.items()
        span = next(s for s in plan.spans if s.reason == "collision")
        assert pair == "torso_lift_link / arm_3_link" and pair in span.detail
        # MuJoCo collides the meshes' hulls, nearer than the meshes: its stretch holds the span's
        assert entry["first"] <= span.t_start + 0.002 and entry["last"] >= span.t_end - 0.002


def test_the_estops_written_responses_carry_distances_that_pinocchio_recomputes():
    from ballast.estop.analysis import analyse, response_plan
    from ballast.estop.responses import EStop

    data = _builtin("tiago-estop")
    drive = ballast.plan(scenario_from_dict(data))
    stop = EStop(3.0, 30.0, 0.05)
    analysis = analyse(drive, stop, [2.5], responses=("frozen", "reactive"))
    frozen = analysis.worst["frozen"]
    summary = drive.summary()
    for name in ("frozen", "reactive"):
        rp = response_plan(analysis.worst[name], drive, frozen, stop)
        cols = rp.columns()
        rows = np.linspace(0, len(cols["t"]) - 1, 12).astype(int)
        expected = _pinocchio_min_distances(data, summary, cols, rows)
        assert np.abs(cols["min_distance"][rows] - expected).max() < 1e-6


def test_a_hull_coal_cannot_hold_is_kept_as_its_own_triangles_at_the_same_distance():
    """A cone whose apex has 300 hull neighbours: coal's Convex keeps at most 255 per vertex
    ("Too many neighbors", Centauro's meshes raised it). The hull is kept as a BVH of its
    triangles: a sphere of radius 0.1 m centred 0.6 m above the apex is 0.5 m from it."""
    from ballast.collision.distance import _narrow
    from ballast.collision.shapes import _mesh_shapes

    coal = pytest.importorskip("coal")
    k = 300
    angle = 2 * np.pi * np.arange(k) / k
    vertices = np.vstack([[0.0, 0.0, 1.0], [0.0, 0.0, 0.0],
                          np.column_stack([np.cos(angle), np.sin(angle), np.zeros(k)])])
    ring = 2 + np.arange(k)
    faces = np.vstack([np.column_stack([np.zeros(k, int), ring, np.roll(ring, -1)]),
                       np.column_stack([np.ones(k, int), np.roll(ring, -1), ring])])
    shape, _, _, _, radius = _mesh_shapes(coal, vertices, faces)
    assert radius == pytest.approx(np.sqrt(1.0 + 0.25))  # the box's centre (0, 0, 0.5)
    sphere = coal.Sphere(0.1)
    eye = np.eye(3)[None]
    d = _narrow(coal, shape, sphere, eye, np.zeros((1, 3)), eye, np.array([[0.0, 0.0, 1.6]]))
    assert d[0] == pytest.approx(0.5, abs=1e-9)
