"""Bends, rotation and recorded trajectories (eq. 3 with a turning vehicle frame)."""

import tomllib
from importlib import resources

import numpy as np
import pytest

import ballast
from ballast import G, ScenarioError
from ballast.model import build_model
from ballast.motion.build import build_motion
from ballast.stability.zmp import zmp_vehicle_frame


@pytest.fixture(scope="module")
def robot():
    return build_model(ballast.load_scenario("paper"))


def _frozen(robot, n):
    p = robot.forward(robot.q0[None]).particles
    return np.broadcast_to(p, (n, *p.shape[1:])), p[0]


def test_circular_arc_at_constant_speed_shifts_the_zmp_outward_by_v2_over_r(robot):
    radius, speed, dt = 2.0, 1.5, 1e-3  # [m], [m/s], [s]
    t = np.arange(0, 3.0, dt)
    omega = speed / radius
    phi = omega * t
    position = np.column_stack([radius * np.sin(phi), radius * (1 - np.cos(phi))])  # left turn
    particles, p0 = _frozen(robot, len(t))
    zmp = zmp_vehicle_frame(robot.masses, particles, position, phi, dt)[5:-5]
    m = robot.masses
    com = m @ p0 / m.sum()
    sum_mz = m @ p0[:, 2]
    # every particle has ȳ = 0: the lateral shift is exactly −(v²/R) Σ m z / (M g)
    np.testing.assert_allclose(zmp[:, 1], com[1] - speed**2 / radius * sum_mz / (m.sum() * G),
                               atol=1e-8)
    # and the centripetal pull on the forward-offset particles moves x̄ by ω² Σ m z x̄ / (M g)
    np.testing.assert_allclose(zmp[:, 0], com[0] + omega**2 * (m * p0[:, 2]) @ p0[:, 0]
                               / (m.sum() * G), atol=1e-8)


@pytest.mark.parametrize(("omega0", "alpha"), [(2.0, 0.0), (0.0, 1.5)])
def test_rotation_in_place_gives_centrifugal_and_tangential_zmp_shifts(robot, omega0, alpha):
    dt = 1e-3
    t = np.arange(0, 1.0, dt)
    yaw = omega0 * t + 0.5 * alpha * t**2
    omega = omega0 + alpha * t
    position = np.tile([0.7, -0.2], (len(t), 1))
    q = np.radians([40.0, 30.0])  # arm turned, so the payload is off the x̄ axis
    p = robot.forward(q[None]).particles
    particles = np.broadcast_to(p, (len(t), *p.shape[1:]))
    zmp = zmp_vehicle_frame(robot.masses, particles, position, yaw, dt)[5:-5]
    m, pb = robot.masses, p[0]
    mz = m * pb[:, 2]
    w2 = (omega**2)[5:-5, None]
    # in O': a_i = −ω² p̄_i + α ẑ × p̄_i (horizontal), and x_zmp = Σ m (g x − ẍ z) / (M g)
    centrifugal = w2 * (mz @ pb[:, :2])
    tangential = -alpha * (mz @ np.column_stack([-pb[:, 1], pb[:, 0]]))
    expected = (G * (m @ pb[:, :2]) + centrifugal + tangential) / (m.sum() * G)
    np.testing.assert_allclose(zmp, expected, atol=1e-7)


def test_bend_path_has_continuous_curvature_and_respects_every_limit():
    sc = ballast.load_scenario("bend")
    m = build_motion(sc)
    dt = m.dt
    lim = sc.motion
    assert m.speed.max() <= lim.max_speed * (1 + 1e-9)
    assert np.abs(m.lateral_accel).max() <= lim.max_lateral_accel * (1 + 1e-6)
    assert m.path_accel.max() <= lim.max_accel * (1 + 1e-9)
    assert m.path_accel.min() >= -lim.decel * (1 + 1e-9)
    assert np.abs(np.diff(m.path_accel)).max() / dt <= lim.max_jerk * (1 + 1e-6)
    # continuous curvature: the lateral acceleration has no steps
    assert np.abs(np.diff(m.lateral_accel)).max() < 0.05  # a step would be ~3 m/s²
    # and it ends on the last waypoint, heading along the last segment
    np.testing.assert_allclose(m.position[-1], lim.waypoints[-1], atol=1e-6)
    assert m.yaw[-1] == pytest.approx(np.pi / 2, abs=1e-6)
    # the world acceleration recomputed by finite differences agrees with the analytic one
    fd = np.gradient(np.gradient(m.position, dt, axis=0), dt, axis=0)
    assert np.abs(fd[5:-5] - m.acceleration[5:-5]).max() < 0.02


def test_bend_drives_the_frozen_zmp_out_sideways_and_the_plan_brings_it_back():
    plan = ballast.plan(ballast.load_scenario("bend"))
    out = ~plan.regions.valid.contains(plan.zmp_free)
    assert out.any()
    assert np.abs(plan.zmp_free[out, 1]).max() > 0.1  # sideways: |ȳ| beyond the valid 0.1 m
    assert plan.converged and plan.feasible
    assert plan.residual <= 1e-4
    assert np.abs(plan.q[:, 0]).max() > np.radians(5)  # joint 1 turns the arm sideways


def _write_csv(path, t, pose):
    np.savetxt(path, np.column_stack([t, pose]), delimiter=",", header="t,x,y,yaw",
               comments="", fmt="%.12g")


def test_trajectory_file_gives_the_same_plan_as_the_path(tmp_path):
    path_sc = ballast.load_scenario("bend")
    path_plan = ballast.plan(path_sc)
    m = build_motion(path_sc)
    t100 = np.arange(m.motion_start, m.motion_end + 0.01, 0.01)  # 100 Hz, the moving part
    pose = np.column_stack([np.interp(t100, m.t, m.position[:, 0]),
                            np.interp(t100, m.t, m.position[:, 1]),
                            np.interp(t100, m.t, m.yaw)])
    _write_csv(tmp_path / "bend.csv", t100, pose)
    data = tomllib.loads(resources.files("ballast.scenario").joinpath("builtin",
        "bend.toml").read_text())
    data["motion"] = {"kind": "trajectory", "file": "bend.csv"}
    (tmp_path / "bend-traj.toml").write_text("")  # the scenario file's folder is the base
    traj_sc = ballast.scenario_from_dict(data, str(tmp_path / "bend-traj.toml"),
                                         base_dir=tmp_path)
    traj_plan = ballast.plan(traj_sc)
    n = min(path_plan.samples, traj_plan.samples)
    assert traj_plan.converged and traj_plan.feasible
    np.testing.assert_allclose(traj_plan.position[:n], path_plan.position[:n], atol=1e-4)
    np.testing.assert_allclose(traj_plan.zmp_free[:n], path_plan.zmp_free[:n], atol=2e-3)
    np.testing.assert_allclose(traj_plan.zmp[:n], path_plan.zmp[:n], atol=2e-3)
    np.testing.assert_allclose(traj_plan.q[:n], path_plan.q[:n], atol=1e-4)  # seen: 5e-7 rad


def test_recorded_holonomic_trajectory_with_heading_changes_at_100_hz(tmp_path):
    # a base that drives 2.5 m in x while turning from 0 to 90°, recorded at 100 Hz
    t = np.arange(0.0, 4.0 + 1e-9, 0.01)
    s = 0.5 - 0.5 * np.cos(np.pi * t / 4.0)  # smooth rest to rest
    pose = np.column_stack([2.5 * s, 0.3 * np.sin(np.pi * s) ** 2, np.pi / 2 * s])
    _write_csv(tmp_path / "rec.csv", t, pose)
    data = tomllib.loads(resources.files("ballast.scenario").joinpath("builtin",
        "paper.toml").read_text())
    data["motion"] = {"kind": "trajectory", "file": str(tmp_path / "rec.csv")}
    data["solver"]["dt"] = 0.002
    plan = ballast.plan(ballast.scenario_from_dict(data))
    assert plan.converged and plan.residual <= 1e-4
    rest = data["solver"]["rest"]
    inside = (plan.t >= rest) & (plan.t <= rest + 4.0)
    np.testing.assert_allclose(plan.position[inside, 0],
                               np.interp(plan.t[inside] - rest, t, pose[:, 0]), atol=1e-4)
    np.testing.assert_allclose(plan.yaw[inside], np.interp(plan.t[inside] - rest, t, pose[:, 2]),
                               atol=1e-4)


@pytest.mark.parametrize(("content", "match"), [
    ("t,x,y\n0,0,0\n1,0,0\n2,0,0\n3,0,0\n", "lacks column"),
    ("t,x,y,yaw\n0,0,0,0\n1,0,0,0\n", "at least 4"),
    ("t,x,y,yaw\n0,0,0,0\n1,0,0,0\n1,0,0,0\n2,0,0,0\n", "increase strictly"),
    ("t,x,y,yaw\n0,0,0,0\n1,nan,0,0\n2,0,0,0\n3,0,0,0\n", "NaN"),
    ("t,x,y,yaw\n0,0,0,0\n1,1,0,0\n2,2,0,0\n3,3,0,0\n", "not at rest"),
])
def test_bad_trajectory_files_are_one_line_errors(tmp_path, paper_toml, content, match):
    (tmp_path / "bad.csv").write_text(content)
    data = tomllib.loads(paper_toml)
    data["motion"] = {"kind": "trajectory", "file": "bad.csv"}
    with pytest.raises(ScenarioError, match=match) as err:
        ballast.scenario_from_dict(data, "s.toml", base_dir=tmp_path)
    assert "motion.file" in str(err.value) and "\n" not in str(err.value)


def test_missing_trajectory_file_names_the_field(paper_toml, tmp_path):
    data = tomllib.loads(paper_toml)
    data["motion"] = {"kind": "trajectory", "file": "nope.csv"}
    with pytest.raises(ScenarioError, match="motion.file.*does not exist"):
        ballast.scenario_from_dict(data, "s.toml", base_dir=tmp_path)


def test_corner_radius_too_large_for_the_waypoints_is_rejected(paper_toml):
    data = tomllib.loads(paper_toml)
    data["motion"] = {"kind": "path", "waypoints": [[0, 0], [1, 0], [1, 1]], "corner_radius": 2.0,
                      "max_speed": 1.0, "max_accel": 1.0, "max_jerk": 5.0}
    with pytest.raises(ScenarioError, match="corner_radius"):
        ballast.scenario_from_dict(data)


def test_holonomic_base_turning_while_it_drives_straight(paper_toml):
    data = tomllib.loads(paper_toml)
    data["motion"] |= {"yaw": 0.0, "yaw_end": 90.0}
    sc = ballast.scenario_from_dict(data)
    m = build_motion(sc)
    assert m.yaw[0] == 0.0 and m.yaw[-1] == pytest.approx(np.pi / 2)
    np.testing.assert_allclose(m.position[:, 1], 0.0, atol=1e-12)  # the path stays straight
    np.testing.assert_allclose(m.yaw_rate, np.gradient(m.yaw, m.dt), atol=2e-3)
    plan = ballast.plan(sc)
    assert plan.converged and plan.residual <= 1e-4
    # while it turns, the braking acceleration swings from x̄ into ȳ of the vehicle frame
    peak = int(np.argmin(plan.path_accel))
    assert abs(plan.zmp_free[peak, 1]) > 0.01


def test_yaw_end_needs_yaw(paper_toml):
    data = tomllib.loads(paper_toml)
    data["motion"]["yaw_end"] = 90.0
    with pytest.raises(ScenarioError, match="yaw_end"):
        ballast.scenario_from_dict(data)
