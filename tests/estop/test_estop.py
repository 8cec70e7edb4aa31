"""Unplanned emergency stops (SPEC §13): the braked drive, the causal reactive arm, the
analysis over triggers, the hardest deceleration, and bad input."""

from __future__ import annotations

import json
import math
import tomllib
from importlib import resources

import numpy as np
import pytest
from reference import zmp_from_columns
from toml_writer import dumps

import ballast
from ballast.cli import main
from ballast.estop import Brake, ReactiveArm, react
from ballast.estop.analysis import analyse, hardest_decel, trigger_times
from ballast.estop.brake import brake_profile, brake_state
from ballast.estop.responses import (
    EStop,
    _Context,
    frozen_response,
    measured_state,
    planned_response,
)
from ballast.output.io import read_plan_csv

BUILTIN = resources.files("ballast.scenario").joinpath("builtin")
STOP = EStop(4.0, 30.0, 0.02)  # paper-estop's


@pytest.fixture(scope="module")
def drive():
    return ballast.plan(ballast.load_scenario("paper-estop"))


@pytest.fixture(scope="module")
def context(drive):
    return _Context(drive)


PROGRESS: list[tuple[int, int]] = []


@pytest.fixture(scope="module")
def analysis(drive):
    return analyse(drive, STOP, 60, progress=lambda done, total: PROGRESS.append((done, total)))


def test_the_triggers_report_their_progress_once_per_response(analysis):
    """Every trigger of every response counted once (from worker threads): 1, 2, ... up to
    the rows of estop.csv."""
    assert [d for d, _ in PROGRESS] == list(range(1, len(analysis.rows) + 1))
    assert {t for _, t in PROGRESS} == {len(analysis.rows)}


# -- the brake ------------------------------------------------------------------------------
@pytest.mark.parametrize("v0, a0", [(2.0, 2.0), (2.0, 0.0), (1.0, -2.0), (0.2, -1.0), (0.05, 1.5)])
def test_the_brake_stops_at_rest_within_its_deceleration_and_jerk(v0, a0):
    """From any (speed, acceleration) the brake's profile ends at zero speed and zero
    acceleration, never decelerates harder than decel nor changes it faster than jerk, and
    its speed change is the integral of its acceleration (checked against the closed form's
    own samples by the trapezoid rule)."""
    brake = Brake(3.0, 30.0)
    profile = brake_profile(v0, a0, brake)
    tau = np.linspace(0.0, profile.duration, 20001)
    s, v, a = brake_state(profile, v0, a0, tau)
    assert v[-1] == pytest.approx(0.0, abs=1e-9) and a[-1] == pytest.approx(0.0, abs=1e-9)
    assert a.min() >= -3.0 - 1e-9
    jerk = np.diff(a) / np.diff(tau)
    assert np.abs(jerk).max() <= 30.0 + 1e-6
    dv = np.concatenate([[0.0], np.cumsum(0.5 * (a[1:] + a[:-1]) * np.diff(tau))])
    np.testing.assert_allclose(v, v0 + dv, atol=1e-6)
    ds = np.concatenate([[0.0], np.cumsum(0.5 * (v[1:] + v[:-1]) * np.diff(tau))])
    np.testing.assert_allclose(s, ds, atol=1e-6)


def test_a_long_brake_holds_its_deceleration_for_the_speed_left():
    """From 2 m/s, accelerating at 2 m/s², braking at 4 m/s² with 30 m/s³: ramps of
    (2 + 4)/30 and 4/30 s, and a hold that takes the speed left, (v₁ − D²/(2J)) / D."""
    profile = brake_profile(2.0, 2.0, Brake(4.0, 30.0))
    t1, t3 = 6.0 / 30.0, 4.0 / 30.0
    v1 = 2.0 + (16.0 - 4.0) / -60.0
    np.testing.assert_allclose(profile.durations, [t1, (v1 - 16.0 / 60.0) / 4.0, t3])


# -- the responses -------------------------------------------------------------------------
def test_the_braked_drive_is_the_drive_until_the_trigger_bit_for_bit(drive, context):
    fr = frozen_response(context, 2.0, STOP)
    k = fr.trigger
    np.testing.assert_array_equal(fr.motion.position[:k + 1], drive.position[:k + 1])
    np.testing.assert_array_equal(fr.motion.yaw[:k + 1], drive.yaw[:k + 1])


def test_the_reactive_arm_is_causal_bit_for_bit(drive, context):
    """Before t_k + latency its joints are the drive's, bit for bit; a different brake after
    t_k changes nothing before then."""
    a = react(drive, 2.0, Brake(4.0, 30.0), 0.02, context)
    b = react(drive, 2.0, Brake(2.5, 15.0), 0.02, context)
    r = a.switch
    assert r == a.trigger + 20
    np.testing.assert_array_equal(a.q[:r + 1], drive.q[:r + 1])
    np.testing.assert_array_equal(a.q[:r + 1], b.q[:r + 1])
    assert not np.array_equal(a.q[r + 1:r + 200], b.q[r + 1:r + 200])


def test_the_reactive_arm_starts_from_its_state_and_ends_at_rest(drive, context):
    """Continuous in angle and rate at the switch (its first steps are the drive's rate within
    what the brake's acceleration adds in one step), at rest at the end, within limits."""
    resp = react(drive, 1.6, STOP.brake, STOP.latency, context)
    r, dt = resp.switch, drive.dt
    rate_before = (resp.q[r] - resp.q[r - 1]) / dt
    rate_after = (resp.q[r + 1] - resp.q[r]) / dt
    accel = np.abs(np.diff(resp.q[r - 50:r], 2, axis=0)).max() / dt**2 + 50.0
    assert np.abs(rate_after - rate_before).max() <= accel * dt  # [rad/s]
    tail = resp.q[-50:]
    assert np.abs(np.diff(tail, axis=0)).max() / dt < 1e-3  # [rad/s]: at rest
    lo, hi = drive.model.limits[:, 0], drive.model.limits[:, 1]
    assert (resp.q >= lo - 1e-12).all() and (resp.q <= hi + 1e-12).all()


def test_the_step_wise_controller_equals_react(drive, context):
    """Driven sample by sample with the braked vehicle's measured poses and, when the signal
    arrives, its measured arc length, speed and acceleration, the controller's joints equal
    react's."""
    t_trigger = 2.3
    resp = react(drive, t_trigger, STOP.brake, STOP.latency, context)
    k, r = resp.trigger, resp.switch
    state = measured_state(context, k, r, STOP.brake)
    # the odometry's arc length is the distance driven: recomputed from the poses here
    driven = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(resp.motion.position,
                                                                     axis=0), axis=1))])
    assert state[0] == pytest.approx(driven[r], abs=1e-6)
    arm = ReactiveArm(drive, STOP.brake, context)
    out = []
    poses = np.column_stack([resp.motion.position, resp.motion.yaw])
    for i in range(len(resp.motion.t)):
        out.append(arm.step(poses[i], stop=i >= r, state=state if i == r else None,
                            samples=len(resp.motion.t)))
    np.testing.assert_allclose(np.array(out), resp.q, atol=1e-9)


@pytest.mark.parametrize("name", ["frozen", "reactive", "planned"])
def test_each_response_zmp_is_recomputed_from_its_plan_csv_within_1_mm(tmp_path, drive,
                                                                       analysis, name):
    """Each response at its worst trigger, written as plan.csv, recomputed independently
    (tests/reference.py: its own kinematics, central differences of the braked pose, the
    planner's stencil, so that a step in acceleration is compared sample for sample): within
    1 mm (the frozen arm's 2 samples at the trigger left out)."""
    from ballast.estop.analysis import write_estop

    write_estop(analysis, drive, tmp_path / "out", figures=False)
    cols = read_plan_csv(tmp_path / "out" / "worst" / name / "plan.csv")
    _, zmp = zmp_from_columns(BUILTIN.joinpath("paper-estop.toml").read_text(), cols,
                              stencil="central")
    got = np.column_stack([cols["zmp_x"], cols["zmp_y"]])
    resp = analysis.worst[name]
    keep = np.ones(len(got), dtype=bool)
    keep[:2], keep[-2:] = False, False
    if name == "frozen":  # the 2 samples around the trigger carry the arm's stop
        keep[resp.trigger:resp.trigger + 2] = False
    assert np.abs(zmp - got)[keep].max() < 1e-3
    summary = json.loads((tmp_path / "out" / "worst" / name / "summary.json").read_text())
    assert summary["estop"]["response"] == name


def test_reactive_is_at_least_frozen_except_in_its_latency_window(drive, analysis):
    """At every trigger the reactive arm is at least as stable as the frozen one, or else
    its least stable moment lies within [t_k, t_k + latency], where by causality it is still
    the drive's arm (the frozen arm stops at t_k, with no latency)."""
    ctx = _Context(drive)
    frozen = {r["t_trigger"]: r["min_degree"] for r in analysis.rows if r["response"] == "frozen"}
    for row in analysis.rows:
        if row["response"] != "reactive" or row["min_degree"] >= frozen[row["t_trigger"]] - 1e-9:
            continue
        resp = react(drive, row["t_trigger"], STOP.brake, STOP.latency, ctx)
        judged = resp.degree.copy()
        judged[:resp.trigger] = np.inf
        assert resp.trigger <= int(np.argmin(judged)) <= resp.switch


def test_paper_estop_frozen_tips_reactive_and_planned_do_not(analysis):
    s = analysis.summary()["responses"]
    assert s["frozen"]["tipped"] and not s["reactive"]["tipped"] and not s["planned"]["tipped"]
    tips = sum(r["tipped"] for r in analysis.rows if r["response"] == "frozen")
    assert 0 < tips < 60  # not at every trigger time: at the drive's ends it survives
    assert s["planned"]["min_degree"] >= s["reactive"]["min_degree"]


@pytest.mark.parametrize("name, triggers", [("paper-estop", None), ("tiago-estop", 12)])
def test_the_planned_response_is_never_less_stable_than_the_frozen_arm(name, triggers,
                                                                       analysis):
    """The oracle knows the stop in advance: it can always hold the arm at the trigger, as
    the frozen arm does; each trigger's planned minimum degree is at least the frozen one's
    (on TIAGo the braked drive's plan alone was below it at most triggers: -0.3211 against
    -0.3203 at 1.541 s)."""
    if triggers is None:
        rows = analysis.rows
    else:
        plan = ballast.plan(ballast.load_scenario(name))
        rows = analyse(plan, EStop(3.0, 30.0, 0.05), triggers,
                       responses=("frozen", "planned")).rows
    frozen = {r["t_trigger"]: r["min_degree"] for r in rows if r["response"] == "frozen"}
    planned = {r["t_trigger"]: r["min_degree"] for r in rows if r["response"] == "planned"}
    assert planned.keys() == frozen.keys() and len(planned) > 5
    assert all(planned[t] >= frozen[t] for t in frozen), \
        [(t, frozen[t], planned[t]) for t in frozen if planned[t] < frozen[t]]


def test_triggers_lie_inside_the_moving_part(drive):
    t = trigger_times(drive, 60)
    assert len(t) == 60 and t.min() > 1.0 and t.max() < 1.0 + drive.motion_time
    np.testing.assert_allclose(t / drive.dt, np.round(t / drive.dt), atol=1e-9)


@pytest.mark.parametrize("name", ["frozen", "reactive"])
def test_find_decel_is_tight(drive, name):
    """The hardest tip-free deceleration is tip-free at every trigger, and 2 % more tips at
    some trigger (12 triggers here, to keep the suite short)."""
    times = trigger_times(drive, 12)
    ctx = _Context(drive)
    found = hardest_decel(drive, STOP, times, name, context=ctx)
    assert math.isfinite(found)

    def tips(decel):
        return any(r["tipped"] for r in analyse(drive, EStop(decel, STOP.jerk, STOP.latency),
                                                times, responses=(name,)).rows)

    assert not tips(found)
    assert tips(1.02 * found)


# -- the command ---------------------------------------------------------------------------
def test_estop_command_writes_its_files_and_exits_0_when_the_reactive_arm_holds(tmp_path,
                                                                                capsys):
    code = main(["estop", "paper-estop", "--triggers", "8", "--out", str(tmp_path / "e")])
    assert code == 0
    rows = (tmp_path / "e" / "estop.csv").read_text().splitlines()
    assert rows[0] == ("t_trigger,response,min_degree,max_outside_valid,max_outside_stable,"
                       "tipped,joint_limit")
    assert len(rows) == 1 + 3 * 8
    s = json.loads((tmp_path / "e" / "estop.json").read_text())
    assert s["decel"] == 4.0 and s["triggers"] == 8 and set(s["responses"]) == {
        "frozen", "reactive", "planned"}
    assert (tmp_path / "e" / "figures" / "estop.png").stat().st_size > 10_000
    for name in ("frozen", "reactive", "planned"):
        assert (tmp_path / "e" / "worst" / name / "plan.csv").is_file()


def test_estop_at_writes_each_response_and_exits_3_when_the_reactive_arm_tips(tmp_path):
    code = main(["estop", "paper-estop", "--at", "2.0", "--decel", "8", "--latency", "0.1",
                 "--out", str(tmp_path / "e")])
    s = json.loads((tmp_path / "e" / "estop.json").read_text())
    assert s["triggers"] == 1
    assert code == (3 if s["responses"]["reactive"]["tipped"] else 0)
    assert s["responses"]["reactive"]["tipped"]
    for name in ("frozen", "reactive", "planned"):
        assert (tmp_path / "e" / name / "plan.csv").is_file()


@pytest.mark.parametrize("args, key", [
    (["--decel", "0"], "--decel"), (["--decel", "-1"], "--decel"), (["--jerk", "0"], "--jerk"),
    (["--latency", "10"], "--latency"), (["--triggers", "0"], "--triggers"),
    (["--at", "0.5"], "--at"), (["--at", "9"], "--at"),
])
def test_bad_estop_input_is_one_line_naming_the_flag(tmp_path, capsys, args, key):
    code = main(["estop", "paper-estop", *args, "--out", str(tmp_path / "e")])
    err = capsys.readouterr().err.strip()
    assert code == 2 and key in err and "\n" not in err, err
    assert not (tmp_path / "e").exists()


def test_a_bad_estop_section_is_one_line_naming_the_key(tmp_path, capsys):
    data = tomllib.loads(BUILTIN.joinpath("paper-estop.toml").read_text())
    data["estop"]["jerk"] = -3.0
    (tmp_path / "s.toml").write_text(dumps(data))
    code = main(["estop", str(tmp_path / "s.toml"), "--out", str(tmp_path / "e")])
    err = capsys.readouterr().err.strip()
    assert code == 2 and "estop.jerk" in err and "\n" not in err


def test_plan_accepts_an_estop_section_and_leaves_it(tmp_path):
    assert main(["plan", "paper-estop", "--out", str(tmp_path / "p"), "--no-figures"]) == 0


def test_planned_response_is_a_compensated_plan_of_the_braked_drive(context):
    """The oracle's ZMP stays in the valid region through the stop (it knows it in advance)."""
    resp = planned_response(context, 1.8, STOP)
    assert resp.measures["max_outside_valid"] < 1e-3
