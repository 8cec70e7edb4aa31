"""Property-based tests over random rigid-body robots from URDF: random inertias, revolute
and prismatic joints on random axes and placements. Each robot is planned, then its ZMP is
recomputed from plan.csv with pinocchio (rigid_reference), and its limits are checked."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, event, given, settings
from hypothesis import strategies as st

pin = pytest.importorskip("pinocchio", reason="needs the 'urdf' extra")

from rigid_reference import zmp_from_columns, zmp_of_bodies_from_columns  # noqa: E402

import ballast  # noqa: E402
from ballast import ScenarioError  # noqa: E402
from ballast.output.io import read_plan_csv, write_plan  # noqa: E402

pytestmark = pytest.mark.urdf
EXAMPLES = 400 if os.environ.get("CI") else 120  # CI: derandomized, the same 400 each run
REASONS = {"prohibitive", "unreachable", "joint_limit", "not_converged", "outside_valid",
           "correction", "joint_speed", "joint_accel", "joint_effort",  # SPEC §14 too
           "frozen_kept"}  # never worse than the frozen arm


def _v(x) -> str:
    return " ".join(f"{float(c):.9g}" for c in x)


def _inertial(rng, mass: float, com) -> str:
    # principal moments that satisfy the triangle inequality, in a random orientation
    a, b = rng.uniform(0.2, 1.0, 2)
    moments = mass * 0.01 * np.array([a + b, a + 1.0, b + 1.0])
    rot = rng.uniform(-np.pi, np.pi, 3)
    r = pin.rpy.rpyToMatrix(*rot)
    inertia = r @ np.diag(moments) @ r.T
    ixx, iyy, izz = np.diag(inertia)
    ixy, ixz, iyz = inertia[0, 1], inertia[0, 2], inertia[1, 2]
    return (f'<inertial><origin xyz="{_v(com)}"/><mass value="{mass:.9g}"/>'
            f'<inertia ixx="{ixx:.9g}" ixy="{ixy:.9g}" ixz="{ixz:.9g}" iyy="{iyy:.9g}" '
            f'iyz="{iyz:.9g}" izz="{izz:.9g}"/></inertial>')


def random_robot(seed: int):
    """(URDF text, [robot] table, joint kinds) of a random vehicle with a random arm."""
    rng = np.random.default_rng(seed)
    hx, hy = rng.uniform(0.25, 0.45), rng.uniform(0.2, 0.35)
    wheel = 0.05
    wheels = "".join(
        f'<collision><origin xyz="{_v([sx * hx, sy * hy, wheel])}"/>'
        f'<geometry><sphere radius="{wheel}"/></geometry></collision>'
        for sx in (-1, 1) for sy in (-1, 1))
    links = [f'<link name="base_footprint"/><link name="chassis">'
             f'{_inertial(rng, rng.uniform(20, 60), [rng.uniform(-0.03, 0.03), 0, 0.15])}'
             f'{wheels}</link>'
             '<joint name="chassis_joint" type="fixed"><parent link="base_footprint"/>'
             '<child link="chassis"/></joint>']
    n = int(rng.integers(2, 5))
    names, kinds, posture, parent = [], [], {}, "chassis"
    for i in range(n):
        kind = "prismatic" if rng.uniform() < 0.3 else "revolute"
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        origin = [rng.uniform(-0.1, 0.1), rng.uniform(-0.1, 0.1),
                  rng.uniform(0.2, 0.4) if i == 0 else rng.uniform(0.05, 0.3)]
        rpy = rng.uniform(-0.5, 0.5, 3)
        lo, hi = (-0.15, 0.15) if kind == "prismatic" else (-2.5, 2.5)
        name = f"j{i}"
        links.append(
            f'<link name="l{i}">{_inertial(rng, rng.uniform(3, 25), rng.normal(size=3) * 0.08)}'
            f'</link><joint name="{name}" type="{kind}"><parent link="{parent}"/>'
            f'<child link="l{i}"/><origin xyz="{_v(origin)}" rpy="{_v(rpy)}"/>'
            f'<axis xyz="{_v(axis)}"/><limit lower="{lo}" upper="{hi}" effort="100" '
            f'velocity="10"/></joint>')
        parent = f"l{i}"
        names.append(name)
        kinds.append(kind)
        posture[name] = float(rng.uniform(-0.05, 0.05) if kind == "prismatic"
                              else rng.uniform(-30, 30))
    links.append(f'<link name="tool"/><joint name="tool_joint" type="fixed"><parent link="{parent}"/>'
                 f'<child link="tool"/><origin xyz="0 0 0.2"/></joint>')
    urdf = f'<robot name="random{seed}">{"".join(links)}</robot>'
    robot = {"urdf": "robot.urdf", "base_link": "base_footprint", "ballast_joints": names,
             "posture": posture,
             "payload": {"link": "tool", "mass": float(rng.uniform(0, 8))}}
    accel = float(rng.uniform(0.5, 4.0))
    motion = {"kind": "s-curve", "start": [0.0, 0.0], "goal": [float(rng.uniform(1.0, 2.5)),
                                                               float(rng.uniform(-0.5, 0.5))],
              "max_speed": float(rng.uniform(0.8, 2.0)), "max_accel": accel,
              "max_jerk": accel * 20.0, "max_decel": accel * float(rng.uniform(0.8, 3.0))}
    if rng.uniform() < 0.3:
        motion["yaw"] = float(rng.uniform(-180, 180))  # a holonomic base, turned
    return urdf, robot, motion


@settings(max_examples=EXAMPLES, deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(seed=st.integers(0, 2**32 - 1))
def test_random_rigid_robot_plans_correctly_or_says_why_not(seed):
    urdf, robot, motion = random_robot(seed)
    data = {"name": "random-rigid", "robot": robot, "motion": motion,
            "stability": {"safety_room": 0.08, "prohibitive_margin": 0.1, "step": 0.005},
            "solver": {"dt": 0.002, "rest": 0.4, "tolerance": 1e-4, "max_iterations": 25}}
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        (tmp / "robot.urdf").write_text(urdf)
        try:
            sc = ballast.scenario_from_dict(data, "random.toml", base_dir=tmp)
        except ScenarioError:
            assume(False)  # a documented rejection (tips at rest, no valid region)
        plan = ballast.plan(sc)  # any exception here fails the test
        event(f"feasible: {plan.feasible}")
        event(f"frozen arm leaves the valid region: {not plan.regions.valid.contains(plan.zmp_free).all()}")
        assert np.all(np.isfinite(plan.zmp)) and np.all(np.isfinite(plan.q))
        lo, hi = plan.model.limits.T
        assert np.all((plan.q >= lo - 1e-12) & (plan.q <= hi + 1e-12))
        # the support came from the four sphere wheels
        assert len(plan.model.support) == 4
        if not plan.feasible:
            assert {s.reason for s in plan.spans} <= REASONS
            return
        assert plan.converged and plan.residual <= sc.solver.tolerance
        assert plan.regions.valid.contains(plan.zmp, tol=sc.solver.tolerance).all()
        out = write_plan(plan, tmp / "plan", figures=False)
        cols = read_plan_csv(out / "plan.csv")
        got = np.column_stack([cols["zmp_x"], cols["zmp_y"]])
        # pinocchio's kinematics of every body, the planner's stencils: round-off apart
        zmp_bodies = zmp_of_bodies_from_columns(data, tmp / "robot.urdf", cols)
        assert np.abs(zmp_bodies - got)[1:-1].max() < 1e-6
        # (pinocchio's centroidal momentum differentiated once, the orbital part too, differs
        # from this by O(dt²) at the jerk steps: a few mm at dt = 2 ms; its endpoint is exact)
        _, ee = zmp_from_columns(data, tmp / "robot.urdf", cols, stencil="central")
        np.testing.assert_allclose(ee, np.column_stack([cols["ee_x"], cols["ee_y"],
                                                        cols["ee_z"]]), atol=1e-9)
