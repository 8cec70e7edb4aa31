"""Physical limits (SPEC §14): wheel loads, friction, joint efforts by inverse dynamics, limit
spans, the Force-Angle measure, the wheel-load region, bad input."""

from __future__ import annotations

import math
import tomllib
from importlib import resources

import numpy as np
import pytest
from reference import particles_vehicle
from toml_writer import dumps

import ballast
from ballast.cli import main
from ballast.model import build_model
from ballast.model.dynamics import joint_efforts
from ballast.output.io import read_plan_csv, write_plan
from ballast.stability import force_angle, load_halfplanes, wheel_loads
from ballast.stability.build import build_regions

G = 9.80665
BUILTIN = resources.files("ballast.scenario").joinpath("builtin")


def _toml(name: str) -> dict:
    return tomllib.loads(BUILTIN.joinpath(f"{name}.toml").read_text())


def _write(tmp_path, data: dict):
    path = tmp_path / "s.toml"
    path.write_text(dumps(data))
    return path


# -- wheel loads --------------------------------------------------------------------------
def test_three_contacts_carry_the_exact_statics():
    """Three contacts: the loads are the one solution of Σλ = N, Σλ c = N p."""
    rng = np.random.default_rng(3)
    c = rng.uniform(-0.4, 0.4, (3, 2))
    p = c.mean(axis=0) + rng.uniform(-0.05, 0.05, (20, 2))
    n = rng.uniform(500, 1500, 20)
    got = wheel_loads(c, p, n)
    for k in range(20):
        a = np.vstack([np.ones(3), c.T])
        np.testing.assert_allclose(got[k], np.linalg.solve(a, n[k] * np.array([1, *p[k]])),
                                   rtol=1e-12)


@pytest.mark.parametrize("k", [4, 6])
def test_more_contacts_carry_the_least_squares_loads(k):
    """Four or more: the minimum-norm loads with the same sum and centre of pressure (a
    least-squares solve of the underdetermined statics)."""
    rng = np.random.default_rng(k)
    angles = np.sort(rng.uniform(0, 2 * np.pi, k))
    c = 0.3 * np.column_stack([np.cos(angles), np.sin(angles)])
    p = rng.uniform(-0.05, 0.05, (10, 2))
    n = rng.uniform(500, 1500, 10)
    got = wheel_loads(c, p, n)
    a = np.vstack([np.ones(k), c.T])
    for i in range(10):
        np.testing.assert_allclose(got[i], np.linalg.lstsq(a, n[i] * np.array([1, *p[i]]),
                                                           rcond=None)[0], rtol=1e-10)


def test_the_wheel_load_region_is_bounded_by_the_binding_contacts():
    """bend's valid region with min_wheel_load = 150 N: at every vertex each contact keeps at
    least 150 N under the robot's weight, and at each vertex the cut made (not one of the
    valid region's own), one contact carries exactly 150 N."""
    data = _toml("bend")
    data["stability"]["min_wheel_load"] = 150.0
    sc = ballast.scenario_from_dict(data, "bend.toml")
    robot = build_model(sc)
    valid = build_regions(sc, robot).valid
    weight = robot.total_mass * G
    loads = wheel_loads(robot.support, valid.vertices, np.full(len(valid.vertices), weight))
    assert loads.min() >= 150.0 - 1e-6
    plain = ballast.scenario_from_dict(_toml("bend"), "bend.toml")
    old = build_regions(plain, robot).valid
    new_vertices = [v for v in valid.vertices
                    if np.linalg.norm(old.vertices - v, axis=1).min() > 1e-9]
    assert new_vertices  # the cut made some
    for v in new_vertices:
        assert wheel_loads(robot.support, v[None], np.array([weight])).min() == \
            pytest.approx(150.0, abs=1e-6)
    normals, offsets = load_halfplanes(robot.support, weight, 150.0)
    assert np.all(valid.vertices @ normals.T <= offsets + 1e-9)


# -- friction and loads recomputed from plan.csv -----------------------------------------
def test_required_friction_and_loads_recomputed_from_plan_csv(tmp_path):
    """paper: the ground reaction recomputed from plan.csv (tests/reference.py's particles,
    central second differences), its loads by a least-squares solve at the plan's ZMP, and
    μ_req = |F_xy| / N_driven: within 1e-3 of the columns."""
    plan = ballast.plan(ballast.load_scenario("paper"))
    write_plan(plan, tmp_path / "run", figures=False)
    cols = read_plan_csv(tmp_path / "run" / "plan.csv")
    sc = _toml("paper")
    q = np.column_stack([cols[f"q_{j['name']}"] for j in sc["arm"]["joints"]])
    masses, p_bar = particles_vehicle(sc, q)
    c, s = np.cos(cols["yaw"]), np.sin(cols["yaw"])
    p = np.stack([cols["x"][:, None] + c[:, None] * p_bar[..., 0] - s[:, None] * p_bar[..., 1],
                  cols["y"][:, None] + s[:, None] * p_bar[..., 0] + c[:, None] * p_bar[..., 1],
                  p_bar[..., 2]], axis=-1)
    dt = cols["t"][1] - cols["t"][0]
    acc = np.zeros_like(p)
    acc[1:-1] = (p[2:] - 2 * p[1:-1] + p[:-2]) / dt**2
    f = np.einsum("b,nbk->nk", masses, acc)
    f[:, 2] += masses.sum() * G
    support = np.array(sc["vehicle"]["support"])
    a = np.vstack([np.ones(4), support.T])
    zmp = np.column_stack([cols["zmp_x"], cols["zmp_y"]])
    loads = np.array([np.linalg.lstsq(a, f[i, 2] * np.array([1, *zmp[i]]), rcond=None)[0]
                      for i in range(0, len(zmp), 50)])
    got = np.column_stack([cols[f"load_{i}"] for i in range(4)])[::50]
    np.testing.assert_allclose(loads[1:-1], got[1:-1], atol=1e-3 * masses.sum() * G)
    mu = np.hypot(f[:, 0], f[:, 1]) / f[:, 2]  # all four contacts driven: N_driven = N
    assert np.abs(mu - cols["required_friction"])[2:-2].max() < 1e-3
    assert plan.summary()["max_required_friction"] == pytest.approx(
        cols["required_friction"].max(), rel=1e-12)


def test_a_friction_below_the_need_makes_slip_spans_exactly_where(tmp_path):
    data = _toml("paper")
    data["stability"]["friction"] = 0.15
    plan = ballast.plan(ballast.scenario_from_dict(data, "p.toml"))
    need = plan.columns()["required_friction"]
    slip = [s for s in plan.spans if s.reason == "slip"]
    marked = np.zeros(len(need), dtype=bool)
    for s in slip:
        marked |= (plan.t >= s.t_start - 1e-12) & (plan.t <= s.t_end + 1e-12)
    np.testing.assert_array_equal(marked, need > 0.15)
    assert marked.any() and not plan.feasible


def test_only_the_driven_contacts_transmit_traction():
    """Driving on the rear wheels only: the same horizontal force over their share of the
    normal load."""
    data = _toml("paper")
    data["vehicle"]["driven"] = [1, 2]  # the support's (−0.3, ±0.2)
    rear = ballast.plan(ballast.scenario_from_dict(data, "p.toml"))
    m = rear.measures
    expected = np.hypot(m.ground[:, 0], m.ground[:, 1]) / m.loads[:, [1, 2]].sum(axis=1)
    np.testing.assert_allclose(m.required_friction, expected, rtol=1e-12)


def test_without_limits_the_measures_wait_until_read_and_equal_the_checked_ones():
    """emergency-stop has no friction and no joint limit: nothing checks its measures, so
    the plan computes them when first read. They equal those of the same plan with a
    friction of 100 (checked, so computed at once), and the wheels carry the ground
    reaction's vertical part."""
    data = _toml("emergency-stop")
    lazy = ballast.plan(ballast.scenario_from_dict(data, "e.toml"))
    data["stability"]["friction"] = 100.0
    eager = ballast.plan(ballast.scenario_from_dict(data, "e.toml"))
    assert type(lazy.measures).__name__ == "DeferredMeasures"
    assert type(eager.measures).__name__ == "Measures"
    for key in ("loads", "required_friction", "qd", "effort", "ground"):
        np.testing.assert_allclose(getattr(lazy.measures, key), getattr(eager.measures, key),
                                   rtol=0, atol=1e-12)
    np.testing.assert_allclose(lazy.measures.loads.sum(axis=1), lazy.measures.ground[:, 2],
                               rtol=1e-12)
    assert lazy.feasible == eager.feasible and lazy.spans == eager.spans


# -- joint efforts -------------------------------------------------------------------------
def test_paper_arm_efforts_equal_the_hand_derivation():
    """The paper's arm held at q₂ on a vehicle accelerating at a along X (yaw 0): joint 2
    carries its link's 50 kg and the 60 kg payload at L = 0.4 m, τ₂ = m L (a cos q₂ −
    g sin q₂); joint 1, about the vertical, nothing."""
    robot = build_model(ballast.load_scenario("paper"))
    q2, a, n = 0.7, 1.3, 5
    q = np.tile([0.0, q2], (n, 1))
    zero = np.zeros((n, 2))
    tau = joint_efforts(robot, q, zero, zero, np.zeros(n), np.zeros(n),
                        np.tile([a, 0.0], (n, 1)), np.zeros(n))
    np.testing.assert_allclose(tau[:, 1], 110.0 * 0.4 * (a * math.cos(q2) - G * math.sin(q2)),
                               rtol=1e-12)
    np.testing.assert_allclose(tau[:, 0], 0.0, atol=1e-9)


def _free_flyer_state(cols, k, names, model_pin, posture, pin):
    """pinocchio's (q, v, a) at sample k from plan.csv, the planner's stencils: np.gradient
    for rates, central second differences for accelerations (base pose and joints)."""
    t = cols["t"]
    dt = t[1] - t[0]

    def rate(x):
        return np.gradient(x, dt)

    def accel(x):
        return (x[k + 1] - 2 * x[k] + x[k - 1]) / dt**2

    yaw = cols["yaw"]
    rot = pin.utils.rpyToMatrix(0.0, 0.0, yaw[k])
    q = pin.neutral(model_pin)
    v, a = np.zeros(model_pin.nv), np.zeros(model_pin.nv)
    for name, value in posture.items():
        q[model_pin.joints[model_pin.getJointId(name)].idx_q] = value
    for name in names:
        j = model_pin.joints[model_pin.getJointId(name)]
        col = cols[f"q_{name}"]
        q[j.idx_q], v[j.idx_v], a[j.idx_v] = col[k], rate(col)[k], accel(col)
    q[:3] = [cols["x"][k], cols["y"][k], 0.0]
    q[3:7] = pin.Quaternion(rot).coeffs()
    lin = np.array([rate(cols["x"])[k], rate(cols["y"])[k], 0.0])
    omega = np.array([0.0, 0.0, rate(yaw)[k]])
    v[:3], v[3:6] = rot.T @ lin, omega
    a[:3] = rot.T @ np.array([accel(cols["x"]), accel(cols["y"]), 0.0]) - np.cross(omega, v[:3])
    a[3:6] = [0.0, 0.0, accel(yaw)]
    return q, v, a


def test_paper_efforts_equal_pinocchio_rnea_from_plan_csv(tmp_path):
    """paper's plan.csv: pinocchio's RNEA on a free-flyer model of the same robot (paper.urdf,
    the payload appended), the vehicle's pose as the base, gives effort_* to 1e-6 N m."""
    pin = pytest.importorskip("pinocchio", reason="needs the 'urdf' extra")
    plan = ballast.plan(ballast.load_scenario("emergency-stop"))
    write_plan(plan, tmp_path / "run", figures=False)
    cols = read_plan_csv(tmp_path / "run" / "plan.csv")
    ff = pin.buildModelFromUrdf(str(BUILTIN.joinpath("paper.urdf")), pin.JointModelFreeFlyer())
    tool = ff.getFrameId("tool")
    fr = ff.frames[tool]
    ff.appendBodyToJoint(fr.parentJoint, pin.Inertia(60.0, fr.placement.translation,
                                                     np.zeros((3, 3))), pin.SE3.Identity())
    ff.gravity.linear = np.array([0.0, 0.0, -G])
    data = ff.createData()
    for k in range(5, len(cols["t"]) - 5, 97):
        state = _free_flyer_state(cols, k, ("yaw", "pitch"), ff, {}, pin)
        tau = pin.rnea(ff, data, *state)
        for name in ("yaw", "pitch"):
            j = ff.joints[ff.getJointId(name)]
            assert cols[f"effort_{name}"][k] == pytest.approx(tau[j.idx_v], abs=1e-6)


def _tiago_planned(pin, name: str, tmp_path, payload: bool):
    """A TIAGo built-in planned and read back from plan.csv, with pinocchio's free-flyer
    model of it (:func:`_tiago_free_flyer`): plan, columns, TOML, model, data, posture."""
    plan = ballast.plan(ballast.load_scenario(name))
    write_plan(plan, tmp_path / "run", figures=False)
    cols = read_plan_csv(tmp_path / "run" / "plan.csv")
    data_t = _toml(name)
    return (plan, cols, data_t, *_tiago_free_flyer(pin, data_t, payload=payload))


def _tiago_free_flyer(pin, scenario: dict, payload: bool):
    """pinocchio's free-flyer model of a TIAGo scenario's URDF (its payload appended), its
    data, the posture (SI) and the ballast and held joints' names to compare."""
    from ballast.model.packages import resolve_uri

    ff = pin.buildModelFromUrdf(str(resolve_uri(scenario["robot"]["urdf"])),
                                pin.JointModelFreeFlyer())
    if payload:
        load = scenario["robot"]["payload"]
        frame = ff.frames[ff.getFrameId(load["link"])]
        ff.appendBodyToJoint(frame.parentJoint, pin.Inertia(load["mass"],
                                                            frame.placement.translation,
                                                            np.zeros((3, 3))), pin.SE3.Identity())
    ff.gravity.linear = np.array([0.0, 0.0, -G])
    posture = {k: (v if k.startswith("torso") else math.radians(v))
               for k, v in scenario["robot"]["posture"].items()}
    return ff, ff.createData(), posture


def test_tiago_efforts_equal_pinocchio_rnea_from_plan_csv(tmp_path):
    """tiago-estop (rigid bodies, a prismatic torso): pinocchio's RNEA on the whole URDF on a
    free-flyer base, every other joint at its posture, from plan.csv: effort_* to 1e-6 N m, for
    the ballast joints and for those held at their posture (arm_3, the wrist, the head, the
    wheels)."""
    pin = pytest.importorskip("pinocchio", reason="needs the 'urdf' extra")
    plan, cols, data_t, ff, data, posture = _tiago_planned(pin, "tiago-estop", tmp_path,
                                                           payload=True)
    names = data_t["robot"]["ballast_joints"]
    held = [h.name for h in plan.model.held]
    assert "arm_3_joint" in held and "head_2_joint" in held  # the joints held at posture
    for k in range(5, len(cols["t"]) - 5, 211):
        tau = pin.rnea(ff, data, *_free_flyer_state(cols, k, names, ff, posture, pin))
        for name in names + held:
            j = ff.joints[ff.getJointId(name)]
            assert cols[f"effort_{name}"][k] == pytest.approx(tau[j.idx_v], abs=1e-6), name


@pytest.mark.parametrize("kind, key, column", [
    ("speed", "max_speed", "qd"), ("accel", "max_accel", None), ("effort", "max_effort", "effort")])
def test_a_joint_past_its_limit_has_a_span_exactly_there(kind, key, column):
    """The paper's pitch joint with a limit 70 % of its peak: a joint_<kind> span naming it
    covers exactly the samples over the limit (rates and accelerations recomputed from the
    joint angles by central differences; efforts from their column, checked against
    pinocchio above)."""
    base = ballast.plan(ballast.load_scenario("paper"))
    j = base.joint_names.index("pitch")
    q = base.q[:, j]
    dt = base.dt
    values = {"speed": np.gradient(q, dt),
              "accel": np.concatenate([[2 * q[0] - 5 * q[1] + 4 * q[2] - q[3]],
                                       q[2:] - 2 * q[1:-1] + q[:-2],
                                       [2 * q[-1] - 5 * q[-2] + 4 * q[-3] - q[-4]]]) / dt**2,
              "effort": base.measures.effort[:, j]}[kind]
    peak = np.abs(values).max()
    limit = 0.7 * peak
    data = _toml("paper")
    data["arm"]["joints"][1][key] = math.degrees(limit) if kind != "effort" else limit
    plan = ballast.plan(ballast.scenario_from_dict(data, "p.toml"))
    spans = [s for s in plan.spans if s.reason == f"joint_{kind}"]
    assert spans and all(s.detail.startswith("pitch") for s in spans)
    marked = np.zeros(len(q), dtype=bool)
    for s in spans:
        marked |= (plan.t >= s.t_start - 1e-12) & (plan.t <= s.t_end + 1e-12)
    np.testing.assert_array_equal(marked, np.abs(values) > limit * (1 + 1e-12))
    ratio = plan.summary()["joints"]["pitch"][f"{kind}_ratio"]
    assert ratio == pytest.approx(1 / 0.7, rel=1e-9)


# -- the Force-Angle measure ----------------------------------------------------------------
def test_force_angle_of_a_box_on_four_wheels_static_and_braking():
    """A 100 kg box, centre of mass 0.5 m up, wheels at ±0.3, ±0.2 m. At rest the nearest
    tip-over axes are the sides (0.2 m): θ = atan(0.2 / 0.5), |d| = |l| sin θ, β = θ |d| m g.
    Braking at 3 m/s² the front axis binds: f = (3 m, 0, −m g), θ = the angle from l = (0.3,
    0, −0.5) to f, β = θ |d| |f|."""
    m, h = 100.0, 0.5
    poly = np.array([[0.3, -0.2], [0.3, 0.2], [-0.3, 0.2], [-0.3, -0.2]])
    com = np.array([[0.0, 0.0, h]])
    static = force_angle(poly, com, np.array([[0.0, 0.0, -m * G]]), np.zeros((1, 3)))
    th = math.atan2(0.2, h)
    assert static[0] == pytest.approx(th * math.hypot(0.2, h) * math.sin(th) * m * G, rel=1e-12)
    f = np.array([3.0 * m, 0.0, -m * G])
    lever = np.array([0.3, 0.0, -h])
    th2 = math.acos(lever @ f / np.linalg.norm(lever) / np.linalg.norm(f))
    d = -lever + (lever @ f) / (f @ f) * f
    braking = force_angle(poly, com, f[None], np.zeros((1, 3)))
    assert braking[0] == pytest.approx(th2 * np.linalg.norm(d) * np.linalg.norm(f), rel=1e-12)
    tipping = force_angle(poly, com, np.array([[m * G * 0.3 / h * 1.01, 0, -m * G]]),
                          np.zeros((1, 3)))
    assert tipping[0] < 0.0  # past the static tipping acceleration g x / h


def test_force_angle_and_degree_agree_on_the_least_stable_moment_of_emergency_stop():
    plan = ballast.plan(ballast.load_scenario("emergency-stop"))
    fa = plan.measures_free.force_angle
    assert abs(int(np.argmin(fa)) - int(np.argmin(plan.degree_free))) * plan.dt < 0.05


# -- bad input -----------------------------------------------------------------------------
@pytest.mark.parametrize("section, key, value, where", [
    ("stability", "friction", 0.0, "stability.friction"),
    ("stability", "friction", -0.5, "stability.friction"),
    ("stability", "min_wheel_load", -1.0, "stability.min_wheel_load"),
    ("stability", "min_wheel_load", 600.0, "stability.min_wheel_load"),
    ("vehicle", "driven", [0, 7], "vehicle.driven"),
    ("vehicle", "driven", [1, 1], "vehicle.driven"),
    ("vehicle", "driven", [], "vehicle.driven"),
])
def test_bad_limit_keys_are_one_line_naming_the_key(tmp_path, capsys, section, key, value,
                                                    where):
    data = _toml("paper")
    data[section][key] = value
    code = main(["plan", str(_write(tmp_path, data)), "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err.strip()
    assert code == 2 and where in err and "\n" not in err, err
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("limits, where", [
    ({"velocity": {"head_1_joint": 10.0}}, "robot.limits.velocity.head_1_joint"),
    ({"effort": {"arm_2_joint": -3.0}}, "robot.limits.effort.arm_2_joint"),
    ({"accel": {"arm_2_joint": 0.0}}, "robot.limits.accel.arm_2_joint"),
])
def test_bad_limit_tables_are_one_line_naming_the_key(tmp_path, capsys, limits, where):
    pytest.importorskip("pinocchio", reason="needs the 'urdf' extra")
    data = _toml("tiago-estop")
    data["robot"]["urdf"] = str(__import__("ballast.model.packages", fromlist=["x"]).resolve_uri(
        data["robot"]["urdf"]))
    data["robot"]["limits"] = limits
    code = main(["plan", str(_write(tmp_path, data)), "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err.strip()
    assert code == 2 and where.split(".")[-1] in err and "limits" in err and "\n" not in err, err


def test_tiago_push_efforts_with_the_carts_force_equal_pinocchio_rnea(tmp_path):
    """tiago-push (level 3, the cart's force on the tool): pinocchio's RNEA with the same
    external force at arm_tool_link (f_* from plan.csv), every ballast and held joint, to
    1e-6 N m."""
    pin = pytest.importorskip("pinocchio", reason="needs the 'urdf' extra")
    plan, cols, data_t, ff, data, posture = _tiago_planned(pin, "tiago-push", tmp_path,
                                                           payload=False)
    names = data_t["robot"]["ballast_joints"]
    held = [h.name for h in plan.model.held]
    tool = ff.getFrameId("arm_tool_link")
    for k in range(5, len(cols["t"]) - 5, 397):
        state = _free_flyer_state(cols, k, names, ff, posture, pin)
        pin.framesForwardKinematics(ff, data, state[0])
        f = np.array([cols["f_x"][k], cols["f_y"][k], cols["f_z"][k]])
        p_e = data.oMf[tool].translation
        fext = [pin.Force.Zero() for _ in range(ff.njoints)]
        joint = ff.frames[tool].parentJoint
        fext[joint] = data.oMi[joint].actInv(pin.Force(f, np.cross(p_e, f)))
        tau = pin.rnea(ff, data, *state, fext)
        for name in names + held:
            j = ff.joints[ff.getJointId(name)]
            assert cols[f"effort_{name}"][k] == pytest.approx(tau[j.idx_v], abs=1e-6), name


def test_a_vehicle_backing_up_speeds_up_against_max_accel_and_brakes_against_max_decel():
    """A differential drive facing +x backs up at 1 m/s² from rest, then brakes at 2 m/s² to
    rest: along its path it speeds up at 1 and brakes at 2, whichever way it faces; a
    holonomic base's path is its velocity's, also against its heading."""
    from ballast.motion import motion_from_pose, path_frame
    from ballast.stability.limits import _acceleration, _braking

    dt = 0.001
    t = np.arange(0.0, 3.0 + dt / 2, dt)
    x = np.where(t < 2.0, -0.5 * t**2, -2.0 - 2.0 * (t - 2.0) + (t - 2.0) ** 2)  # v: 0→-2→0
    motion = motion_from_pose(t, np.column_stack([x, np.zeros_like(t)]), np.zeros_like(t),
                              0.0, 3.0)
    inner = slice(5, -5)
    for holonomic in (False, True):
        frame = path_frame(motion, holonomic)
        up, down = _acceleration(motion, frame), _braking(motion, frame)
        speeding = (t > 0.05) & (t < 1.95)
        braking = (t > 2.05) & (t < 2.95)
        assert np.allclose(up[speeding], 1.0, atol=1e-6), holonomic
        assert np.allclose(down[braking], 2.0, atol=1e-6), holonomic
        assert up[inner].max() <= 1.0 + 1e-6 and down[inner].max() <= 2.0 + 1e-6
