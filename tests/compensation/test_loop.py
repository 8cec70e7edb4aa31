"""The nonlinear loop's contract (Takanishi's iteration, :mod:`ballast.compensation.loop`):
its Anderson update and reset, its three stops (tolerance, iterations, divergence), which
iterate it keeps short of the tolerance, and what it reports without one finite iteration.
Every kept ZMP is recomputed from its joints by the independent reference."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import PAPER_TOML
from reference import zmp_from_columns

import ballast
from ballast.compensation.loop import _Anderson, compensate
from ballast.compensation.periodic import recursive_step
from ballast.planner.problem import build_drive, build_setting, frozen_baseline
from ballast.stability.potential import correct_zmp


@pytest.fixture(scope="module")
def paper():
    """The paper's braking: its setting, drive and the potential field's target (N, 2)."""
    sc = ballast.load_scenario("paper")
    setting = build_setting(sc)
    drive = build_drive(sc, setting)
    target = correct_zmp(frozen_baseline(setting, drive).zmp, setting.regions, setting.step).target
    return setting, drive, target


def _true_zmp(drive, robot, q: np.ndarray) -> np.ndarray:
    """(N, 2) ZMP in O' of joints ``q`` (N, n) by the reference's own kinematics."""
    m = drive.motion
    cols = {"t": m.t, "x": m.position[:, 0], "y": m.position[:, 1], "yaw": m.yaw}
    cols |= {f"q_{name}": q[:, j] for j, name in enumerate(robot.joint_names)}
    return zmp_from_columns(PAPER_TOML, cols, stencil="central")[1]


def _error(target: np.ndarray, zmp: np.ndarray) -> float:
    return float(np.hypot(*(target - zmp).T).max())


def test_anderson_solves_a_linear_fixed_point_in_dimension_plus_one_steps():
    """For r ← r + A (r* − r) in two dimensions, Anderson mixing over the last updates is
    exact after three (the plain update still misses by its rate 0.7 cubed); a reset
    forgets the history, and the next update is the plain one."""
    a = np.array([[0.5, 0.1], [0.0, 0.3]])
    goal = np.array([[0.2, -0.1]])
    r = np.zeros((1, 2))
    plain = r.copy()
    mixer = _Anderson(4)
    for _ in range(3):
        r = mixer.update(r, (goal - r) @ a.T)
        plain = plain + (goal - plain) @ a.T
    assert np.abs(r - goal).max() < 1e-12
    assert np.abs(plain - goal).max() > 0.1 * 0.7**3
    mixer.reset()
    r0 = np.array([[1.0, 1.0]])
    assert np.array_equal(mixer.update(r0, (goal - r0) @ a.T), r0 + (goal - r0) @ a.T)


def test_the_loop_stops_at_the_tolerance_with_the_true_zmp_of_its_joints(paper):
    setting, drive, target = paper
    comp = compensate(setting.robot, drive.motion, target, tolerance=setting.tolerance,
                      max_iterations=setting.max_iterations)
    assert comp.converged and comp.stop_reason == "tolerance"
    assert comp.history[-1] <= setting.tolerance < comp.history[0]
    zmp = _true_zmp(drive, setting.robot, comp.q)
    assert np.abs(zmp - comp.zmp)[1:-1].max() < 1e-9
    assert _error(target[1:-1], zmp[1:-1]) <= setting.tolerance + 1e-9


def test_short_of_the_tolerance_the_loop_keeps_the_iterate_nearest_the_target(paper):
    setting, drive, target = paper
    comp = compensate(setting.robot, drive.motion, target, tolerance=1e-12, max_iterations=3)
    assert comp.stop_reason == "max_iterations" and not comp.converged
    assert len(comp.history) == 3
    assert _error(target, comp.zmp) == pytest.approx(comp.history.min(), rel=1e-12)


def test_short_of_the_tolerance_the_loop_keeps_the_best_scored_iterate(paper):
    """With a score (here the ZMP's least x̄, larger is better), the kept ZMP is the one
    the score ranked highest, not the nearest."""
    setting, drive, target = paper
    seen: list[tuple[float, np.ndarray]] = []

    def score(zmp: np.ndarray) -> float:
        seen.append((float(zmp[:, 0].min()), zmp.copy()))
        return seen[-1][0]

    comp = compensate(setting.robot, drive.motion, target, tolerance=1e-12, max_iterations=3,
                      score=score)
    assert len(seen) == 3
    best = max(seen, key=lambda s: s[0])[1]
    assert np.array_equal(comp.zmp, best)


def test_an_error_ten_times_the_first_stops_the_loop_as_diverging(paper):
    """A linear step that, after one good solve, asks the arm's mass 0.03 m forward: the ZMP
    error jumps past ten times the first; the loop stops and keeps the first iterate."""
    setting, drive, target = paper
    com0 = setting.robot.arm_com(setting.robot.frozen())[0, :2]
    calls = [0]

    def wild(psi, height, dt):
        calls[0] += 1
        if calls[0] <= 2:  # the first iteration's two solves
            return recursive_step(psi, height, dt)
        return np.broadcast_to(com0 + [0.03, 0.0], psi.shape).copy()

    comp = compensate(setting.robot, drive.motion, target, tolerance=1e-12, max_iterations=10,
                      linear_step=wild)
    assert comp.stop_reason == "diverging" and len(comp.history) == 2
    assert comp.history[1] > 10 * comp.history[0]
    assert _error(target, comp.zmp) == pytest.approx(comp.history[0], rel=1e-12)


def test_without_one_finite_iteration_the_loop_reports_the_motion_it_started_from(paper):
    """A linear step that returns NaN: no iterate is finite; the loop reports the initial
    posture held, its true ZMP, and that ZMP's distance to the target."""
    setting, drive, target = paper
    robot = setting.robot
    comp = compensate(robot, drive.motion, target, tolerance=setting.tolerance,
                      max_iterations=5, linear_step=lambda psi, h, dt: np.full_like(psi, np.nan))
    assert comp.stop_reason == "diverging" and not comp.converged and comp.reference is None
    assert np.array_equal(comp.q, np.broadcast_to(robot.q0, comp.q.shape))
    zmp = _true_zmp(drive, robot, comp.q)
    assert np.abs(zmp - comp.zmp)[1:-1].max() < 1e-9
    assert comp.history.tolist() == [pytest.approx(_error(target, comp.zmp), rel=1e-12)]
