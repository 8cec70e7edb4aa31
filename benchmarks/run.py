"""ballast's benchmark suite: ``make bench`` (or ``python benchmarks/run.py``).

Every peer solves the same problem, the trajectory of the arm's moving mass that
realises a ZMP reference for the paper's robot, and every result is scored by one
evaluator: joint angles by inverse kinematics, then the nonlinear particle ZMP of
SPEC §3 by finite differences (``ballast.stability.zmp.zmp_vehicle_frame``). Times are medians
of repeated runs after a warm-up, all peers in this one process on the same inputs.

Writes ``benchmarks/results.json``, ``benchmarks/results.md``, the figure
``docs/figures/time_vs_n.png`` and (unless ``--quick``) the tables of
``docs/explanation/benchmarks.md``.
"""

from __future__ import annotations

import argparse
import cProfile
import json
import math
import os
import platform
import pstats
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).parent
sys.path.insert(0, str(HERE))

from peers import banded_exact, osqp_mpc, preview_control  # noqa: E402
from problems import make_problem  # noqa: E402
from scenarios import BUILTINS, measure_batch, measure_builtins  # noqa: E402

import ballast  # noqa: E402
from ballast.compensation.ik import solve_arm_com  # noqa: E402
from ballast.compensation.linear import effective_heights, linear_forcing  # noqa: E402
from ballast.compensation.loop import compensate  # noqa: E402
from ballast.compensation.periodic import fft_step, recursive_step  # noqa: E402
from ballast.stability.build import build_regions  # noqa: E402
from ballast.stability.zmp import zmp_vehicle_frame  # noqa: E402

TOLERANCE = 1e-4  # [m]
BALLAST = "ballast (recursive)"  # the shipped linear step, ballast.periodic.recursive_step
LINEAR_PEERS = {BALLAST: recursive_step, "ballast FFT": fft_step, "exact banded": banded_exact,
                "preview control": preview_control}
LOOP = "ballast (nonlinear loop)"  # the shipped solver, compensate with its default step
BEFORE_COMMIT = "4b404a0"  # the last commit before the redesign (issue 29)


def median_time(fn, runs: int, warmup: int = 1) -> tuple[float, object]:
    """Median wall time [s] of ``fn()`` over ``runs`` calls after ``warmup`` calls."""
    out = None
    for _ in range(warmup):
        out = fn()
    times = []
    for _ in range(runs):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return float(np.median(times)), out


def arm_height(robot) -> np.ndarray:
    """The linear model's heights for x̄ and ȳ, the same for every peer."""
    return effective_heights(robot)


def evaluate_mass(problem, mass: np.ndarray) -> dict:
    """The common evaluator for a moving-mass trajectory (N, 2): IK, then the nonlinear ZMP."""
    r = problem.robot
    n = problem.samples
    ik = solve_arm_com(r, mass, np.broadcast_to(r.q0, (n, r.n_joints)), tol=1e-12,
                       max_iterations=60)
    return evaluate_q(problem, ik.kinematics.particles)


def evaluate_q(problem, particles: np.ndarray) -> dict:
    m = problem.motion
    zmp = zmp_vehicle_frame(problem.robot.masses, particles, m.position, m.yaw, m.dt)
    e = np.linalg.norm(zmp - problem.target, axis=1)
    return {"max_error": float(e.max()), "rms_error": float(np.sqrt(np.mean(e**2)))}


def one_shot(step):
    def run(problem):
        psi = linear_forcing(problem.robot, problem.motion, problem.target)
        mass = step(psi, arm_height(problem.robot), problem.motion.dt)
        r = problem.robot
        n = problem.samples
        ik = solve_arm_com(r, mass, np.broadcast_to(r.q0, (n, r.n_joints)), tol=1e-12,
                           max_iterations=60)
        return ik.kinematics.particles, 1
    return run


def in_loop(step):
    def run(problem):
        c = compensate(problem.robot, problem.motion, problem.target, tolerance=TOLERANCE,
                       max_iterations=50, linear_step=step)
        return c.ik.kinematics.particles, c.iterations
    return run


def mpc_step(problem):
    """OSQP MPC with the robot's ZMP kept in the valid region's band, each axis.

    The QP's output is the moving mass's own cart-table ZMP, p = x − (z/g) ẍ = −ψ/g; the
    robot's ZMP is affine in it, r = (m_a g p + g Σ_fixed m x̄ − ā_q Σ m z) / (M g), so the
    robot-ZMP bounds become time-varying bounds on p.
    """
    r = problem.robot
    reg = build_regions(ballast.load_scenario("paper"), r)
    lo, hi = reg.valid.vertices.min(0), reg.valid.vertices.max(0)
    p0 = r.forward(r.q0[None]).particles[0]
    sum_mz = r.masses @ p0[:, 2]
    fixed = r.vehicle_mass * r.vehicle_com[:2]
    acc = problem.motion.acceleration_vehicle
    g = ballast.G

    def to_cart(bound, k):
        return (r.total_mass * g * bound - g * fixed[k] + acc[:, k] * sum_mz) / (r.arm_mass * g)

    bounds = [(to_cart(lo[k], k), to_cart(hi[k], k)) for k in range(2)]
    return lambda psi, z, dt: osqp_mpc(psi, z, dt, bounds=bounds)


def bench_linear_steps(sizes, runs, log) -> list[dict]:
    rows = []
    for n in sizes:
        p = make_problem("random", n)
        psi = linear_forcing(p.robot, p.motion, p.target)
        z, dt = arm_height(p.robot), p.motion.dt
        for name, step in LINEAR_PEERS.items():
            t, _ = median_time(lambda step=step, psi=psi, z=z, dt=dt: step(psi, z, dt), runs)
            rows.append({"peer": name, "samples": n, "seconds": t})
            log(f"linear step  {name:16s} N={n:>8d}  {t * 1e3:9.3f} ms")
    return rows


def bench_solvers(cases, runs, log, with_mpc_up_to: int) -> list[dict]:
    rows = []
    for ref, n in cases:
        p = make_problem(ref, n)
        solvers = {
            LOOP: in_loop(recursive_step),
            "preview control, one-shot": one_shot(preview_control),
            "preview control, nonlinear loop": in_loop(preview_control),
            "exact banded, one-shot": one_shot(banded_exact),
            "exact banded, nonlinear loop": in_loop(banded_exact),
            "ballast, one-shot": one_shot(recursive_step),
        }
        if p.samples <= with_mpc_up_to:
            solvers["QP MPC (OSQP), one-shot"] = one_shot(mpc_step(p))
        else:  # too slow to repeat at this size (seconds per solve): left out, and said so
            for slow in ("preview control, nonlinear loop", "exact banded, nonlinear loop"):
                solvers.pop(slow)
        for name, solve in solvers.items():
            k = runs if "MPC" not in name else max(3, runs // 7)
            t, (particles, iterations) = median_time(lambda solve=solve, p=p: solve(p), k)
            score = evaluate_q(p, particles)
            rows.append({"reference": ref, "samples": p.samples, "peer": name, "seconds": t,
                         "runs": k, "iterations": iterations, **score})
            log(f"solve {ref:6s} N={p.samples:>7d}  {name:34s} {t * 1e3:9.2f} ms  "
                f"{iterations:2d} it  max {score['max_error']:.2e} m  "
                f"rms {score['rms_error']:.2e} m")
    return rows


def bench_plan(runs, log, name: str = "paper") -> dict:
    sc = ballast.load_scenario(name)
    ballast.plan(sc)
    plans, times = [], []
    for _ in range(runs):
        t0 = time.perf_counter()
        plans.append(ballast.plan(sc))
        times.append(time.perf_counter() - t0)
    stages = {k: float(np.median([p.stage_seconds[k] for p in plans]))
              for k in plans[0].stage_seconds}
    out = {"median_seconds": float(np.median(times)), "runs": runs, "stages": stages,
           "iterations": plans[0].iterations, "residual": plans[0].residual,
           "samples": plans[0].samples,
           "seconds_per_sample": float(np.median(times)) / plans[0].samples}
    log(f"plan({name}): median {out['median_seconds'] * 1e3:.2f} ms over {runs} runs, "
        f"{out['seconds_per_sample'] * 1e6:.2f} µs per sample, {out['iterations']} iterations")
    for k, v in stages.items():
        log(f"   {k:36s} {v * 1e3:8.2f} ms")
    return out


def python_calls(dt: float) -> int:
    """Python-level function calls of one plan(paper) at step dt: a per-sample loop would
    make this grow with the number of samples."""
    import tomllib
    from importlib import resources

    d = tomllib.loads(resources.files("ballast.scenario").joinpath("builtin", "paper.toml").read_text())
    d["solver"]["dt"] = dt
    sc = ballast.scenario_from_dict(d)
    ballast.plan(sc)
    prof = cProfile.Profile()
    prof.enable()
    ballast.plan(sc)
    prof.disable()
    return int(pstats.Stats(prof).total_calls)


def bench_batch(count, log, repeats: int = 3) -> dict:
    """plan_many of ``count`` paper plans on every core (:func:`scenarios.measure_batch`)."""
    out = measure_batch(count, repeats)
    log(f"plan_many: {count} paper plans in {out['seconds']:.2f} s = "
        f"{out['plans_per_second']:.1f} plans/s ({out['serial_plans_per_second']:.1f} plans/s "
        "on one thread)")
    return out


_SOLO = """
import sys, time, ballast
sc = ballast.load_scenario("paper")
for _ in range(5):
    ballast.plan(sc)
kept, keep = [], sys.argv[2] == "keep"
t = time.perf_counter()
for _ in range(int(sys.argv[1])):
    p = ballast.plan(sc)
    if keep:
        kept.append(p)
print(int(sys.argv[1]) / (time.perf_counter() - t))
"""


def machine_parallelism(log, plans: int = 150) -> dict:
    """The machine's own ceiling for two-way parallel planning (issue 22's measure): paper
    plans per second of one process alone, and of two independent processes at once (no
    shared state), each dropping its plans. Reported beside it: two processes that keep
    theirs, as plan_many returns its own (on this VM fresh memory is dear, and that number
    swings by a third from run to run, so it is not the verdict's)."""
    import subprocess

    def run(k: int, mode: str) -> list[float]:
        procs = [subprocess.Popen([sys.executable, "-c", _SOLO, str(plans), mode],
                                  stdout=subprocess.PIPE, text=True) for _ in range(k)]
        return [float(p.communicate()[0]) for p in procs]

    alone, both = run(1, "drop")[0], sum(run(2, "drop"))
    keeping = sum(run(2, "keep"))
    log(f"two independent planning processes: {both:.0f} plans/s together, {alone:.0f} alone "
        f"= {both / alone:.2f}x; keeping their plans {keeping:.0f} plans/s")
    return {"alone": alone, "two": both, "ratio": both / alone, "two_keeping": keeping}


def profile_plan(runs: int, log, top: int = 12) -> list[dict]:
    """cProfile of ``runs`` plan(paper) calls: the ``top`` functions by own time, per plan."""
    sc = ballast.load_scenario("paper")
    ballast.plan(sc)
    prof = cProfile.Profile()
    prof.enable()
    for _ in range(runs):
        ballast.plan(sc)
    prof.disable()
    stats = pstats.Stats(prof).stats  # {(file, line, name): (cc, nc, tt, ct, callers)}
    rows = []
    for (path, line, name), (_, calls, own, cum, _) in sorted(
            stats.items(), key=lambda kv: -kv[1][2])[:top]:
        where = Path(path).name if path != "~" else ""
        rows.append({"function": f"{where}:{line}({name})" if where else name,
                     "calls": calls / runs, "own_ms": own / runs * 1e3,
                     "cumulative_ms": cum / runs * 1e3})
        log(f"profile {rows[-1]['function']:60s} {rows[-1]['calls']:6.1f} calls "
            f"{rows[-1]['own_ms']:7.3f} ms own")
    return rows


def measure_paired(runs: int, log) -> tuple[dict | None, list[dict]]:
    """Every built-in scenario planned by the commit before (``BEFORE_COMMIT``) and by
    today's, one scenario at a time and each side in a fresh process (``baseline.py``, the
    old one over a temporary git worktree): old, new, new, old, each side's time the mean
    of its two medians, so that neither the order nor a long-lived process's state (this
    VM's fresh memory is expensive) favours one. ``plan_many`` likewise. Returns the before
    side (with that commit's own last ``make bench`` from git), or None without git history,
    and today's rows."""
    import subprocess
    import tempfile

    def side(src: Path, out: Path, *args: str) -> dict | None:
        done = subprocess.run([sys.executable, str(HERE / "baseline.py"), "--out", str(out),
                               *args], cwd=HERE, env={**os.environ, "PYTHONPATH": str(src)},
                              capture_output=True, text=True)
        return json.loads(out.read_text()) if done.returncode == 0 else None

    def mean_rows(a: dict, b: dict) -> dict:
        row = dict(a["builtins"][0])
        row["seconds"] = 0.5 * (a["builtins"][0]["seconds"] + b["builtins"][0]["seconds"])
        return row

    with tempfile.TemporaryDirectory() as tmp:
        tree = Path(tmp) / "before"
        made = subprocess.run(["git", "worktree", "add", "--detach", str(tree), BEFORE_COMMIT],
                              cwd=HERE, capture_output=True, text=True)
        if made.returncode != 0:
            log(f"before: no worktree of {BEFORE_COMMIT} ({made.stderr.strip()}); "
                "using benchmarks/before.json")
            return None, measure_builtins(runs, log)
        old_src, new_src = tree / "src", HERE.parent / "src"
        try:
            before, now = None, []
            for name in BUILTINS:
                out = [Path(tmp) / f"{name}-{i}.json" for i in range(4)]
                o1 = side(old_src, out[0], "--only", name)
                n1 = side(new_src, out[1], "--only", name)
                n2 = side(new_src, out[2], "--only", name)
                o2 = side(old_src, out[3], "--only", name)
                new = mean_rows(n1, n2)
                now.append(new)
                if o1 is not None and o2 is not None:  # a built-in newer than it has none
                    one = {**o1, "builtins": [mean_rows(o1, o2)]}
                    if before is None:
                        before = one
                    else:
                        before["builtins"] += one["builtins"]
                old = "—" if o1 is None else f"{before['builtins'][-1]['seconds'] * 1e3:.2f}"
                log(f"builtin {name:15s} before {old} ms, now {new['seconds'] * 1e3:.2f} ms "
                    f"({new['iterations']} it, residual {new['residual']:.3e} m)")
            if before is not None:  # plan_many, the same way
                batch = [side(src, Path(tmp) / f"batch-{i}.json", "--batch", "400")
                         for i, src in enumerate((old_src, new_src, new_src, old_src))]
                if all(b is not None for b in batch):
                    def mean(a, b):
                        return {**a, **{k: 0.5 * (a[k] + b[k]) for k in (
                            "seconds", "plans_per_second", "serial_plans_per_second")}}
                    before["batch"] = mean(batch[0], batch[3])
                    before["batch_now"] = mean(batch[1], batch[2])
            return before, now
        finally:
            subprocess.run(["git", "worktree", "remove", "--force", str(tree)], cwd=HERE,
                           capture_output=True)


def bench_sweep(log) -> dict:
    """The built-in paper-envelope sweep (420 plans) on a local Dask cluster of 1 and of 2
    workers (cluster start-up excluded), and plan_many on the same scenarios."""
    import tempfile

    from distributed import Client, LocalCluster

    from ballast.sweeps import read_sweep
    from ballast.sweeps.run import run_sweep

    spec = read_sweep("paper-envelope")
    out = {"plans": spec.size}
    for n in (1, 2):
        with LocalCluster(n_workers=n, threads_per_worker=1, processes=True, host="127.0.0.1",
                          dashboard_address=None) as cluster, Client(cluster) as client, \
                tempfile.TemporaryDirectory() as tmp:
            client.run(lambda: __import__("ballast").plan(__import__("ballast").load_scenario(
                "paper")))  # warm the workers' imports
            stats = run_sweep(spec, tmp, client=client, progress=False)
        out[f"seconds_{n}_workers"] = stats["seconds"]
        log(f"sweep paper-envelope, {n} worker(s): {spec.size} plans in {stats['seconds']:.2f} s"
            f" = {spec.size / stats['seconds']:.1f} plans/s")
    from ballast.validation import scenario_from_dict

    scenarios = [scenario_from_dict(spec.scenario_data(c), spec.base_source, spec.base_dir)
                 for c in spec.combinations()]
    ballast.plan_many(scenarios[:8], workers=1)
    t0 = time.perf_counter()
    ballast.plan_many(scenarios, workers=2, progress=False)
    out["plan_many_seconds"] = time.perf_counter() - t0
    log(f"plan_many on the same {spec.size} scenarios, 2 processes: "
        f"{out['plan_many_seconds']:.2f} s")
    return out


def bench_estop(runs: int, log) -> dict:
    """Issue 19's numbers: one reactive response of paper-estop (median), one step of the
    step-wise controller (the replaying steps' median, and the step that plans, when the
    stop's signal arrives), and ``ballast estop paper-estop`` (60 triggers, three responses)
    as a command, the interpreter's start included (median of 3)."""
    import subprocess

    import ballast
    from ballast.estop import ReactiveArm, react
    from ballast.estop.responses import EStop, _Context, measured_state

    drive = ballast.plan(ballast.load_scenario("paper-estop"))
    stop = EStop(4.0, 30.0, 0.02)
    ctx = _Context(drive)
    t_react, resp = median_time(lambda: react(drive, 2.0, stop.brake, stop.latency, ctx), runs)
    k, r = resp.trigger, resp.switch
    state = measured_state(ctx, k, r, stop.brake)
    poses = np.column_stack([resp.motion.position, resp.motion.yaw])
    arm = ReactiveArm(drive, stop.brake, ctx)
    steps = []
    switch = 0.0
    for i in range(len(poses)):
        t0 = time.perf_counter()
        arm.step(poses[i], stop=i >= r, state=state if i == r else None, samples=len(poses))
        dt = time.perf_counter() - t0
        if i == r:
            switch = dt
        else:
            steps.append(dt)
    cli = []
    for _ in range(3):
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-m", "ballast", "estop", "paper-estop", "--out",
                        str(HERE / ".estop-bench")], check=True, capture_output=True)
        cli.append(time.perf_counter() - t0)
    import shutil

    shutil.rmtree(HERE / ".estop-bench", ignore_errors=True)
    out = {"react_seconds": t_react, "step_seconds": float(np.median(steps)),
           "step_max_seconds": float(np.max(steps)), "switch_step_seconds": switch,
           "estop_command_seconds": float(np.median(cli))}
    log(f"estop: react(paper-estop) {t_react * 1e3:.1f} ms; controller step "
        f"{out['step_seconds'] * 1e6:.1f} µs (the planning step {switch * 1e3:.1f} ms); "
        f"ballast estop paper-estop {out['estop_command_seconds']:.1f} s")
    return out


def bench_node(log) -> dict:
    """Issue 32's numbers: ``ballast node`` in a closed loop with ``ballast sim-robot`` at
    H = 1.6 s, 100 Hz, on paper-online and tiago-online (tools/closed_loop.py): the node's
    cycle times (its diagnostics) and the time from each ``/odom`` to the trajectory it
    triggers (the simulated robot's wall clock); on TIAGo the rate reached, 1 / its p99."""
    import subprocess

    out = {}
    for name in ("paper-online", "tiago-online"):
        where = HERE / f".node-bench-{name}"
        subprocess.run([sys.executable, str(HERE.parent / "tools" / "closed_loop.py"), name,
                        "--out", str(where)], check=True, capture_output=True)
        summary = json.loads((where / "sim_robot.json").read_text())
        import shutil

        shutil.rmtree(where, ignore_errors=True)
        out[name] = {k: summary[k] for k in ("cycles", "missing", "overruns", "cycle_seconds",
                                             "odom_to_trajectory_seconds", "tipped")}
        c, lat = summary["cycle_seconds"], summary["odom_to_trajectory_seconds"]
        log(f"node {name}: {summary['cycles']} cycles, cycle p50 {c['p50'] * 1e3:.1f} ms p99 "
            f"{c['p99'] * 1e3:.1f} ms; /odom -> trajectory p99 {lat['p99'] * 1e3:.1f} ms")
    return out


def bench_terrain(runs: int, log) -> dict:
    """Issue 33's numbers: plan(paper) on level ground and on the same drive over a plane, ramps
    and a heightmap (SPEC §18), each of them barely tilted (0.5 %) so that the physics, and
    the loop's iterations, stay the paper's: medians of interleaved runs in this process."""
    import tempfile
    import tomllib
    from importlib import resources

    base = tomllib.loads(resources.files("ballast.scenario").joinpath(
        "builtin", "paper.toml").read_text())
    folder = Path(tempfile.mkdtemp(prefix="ballast-terrain-bench-"))
    x = np.arange(-2.0, 6.0 + 1e-9, 0.05)
    y = np.arange(-2.0, 2.0 + 1e-9, 0.05)
    grid = -0.005 * x[None, :] + 0.002 * np.sin(y[:, None]) * np.cos(x[None, :])
    np.save(folder / "ground.npy", grid)
    kinds = {"level": None,
             "plane": {"kind": "plane", "slope": math.degrees(math.atan(0.005)),
                       "downhill": 0.0},
             "ramps": {"kind": "ramps", "ramps": [[0.5, 2.5, -0.5]], "blend": 0.4},
             "heightmap": {"kind": "heightmap", "file": str(folder / "ground.npy"),
                           "resolution": 0.05, "origin": [-2.0, -2.0]}}
    scenarios = {}
    for name, terrain in kinds.items():
        data = dict(base)
        if terrain is not None:
            data["terrain"] = terrain
        scenarios[name] = ballast.scenario_from_dict(data, f"paper-{name}.toml")
        ballast.plan(scenarios[name])  # compiled, warm
    times = {name: [] for name in kinds}
    iterations = {}
    for _ in range(runs):
        for name, sc in scenarios.items():
            t0 = time.perf_counter()
            p = ballast.plan(sc)
            times[name].append(time.perf_counter() - t0)
            iterations[name] = p.iterations
    out = {name: {"median_seconds": float(np.median(v)), "iterations": iterations[name]}
           for name, v in times.items()}
    level = out["level"]["median_seconds"]
    for name, row in out.items():
        row["over_level"] = row["median_seconds"] / level - 1.0
        log(f"plan(paper) on {name}: median {row['median_seconds'] * 1e3:.1f} ms "
            f"({row['over_level'] * 100:+.0f} %), {row['iterations']} iterations")
    return out


def terrain_targets(tr: dict) -> list[dict]:
    """Issue 33's rows, from :func:`bench_terrain`'s numbers."""
    rows = []
    for kind, bound in (("plane", 0.20), ("ramps", 0.20), ("heightmap", 0.50)):
        r = tr[kind]
        rows.append({"target": f"plan(paper) on a {kind}: <= {bound * 100:.0f} % over level",
                     "before": "—",
                     "measured": f"{r['over_level'] * 100:+.0f} % ({r['median_seconds'] * 1e3:.1f}"
                                 f" ms against {tr['level']['median_seconds'] * 1e3:.1f} ms; "
                                 f"{r['iterations']} iterations, level "
                                 f"{tr['level']['iterations']})",
                     "pass": r["over_level"] <= bound})
    return rows


def bench_collision(runs: int, log) -> dict:
    """Issue 34's numbers (SPEC §19), medians of interleaved runs in this process:
    plan_motion on tiago-estop with its collision check and with the same setting unchecked;
    the avoidance where it binds (tiago-rack against tiago-rack-free, both checked) and where
    no pair comes within 2 × margin (tiago-estop at a 5 mm margin, avoiding and not)."""
    from dataclasses import replace

    from ballast.planner.core import plan_motion
    from ballast.planner.problem import build_drive, build_setting

    def problem(name: str, change=None):
        sc = ballast.load_scenario(name)
        if change is not None:
            sc = ballast.scenario_from_dict({**sc.model_dump(mode="json", exclude_none=True),
                                             **change}, f"{name}.toml")
        setting = build_setting(sc)
        return setting, build_drive(sc, setting)

    estop = problem("tiago-estop")
    cases = {
        "checked": estop,
        "unchecked": (replace(estop[0], collision=None), estop[1]),
        "binding": problem("tiago-rack"),
        "binding_off": problem("tiago-rack-free"),
        "clear": problem("tiago-estop", {"collision": {"margin": 0.005, "avoid": True}}),
        "clear_off": problem("tiago-estop", {"collision": {"margin": 0.005, "avoid": False}}),
    }
    for setting, drive in cases.values():
        plan_motion(setting, drive)  # compiled, warm
    times = {name: [] for name in cases}
    for _ in range(runs):
        for name, (setting, drive) in cases.items():
            t0 = time.perf_counter()
            plan_motion(setting, drive)
            times[name].append(time.perf_counter() - t0)
    out = {name: float(np.median(v)) for name, v in times.items()}
    out["check_over"] = out["checked"] / out["unchecked"] - 1.0
    out["binding_ratio"] = out["binding"] / out["binding_off"]
    out["clear_over"] = out["clear"] / out["clear_off"] - 1.0
    log(f"collision check on plan_motion(tiago-estop): {out['checked'] * 1e3:.0f} ms against "
        f"{out['unchecked'] * 1e3:.0f} ms unchecked ({out['check_over'] * 100:+.0f} %); "
        f"avoidance binding {out['binding_ratio']:.2f}x, clear {out['clear_over'] * 100:+.0f} %")
    return out


def collision_targets(co: dict) -> list[dict]:
    """Issue 34's rows, from :func:`bench_collision`'s numbers."""
    return [
        {"target": "the collision check adds <= 25 % to plan(tiago-estop)", "before": "—",
         "measured": f"{co['check_over'] * 100:+.0f} % ({co['checked'] * 1e3:.0f} ms against "
                     f"{co['unchecked'] * 1e3:.0f} ms unchecked)",
         "pass": co["check_over"] <= 0.25},
        {"target": "the avoidance <= 2x where it binds (tiago-rack)", "before": "—",
         "measured": f"{co['binding_ratio']:.2f}x ({co['binding'] * 1e3:.0f} ms against "
                     f"{co['binding_off'] * 1e3:.0f} ms, tiago-rack-free)",
         "pass": co["binding_ratio"] <= 2.0},
        {"target": "the avoidance adds nothing measurable where no pair is within 2 x margin",
         "before": "—",
         "measured": f"{co['clear_over'] * 100:+.1f} % (tiago-estop at a 5 mm margin: "
                     f"{co['clear'] * 1e3:.0f} against {co['clear_off'] * 1e3:.0f} ms)",
         "pass": abs(co["clear_over"]) <= 0.05},
    ]


def bench_online(log) -> dict:
    """Issue 31's numbers: one cycle of the online stabiliser at H = 1.6 s and 100 Hz, every
    cycle of paper-online's and tiago-online's drive on the ideal plant (p50, p99, max),
    the loop's wall time against the drive's duration, and ``ballast online paper-online``
    as a command (the interpreter's start, the frozen arm, preview control and the offline
    plan included)."""
    import subprocess

    import ballast
    from ballast.online.loop import run_loop
    from ballast.online.run import announcements_of
    from ballast.planner.problem import build_drive, build_setting

    out = {}
    for name in ("paper-online", "tiago-online"):
        sc = ballast.load_scenario(name)
        setting = build_setting(sc)
        drive = build_drive(sc, setting)
        ann = announcements_of(sc, drive)
        run_loop(setting, drive, ann, horizon=1.6, rate=100.0)  # warm up
        t0 = time.perf_counter()
        run = run_loop(setting, drive, ann, horizon=1.6, rate=100.0)
        loop = time.perf_counter() - t0
        sec = run.seconds
        duration = float(drive.motion.t[-1] - drive.motion.t[0])
        out[name] = {"cycles": int(len(sec)), "p50": float(np.percentile(sec, 50)),
                     "p99": float(np.percentile(sec, 99)), "max": float(sec.max()),
                     "loop_seconds": loop, "drive_seconds": duration}
        log(f"online {name}: {len(sec)} cycles, p50 {out[name]['p50'] * 1e3:.1f} ms, p99 "
            f"{out[name]['p99'] * 1e3:.1f} ms; the loop {loop:.1f} s for a {duration:.1f} s drive")
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-m", "ballast", "online", "paper-online", "--out",
                    str(HERE / ".online-bench")], check=True, capture_output=True)
    out["command_seconds"] = time.perf_counter() - t0
    import shutil

    shutil.rmtree(HERE / ".online-bench", ignore_errors=True)
    log(f"online: ballast online paper-online {out['command_seconds']:.1f} s")
    return out


def bench_export(runs: int, log) -> dict:
    """Issue 21's numbers: ``export_plan`` of tiago-estop's plan (median, in process) and
    ``ballast export`` as a command (the interpreter's start included, median of 3), and the
    bag's size at the default rate against plan.csv's."""
    import shutil
    import subprocess
    import tempfile

    import ballast
    from ballast.output.io import write_plan
    from ballast.ros.bag_writer import export_plan

    with tempfile.TemporaryDirectory() as tmp:
        run = write_plan(ballast.plan(ballast.load_scenario("tiago-estop")), Path(tmp) / "run",
                         figures=False)
        t_export, bag = median_time(lambda: export_plan(run), runs)
        size = sum(f.stat().st_size for f in bag.iterdir())
        csv = (run / "plan.csv").stat().st_size
        cli = []
        for _ in range(3):
            shutil.rmtree(bag, ignore_errors=True)
            t0 = time.perf_counter()
            subprocess.run([sys.executable, "-m", "ballast", "export", str(run)], check=True,
                           capture_output=True)
            cli.append(time.perf_counter() - t0)
    out = {"export_seconds": t_export, "command_seconds": float(np.median(cli)),
           "bag_bytes": size, "plan_csv_bytes": csv}
    log(f"export: tiago-estop {t_export * 1e3:.0f} ms in process, `ballast export` "
        f"{out['command_seconds']:.2f} s; bag {size / 1e6:.2f} MB, plan.csv {csv / 1e6:.2f} MB")
    return out


def bench_others(runs: int, log) -> list[dict]:
    """Issue 22, item 1 on scenario files not written for the built-ins
    (``benchmarks/others/*.toml``, level-2 hold tasks on a particle robot and on TIAGo Pro):
    ``ballast.plan`` with the task-priority kernel, the same plan with the numpy steps the
    kernel replaced (``tests/task_priority_reference.py``, swapped in for this run only:
    the *before*), and the file's level-1 peer (its ``[task]`` removed), medians of
    ``runs // 3`` (at least 3) after a warm-up."""
    import importlib.util

    import ballast.compensation.ik as ik

    spec = importlib.util.spec_from_file_location(
        "task_priority_reference", HERE.parent / "tests" / "task_priority_reference.py")
    reference = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(reference)
    k = max(3, runs // 3)
    rows = []
    for path in sorted((HERE / "others").glob("*.toml")):
        sc = ballast.load_scenario(str(path))
        peer = sc.model_copy(update={"task": None})
        now, p_now = median_time(lambda sc=sc: ballast.plan(sc), k)
        level_1, p_1 = median_time(lambda peer=peer: ballast.plan(peer), k)
        kernel = ik.TaskPriority
        ik.TaskPriority = reference.NumpyTaskPriority
        try:
            before, p_before = median_time(lambda sc=sc: ballast.plan(sc), k)
        finally:
            ik.TaskPriority = kernel
        rows.append({"file": path.name, "samples": int(p_now.samples), "seconds": now,
                     "seconds_numpy": before, "seconds_level_1": level_1,
                     "iterations": int(p_now.iterations), "residual": float(p_now.residual),
                     "iterations_numpy": int(p_before.iterations),
                     "residual_numpy": float(p_before.residual),
                     "feasible": bool(p_now.feasible), "level_1_samples": int(p_1.samples)})
        log(f"others {path.name}: {now * 1e3:.1f} ms (numpy steps {before * 1e3:.1f} ms, "
            f"level-1 peer {level_1 * 1e3:.1f} ms)")
    return rows


def bench_cli(log) -> dict:
    """Issue 22's command line: ``ballast plan paper --out DIR`` (figures, and
    ``--no-figures``) and ``ballast --help`` end to end, the interpreter's start included,
    numba's cache warm (median of 5 after one run); the first run after ``pip install .``
    of this tree into a new venv (not editable: the wheel carries numba's cache,
    hatch_build.py); and once with numba's cache empty (a new ``NUMBA_CACHE_DIR``, as on a
    machine the wheel's cache does not fit). matplotlib's font cache is this machine's,
    already built."""
    import shutil
    import subprocess
    import tempfile

    out = {}
    with tempfile.TemporaryDirectory() as tmp:
        for key, args in (("plan", ["plan", "paper", "--out", f"{tmp}/p"]),
                          ("plan_no_figures", ["plan", "paper", "--out", f"{tmp}/q",
                                               "--no-figures"]),
                          ("help", ["--help"])):
            times = []
            for i in range(6):
                t0 = time.perf_counter()
                subprocess.run([sys.executable, "-m", "ballast", *args], check=True,
                               capture_output=True)
                if i:
                    times.append(time.perf_counter() - t0)
            out[key] = float(np.median(times))
            shutil.rmtree(f"{tmp}/p", ignore_errors=True)
        # the first run after an install: numba's cache empty (its own folder), once
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-m", "ballast", "plan", "paper", "--out", f"{tmp}/r"],
                       check=True, capture_output=True,
                       env={**os.environ, "NUMBA_CACHE_DIR": f"{tmp}/numba-cache"})
        out["first_run_uncached"] = time.perf_counter() - t0
        venv = Path(tmp) / "venv"
        t0 = time.perf_counter()
        made = subprocess.run([sys.executable, "-m", "venv", str(venv)], capture_output=True)
        if made.returncode == 0:
            made = subprocess.run([str(venv / "bin" / "pip"), "install", "-q", str(HERE.parent)],
                                  capture_output=True, text=True)
        out["install_seconds"] = time.perf_counter() - t0
        if made.returncode == 0:
            t0 = time.perf_counter()
            subprocess.run([str(venv / "bin" / "ballast"), "plan", "paper", "--out", f"{tmp}/s"],
                           check=True, capture_output=True, cwd=tmp)
            out["first_run"] = time.perf_counter() - t0
        else:
            log(f"cli: pip install into a new venv failed: {made.stderr.strip()[-300:]}")
    log(f"cli: ballast plan paper {out['plan']:.2f} s ({out['plan_no_figures']:.2f} s without "
        f"figures), ballast --help {out['help']:.2f} s, first run after pip install "
        f"{out.get('first_run', float('nan')):.1f} s (install {out['install_seconds']:.0f} s), "
        f"numba's cache empty {out['first_run_uncached']:.1f} s")
    return out


FASTEST_VARIANTS = {  # paper-fast, and where stability still binds with the arm moving
    "paper-fast": {},
    "paper-fast, 100 kg payload": {"payload": {"mass": 100.0}},
    "paper-fast, 100 kg, limits 10 m/s², 80 m/s³": {
        "payload": {"mass": 100.0},
        "motion": {"max_accel": 10.0, "max_decel": 10.0, "max_jerk": 80.0}},
    "paper-fast, 100 kg, limits 20 m/s², 200 m/s³": {
        "payload": {"mass": 100.0},
        "motion": {"max_accel": 20.0, "max_decel": 20.0, "max_jerk": 200.0}},
}


def _builtin_dict(name: str) -> dict:
    import tomllib
    from importlib import resources

    return tomllib.loads(resources.files("ballast.scenario").joinpath(
        "builtin", f"{name}.toml").read_text())


def bench_optimum(runs: int, log) -> dict:
    """Issue 22's peer: whole-body optimal control (benchmarks/optimum.py) of level 1 on
    paper and emergency-stop (least ∫ q̈² and least ∫ |q − q0|², against ballast's plan by
    the same measures), and of the fastest drive on paper-fast and its variants (ballast's
    duration ÷ the optimum's; the optimum checked at 1 ms by ballast's own ZMP)."""
    import copy

    from optimum import arm_motion_measures, fastest, fastest_from, level_1
    from scipy.interpolate import CubicSpline

    import ballast
    from ballast.stability.zmp import robot_zmp

    out = {"level_1": [], "fastest": []}
    for name in ("paper", "emergency-stop"):
        sc = ballast.load_scenario(name)
        t_plan, plan = median_time(lambda sc=sc: ballast.plan(sc), runs)
        v = plan.regions.valid
        pose = np.column_stack([plan.position, plan.yaw])
        q0 = plan.q[0]
        row = {"scenario": name, "plan_seconds": t_plan,
               "ballast": arm_motion_measures(plan.t, plan.q, q0),
               "ballast_min_degree": float(plan.regions.degree(plan.zmp).min())}
        for objective in ("qdd", "dq"):
            opt = level_1(_builtin_dict(name), plan.t, pose, v.normals, v.offsets, plan.q,
                          objective=objective)
            zmp = robot_zmp(plan.model, plan.model.forward(opt.q), plan.position, plan.yaw,
                            plan.t[1] - plan.t[0])
            row[objective] = {"measures": arm_motion_measures(plan.t, opt.q, q0),
                              "min_degree": float(plan.regions.degree(zmp).min()),
                              "seconds": opt.seconds, "status": opt.status}
        log(f"optimum level 1 {name}: ∫q̈² ballast {row['ballast']['int_qdd2']:.4g}, optimum "
            f"{row['qdd']['measures']['int_qdd2']:.4g} ({row['qdd']['seconds']:.2f} s); "
            f"∫|q−q0|² ballast {row['ballast']['int_dq2']:.4g}, optimum "
            f"{row['dq']['measures']['int_dq2']:.4g}; plan {t_plan * 1e3:.1f} ms")
        out["level_1"].append(row)
    base = _builtin_dict("paper-fast")
    for label, change in FASTEST_VARIANTS.items():
        data = copy.deepcopy(base)
        for key, value in change.items():
            data[key] = data[key] | value
        sc = ballast.scenario_from_dict(data, label)
        t_plan, plan = median_time(lambda sc=sc: ballast.plan(sc), max(3, runs // 4))
        summary = plan.summary()
        v = plan.regions.valid
        dist = np.linalg.norm(plan.position - plan.position[0], axis=1)
        opt, tries = fastest_from(data, v.normals, v.offsets,
                                  (summary["duration"], plan.t, dist, plan.q), step=0.005)
        drive_only = fastest(data, v.normals, v.offsets, step=0.005, arm=False, stability=False)
        frozen = fastest(data, v.normals, v.offsets, step=0.005, arm=False)
        fine = np.arange(0.0, opt.t[-1], 0.001)  # the optimum at ballast's step, ballast's ZMP
        q_fine = CubicSpline(opt.t, opt.q, axis=0)(fine)
        zmp = robot_zmp(plan.model, plan.model.forward(q_fine),
                        CubicSpline(opt.t, opt.position, axis=0)(fine), np.zeros(len(fine)), 0.001)
        row = {"variant": label, "ballast_duration": summary["duration"],
               "ballast_feasible": summary["feasible"], "ballast_seconds": t_plan,
               "optimum_duration": opt.duration, "optimum_seconds": opt.seconds,
               "optimum_tries_seconds": tries,
               "optimum_status": opt.status, "drive_only_duration": drive_only.duration,
               "frozen_duration": frozen.duration,
               "optimum_min_degree_1ms": float(plan.regions.degree(zmp).min()),
               "optimum_outside_1ms": float(np.maximum(-v.signed_distance(zmp), 0.0).max()),
               "ballast_peak_speed": float(np.abs(np.gradient(plan.q, plan.t, axis=0)).max()),
               "optimum_peak_speed": float(np.abs(np.gradient(q_fine, 0.001, axis=0)).max())}
        log(f"optimum fastest {label}: ballast {summary['duration']:.3f} s ({t_plan:.2f} s), "
            f"optimum {opt.duration:.3f} s ({opt.seconds:.2f} s, {opt.status}); drive alone "
            f"{drive_only.duration:.3f} s, frozen arm {frozen.duration:.3f} s")
        out["fastest"].append(row)
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="few sizes and runs (smoke test)")
    args = ap.parse_args(argv)
    from threadpoolctl import threadpool_limits

    # one BLAS thread: on a loaded machine OpenBLAS threads the preview peer's small
    # (4, 2) @ (2, N) product and slows it 2–4x at N >= 1e4 (every peer runs pinned alike)
    with threadpool_limits(limits=1, user_api="blas"):
        return _main(args)


def _main(args) -> int:
    runs = 5 if args.quick else 21
    log = print
    started = time.perf_counter()
    sizes = [1_000, 10_000] if args.quick else [1_000, 10_000, 100_000, 1_000_000]
    results = {
        "machine": {"python": platform.python_version(), "numpy": np.__version__,
                    "cpus": os.cpu_count(), "processor": platform.processor() or platform.machine()},
        "runs": runs,
        "tolerance": TOLERANCE,
    }
    before, results["builtins"] = (None, measure_builtins(runs, log)) if args.quick \
        else measure_paired(runs, log)
    if before is None:
        before = json.loads((HERE / "before.json").read_text())
        results["before_note"] = (f"commit {before['commit']}, from the committed "
                                  "benchmarks/before.json")
    else:
        results["before_note"] = (f"commit {before['commit']}: its built-in scenarios "
                                  "measured in this run, each just before today's, its other "
                                  "numbers from its own last `make bench`")
    results["before_builtins"] = before["builtins"]
    if "batch" in before:
        results["before_batch"], results["batch_paired"] = before["batch"], before["batch_now"]
    results["before_headline"] = headline(before["bench"])
    results["plan_paper"] = bench_plan(runs, log)
    results["plan_tiago"] = bench_plan(runs, log, "tiago-estop")
    results["profile"] = profile_plan(runs, log)
    results["linear_step"] = bench_linear_steps(sizes, runs, log)
    cases = [("paper", 4751), ("paper", 1_000), ("step", 10_000), ("random", 10_000)]
    if not args.quick:
        cases += [("paper", 10_000), ("step", 1_000), ("random", 1_000), ("random", 100_000)]
    results["solvers"] = bench_solvers(cases, runs, log, with_mpc_up_to=10_000)
    big = 1_000_000 if not args.quick else 20_000
    p = make_problem("random", big)
    k = 3 if not args.quick else 2
    t_big, (particles, it) = median_time(lambda: in_loop(recursive_step)(p), k, warmup=0)
    small = make_problem("random", 10_000)
    t_small, (particles_s, it_s) = median_time(lambda: in_loop(recursive_step)(small), runs)
    results["solver_scaling"] = {"samples": [10_000, big], "seconds": [t_small, t_big],
                                 "runs": [runs, k], "iterations": [it_s, it],
                                 **{f"big_{k2}": v for k2, v in evaluate_q(p, particles).items()}}
    log(f"ballast full solve, random: N=1e4 {t_small * 1e3:.1f} ms, N={big} {t_big:.2f} s")
    calls = {"dt=1ms (4751 samples)": python_calls(0.001),
             "dt=0.1ms (47501 samples)": python_calls(0.0001)}
    results["python_calls_per_plan"] = calls
    log(f"Python calls per plan: {calls}")
    results["batch"] = bench_batch(80 if args.quick else 400, log)
    results["parallelism"] = machine_parallelism(log)
    results["sweep"] = bench_sweep(log)
    results["estop"] = bench_estop(runs, log)
    results["export"] = bench_export(runs, log)
    results["online"] = bench_online(log)
    results["node"] = bench_node(log)
    results["terrain"] = bench_terrain(runs, log)
    results["collision"] = bench_collision(runs, log)
    results["optimum"] = bench_optimum(runs, log)
    results["cli"] = bench_cli(log)
    results["others"] = bench_others(runs, log)
    results["targets"] = targets(results)
    results["headline"] = headline(results)
    results["seconds"] = time.perf_counter() - started
    (HERE / "results.json").write_text(json.dumps(results, indent=2) + "\n")
    (HERE / "results.md").write_text(markdown(results))
    plot(results, HERE.parent / "docs" / "figures" / "time_vs_n.png")
    if not args.quick:
        embed_in_page(HERE.parent / "docs" / "explanation" / "benchmarks.md", markdown(results))
    log((HERE / "results.md").read_text())
    log(f"benchmarks took {results['seconds']:.0f} s")
    return 0


def _lin(results, peer, n):
    return next(r["seconds"] for r in results["linear_step"]
                if r["peer"] == peer and r["samples"] == n)


def _solve(results, ref, n, peer):
    return next(r for r in results["solvers"]
                if r["reference"] == ref and r["samples"] == n and r["peer"] == peer)


def _versus_ballast(results, peer: str, key: str) -> dict:
    """{(reference, N): peer's ``key`` / ballast's ``key``} over every case the peer ran."""
    return {(r["reference"], r["samples"]): r[key] / _solve(
                results, r["reference"], r["samples"], LOOP)[key]
            for r in results["solvers"] if r["peer"] == peer}


def headline(results) -> dict:
    """The issue's five measures, from one bench's results (today's, or the committed
    results of the commit before, whose names differ)."""
    lin = results["linear_step"]
    ours = BALLAST if any(r["peer"] == BALLAST for r in lin) else "ballast FFT"
    sizes = sorted({r["samples"] for r in lin})
    speed = {n: _lin(results, "preview control", n) / _lin(results, ours, n) for n in sizes}
    sc = results["solver_scaling"]
    paper, tiago = results["plan_paper"], results["plan_tiago"]
    return {
        "plan_paper_ms": paper["median_seconds"] * 1e3,
        "plans_per_second": results["batch"]["plans_per_second"],
        "linear_vs_preview": speed,
        "linear_growth": _lin(results, ours, 1_000_000) / _lin(results, ours, 10_000)
        if {10_000, 1_000_000} <= set(sizes) else float("nan"),
        "solve_growth": sc["seconds"][1] / sc["seconds"][0] * 1e6 / sc["samples"][1],
        "tiago_per_sample": tiago["seconds_per_sample"] / paper["seconds_per_sample"],
    }


TARGETS = (  # (key, what, bound, True for "at least")
    ("plan_paper_ms", "plan(paper) at dt = 1 ms, median [ms]", 5.0, False),
    ("plans_per_second", "plan_many, paper plans per second on 2 cores", 300.0, True),
    ("linear_vs_preview", "linear step: preview control's time / ours, every N", 10.0, True),
    ("linear_growth", "linear step: time(N = 1e6) / time(N = 1e4)", 150.0, False),
    ("solve_growth", "full solve: time(N = 1e6) / time(N = 1e4)", 150.0, False),
    ("tiago_per_sample", "plan(tiago-estop) per sample / plan(paper)'s", 3.0, False),
)


def _meets(value, bound, at_least) -> bool:
    values = value.values() if isinstance(value, dict) else [value]
    return all((v >= bound) if at_least else (v <= bound) for v in values)


def _show(value) -> str:
    if isinstance(value, dict):
        return ", ".join(f"{v:.1f}× at N={n:g}" for n, v in value.items())
    return f"{value:.1f}" if value >= 10 else f"{value:.2f}"


def node_targets(nd: dict) -> list[dict]:
    """Issue 32's rows, from :func:`bench_node`'s numbers."""
    p, t = nd["paper-online"], nd["tiago-online"]
    return [{"target": "`ballast node` at 100 Hz on paper: cycle p99 <= 10 ms", "before": "—",
             "measured": f"p99 {p['cycle_seconds']['p99'] * 1e3:.1f} ms (p50 "
                         f"{p['cycle_seconds']['p50'] * 1e3:.1f}, max "
                         f"{p['cycle_seconds']['max'] * 1e3:.1f}; {p['overruns']} overran "
                         f"of {p['cycles']})",
             "pass": p["cycle_seconds"]["p99"] <= 0.010},
            {"target": "`/odom` to the trajectory it triggers, paper: p99 <= 15 ms",
             "before": "—",
             "measured": f"p99 {p['odom_to_trajectory_seconds']['p99'] * 1e3:.1f} ms (p50 "
                         f"{p['odom_to_trajectory_seconds']['p50'] * 1e3:.1f})",
             "pass": p["odom_to_trajectory_seconds"]["p99"] <= 0.015},
            {"target": "`ballast node` on the TIAGo drive at H = 1.6 s: the rate reached "
                       "(a measure, no bound)",
             "before": "—",
             "measured": f"{1.0 / t['cycle_seconds']['p99']:.0f} Hz (1 / cycle p99 "
                         f"{t['cycle_seconds']['p99'] * 1e3:.1f} ms, p50 "
                         f"{t['cycle_seconds']['p50'] * 1e3:.1f}; {t['overruns']} of "
                         f"{t['cycles']} cycles over 10 ms at 100 Hz)",
             "pass": None}]


def targets(results) -> list[dict]:
    now = headline(results)
    before = results.get("before_headline")
    out = []
    for key, what, bound, at_least in TARGETS:
        out.append({"target": f"{what} {'>=' if at_least else '<='} {bound:g}",
                    "before": _show(before[key]) if before else "—",
                    "measured": _show(now[key]), "pass": _meets(now[key], bound, at_least)})
    ratios = _versus_ballast(results, "preview control, one-shot", "max_error")
    out.append({"target": "max nonlinear ZMP error >= 10x smaller than preview control's",
                "before": "—",
                "measured": ", ".join(f"{a} N={b}: {v:.0f}x" for (a, b), v in ratios.items()),
                "pass": all(v >= 10 for v in ratios.values())})
    calls = list(results["python_calls_per_plan"].values())
    out.append({"target": "no per-sample Python loop: 10x the samples, < 2x the Python calls",
                "before": "—",
                "measured": " vs ".join(str(c) for c in calls) + " calls per plan(paper)",
                "pass": calls[1] < 2 * calls[0]})
    sw = results["sweep"]
    speedup = sw["seconds_1_workers"] / sw["seconds_2_workers"]
    out.append({"target": f"sweep of {sw['plans']} plans: 2 local workers >= 1.7x faster than 1",
                "before": "—",
                "measured": f"{sw['seconds_1_workers']:.2f} s vs {sw['seconds_2_workers']:.2f} s "
                            f"= {speedup:.2f}x", "pass": speedup >= 1.7})
    share = sw["plan_many_seconds"] / sw["seconds_2_workers"]
    out.append({"target": "sweep throughput >= 80 % of plan_many's on the same cores and plans",
                "before": "—",
                "measured": f"{100 * share:.0f} % ({sw['plans'] / sw['seconds_2_workers']:.0f} "
                            f"vs {sw['plans'] / sw['plan_many_seconds']:.0f} plans/s)",
                "pass": share >= 0.8})
    es = results.get("estop")
    if es:  # issue 19
        out += [{"target": "one reactive response of paper-estop <= 10 ms", "before": "—",
                 "measured": f"{es['react_seconds'] * 1e3:.1f} ms",
                 "pass": es["react_seconds"] <= 0.010},
                {"target": "one step of the step-wise controller <= 1 ms", "before": "—",
                 "measured": f"{es['step_seconds'] * 1e6:.1f} µs (the step that plans, once, "
                             f"{es['switch_step_seconds'] * 1e3:.1f} ms)",
                 "pass": es["step_seconds"] <= 1e-3 and es["switch_step_seconds"] <= 1e-3},
                {"target": "`ballast estop paper-estop`, 60 triggers, <= 10 s", "before": "—",
                 "measured": f"{es['estop_command_seconds']:.1f} s",
                 "pass": es["estop_command_seconds"] <= 10.0}]
    on = results.get("online")
    if on:  # issue 31
        p = on["paper-online"]
        out += [{"target": f"one online cycle at H = 1.6 s, {robot}: p99 <= {bound * 1e3:g} ms",
                 "before": "—",
                 "measured": f"p99 {c['p99'] * 1e3:.1f} ms (p50 {c['p50'] * 1e3:.1f}, max "
                             f"{c['max'] * 1e3:.1f}, {c['cycles']} cycles)",
                 "pass": c["p99"] <= bound}
                for robot, c, bound in (("paper", p, 0.005),
                                        ("TIAGo", on["tiago-online"], 0.010))]
        out += [{"target": "the online loop on paper-online no slower than real time",
                 "before": "—",
                 "measured": f"{p['loop_seconds']:.1f} s for a {p['drive_seconds']:.1f} s drive; "
                             f"`ballast online paper-online` with its comparisons "
                             f"{on['command_seconds']:.1f} s",
                 "pass": p["loop_seconds"] <= p["drive_seconds"]}]
    nd = results.get("node")
    if nd:  # issue 32
        out += node_targets(nd)
    tr = results.get("terrain")
    if tr:  # issue 33
        out += terrain_targets(tr)
    co = results.get("collision")
    if co:  # issue 34
        out += collision_targets(co)
    ex = results.get("export")
    if ex:  # issue 21
        ratio = ex["bag_bytes"] / ex["plan_csv_bytes"]
        out += [{"target": "exporting tiago-estop as a bag <= 2 s", "before": "—",
                 "measured": f"{ex['export_seconds'] * 1e3:.0f} ms (`ballast export` as a command, "
                             f"the interpreter's start included: {ex['command_seconds']:.2f} s)",
                 "pass": ex["export_seconds"] <= 2.0},
                {"target": "the bag at 100 Hz <= 2x plan.csv's size", "before": "—",
                 "measured": f"{ratio:.2f}x ({ex['bag_bytes'] / 1e6:.2f} vs "
                             f"{ex['plan_csv_bytes'] / 1e6:.2f} MB)", "pass": ratio <= 2.0}]
    rows = {r["scenario"]: r for r in results["builtins"]}
    before = {r["scenario"]: r for r in results.get("before_builtins", [])}

    def per_sample(table, name, ref):
        a, b = table.get(name), table.get(ref)
        return None if a is None or b is None else \
            (a["seconds"] / a["samples"]) / (b["seconds"] / b["samples"])

    for name, ref in (("tray", "paper"), ("tiago-tray", "tiago-estop")):  # issue 22, item 1
        now, old = per_sample(rows, name, ref), per_sample(before, name, ref)
        if now is not None:
            out.append({"target": f"plan({name}) per sample <= 5x plan({ref})'s",
                        "before": "—" if old is None else f"{old:.1f}x", "measured": f"{now:.1f}x",
                        "pass": now <= 5.0})
    for row in results.get("others", []):  # item 1 on files written by someone else
        ratio = row["seconds"] / row["seconds_level_1"]
        out.append({"target": f"benchmarks/others/{row['file']} (level 2) per sample <= 5x its "
                              "level-1 peer's (the file without its [task])",
                    "before": f"{row['seconds_numpy'] / row['seconds_level_1']:.1f}x",
                    "measured": f"{ratio:.1f}x ({row['seconds'] * 1e3:.0f} ms; numpy steps "
                                f"{row['seconds_numpy'] * 1e3:.0f} ms; iterations "
                                f"{row['iterations_numpy']} -> {row['iterations']}, residual "
                                f"{row['residual_numpy']:.3e} -> {row['residual']:.3e} m)",
                    "pass": ratio <= 5.0})
    if "paper-fast" in rows:  # item 2: the fastest search in paper-plans' worth
        worth = rows["paper-fast"]["seconds"] / rows["paper"]["seconds"]
        old = before.get("paper-fast")
        out.append({"target": "plan(paper-fast) <= 10 plan(paper)s' worth of time",
                    "before": "—" if old is None else
                    f"{old['seconds'] / before['paper']['seconds']:.1f}",
                    "measured": f"{worth:.1f} ({rows['paper-fast']['seconds'] * 1e3:.0f} ms)",
                    "pass": worth <= 10.0})
    ceiling = results.get("parallelism", {}).get("two")
    if ceiling:  # item 4
        share = results["batch"]["plans_per_second"] / ceiling
        keeping = results["parallelism"].get("two_keeping")
        out.append({"target": "plan_many >= 90 % of this machine's two-process ceiling",
                    "before": "—", "measured": f"{100 * share:.0f} % "
                    f"({results['batch']['plans_per_second']:.0f} of {ceiling:.0f} plans/s"
                    + ("" if keeping is None else
                       f"; two processes keeping their plans, as plan_many does: "
                       f"{keeping:.0f} plans/s") + ")",
                    "pass": share >= 0.9})
    cli = results.get("cli")
    if cli:  # item 3
        out += [{"target": "`ballast plan paper --out DIR`, warm, <= 1.0 s", "before": "—",
                 "measured": f"{cli['plan']:.2f} s ({cli['plan_no_figures']:.2f} s with "
                             "--no-figures)", "pass": cli["plan"] <= 1.0},
                {"target": "`ballast --help` without numba, matplotlib or pinocchio (reported)",
                 "before": "—", "measured": f"{cli['help']:.2f} s", "pass": None}]
        if "first_run" in cli or "first_run_uncached" in cli:
            first = cli.get("first_run")
            uncached = cli.get("first_run_uncached")
            measured = "not measured (the install failed)" if first is None else (
                f"{first:.1f} s (`pip install .` into a new venv, {cli['install_seconds']:.0f} s; "
                "matplotlib's font cache already built)")
            if uncached is not None:
                measured += f"; with numba's cache empty {uncached:.1f} s"
            out.append({"target": "the first `ballast plan paper --out DIR` after an install "
                                  "<= 5 s", "before": "—", "measured": measured,
                        "pass": first is not None and first <= 5.0})
    op = results.get("optimum")
    if op:  # issue 22's peer: the optimum
        for row in op["fastest"]:
            ratio = row["ballast_duration"] / row["optimum_duration"]
            out.append({"target": f"fastest drive, {row['variant']}: ballast's duration within "
                                  "5 % of the optimum's", "before": "—",
                        "measured": f"{ratio:.3f} ({row['ballast_duration']:.3f} vs "
                                    f"{row['optimum_duration']:.3f} s)", "pass": ratio <= 1.05})
        for row in op["fastest"] + op["level_1"]:
            mine = row.get("ballast_seconds", row.get("plan_seconds"))
            theirs = row.get("optimum_seconds") or row["qdd"]["seconds"]
            what = row.get("variant") or f"level 1, {row['scenario']}"
            out.append({"target": f"{what}: ballast >= 100x faster than the optimum's solve",
                        "before": "—", "measured": f"{theirs / mine:.0f}x ({mine * 1e3:.1f} ms vs "
                                                   f"{theirs:.2f} s)", "pass": theirs / mine >= 100})
        for row in op["level_1"]:
            for key, measure in (("qdd", "int_qdd2"), ("dq", "int_dq2")):
                ratio = row["ballast"][measure] / row[key]["measures"][measure]
                label = "∫ q̈² dt" if key == "qdd" else "∫ |q − q0|² dt"
                out.append({"target": f"level 1, {row['scenario']}: ballast's {label} within 2x "
                                      "the optimum's", "before": "—",
                            "measured": f"{ratio:.1f}x ({row['ballast'][measure]:.4g} vs "
                                        f"{row[key]['measures'][measure]:.4g})",
                            "pass": ratio <= 2.0})
    stages = results["plan_paper"]["stages"]  # issue 20: what the physical checks cost
    if "physical_limits" in stages:
        share = stages["physical_limits"] / (results["plan_paper"]["median_seconds"]
                                             - stages["physical_limits"])
        out.append({"target": "the physical checks (friction, loads, joints, Force-Angle) <= 20 %"
                              " of plan(paper) without them", "before": "—",
                    "measured": f"{stages['physical_limits'] * 1e3:.2f} ms = {100 * share:.0f} %",
                    "pass": share <= 0.2})
    paper = next(r for r in results["builtins"] if r["scenario"] == "paper")
    for name in ("paper-push", "tray-carry", "tiago-push"):  # issue 18
        row = next((r for r in results["builtins"] if r["scenario"] == name), None)
        if row is not None:
            ratio = (row["seconds"] / row["samples"]) / (paper["seconds"] / paper["samples"])
            out.append({"target": f"plan({name}): time and cost per sample / plan(paper)'s "
                                  "(reported)", "before": "—",
                        "measured": f"{row['seconds'] * 1e3:.1f} ms, {ratio:.1f}x", "pass": None})
    return out


def markdown(results) -> str:
    before_note = results.get("before_note", "")
    lines = [f"Targets of issues 13, 18–22 and 29; *before* is {before_note}.", "",
             "| target | before | now | result |", "|---|---|---|---|"]
    for t in results["targets"]:
        verdict = "—" if t["pass"] is None else ("PASS" if t["pass"] else "FAIL")
        cells = [str(t[k]).replace("|", "\\|") for k in ("target", "before", "measured")]
        lines.append(f"| {' | '.join(cells)} | {verdict} |")
    old = {r["scenario"]: r for r in results.get("before_builtins", [])}
    lines += ["", "Every built-in scenario, `ballast.plan` median, before and now in this run "
              "(iterations and residual must stay the same or get better):", "",
              "| scenario | samples | before [ms] | now [ms] | speed-up | iterations before → now "
              "| residual before → now [m] | min degree now | per sample ÷ paper's |",
              "|---|---|---|---|---|---|---|---|---|"]
    paper = next(r for r in results["builtins"] if r["scenario"] == "paper")
    for r in results["builtins"]:
        b = old.get(r["scenario"])
        per_sample = (r["seconds"] / r["samples"]) / (paper["seconds"] / paper["samples"])
        lines.append(
            f"| {r['scenario']} | {r['samples']} | "
            + (f"{b['seconds'] * 1e3:.1f} | " if b else "— | ") + f"{r['seconds'] * 1e3:.1f} | "
            + (f"{b['seconds'] / r['seconds']:.1f}× | {b['iterations']} → " if b else "— | ")
            + f"{r['iterations']} | " + (f"{b['residual']:.3e} → " if b else "")
            + f"{r['residual']:.3e} | {r['min_degree']:.4f} | {per_sample:.1f}× |")
    lines += ["", "A level-3 plan's residual is to the rigid carry's correction, which is not "
              "its requirement (docs: guide/level3)."]
    if "batch_paired" in results:
        b, n = results["before_batch"], results["batch_paired"]
        lines += ["", f"`plan_many` of {n['plans']} paper plans, before and now back to back in "
                  f"this run: {b['plans_per_second']:.0f} → {n['plans_per_second']:.0f} plans/s "
                  f"on {n['workers']} threads ({b['serial_plans_per_second']:.0f} → "
                  f"{n['serial_plans_per_second']:.0f} plans/s on one)."]
    st, tg = results["plan_paper"], results["plan_tiago"]
    lines += ["", f"`plan(paper)`: median {st['median_seconds'] * 1e3:.2f} ms over "
              f"{st['runs']} runs ({st['samples']} samples); `plan(tiago-estop)`: "
              f"{tg['median_seconds'] * 1e3:.1f} ms ({tg['samples']} samples); by stage "
              "(medians):", "", "| stage | paper [ms] | tiago-estop [ms] |", "|---|---|---|"]
    lines += [f"| {k} | {v * 1e3:.2f} | {tg['stages'].get(k, float('nan')) * 1e3:.2f} |"
              for k, v in st["stages"].items()]
    lines += ["", "Profile of `plan(paper)` (cProfile, per plan; its own overhead inflates "
              "the times), the functions with the most own time:", "",
              "| function | calls | own [ms] | cumulative [ms] |", "|---|---|---|---|"]
    lines += [f"| `{r['function']}` | {r['calls']:.0f} | {r['own_ms']:.3f} | "
              f"{r['cumulative_ms']:.3f} |" for r in results["profile"]]
    lines += ["", "| reference | N | peer | time [ms] | iterations | max error [m] | "
              "rms error [m] |", "|---|---|---|---|---|---|---|"]
    for r in results["solvers"]:
        lines.append(f"| {r['reference']} | {r['samples']} | {r['peer']} | "
                     f"{r['seconds'] * 1e3:.2f} | {r['iterations']} | {r['max_error']:.2e} | "
                     f"{r['rms_error']:.2e} |")
    lines += ["", "| linear step | " + " | ".join(
        f"N={n:g}" for n in sorted({r['samples'] for r in results['linear_step']})) + " |",
        "|---|" + "---|" * len({r['samples'] for r in results['linear_step']})]
    for peer in LINEAR_PEERS:
        cells = [f"{r['seconds'] * 1e3:.3f} ms" for r in results["linear_step"]
                 if r["peer"] == peer]
        lines.append(f"| {peer} | " + " | ".join(cells) + " |")
    op = results.get("optimum")
    if op:
        lines += ["", "The optimum as a peer (benchmarks/optimum.py: the particle robots in CasADi, "
                  "IPOPT; the same drive, robot and valid region as a hard constraint). Level 1, "
                  "each optimum minimising its own measure:", "",
                  r"| scenario | ballast ∫q̈² | optimum ∫q̈² | ballast ∫\|q−q0\|² | optimum "
                  r"∫\|q−q0\|² | min degree ballast / optimum | ballast [ms] | optimum [s] |",
                  "|---|---|---|---|---|---|---|---|"]
        for row in op["level_1"]:
            b, q, d = row["ballast"], row["qdd"], row["dq"]
            lines.append(f"| {row['scenario']} | {b['int_qdd2']:.4g} | "
                         f"{q['measures']['int_qdd2']:.4g} | {b['int_dq2']:.4g} | "
                         f"{d['measures']['int_dq2']:.4g} | {row['ballast_min_degree']:.4f} / "
                         f"{q['min_degree']:.4f} | {row['plan_seconds'] * 1e3:.1f} | "
                         f"{q['seconds']:.2f}, {d['seconds']:.2f} |")
        lines += ["", "The fastest drive: the least time of the drive and the arm together "
                  "(5 ms transcription; checked at 1 ms with ballast's ZMP), the drive's limits "
                  "alone, and the frozen arm's:", "",
                  "| variant | ballast [s] | optimum [s] | ballast ÷ optimum | drive alone [s] | "
                  "frozen arm [s] | optimum at 1 ms: outside valid [mm] | peak joint speed "
                  "ballast / optimum [rad/s] | ballast [s] | optimum solve [s] (all tries) |",
                  "|---|---|---|---|---|---|---|---|---|---|"]
        for row in op["fastest"]:
            lines.append(f"| {row['variant']} | {row['ballast_duration']:.3f} | "
                         f"{row['optimum_duration']:.3f} | "
                         f"{row['ballast_duration'] / row['optimum_duration']:.3f} | "
                         f"{row['drive_only_duration']:.3f} | {row['frozen_duration']:.3f} | "
                         f"{row['optimum_outside_1ms'] * 1e3:.2f} | {row['ballast_peak_speed']:.2f} / "
                         f"{row['optimum_peak_speed']:.2f} | {row['ballast_seconds']:.2f} | "
                         f"{row['optimum_seconds']:.2f} ({row['optimum_tries_seconds']:.1f}) |")
    m = results["machine"]
    lines += ["", f"Machine: {m['cpus']} CPUs, Python {m['python']}, numpy {m['numpy']}; "
              f"medians of {results['runs']} runs after a warm-up, BLAS pinned to one thread "
              f"(threadpoolctl); the suite took "
              f"{results.get('seconds', 0):.0f} s."]
    return "\n".join(lines) + "\n"


def embed_in_page(page: Path, table: str) -> None:
    """Replace the text between the benchmarks page's markers with the new results."""
    start, end = "<!-- bench:start -->", "<!-- bench:end -->"
    text = page.read_text()
    if start in text and end in text:
        head, rest = text.split(start, 1)
        page.write_text(head + start + "\n" + table + end + rest.split(end, 1)[1])


def plot(results, path: Path) -> None:
    from matplotlib.figure import Figure

    fig = Figure(figsize=(7.0, 4.5), layout="constrained")
    ax = fig.subplots()
    for peer in LINEAR_PEERS:
        rows = [r for r in results["linear_step"] if r["peer"] == peer]
        ax.loglog([r["samples"] for r in rows], [r["seconds"] for r in rows], "o-",
                  label=f"{peer} (linear step)")
    rows = [r for r in results["solvers"] if r["peer"] == LOOP
            and r["reference"] == "random"]
    sc = results["solver_scaling"]
    pts = sorted({(r["samples"], r["seconds"]) for r in rows} | {(sc["samples"][1],
                                                                   sc["seconds"][1])})
    ax.loglog(*zip(*pts, strict=True), "s--", color="k", label="ballast full solve (random)")
    n = np.array([1e3, 1e6])
    ax.loglog(n, 1e-8 * n * np.log2(n), ":", color="0.5", label="∝ N log N")
    ax.set_xlabel("samples N")
    ax.set_ylabel("median wall time [s]")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    fig.suptitle("Time against horizon length")
    fig.savefig(path, dpi=120)


if __name__ == "__main__":
    sys.exit(main())
