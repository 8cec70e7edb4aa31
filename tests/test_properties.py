"""Property-based tests over random robots and motions: a plan is right, or says why not."""

import tomllib

import numpy as np
from hypothesis import HealthCheck, assume, event, given, settings
from hypothesis import strategies as st
from reference import zmp_from_columns
from toml_writer import dumps

import ballast
from ballast import ScenarioError
from ballast.output.io import write_plan

REASONS = {"prohibitive", "unreachable", "joint_limit", "not_converged", "outside_valid",
           "correction", "frozen_kept"}
AXES = {"x": [1, 0, 0], "y": [0, 1, 0], "z": [0, 0, 1]}


@st.composite
def scenarios(draw):
    f = lambda lo, hi: draw(st.floats(lo, hi, allow_nan=False))  # noqa: E731
    n = draw(st.integers(2, 4))
    joints = []
    for i in range(n):
        axis = "z" if i == 0 else draw(st.sampled_from(["y", "y", "x", "z"]))
        joints.append({
            "name": f"j{i}", "axis": AXES[axis],
            "link": [f(-0.1, 0.1), f(-0.1, 0.1), f(0.1, 0.45)],
            "mass": f(2.0, 40.0), "com": [0.0, 0.0, f(0.0, 0.3)],
            "limits": [f(-150.0, -45.0), f(45.0, 150.0)], "initial": f(-40.0, 40.0) if i else 0.0,
        })
    half = [f(0.2, 0.5), f(0.15, 0.4)]
    accel = f(0.5, 5.0)
    motion = {"kind": "s-curve", "start": [0.0, 0.0], "goal": [f(1.0, 4.0), f(-1.0, 1.0)],
              "max_speed": f(0.5, 2.0), "max_accel": accel, "max_jerk": accel * f(3.0, 8.0),
              "max_decel": accel * f(0.8, 2.5)}
    if draw(st.booleans()):
        motion["yaw"] = f(-180.0, 180.0)  # a holonomic base
    return {
        "name": "random",
        "vehicle": {"mass": f(40.0, 200.0), "com": [f(-0.05, 0.05), 0.0, f(0.1, 0.3)],
                    "support": [[half[0], half[1]], [-half[0], half[1]],
                                [-half[0], -half[1]], [half[0], -half[1]]]},
        "arm": {"base": [f(-0.1, 0.1), 0.0, f(0.15, 0.4)], "joints": joints},
        "payload": {"mass": f(0.0, 40.0)},
        "motion": motion,
        "stability": {"safety_room": f(0.03, 0.12), "prohibitive_margin": 0.1, "step": 0.005},
        "solver": {"dt": 0.005, "rest": 1.0, "tolerance": 1e-4, "max_iterations": 30},
    }


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=scenarios())
def test_planner_returns_a_correct_plan_or_says_why_not(data, tmp_path_factory):
    text = dumps(data)
    try:
        sc = ballast.scenario_from_dict(tomllib.loads(text))
    except ScenarioError:
        assume(False)  # a documented rejection (e.g. the robot already tips at rest)
    plan = ballast.plan(sc)  # any exception here fails the test
    summary = plan.summary()
    event(f"feasible: {plan.feasible}")
    assert np.all(np.isfinite(plan.zmp)) and np.all(np.isfinite(plan.q))
    if plan.feasible:
        assert plan.converged and plan.residual <= sc.solver.tolerance
        assert plan.regions.valid.contains(plan.zmp, tol=sc.solver.tolerance).all()
        lo = np.radians([j.limits[0] for j in sc.arm.joints])
        hi = np.radians([j.limits[1] for j in sc.arm.joints])
        assert np.all((plan.q >= lo) & (plan.q <= hi))
        out = write_plan(plan, tmp_path_factory.mktemp("p"), figures=False)
        cols = ballast.io.read_plan_csv(out / "plan.csv")
        # the same 3-point stencil, independent kinematics: agreement to round-off
        _, zmp = zmp_from_columns(text, cols, stencil="central")
        assert np.abs(zmp[3:-3] - plan.zmp[3:-3]).max() < 1e-6
    else:
        assert summary["spans"] and not summary["feasible"]
        assert {s["reason"] for s in summary["spans"]} <= REASONS
        assert all(s["t_start"] <= s["t_end"] for s in summary["spans"])


@st.composite
def level_2_scenarios(draw):
    """A random robot of 4 or 5 joints holding its endpoint where it starts (a hold task)."""
    data = draw(scenarios())
    f = lambda lo, hi: draw(st.floats(lo, hi, allow_nan=False))  # noqa: E731
    joints = data["arm"]["joints"]
    while len(joints) < draw(st.integers(4, 5)):
        joints.append({"name": f"j{len(joints)}", "axis": AXES[draw(st.sampled_from(["x", "y"]))],
                       "link": [f(-0.1, 0.1), f(-0.1, 0.1), f(0.1, 0.3)], "mass": f(2.0, 20.0),
                       "com": [0.0, 0.0, f(0.0, 0.2)], "limits": [-150.0, 150.0],
                       "initial": f(-60.0, 60.0)})
    data["task"] = {"kind": "hold", "tolerance": 0.001}
    data["solver"]["dt"] = 0.01
    return data


@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                 HealthCheck.filter_too_much])
@given(data=level_2_scenarios())
def test_level_2_is_never_worse_than_the_frozen_arm(data):
    """The compensated motion's minimum stability degree is at least the frozen arm's (which
    meets a hold task): where the null space cannot help, the frozen motion is kept and a
    `frozen_kept` span says so. Within the loop's tolerance when it converges."""
    try:
        sc = ballast.scenario_from_dict(tomllib.loads(dumps(data)))
    except ScenarioError:
        assume(False)  # a singular posture, or a robot that tips at rest
    plan = ballast.plan(sc)
    summary = plan.summary()
    frozen, compensated = summary["min_degree_free"], summary["min_degree"]
    event(f"converged: {plan.converged}; frozen kept: {plan.stop_reason == 'frozen_kept'}")
    slack = 0.0 if not plan.converged else 2e-3  # a converged ZMP is within tolerance of target
    assert compensated >= frozen - slack
    if plan.stop_reason == "frozen_kept":
        assert np.array_equal(plan.q, np.broadcast_to(plan.q[0], plan.q.shape))
        assert "frozen_kept" in {s["reason"] for s in summary["spans"]}
