"""The endpoint's force (SPEC §12, §3's general form): the ZMP against pinocchio's ground
reaction with the same external force, plans recomputed from plan.csv, bad input."""

from __future__ import annotations

import math
import tomllib
from importlib import resources

import numpy as np
import pytest

pin = pytest.importorskip("pinocchio", reason="needs the 'urdf' extra")

from reference import zmp_from_columns  # noqa: E402
from toml_writer import dumps  # noqa: E402

import ballast  # noqa: E402
from ballast.endpoint.force import EndpointForce  # noqa: E402
from ballast.model import build_model  # noqa: E402
from ballast.model.packages import resolve_uri  # noqa: E402
from ballast.output.io import read_plan_csv, write_plan  # noqa: E402
from ballast.stability.zmp import robot_zmp  # noqa: E402

G = 9.80665
TIAGO = "package://example-robot-data/robots/tiago_description/robots/tiago_no_hand.urdf"
BUILTIN = resources.files("ballast.scenario").joinpath("builtin")


def _toml(name: str) -> dict:
    return tomllib.loads(BUILTIN.joinpath(f"{name}.toml").read_text())


def _ground_cop(ff, q, v, a, frame_id, f_world, tau_world):
    """The ground reaction's centre of pressure from pinocchio's RNEA on a free-flyer model,
    with ``f_world``, ``tau_world`` on the body of frame ``frame_id`` at its origin: the
    root's generalized force is the wrench the ground must exert."""
    ff.gravity.linear = np.array([0.0, 0.0, -G])
    data = ff.createData()
    pin.framesForwardKinematics(ff, data, q)
    frame = ff.frames[frame_id]
    p_e = data.oMf[frame_id].translation
    wrench_world = pin.Force(f_world, np.cross(p_e, f_world) + tau_world)  # about O
    fext = [pin.Force.Zero() for _ in range(ff.njoints)]
    fext[frame.parentJoint] = data.oMi[frame.parentJoint].actInv(wrench_world)
    tau = pin.rnea(ff, data, q, v, a, fext)
    ground = data.oMi[1].act(pin.Force(tau[:3], tau[3:6]))
    return np.array([-ground.angular[1] / ground.linear[2], ground.angular[0] / ground.linear[2]])


def _state(rng, ff, joints, limits, posture):
    """Random q, v, a of the named joints over ``posture`` (SI), a random planar base twist
    and its rate; pinocchio's (q, v, a) and ours (q0, qd, qdd, pose0, twist, twist_rate)."""
    lo, hi = limits[:, 0], limits[:, 1]
    q0 = lo + (hi - lo) * rng.uniform(0.2, 0.8, len(lo))
    qd, qdd = rng.normal(size=len(lo)) * 0.8, rng.normal(size=len(lo)) * 2.0
    pose0, twist, twist_rate = rng.normal(size=3), rng.normal(size=3), rng.normal(size=3) * 2
    q = pin.neutral(ff)
    v, a = np.zeros(ff.nv), np.zeros(ff.nv)
    for name, value in posture.items():
        q[ff.joints[ff.getJointId(name)].idx_q] = value
    for k, name in enumerate(joints):
        j = ff.joints[ff.getJointId(name)]
        q[j.idx_q], v[j.idx_v], a[j.idx_v] = q0[k], qd[k], qdd[k]
    rot = pin.utils.rpyToMatrix(0.0, 0.0, pose0[2])
    q[:3] = [pose0[0], pose0[1], 0.0]
    q[3:7] = pin.Quaternion(rot).coeffs()
    omega = np.array([0.0, 0.0, twist[2]])
    v[:3] = rot.T @ np.array([twist[0], twist[1], 0.0])
    v[3:6] = omega
    a[:3] = rot.T @ np.array([twist_rate[0], twist_rate[1], 0.0]) - np.cross(omega, v[:3])
    a[3:6] = [0.0, 0.0, twist_rate[2]]
    return (q, v, a), (q0, qd, qdd, pose0, twist, twist_rate)


def _ours(model, state, force: EndpointForce):
    """ballast's world ZMP at the state's t = 0, Richardson-extrapolated in the step."""
    q0, qd, qdd, pose0, twist, twist_rate = state

    def at(h):
        t = h * np.arange(-3, 4)
        q = q0 + np.outer(t, qd) + 0.5 * np.outer(t**2, qdd)
        pose = pose0 + np.outer(t, twist) + 0.5 * np.outer(t**2, twist_rate)
        seven = EndpointForce(force.frame, np.repeat(force.force[:1], 7, 0),
                              np.repeat(force.moment[:1], 7, 0))
        bar = robot_zmp(model, model.forward(q), pose[:, :2], pose[:, 2], h, seven)[3]
        c, s = math.cos(pose0[2]), math.sin(pose0[2])
        return pose0[:2] + np.array([c * bar[0] - s * bar[1], s * bar[0] + c * bar[1]])

    h = 1e-3
    return (4 * at(h / 2) - at(h)) / 3


def _check(model, ff, frame_id, joints, posture, seed, frame):
    rng = np.random.default_rng(seed)
    pin_state, state = _state(rng, ff, joints, model.limits, posture)
    f_local = rng.normal(size=3) * np.array([40.0, 40.0, 60.0])
    tau_local = rng.normal(size=3) * 5.0
    force = EndpointForce(frame, f_local[None], tau_local[None])
    # the same force in the world, from pinocchio's own placements
    data = ff.createData()
    pin.framesForwardKinematics(ff, data, pin_state[0])
    yaw = state[3][2]
    rz = pin.utils.rpyToMatrix(0.0, 0.0, yaw)
    rot = {"world": np.eye(3), "vehicle": rz, "endpoint": data.oMf[frame_id].rotation}[frame]
    expected = _ground_cop(ff, *pin_state, frame_id, rot @ f_local, rot @ tau_local)
    np.testing.assert_allclose(_ours(model, state, force), expected, atol=1e-9)


@pytest.mark.parametrize("frame", ["world", "vehicle", "endpoint"])
@pytest.mark.parametrize("seed", range(3))
def test_zmp_with_a_force_is_the_ground_cop_of_pinocchio_rnea_rigid_bodies(seed, frame):
    """TIAGo (rigid bodies): ballast's ZMP with a force and moment on the tool, at a random
    state, equals the centre of pressure of the ground wrench that pinocchio's RNEA on a
    free-flyer model needs with the same external force, to 1e-9 m."""
    data = _toml("tiago-estop")
    data["robot"].pop("payload")
    joints = ("torso_lift_joint", "arm_1_joint", "arm_2_joint", "arm_4_joint")
    sc = ballast.scenario_from_dict(data, "t.toml")
    model = build_model(sc)
    ff = pin.buildModelFromUrdf(str(resolve_uri(TIAGO)), pin.JointModelFreeFlyer())
    posture = {k: (v if k.startswith("torso") else math.radians(v))
               for k, v in sc.robot.posture.items()}
    _check(model, ff, ff.getFrameId("arm_tool_link"), joints, posture, seed, frame)


@pytest.mark.parametrize("frame", ["world", "vehicle", "endpoint"])
@pytest.mark.parametrize("seed", range(3))
def test_zmp_with_a_force_is_the_ground_cop_of_pinocchio_rnea_particles(seed, frame):
    """The paper's particles (scenario ``paper``) against pinocchio's RNEA on the same robot
    as a URDF of point masses (paper.urdf with the 60 kg payload at its tool), to 1e-9 m."""
    model = build_model(ballast.load_scenario("paper"))
    ff = pin.buildModelFromUrdf(str(BUILTIN.joinpath("paper.urdf")), pin.JointModelFreeFlyer())
    tool = ff.getFrameId("tool")
    frame_obj = ff.frames[tool]
    ff.appendBodyToJoint(frame_obj.parentJoint, pin.Inertia(60.0, frame_obj.placement.translation,
                                                            np.zeros((3, 3))), pin.SE3.Identity())
    _check(model, ff, tool, ("yaw", "pitch"), {}, seed, frame)


def _write(tmp_path, data: dict, name: str = "s.toml"):
    path = tmp_path / name
    path.write_text(dumps(data))
    return path


def test_paper_push_is_recomputed_from_plan_csv_within_1_mm(tmp_path):
    """paper-push: the ZMP recomputed from plan.csv's vehicle pose, joint angles and f_* by
    finite differences (tests/reference.py, its own particle kinematics) and the general
    form's force terms, equals the plan's zmp within 1 mm; the force is what the file says."""
    plan = ballast.plan(ballast.load_scenario("paper-push"))
    write_plan(plan, tmp_path / "run", figures=False)
    cols = read_plan_csv(tmp_path / "run" / "plan.csv")
    np.testing.assert_allclose(cols["f_x"], -60.0)
    np.testing.assert_allclose(np.column_stack([cols["f_y"], cols["f_z"], cols["tau_x"],
                                                cols["tau_y"], cols["tau_z"]]), 0.0)
    _, zmp = zmp_from_columns(BUILTIN.joinpath("paper-push.toml").read_text(), cols)
    got = np.column_stack([cols["zmp_x"], cols["zmp_y"]])
    assert np.abs(zmp - got)[2:-2].max() < 1e-3
    assert plan.feasible


def test_a_force_against_the_drive_shifts_the_static_zmp_by_z_f_over_mg():
    """At rest the frozen arm's ZMP moves by z_e f_x / (M g) (a horizontal force at the
    endpoint's height), the analytic shift."""
    free = ballast.plan(ballast.load_scenario("paper"))
    push = ballast.plan(ballast.load_scenario("paper-push"))
    z_e, mass = free.endpoint_free[2], free.model.total_mass
    shift = push.zmp_free[0, 0] - free.zmp_free[0, 0]
    assert shift == pytest.approx(z_e * -60.0 / (mass * G), rel=1e-9)


def test_a_force_that_lifts_the_robot_is_bad_input(tmp_path):
    data = _toml("paper")
    data["force"] = {"value": [0.0, 0.0, 2300.0]}  # more than the robot's 220 kg weight
    path = _write(tmp_path, data)
    from ballast.cli import main

    code = main(["plan", str(path), "--out", str(tmp_path / "out")])
    assert code == 2
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("text, key", [
    ("t,fx,fy\n0,1,2\n1,1,2\n2,1,2\n3,1,2\n", "lacks column"),
    ("t,fx,fy,fz\n0,1,2,3\n1,1,2,3\n1,1,2,3\n3,1,2,3\n", "increase strictly"),
    ("t,fx,fy,fz\n0,1,2,3\n1,nan,2,3\n2,1,2,3\n3,1,2,3\n", "NaN"),
    ("t,fx,fy,fz,tx\n0,1,2,3,0\n1,1,2,3,0\n2,1,2,3,0\n3,1,2,3,0\n", "tx, ty, tz"),
])
def test_a_bad_force_file_is_one_line_naming_the_key(tmp_path, capsys, text, key):
    from ballast.cli import main

    (tmp_path / "force.csv").write_text(text)
    data = _toml("paper")
    data["force"] = {"file": "force.csv"}
    code = main(["plan", str(_write(tmp_path, data)), "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err.strip()
    assert code == 2 and "force.file" in err and key in err and "\n" not in err
    assert not (tmp_path / "out").exists()


def test_an_unknown_force_frame_is_one_line_naming_the_key(tmp_path, capsys):
    from ballast.cli import main

    data = _toml("paper")
    data["force"] = {"frame": "base", "value": [1.0, 0.0, 0.0]}
    code = main(["plan", str(_write(tmp_path, data)), "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err.strip()
    assert code == 2 and "force.frame" in err and "world" in err and "\n" not in err


def test_a_force_time_series_is_held_at_its_ends_and_interpolated_between(tmp_path):
    """t counts from the start of the motion; before its first sample and after its last the
    force is held; between them it is linear."""
    (tmp_path / "force.csv").write_text("t,fx,fy,fz\n0,0,0,0\n1,-20,0,0\n2,-20,0,-10\n3,0,0,0\n")
    data = _toml("paper")
    data["force"] = {"file": "force.csv"}
    sc = ballast.scenario_from_dict(data, str(tmp_path / "s.toml"), tmp_path)
    plan = ballast.plan(sc)
    t = plan.t - sc.solver.rest
    np.testing.assert_allclose(plan.force[t <= 0.0], 0.0, atol=1e-12)
    half = np.argmin(np.abs(t - 0.5))
    assert plan.force[half, 0] == pytest.approx(-20.0 * t[half], rel=1e-9)
    assert plan.force[np.argmin(np.abs(t - 1.5)), 2] == pytest.approx(-5.0, rel=1e-6)
