"""Level 2 (SPEC §9): the endpoint keeps to its task while the null space balances."""

from __future__ import annotations

import json
import tomllib
from importlib import resources
from pathlib import Path

import numpy as np
import pytest
from reference import particles_vehicle, zmp_from_columns
from toml_writer import dumps

import ballast
from ballast.cli import main
from ballast.output.io import read_plan_csv, write_plan


def _builtin(name: str) -> str:
    return resources.files("ballast.scenario").joinpath("builtin", f"{name}.toml").read_text()


def _plan_files(tmp_path: Path, text: str, name: str = "s.toml"):
    path = tmp_path / name
    path.write_text(text)
    plan = ballast.plan(ballast.load_scenario(path))
    out = write_plan(plan, tmp_path / "out", figures=False)
    return plan, read_plan_csv(out / "plan.csv"), json.loads((out / "summary.json").read_text())


def _valid_rectangle_outside(zmp: np.ndarray, room: float, tol: float) -> np.ndarray:
    """The paper's support |x̄| ≤ 0.3, |ȳ| ≤ 0.2 shrunk by ``room``, written out again."""
    return (np.abs(zmp[:, 0]) > 0.3 - room + tol) | (np.abs(zmp[:, 1]) > 0.2 - room + tol)


def test_tray_holds_its_endpoint_and_balances(tmp_path):
    """From plan.csv, an independent forward kinematics puts the endpoint within the task's
    tolerance of task_x, task_y, task_z at every sample; the ZMP recomputed by finite
    differences stays in the valid region; the frozen arm would have left it."""
    text = _builtin("tray")
    sc = tomllib.loads(text)
    plan, cols, summary = _plan_files(tmp_path, text)
    assert plan.feasible, plan.spans
    names = [j["name"] for j in sc["arm"]["joints"]]
    q = np.column_stack([cols[f"q_{n}"] for n in names])
    _, p = particles_vehicle(sc, q)
    task = np.column_stack([cols["task_x"], cols["task_y"], cols["task_z"]])
    tol = sc["task"]["tolerance"]
    assert np.linalg.norm(p[:, -1] - task, axis=1).max() <= tol
    np.testing.assert_allclose(task, np.broadcast_to(task[0], task.shape))  # held in O'
    assert summary["task_error"] <= tol
    _, zmp = zmp_from_columns(text, cols)
    room = sc["stability"]["safety_room"]
    assert not _valid_rectangle_outside(zmp[2:-2], room, 1e-3).any()
    free = np.column_stack([cols["zmp_free_x"], cols["zmp_free_y"]])
    assert _valid_rectangle_outside(free, room, 0.0).any()
    header = (tmp_path / "out" / "plan.csv").read_text().splitlines()[0].split(",")
    assert header[header.index("ee_z") + 1:header.index("ee_z") + 4] == ["task_x", "task_y",
                                                                        "task_z"]


def test_a_circle_task_is_followed_while_the_vehicle_brakes(tmp_path):
    """The endpoint follows a 3 cm circle in the X'–Z' plane, traced once during the drive,
    within its tolerance (independent forward kinematics from plan.csv)."""
    sc = tomllib.loads(_builtin("tray"))
    model = ballast.build_model(ballast.load_scenario("tray"))
    centre = model.frozen().endpoint[0] - np.array([0.03, 0.0, 0.0])
    t = np.linspace(0.0, 4.0, 401)
    phase = 2 * np.pi * (t / 4.0 - np.sin(2 * np.pi * t / 4.0) / (2 * np.pi))  # from and to rest
    xyz = centre + 0.03 * np.column_stack([np.cos(phase), np.zeros_like(t), np.sin(phase)])
    np.savetxt(tmp_path / "circle.csv", np.column_stack([t, xyz]), delimiter=",",
               header="t,x,y,z", comments="")
    sc["task"] = {"kind": "trajectory", "file": "circle.csv", "tolerance": 0.001}
    plan, cols, summary = _plan_files(tmp_path, dumps(sc))
    assert plan.feasible, plan.spans
    q = np.column_stack([cols[f"q_{j['name']}"] for j in sc["arm"]["joints"]])
    _, p = particles_vehicle(sc, q)
    task = np.column_stack([cols["task_x"], cols["task_y"], cols["task_z"]])
    assert np.ptp(task[:, 0]) == pytest.approx(0.06, abs=1e-3)  # the whole circle is there
    assert np.linalg.norm(p[:, -1] - task, axis=1).max() <= 0.001


def test_the_paper_arm_cannot_hold_its_endpoint_and_balance(tmp_path, capsys):
    data = tomllib.loads(_builtin("paper"))
    data["task"] = {"kind": "hold"}
    path = tmp_path / "paper-hold.toml"
    path.write_text(dumps(data))
    assert main(["plan", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert "task" in err and "takes 3 joints" in err and "has 2 ballast joints" in err
    assert not (tmp_path / "out").exists()


def test_a_task_the_null_space_cannot_balance_exits_3_with_task_spans(tmp_path, capsys):
    """A wrist too short to swing the arm while the tray is held, braking hard: the task is
    held, the ZMP is not, and the `task` spans cover exactly the samples whose achieved ZMP
    is outside the valid region (recomputed here from plan.csv's columns and the rectangle
    written out)."""
    data = tomllib.loads(_builtin("tray"))
    wrist = data["arm"]["joints"][3]
    wrist["link"], wrist["com"] = [0.0, 0.0, 0.05], [0.0, 0.0, 0.025]
    data["motion"]["max_decel"] = 4.0
    data["motion"]["max_jerk"] = 30.0
    path = tmp_path / "small-arm.toml"
    path.write_text(dumps(data))
    assert main(["plan", str(path), "--out", str(tmp_path / "out"), "--no-figures"]) == 3
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    cols = read_plan_csv(tmp_path / "out" / "plan.csv")
    zmp = np.column_stack([cols["zmp_x"], cols["zmp_y"]])
    outside = _valid_rectangle_outside(zmp, data["stability"]["safety_room"],
                                       data.get("solver", {}).get("tolerance", 1e-4))
    assert outside.any()
    covered = np.zeros_like(outside)
    for s in summary["spans"]:
        if s["reason"] == "task":
            covered |= (cols["t"] >= s["t_start"] - 1e-9) & (cols["t"] <= s["t_end"] + 1e-9)
    np.testing.assert_array_equal(covered, outside)
    assert summary["task_error"] <= data["task"]["tolerance"]  # the task was not given up
    assert "mm outside" in next(s["detail"] for s in summary["spans"] if s["reason"] == "task")


def test_a_task_file_that_is_not_there_is_named(tmp_path, capsys):
    data = tomllib.loads(_builtin("tray"))
    data["task"] = {"kind": "trajectory", "file": "nope.csv"}
    path = tmp_path / "bad.toml"
    path.write_text(dumps(data))
    assert main(["plan", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert "task.file" in err and "nope.csv" in err


@pytest.mark.urdf
def test_tiago_tray_holds_the_tool_position_and_orientation(tmp_path):
    """pinocchio's forward kinematics of plan.csv's joints: the tool link stays within the
    tolerance of its initial position and within 1 mrad of its initial orientation."""
    pin = pytest.importorskip("pinocchio")
    from rigid_reference import configuration

    from ballast.model.packages import resolve_uri

    text = _builtin("tiago-tray")
    sc = tomllib.loads(text)
    plan = ballast.plan(ballast.load_scenario("tiago-tray"))
    assert plan.feasible, plan.spans
    assert not plan.regions.valid.contains(plan.zmp_free).all()
    out = write_plan(plan, tmp_path / "out", figures=False)
    cols = read_plan_csv(out / "plan.csv")
    model = pin.buildModelFromUrdf(str(resolve_uri(sc["robot"]["urdf"])))
    data = model.createData()
    frame = model.getFrameId("arm_tool_link")
    names = sc["robot"]["ballast_joints"]
    poses = []
    for k in range(0, len(cols["t"]), 10):
        q = configuration(model, sc["robot"], {n: cols[f"q_{n}"][k] for n in names})
        pin.framesForwardKinematics(model, data, q)
        poses.append(data.oMf[frame].copy())
    r0, p0 = poses[0].rotation, poses[0].translation
    angle = max(np.linalg.norm(pin.log3(r0.T @ m.rotation)) for m in poses)
    shift = max(np.linalg.norm(m.translation - p0) for m in poses)
    assert angle < 1e-3
    assert shift <= sc["task"]["tolerance"]


@pytest.mark.sim
def test_verify_reports_the_endpoint_tracking_in_mujoco():
    pytest.importorskip("mujoco")
    from ballast.sim import verify

    plan = ballast.plan(ballast.load_scenario("tray"))
    summary = verify(plan).summary()
    assert summary["task_tracking"]["max"] < 1e-3
    assert not summary["compensated"]["lift_off"]


def test_null_space_shift_is_the_largest_an_optimiser_finds():
    """A yaw and three pitch joints holding the endpoint: the null space is the elbow's
    self-motion. The quasi-static ZMP shift ballast reports, backward and forward, equals
    the best of scipy's SLSQP from 40 starts (maximise the moving mass's shift with the
    endpoint held, within the joint limits), on the independent kinematics of
    tests/reference.py, times m_a / M."""
    from scipy.optimize import minimize

    from ballast.compensation.ik import null_space_shift
    from ballast.endpoint.task import EndpointTask

    data = tomllib.loads(_builtin("paper"))
    data["arm"]["joints"] = [
        {"name": "yaw", "axis": [0, 0, 1], "link": [0, 0, 0.2], "mass": 10.0,
         "com": [0, 0, 0.1], "limits": [-170, 170], "initial": 0},
        {"name": "p1", "axis": [0, 1, 0], "link": [0, 0, 0.4], "mass": 8.0, "com": [0, 0, 0.2],
         "limits": [-150, 150], "initial": 30},
        {"name": "p2", "axis": [0, 1, 0], "link": [0, 0, 0.4], "mass": 6.0, "com": [0, 0, 0.2],
         "limits": [-150, 150], "initial": 40},
        {"name": "p3", "axis": [0, 1, 0], "link": [0, 0, 0.3], "mass": 4.0, "com": [0, 0, 0.15],
         "limits": [-150, 150], "initial": 30}]
    data["payload"] = {"mass": 2.0}
    data["task"] = {"kind": "hold"}
    model = ballast.build_model(ballast.scenario_from_dict(data))
    q0 = np.radians([j["initial"] for j in data["arm"]["joints"]])
    bounds = np.radians([j["limits"] for j in data["arm"]["joints"]])

    def moving(q):  # the moving mass's centre and the endpoint, independently
        masses, p = particles_vehicle(data, q[None])
        return (masses[1:] @ p[0, 1:]) / masses[1:].sum(), p[0, -1]

    c0, e0 = moving(q0)
    share = (sum(j["mass"] for j in data["arm"]["joints"]) + 2.0) / model.total_mass
    rng = np.random.default_rng(0)
    for direction in (np.array([-1.0, 0.0]), np.array([1.0, 0.0])):
        best = 0.0
        for _ in range(40):
            start = np.clip(q0 + rng.normal(0.0, 0.5, 4), bounds[:, 0], bounds[:, 1])
            r = minimize(lambda q, d=direction: -(moving(q)[0][:2] - c0[:2]) @ d, start,
                         bounds=bounds, method="SLSQP", options={"maxiter": 300},
                         constraints=[{"type": "eq", "fun": lambda q: moving(q)[1] - e0}])
            if r.success and np.linalg.norm(moving(r.x)[1] - e0) < 1e-6:
                best = max(best, -r.fun)
        task = EndpointTask(position=e0[None], rotation=None, tolerance=1e-3)
        ours = null_space_shift(model, task, q0, direction)
        assert best > 0.005  # the elbow has room both ways
        assert ours == pytest.approx(best * share, abs=2e-4 * share)
