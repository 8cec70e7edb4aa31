"""The task-priority kernel (ballast.task_priority) against the numpy steps it replaced
(tests/task_priority_reference.py: batched solves, explicit projectors, scipy's rotation
vector), on random robots, TIAGo, and whole plans."""

from __future__ import annotations

import tomllib

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from random_scenarios import level_2_scenarios
from scipy.spatial.transform import Rotation
from task_priority_reference import NumpyTaskPriority, balance_step, nearest_step
from toml_writer import dumps

import ballast
import ballast.compensation.ik
from ballast import ScenarioError, load_scenario
from ballast.compensation.task_priority import BALANCE, TASK_NEAREST, TaskPriority
from ballast.endpoint.task import EndpointTask
from ballast.frames import rotation_vector
from ballast.model import build_model


def test_rotation_vector_is_scipys_at_every_angle():
    rng = np.random.default_rng(3)
    axes = rng.normal(size=(400, 3))
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    angles = np.concatenate([rng.uniform(0, np.pi, 100), np.pi - np.logspace(-9, -1, 100),
                             np.logspace(-12, -3, 100), np.zeros(100)])
    r = Rotation.from_rotvec(axes * angles[:, None]).as_matrix()
    got = rotation_vector(r)
    want = Rotation.from_matrix(r).as_rotvec()
    # at π the sign of the axis is arbitrary: compare the rotations they describe there
    near_pi = angles > np.pi - 1e-6
    assert np.abs(got[~near_pi] - want[~near_pi]).max() < 1e-10
    assert np.allclose(Rotation.from_rotvec(got[near_pi]).as_matrix(), r[near_pi], atol=1e-9)


def _require(condition: bool) -> None:
    assert condition


def _compare(robot, rng, n_samples=64, orientation=False, drawn=False):
    """One BALANCE and one TASK_NEAREST step from random postures, kernel vs numpy. A task
    of more dimensions than joints is ill-posed (its Gram matrix is singular but for the
    1e-6 m damping, and two solvers then differ by its condition times round-off): not
    compared."""
    (assume if drawn else _require)(robot.n_joints >= (6 if orientation else 3))
    lo, hi = robot.limits[:, 0], robot.limits[:, 1]
    span = np.minimum(hi - lo, 1.0)
    q = np.clip(robot.q0 + rng.uniform(-0.3, 0.3, (n_samples, robot.n_joints)) * span, lo, hi)
    kin = robot.forward(q)
    target_kin = robot.forward(np.clip(q + rng.normal(0, 0.05, q.shape), lo, hi))
    rotation = robot.endpoint_orientation(target_kin) if orientation else None
    task = EndpointTask(position=target_kin.endpoint, rotation=rotation, tolerance=1e-3)
    target = robot.arm_com(target_kin)[:, :2]
    height = robot.arm_com(kin)[:, 2] + rng.normal(0, 0.01, n_samples)
    posture = np.broadcast_to(robot.q0, q.shape)
    pull = robot.n_joints > task.dimensions + 3
    step = TaskPriority(robot, task, robot.q0, n_samples)
    q_kernel, com_err, t_err, o_err, _ = step(BALANCE, kin, target=target, height=height, pull=pull)
    q_numpy, e_t = balance_step(robot, kin, task.position, rotation, target, height, posture)
    # a linear solve's forward error is its condition times round-off: near a singularity
    # (only the 1e-6 damping left) two solvers differ by that, and agree to 1e-10 elsewhere
    sv = np.linalg.svd(robot.endpoint_jacobian(kin)[:, :task.dimensions], compute_uv=False)
    cond = (sv[:, 0] ** 2 + 1e-12) / (sv[:, -1] ** 2 + 1e-12)
    allowed = 1e-10 + 10 * np.finfo(float).eps * cond * (1 + np.abs(q_numpy - q).max(axis=1))
    if drawn:  # a drawn arm may be singular for its task everywhere (two parallel axes)
        assume(np.mean(cond < 1e6) > 0.5)
    assert np.isfinite(q_kernel).all()
    assert np.all(np.abs(q_kernel - q_numpy).max(axis=1) <= allowed)
    assert np.allclose(t_err, np.linalg.norm(e_t[:, :3], axis=1), rtol=0, atol=1e-13)
    if orientation:
        assert np.allclose(o_err, np.linalg.norm(e_t[:, 3:], axis=1), rtol=0, atol=1e-12)
    assert np.allclose(com_err, np.linalg.norm(target - robot.arm_com(kin)[:, :2], axis=1),
                       rtol=0, atol=1e-14)
    q_kernel, _, _, _, null_kernel = step(TASK_NEAREST, kin)
    q_numpy, null_numpy = nearest_step(robot, kin, task.position, rotation, posture)
    assert np.all(np.abs(q_kernel - q_numpy).max(axis=1) <= allowed)
    assert np.all(np.abs(null_kernel - null_numpy) <= allowed)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                 HealthCheck.filter_too_much])
@given(data=level_2_scenarios(), seed=st.integers(0, 2**16), orientation=st.booleans())
def test_kernel_step_is_the_numpy_step_on_random_arms(data, seed, orientation):
    try:
        sc = ballast.scenario_from_dict(tomllib.loads(dumps(data)))
    except ScenarioError:
        assume(False)
    _compare(build_model(sc), np.random.default_rng(seed), orientation=orientation, drawn=True)


@pytest.mark.urdf
@pytest.mark.parametrize("orientation", [False, True])
def test_kernel_step_is_the_numpy_step_on_tiago(orientation):
    pytest.importorskip("pinocchio", reason="needs the 'urdf' extra")
    robot = build_model(load_scenario("tiago-tray"))
    _compare(robot, np.random.default_rng(7), n_samples=200, orientation=orientation)


@pytest.mark.urdf
def test_kernel_step_is_the_numpy_step_on_random_rigid_robots(tmp_path):
    pytest.importorskip("pinocchio", reason="needs the 'urdf' extra")
    from test_properties_rigid import random_robot

    done = 0
    for seed in range(40):
        urdf, robot, motion = random_robot(seed)
        (tmp_path / "robot.urdf").write_text(urdf)
        data = {"name": "r", "robot": robot, "motion": motion,
                "solver": {"dt": 0.01, "rest": 0.2}}
        try:
            sc = ballast.scenario_from_dict(data, "random.toml", base_dir=tmp_path)
        except ScenarioError:
            continue
        model = build_model(sc)
        if model.n_joints < 4:
            continue
        _compare(model, np.random.default_rng(seed))
        done += 1
    assert done >= 4


@pytest.mark.parametrize("name", ["tray", pytest.param("tiago-tray", marks=pytest.mark.urdf),
                                  pytest.param("tray-carry")])
def test_plans_with_the_kernel_are_the_plans_with_numpy(name, monkeypatch):
    """Level 2 (tray, tiago-tray) and level 3 (tray-carry, whose IK is the nearest task
    solution): the same ZMP to 1e-9 m, the same joints to 1e-9 rad, the same iterations."""
    if name == "tiago-tray":
        pytest.importorskip("pinocchio", reason="needs the 'urdf' extra")
    sc = load_scenario(name)
    fast = ballast.plan(sc)
    monkeypatch.setattr(ballast.compensation.ik, "TaskPriority", NumpyTaskPriority)
    slow = ballast.plan(sc)
    assert fast.iterations == slow.iterations
    assert np.abs(fast.zmp - slow.zmp).max() < 1e-9
    assert np.abs(fast.q - slow.q).max() < 1e-9
