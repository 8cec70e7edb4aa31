"""Passive joints (the vehicle's wheels, casters and suspension): found from the URDF's tree
and the ground contacts, listed by ``[robot] passive_joints``, and exempt from the joint
limits, while a held actuated joint keeps its effort check."""

from __future__ import annotations

import numpy as np
import pytest

pin = pytest.importorskip("pinocchio", reason="needs the 'urdf' extra")

from rigid_reference import placed_collision_geometry  # noqa: E402

import ballast  # noqa: E402
from ballast.exceptions import ScenarioError  # noqa: E402
from ballast.model import build_model  # noqa: E402
from ballast.model.packages import resolve_uri  # noqa: E402
from ballast.stability.limits import joint_limits  # noqa: E402

pytestmark = pytest.mark.urdf
DUAL = "package://example-robot-data/robots/tiago_description/robots/tiago_dual.urdf"
LEFT_ARM = ["torso_lift_joint", "arm_left_1_joint", "arm_left_2_joint", "arm_left_3_joint",
            "arm_left_4_joint"]
SHOULDER_LIMIT = 1.0  # [N m] far below what the held right shoulder needs to hold its arm


def _dual(**robot) -> dict:
    """TIAGo dual, its left arm as ballast, a short slow drive (a rest-like plan)."""
    return {"name": "tiago-dual-left",
            "robot": {"urdf": DUAL, "base_link": "base_footprint", "ballast_joints": LEFT_ARM,
                      "endpoint": "arm_left_tool_link", **robot},
            "motion": {"kind": "s-curve", "start": [0.0, 0.0], "goal": [0.1, 0.0],
                       "max_speed": 0.2, "max_accel": 0.2, "max_jerk": 2.0},
            "solver": {"dt": 0.02, "rest": 0.2}}


@pytest.fixture(scope="module")
def dual_plan():
    sc = ballast.scenario_from_dict(
        _dual(limits={"effort": {"arm_right_2_joint": SHOULDER_LIMIT}}), "dual.toml")
    return ballast.plan(sc)


def _touching_joints() -> set[int]:
    """The joints carrying a collision shape within 2 mm of the ground plane under
    base_footprint at the neutral posture, by coal's distance to a slab below the ground
    (not ballast's lowest-point rule)."""
    coal = pytest.importorskip("coal")
    model, data, geom, gdata = placed_collision_geometry(resolve_uri(DUAL))
    base = data.oMf[model.getFrameId("base_footprint")]
    slab = coal.Box(20.0, 20.0, 1.0)  # its top face is the ground plane
    at = coal.Transform3s(base.rotation, base.act(np.array([0.0, 0.0, -0.5])))
    out = set()
    for i, obj in enumerate(geom.geometryObjects):
        placed = coal.Transform3s(gdata.oMg[i].rotation, gdata.oMg[i].translation)
        d = coal.distance(obj.geometry, placed, slab, at, coal.DistanceRequest(),
                          coal.DistanceResult())
        if d <= 0.002:
            out.add(obj.parentJoint)
    return out


def test_tiago_dual_passive_joints_are_those_whose_subtree_touches_the_ground():
    """Walking pinocchio's subtrees: a joint is passive exactly when a joint of its subtree
    carries a shape on the ground: both wheels, both suspensions, the casters' swivels and
    wheels; not the torso, the arms, the hands or the head."""
    touching = _touching_joints()
    assert len(touching) == 6  # two wheels, four caster wheels
    full = pin.buildModelFromUrdf(str(resolve_uri(DUAL)))
    expected = {full.names[j] for j in range(1, full.njoints)
                if touching & set(full.subtrees[j])}
    assert {"suspension_left_joint", "suspension_right_joint", "wheel_left_joint",
            "caster_front_left_1_joint"} <= expected  # the tree is as the issue describes
    model = build_model(ballast.scenario_from_dict(_dual(), "dual.toml"))
    assert set(model.passive) == expected
    assert set(model.passive.values()) == {"moves a ground contact"}


def test_tiago_dual_plans_with_no_effort_span_on_its_suspension(dual_plan):
    """The suspension holds more than its URDF's 100 N in the tree rooted at the base (the
    wheel hanging from it, not the weight it carries), yet no joint_effort span names it:
    it is passive, and summary.json says why."""
    held = [h.name for h in dual_plan.model.held]
    for name in ("suspension_left_joint", "suspension_right_joint"):
        h = held.index(name)
        assert np.abs(dual_plan.measures.held_effort[:, h]).max() > 100.0  # past the URDF's
        assert not any(name in s.detail for s in dual_plan.spans), dual_plan.spans
        assert dual_plan.summary()["passive_joints"][name] == "moves a ground contact"
        assert dual_plan.summary()["joints"][name]["passive"] == "moves a ground contact"


def test_a_held_actuated_joint_past_its_effort_table_still_has_its_span(dual_plan):
    """The right shoulder (held, it lifts the right arm against gravity) with a 1 N m limit
    from [robot.limits.effort]: a joint_effort span names it, over the whole plan; it is the
    only span."""
    h = [j.name for j in dual_plan.model.held].index("arm_right_2_joint")
    assert np.abs(dual_plan.measures.held_effort[:, h]).min() > SHOULDER_LIMIT
    spans = dual_plan.spans
    assert {s.reason for s in spans} == {"joint_effort"}
    assert all("arm_right_2_joint (held)" in s.detail for s in spans), spans
    assert spans[0].t_start == pytest.approx(dual_plan.t[0])
    assert spans[-1].t_end == pytest.approx(dual_plan.t[-1])


def test_a_joint_the_scenario_lists_as_passive_is_not_checked():
    """head_2_joint has a finite URDF effort limit, so it is checked, until passive_joints
    lists it: then its reason is "scenario" and no limit names it."""
    def checked(model):
        return {lim.name for lim in joint_limits(model, None)}

    plain = build_model(ballast.scenario_from_dict(_dual(), "dual.toml"))
    assert "head_2_joint (held)" in checked(plain)
    listed = build_model(ballast.scenario_from_dict(_dual(passive_joints=["head_2_joint"]),
                                                    "dual.toml"))
    assert listed.passive["head_2_joint"] == "scenario"
    assert "head_2_joint (held)" not in checked(listed)
    assert not {lim.name.removesuffix(" (held)") for lim in joint_limits(listed, None)} \
        & set(listed.passive)


@pytest.mark.parametrize(("robot", "key", "words"), [
    ({"passive_joints": ["head_2_jiont"]}, "robot.passive_joints", "did you mean 'head_2_joint'"),
    ({"passive_joints": ["arm_left_1_joint"]}, "robot.passive_joints", "ballast joint"),
    ({"passive_joints": ["head_2_joint", "head_2_joint"]}, "robot.passive_joints", "once"),
    ({"passive_joints": ["arm_left_tool_joint"]}, "robot.passive_joints", "fixed joint"),
    ({"limits": {"effort": {"suspension_left_joint": 50.0}}}, "robot.limits.effort",
     "passive"),
    ({"limits": {"effort": {"arm_right_2_jiont": 5.0}}}, "robot.limits.effort",
     "did you mean 'arm_right_2_joint'"),
])
def test_bad_passive_joints_are_one_line_naming_the_key(robot, key, words):
    with pytest.raises(ScenarioError) as err:
        ballast.scenario_from_dict(_dual(**robot), "dual.toml")
    text = str(err.value)
    assert len(text.splitlines()) == 1 and key in text and words in text, text
