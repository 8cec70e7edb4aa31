"""Kinematics of the particle model against the paper and against finite differences."""

from types import SimpleNamespace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import ballast
from ballast.model import build_model
from ballast.model.particles import particle_model


def test_paper_initial_endpoint_is_0_28_0_0_68():
    robot = build_model(ballast.load_scenario("paper"))
    end = robot.forward(robot.q0[None]).endpoint[0]
    np.testing.assert_allclose(end, [0.4 * np.sin(np.pi / 4), 0.0, 0.4 + 0.4 * np.cos(np.pi / 4)],
                               atol=1e-12)
    assert end[0] == pytest.approx(0.28, abs=5e-3) and end[2] == pytest.approx(0.68, abs=5e-3)


def test_negative_pitch_leans_backward_and_yaw_turns_left():
    robot = build_model(ballast.load_scenario("paper"))
    end = robot.forward(np.array([[0.0, -np.pi / 4], [np.pi / 2, np.pi / 4]])).endpoint
    assert end[0, 0] < 0 and abs(end[0, 1]) < 1e-12
    assert end[1, 1] > 0 and abs(end[1, 0]) < 1e-12


@st.composite
def random_robot(draw):
    n = draw(st.integers(2, 4))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    axes = rng.normal(size=(n, 3))
    links, coms, masses = rng.normal(size=(n, 3)) * 0.3, rng.normal(size=(n, 3)) * 0.2, \
        rng.uniform(1, 20, n)
    joints = [SimpleNamespace(name=f"j{i}", axis=axes[i], link=links[i], com=coms[i],
                              mass=masses[i], limits=(-172.0, 172.0), initial=0.0)
              for i in range(n)]
    vehicle = SimpleNamespace(mass=50.0, com=(0.0, 0.0, 0.2),
                              support=((0.3, 0.2), (-0.3, 0.2), (-0.3, -0.2), (0.3, -0.2)))
    arm = SimpleNamespace(base=rng.normal(size=3) * 0.1, joints=joints)
    payload = SimpleNamespace(mass=float(rng.uniform(0, 10)))
    return particle_model(vehicle, arm, payload), rng.uniform(-2, 2, size=(7, n))


@settings(max_examples=30, deadline=None)
@given(random_robot())
def test_arm_com_jacobian_matches_central_finite_differences(case):
    robot, q = case
    jac = robot.arm_com_jacobian(robot.forward(q))
    h = 1e-6
    for j in range(robot.n_joints):
        dq = np.zeros_like(q)
        dq[:, j] = h
        fd = (robot.arm_com(robot.forward(q + dq)) - robot.arm_com(robot.forward(q - dq))) / (2 * h)
        np.testing.assert_allclose(jac[:, :, j], fd, atol=1e-8)


@settings(max_examples=30, deadline=None)
@given(random_robot())
def test_rotations_preserve_link_lengths(case):
    robot, q = case
    kin = robot.forward(q)
    o = np.concatenate([kin.joint_origins, kin.endpoint[:, None]], axis=1)
    links = np.vstack([robot.placement_position[1:], robot.endpoint_offset[None]])
    np.testing.assert_allclose(np.linalg.norm(np.diff(o, axis=1), axis=2),
                               np.tile(np.linalg.norm(links, axis=1), (len(q), 1)), atol=1e-12)


def test_closed_form_ik_of_the_paper_arm_agrees_with_newton():
    from ballast.compensation.ik import solve_arm_com

    robot = build_model(ballast.load_scenario("paper"))
    rng = np.random.default_rng(5)
    q_true = np.column_stack([rng.uniform(-1.2, 1.2, 200), rng.uniform(0.2, 1.4, 200)])
    target = robot.arm_com(robot.forward(q_true))[:, :2]
    start = q_true + rng.normal(scale=0.05, size=q_true.shape)  # a nearby warm start
    fast = solve_arm_com(robot, target, start)
    newton = solve_arm_com(robot, target, start, fast=False, tol=1e-13, max_iterations=50)
    assert fast.error.max() < 1e-12 and newton.error.max() < 1e-12
    np.testing.assert_allclose(fast.q, q_true, atol=1e-9)
    np.testing.assert_allclose(newton.q, q_true, atol=1e-9)


def test_the_closed_form_ik_carries_the_mass_through_the_yaw_axis_without_turning():
    """A mass target sliding backward along X' through the yaw axis (as hard braking asks):
    the paper's arm reaches it by pitching through upright with its yaw held at 0, not by
    turning the yaw half a turn (it is limited to ±90°). Checked on the paper's particles
    written out: link 2's 50 kg and the 60 kg payload at 0.4 m up the pitching link, link 1's
    30 kg on the axis, so x̄ = 110 · 0.4 sin q₂ / 140 (to 0.1 µm: the radius equation's
    tolerance, 1e-14 m², is loosest next to the axis)."""
    from ballast.compensation.ik import solve_arm_com

    robot = build_model(ballast.load_scenario("paper"))
    x = np.linspace(0.08, -0.08, 401)
    target = np.column_stack([x, np.zeros_like(x)])
    q = np.tile(robot.q0, (len(x), 1))
    for _ in range(3):  # the loop's way: each solve starts from the previous one
        q = solve_arm_com(robot, target, q).q
    assert np.abs(q[:, 0]).max() < 1e-9
    np.testing.assert_allclose(110.0 * 0.4 * np.sin(q[:, 1]) / 140.0, x, rtol=0, atol=1e-7)
    assert np.abs(np.diff(q[:, 1])).max() < 2e-3  # smooth: no jump between the roots


@settings(max_examples=20, deadline=None)
@given(random_robot(), st.integers(1, 1300))
def test_a_light_forward_pass_gives_the_same_bodies_and_its_frames_on_demand(case, n):
    """The light pass keeps the joint frames a block of samples at a time (512): across
    block boundaries its bodies and endpoint are the full pass's, bit for bit, and the
    frames it computes when asked are the full pass's too."""
    robot, q7 = case
    q = np.resize(q7, (n, robot.n_joints)) * np.linspace(0.1, 1.0, n)[:, None]
    full, light = robot.forward(q), robot.forward(q, frames=False)
    assert light.frames is None
    np.testing.assert_array_equal(light.particles, full.particles)
    np.testing.assert_array_equal(light.endpoint, full.endpoint)
    np.testing.assert_array_equal(light.rotations, full.rotations)
    np.testing.assert_array_equal(light.joint_origins, full.joint_origins)
