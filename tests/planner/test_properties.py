"""Property-based tests over random robots and motions: a plan is right, or says why not."""

import tomllib

import numpy as np
from hypothesis import HealthCheck, assume, event, given, settings
from random_scenarios import level_2_scenarios, scenarios
from reference import zmp_from_columns
from toml_writer import dumps

import ballast
from ballast import ScenarioError
from ballast.output.io import write_plan

REASONS = {"prohibitive", "unreachable", "joint_limit", "not_converged", "outside_valid",
           "correction", "frozen_kept"}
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
