"""Terrain (SPEC §18): a uniform slope is a tilted gravity, the static ZMP moves downhill by
h tan θ, plan.csv is recomputed independently on a ramp and through its transitions, MuJoCo
measures the predicted ZMP on the slope, and bad terrain is refused with its key."""

from __future__ import annotations

import json
import math
import subprocess
import sys
import tomllib
from importlib import resources

import numpy as np
import pytest
from reference import zmp_from_columns
from toml_writer import dumps

import ballast
from ballast.motion import motion_along_path, path_profile, waypoint_path
from ballast.output.io import read_plan_csv, write_plan
from ballast.planner.problem import build_setting
from ballast.stability.zmp import motion_zmp

G = 9.80665


def _builtin(name: str) -> dict:
    return tomllib.loads(resources.files("ballast.scenario").joinpath(
        "builtin", f"{name}.toml").read_text())


def _plane(slope_deg: float, downhill_deg: float) -> dict:
    data = _builtin("ramp-brake")
    data["terrain"] = {"kind": "plane", "slope": slope_deg, "downhill": downhill_deg}
    return data


def _turning_motion(dt: float = 0.002):
    """A path with a 90° corner: the vehicle turns on the slope (yaw rate, cross-slope)."""
    path = waypoint_path(np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 2.0]]), 0.5)
    zones = [(c.s_start, c.s_end, math.sqrt(1.0 * c.radius)) for c in path.corners]
    profile = path_profile(path.length, zones, 1.2, 1.5, 2.0, 20.0)
    return motion_along_path(path, profile, dt, 0.3)


@pytest.mark.parametrize(("slope", "downhill"), [(6.0, 0.0), (8.0, 30.0), (4.76, -120.0)])
def test_a_uniform_slope_equals_a_tilted_gravity(slope, downhill):
    """On a plane, ballast's ZMP of the frozen arm on a turning drive equals the level-ground
    ZMP of the same motion written in the plane's own frame, under gravity turned by the
    slope (eqs. 1–2 with g = R_Pᵀ (0, 0, −g), written out here), to 1e-9 m; and O' stands on
    the plane: its z axis is the plane's normal, its origin at the plane's height."""
    sc = ballast.scenario_from_dict(_plane(slope, downhill), "plane.toml")
    setting = build_setting(sc)
    robot = setting.robot
    motion = setting.terrain.place(_turning_motion())
    frozen = robot.frozen(len(motion.t))
    ours = motion_zmp(robot, frozen, motion)

    th, d = math.radians(slope), math.radians(downhill)
    normal = np.array([math.sin(th) * math.cos(d), math.sin(th) * math.sin(d), math.cos(th)])
    np.testing.assert_allclose(motion.rotation[:, :, 2], np.broadcast_to(normal, (len(motion.t), 3)),
                               atol=1e-12)
    xy = motion.position
    np.testing.assert_allclose(motion.origin[:, 2],
                               -math.tan(th) * (xy[:, 0] * math.cos(d) + xy[:, 1] * math.sin(d)),
                               atol=1e-12)

    # the plane's frame P: z along the normal, x along the steepest descent
    down = np.array([math.cos(th) * math.cos(d), math.cos(th) * math.sin(d), -math.sin(th)])
    frame_p = np.column_stack([down, np.cross(normal, down), normal])  # P's axes in the world
    world = motion.origin[:, None, :] + np.einsum("nij,npj->npi", motion.rotation,
                                                  np.asarray(frozen.particles))
    p = world @ frame_p  # (N, P, 3) in P, z = height above the plane
    gravity = frame_p.T @ np.array([0.0, 0.0, -G])
    dt = motion.dt
    acc = (p[2:] - 2 * p[1:-1] + p[:-2]) / dt**2  # interior samples
    p = p[1:-1]
    m = robot.masses
    fz = m * (acc[..., 2] - gravity[2])
    zmp_p = np.column_stack([
        (fz * p[..., 0] - m * (acc[..., 0] - gravity[0]) * p[..., 2]).sum(1) / fz.sum(1),
        (fz * p[..., 1] - m * (acc[..., 1] - gravity[1]) * p[..., 2]).sum(1) / fz.sum(1)])
    origin_p = (motion.origin @ frame_p)[1:-1, :2]
    e1_p = np.einsum("ij,ni->nj", frame_p, motion.rotation[:, :, 0])[1:-1, :2]
    e2_p = np.einsum("ij,ni->nj", frame_p, motion.rotation[:, :, 1])[1:-1, :2]
    rel = zmp_p - origin_p
    theirs = np.column_stack([(rel * e1_p).sum(1), (rel * e2_p).sum(1)])
    np.testing.assert_allclose(ours[1:-1], theirs, atol=1e-9)
    # the cross-slope shows: turning on the slope moves the ZMP sideways
    assert np.abs(ours[:, 1]).max() > 0.005


@pytest.mark.parametrize(("slope", "downhill", "yaw"), [(5.71, 0.0, 0.0), (10.0, 90.0, 0.3),
                                                      (3.0, 200.0, -2.0)])
def test_at_rest_on_a_slope_the_zmp_moves_downhill_by_h_tan_theta(slope, downhill, yaw):
    """A robot standing still on a slope θ: its ZMP is its centre of mass's foot in the
    support plane moved downhill, within the plane, by h tan θ (h the centre of mass's height
    above the plane), to 1e-9 m."""
    sc = ballast.scenario_from_dict(_plane(slope, downhill), "plane.toml")
    setting = build_setting(sc)
    robot = setting.robot
    n = 40
    from ballast.motion import VehicleMotion

    still = VehicleMotion(t=np.arange(n) * 0.01, position=np.tile([0.7, -0.4], (n, 1)),
                          velocity=np.zeros((n, 2)), acceleration=np.zeros((n, 2)),
                          yaw=np.full(n, yaw), yaw_rate=np.zeros(n), speed=np.zeros(n),
                          path_accel=np.zeros(n), lateral_accel=np.zeros(n), motion_start=0.0,
                          motion_end=0.0)
    motion = setting.terrain.place(still)
    kin = robot.frozen(n)
    zmp = motion_zmp(robot, kin, motion)
    com = (robot.masses @ np.asarray(kin.particles[0])) / robot.total_mass  # in O'
    th, d = math.radians(slope), math.radians(downhill)
    down_world = np.array([math.cos(th) * math.cos(d), math.cos(th) * math.sin(d),
                           -math.sin(th)])
    down = motion.rotation[0].T @ down_world  # in O': in the plane
    assert abs(down[2]) < 1e-12
    expected = com[:2] + com[2] * math.tan(th) * down[:2] / np.linalg.norm(down[:2])
    np.testing.assert_allclose(zmp, np.broadcast_to(expected, zmp.shape), atol=1e-9)


def test_a_slope_the_robot_cannot_stand_on_at_rest_is_refused(tmp_path):
    """The paper's robot faces downhill on a plane: at rest its ZMP is its centre of mass's
    foot moved downhill by h tan θ (the test above), which leaves the support's front edge
    x' = 0.3 m at θ_c = atan((0.3 - x) / h). Half a degree below θ_c it plans; half a degree
    above it tips as it stands, and the file is refused in one line (exit 2) with nothing
    written, as a centre of mass outside the support is on level ground."""
    setting = build_setting(ballast.scenario_from_dict(_plane(0.0, 0.0)))
    robot = setting.robot
    particles = np.asarray(robot.frozen(1).particles[0])
    com = robot.masses @ particles / robot.total_mass  # in O', from the particles
    critical = math.degrees(math.atan((0.3 - com[0]) / com[2]))
    assert 15.0 < critical < 25.0
    ballast.plan(ballast.scenario_from_dict(_plane(critical - 0.5, 0.0)))  # stands: plans
    (tmp_path / "steep.toml").write_text(dumps(_plane(critical + 0.5, 0.0)))
    run = subprocess.run([sys.executable, "-m", "ballast", "plan", str(tmp_path / "steep.toml"),
                          "--out", str(tmp_path / "out")], capture_output=True, text=True)
    assert run.returncode == 2, run.stderr
    lines = [line for line in run.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and "terrain" in lines[0] and "support polygon" in lines[0], run.stderr
    assert not (tmp_path / "out").exists()


def _ramp_with_transitions() -> dict:
    data = _builtin("ramp-brake")
    data["terrain"] = {"kind": "ramps", "ramps": [[0.5, 3.0, -10.0], [3.0, 4.2, -4.0]],
                       "blend": 0.4}
    return data


@pytest.mark.parametrize("variant", ["ramp-brake", "transitions"])
def test_plan_csv_is_recomputed_independently_on_a_ramp(tmp_path, variant):
    """plan.csv's ZMP, recomputed from its own columns (x, y, yaw, pitch, roll, ground_z and
    the joints) by scipy's rotations and 3-point second differences (the blends' ends are
    kinks in the ground's curvature: a wider stencil smears them), is within 1 mm of the
    plan's, the frozen arm's too; the ramp's pitch is atan(grade) on its straight part."""
    data = _builtin("ramp-brake") if variant == "ramp-brake" else _ramp_with_transitions()
    text = dumps(data)
    (tmp_path / "s.toml").write_text(text)
    plan = ballast.plan(ballast.load_scenario(tmp_path / "s.toml"))
    write_plan(plan, tmp_path / "out", figures=False)
    cols = read_plan_csv(tmp_path / "out" / "plan.csv")
    _, zmp = zmp_from_columns(text, cols, stencil="central")  # a transition's kinks need it
    inner = slice(5, -5)
    assert np.abs(zmp[inner] - np.column_stack([cols["zmp_x"], cols["zmp_y"]])[inner]).max() < 1e-3
    frozen = {**cols, **{f"q_{n}": np.full(len(cols["t"]), v) for n, v in
                         zip(("yaw", "pitch"), plan.model.q0, strict=True)}}
    _, zmp_free = zmp_from_columns(text, frozen, stencil="central")
    assert np.abs(zmp_free[inner] - np.column_stack([cols["zmp_free_x"],
                                                     cols["zmp_free_y"]])[inner]).max() < 1e-3
    straight = np.abs(np.gradient(cols["pitch"], cols["t"])) < 1e-9
    assert np.allclose(cols["pitch"][straight & (cols["pitch"] > 0.09)], math.atan(0.1), atol=1e-9)
    assert plan.summary()["steepest_slope"] == pytest.approx(math.atan(0.1), abs=1e-9)


def test_the_slope_adds_to_the_brake(tmp_path):
    """ramp-brake's frozen arm: its peak ZMP lies forward of the same drive's on level ground
    by about Σ m z g sin θ / (M g) (the slope's share of the braking), and only on the slope
    does it leave the support polygon."""
    on_ramp = ballast.plan(ballast.load_scenario("ramp-brake"))
    level = _builtin("ramp-brake")
    del level["terrain"]
    flat = ballast.plan(ballast.scenario_from_dict(level, "level.toml"))
    assert on_ramp.zmp_free[:, 0].max() > 0.3 > flat.zmp_free[:, 0].max()
    robot = flat.model
    height = float(robot.masses @ robot.frozen(1).particles[0][:, 2]) / robot.total_mass
    shift = on_ramp.zmp_free[:, 0].max() - flat.zmp_free[:, 0].max()
    theta = math.atan(0.1)
    assert shift == pytest.approx(height * math.sin(theta) / math.cos(theta), rel=0.15)
    assert on_ramp.feasible and on_ramp.degree.min() >= 0.5 - 1e-3


@pytest.mark.parametrize(("change", "key"), [
    ({"ramps": [[0.0, 1.0, -10.0]], "blend": 1.5}, "blend"),
    ({"ramps": [[0.0, 1.0, -120.0]]}, "ramps"),
    ({"ramps": [[1.0, 0.5, -10.0]]}, "ramps"),
    ({"ramps": [[0.0, 1.0]]}, "ramps[0][2]: required field is missing"),  # the field, not its tag
    ({"ramps": []}, "ramps: List should have at least 1 item"),
    ({"kind": "plane", "slope": 3.0, "ramps": [[0.0, 1.0, 5.0]]}, "ramps: unknown key"),
    ({"kind": None}, "kind: required field is missing; allowed: heightmap, plane, ramps"),
])
def test_bad_ramps_are_refused_with_their_key(tmp_path, change, key):
    data = _builtin("ramp-brake")
    data["terrain"] = {k: v for k, v in ({"kind": "ramps"} | change).items() if v is not None}
    (tmp_path / "bad.toml").write_text(dumps(data))
    run = subprocess.run([sys.executable, "-m", "ballast", "plan", str(tmp_path / "bad.toml"),
                          "--out", str(tmp_path / "out")], capture_output=True, text=True)
    assert run.returncode == 2
    assert f"terrain.{key}" in run.stderr
    assert not (tmp_path / "out").exists()


def test_a_heightmap_with_nan_or_that_misses_the_path_is_refused(tmp_path):
    grid = np.zeros((20, 30))
    data = _builtin("ramp-brake")
    data["terrain"] = {"kind": "heightmap", "file": "ground.npy", "resolution": 0.1,
                       "origin": [-1.0, -1.0]}
    (tmp_path / "s.toml").write_text(dumps(data))
    bad = grid.copy()
    bad[3, 4] = np.nan
    np.save(tmp_path / "ground.npy", bad)
    run = subprocess.run([sys.executable, "-m", "ballast", "plan", str(tmp_path / "s.toml"),
                          "--out", str(tmp_path / "out")], capture_output=True, text=True)
    assert run.returncode == 2 and "terrain.file" in run.stderr and "NaN" in run.stderr
    np.save(tmp_path / "ground.npy", grid)  # covers x to 1.9 m; the drive goes to 4.8 m
    run = subprocess.run([sys.executable, "-m", "ballast", "plan", str(tmp_path / "s.toml"),
                          "--out", str(tmp_path / "out")], capture_output=True, text=True)
    assert run.returncode == 2 and "terrain.file" in run.stderr and "covers" in run.stderr
    assert not (tmp_path / "out").exists()


@pytest.mark.sim
def test_mujoco_measures_the_predicted_zmp_on_the_ramp():
    """ramp-brake in MuJoCo: the compensated arm's CoP on the support plane is within 1 mm
    rms of the prediction and every wheel stays loaded; the frozen arm lifts a wheel within
    30 ms of where its predicted ZMP leaves the support polygon."""
    pytest.importorskip("mujoco", reason="needs the 'sim' extra")
    from ballast.sim.verify import verify

    plan = ballast.plan(ballast.load_scenario("ramp-brake"))
    v = verify(plan)
    rep = v.compensated
    e = np.linalg.norm(rep.cop - plan.zmp, axis=1)
    assert np.sqrt(np.nanmean(e**2)) < 1e-3
    assert rep.wheel_load.min() > 0.0 and not rep.lift_off and not rep.tipped
    leaves = plan.t[np.flatnonzero(plan.zmp_free[:, 0] > 0.3)[0]]
    assert v.frozen.lift_off
    assert abs(v.frozen.lift_off_time - leaves) < 0.030


def test_an_estop_on_the_ramp_is_recomputed_independently(tmp_path):
    """``ballast estop ramp-brake`` (SPEC §13 on the slope): every response's plan.csv carries
    the ground's pitch and height, its ZMP recomputed from its own columns within 1 mm; the
    frozen arm's braked drive tips downhill where the same stop on level ground does not."""
    run = subprocess.run([sys.executable, "-m", "ballast", "estop", "ramp-brake", "--triggers",
                          "6", "--out", str(tmp_path / "ramp")], capture_output=True, text=True)
    assert run.returncode in (0, 3), run.stderr  # 3: the reactive arm tips somewhere
    text = dumps(_builtin("ramp-brake"))
    for response in ("frozen", "reactive", "planned"):
        cols = read_plan_csv(tmp_path / "ramp" / "worst" / response / "plan.csv")
        assert np.abs(cols["pitch"]).max() == pytest.approx(math.atan(0.1), abs=1e-9)
        _, zmp = zmp_from_columns(text, cols, stencil="central")
        inner = slice(5, -5)
        both = np.isfinite(cols["zmp_x"][inner])
        got = np.column_stack([cols["zmp_x"], cols["zmp_y"]])[inner][both]
        assert np.abs(zmp[inner][both] - got).max() < 1e-3, response
    import json

    ramp = json.loads((tmp_path / "ramp" / "estop.json").read_text())["responses"]
    level = _builtin("ramp-brake")
    del level["terrain"]
    (tmp_path / "level.toml").write_text(dumps(level))
    subprocess.run([sys.executable, "-m", "ballast", "estop", str(tmp_path / "level.toml"),
                    "--triggers", "6", "--out", str(tmp_path / "level")], capture_output=True,
                   text=True)
    flat = json.loads((tmp_path / "level" / "estop.json").read_text())["responses"]
    assert ramp["frozen"]["min_degree"] < flat["frozen"]["min_degree"] - 0.05
    assert ramp["planned"]["min_degree"] >= 0.5 - 1e-3


def test_the_fastest_drive_brakes_less_hard_downhill_by_the_slopes_share():
    """The fastest stabilisable drive (SPEC §10) on ramp-brake's slope against level ground,
    stability binding at the brake in both: the ZMP's shift is h (a + g sin θ) / (g cos θ)
    on the slope and h a / g on level ground, so the hardest brake downhill is
    a_level cos θ − g sin θ, within 2 % (the search's precision)."""
    data = _builtin("ramp-brake")
    data["motion"].update({"fastest": True, "max_decel": 15.0, "max_jerk": 40.0})
    on_ramp = ballast.plan(ballast.scenario_from_dict(data, "ramp.toml")).summary()["fastest"]
    del data["terrain"]
    level = ballast.plan(ballast.scenario_from_dict(data, "level.toml")).summary()["fastest"]
    assert on_ramp["binding"] and level["binding"]  # stability binds, not the 15 m/s² cap
    theta = math.atan(0.1)
    expected = level["limits"]["decel"] * math.cos(theta) - G * math.sin(theta)
    assert on_ramp["limits"]["decel"] == pytest.approx(expected, rel=0.02)
    assert level["limits"]["decel"] - on_ramp["limits"]["decel"] > 0.9 * G * math.sin(theta)


def test_the_bag_carries_the_vehicles_attitude_on_the_ramp(tmp_path):
    """``ballast export`` of ramp-brake: /tf's odom → base link is at (x, y, ground_z) and
    turned by Rz(yaw) Ry(pitch) Rx(roll) of plan.csv (SPEC §15 on §18's ground)."""
    pytest.importorskip("rosbags", reason="needs the 'ros' extra")
    from rosbags.highlevel import AnyReader
    from scipy.spatial.transform import Rotation

    plan = ballast.plan(ballast.load_scenario("ramp-brake"))
    write_plan(plan, tmp_path / "run", figures=False)
    run = subprocess.run([sys.executable, "-m", "ballast", "export", str(tmp_path / "run")],
                         capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    cols = read_plan_csv(tmp_path / "run" / "plan.csv")
    seen = 0
    with AnyReader([tmp_path / "run" / "bag"]) as reader:
        conns = [c for c in reader.connections if c.topic == "/tf"]
        for _, stamp, raw in reader.messages(connections=conns):
            msg = reader.deserialize(raw, conns[0].msgtype)
            base = next(tf for tf in msg.transforms if tf.header.frame_id == "odom")
            k = int(np.argmin(np.abs(cols["t"] - (stamp - reader.start_time) * 1e-9)))
            q = base.transform.rotation
            yaw, pitch, roll = Rotation.from_quat([q.x, q.y, q.z, q.w]).as_euler("ZYX")
            assert pitch == pytest.approx(cols["pitch"][k], abs=1e-9)
            assert base.transform.translation.z == pytest.approx(cols["ground_z"][k], abs=1e-9)
            seen += 1
    assert seen > 100


def test_the_reports_3d_view_draws_the_ground_and_gravity_in_o_prime(tmp_path):
    """The report's ground around the robot, in O': on ramp-brake's straight slope it is the
    support plane itself (z̄ = 0 to 1e-9 m) and gravity pulls forward, ``(sin θ, 0, −cos θ)``
    with θ the pitch; the page carries the ground surface and the gravity arrow."""
    from ballast.report.page import _ground_in_vehicle

    plan = ballast.plan(ballast.load_scenario("ramp-brake"))
    write_plan(plan, tmp_path / "run", figures=False)
    cols = read_plan_csv(tmp_path / "run" / "plan.csv")
    k = np.flatnonzero(cols["x"] < 3.5)[::500]  # the ground 1 m around: all the straight slope
    grid, down = _ground_in_vehicle(plan.scenario, plan.model, cols, k)
    assert np.abs(grid[..., 2]).max() < 1e-9
    theta = math.atan(0.1)
    np.testing.assert_allclose(down, np.tile([math.sin(theta), 0.0, -math.cos(theta)],
                                             (len(k), 1)), atol=1e-12)
    run = subprocess.run([sys.executable, "-m", "ballast", "report", str(tmp_path / "run")],
                         capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    page = (tmp_path / "run" / "report.html").read_text()
    assert '"name":"ground"' in page and '"name":"gravity"' in page


def test_the_online_stabiliser_balances_on_a_slope(tmp_path):
    """``ballast online`` (SPEC §16) on paper-online's drive down a 3° plane: the executed
    motion's plan.csv carries the ground, its ZMP recomputed from its own columns within
    1 mm, and the online arm keeps the ZMP nearer the valid region than preview control with
    the same horizon."""
    import json

    data = _builtin("paper-online")
    data["terrain"] = {"kind": "plane", "slope": 3.0, "downhill": 0.0}
    text = dumps(data)
    (tmp_path / "s.toml").write_text(text)
    run = subprocess.run([sys.executable, "-m", "ballast", "online", str(tmp_path / "s.toml"),
                          "--out", str(tmp_path / "out")], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    cols = read_plan_csv(tmp_path / "out" / "plan.csv")
    assert np.allclose(cols["pitch"], math.radians(3.0), atol=1e-9)
    _, zmp = zmp_from_columns(text, cols, stencil="central")
    inner = slice(5, -5)
    assert np.abs(zmp[inner] - np.column_stack([cols["zmp_x"], cols["zmp_y"]])[inner]).max() < 1e-3
    online = json.loads((tmp_path / "out" / "online.json").read_text())
    preview, frozen = online["compare"]["preview"], online["compare"]["frozen"]
    assert online["max_outside_valid"] < preview["max_outside_valid"] < frozen["max_outside_valid"]
    assert not online["tipped"]
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["steepest_slope"] == pytest.approx(math.radians(3.0), abs=1e-9)


@pytest.mark.urdf
def test_a_level_2_task_on_a_1_in_12_ramp():
    """tiago-tray (the tray held level and in place in O', SPEC §9) driven up a 1:12 ramp:
    the task holds to its tolerance and the plan stays valid; at rest on the slope the frozen
    arm's ZMP is the URDF robot's centre of mass's foot moved downhill (backward) by h tan θ
    (1e-9 m). (Down the ramp its brake needs more than the tray's null space gives.)"""
    pytest.importorskip("pinocchio", reason="needs the 'urdf' extra")
    data = _builtin("tiago-tray")
    data["terrain"] = {"kind": "ramps", "ramps": [[-1.0, 6.0, 8.33]], "blend": 0.3}
    plan = ballast.plan(ballast.scenario_from_dict(data, "tray-ramp.toml"))
    assert plan.feasible
    assert plan.task_error <= plan.scenario.task.tolerance
    assert plan.degree.min() >= 0.5 - 1e-3
    robot = plan.model
    com = robot.com(robot.q0[None])[0]  # in O'
    theta = math.atan(0.0833)
    assert plan.ground.pitch[0] == pytest.approx(-theta, abs=1e-12)  # nose up
    expected = com[:2] - np.array([com[2] * math.tan(theta), 0.0])
    np.testing.assert_allclose(plan.zmp_free[:50], np.broadcast_to(expected, (50, 2)), atol=1e-9)


def test_the_dock_plate_is_recomputed_and_too_fast_is_refused(tmp_path):
    """dock-plate (a heightmap, SPEC §18): plan.csv's ZMP recomputed from its own columns
    within 1 mm; its ground_z climbs the plate's 4 cm; driven at 1.2 m/s the robot would leave
    the ground at the chamfer's edge, and the answer is one line naming terrain, exit 2."""
    data = _builtin("dock-plate")
    data["terrain"]["file"] = str(resources.files("ballast.scenario").joinpath(
        "builtin", "dock-plate.npy"))
    text = dumps(data)
    (tmp_path / "s.toml").write_text(text)
    plan = ballast.plan(ballast.load_scenario(tmp_path / "s.toml"))
    write_plan(plan, tmp_path / "out", figures=False)
    cols = read_plan_csv(tmp_path / "out" / "plan.csv")
    assert cols["ground_z"][0] == pytest.approx(0.0, abs=1e-9)
    assert cols["ground_z"][-1] == pytest.approx(0.04, abs=1e-6)
    _, zmp = zmp_from_columns(text, cols, stencil="central")
    inner = slice(5, -5)
    assert np.abs(zmp[inner] - np.column_stack([cols["zmp_x"], cols["zmp_y"]])[inner]).max() < 1e-3
    assert plan.feasible and plan.zmp_free[:, 0].max() > 0.3  # the frozen arm would tip
    data["motion"]["max_speed"] = 1.2
    (tmp_path / "fast.toml").write_text(dumps(data))
    run = subprocess.run([sys.executable, "-m", "ballast", "plan", str(tmp_path / "fast.toml"),
                          "--out", str(tmp_path / "fast")], capture_output=True, text=True)
    assert run.returncode == 2
    assert "terrain" in run.stderr and "leaves the ground" in run.stderr
    assert len(run.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "fast").exists()


@pytest.mark.sim
def test_a_contact_the_plan_leaves_unloaded_on_a_slope_is_off_the_ground_in_mujoco(tmp_path):
    """TIAGo across a 3° plane, its arm reaching out: where the compliant-plane loads put a
    contact in tension, MuJoCo lifts a wheel within 20 ms of it; the frozen arm's contact is
    in tension from the start, and verify writes its summary for that too (it raised on
    the empty load comparison before, leaving temporary files)."""
    pytest.importorskip("mujoco", reason="needs the 'sim' extra")
    from ballast.sim.verify import verify

    data = _builtin("tiago-ramp")
    data["terrain"] = {"kind": "plane", "slope": 3.0}
    del data["stability"]["min_wheel_load"]
    data["robot"]["posture"].update(arm_1_joint=60.0, arm_2_joint=30.0)
    data["motion"] = {"kind": "s-curve", "start": [0.0, 0.0], "goal": [0.5, 0.0], "max_speed": 0.3,
                      "max_accel": 0.3, "max_jerk": 5.0}
    data["solver"].update(dt=0.004, rest=0.3)
    plan = ballast.plan(ballast.scenario_from_dict(data))
    v = verify(plan)
    for rep, predicted in ((v.frozen, v.loads_free), (v.compensated, v.loads)):
        tension = plan.t[np.flatnonzero(predicted.min(axis=1) < 0.0)[0]]
        assert rep.lift_off and abs(rep.lift_off_time - tension) < 0.020, (rep.lift_off_time, tension)
    assert v.frozen.lift_off_time <= plan.t[0] + plan.dt  # off the ground from the start
    v.write(tmp_path)
    verified = json.loads((tmp_path / "verify.json").read_text())
    assert verified["frozen"]["lift_off"] and "frozen" not in verified["wheel_loads"]
    assert not [p.name for p in tmp_path.rglob(".*")]
