"""Level 3 (SPEC §12): only the endpoint's world task is given; the vehicle's motion and the
arm's are derived. Each plan is recomputed from plan.csv alone: the endpoint in the world,
the vehicle's limits by finite differences, the ZMP (force included)."""

from __future__ import annotations

import math
import tomllib
from importlib import resources

import numpy as np
import pytest
from reference import particles_vehicle, zmp_from_columns
from toml_writer import dumps

import ballast
from ballast.cli import main
from ballast.output.io import read_plan_csv, write_plan

BUILTIN = resources.files("ballast.scenario").joinpath("builtin")


def _toml(name: str) -> dict:
    return tomllib.loads(BUILTIN.joinpath(f"{name}.toml").read_text())


@pytest.fixture(scope="module")
def tray_carry(tmp_path_factory):
    plan = ballast.plan(ballast.load_scenario("tray-carry"))
    out = write_plan(plan, tmp_path_factory.mktemp("tc") / "run", figures=False)
    return plan, read_plan_csv(out / "plan.csv")


@pytest.fixture(scope="module")
def tiago_push(tmp_path_factory):
    pytest.importorskip("pinocchio", reason="needs the 'urdf' extra")
    plan = ballast.plan(ballast.load_scenario("tiago-push"))
    out = write_plan(plan, tmp_path_factory.mktemp("tp") / "run", figures=False)
    return plan, read_plan_csv(out / "plan.csv")


def _world(cols, p_bar):
    """Points (N, 3) in O' to the world by the pose columns (eq. 3)."""
    c, s = np.cos(cols["yaw"]), np.sin(cols["yaw"])
    return np.column_stack([cols["x"] + c * p_bar[:, 0] - s * p_bar[:, 1],
                            cols["y"] + s * p_bar[:, 0] + c * p_bar[:, 1], p_bar[:, 2]])


def _check_vehicle(cols, limits: dict, holonomic: bool):
    """The drive recomputed from x, y, yaw: at rest at both ends, within its speed,
    acceleration, braking and jerk along its heading, and a differential drive's velocity
    along its heading (central differences, the plan's step)."""
    t = cols["t"]
    dt = t[1] - t[0]
    xy = np.column_stack([cols["x"], cols["y"]])
    v = np.gradient(xy, dt, axis=0)
    a = np.gradient(v, dt, axis=0)
    heading = np.column_stack([np.cos(cols["yaw"]), np.sin(cols["yaw"])])
    along_v = np.einsum("ij,ij->i", v, heading)
    along_a = np.einsum("ij,ij->i", a, heading)
    jerk = np.gradient(along_a, dt)
    slack = 1.0 + 1e-3
    assert np.abs(along_v).max() <= limits["max_speed"] * slack
    assert along_a.max() <= limits["max_accel"] * slack
    assert -along_a.min() <= limits.get("max_decel", limits["max_accel"]) * slack
    assert np.abs(jerk[2:-2]).max() <= limits["max_jerk"] * slack
    assert np.hypot(*v[0]) < 1e-6 and np.hypot(*v[-1]) < 1e-6  # [m/s]: at rest
    if not holonomic:
        across = -heading[:, 1] * v[:, 0] + heading[:, 0] * v[:, 1]
        assert np.abs(across).max() < 1e-3  # [m/s]


def test_tray_carry_meets_its_world_task_recomputed_from_plan_csv(tray_carry):
    """The endpoint recomputed from plan.csv (the vehicle's pose and the arm's forward
    kinematics, tests/reference.py) is on the world task within its tolerance at every
    sample, and equals the ee_world columns."""
    plan, cols = tray_carry
    sc = _toml("tray-carry")
    q = np.column_stack([cols[f"q_{j['name']}"] for j in sc["arm"]["joints"]])
    _, p_bar = particles_vehicle(sc, q)
    ee = _world(cols, p_bar[:, -1])
    task = np.column_stack([cols["task_x"], cols["task_y"], cols["task_z"]])
    assert np.linalg.norm(ee - task, axis=1).max() <= sc["task"]["tolerance"]
    np.testing.assert_allclose(ee, np.column_stack([cols["ee_world_x"], cols["ee_world_y"],
                                                    cols["ee_world_z"]]), atol=1e-9)


def test_tray_carry_task_is_the_path_through_its_waypoints_at_rest_at_both_ends(tray_carry):
    plan, cols = tray_carry
    sc = _toml("tray-carry")
    first, last = np.array(sc["task"]["waypoints"][0]), np.array(sc["task"]["waypoints"][-1])
    task = np.column_stack([cols["task_x"], cols["task_y"], cols["task_z"]])
    np.testing.assert_allclose(task[0], first, atol=1e-9)
    np.testing.assert_allclose(task[-1], last, atol=1e-6)
    speed = np.linalg.norm(np.gradient(task, cols["t"], axis=0), axis=1)
    assert speed.max() <= sc["task"]["max_speed"] * (1 + 1e-3)


def test_tray_carry_drive_keeps_the_vehicle_limits(tray_carry):
    _, cols = tray_carry
    limits = _toml("tray-carry")["motion"]
    _check_vehicle(cols, limits, limits["holonomic"])


def test_tray_carry_zmp_recomputed_from_plan_csv_within_1_mm(tray_carry):
    plan, cols = tray_carry
    _, zmp = zmp_from_columns(BUILTIN.joinpath("tray-carry.toml").read_text(), cols)
    got = np.column_stack([cols["zmp_x"], cols["zmp_y"]])
    assert np.abs(zmp - got)[2:-2].max() < 1e-3


def test_tray_carry_is_feasible_where_its_rigid_carry_leaves_the_valid_region(tray_carry):
    """The rigid carry (arm frozen, the vehicle alone carrying the tray) leaves the valid
    region; the derived plan does not, and is strictly more stable."""
    plan, cols = tray_carry
    s = plan.summary()
    assert s["feasible_rigid"] is False and s["feasible"] is True
    assert s["min_degree"] > s["min_degree_rigid"] + 0.05
    assert s["min_degree_rigid"] == pytest.approx(cols["degree_free"].min(), abs=1e-12)
    assert not plan.regions.valid.contains(np.column_stack([cols["zmp_free_x"],
                                                            cols["zmp_free_y"]])).all()


def test_tiago_push_recomputed_with_pinocchio_from_plan_csv(tiago_push):
    """TIAGo pushing its cart: the tool in the world (pinocchio's placements and the pose),
    within tolerance of the world task; the ZMP of pinocchio's centroidal dynamics with the
    cart's force from f_* within 1 mm of the plan's; the drive within TIAGo's limits."""
    from rigid_reference import zmp_from_columns as rigid_zmp

    from ballast.model.packages import resolve_uri

    plan, cols = tiago_push
    sc = _toml("tiago-push")
    zmp, ee_bar = rigid_zmp(sc, resolve_uri(sc["robot"]["urdf"]), cols)
    ee = _world(cols, ee_bar)
    task = np.column_stack([cols["task_x"], cols["task_y"], cols["task_z"]])
    assert np.linalg.norm(ee - task, axis=1).max() <= sc["task"]["tolerance"]
    got = np.column_stack([cols["zmp_x"], cols["zmp_y"]])
    assert np.abs(zmp - got)[3:-3].max() < 1e-3
    assert np.abs(cols["f_x"]).max() > 10.0  # the cart's force is there
    _check_vehicle(cols, sc["motion"], sc["motion"]["holonomic"])


def test_tiago_push_force_is_the_carts_inertia_and_rolling_resistance(tiago_push):
    """f = −(m a + c_r m g t̂) of a 30 kg cart moving with the hand, recomputed from the world
    task's own samples by finite differences (where the cart rolls at a steady 1 cm/s or
    more, so the resistance's fade-in is over)."""
    plan, cols = tiago_push
    t = cols["t"]
    task = np.column_stack([cols["task_x"], cols["task_y"]])
    v = np.gradient(task, t, axis=0)
    a = np.gradient(v, t, axis=0)
    speed = np.hypot(v[:, 0], v[:, 1])
    rolling = speed > 0.1
    expected = -(30.0 * a + 0.02 * 30.0 * 9.80665 * v / np.maximum(speed, 1e-9)[:, None])
    got = np.column_stack([cols["f_x"], cols["f_y"]])
    assert np.abs(got - expected)[rolling].max() < 0.3  # [N], of a 6 N resistance
    assert np.abs(cols["f_z"]).max() == 0.0


def test_tiago_push_is_more_stable_than_its_rigid_carry(tiago_push):
    plan, _ = tiago_push
    s = plan.summary()
    assert s["feasible"] and not s["feasible_rigid"]
    assert s["min_degree"] > s["min_degree_rigid"]


def _carry_variant(tmp_path, **changes) -> dict:
    data = _toml("tray-carry")
    for key, value in changes.items():
        section, field = key.split(".")
        data.setdefault(section, {})[field] = value
    return data


def test_a_world_trajectory_file_plans_and_meets_its_task(tmp_path):
    """A trajectory task (t, x, y, z in O-XYZ, at rest at both ends) written here: a straight
    carry with a quintic timing; the plan meets it within tolerance, keeps the vehicle's
    limits, is feasible and as stable as its rigid carry (a feasible plan stands: within
    1e-3 of the rigid carry's minimum degree, or above it)."""
    s = np.linspace(0.0, 1.0, 201)
    duration = 3.0
    shape = s**3 * (10 - 15 * s + 6 * s**2)
    x = 0.5614 + 2.0 * shape
    rows = np.column_stack([duration * s, x, 0.1 * shape, np.full_like(s, 0.9899)])
    np.savetxt(tmp_path / "carry.csv", rows, delimiter=",", header="t,x,y,z", comments="")
    data = _toml("tray-carry")
    data["task"] = {"frame": "world", "kind": "trajectory", "file": "carry.csv",
                    "tolerance": 0.001}
    (tmp_path / "s.toml").write_text(dumps(data))
    sc = ballast.load_scenario(tmp_path / "s.toml")
    plan = ballast.plan(sc)
    cols = plan.columns()
    task = np.column_stack([cols["task_x"], cols["task_y"], cols["task_z"]])
    assert np.linalg.norm(plan.endpoint_world - task, axis=1).max() <= 0.001
    np.testing.assert_allclose(task[0], rows[0, 1:], atol=1e-9)
    _check_vehicle(cols, data["motion"], data["motion"]["holonomic"])
    assert plan.feasible
    assert plan.degree.min() >= plan.degree_free.min() - 1e-3


def test_a_task_the_robot_cannot_reach_exits_3_with_task_error_spans(tmp_path, capsys):
    """The tray 2.5 m above the floor: no posture reaches it, even with the vehicle's help;
    a plan with task_error spans and exit 3, not a crash."""
    data = _toml("tray-carry")
    data["task"]["waypoints"] = [[w[0], w[1], 2.5] for w in data["task"]["waypoints"]]
    (tmp_path / "s.toml").write_text(dumps(data))
    code = main(["plan", str(tmp_path / "s.toml"), "--out", str(tmp_path / "out"),
                 "--no-figures"])
    assert code == 3
    import json

    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert "task_error" in {s["reason"] for s in summary["spans"]}
    assert summary["min_degree_rigid"] is None and summary["feasible_rigid"] is False


@pytest.mark.parametrize("change, key", [
    ({"motion": {"kind": "s-curve", "start": [0.0, 0.0], "goal": [3.0, 0.0], "max_speed": 1.0,
                 "max_accel": 1.0, "max_jerk": 10.0}}, "motion.kind"),
    ({"task": {"kind": "hold"}}, "motion.kind"),
    ({"task": {"frame": "world", "kind": "path", "waypoints": [[0.5, 0.0, 1.0]],
               "max_speed": 1.0, "max_accel": 1.0, "max_jerk": 10.0}}, "task.waypoints"),
    ({"task": {"frame": "world", "kind": "hold"}}, "task.kind"),
    ({"task": {"frame": "world", "kind": "path", "waypoints": [[0.5, 0.0, 1.0], [2, 0, 1]],
               "max_speed": 1.0, "max_accel": 1.0}}, "task.max_jerk"),
    ({"task": {"frame": "moon", "kind": "trajectory", "file": "x.csv"}}, "task.frame"),
])
def test_bad_level3_input_is_one_line_naming_the_key(tmp_path, capsys, change, key):
    data = _toml("tray-carry")
    data.update(change)
    (tmp_path / "s.toml").write_text(dumps(data))
    code = main(["plan", str(tmp_path / "s.toml"), "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err.strip()
    assert code == 2 and key in err and "\n" not in err, err
    assert not (tmp_path / "out").exists()


def test_a_world_trajectory_not_at_rest_is_bad_input(tmp_path, capsys):
    t = np.linspace(0.0, 2.0, 21)
    rows = np.column_stack([t, 0.5 + 0.5 * t, 0 * t, 0 * t + 0.99])  # moving at both ends
    np.savetxt(tmp_path / "carry.csv", rows, delimiter=",", header="t,x,y,z", comments="")
    data = _toml("tray-carry")
    data["task"] = {"frame": "world", "kind": "trajectory", "file": "carry.csv"}
    (tmp_path / "s.toml").write_text(dumps(data))
    code = main(["plan", str(tmp_path / "s.toml"), "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err.strip()
    assert code == 2 and "task.file" in err and "rest" in err and "\n" not in err


def test_the_look_ahead_heading_turns_a_differential_drive_onto_its_endpoint(tray_carry):
    """A differential drive with its tray ahead: after the bend the vehicle heads where the
    tray goes (+Y), and it never moves sideways (the look-ahead point's kinematics)."""
    plan, cols = tray_carry
    assert math.degrees(cols["yaw"][-1]) == pytest.approx(90.0, abs=2.0)


def test_a_three_joint_arm_lifting_its_load_with_a_force_in_o_prime(tmp_path):
    """Another robot, written here: a yaw–pitch–pitch particle arm (exactly as many joints as
    a position task takes, so only the vehicle balances), a holonomic base, a path that lifts
    the load by 0.1 m (no rigid carry), and a force fixed in O' (a hose dragged behind).
    The plan meets the world task within tolerance, its ZMP recomputed from plan.csv with
    the force's f_* within 1 mm, its drive within the limits; no rigid carry exists."""
    data = _toml("tray-carry")
    data["arm"]["joints"] = [j for j in data["arm"]["joints"] if j["name"] != "wrist"]
    data["arm"]["joints"][-1]["initial"] = 60.0
    data["payload"]["mass"] = 10.0
    sc0 = ballast.scenario_from_dict({k: v for k, v in data.items() if k not in ("task", "motion")}
                                     | {"motion": _toml("tray")["motion"]}, "x.toml")
    e0 = ballast.build_model(sc0).frozen().endpoint[0]
    data["task"] = {"frame": "world", "kind": "path", "corner_radius": 0.5,
                    "waypoints": [[e0[0], e0[1], e0[2]], [2.0, e0[1], e0[2] + 0.1]],
                    "max_speed": 0.8, "max_accel": 1.5, "max_jerk": 10.0, "tolerance": 0.001}
    data["motion"]["holonomic"] = True
    data["force"] = {"frame": "vehicle", "value": [-20.0, 5.0, -10.0], "moment": [0.0, 1.0, 0.0]}
    (tmp_path / "s.toml").write_text(dumps(data))
    plan = ballast.plan(ballast.load_scenario(tmp_path / "s.toml"))
    write_plan(plan, tmp_path / "run", figures=False)
    cols = read_plan_csv(tmp_path / "run" / "plan.csv")
    q = np.column_stack([cols[f"q_{j['name']}"] for j in data["arm"]["joints"]])
    _, p_bar = particles_vehicle(data, q)
    task = np.column_stack([cols["task_x"], cols["task_y"], cols["task_z"]])
    assert np.linalg.norm(_world(cols, p_bar[:, -1]) - task, axis=1).max() <= 0.001
    _, zmp = zmp_from_columns((tmp_path / "s.toml").read_text(), cols)
    assert np.abs(zmp - np.column_stack([cols["zmp_x"], cols["zmp_y"]]))[2:-2].max() < 1e-3
    # the force turns with the vehicle: in the world it is R(yaw) f
    c, s = np.cos(cols["yaw"]), np.sin(cols["yaw"])
    np.testing.assert_allclose(cols["f_x"], -20.0 * c - 5.0 * s, atol=1e-9)
    _check_vehicle(cols, data["motion"], holonomic=True)
    summary = plan.summary()
    assert summary["min_degree_rigid"] is None and summary["feasible_rigid"] is False


def test_vehicle_limit_spans_lie_where_and_only_where_the_drive_breaks_a_limit(tmp_path):
    """tray-carry with the vehicle's lateral limit below the tray's own corner speed allows:
    no reach offset can avoid it, so the plan has vehicle_limit spans, and they cover exactly
    the samples where the lateral acceleration recomputed from plan.csv exceeds the limit."""
    data = _toml("tray-carry")
    data["motion"]["max_lateral_accel"] = 0.2  # [m/s²]; the tray's corners take 1.0
    (tmp_path / "s.toml").write_text(dumps(data))
    plan = ballast.plan(ballast.load_scenario(tmp_path / "s.toml"))
    cols = plan.columns()
    dt = cols["t"][1] - cols["t"][0]
    a = np.gradient(np.gradient(np.column_stack([cols["x"], cols["y"]]), dt, axis=0), dt,
                    axis=0)
    lateral = np.abs(-np.sin(cols["yaw"]) * a[:, 0] + np.cos(cols["yaw"]) * a[:, 1])
    over = lateral > 0.2 * (1 + 1e-6)
    assert over.any()
    spans = [s for s in plan.spans if s.reason == "vehicle_limit" and "lateral" in s.detail]
    marked = np.zeros(len(over), dtype=bool)
    for s in spans:
        marked |= (cols["t"] >= s.t_start - 1e-9) & (cols["t"] <= s.t_end + 1e-9)
    np.testing.assert_array_equal(marked, over)
    assert not plan.feasible
