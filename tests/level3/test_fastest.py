"""Level 3 (SPEC §10): the fastest drive the arm can stabilise, and its baselines."""

from __future__ import annotations

import tomllib
from importlib import resources

import numpy as np
import pytest
from reference import G, particles_vehicle, zmp_from_columns

pytest.importorskip("toppra", reason="needs the 'fastest' extra")

import ballast  # noqa: E402
from ballast.level3.fastest import _with_limits, frozen_toppra  # noqa: E402
from ballast.output.io import read_plan_csv, write_plan  # noqa: E402


def _text(name: str) -> str:
    return resources.files("ballast.scenario").joinpath("builtin", f"{name}.toml").read_text()


TRIED: list[tuple[int, None]] = []


@pytest.fixture(scope="module")
def fast(tmp_path_factory):
    sc = ballast.load_scenario("paper-fast")
    plan = ballast.plan(sc, progress=lambda done, total: TRIED.append((done, total)))
    out = write_plan(plan, tmp_path_factory.mktemp("fast"), figures=False)
    return sc, plan, read_plan_csv(out / "plan.csv")


def test_the_search_counts_every_drive_it_tries_with_no_total_known(fast):
    """Both searches' drives counted one by one; as many as it planned at most (a cached
    drive is tried without a plan, a plan is never made without a try)."""
    _, plan, _ = fast
    assert [d for d, _ in TRIED] == list(range(1, len(TRIED) + 1))
    assert all(total is None for _, total in TRIED)
    assert len(TRIED) >= plan.drive.outer_iterations


def test_the_fastest_plan_is_feasible_and_recomputes(fast):
    """Feasible; the ZMP recomputed from plan.csv by finite differences is within 1 mm of
    the columns and inside the valid region."""
    sc, plan, cols = fast
    assert plan.feasible, plan.spans
    _, zmp = zmp_from_columns(_text("paper-fast"), cols)
    got = np.column_stack([cols["zmp_x"], cols["zmp_y"]])
    assert np.abs(zmp - got)[2:-2].max() < 1e-3
    assert np.abs(zmp[2:-2, 0]).max() <= 0.2 + 1e-3 and np.abs(zmp[2:-2, 1]).max() <= 0.1 + 1e-3


def test_the_fastest_drive_keeps_to_the_drive_limits(fast):
    """Speed, acceleration, braking and jerk, by finite differences of the x column."""
    sc, plan, cols = fast
    m = sc.motion
    dt = cols["t"][1] - cols["t"][0]
    x = cols["x"]
    v = np.diff(x) / dt
    a = np.diff(x, 2) / dt**2
    j = np.diff(x, 3) / dt**3
    assert v.max() <= m.max_speed * (1 + 1e-6)
    assert a.max() <= m.max_accel * (1 + 1e-3) and -a.min() <= m.decel * (1 + 1e-3)
    assert np.abs(j).max() <= m.max_jerk * (1 + 1e-2)


def test_the_fastest_drive_beats_the_frozen_arms_time_optimum(fast):
    _, plan, _ = fast
    d = plan.drive
    assert d.duration <= 0.8 * d.duration_frozen_toppra
    assert d.duration_limits <= d.duration <= d.duration_frozen
    assert d.duration_frozen_toppra <= d.duration_frozen  # toppra is the frozen lower bound
    summary = plan.summary()
    for key in ("duration", "duration_limits", "duration_frozen", "duration_frozen_toppra"):
        assert summary[key] == pytest.approx(getattr(d, key))
    assert summary["fastest"]["plans"] >= 2 and summary["fastest"]["outer_iterations"] >= 1


def test_a_drive_one_percent_faster_where_stability_binds_is_infeasible(fast):
    """Scaling the binding stretch's time by 0.99 scales its accelerations by 1 / 0.99²
    (2 %, four times the search's precision):
    with the binding limit raised so (and within the drive's own), the plan fails."""
    sc, plan, _ = fast
    limits = dict(plan.drive.limits)
    own = {"accel": sc.motion.max_accel, "decel": sc.motion.decel}
    binding = [k for k in limits if limits[k] < own[k] * (1 - 1e-6)]
    assert binding == ["decel"]  # braking binds on paper-fast
    faster = {**limits, "decel": limits["decel"] / 0.99**2}
    assert faster["decel"] <= own["decel"]
    assert not ballast.plan(_with_limits(sc, faster)).feasible


def test_a_braking_plan_inside_its_joint_limits_and_on_its_target_is_feasible(tmp_path):
    """paper-fast braking at 5.5 m/s²: the loop's early iterates ask a joint beyond its
    limit, the plan it keeps does not. Its joints (plan.csv) stay inside the TOML's limits,
    and its ZMP recomputed from the columns (eqs. 1–2 written out) stays in the valid
    region: the plan is feasible, with no span (a joint limit met only on the way there is
    no reason against it)."""
    sc = ballast.load_scenario("paper-fast")
    plan = ballast.plan(_with_limits(sc, {"accel": 6.0, "decel": 5.5}))
    cols = read_plan_csv(write_plan(plan, tmp_path / "p", figures=False) / "plan.csv")
    data = tomllib.loads(_text("paper-fast"))
    for joint in data["arm"]["joints"]:
        q = np.degrees(cols[f"q_{joint['name']}"])
        lo, hi = joint["limits"]
        assert lo + 1e-6 < q.min() and q.max() < hi - 1e-6
    _, zmp = zmp_from_columns(_text("paper-fast"), cols)
    assert np.abs(zmp[2:-2, 0]).max() <= 0.2 + 1e-3 and np.abs(zmp[2:-2, 1]).max() <= 0.1 + 1e-3
    assert plan.converged and plan.feasible and plan.spans == ()


def test_the_frozen_arms_fastest_braking_is_bracketed_to_the_search_precision(fast):
    """The frozen-arm search (false position on its ZMP's distance inside the valid region):
    braking at its limit, the frozen robot's ZMP (eqs. 1–2 written out, central second
    differences of the drive) stays in the valid region; 0.5 % harder, it leaves it."""
    from ballast.motion.build import build_motion

    sc, plan, _ = fast
    data = tomllib.loads(_text("paper-fast"))
    masses, p = particles_vehicle(data, np.radians([[0.0, 45.0]]))
    p = p[0]

    def front(decel: float) -> float:
        motion = build_motion(_with_limits(sc, {**plan.drive.limits_frozen, "decel": decel}))
        x = motion.position[:, 0]
        a = np.zeros_like(x)
        a[1:-1] = (x[2:] - 2 * x[1:-1] + x[:-2]) / motion.dt**2
        zmp_x = ((masses * G) @ p[:, 0] - (masses @ p[:, 2]) * a) / (masses.sum() * G)
        return float(zmp_x.max())

    decel = plan.drive.limits_frozen["decel"]
    assert front(decel) <= 0.2 + 1e-9
    assert front(decel * 1.005) > 0.2


def test_limits_the_frozen_zmp_alone_rejects_are_those_a_plan_calls_prohibitive():
    """The search's oracle rejects paper-fast's own limits (6 m/s² braking) from the
    frozen-arm ZMP alone, making no plan; planned, those limits have a ``prohibitive`` span
    (the un-corrected ZMP beyond the prohibitive boundary |x̄| ≤ 0.4 m, recomputed here from
    the plan's columns), and 3 m/s² braking, which it plans, has none."""
    from ballast.level3.fastest import _arm_feasible
    from ballast.planner.problem import build_setting

    sc = ballast.load_scenario("paper-fast")
    setting = build_setting(sc)
    own = _with_limits(sc, {"accel": 6.0, "decel": 6.0})
    feasible, made, margins, plans = _arm_feasible(setting, own)
    assert not feasible and made is None and plans == 0 and margins["decel"] < 0.0
    p = ballast.plan(own)
    assert "prohibitive" in {s.reason for s in p.spans}
    outside = np.abs(p.zmp_free[:, 0]) >= 0.4 - 1e-12
    assert outside.any()
    feasible, made, margins, plans = _arm_feasible(setting, _with_limits(sc, {"accel": 6.0,
                                                                           "decel": 3.0}))
    assert feasible and plans == 1 and margins["decel"] > 0.0
    assert "prohibitive" not in {s.reason for s in made.spans}


def test_a_warm_start_maps_a_neighbouring_drive_by_its_phases():
    """A drive's own solution maps onto itself exactly; onto a drive with a longer motion,
    a sample at a given fraction of the motion takes the neighbour's value at that fraction,
    and the rests before and after keep their times."""
    from ballast.level3.fastest import warm_start
    from ballast.motion.build import build_motion

    sc = ballast.load_scenario("paper-fast")
    near = ballast.plan(_with_limits(sc, {"accel": 6.0, "decel": 4.0}))
    same = build_motion(_with_limits(sc, {"accel": 6.0, "decel": 4.0}))
    start = warm_start(near, same)
    q, offset = start.q, start.offset
    np.testing.assert_allclose(q, near.q, rtol=0, atol=1e-12)  # the fraction's round-off
    np.testing.assert_allclose(offset, near.zmp_reference - near.zmp_target, rtol=0, atol=1e-12)
    slower = build_motion(_with_limits(sc, {"accel": 6.0, "decel": 2.0}))
    q = warm_start(near, slower).q
    start, end = slower.motion_start, slower.motion_end
    for fraction in (0.25, 0.5, 0.9):
        i = int(np.argmin(np.abs(slower.t - (start + fraction * (end - start)))))
        f = (slower.t[i] - start) / (end - start)
        want = np.interp(start + f * near.motion_time, near.t, near.q[:, 1])
        assert q[i, 1] == pytest.approx(want, abs=1e-12)
    before = slower.t < start
    np.testing.assert_allclose(q[before, 1], np.interp(slower.t[before], near.t, near.q[:, 1]))
    after = slower.t > end + 0.1
    lag = slower.t[after] - end
    np.testing.assert_allclose(q[after, 1], np.interp(start + near.motion_time + lag, near.t,
                                                      near.q[:, 1]))


def test_the_toppra_baseline_keeps_the_frozen_zmp_valid_and_touches_its_edge():
    """Recomputed independently: the particles of the frozen robot, driven by toppra's own
    profile s(t) along the line, give a ZMP (eqs. 1–2 written out) inside the valid region,
    on its front edge while braking."""
    sc = ballast.load_scenario("paper-fast")
    data = tomllib.loads(_text("paper-fast"))
    _, t, s, v, a = frozen_toppra(sc)
    masses, p = particles_vehicle(data, np.radians([[0.0, 45.0]]))
    p = p[0]
    zmp_x = ((masses * G) @ p[:, 0] - (masses @ p[:, 2]) * a) / (masses.sum() * G)
    assert zmp_x.max() <= 0.2 + 1e-6 and zmp_x.min() >= -0.2 - 1e-6
    assert zmp_x.max() == pytest.approx(0.2, abs=1e-3)  # it binds on braking
    assert v.max() <= sc.motion.max_speed + 1e-6
    assert s[-1] == pytest.approx(3.0, abs=1e-6)


def test_when_stability_does_not_bind_the_limits_profile_stands():
    data = tomllib.loads(_text("paper-fast"))
    data["payload"]["mass"] = 0.0
    data["motion"] |= {"max_accel": 1.0, "max_decel": 1.0, "max_jerk": 5.0, "max_speed": 1.0}
    plan = ballast.plan(ballast.scenario_from_dict(data))
    assert plan.feasible
    assert plan.drive.duration == plan.drive.duration_limits
    assert plan.drive.binding == []


def test_a_path_with_a_corner_plans_fastest_and_beats_the_frozen_optimum():
    """`bend` driven fastest: feasible, within the drive's limits, and at least as fast as
    toppra's time-optimal frozen-arm drive of the same path."""
    data = tomllib.loads(_text("bend"))
    data["motion"]["fastest"] = True
    plan = ballast.plan(ballast.scenario_from_dict(data))
    assert plan.feasible, plan.spans
    d = plan.drive
    assert d.duration <= d.duration_frozen_toppra <= d.duration_frozen
    assert set(d.limits) == {"accel", "decel", "lateral"}
    assert np.abs(plan.lateral_accel).max() <= data["motion"]["max_lateral_accel"] * (1 + 1e-3)


def test_the_fastest_drive_with_friction_brakes_within_what_friction_allows():
    """paper-fast with μ = 0.6: the fastest drive the search finds needs no more friction
    than 0.6 anywhere (the slip spans are part of its feasibility)."""
    import tomllib
    from importlib import resources

    data = tomllib.loads(resources.files("ballast.scenario").joinpath(
        "builtin", "paper-fast.toml").read_text())
    data["stability"]["friction"] = 0.6
    plan = ballast.plan(ballast.scenario_from_dict(data, "pf.toml"))
    assert plan.feasible
    assert plan.summary()["max_required_friction"] <= 0.6
