"""The optimum as a peer: whole-body optimal control of ballast's problems (CasADi + IPOPT).

The paper's particle robots written in CasADi (Rodrigues' rotations along the chain, as
SPEC §2), the same vehicle motion, the same valid region as a hard constraint on the ZMP
(eqs. 1–3, accelerations by the second differences ballast's own ZMP uses), and an
objective of least arm motion:

- :func:`level_1`: the drive given; the arm's joint trajectory minimising ∫ q̈² dt, at rest
  at both ends, within its joint limits;
- :func:`fastest`: the drive derived too, along the scenario's straight line: the least
  time of the moving part with the vehicle's speed, acceleration, braking and jerk limits,
  the same rest before and after (the arm may move in it, as ballast's plans do), and the
  ZMP in the valid region; ``arm=False`` freezes the arm (a closed form then exists:
  tests).

Both are direct transcriptions on the sample grid (non-uniform second differences where
the moving part's step, a variable, meets the rest's). Extra ``bench`` (casadi).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from ballast import G

PRINT_LEVEL = 0  # IPOPT's (5 to debug)
ARM_WEIGHT = 1e-4  # [s per rad²/s³] of ∫ q̈² in the fastest drive's objective: a smooth arm
MAX_SECONDS = 20.0  # [s] of IPOPT per solve: a solve that runs away reports its status instead

__all__ = ["OptimalPlan", "arm_motion_measures", "fastest", "fastest_from", "level_1",
           "particle_positions"]


def _casadi():
    try:
        import casadi
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ImportError("the optimal-control peer needs casadi: pip install 'ballast[bench]'") \
            from exc
    return casadi


@dataclass(frozen=True)
class OptimalPlan:
    """An optimal-control solution.

    Attributes
    ----------
    t : (N,) array
        [s]
    q : (N, n) array
        [rad]
    position : (N, 2) array
        The vehicle in the world [m].
    zmp : (N, 2) array
        In O' [m], from the same transcription.
    duration : float
        [s] of the moving part.
    seconds : float
        IPOPT's wall time [s].
    status : str
        IPOPT's return status.
    """

    t: np.ndarray
    q: np.ndarray
    position: np.ndarray
    zmp: np.ndarray
    duration: float
    seconds: float
    status: str


def particle_positions(scenario: dict, q):
    """CasADi expressions (P, 3) of the particles in O' for joint values ``q`` (n,): the
    vehicle, one per link, the payload (SPEC §2's chain, from the scenario's mapping)."""
    ca = _casadi()
    origin = ca.DM(scenario["arm"]["base"])
    rot = ca.DM.eye(3)
    points = [ca.DM(scenario["vehicle"]["com"]).T]
    for j, joint in enumerate(scenario["arm"]["joints"]):
        a = np.asarray(joint["axis"], dtype=float)
        a = a / np.linalg.norm(a)
        k = ca.DM([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
        rot = rot @ (ca.DM.eye(3) + ca.sin(q[j]) * k + (1 - ca.cos(q[j])) * (k @ k))
        points.append((origin + rot @ ca.DM(joint["com"])).T)
        origin = origin + rot @ ca.DM(joint["link"])
    points.append(origin.T)
    return ca.vertcat(*points)


def _masses(scenario: dict) -> np.ndarray:
    return np.array([scenario["vehicle"]["mass"], *(j["mass"] for j in scenario["arm"]["joints"]),
                     scenario.get("payload", {}).get("mass", 0.0)], dtype=float)


def _zmp_function(scenario: dict):
    """f(q_prev, q, q_next, pose_prev, pose, pose_next, h_prev, h_next) → ZMP in O' (2,): the
    particles in the world at three samples, their second difference on a non-uniform grid,
    eqs. 1–3, then into the vehicle frame."""
    ca = _casadi()
    n = len(scenario["arm"]["joints"])
    m = ca.DM(_masses(scenario))
    qs = [ca.SX.sym(f"q{i}", n) for i in range(3)]
    poses = [ca.SX.sym(f"pose{i}", 3) for i in range(3)]  # x, y, yaw
    h0, h1 = ca.SX.sym("h0"), ca.SX.sym("h1")

    def world(q, pose):
        p = particle_positions(scenario, q)
        c, s = ca.cos(pose[2]), ca.sin(pose[2])
        x = pose[0] + c * p[:, 0] - s * p[:, 1]
        y = pose[1] + s * p[:, 0] + c * p[:, 1]
        return x, y, p[:, 2]

    w = [world(q, pose) for q, pose in zip(qs, poses, strict=True)]
    acc = [2 * ((w[2][d] - w[1][d]) / h1 - (w[1][d] - w[0][d]) / h0) / (h0 + h1) for d in range(3)]
    x, y, z = w[1]
    weight = ca.dot(m, acc[2] + G)
    zx = (ca.dot(m, (acc[2] + G) * x) - ca.dot(m, acc[0] * z)) / weight
    zy = (ca.dot(m, (acc[2] + G) * y) - ca.dot(m, acc[1] * z)) / weight
    c, s = ca.cos(poses[1][2]), ca.sin(poses[1][2])
    dx, dy = zx - poses[1][0], zy - poses[1][1]
    return ca.Function("zmp", [*qs, *poses, h0, h1], [ca.vertcat(c * dx + s * dy, -s * dx + c * dy)])


def _solve(ca, nlp, x0, lbx, ubx, lbg, ubg, max_iter: int = 3000):
    solver = ca.nlpsol("optimum", "ipopt", nlp, {
        "ipopt.print_level": PRINT_LEVEL, "print_time": False, "ipopt.sb": "yes",
        "ipopt.max_iter": max_iter, "ipopt.tol": 1e-6, "ipopt.constr_viol_tol": 1e-9,
        "ipopt.acceptable_tol": 1e-4, "ipopt.acceptable_iter": 5, "ipopt.max_cpu_time": MAX_SECONDS,
        "ipopt.mu_strategy": "adaptive"})
    start = time.perf_counter()
    out = solver(x0=x0, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg)
    seconds = time.perf_counter() - start
    return out, seconds, solver.stats()["return_status"]


def _inside_valid(ca, normals: np.ndarray, offsets: np.ndarray, zmp):
    """(g, lower, upper): ``normals @ zmp <= offsets`` at every sample of ``zmp`` (2, M)."""
    m = zmp.shape[1]
    return (ca.vec(ca.mtimes(ca.DM(normals), zmp)), np.full(len(offsets) * m, -np.inf),
            np.tile(offsets, m))


def _at_rest(ca, q, q0):
    """(g, lower, upper): the arm (n, N) at ``q0`` over its first two samples, at rest over its
    last two."""
    g = ca.vertcat(ca.vec(q[:, 0] - q0), ca.vec(q[:, 1] - q0), ca.vec(q[:, -1] - q[:, -2]))
    zero = np.zeros(g.shape[0])
    return g, zero, zero


def _padded(zmp: np.ndarray) -> np.ndarray:
    """The transcription's ZMP (N − 2, 2) with the two end samples their neighbours'."""
    return np.vstack([zmp[:1], zmp, zmp[-1:]])


def _limits(scenario: dict) -> np.ndarray:
    return np.radians([j["limits"] for j in scenario["arm"]["joints"]])


def level_1(scenario: dict, t: np.ndarray, pose: np.ndarray, valid_normals: np.ndarray,
            valid_offsets: np.ndarray, q_start: np.ndarray, objective: str = "qdd") -> OptimalPlan:
    """The least arm motion keeping the ZMP in the valid region on a given drive.

    Parameters
    ----------
    scenario : dict
        The particle scenario's mapping (its TOML).
    t : (N,) array
        Uniform sample times [s].
    pose : (N, 3) array
        The vehicle's x, y [m], yaw [rad].
    valid_normals, valid_offsets : (E, 2), (E,) arrays
        The valid region, ``normals @ zmp <= offsets``.
    q_start : (N, n) array
        The initial guess (ballast's plan is a good one); the arm starts and ends at rest at
        the initial posture's first row and its own last value.
    objective : {"qdd", "dq"}
        ∫ q̈² dt (second differences), or ∫ |q − q0|² dt.
    """
    ca = _casadi()
    n_s, n = q_start.shape
    dt = float(t[1] - t[0])
    q = ca.MX.sym("q", n, n_s)
    f = _zmp_function(scenario).map(n_s - 2)
    p = ca.DM(pose.T)
    h = ca.DM.ones(1, n_s - 2) * dt
    zmp = f(q[:, :-2], q[:, 1:-1], q[:, 2:], p[:, :-2], p[:, 1:-1], p[:, 2:], h, h)  # (2, N-2)
    qdd = (q[:, 2:] - 2 * q[:, 1:-1] + q[:, :-2]) / dt**2
    cost = ca.sumsqr(qdd) * dt if objective == "qdd" else \
        ca.sumsqr(q - ca.repmat(ca.DM(q_start[0]), 1, n_s)) * dt
    parts = (_inside_valid(ca, valid_normals, valid_offsets, zmp), _at_rest(ca, q, q_start[0]))
    g = ca.vertcat(*(part[0] for part in parts))
    lbg, ubg = (np.concatenate([part[k] for part in parts]) for k in (1, 2))
    lim = _limits(scenario)
    out, seconds, status = _solve(ca, {"x": ca.vec(q), "f": cost, "g": g},
                                  np.asarray(q_start).reshape(-1), np.tile(lim[:, 0], n_s),
                                  np.tile(lim[:, 1], n_s), lbg, ubg)
    q_opt = np.asarray(out["x"]).reshape(n_s, n)
    zmp_fn = ca.Function("z", [q], [zmp])
    z = _padded(np.asarray(zmp_fn(q_opt.T)).T)
    return OptimalPlan(t=t, q=q_opt, position=pose[:, :2], zmp=z, duration=float("nan"),
                       seconds=seconds, status=status)


def fastest(scenario: dict, valid_normals: np.ndarray, valid_offsets: np.ndarray, *,
            step: float = 0.01, arm: bool = True, guess=None,
            stability: bool = True, fixed: bool = False) -> OptimalPlan:
    """The least time of a straight rest-to-rest drive and the arm together.

    Parameters
    ----------
    scenario : dict
        A particle scenario with ``[motion] kind = "s-curve"`` (its start, goal and limits)
        and ``[solver] rest``.
    valid_normals, valid_offsets : arrays
        The valid region in O'.
    step : float
        [s] the rest's sample step, and about the moving part's (its count is fixed from
        ``duration_guess``; the step scales with the duration).
    arm : bool
        False: the arm frozen at its initial posture.
    stability : bool
        False: no ZMP constraint (the drive's own limits alone: the bound of any plan).
    fixed : bool
        Hold the moving part's duration at the guess's: the least arm motion that keeps
        that drive's ZMP valid (a feasible start for the free-time problem, :func:`fastest_from`).
    guess : (duration, t, distance, q), optional
        A motion to start from (ballast's plan: the moving part's duration [s], its sample
        times (M,) [s] with the moving part starting at ``rest``, the distance driven (M,)
        [m] and the joints (M, n) [rad]); it sizes the moving part's grid. Default a
        trapezoid at the limits and the arm at rest.
    """
    ca = _casadi()
    mo = scenario["motion"]
    start, goal = np.asarray(mo["start"], float), np.asarray(mo["goal"], float)
    dist = float(np.linalg.norm(goal - start))
    heading = float(np.arctan2(*(goal - start)[::-1]))
    vmax, amax = mo["max_speed"], mo["max_accel"]
    dmax, jmax = mo.get("max_decel", amax), mo["max_jerk"]
    rest = scenario["solver"]["rest"]
    n_joints = len(scenario["arm"]["joints"])
    q0 = np.radians([j["initial"] for j in scenario["arm"]["joints"]])
    if guess is None:  # the drive's own limits: a trapezoid, or a triangle if it is short
        peak = min(vmax, np.sqrt(2 * dist * amax * dmax / (amax + dmax)))
        duration_guess = dist / peak + peak / (2 * amax) + peak / (2 * dmax)
    else:
        duration_guess = float(guess[0])
    n_rest = int(round(rest / step))
    n_move = max(int(round(duration_guess / step)), 20)
    n_s = 2 * n_rest + n_move + 1  # nodes: rest [0, n_rest], moving, rest after
    T = ca.MX.sym("T")
    s_move = ca.MX.sym("s", n_move - 1)  # the moving part's inner nodes
    s = ca.vertcat(ca.DM.zeros(n_rest + 1), s_move, ca.DM.ones(n_rest + 1) * dist)
    h_move = T / n_move
    hs = ca.vertcat(ca.DM.ones(n_rest) * step, ca.repmat(h_move, n_move, 1),
                    ca.DM.ones(n_rest) * step)  # (n_s - 1,) the steps between nodes
    if arm:
        qv = ca.MX.sym("q", n_joints, n_s)
        q = qv
    else:
        qv = None
        q = ca.repmat(ca.DM(q0), 1, n_s)
    c, si = np.cos(heading), np.sin(heading)
    pose = ca.vertcat(start[0] + c * s.T, start[1] + si * s.T, ca.DM.ones(1, n_s) * heading)
    f = _zmp_function(scenario).map(n_s - 2)
    zmp = f(q[:, :-2], q[:, 1:-1], q[:, 2:], pose[:, :-2], pose[:, 1:-1], pose[:, 2:],
            hs[:-1].T, hs[1:].T)
    g, lbg, ubg = [], [], []
    if stability:
        for lists, part in zip((g, lbg, ubg), _inside_valid(ca, valid_normals, valid_offsets, zmp),
                               strict=True):
            lists.append(part)
    # the vehicle along the moving part (and the nodes that touch the rest): finite differences
    a0, a1 = n_rest - 2, n_rest + n_move + 2
    sm = s[a0:a1 + 1]
    v = (sm[1:] - sm[:-1]) / h_move
    a = (v[1:] - v[:-1]) / h_move
    j = (a[1:] - a[:-1]) / h_move
    for expr, lo, hi in ((v, 0.0, vmax), (a, -dmax, amax), (j, -jmax, jmax)):
        g.append(expr)
        lbg.append(np.full(expr.shape[0], lo))
        ubg.append(np.full(expr.shape[0], hi))
    x = [T, s_move]
    lbx = [np.array([duration_guess if fixed else 0.2 * duration_guess]), np.full(n_move - 1, 0.0)]
    ubx = [np.array([duration_guess if fixed else 5.0 * duration_guess]), np.full(n_move - 1, dist)]
    t_nodes = np.concatenate([np.arange(n_rest + 1) * step,
                              rest + np.arange(1, n_move) * duration_guess / n_move,
                              rest + duration_guess + np.arange(n_rest + 1) * step])
    if guess is None:
        guess_s = dist * (0.5 - 0.5 * np.cos(np.pi * np.arange(1, n_move) / n_move))
        guess_q = np.tile(q0, (n_s, 1))
    else:
        guess_s = np.interp(t_nodes[n_rest + 1:n_rest + n_move], guess[1], guess[2])
        guess_q = np.column_stack([np.interp(t_nodes, guess[1], guess[3][:, k])
                                   for k in range(n_joints)])
    x0 = [np.array([duration_guess]), guess_s]
    objective = 0 * T if fixed else T
    if arm:
        lim = _limits(scenario)
        qdd = 2 * ((q[:, 2:] - q[:, 1:-1]) / ca.repmat(hs[1:].T, n_joints, 1)
                   - (q[:, 1:-1] - q[:, :-2]) / ca.repmat(hs[:-1].T, n_joints, 1)) \
            / ca.repmat((hs[1:] + hs[:-1]).T, n_joints, 1)
        objective = objective + ARM_WEIGHT * ca.sumsqr(qdd) * step  # the least arm motion
        for lists, part in zip((g, lbg, ubg), _at_rest(ca, q, q0), strict=True):
            lists.append(part)
        x.append(ca.vec(qv))
        lbx.append(np.tile(lim[:, 0], n_s))
        ubx.append(np.tile(lim[:, 1], n_s))
        x0.append(guess_q.reshape(-1))
    out, seconds, status = _solve(ca, {"x": ca.vertcat(*x), "f": objective,
                                       "g": ca.vertcat(*g)},
                                  np.concatenate(x0), np.concatenate(lbx), np.concatenate(ubx),
                                  np.concatenate(lbg), np.concatenate(ubg))
    sol = np.asarray(out["x"]).ravel()
    t_move = float(sol[0])
    s_opt = np.concatenate([np.zeros(n_rest + 1), sol[1:n_move], np.full(n_rest + 1, dist)])
    q_opt = sol[n_move:].reshape(n_s, n_joints) if arm else np.tile(q0, (n_s, 1))
    steps = np.concatenate([np.full(n_rest, step), np.full(n_move, t_move / n_move),
                            np.full(n_rest, step)])
    t = np.concatenate([[0.0], np.cumsum(steps)])
    zmp_fn = ca.Function("z", [T, s_move, *([qv] if arm else [])], [zmp])
    z = _padded(np.asarray(zmp_fn(sol[0], sol[1:n_move], *([q_opt.T] if arm else []))).T)
    position = start + np.outer(s_opt, [c, si])
    return OptimalPlan(t=t, q=q_opt, position=position, zmp=z, duration=t_move, seconds=seconds,
                       status=status)


def fastest_from(scenario: dict, valid_normals: np.ndarray, valid_offsets: np.ndarray, guess, *,
                 step: float = 0.01) -> tuple[OptimalPlan, float]:
    """:func:`fastest` from a feasible drive (ballast's plan), two ways, the better solved one
    kept: straight from it, and in two stages (its duration held while the arm's least
    motion is found, then freed from there). IPOPT stalls on one or the other on the fast
    variants; a solve stopped by ``MAX_SECONDS`` does not count. Returns the kept solution
    (its ``seconds`` its own solve's) and the seconds of every try [s]."""
    ok = ("Solve_Succeeded", "Solved_To_Acceptable_Level")
    direct = fastest(scenario, valid_normals, valid_offsets, step=step, guess=guess)
    held = fastest(scenario, valid_normals, valid_offsets, step=step, guess=guess, fixed=True)
    tries = [direct]
    spent = direct.seconds + held.seconds
    if held.status in ok:
        start = (held.duration, held.t, np.linalg.norm(held.position - held.position[0], axis=1),
                 held.q)
        staged = fastest(scenario, valid_normals, valid_offsets, step=step, guess=start)
        spent += staged.seconds
        tries.append(staged)
    solved = [t for t in tries if t.status in ok]
    best = min(solved, key=lambda t: t.duration) if solved else direct
    return best, spent


def arm_motion_measures(t: np.ndarray, q: np.ndarray, q0: np.ndarray) -> dict:
    """∫ q̈² dt [rad²/s³] (second differences, uniform ``t``) and ∫ |q − q0|² dt [rad² s]."""
    dt = float(t[1] - t[0])
    qdd = (q[2:] - 2 * q[1:-1] + q[:-2]) / dt**2
    return {"int_qdd2": float(np.sum(qdd**2) * dt),
            "int_dq2": float(np.sum((q - q0) ** 2) * dt)}
