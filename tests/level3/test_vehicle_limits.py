"""Level 3 on tasks nobody tuned it for (issue 30): the vehicle's limits are hard, a
holonomic base holds its heading, the rigid carry's heading holds at rest, and a plan is
judged by its own ZMP. Every drive is recomputed here from plan.csv by finite
differences, along and across the vehicle's own path (SPEC §12)."""

from __future__ import annotations

import copy
import math
import tomllib
from importlib import resources

import numpy as np
import pytest
from reference import particles_vehicle
from toml_writer import dumps

import ballast
from ballast.output.io import read_plan_csv, write_plan

BUILTIN = resources.files("ballast.scenario").joinpath("builtin")
SLACK = 1.01  # the 1 % on a finite-difference peak


def _tray_carry() -> dict:
    return tomllib.loads(BUILTIN.joinpath("tray-carry.toml").read_text())


def _corner(holonomic: bool, radius: float = 0.05) -> dict:
    """The tray-carry robot carrying its tray 2 m, around a 90° corner of (almost) no
    radius, then 1.5 m: the endpoint stops in the corner (its lateral limit at that
    radius), the vehicle may not."""
    sc = _tray_carry()
    x0, z = sc["task"]["waypoints"][0][0], sc["task"]["waypoints"][0][2]
    sc["name"] = "corner"
    sc["task"].update(waypoints=[[x0, 0.0, z], [x0 + 2.0, 0.0, z], [x0 + 2.0, 1.5, z]],
                      corner_radius=radius, max_speed=1.0, max_accel=1.5, max_jerk=10.0,
                      max_lateral_accel=1.0)
    sc["motion"] = {"kind": "derived", "max_speed": 1.5, "max_accel": 2.5, "max_jerk": 25.0,
                    "max_lateral_accel": 2.5, "max_yaw_rate": 90.0, "holonomic": holonomic}
    sc["solver"] = {"dt": 0.01, "rest": 1.0}
    return sc


def _plan(sc: dict, tmp_path, name: str):
    path = tmp_path / f"{name}.toml"
    path.write_text(dumps(sc))
    plan = ballast.plan(ballast.load_scenario(path))
    out = write_plan(plan, tmp_path / name, figures=False)
    return plan, read_plan_csv(out / "plan.csv")


def _drive(cols, holonomic: bool) -> dict[str, np.ndarray]:
    """The vehicle's drive from plan.csv's x, y, yaw, along and across its own path: a
    differential drive's heading (it moves along it), a holonomic base's velocity where it
    moves faster than 5 cm/s (its heading where it creeps). A holonomic base's jerk is the
    whole jerk vector's size, |ȧ|: it bounds the jerk along any path, also where the path's
    direction is not defined (a stop in a sharp corner)."""
    t = cols["t"]
    dt = t[1] - t[0]
    xy = np.column_stack([cols["x"], cols["y"]])
    v = np.gradient(xy, dt, axis=0)
    a = np.gradient(v, dt, axis=0)
    speed = np.hypot(v[:, 0], v[:, 1])
    heading = np.column_stack([np.cos(cols["yaw"]), np.sin(cols["yaw"])])
    moving = (speed > 0.05)[:, None] if holonomic else np.zeros((len(t), 1), dtype=bool)
    tangent = np.where(moving, v / np.maximum(speed, 1e-12)[:, None], heading)
    along = np.einsum("ij,ij->i", a, tangent)
    return {"speed": np.abs(np.einsum("ij,ij->i", v, tangent)), "accel": along, "braking": -along,
            "jerk": np.hypot(*np.gradient(a, dt, axis=0).T) if holonomic
            else np.abs(np.gradient(along, dt)),
            "lateral": np.abs(tangent[:, 0] * a[:, 1] - tangent[:, 1] * a[:, 0]),
            "yaw_rate": np.degrees(np.abs(np.gradient(np.unwrap(cols["yaw"]), dt))),
            "sideways": np.abs(-heading[:, 1] * v[:, 0] + heading[:, 0] * v[:, 1])}


def _bounds(motion: dict) -> dict[str, float]:
    return {"speed": motion["max_speed"], "accel": motion["max_accel"],
            "braking": motion.get("max_decel", motion["max_accel"]),
            "jerk": motion["max_jerk"],
            "lateral": motion.get("max_lateral_accel", motion["max_accel"]),
            "yaw_rate": motion.get("max_yaw_rate", math.inf)}


def test_a_holonomic_base_carries_its_endpoint_around_a_sharp_corner_within_every_limit(
        tmp_path):
    sc = _corner(holonomic=True)
    plan, cols = _plan(sc, tmp_path, "holonomic")
    drive = _drive(cols, holonomic=True)
    for name, bound in _bounds(sc["motion"]).items():
        assert drive[name].max() <= bound * SLACK, (name, drive[name].max(), bound)
    assert plan.feasible, [s.as_dict() for s in plan.spans]
    assert np.ptp(cols["yaw"]) < 1e-12  # its heading held through the corner
    task = np.column_stack([cols["task_x"], cols["task_y"], cols["task_z"]])
    ee = np.column_stack([cols["ee_world_x"], cols["ee_world_y"], cols["ee_world_z"]])
    assert np.linalg.norm(ee - task, axis=1).max() <= sc["task"]["tolerance"]


@pytest.mark.parametrize("yaw_rate", [90.0, 40.0])
def test_a_differential_drive_keeps_its_limits_or_says_which_and_by_how_much(tmp_path,
                                                                             yaw_rate):
    """The same corner for a differential drive: it must turn where its endpoint does.
    Every limit its drive breaks (by finite differences) is a vehicle_limit span naming
    that limit and its peak; none is broken silently. At 40°/s it cannot turn in time: the
    plan is still a drive it can do (along its heading), not the rigid carry, which would
    move sideways."""
    sc = _corner(holonomic=False)
    sc["motion"]["max_yaw_rate"] = yaw_rate
    plan, cols = _plan(sc, tmp_path, "differential")
    drive = _drive(cols, holonomic=False)
    names = {"speed": "speed", "accel": "acceleration", "braking": "braking", "jerk": "jerk",
             "lateral": "lateral acceleration", "yaw_rate": "yaw rate"}
    spans = [s for s in plan.spans if s.reason == "vehicle_limit"]
    for key, bound in _bounds(sc["motion"]).items():
        peak = drive[key].max()
        if peak <= bound * SLACK:
            continue
        named = [s for s in spans if f"drive's {names[key]} exceeds" in s.detail]
        assert named, (key, peak, bound)
        said = max(float(s.detail.rsplit("up to ", 1)[1].rstrip(")")) for s in named)
        assert said == pytest.approx(peak, rel=0.02)
    assert plan.feasible == (not plan.spans)
    assert drive["sideways"].max() < 1e-3
    assert plan.carry.chosen != "rigid"


def test_at_rest_the_rigid_carry_holds_its_heading_and_its_zmp_is_the_static_one(tmp_path):
    """A world task at rest for 2 s at both ends: there, the rigid carry's heading is
    constant and its ZMP (zmp_free) is the robot's static ZMP, Σ m x̄ / M (1e-9 m)."""
    sc = _corner(holonomic=False, radius=0.3)
    sc["solver"]["rest"] = 2.0
    plan, cols = _plan(sc, tmp_path, "rest")
    rest = (cols["t"] < 2.0 - 1e-9) | (cols["t"] > cols["t"][-1] - 2.0 + 1e-9)
    first, last = cols["t"] < 2.0 - 1e-9, cols["t"] > cols["t"][-1] - 2.0 + 1e-9
    assert np.ptp(cols["yaw_free"][first]) < 1e-12 and np.ptp(cols["yaw_free"][last]) < 1e-12
    masses, p = particles_vehicle(sc, np.zeros((1, 4)) + np.radians(
        [j["initial"] for j in sc["arm"]["joints"]]))
    static = (masses @ p[0])[:2] / masses.sum()
    zmp_free = np.column_stack([cols["zmp_free_x"], cols["zmp_free_y"]])
    assert np.abs(zmp_free[rest] - static).max() < 1e-9
    assert plan.summary()["min_degree_rigid"] > -1.0  # a physical ZMP, not metres away


def test_feasibility_is_the_plans_own_not_its_rigid_carrys(tmp_path):
    """tray-carry: its rigid carry leaves the valid region and breaks the vehicle's lateral
    limit (summary.json's rigid block says so); the derived plan's own ZMP, recomputed from
    plan.csv, stays in the valid region and its limits hold: it is feasible, and `ballast
    plan` exits 0."""
    import json

    from reference import zmp_from_columns

    from ballast.cli import main

    out = tmp_path / "run"
    assert main(["plan", "tray-carry", "--out", str(out), "--no-figures"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    cols = read_plan_csv(out / "plan.csv")
    assert summary["feasible"] and summary["spans"] == []
    assert summary["rigid"]["feasible"] is False
    assert {s["reason"] for s in summary["rigid"]["spans"]} >= {"vehicle_limit"}
    plan = ballast.plan(ballast.load_scenario("tray-carry"))
    zmp_free = np.column_stack([cols["zmp_free_x"], cols["zmp_free_y"]])
    assert not plan.regions.valid.contains(zmp_free).all()
    _, zmp = zmp_from_columns(BUILTIN.joinpath("tray-carry.toml").read_text(), cols)
    assert plan.regions.valid.contains(zmp[2:-2], tol=1e-3).all()
    drive = _drive(cols, holonomic=False)
    for name, bound in _bounds(tomllib.loads(
            BUILTIN.joinpath("tray-carry.toml").read_text())["motion"]).items():
        assert drive[name][2:-2].max() <= bound * SLACK, name


def test_a_baseline_beyond_the_prohibitive_boundary_is_the_baselines_not_a_derived_plans():
    """The planner's core handed a baseline whose ZMP is 1 m outside the support (beyond the
    prohibitive boundary everywhere): with the paper's drive given, the plan has the
    baseline's prohibitive spans; with the same drive derived (level 3), it is judged by its
    own ZMP (the frozen arm's, valid on the paper's drive until it brakes) alone."""
    from dataclasses import replace

    from ballast.planner.core import plan_motion
    from ballast.planner.problem import Baseline, build_drive, build_setting, frozen_baseline

    sc = ballast.load_scenario("paper")
    setting = build_setting(sc)
    drive = build_drive(sc, setting)
    frozen = frozen_baseline(setting, drive)
    far = Baseline(zmp=frozen.zmp + [1.0, 0.0], kinematics=frozen.kinematics, motion=frozen.motion)
    given = plan_motion(setting, drive, baseline=far, balance=False)
    derived = plan_motion(setting, replace(drive, derived=True), baseline=far, balance=False)
    assert "prohibitive" in {s.reason for s in given.spans}
    assert not {"prohibitive", "correction"} & {s.reason for s in derived.spans}
    outside = ~setting.regions.valid.contains(derived.zmp, tol=setting.tolerance)
    assert {s.reason for s in derived.spans} == ({"outside_valid"} if outside.any() else set())


def test_spans_closer_than_50_ms_are_one_and_the_terminal_lists_ten():
    from rich.console import Console

    from ballast.cli import _spans_table
    from ballast.spans import MERGE_GAP, mask_spans

    t = np.arange(0.0, 2.0, 0.002)
    mask = (np.arange(len(t)) % 10) < 3  # 6 ms on, 14 ms off: one stretch of 2 s
    mask[500:] = False
    mask[600:603] = True  # 200 ms later: a second span
    spans = mask_spans("slip", mask, t, lambda a, b: f"{a}-{b}")
    assert MERGE_GAP == 0.05
    assert [(s.t_start, s.t_end) for s in spans] == [(0.0, t[492]), (t[600], t[602])]
    assert spans[0].detail == "0-492"
    many = [{"reason": "slip", "t_start": float(i), "t_end": float(i) + 0.01,
             "detail": "x"} for i in range(25)]
    console = Console(width=120, record=True)
    console.print(_spans_table(many, 0.002))
    text = console.export_text()
    assert text.count("slip") == 10 and "15 more spans" in text


def test_the_built_in_carries_keep_their_stability():
    """tray-carry and tiago-push: minimum degree within 0.01 of before the redesign of level
    3 (0.5015 and 0.3813) or better, and feasible."""
    for name, before in (("tray-carry", 0.5015), ("tiago-push", 0.3813)):
        if name == "tiago-push":
            pytest.importorskip("pinocchio", reason="needs the 'urdf' extra")
        plan = ballast.plan(ballast.load_scenario(name))
        assert plan.feasible, (name, [s.as_dict() for s in plan.spans])
        assert float(plan.degree.min()) >= before - 0.01, name


def test_the_force_changes_nothing_of_the_limits(tmp_path):
    """The crane of issue 30: holonomic, a 30° turn, the endpoint's own 1.5 m/s² and
    10 m/s³, a 20 N force on it; the vehicle's 2.5 m/s² (lateral too) and 25 m/s³ hold."""
    sc = _tray_carry()
    x0, z = sc["task"]["waypoints"][0][0], sc["task"]["waypoints"][0][2]
    turn = math.radians(30.0)
    sc["task"].update(waypoints=[[x0, 0.0, z], [x0 + 2.0, 0.0, z],
                                 [x0 + 2.0 + 2.0 * math.cos(turn), 2.0 * math.sin(turn), z]],
                      corner_radius=0.3, max_speed=1.0, max_accel=1.5, max_jerk=10.0)
    sc["motion"] = {"kind": "derived", "max_speed": 1.5, "max_accel": 2.5, "max_jerk": 25.0,
                    "max_lateral_accel": 2.5, "holonomic": True}
    sc["force"] = {"frame": "world", "value": [-20.0, 0.0, 0.0]}
    plan, cols = _plan(copy.deepcopy(sc), tmp_path, "crane")
    drive = _drive(cols, holonomic=True)
    for name, bound in _bounds(sc["motion"]).items():
        assert drive[name].max() <= bound * SLACK, (name, drive[name].max(), bound)
    assert not [s for s in plan.spans if s.reason == "vehicle_limit"]
