"""The online stabiliser (SPEC §16): the linear step against an independent least-squares
solution and an equilibrium, causality bit for bit, continuity from the measured state, the
joint limits, the ZMP recomputed from plan.csv, a whole-drive horizon against the offline
plan, online.json against the plan.csv files of its own runs, and bad input."""

from __future__ import annotations

import json
import re
import tomllib
from dataclasses import replace
from importlib import resources

import numpy as np
import pytest
from reference import zmp_from_columns

import ballast
from ballast.cli import main
from ballast.constants import G
from ballast.motion.announced import Announcements
from ballast.online.finite_horizon import ACCEL_PRICE, TERMINAL_WEIGHT, finite_horizon_step
from ballast.online.loop import IdealPlant, horizon_samples, run_loop
from ballast.online.run import run_online
from ballast.output.io import read_plan_csv
from ballast.planner.problem import build_drive, build_setting

BUILTIN = resources.files("ballast.scenario").joinpath("builtin")


def _short(name: str, **edits: str) -> str:
    """A built-in online scenario sampled at 5 ms (and, without an announced file, whose
    times are the plan's, with 0.5 s of rest): the same physics, planned in a fraction of
    the time. ``edits``: regex → replacement on the text."""
    text = BUILTIN.joinpath(f"{name}.toml").read_text()
    text = re.sub(r"(?m)^dt = .*$", "dt = 0.005", text)
    if "announced" not in text:
        text = re.sub(r"(?m)^rest = .*$", "rest = 0.5", text)
    text = text.replace('announced = "late-brake-announced.csv"',
                        f'announced = "{BUILTIN.joinpath("late-brake-announced.csv")}"')
    for pattern, new in edits.items():
        text, count = re.subn(pattern, new, text, flags=re.M)
        assert count, pattern
    return text


@pytest.fixture(scope="module")
def paper_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("online") / "paper-short.toml"
    path.write_text(_short("paper-online").replace('name = "paper-online"',
                                                   'name = "paper-short"'))
    return path


@pytest.fixture(scope="module")
def paper_problem(paper_file):
    sc = ballast.load_scenario(paper_file)
    setting = build_setting(sc)
    return sc, setting, build_drive(sc, setting)


# ---------------------------------------------------------------- the linear step


def _dense(psi, z, dt, x1, v1, lever, a1=None):
    """The finite-horizon problem written out as one dense least-squares system (its own
    unknowns x_0 … x_L, the start as hard rows weighted heavily: position, rate, and the
    acceleration where it is given)."""
    n = len(psi)
    w = lever / G
    rows, rhs = [], []
    for i in range(1, n - 1):
        r = np.zeros(n)
        r[i - 1:i + 2] = w * np.array([z / dt**2, -2 * z / dt**2 - G, z / dt**2])
        rows.append(r)
        rhs.append(w * psi[i])
        a = np.zeros(n)
        a[i - 1:i + 2] = ACCEL_PRICE * np.array([1.0, -2.0, 1.0]) / dt**2
        rows.append(a)
        rhs.append(0.0)
    k = 1.0 / (dt * np.sqrt(G / z))
    t = np.zeros(n)
    t[-2:] = TERMINAL_WEIGHT * lever * np.array([-k, 1.0 + k])
    rows.append(t)
    rhs.append(TERMINAL_WEIGHT * lever * (-psi[-1] / G))
    big = 1e8
    p = np.zeros(n)
    p[1] = big
    rows.append(p)
    rhs.append(big * x1)
    v = np.zeros(n)
    v[[0, 2]] = big * np.array([-1.0, 1.0]) / (2 * dt)
    rows.append(v)
    rhs.append(big * v1)
    if a1 is not None:
        acc = np.zeros(n)
        acc[:3] = big * np.array([1.0, -2.0, 1.0]) / dt**2 * dt  # scaled: well conditioned
        rows.append(acc)
        rhs.append(big * a1 * dt)
    return np.linalg.lstsq(np.array(rows), np.array(rhs), rcond=None)[0]


@pytest.mark.parametrize("n", [3, 4, 5, 41])
@pytest.mark.parametrize("accel", [None, np.array([1.5, -0.7])])
def test_the_banded_step_is_the_dense_least_squares_solution(n, accel):
    rng = np.random.default_rng(n)
    psi = rng.normal(0.0, 2.0, (n, 2))
    dt, z, lever = 0.01, np.array([0.45, 0.5]), 80.0 / 160.0
    start = np.array([[0.05, -0.02], [0.3, 0.1]])
    got = finite_horizon_step(psi, z, dt, start, lever, accel)
    for j in range(2):
        want = _dense(psi[:, j], z[j], dt, start[0, j], start[1, j], lever,
                      None if accel is None else accel[j])
        np.testing.assert_allclose(got[:, j], want, atol=1e-7)
    assert np.array_equal(got[1], start[0])  # the measured position, exactly
    np.testing.assert_allclose((got[2] - got[0]) / (2 * dt), start[1], atol=1e-12)
    if accel is not None:
        np.testing.assert_allclose((got[2] - 2 * got[1] + got[0]) / dt**2, accel, atol=1e-8)


def test_a_mass_at_rest_where_it_balances_stays_there():
    """z ẍ − g x = ψ with ψ constant: x̄ = −ψ/g at rest is an equilibrium of every term."""
    psi = np.tile([[2.0, -1.0]], (161, 1))
    bar = -psi[0] / G
    x = finite_horizon_step(psi, np.array([0.5, 0.5]), 0.01, np.vstack([bar, [0.0, 0.0]]), 0.5)
    np.testing.assert_allclose(x, np.tile(bar, (161, 1)), atol=1e-9)


# ---------------------------------------------------------------- causality


def _moved_after(motion, first: int, bump: float = 0.3):
    """The same drive with its position moved (smoothly) from sample ``first`` on (already
    by a little at ``first``)."""
    s = np.clip((np.arange(len(motion.t)) - first + 1) / 200.0, 0.0, 1.0)
    shift = bump * s**3 * (10 - 15 * s + 6 * s**2)
    position = motion.position.copy()
    position[:, 1] += shift
    return replace(motion, position=position)


def test_changing_the_drive_after_t_plus_h_changes_nothing_commanded_up_to_t(paper_problem):
    """The cycle at t_k sees the drive up to t_k + H: what it commands (its own cycle's
    samples, up to the next cycle's measured state) is the same bit for bit when the drive
    changes from the first sample after t_k + H on."""
    sc, setting, drive = paper_problem
    dt, h = drive.motion.dt, 0.4
    k = int(round(1.7 / dt))  # a cycle start, mid-drive
    stride = int(round(0.01 / dt))
    first = k + horizon_samples(h, dt) + 1  # the first sample after t_k + H
    moved = _moved_after(drive.motion, first)
    assert moved.position[first, 1] != drive.motion.position[first, 1]
    assert np.array_equal(moved.position[:first], drive.motion.position[:first])
    runs = []
    for motion in (drive.motion, moved):
        d = replace(drive, motion=motion)
        runs.append(run_loop(setting, d, Announcements.of(motion), horizon=h, rate=100.0))
    a, b = runs
    assert np.array_equal(a.q[:k + stride + 1], b.q[:k + stride + 1])
    assert np.abs(a.q - b.q).max() > 1e-4  # the change did reach the arm later


@pytest.fixture(scope="module")
def late_problem(tmp_path_factory):
    path = tmp_path_factory.mktemp("online") / "late-short.toml"
    path.write_text(_short("late-brake").replace('name = "late-brake"', 'name = "late-short"'))
    sc = ballast.load_scenario(path)
    setting = build_setting(sc)
    return path, sc, setting, build_drive(sc, setting)


def test_an_announcement_made_after_t_changes_nothing_commanded_up_to_t(late_problem):
    """The late brake, revealed at 2.7 s, against the same executed drive revealed at 3.0 s:
    the two agree on everything commanded up to 2.7 s, bit for bit."""
    from ballast.online.run import announcements_of

    _, sc, setting, drive = late_problem
    early = announcements_of(sc, drive)
    late = replace(early, reveal=3.0)
    a, b = (run_loop(setting, drive, ann, horizon=1.6, rate=100.0) for ann in (early, late))
    k = int(round(2.7 / drive.motion.dt))
    assert np.array_equal(a.q[:k + 1], b.q[:k + 1])
    assert np.abs(a.q - b.q).max() > 1e-3


# ---------------------------------------------------------------- continuity and limits


class _Spy(IdealPlant):
    """An ideal plant that keeps each cycle's measured state and answer."""

    def __init__(self, motion, q0):
        super().__init__(motion, q0)
        self.seen = []

    def execute(self, k, cycle, samples):
        self.seen.append((self.arm(k), cycle))
        super().execute(k, cycle, samples)


def test_every_cycle_starts_from_the_measured_angle_and_rate(paper_problem):
    sc, setting, drive = paper_problem
    plant = _Spy(drive.motion, setting.robot.q0)
    run = run_loop(setting, drive, Announcements.of(drive.motion), horizon=0.8, rate=100.0,
                   plant=plant)
    for arm, cycle in plant.seen:
        assert np.array_equal(cycle.q[0], arm.q) and np.array_equal(cycle.rate[0], arm.rate)
    # the executed rate has no jump: its finite-difference acceleration stays an arm's
    # (1.4 rad/s² at most here); a jump of 0.01 rad/s in rate at a cycle start would read
    # 0.01 / dt = 2 rad/s² there
    dt = drive.motion.dt
    accel = np.diff(run.q, 2, axis=0) / dt**2
    assert np.abs(accel).max() < 2.0  # [rad/s²]


def test_the_joint_limits_hold_when_they_bind(tmp_path):
    """The pitch joint kept above 40° (it starts at 45°, and the drive asks for 35°)."""
    path = tmp_path / "tight.toml"
    path.write_text(_short("paper-online", **{r"^limits = \[-135\.0, 135\.0\]":
                                               "limits = [40.0, 135.0]"}))
    sc = ballast.load_scenario(path)
    seen: list[tuple[int, int]] = []
    result = run_online(sc, horizon=0.8, compare=False,
                        progress=lambda done, total: seen.append((done, total)))
    cycles = len(result.run.cycle_start)  # the progress bar's count ends at every cycle
    assert seen[-1] == (cycles, cycles) and [d for d, _ in seen] == sorted(d for d, _ in seen)
    pitch = np.degrees(result.plan.q[:, 1])
    assert pitch.min() >= 40.0 - 1e-9
    assert pitch.min() < 40.5  # the limit did bind


# ---------------------------------------------------------------- outputs


@pytest.fixture(scope="module")
def written(paper_file, tmp_path_factory):
    out = tmp_path_factory.mktemp("online") / "out"
    assert main(["online", str(paper_file), "--horizon", "0.8", "--out", str(out)]) == 0
    return out


def test_the_executed_zmp_recomputes_from_plan_csv_within_1_mm(paper_file, written):
    cols = read_plan_csv(written / "plan.csv")
    _, zmp = zmp_from_columns(paper_file.read_text(), cols, stencil="central")
    got = np.column_stack([cols["zmp_x"], cols["zmp_y"]])
    assert np.abs(zmp - got)[2:-2].max() < 1e-3


def test_online_json_is_consistent_with_the_plan_files_of_its_own_runs(paper_file, written,
                                                                        tmp_path):
    s = json.loads((written / "online.json").read_text())
    cols = read_plan_csv(written / "plan.csv")
    assert s["min_degree"] == pytest.approx(cols["degree"].min(), abs=1e-6)
    assert s["compare"]["frozen"]["min_degree"] == pytest.approx(cols["degree_free"].min(),
                                                                 abs=1e-6)
    assert main(["plan", str(paper_file), "--out", str(tmp_path / "offline"),
                 "--no-figures"]) == 0
    offline = read_plan_csv(tmp_path / "offline" / "plan.csv")
    assert s["compare"]["offline"]["min_degree"] == pytest.approx(offline["degree"].min(),
                                                                  abs=1e-6)
    assert main(["online", str(paper_file), "--horizon", "0.8", "--controller", "preview",
                 "--out", str(tmp_path / "preview"), "--no-figures"]) == 0
    preview = read_plan_csv(tmp_path / "preview" / "plan.csv")
    assert s["compare"]["preview"]["min_degree"] == pytest.approx(preview["degree"].min(),
                                                                  abs=1e-6)
    assert len(s["cycle_seconds"]) == 3 and s["cycles"] > 0
    assert (written / "figures" / "online.png").stat().st_size > 10_000


def test_a_whole_drive_horizon_comes_within_0_01_of_the_offline_plan(paper_problem):
    sc, setting, drive = paper_problem
    whole = float(drive.motion.t[-1] - drive.motion.t[0])
    result = run_online(sc, horizon=whole)
    offline = result.compare["offline"].degree.min()
    assert abs(result.plan.degree.min() - offline) <= 0.01


# ---------------------------------------------------------------- bad input


@pytest.mark.parametrize("args, key", [
    (["--horizon", "0"], "--horizon"),
    (["--horizon", "0.009"], "--horizon"),  # < 2 samples of 5 ms
    (["--rate", "0"], "--rate"),
    (["--rate", "250"], "--rate"),  # > 1/dt = 200 Hz
])
def test_a_bad_flag_exits_2_naming_it(paper_file, tmp_path, capsys, args, key):
    out = tmp_path / "out"
    assert main(["online", str(paper_file), *args, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and key in err, err
    assert not out.exists()


@pytest.mark.parametrize("edit, key", [
    ({r"^reveal = 2\.7.*$": "reveal = 9.5"}, "online.reveal"),  # the drive ends at 5.95 s
    ({r"^reveal = 2\.7.*$": "reveal = 3.6"}, "online.announced"),  # the brake begins 3.2 s
])
def test_a_bad_online_section_exits_2_naming_the_key(tmp_path, capsys, edit, key):
    path = tmp_path / "bad.toml"
    path.write_text(_short("late-brake", **edit))
    out = tmp_path / "out"
    assert main(["online", str(path), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and key in err and str(path.name) in err, err
    assert not out.exists()


def test_a_horizon_shorter_than_a_cycle_holds_the_arm_past_its_end(paper_problem):
    """H = 2 samples of 5 ms at 50 Hz (4 samples a cycle): each cycle's last 2 samples hold
    the angles its horizon ends on, at rest."""
    sc, setting, drive = paper_problem
    plant = _Spy(drive.motion, setting.robot.q0)
    run = run_loop(setting, drive, Announcements.of(drive.motion), horizon=0.01, rate=50.0,
                   plant=plant)
    assert np.isfinite(run.q).all()
    for (_, cycle), k in zip(plant.seen[:-1], run.cycle_start[:-1], strict=True):
        assert len(cycle.q) == 3
        np.testing.assert_array_equal(plant.q[k + 2:k + 4], np.repeat(cycle.q[-1:], 2, axis=0))


def test_the_online_arm_is_never_less_stable_than_the_frozen_one_where_its_compensation_fails():
    """TIAGo reaching out (arm_1 60°, arm_2 30°), braking at 1 m/s², sampled at 2 ms: the
    online compensation alone throws the arm about and tips the robot (min degree -0.07
    before the guard); each cycle now keeps the arm going back to its posture where that
    horizon is the more stable, and the executed motion stays above the frozen arm's."""
    text = _short("tiago-online", **{r"^arm_1_joint = 75.0": "arm_1_joint = 60.0\narm_2_joint = 30.0",
                                      r"^max_decel = 0.8 ": "max_decel = 1.0 ",
                                      r"^dt = 0.005": "dt = 0.002"})
    result = run_online(ballast.scenario_from_dict(tomllib.loads(text)), compare=False)
    assert result.plan.degree.min() >= result.plan.degree_free.min() > 0.0
