"""End-to-end plans: the paper's claims, and independent re-computation from plan.csv."""

from importlib import resources
from pathlib import Path

import numpy as np
import pytest
from reference import zmp_from_columns

import ballast
from ballast.output.io import read_plan_csv, write_plan

HERE = Path(__file__).parents[1]  # tests/
BUILTIN = ["paper", "emergency-stop", "bend"]
OTHERS = sorted((HERE / "scenarios").glob("*.toml"))


def _text(name_or_path) -> str:
    if isinstance(name_or_path, Path):
        return name_or_path.read_text()
    return resources.files("ballast.scenario").joinpath("builtin",
        f"{name_or_path}.toml").read_text()


@pytest.fixture(scope="module", params=BUILTIN + OTHERS, ids=lambda p: getattr(p, "stem", p))
def planned(request, tmp_path_factory):
    sc = ballast.load_scenario(request.param)
    plan = ballast.plan(sc)
    out = write_plan(plan, tmp_path_factory.mktemp("plan"), figures=False)
    return sc, plan, read_plan_csv(out / "plan.csv"), _text(request.param)


def test_plan_converges_within_tolerance(planned):
    sc, plan, _, _ = planned
    assert plan.converged
    assert plan.residual <= sc.solver.tolerance
    assert plan.feasible, plan.spans


def test_achieved_zmp_stays_in_the_valid_region(planned):
    sc, plan, _, _ = planned
    assert plan.regions.valid.contains(plan.zmp, tol=sc.solver.tolerance).all()
    # the valid region is the set at least r inside: D >= r / s_max
    r, s_max = plan.regions.safety_room, plan.regions.stable.inradius
    assert plan.degree.min() >= (r - sc.solver.tolerance) / s_max


def test_joints_stay_within_their_limits(planned):
    sc, plan, _, _ = planned
    lo = np.radians([j.limits[0] for j in sc.arm.joints])
    hi = np.radians([j.limits[1] for j in sc.arm.joints])
    assert np.all(plan.q >= lo) and np.all(plan.q <= hi)


def test_zmp_recomputed_from_csv_by_finite_differences_matches_the_columns(planned):
    _, plan, cols, text = planned
    endpoint, zmp = zmp_from_columns(text, cols)
    np.testing.assert_allclose(endpoint, np.column_stack([cols["ee_x"], cols["ee_y"],
                                                          cols["ee_z"]]), atol=1e-9)
    assert np.abs(zmp - np.column_stack([cols["zmp_x"], cols["zmp_y"]])).max() < 1e-3
    # away from the ends, where np.gradient is one-sided, the two stencils differ only at
    # the jerk steps of the S-curve (by about j dt Σmz / (4 M g) ~ 6e-5 m)
    inner = slice(3, -3)
    assert np.abs(zmp[inner] - plan.zmp[inner]).max() < 3e-4
    # with the 3-point stencil the plan itself uses, the independent kinematics agree exactly
    _, zmp3 = zmp_from_columns(text, cols, stencil="central")
    assert np.abs(zmp3[inner] - plan.zmp[inner]).max() < 1e-7


def test_frozen_arm_zmp_recomputed_from_csv_matches_zmp_free(planned):
    sc, plan, cols, text = planned
    frozen = dict(cols)
    for j in sc.arm.joints:
        frozen[f"q_{j.name}"] = np.full_like(cols["t"], np.radians(j.initial))
    _, zmp_free = zmp_from_columns(text, frozen)
    # np.gradient twice is a 5-point-wide stencil: it differs from the 3-point one only at
    # the S-curve's jerk steps, by about j dt Σmz / (4 M g)
    np.testing.assert_allclose(zmp_free[3:-3], plan.zmp_free[3:-3], atol=3e-4)


def test_csv_columns_follow_the_spec_order(planned):
    sc, _, cols, _ = planned
    names = list(cols)
    q = [f"q_{j.name}" for j in sc.arm.joints]
    assert names[: 4 + len(q)] == ["t", "x", "y", "yaw", *q]
    spec = ["ee_x", "ee_y", "ee_z", "zmp_free_x", "zmp_free_y", "zmp_target_x",
            "zmp_target_y", "zmp_x", "zmp_y", "degree_free", "degree"]
    assert names[4 + len(q):4 + len(q) + len(spec)] == spec
    # SPEC §14's columns follow ("more may follow")
    loads = [f"load_{i}" for i in range(len(sc.vehicle.support))]
    assert names[4 + len(q) + len(spec):] == [
        "required_friction", *loads, *(f"qd_{j.name}" for j in sc.arm.joints),
        *(f"effort_{j.name}" for j in sc.arm.joints), "force_angle_free", "force_angle"]


def test_vehicle_pose_in_the_plan_follows_the_given_motion(planned):
    sc, plan, cols, _ = planned
    start, goal = ((sc.motion.start, sc.motion.goal) if sc.motion.kind == "s-curve"
                   else (sc.motion.waypoints[0], sc.motion.waypoints[-1]))
    np.testing.assert_allclose([cols["x"][0], cols["y"][0]], start, atol=1e-12)
    np.testing.assert_allclose([cols["x"][-1], cols["y"][-1]], goal, atol=1e-6)
    speed = np.hypot(np.gradient(cols["x"], cols["t"]), np.gradient(cols["y"], cols["t"]))
    assert speed.max() <= sc.motion.max_speed * (1 + 1e-6)


def test_paper_uncorrected_zmp_peaks_near_0_23_while_braking(paper_plan):
    peak = int(np.argmax(paper_plan.zmp_free[:, 0]))
    assert paper_plan.zmp_free[peak, 0] == pytest.approx(0.23, abs=0.005)
    assert paper_plan.path_accel[peak] < 0  # braking
    # outside the valid region, inside the stable region (SPEC §5)
    assert not paper_plan.regions.valid.contains(paper_plan.zmp_free[peak:peak + 1])[0]
    assert paper_plan.regions.stable.contains(paper_plan.zmp_free).all()


def test_emergency_stop_frozen_zmp_leaves_the_stable_region_and_the_plan_recovers(
        emergency_plan):
    assert emergency_plan.degree_free.min() < 0  # like the paper's point S
    assert not emergency_plan.regions.stable.contains(emergency_plan.zmp_free).all()
    assert emergency_plan.feasible
    assert emergency_plan.degree.min() >= 0.5 - 1e-4 / 0.2


def test_compensation_moves_the_arm_backward_while_braking(paper_plan):
    peak = int(np.argmax(paper_plan.zmp_free[:, 0]))
    assert paper_plan.endpoint[peak, 0] < paper_plan.endpoint_free[0] - 0.02


def test_moved_path_runs_from_outside_to_inside_the_valid_region(emergency_plan):
    path = emergency_plan.moved_path
    reg = emergency_plan.regions
    assert not reg.stable.contains(path[:1])[0]  # S outside the stable region
    assert reg.valid.contains(path[-1:], tol=1e-12)[0]  # G inside the valid region
    assert np.all(np.diff(reg.degree(path)) > 0)  # every step raises the stability degree


def test_plan_without_needed_correction_keeps_the_arm_frozen(paper_toml):
    text = paper_toml.replace("max_accel = 2.0", "max_accel = 0.5")
    sc = ballast.scenario_from_dict(__import__("tomllib").loads(text))
    plan = ballast.plan(sc)
    assert not np.any(plan.zmp_target != plan.zmp_free)
    np.testing.assert_allclose(plan.q, np.broadcast_to(np.radians([0, 45]), plan.q.shape),
                               atol=1e-9)
