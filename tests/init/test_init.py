"""``ballast init`` (issue 35): a commented scenario for a robot from its URDF, checked by
planning it. Each robot is initialised once and planned once more by ``ballast plan``; the
file's support is compared with summary.json's and with the collision geometry on the
ground recomputed here by coal's distances (not ballast's lowest-point rule)."""

from __future__ import annotations

import contextlib
import io
import json
import re
import tomllib
import xml.etree.ElementTree as ET
from importlib import resources
from pathlib import Path

import numpy as np
import pytest

pin = pytest.importorskip("pinocchio", reason="needs the 'urdf' extra")
coal = pytest.importorskip("coal", reason="needs the 'urdf' extra")
jsonschema = pytest.importorskip("jsonschema")

from rigid_reference import placed_collision_geometry  # noqa: E402

import ballast  # noqa: E402
from ballast.cli import main  # noqa: E402
from ballast.model.packages import resolve_uri  # noqa: E402
from ballast.stability.regions import ConvexRegion  # noqa: E402

pytestmark = pytest.mark.urdf
ERD = "package://example-robot-data/robots"
PAPER_URDF = Path(str(resources.files("ballast.scenario").joinpath("builtin", "paper.urdf")))
UR5 = f"{ERD}/ur_description/urdf/ur5_robot.urdf"
WHEEL_RADIUS = 0.05  # [m] the mobile UR5's sphere wheels, at these (x, y) [m]:
WHEELS = {"front_left": (0.25, 0.2), "front_right": (0.25, -0.2), "rear_left": (-0.25, 0.2),
          "rear_right": (-0.25, -0.2)}


def _inertial(mass: float, z: float, i: float) -> str:
    return (f'<inertial><origin xyz="0 0 {z}"/><mass value="{mass}"/><inertia ixx="{i}" '
            f'ixy="0" ixz="0" iyy="{i}" iyz="0" izz="{i}"/></inertial>')


def _ur5_on_a_base(path: Path) -> Path:
    """example-robot-data has no UR5 on a mobile base: this one mounts its ur5_robot.urdf on
    a 60 kg box chassis with four sphere wheels on continuous joints."""
    robot = ET.parse(resolve_uri(UR5)).getroot()
    for el in list(robot):
        if el.get("name") in ("world", "world_joint"):
            robot.remove(el)
    parts = ['<link name="base_footprint"/>',
             f'<link name="chassis">{_inertial(60.0, 0.2, 1.0)}<collision><origin '
             'xyz="0 0 0.25"/><geometry><box size="0.7 0.5 0.2"/></geometry></collision></link>',
             '<joint name="chassis_joint" type="fixed"><parent link="base_footprint"/>'
             '<child link="chassis"/></joint>',
             '<joint name="mount_joint" type="fixed"><parent link="chassis"/>'
             '<child link="base_link"/><origin xyz="0.1 0 0.35"/></joint>']
    for name, (x, y) in WHEELS.items():
        parts += [f'<link name="wheel_{name}_link">{_inertial(1.0, 0.0, 0.001)}<collision>'
                  f'<geometry><sphere radius="{WHEEL_RADIUS}"/></geometry></collision></link>',
                  f'<joint name="wheel_{name}_joint" type="continuous"><parent link="chassis"/>'
                  f'<child link="wheel_{name}_link"/><origin xyz="{x} {y} {WHEEL_RADIUS}"/>'
                  '<axis xyz="0 1 0"/><limit effort="5" velocity="20"/></joint>']
    for p in parts:
        robot.insert(0, ET.fromstring(p))
    ET.ElementTree(robot).write(path)
    return path


ROBOTS = ["tiago", "tiago_dual", "tiago_pro", "pr2", "ur5-mobile", "paper"]


def _run(args: list[str]) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(args)
    return code, out.getvalue(), err.getvalue()


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """name → (file, init's exit, its output, plan's exit, summary.json), each made once."""
    done: dict[str, tuple] = {}
    root = tmp_path_factory.mktemp("init")

    def get(name: str):
        if name not in done:
            urdf = {"ur5-mobile": lambda: str(_ur5_on_a_base(root / "ur5_mobile.urdf")),
                    "paper": lambda: str(PAPER_URDF)}.get(name, lambda: name)()
            path = root / f"{name}.toml"
            code, out, err = _run(["init", str(path), "--urdf", urdf])
            assert code in (0, 3), err
            plan_code, _, _ = _run(["plan", str(path), "--out", str(root / name), "--no-figures"])
            summary = json.loads((root / name / "summary.json").read_text())
            done[name] = (path, code, out, plan_code, summary)
        return done[name]

    return get


def _comment_support(text: str) -> np.ndarray:
    """The support the file states: its contacts, or its commented hull."""
    data = tomllib.loads(text)
    if "contacts" in data["robot"].get("support", {}):
        return np.array(data["robot"]["support"]["contacts"])
    block = text.split("in this order):\n", 1)[1].split("# from the shapes:", 1)[0]
    return np.array([[float(v) for v in m] for m in re.findall(r"\[(\S+), (\S+)\]", block)])


def _placed_geometry(data_t: dict, urdf: Path):
    """pinocchio's collision objects of the written scenario's URDF at its posture, in O'."""
    full, data, geom, gdata = placed_collision_geometry(urdf, data_t["robot"])
    base = data.oMf[full.getFrameId(data_t["robot"]["base_link"])].inverse()
    placed = []
    for i, obj in enumerate(geom.geometryObjects):
        m = base * gdata.oMg[i]
        placed.append((obj.name, obj.geometry, coal.Transform3s(m.rotation, m.translation)))
    return placed


def _distance(a, at_a, b, at_b) -> tuple[float, np.ndarray]:
    res = coal.DistanceResult()
    d = coal.distance(a, at_a, b, at_b, coal.DistanceRequest(), res)
    return d, np.array(res.getNearestPoint1())


_SLAB = coal.Box(20.0, 20.0, 1.0)  # its top face is the ground plane z' = 0
_BELOW = coal.Transform3s(np.eye(3), np.array([0.0, 0.0, -0.5]))


@pytest.mark.parametrize("name", ROBOTS)
def test_init_writes_a_file_that_plans_as_it_says(runs, name):
    """The file plans as init said: exit 0 and "feasible" exactly when `ballast plan` finds it
    feasible; otherwise exit 3 and every reason of plan's spans printed."""
    path, code, out, plan_code, summary = runs(name)
    assert plan_code == (0 if summary["feasible"] else 3)
    assert code == plan_code
    if summary["feasible"]:
        assert "checked by planning it: feasible" in out
    else:
        assert "NOT feasible" in out
        for span in summary["spans"][:8]:  # the spans init prints
            assert span["reason"] in out and span["detail"] in out


@pytest.mark.parametrize("name", ROBOTS)
def test_the_support_is_the_geometry_on_the_ground(runs, name):
    """The file's support is summary.json's; its shapes are those coal finds within 2 mm of
    the ground; every vertex lies on one of them, and the ground points of every one are in
    the hull. Where nothing touches (PR2's URDF has no wheels), the contacts lie on the lowest
    shape, as high as coal measures it above the ground."""
    path, _, _, _, summary = runs(name)
    text = path.read_text()
    data_t = tomllib.loads(text)
    stated = _comment_support(text)
    np.testing.assert_allclose(stated, summary["support"], atol=5e-5)
    urdf = resolve_uri(data_t["robot"]["urdf"], path.parent)
    placed = _placed_geometry(data_t, urdf)
    ground = {n: _distance(g, at, _SLAB, _BELOW) for n, g, at in placed}
    touching = {n for n, (d, _) in ground.items() if d <= 0.002}
    hull = ConvexRegion.from_points(stated)
    if touching:
        named = re.findall(r"^#   (\S+): \[", text.split("# from the shapes:", 1)[1], re.M)
        assert set(named) == touching
        for _, point in (ground[n] for n in touching):
            assert hull.signed_distance(point[None, :2])[0] > -1e-4
        height = 0.0
    else:
        assert "NO collision shape touches the ground" in text
        height = min(d for d, _ in ground.values())
        assert f"{height * 1e3:.1f} mm above it" in text
    probe = coal.Sphere(1e-4)
    for x, y in stated:
        at = coal.Transform3s(np.eye(3), np.array([x, y, height]))
        nearest = min(_distance(probe, at, g, where)[0] for _, g, where in placed)
        assert nearest < 5e-4, (name, x, y)


def test_the_suggested_driven_contacts_are_the_vertices_on_tiagos_wheels(runs):
    """Each support vertex belongs to the collision shape nearest to it (coal on pinocchio's
    placement); the file suggests as driven exactly the vertices on the wheels' shapes, not
    the casters': TIAGo's 1 and 4, as the hand-written tiago-online built-in says."""
    path = runs("tiago")[0]
    text = path.read_text()
    data_t = tomllib.loads(text)
    placed = _placed_geometry(data_t, resolve_uri(data_t["robot"]["urdf"], path.parent))
    probe = coal.Sphere(1e-4)
    on_wheel = []
    for i, (x, y) in enumerate(_comment_support(text)):
        at = coal.Transform3s(np.eye(3), np.array([x, y, 0.0]))
        name = min(placed, key=lambda p: _distance(probe, at, p[1], p[2])[0])[0]
        if "wheel" in name and "caster" not in name:
            on_wheel.append(i)
    suggested = re.search(r"^# driven = (\[[0-9, ]*\])", text, re.M).group(1)
    assert json.loads(suggested) == on_wheel == [1, 4]


def test_paper_and_mobile_ur5_supports_are_their_wheels(runs):
    """Known from the URDFs: the paper's four sphere wheels at (±0.3, ±0.2) m; the mobile
    UR5's at its WHEELS."""
    for name, wheels in (("paper", {(sx * 0.3, sy * 0.2) for sx in (1, -1) for sy in (1, -1)}),
                         ("ur5-mobile", set(WHEELS.values()))):
        got = {tuple(np.round(p, 6)) for p in runs(name)[4]["support"]}
        assert got == {tuple(np.round(p, 6)) for p in wheels}, name


def _chain(full, link: str) -> list[str]:
    """The movable joints from the root to ``link``, walking pinocchio's parents."""
    j = full.frames[full.getFrameId(link)].parentJoint
    out = []
    while j > 0:
        out.append(full.names[j])
        j = full.parents[j]
    return out[::-1]


def test_tiago_dual_balances_with_its_left_arm_and_its_suspension_is_passive(runs):
    """Two arms of equal length: the left one by name, said so; ballast joints the tree's
    chain from the root to the endpoint; the suspension and wheels passive in summary.json,
    and no span names them; the right arm held as off the arm, the hand beyond the endpoint."""
    path, _, out, _, summary = runs("tiago_dual")
    robot = tomllib.loads(path.read_text())["robot"]
    full = pin.buildModelFromUrdf(str(resolve_uri(robot["urdf"])))
    assert robot["ballast_joints"] == _chain(full, robot["endpoint"])
    assert robot["ballast_joints"][-1] == "arm_left_7_joint"
    assert "2 arms of that length" in out
    for name in ("suspension_left_joint", "suspension_right_joint", "wheel_left_joint"):
        assert summary["passive_joints"][name] == "moves a ground contact"
        assert not any(name in s["detail"] for s in summary["spans"])
    assert re.search(r"off the arm: .*arm_right_1_joint", out)
    assert re.search(r"beyond the endpoint: the hand or gripper: hand_left", out)


def test_mobile_ur5_balances_with_its_six_joints_and_its_wheels_are_passive(runs):
    path, _, _, _, summary = runs("ur5-mobile")
    robot = tomllib.loads(path.read_text())["robot"]
    assert robot["ballast_joints"] == ["shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint",
                                       "wrist_1_joint", "wrist_2_joint", "wrist_3_joint"]
    assert set(summary["passive_joints"]) == {f"wheel_{w}_joint" for w in WHEELS}


def test_every_written_file_validates_against_ballast_schema(runs, tmp_path):
    assert _run(["schema", "--out", str(tmp_path / "schema.json")])[0] == 0
    validator = jsonschema.Draft202012Validator(json.loads((tmp_path / "schema.json").read_text()))
    for name in ROBOTS:
        errors = list(validator.iter_errors(tomllib.loads(runs(name)[0].read_text())))
        assert not errors, f"{name}: {errors[0].message}"


def test_a_payload_is_a_point_mass_at_the_endpoint(tmp_path):
    """--payload 60 on the paper's URDF: [robot.payload] at the endpoint, and the model is
    60 kg heavier than without it; the file exists once, --force rewrites it, and no
    temporary file is left."""
    path = tmp_path / "paper.toml"
    assert _run(["init", str(path), "--urdf", str(PAPER_URDF)])[0] == 0
    bare = ballast.build_model(ballast.load_scenario(path)).total_mass
    code, _, err = _run(["init", str(path), "--urdf", str(PAPER_URDF), "--payload", "60"])
    assert code == 2 and "--force" in err
    assert _run(["init", str(path), "--urdf", str(PAPER_URDF), "--payload", "60", "--force"])[0] \
        in (0, 3)
    robot = tomllib.loads(path.read_text())["robot"]
    assert robot["payload"] == {"link": robot["endpoint"], "mass": 60.0, "offset": [0.0, 0.0, 0.0]}
    assert ballast.build_model(ballast.load_scenario(path)).total_mass == pytest.approx(bare + 60.0)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["paper.toml"]


_FIXED_ONLY = """<robot name="statue"><link name="base"><inertial><mass value="5"/>
<inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial>
<collision><origin xyz="0 0 0.1"/><geometry><box size="0.4 0.4 0.2"/></geometry></collision>
</link><link name="head"/><joint name="neck" type="fixed"><parent link="base"/>
<child link="head"/></joint></robot>"""


@pytest.mark.parametrize(("args", "words"), [
    (["--urdf", "missing.urdf"], "no such file"),
    (["--urdf", "tiago_duel"], "did you mean 'tiago_dual'"),
    (["--urdf", "package://no-such-package/robot.urdf"], "not found"),
    (["--urdf", str(PAPER_URDF), "--endpoint", "tol"], "did you mean 'tool'"),
    (["--urdf", str(PAPER_URDF), "--base-link", "base_footprnt"], "did you mean 'base_footprint'"),
    (["--urdf", "STATUE"], "no movable joint"),
    (["--urdf", str(PAPER_URDF), "--payload", "-1"], "--payload"),
])
def test_bad_input_is_one_line_exit_2_and_nothing_written(tmp_path, args, words):
    (tmp_path / "statue.urdf").write_text(_FIXED_ONLY)
    args = [str(tmp_path / "statue.urdf") if a == "STATUE" else a for a in args]
    path = tmp_path / "robot.toml"
    code, _, err = _run(["init", str(path), *args])
    assert code == 2
    assert len(err.strip().splitlines()) == 1 and words in err, err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["statue.urdf"]


def test_a_urdf_whose_mesh_loads_as_a_convex_shape_is_read():
    """simple_humanoid swaps a cylinder for a convex mesh (``<collision_checking>``): coal
    loads it as a Convex, whose vertices are ``points()``, not ``vertices()`` (it raised
    AttributeError). The file is written and planned: exit 0, no traceback."""
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        code, out, err = _run(["init", str(Path(tmp) / "h.toml"), "--urdf", "simple_humanoid"])
        assert code == 0, err
        assert "Traceback" not in err and "feasible" in out


def test_a_convex_shape_s_vertices_are_its_hull_s():
    """``mesh_vertices`` of coal's Convex: exactly the corners scipy's hull finds."""
    coal = pytest.importorskip("coal")
    from scipy.spatial import ConvexHull

    from ballast.model.rigid import mesh_vertices

    points = np.random.default_rng(3).random((40, 3))
    bvh = coal.BVHModelOBBRSS()
    bvh.beginModel(len(points), 0)
    bvh.addVertices(points)
    bvh.endModel()
    bvh.buildConvexHull(True, "Qt")
    got = mesh_vertices(bvh.convex)
    corners = points[ConvexHull(points).vertices]
    assert len(got) == len(corners)
    assert np.abs(np.sort(got, axis=0) - np.sort(corners, axis=0)).max() < 1e-12
    assert np.array_equal(mesh_vertices(bvh), points)
