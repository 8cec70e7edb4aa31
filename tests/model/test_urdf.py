"""Robots from URDF (SPEC §8): rigid-body ZMP against pinocchio, support from geometry,
paper-urdf ≡ paper, TIAGo planned and recomputed from plan.csv."""

from __future__ import annotations

import math
import tomllib
import xml.etree.ElementTree as ET
from importlib import resources
from pathlib import Path

import numpy as np
import pytest

pin = pytest.importorskip("pinocchio", reason="needs the 'urdf' extra")

from rigid_reference import zmp_from_columns  # noqa: E402
from toml_writer import dumps  # noqa: E402

import ballast  # noqa: E402
from ballast.model import build_model  # noqa: E402
from ballast.model.packages import resolve_uri  # noqa: E402
from ballast.output.io import read_plan_csv, write_plan  # noqa: E402
from ballast.stability.zmp import robot_zmp  # noqa: E402

pytestmark = pytest.mark.urdf
G = 9.80665
TIAGO = "package://example-robot-data/robots/tiago_description/robots/tiago_no_hand.urdf"


def _builtin_text(name: str) -> str:
    return resources.files("ballast.scenario").joinpath("builtin", f"{name}.toml").read_text()


def _tiago(posture=None, ballast_joints=("torso_lift_joint", "arm_1_joint", "arm_2_joint",
                                          "arm_4_joint"), payload=None) -> dict:
    data = tomllib.loads(_builtin_text("tiago-estop"))
    if posture is not None:
        data["robot"]["posture"] = posture
    data["robot"]["ballast_joints"] = list(ballast_joints)
    if payload is None:
        data["robot"].pop("payload", None)
    return data


# -- the rigid-body ZMP against pinocchio's centroidal dynamics ---------------------------
def _pinocchio_zmp(model, q, v, a):
    """ZMP in the world from dhg = computeCentroidalMomentumTimeVariation (exact v, a)."""
    data = model.createData()
    pin.computeCentroidalMomentumTimeVariation(model, data, q, v, a)
    mass = sum(i.mass for i in model.inertias)
    c = data.com[0]
    cdd = data.dhg.linear / mass
    ldot = data.dhg.angular
    den = mass * (cdd[2] + G)
    return np.array([c[0] - (c[2] * mass * cdd[0] + ldot[1]) / den,
                     c[1] - (c[2] * mass * cdd[1] - ldot[0]) / den])


@pytest.mark.parametrize("seed", range(6))
def test_rigid_body_zmp_equals_pinocchio_centroidal_dynamics(seed):
    """At random q, q̇, q̈ of torso and arm and a random planar base twist and its rate
    (yaw included), ballast's trajectory ZMP (Richardson-extrapolated in the sample step)
    equals the ZMP of pinocchio's centroidal momentum rate on a free-flyer model of the
    whole URDF, base included, to 1e-9 m."""
    rng = np.random.default_rng(seed)
    joints = ("torso_lift_joint", "arm_1_joint", "arm_2_joint", "arm_3_joint", "arm_4_joint",
              "arm_6_joint")
    sc = ballast.scenario_from_dict(_tiago(ballast_joints=joints), "t.toml")
    model = build_model(sc)
    lo, hi = model.limits[:, 0], model.limits[:, 1]
    q0 = lo + (hi - lo) * rng.uniform(0.2, 0.8, len(lo))
    qd, qdd = rng.normal(size=len(lo)) * 0.8, rng.normal(size=len(lo)) * 2.0
    qd[0], qdd[0] = 0.1, -0.3  # the torso [m/s, m/s²]
    pose0, twist, twist_rate = rng.normal(size=3), rng.normal(size=3), rng.normal(size=3) * 2

    def ours(h):
        t = h * np.arange(-3, 4)
        q = q0 + np.outer(t, qd) + 0.5 * np.outer(t**2, qdd)
        pose = pose0 + np.outer(t, twist) + 0.5 * np.outer(t**2, twist_rate)
        zmp_bar = robot_zmp(model, model.forward(q), pose[:, :2], pose[:, 2], h)[3]
        c, s = math.cos(pose0[2]), math.sin(pose0[2])
        return pose0[:2] + np.array([c * zmp_bar[0] - s * zmp_bar[1],
                                     s * zmp_bar[0] + c * zmp_bar[1]])

    h = 1e-3
    richardson = (4 * ours(h / 2) - ours(h)) / 3

    # pinocchio: free flyer at the base pose, every other joint at the scenario's posture
    ff = pin.buildModelFromUrdf(str(resolve_uri(TIAGO)), pin.JointModelFreeFlyer())
    q = pin.neutral(ff)
    v, a = np.zeros(ff.nv), np.zeros(ff.nv)
    for name, value in sc.robot.posture.items():
        j = ff.joints[ff.getJointId(name)]
        q[j.idx_q] = value if name.startswith("torso") else math.radians(value)
    for k, name in enumerate(joints):
        j = ff.joints[ff.getJointId(name)]
        q[j.idx_q], v[j.idx_v], a[j.idx_v] = q0[k], qd[k], qdd[k]
    yaw = pose0[2]
    rot = pin.utils.rpyToMatrix(0.0, 0.0, yaw)
    q[:3] = [pose0[0], pose0[1], 0.0]
    q[3:7] = pin.Quaternion(rot).coeffs()
    lin_world = np.array([twist[0], twist[1], 0.0])
    omega = np.array([0.0, 0.0, twist[2]])
    v[:3] = rot.T @ lin_world  # the free flyer's twist in its own frame
    v[3:6] = omega
    # its rate: d/dt (Rᵀ ṗ) = Rᵀ p̈ − ω × (Rᵀ ṗ)
    a[:3] = rot.T @ np.array([twist_rate[0], twist_rate[1], 0.0]) - np.cross(omega, v[:3])
    a[3:6] = [0.0, 0.0, twist_rate[2]]
    np.testing.assert_allclose(richardson, _pinocchio_zmp(ff, q, v, a), atol=1e-9)


def test_the_vehicle_body_counts_all_that_no_ballast_joint_moves():
    """Total mass = the free-flyer model's (the root link's and locked bodies' included)."""
    model = build_model(ballast.load_scenario("tiago-estop"))
    ff = pin.buildModelFromUrdf(str(resolve_uri(TIAGO)), pin.JointModelFreeFlyer())
    assert model.total_mass == pytest.approx(pin.computeTotalMass(ff) + 2.0, rel=1e-12)


# -- support from geometry ----------------------------------------------------------------
def _origin(joint) -> np.ndarray:
    o = joint.find("origin")
    return np.array([float(x) for x in o.get("xyz", "0 0 0").split()]) if o is not None \
        else np.zeros(3)


def test_tiago_support_is_the_hexagon_of_its_wheels_and_casters():
    """Read off the URDF: the casters' spheres touch the ground under their centres, the
    wheels' cylinders (axes along Y) at both ends of their lowest line; the hull of those
    points is a hexagon: four casters and the outer ends of the two wheels."""
    root = ET.parse(resolve_uri(TIAGO)).getroot()
    joints = {j.find("child").get("link"): j for j in root.findall("joint")}
    links = {ln.get("name"): ln for ln in root.findall("link")}

    def position(link):
        p = np.zeros(3)
        while link in joints:  # every joint on these chains has rpy rotations only about X
            p = p + _origin(joints[link])
            link = joints[link].find("parent").get("link")
        return p

    expected = []
    for side in ("front_left", "front_right", "back_left", "back_right"):
        name = f"caster_{side}_2_link"
        radius = float(links[name].find("collision/geometry/sphere").get("radius"))
        c = position(name)
        assert c[2] == pytest.approx(radius, abs=1e-9)  # it touches the ground
        expected.append(c[:2])
    for side in ("left", "right"):
        name = f"wheel_{side}_link"
        cyl = links[name].find("collision/geometry/cylinder")
        c = position(name)
        outer = c[1] + math.copysign(float(cyl.get("length")) / 2, c[1])
        expected.append([c[0], outer])
    model = build_model(ballast.load_scenario("tiago-estop"))
    got = np.asarray(model.support)
    assert len(got) == 6
    for p in expected:
        assert np.min(np.linalg.norm(got - p, axis=1)) < 1e-9, (p, got)


def test_explicit_contacts_win_over_the_geometry():
    data = _tiago()
    data["robot"]["support"] = {"contacts": [[0.2, 0.2], [-0.2, 0.2], [-0.2, -0.2], [0.2, -0.2]]}
    model = build_model(ballast.scenario_from_dict(data, "t.toml"))
    np.testing.assert_array_equal(model.support, data["robot"]["support"]["contacts"])


# -- paper-urdf ≡ paper -------------------------------------------------------------------
def test_paper_urdf_plans_exactly_as_paper(paper_plan):
    plan = ballast.plan(ballast.load_scenario("paper-urdf"))
    np.testing.assert_allclose(plan.q, paper_plan.q, atol=1e-9)
    np.testing.assert_allclose(plan.zmp, paper_plan.zmp, atol=1e-9)
    np.testing.assert_allclose(plan.zmp_free, paper_plan.zmp_free, atol=1e-9)
    np.testing.assert_allclose(plan.endpoint, paper_plan.endpoint, atol=1e-9)
    assert plan.iterations == paper_plan.iterations
    # its support came from the four sphere wheels of the URDF
    assert sorted(map(tuple, plan.model.support)) == sorted(
        map(tuple, paper_plan.scenario.vehicle.support))


# -- TIAGo: plan, recompute, verify -------------------------------------------------------
@pytest.fixture(scope="module")
def tiago(tmp_path_factory):
    sc = ballast.load_scenario("tiago-estop")
    plan = ballast.plan(sc)
    out = write_plan(plan, tmp_path_factory.mktemp("tiago"), figures=False)
    return sc, plan, out


def test_tiago_estop_frozen_arm_leaves_the_valid_region_and_the_plan_is_feasible(tiago):
    sc, plan, _ = tiago
    assert not plan.regions.valid.contains(plan.zmp_free).all()
    # PR2's URDF gives its shoulder 30 N m, without the counterbalance spring that carries
    # its arm's weight on the real robot: ballast reports that as joint_effort (SPEC §14)
    assert {s.reason for s in plan.spans} <= {"joint_effort"}, plan.spans
    assert plan.regions.valid.contains(plan.zmp, tol=sc.solver.tolerance).all()
    lo, hi = plan.model.limits.T
    assert np.all(plan.q >= lo) and np.all(plan.q <= hi)


def test_tiago_zmp_recomputed_from_csv_with_pinocchio_matches_the_columns(tiago):
    sc, plan, out = tiago
    cols = read_plan_csv(out / "plan.csv")
    scenario = tomllib.loads(_builtin_text("tiago-estop"))
    zmp, ee = zmp_from_columns(scenario, resolve_uri(TIAGO), cols)
    got = np.column_stack([cols["zmp_x"], cols["zmp_y"]])
    assert np.abs(zmp - got)[2:-2].max() < 1e-3  # the gradient's one-sided ends excluded
    np.testing.assert_allclose(ee, np.column_stack([cols["ee_x"], cols["ee_y"], cols["ee_z"]]),
                               atol=1e-9)


def test_summary_lists_posture_and_support(tiago):
    import json

    _, plan, out = tiago
    summary = json.loads((out / "summary.json").read_text())
    assert summary["posture"]["arm_1_joint"] == pytest.approx(math.radians(75.0))
    assert summary["posture"]["torso_lift_joint"] == pytest.approx(0.15)
    assert summary["posture"]["head_1_joint"] == 0.0
    assert len(summary["support"]) == 6
    header = (out / "plan.csv").read_text().splitlines()[0].split(",")
    assert header[4:8] == [f"q_{n}" for n in plan.scenario.robot.ballast_joints]


@pytest.mark.sim
def test_verify_tiago_estop_cop_follows_the_zmp_and_every_wheel_stays_loaded(tiago):
    pytest.importorskip("mujoco")
    from ballast.sim import verify

    _, plan, _ = tiago
    ver = verify(plan)
    comp = ver.summary()["compensated"]
    assert comp["cop_rms"] < 1e-3
    assert comp["min_wheel_load"] > 1.0 and not comp["lift_off"] and not comp["tipped"]
    assert ver.summary()["frozen"]["lift_off"]  # the frozen arm unloads the rear casters


# -- bad input: exit 2, one line naming the key -------------------------------------------
def _write(tmp_path: Path, data: dict) -> Path:
    path = tmp_path / "robot.toml"
    path.write_text(dumps(data))
    return path


def _edit(**changes):
    data = _tiago(payload=True)
    for dotted, value in changes.items():
        *parents, key = dotted.split("__")
        node = data
        for p in parents:
            node = node.setdefault(p, {})
        if value is None:
            node.pop(key, None)
        else:
            node[key] = value
    return data


@pytest.mark.parametrize(("changes", "key", "words"), [
    ({"robot__urdf": "missing.urdf"}, "robot.urdf", "no such file"),
    ({"robot__urdf": "package://no-such-package/robot.urdf"}, "robot.urdf", "not found"),
    ({"robot__ballast_joints": ["torso_lift_joint", "arm_1_jiont"]}, "robot.ballast_joints",
     "arm_1_joint"),
    ({"robot__ballast_joints": ["arm_tool_joint"]}, "robot.ballast_joints", "fixed joint"),
    ({"robot__ballast_joints": ["wheel_left_joint", "arm_1_joint"]}, "robot.ballast_joints",
     "ground"),
    ({"robot__endpoint": "arm_tool_lnk"}, "robot.endpoint", "arm_tool_link"),
    ({"robot__base_link": "base_lnk"}, "robot.base_link", "base_link"),
    ({"robot__posture__arm_1_joint": 200.0}, "robot.posture.arm_1_joint", "outside the limits"),
    ({"robot__limits__arm_2_joint": [-200.0, 200.0]}, "robot.limits.arm_2_joint", "wider"),
    ({"robot__payload__link": "tray"}, "robot.payload.link", "no link"),
    ({"vehicle": {"mass": 10.0, "com": [0, 0, 0.1], "support": [[1, 1], [-1, 1], [0, -1]]}},
     "robot", "not both"),
])
def test_bad_urdf_scenarios_exit_2_with_one_line_naming_the_key(tmp_path, capsys, changes, key,
                                                                   words):
    from ballast.cli import main

    path = _write(tmp_path, _edit(**changes))
    assert main(["plan", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    assert key in err and words in err, err
    assert not (tmp_path / "out").exists()


def test_a_urdf_that_does_not_parse_names_the_file(tmp_path, capsys):
    from ballast.cli import main

    (tmp_path / "broken.urdf").write_text("<robot name='x'><link name='a'></robot>")
    data = _edit(robot__urdf="broken.urdf")
    path = _write(tmp_path, data)
    assert main(["plan", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert "robot.urdf" in err and "broken.urdf" in err and "does not parse" in err
    assert len(err.splitlines()) == 1


def test_a_support_that_cannot_be_derived_asks_for_contacts(tmp_path, capsys):
    from ballast.cli import main

    urdf = (tmp_path / "floating.urdf")
    urdf.write_text("""<robot name="floating">
  <link name="base"><inertial><origin xyz="0 0 0.3"/><mass value="10"/>
    <inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial>
    <collision><origin xyz="0 0 0.5"/><geometry><box size="0.4 0.4 0.2"/></geometry></collision>
  </link>
  <link name="arm"><inertial><origin xyz="0 0 0.2"/><mass value="2"/>
    <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <joint name="j" type="revolute"><parent link="base"/><child link="arm"/>
    <origin xyz="0 0 0.6"/><axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
</robot>""")
    data = _edit(robot__urdf="floating.urdf", robot__ballast_joints=["j"], robot__posture={},
                 robot__endpoint=None, robot__base_link=None, robot__payload=None)
    path = _write(tmp_path, data)
    assert main(["plan", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert "robot.support" in err and "contacts" in err


# -- other robots of example-robot-data, in files written as a user would ------------------
OTHER_ROBOTS = sorted((Path(__file__).parents[1] / "scenarios_urdf").glob("*.toml"))


@pytest.mark.parametrize("path", OTHER_ROBOTS, ids=lambda p: p.stem)
def test_other_robots_plan_and_recompute_with_pinocchio(path, tmp_path):
    """PR2 (explicit caster contacts) and TIAGo Pro (support from its wheels' geometry) plan
    feasibly; pinocchio's recomputation from plan.csv is within 1 mm of the ZMP columns, and
    the joints stay within their limits."""
    data = tomllib.loads(path.read_text())
    sc = ballast.load_scenario(path)
    plan = ballast.plan(sc)
    # PR2's URDF gives its shoulder 30 N m, without the counterbalance spring that carries
    # its arm's weight on the real robot: ballast reports that as joint_effort (SPEC §14)
    assert {s.reason for s in plan.spans} <= {"joint_effort"}, plan.spans
    assert not plan.regions.valid.contains(plan.zmp_free).all()  # the arm had work to do
    out = write_plan(plan, tmp_path / "plan", figures=False)
    cols = read_plan_csv(out / "plan.csv")
    zmp, ee = zmp_from_columns(data, resolve_uri(data["robot"]["urdf"]), cols)
    assert np.abs(zmp - np.column_stack([cols["zmp_x"], cols["zmp_y"]]))[2:-2].max() < 1e-3
    lo, hi = plan.model.limits.T
    assert np.all(plan.q >= lo) and np.all(plan.q <= hi)
    if "support" in data["robot"]:
        np.testing.assert_array_equal(plan.model.support, data["robot"]["support"]["contacts"])
    else:
        assert len(plan.model.support) >= 3


def test_a_urdf_whose_link_and_joint_share_a_name_is_one_line_not_a_traceback(tmp_path, capsys):
    """pinocchio cannot lock the held joints of a tree where a link and a joint are both
    'wrist' (Unitree's z1 has 'gripperStator' twice): exit 2, one line naming the key."""
    from ballast.cli import main

    urdf = Path(__file__).parents[1] / "scenarios_urdf" / "link_and_joint_share_a_name.urdf"
    path = tmp_path / "s.toml"
    path.write_text(f'name = "dup"\n[robot]\nurdf = "{urdf}"\nbase_link = "base_footprint"\n'
                    'ballast_joints = ["j2"]\n[motion]\nkind = "s-curve"\nstart = [0.0, 0.0]\n'
                    'goal = [1.0, 0.0]\nmax_speed = 0.5\nmax_accel = 0.5\nmax_jerk = 5.0\n')
    assert main(["plan", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    assert "robot.urdf" in err and "wrist" in err and "distinct names" in err, err
    assert not (tmp_path / "out").exists()
