"""MuJoCo replays: the measured centre of pressure against statics, the model and the plans."""

import tomllib
from importlib import resources
from pathlib import Path

import numpy as np
import pytest

import ballast
from ballast import G
from ballast.model import build_model
from ballast.output.io import write_plan

pytest.importorskip("mujoco")

from ballast.sim import verify  # noqa: E402
from ballast.sim.replay import replay  # noqa: E402

HERE = Path(__file__).parents[1]  # tests/


@pytest.fixture(scope="module")
def paper():
    sc = ballast.load_scenario("paper")
    return sc, build_model(sc), np.asarray(sc.vehicle.support)


def _smooth_accel_motion(accel: float, dt=0.001, ramp=0.3, hold=0.6, rest=0.3):
    """x(t) whose acceleration rises smoothly to ``accel``, holds, and falls back [m]."""
    t = np.arange(0.0, 2 * rest + 2 * ramp + hold, dt)
    a = np.zeros_like(t)
    up = (t >= rest) & (t < rest + ramp)
    a[up] = accel * 0.5 * (1 - np.cos(np.pi * (t[up] - rest) / ramp))
    on = (t >= rest + ramp) & (t < rest + ramp + hold)
    a[on] = accel
    down = (t >= rest + ramp + hold) & (t < rest + 2 * ramp + hold)
    a[down] = accel * 0.5 * (1 + np.cos(np.pi * (t[down] - rest - ramp - hold) / ramp))
    v = np.concatenate([[0.0], np.cumsum((a[1:] + a[:-1]) / 2) * dt])
    x = np.concatenate([[0.0], np.cumsum((v[1:] + v[:-1]) / 2) * dt])
    return t, x, on


def _com_and_height(robot, q):
    p = robot.forward(q[None]).particles[0]
    m = robot.masses
    return (m @ p) / m.sum(), (m @ p[:, 2]) / m.sum()


def test_static_robot_cop_is_its_com_projection(paper):
    _, robot, support = paper
    q = np.radians([30.0, -20.0])
    t = np.arange(0.0, 0.5, 0.001)
    pose = np.tile([1.0, -0.5, 0.4], (len(t), 1))
    rep = replay(robot, support, t, pose, np.tile(q, (len(t), 1)))
    # statics: the ground pushes up under the centre of mass, as simulated (the soft
    # contacts let the vehicle tilt by ~1e-5 rad, which moves it by a few µm) ...
    np.testing.assert_allclose(rep.cop, rep.com[:, :2], atol=1e-6)
    # ... and that is the particle model's CoM within the tilt's effect
    com, h = _com_and_height(robot, q)
    tilt_shift = h * np.abs(rep.tilt).max() * 2
    np.testing.assert_allclose(rep.cop, np.tile(com[:2], (len(t), 1)), atol=tilt_shift + 1e-9)
    assert not rep.lift_off and not rep.tipped


def test_rigid_robot_under_constant_acceleration_cop_equals_model_zmp(paper):
    _, robot, support = paper
    accel = 1.5  # [m/s²] forward
    t, x, on = _smooth_accel_motion(accel)
    pose = np.column_stack([x, np.zeros_like(x), np.zeros_like(x)])
    rep = replay(robot, support, t, pose, np.tile(robot.q0, (len(t), 1)))
    com, h = _com_and_height(robot, robot.q0)
    zmp_x = com[0] - accel * h / G  # quasi-static: x̄ − z̈ ẍ / g of the whole rigid body
    window = on & (t > t[on][0] + 0.05)
    np.testing.assert_allclose(rep.cop[window, 0], zmp_x, atol=1e-4)
    np.testing.assert_allclose(rep.cop[window, 1], 0.0, atol=1e-4)


@pytest.mark.parametrize(("fraction", "lifts"), [(0.98, False), (1.02, True)])
def test_tip_over_threshold_brackets_the_static_critical_acceleration(paper, fraction, lifts):
    _, robot, support = paper
    com, h = _com_and_height(robot, robot.q0)
    d = support[:, 0].max() - com[0]  # [m] CoM to the front wheel line
    a_crit = G * d / h  # braking that puts the ZMP on the front wheels
    t, x, _ = _smooth_accel_motion(-fraction * a_crit)
    pose = np.column_stack([x, np.zeros_like(x), np.zeros_like(x)])
    rep = replay(robot, support, t, pose, np.tile(robot.q0, (len(t), 1)))
    assert rep.lift_off is lifts
    if not lifts:
        assert rep.min_wheel_load > 1.0


PROGRESS: list[tuple[int, int]] = []


@pytest.fixture(scope="module")
def paper_verification(paper_plan):
    return verify(paper_plan, progress=lambda done, total: PROGRESS.append((done, total)))


def test_the_replays_report_their_progress_up_to_both_motions_samples(paper_verification,
                                                                      paper_plan):
    """A progress bar's count: never back, ending at both replays' samples, 2 N."""
    done = [d for d, _ in PROGRESS]
    assert done == sorted(done) and len(done) > 2
    assert PROGRESS[-1] == (2 * len(paper_plan.t), 2 * len(paper_plan.t))


def test_paper_compensated_cop_tracks_the_planned_zmp(paper_verification):
    s = paper_verification.summary()["compensated"]
    assert s["cop_rms"] <= 2e-3
    assert not s["lift_off"] and not s["tipped"]
    assert s["joint_tracking_rms"] < 1e-4  # [rad] the replay follows the plan


def test_paper_frozen_replay_matches_the_frozen_prediction(paper_verification):
    s = paper_verification.summary()["frozen"]
    assert s["cop_rms"] <= 2e-3
    assert not s["lift_off"]  # 0.23 m is inside the stable region


def test_emergency_stop_frozen_arm_lifts_off_and_compensated_keeps_all_wheels(emergency_plan):
    ver = verify(emergency_plan)
    assert ver.frozen.lift_off
    front = np.asarray(emergency_plan.scenario.vehicle.support)[:, 0] > 0
    lifted = ver.frozen.wheel_load[:, ~front].min(axis=0)
    assert np.all(lifted < 1.0)  # it is the rear wheels that leave the ground
    assert not ver.compensated.lift_off
    assert ver.compensated.min_wheel_load > 50.0


@pytest.mark.parametrize("path", sorted((HERE / "scenarios").glob("*.toml")), ids=lambda p: p.stem)
def test_other_robots_replay_within_2_mm(path):
    plan = ballast.plan(ballast.load_scenario(path))
    s = verify(plan).summary()["compensated"]
    assert s["cop_rms"] <= 2e-3
    assert not s["lift_off"] and not s["tipped"]


def test_verify_reads_a_plan_directory(tmp_path, paper_plan):
    out = write_plan(paper_plan, tmp_path / "p", figures=False)
    ver = verify(out)
    assert ver.summary()["compensated"]["cop_rms"] <= 2e-3
    written = ver.write(out, figures=True)
    assert (written / "verify.json").is_file() and (written / "figures" / "verify.png").is_file()


def test_an_aggressive_drive_replays_stably_frozen_arm_falls_compensated_holds(tmp_path,
                                                                              monkeypatch):
    """The paper's robot at 3 m/s, 6 m/s² up, 5 m/s² down, 40 m/s³: the frozen arm tips over
    (the replay ends once it is falling, instead of driving the integrator unstable), the
    compensated arm keeps every wheel loaded, and MuJoCo writes no MUJOCO_LOG.TXT."""
    monkeypatch.chdir(tmp_path)
    text = resources.files("ballast.scenario").joinpath("builtin", "paper.toml").read_text()
    data = tomllib.loads(text)
    data["motion"] |= {"max_speed": 3.0, "max_accel": 6.0, "max_decel": 5.0, "max_jerk": 40.0}
    plan = ballast.plan(ballast.scenario_from_dict(data))
    # 6 m/s² on μ = 0.6 slips (SPEC §14); the replay's planar drive does not: stability alone
    assert {s.reason for s in plan.spans} <= {"slip"}
    ver = verify(plan)
    s = ver.summary()
    assert s["frozen"]["tipped"] and ver.proven
    assert s["compensated"]["min_wheel_load"] > 1.0 and not s["compensated"]["lift_off"]
    assert s["compensated"]["cop_rms"] < 1e-3
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists()


@pytest.mark.parametrize("name", ["tray-carry", "tiago-push", "paper-push"])
def test_level3_and_force_plans_replay_with_the_force_applied(name):
    """MuJoCo with the endpoint's force applied at the endpoint (paper-push's 60 N, the cart's
    time series on TIAGo's hand): the compensated motion's CoP is within 1 mm rms of the
    predicted ZMP, no wheel lifts, and a world task's endpoint stays within 1 mm of it."""
    if name == "tiago-push":
        pytest.importorskip("pinocchio", reason="needs the 'urdf' extra")
    plan = ballast.plan(ballast.load_scenario(name))
    ver = verify(plan)
    s = ver.summary()
    assert s["compensated"]["cop_rms"] < 1e-3
    assert not s["compensated"]["lift_off"] and not s["compensated"]["tipped"]
    if plan.carry is not None:
        assert s["task_tracking"]["max"] < 1e-3
        assert s["frozen"]["cop_rms"] < 1e-3  # the rigid carry, replayed as it was predicted


def test_estop_at_the_frozen_arms_worst_trigger_in_mujoco(tmp_path):
    """paper-estop's stop at the frozen arm's worst trigger, replayed: the frozen arm lifts a
    wheel within 10 ms of when its predicted ZMP leaves the support polygon, and its CoP is on
    the prediction to 1 mm rms until then (the 5 samples after the trigger, where the arm stops
    dead, left out); the reactive arm keeps every wheel loaded, its CoP within 1 mm rms."""
    from ballast.cli import _estop_record
    from ballast.estop.analysis import analyse
    from ballast.estop.responses import EStop

    drive = ballast.plan(ballast.load_scenario("paper-estop"))
    worst = analyse(drive, EStop(4.0, 30.0, 0.02), 12, responses=("frozen",)).worst["frozen"]
    record, _ = _estop_record("paper-estop", worst.t_trigger, tmp_path / "estop")
    ver = verify(record)
    s = ver.summary()
    frozen, reactive = s["frozen"], s["compensated"]
    assert frozen["lift_off"] and frozen["predicted_lift_off_time"] is not None
    assert abs(frozen["lift_off_time"] - frozen["predicted_lift_off_time"]) < 0.010
    e = np.linalg.norm(ver.frozen.cop - ver.zmp_free, axis=1)
    k = int(round(worst.t_trigger / drive.dt))
    before = record.t < frozen["lift_off_time"]
    before[k:k + 5] = False
    assert np.sqrt(np.mean(e[before] ** 2)) < 1e-3
    assert not reactive["lift_off"] and not reactive["tipped"]
    assert reactive["cop_rms"] < 1e-3


@pytest.mark.parametrize("name", ["paper", "tiago-estop", "bend"])
def test_mujoco_wheel_loads_equal_the_compliant_plane_prediction(name):
    """Each contact's normal force in MuJoCo (equally stiff contacts) against the plan's
    compliant-plane loads: within 5 % of the robot's weight at every sample (while every wheel
    touches); bend, with min_wheel_load = 20 N, keeps every wheel loaded in the replay."""
    if name == "tiago-estop":
        pytest.importorskip("pinocchio", reason="needs the 'urdf' extra")
    plan = ballast.plan(ballast.load_scenario(name))
    s = verify(plan).summary()
    weight = plan.model.total_mass * G
    assert max(s["wheel_loads"]["compensated"]["max"]) < 0.05 * weight
    if name == "bend":
        assert not s["compensated"]["lift_off"]
        assert s["compensated"]["min_wheel_load"] > 15.0
