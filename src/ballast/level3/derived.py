"""Level 3 as the paper defines it (:doc:`/guide/level3`): only the endpoint's task is given; the
vehicle's motion and the arm's are derived together.

What chooses the vehicle's motion
---------------------------------
The endpoint's path fixes where the vehicle can be up to one freedom along it: how far the
arm reaches ahead, ``x̄(t) = x̄₀ + δ(t)`` in O' (its sideways place ȳ₀ and its height are
the task's and the initial posture's). The vehicle follows at
``P = e − R(ψ)(x̄, ȳ₀)`` with its heading from :mod:`ballast.level3.carry`: a
differential drive's along its own velocity (its kinematics), a holonomic base's held
through the task (it need not turn where its endpoint does: a heading that follows the
endpoint's raw tangent swings the base around it, at rates no vehicle has), or, where
holding it breaks a limit or leaves the valid region, turned as the rigid carry's. The **reach
offset δ is ballast's new ballast**: when the vehicle brakes harder than the endpoint
can, the heavy vehicle decelerates less than the payload while the arm pulls the payload
back over the wheels, and both shift the ZMP backward. Linearised about a motion (:func:`_linear_model`),

.. math:: \\bar p_{zmp} \\approx \\bar p^{(k)}_{zmp} + c(t)\\,(δ − δ^{(k)})
          + h\\,(\\ddot δ − \\ddot δ^{(k)}),

with ``c`` the moving masses' share of the endpoint's shift (the static lever) and ``h``
the height-weighted mass that a shift accelerates against the world. This is an
oscillator, not the paper's unstable eq. 9: a periodic (FFT) solution would sit on its
resonance, so δ comes from a linear programme over knots 40 ms apart
(:func:`_solve_offset`, HiGHS through scipy), which

- follows the rigid carry's potential-field correction where that was moved (eq. 4's
  target, the paper's step 2), as closely as it can (L1),
- keeps the ZMP inside the valid region everywhere (a heavily weighted slack),
- keeps the vehicle's speed, acceleration, braking and jerk along its own path, its lateral
  acceleration across it and (a differential drive's) its yaw rate within its limits:
  hard constraints, at 95 % of each for what the linearisation leaves out; only where no
  offset keeps them (the endpoint's own task asks more of the vehicle) are they soft,
  weighted far above the ZMP, and the plan says which limit, where and by how much,
- keeps the reach within what the arm can do at the initial posture's height (found by
  inverse kinematics),
- starts and ends at rest with the arm at its initial place, and prefers a smooth δ (a
  small weight on its jerk).

Takanishi's iteration then re-linearises about the true nonlinear ZMP of the last δ (the
arm meeting the task by inverse kinematics) a few times, keeping the iterate whose drive
keeps the limits, then whose ZMP stays valid, then the most stable. Last, where the arm
has joints beyond the task, its null space balances what is left (level 2's compensation,
with the task in O' that δ gives). Each candidate is a whole plan; the best one is kept
(feasibility, then the minimum stability degree), and it is never less stable than the
rigid carry unless it is feasible (:func:`~ballast.planner.core.keep_better`), where the
vehicle can drive the rigid carry: where neither helps, the plan is the rigid carry and
says so. A rigid carry beyond the vehicle's limits is the comparison only.

A plan is feasible when its own ZMP stays in the valid region and its own limits hold
(the joints', the contacts' friction, the vehicle's). The **rigid carry** (:doc:`/guide/level3`) is the
comparison, not a requirement: the arm frozen at its initial posture and the vehicle alone
carrying the endpoint along its task, heading along the endpoint path's tangent
(:func:`~ballast.level3.carry.carry_heading`: held at rest and below 0.05 m/s, turning
within the yaw-rate limit). Its ZMP is the plan's ``zmp_free``, its correction
``zmp_target``; where it falls short (beyond the prohibitive boundary, beyond the
potential field's reach, beyond the vehicle's limits) is summary.json's ``rigid.spans``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace

import numpy as np
from scipy import sparse

from ..compensation.bspline_lp import ClampedSpline, LinearProgramme, worst_in_windows
from ..compensation.ik import solve_task
from ..constants import G
from ..endpoint.force import build_force
from ..endpoint.task import EndpointTask
from ..endpoint.world_task import WorldTask, build_world_task
from ..exceptions import NumericalError, ScenarioError
from ..frames import rotate_to_vehicle
from ..model import RobotModel
from ..motion import VehicleMotion, path_frame
from ..planner.core import keep_better, plan_motion
from ..planner.feasibility import baseline_spans
from ..planner.problem import Baseline, Drive, Setting, Start, build_setting, uncorrected_zmp
from ..planner.result import Plan
from ..scenario import Scenario
from ..spans import Span
from ..stability.limits import vehicle_limits
from ..stability.potential import correct_zmp
from ..stability.regions import StabilityRegions
from .carry import LOOK_AHEAD_MIN, carried_motion, carry_heading, look_ahead_heading

__all__ = ["Carry", "plan_world_task", "vehicle_limit_spans"]

_KNOT = 0.04  # [s] spacing of the reach offset's B-spline knots
_POINT = 0.01  # [s] spacing of the linear programme's constraint points
_VALID_MARGIN = 0.001  # [m] inside the valid region, for what the linearisation leaves out
_CLAMPED = 4  # B-spline coefficients held at zero at each end
_W_TRACK = 0.1  # weight of the target's L1 error (the valid region's slack weighs more)
_LIMIT_MARGIN = 0.95  # share of the vehicle's limits the linear programme may use
_ITERATIONS = 8  # re-linearisations of the reach offset about the true ZMP
_REACH_STEP = 0.005  # [m] resolution of the reach search
_REACH_MAX = 1.0  # [m] searched each way
_W_VALID = 20.0  # weight of the valid region's slack against the target's L1 error
_W_JERK = 2e-4  # [m / (m/s³)] weight of δ's jerk
_W_LIMIT = 100.0  # [m / (m/s²)] weight of a vehicle limit's excess (soft, far above the ZMP's)


@dataclass(frozen=True)
class Carry:
    """Level 3's record beside the plan: the world task and the rigid carry.

    Attributes
    ----------
    task_world : (N, 3) array
        The endpoint's task in O-XYZ [m].
    pose_free : (N, 3) array
        The rigid carry's vehicle pose: x, y [m], yaw [rad].
    q_free : (N, n) array
        Its joints: the initial posture (or, without a rigid carry, the arm meeting the task
        with the vehicle at the rigid carry's place).
    rigid : bool
        Whether a rigid carry exists (the task's height is the initial posture's).
    feasible_rigid : bool
    min_degree_rigid : float or None
    reach_offset : (N,) array
        δ: how much further the endpoint is ahead in O' than at the initial posture [m].
    reach_limits : (2,) array
        The reach offsets the arm can make at the initial height [m].
    chosen : str
        Which candidate the plan is: ``"reach"`` (the vehicle's offset alone),
        ``"reach+null_space"`` or ``"rigid"`` (nothing helped).
    heading : str
        The derived drive's heading: ``"held"`` or ``"turned"`` (a holonomic base: its first
        heading, or turning as the rigid carry does), ``"kinematic"`` (a differential drive),
        ``"tangent"`` (the rigid carry itself).
    spans_rigid : tuple of Span
        Where the rigid carry falls short: its un-corrected ZMP beyond the prohibitive
        boundary or beyond the potential field's reach, its drive beyond the vehicle's
        limits. They are the baseline's, not the plan's.
    """

    task_world: np.ndarray
    pose_free: np.ndarray
    q_free: np.ndarray
    rigid: bool
    feasible_rigid: bool
    min_degree_rigid: float | None
    reach_offset: np.ndarray
    reach_limits: np.ndarray
    chosen: str
    spans_rigid: tuple = ()
    heading: str = "tangent"

    def summary(self) -> dict:
        return {"min_degree_rigid": self.min_degree_rigid,
                "feasible_rigid": bool(self.feasible_rigid),
                "rigid": {"exists": bool(self.rigid), "min_degree": self.min_degree_rigid,
                          "feasible": bool(self.feasible_rigid),
                          "spans": [span.as_dict() for span in self.spans_rigid]},
                "level3": {"chosen": self.chosen, "heading": self.heading,
                           "reach_offset_min": float(self.reach_offset.min()),
                           "reach_offset_max": float(self.reach_offset.max()),
                           "reach_limits": [float(v) for v in self.reach_limits]}}

    def columns(self, joint_names) -> dict[str, np.ndarray]:
        """plan.csv's extra columns: the rigid carry's pose and joints, the reach offset."""
        cols = {"x_free": self.pose_free[:, 0], "y_free": self.pose_free[:, 1],
                "yaw_free": self.pose_free[:, 2]}
        cols |= {f"q_free_{name}": self.q_free[:, i] for i, name in enumerate(joint_names)}
        cols["reach_offset"] = self.reach_offset
        return cols


def _task_in_vehicle(robot: RobotModel, spec, task: WorldTask, reach: np.ndarray,
                     lateral: float) -> EndpointTask:
    """The O' task that puts the endpoint on its world task when the vehicle carries it at
    ``(reach, lateral)``: that point at the task's height, the initial orientation if held."""
    position = np.column_stack([reach, np.full(len(reach), lateral), task.position[:, 2]])
    rotation = None
    if spec.orientation:
        rotation = np.broadcast_to(robot.endpoint_orientation(robot.frozen())[0],
                                   (len(reach), 3, 3))
    return EndpointTask(position=position, rotation=rotation, tolerance=float(spec.tolerance))


def _reach_limits(robot: RobotModel, spec, height_range: tuple[float, float]) -> np.ndarray:
    """(2,) array: the most negative and positive reach offsets δ [m] the arm makes, with the
    task's orientation, at every height the task asks for, from the initial posture (each
    offset by inverse kinematics; the range stops at the first offset it cannot meet)."""
    e0 = robot.frozen().endpoint[0]
    steps = np.arange(0.0, _REACH_MAX + 1e-12, _REACH_STEP)
    offsets = np.concatenate([-steps[::-1], steps[1:]])
    ok = np.ones(len(offsets), dtype=bool)
    for z in sorted(set(height_range)):
        position = np.column_stack([e0[0] + offsets, np.full(len(offsets), e0[1]),
                                    np.full(len(offsets), z)])
        rotation = None
        if spec.orientation:
            rotation = np.broadcast_to(robot.endpoint_orientation(robot.frozen())[0],
                                       (len(offsets), 3, 3))
        target = EndpointTask(position, rotation, float(spec.tolerance))
        ik = solve_task(robot, target, np.broadcast_to(robot.q0, (len(offsets), robot.n_joints)),
                        max_iterations=60)
        ok &= (ik.task_error <= 0.5 * spec.tolerance) & ~ik.at_limit
        if ik.orientation_error is not None:
            ok &= ik.orientation_error <= 0.5 * spec.tolerance
    mid = len(steps) - 1  # offset 0
    if not ok[mid]:
        return np.zeros(2)
    lo = mid
    while lo > 0 and ok[lo - 1]:
        lo -= 1
    hi = mid
    while hi < len(offsets) - 1 and ok[hi + 1]:
        hi += 1
    return np.array([offsets[lo], offsets[hi]])


def _linear_model(robot: RobotModel, spec, motion: VehicleMotion) -> tuple[np.ndarray, np.ndarray]:
    """The ZMP's sensitivity to the reach offset at the initial posture, in O'.

    A unit δ moves body ``b`` by ``D_b`` in O' (the task's inverse kinematics: the
    minimum-norm joint motion, ``δq = J_t⁺ x̂``) and the vehicle back by one along x̄. In the
    world, body ``b`` moves by ``w_b = D_b − x̂`` (the vehicle's bodies by ``−x̂``); the ZMP in
    O' moves by

    .. math:: c = \\frac{\\sum_b m_b D_{b,xy}}{M} - \\frac{\\sum_b m_b D_{b,z}}{M g} \\bar a(t),
              \\qquad h = \\frac{\\sum_b m_b z_b (\\hat x - D_b)_{xy}}{M g}

    (``ā`` the vehicle's acceleration in O'): per δ and per δ̈.

    Returns
    -------
    c : (N, 2) array
    h : (2,) array
        [s²]
    """
    kin = robot.frozen()
    m = 6 if spec.orientation else 3
    jac = robot.endpoint_jacobian(kin)[0, :m]
    shift = np.zeros(m)
    shift[0] = 1.0
    dq = np.linalg.pinv(jac, rcond=1e-9) @ shift
    eps = 1e-6
    p0 = kin.particles[0]
    d = (robot.forward(robot.q0[None] + eps * dq[None]).particles[0] - p0) / eps  # (B, 3)
    mass, total = robot.masses, robot.total_mass

    acc = motion.acceleration_vehicle  # (N, 2)
    rise = (mass @ d[:, 2]) / (total * G)
    c = (mass @ d[:, :2])[None, :] / total - rise * acc
    w = d.copy()
    w[:, 0] -= 1.0
    h = -(mass * p0[:, 2]) @ w[:, :2] / (total * G)
    return c, h


def _points(t: np.ndarray, zmp: np.ndarray, regions: StabilityRegions) -> np.ndarray:
    """The linear programme's constraint points [s]: every ``_POINT`` seconds, and in each
    such window the sample where the ZMP is closest to (or furthest beyond) the valid
    region's edge, so that a braking pulse a few tens of milliseconds wide is not missed."""
    dt = float(t[1] - t[0])
    stride = max(1, int(round(_POINT / dt)))
    worst = 1 + worst_in_windows(zmp[1:-1], regions.valid, stride)
    regular = np.arange(stride, len(t) - 1, stride)
    return t[np.union1d(regular, worst)]


def _solve_offset(basis: ClampedSpline, coef: np.ndarray, zmp: np.ndarray, t: np.ndarray,
                  c: np.ndarray, h: np.ndarray, target: np.ndarray, moved: np.ndarray,
                  regions: StabilityRegions, current: VehicleMotion, limits,
                  reach: np.ndarray, home: float, hard: bool) -> np.ndarray | None:
    """One linear programme for the reach offset's coefficients (see the module's text),
    linearised about the motion of ``coef`` (``current``, the vehicle's drive) whose true ZMP
    is ``zmp`` (N, 2); returns the new coefficients, or None when it has no solution.
    ``reach`` (2,) bounds the offset [m]; ``home`` is the endpoint's x̄ at the initial
    posture [m].

    Variables: the K coefficients (the first and last ``_CLAMPED`` zero), the target's L1
    error at the moved points (τ), the valid region's slack per point (σ), each vehicle
    limit's slack per point (acceleration, speed, lateral acceleration, yaw rate) and the
    jerk's per knot interval (μ), and |δ⃛| per interval (ω). ``hard``: the limits' slacks
    are zero, the vehicle keeps every limit (at ``_LIMIT_MARGIN`` of it, room for what the
    linearisation leaves out); else they are soft, weighted far above the ZMP's slack, for
    a task that asks more of the vehicle than its limits (the plan then says by how much).

    The vehicle's limits are along and across its own path (:func:`path_frame`). In the
    heading's frame a change δ of the reach moves the vehicle by ``−(δ, 0)``, turning at
    ψ̇: its velocity by ``−(δ̇, ψ̇ δ)``, its acceleration by ``−(δ̈ − ψ̇² δ, ψ̈ δ + 2 ψ̇ δ̇)``;
    with ``(α, β)`` the path's direction in that frame (α = 1, β = 0 for a differential
    drive), the path's speed, acceleration along and across follow by projection. A
    differential drive's yaw rate is ``ψ̇ = ė · n̂ / x̄``: linearised, ``δψ̇ = −ψ̇ δ / x̄``.
    """
    pts = _points(t, zmp, regions)
    value, rate, accel = basis.design(pts)
    m, k, n_j = len(pts), basis.size, basis.jerk.shape[0]

    def at(values: np.ndarray) -> np.ndarray:
        if values.ndim == 1:
            return np.interp(pts, t, values)
        return np.column_stack([np.interp(pts, t, values[:, j]) for j in range(values.shape[1])])

    z0, c_p, tgt = at(zmp), at(c), at(target)
    tracked = np.flatnonzero(np.interp(pts, t, moved.astype(float)) > 0.5)
    d_cur, a_cur = value @ coef, accel @ coef
    base = z0 - c_p * d_cur[:, None] - np.outer(a_cur, h)  # ZMP_lin = base + lin @ coef
    lin = [(sparse.diags(c_p[:, j]) @ value + h[j] * accel).tocsr() for j in range(2)]
    lp = LinearProgramme({"coef": k, "tau": len(tracked), "sigma": m, "accel": m, "speed": m,
                          "lateral": m, "yaw": m, "mu": n_j, "omega": n_j})
    if len(tracked):  # ±û·(ZMP_lin − target) ≤ τ, û the way the offset moves the ZMP
        u = c_p[tracked] / np.maximum(np.linalg.norm(c_p[tracked], axis=1), 1e-12)[:, None]
        a = sparse.diags(u[:, 0]) @ lin[0][tracked] + sparse.diags(u[:, 1]) @ lin[1][tracked]
        b0 = np.einsum("ij,ij->i", u, base[tracked] - tgt[tracked])
        lp.add(a, -b0, "tau")
        lp.add(-a, b0, "tau")
    for normal, offset in zip(regions.valid.normals, regions.valid.offsets, strict=True):
        lp.add(normal[0] * lin[0] + normal[1] * lin[1],
               offset - _VALID_MARGIN - base @ normal, "sigma")
    # the vehicle about the current motion: each quantity is q = q₀ − D c, with q₀ the
    # current value plus D c_cur (its value without the offset)
    frame = path_frame(current, limits.holonomic)
    alpha, beta = at(rotate_to_vehicle(frame.tangent, current.yaw)).T  # the path in O'
    w = at(current.yaw_rate)
    w_dot = at(np.gradient(current.yaw_rate, current.dt))

    def diag(v: np.ndarray):
        return sparse.diags(v)

    d_speed = diag(alpha) @ rate + diag(beta * w) @ value
    d_accel = diag(alpha) @ accel - diag(alpha * w**2 - beta * w_dot) @ value \
        + diag(2 * beta * w) @ rate
    d_lateral = -diag(beta) @ accel + diag(beta * w**2 + alpha * w_dot) @ value \
        + diag(2 * alpha * w) @ rate
    forward = at(frame.direction) >= 0.0  # backing up, speeding up is the negative side
    checks = [("accel", d_accel, at(frame.accel),
               (np.where(forward, limits.max_accel, limits.decel),
                np.where(forward, limits.decel, limits.max_accel))),
              ("speed", d_speed, at(frame.speed), (limits.max_speed, limits.max_speed)),
              ("lateral", d_lateral, at(frame.lateral),
               (limits.lateral_limit, limits.lateral_limit))]
    if limits.max_yaw_rate is not None and not limits.holonomic:
        bound = np.radians(limits.max_yaw_rate)
        checks.append(("yaw", diag(w / (home + d_cur)) @ value, w, (bound, bound)))
    for name, design, now, (upper, lower) in checks:
        v0 = now + design @ coef
        lp.add(-design, _LIMIT_MARGIN * upper - v0, name)
        lp.add(design, _LIMIT_MARGIN * lower + v0, name)
    # δ⃛ is constant on each knot interval; the drive's own jerk steps inside one: bound its
    # extremes over the interval
    starts = np.minimum(np.searchsorted(current.t, basis.knots[3:-4]), len(current.t) - 1)
    j_max = _LIMIT_MARGIN * limits.max_jerk
    j_cur = basis.jerk @ coef
    if limits.holonomic:
        # the whole jerk vector in the heading's frame, (j_x − δ⃛, j_y) (the turn's own terms
        # left to the iteration): |j_x − δ⃛| ≤ √(J² − j_y²) over each interval
        jerk = np.gradient(current.acceleration, current.dt, axis=0)
        j_x, j_y = rotate_to_vehicle(jerk, current.yaw).T
        room = np.sqrt(np.maximum(j_max**2 - np.maximum.reduceat(j_y**2, starts), 0.0))
        lp.add(-basis.jerk, room - np.maximum.reduceat(j_x, starts) - j_cur, "mu")
        lp.add(basis.jerk, room + np.minimum.reduceat(j_x, starts) + j_cur, "mu")
    else:  # along the heading: j = j₀ − δ⃛
        lp.add(-basis.jerk, j_max - np.maximum.reduceat(frame.jerk, starts) - j_cur, "mu")
        lp.add(basis.jerk, j_max + np.minimum.reduceat(frame.jerk, starts) + j_cur, "mu")
    lp.add(basis.jerk, np.zeros(n_j), "omega")
    lp.add(-basis.jerk, np.zeros(n_j), "omega")
    bounds = [(reach[0], reach[1])] * k + [(0.0, None)] * (lp.n - k)
    for i in (*range(_CLAMPED), *range(k - _CLAMPED, k)):  # at rest, the arm home, at both ends
        bounds[i] = (0.0, 0.0)
    if hard:
        for name in ("accel", "speed", "lateral", "yaw", "mu"):
            start, size = lp.offsets[name]
            bounds[start:start + size] = [(0.0, 0.0)] * size
    x = lp.solve({"tau": _W_TRACK, "sigma": _W_VALID, "accel": _W_LIMIT, "speed": _W_LIMIT,
                  "lateral": _W_LIMIT, "yaw": _W_LIMIT, "mu": _W_LIMIT, "omega": _W_JERK},
                 bounds)
    return None if x is None else x[:k]


def vehicle_limit_spans(motion: VehicleMotion, limits, whose: str = "the derived drive"
                        ) -> list[Span]:
    """Where the derived drive breaks the vehicle's limits (:doc:`/guide/level3`), as spans with their
    peak (:func:`~ballast.stability.limits.vehicle_limits`): speed, acceleration, braking
    and jerk along the vehicle's own path, lateral acceleration across it
    (:func:`~ballast.motion.path_frame`), yaw rate, and for a differential drive a velocity
    across its heading."""
    frame = path_frame(motion, limits.holonomic)
    return [span for limit in vehicle_limits(limits) for span in limit.spans(motion, frame, whose)]


def _grade(regions: StabilityRegions, zmp: np.ndarray, motion: VehicleMotion,
           limits) -> tuple:
    """How good an iterate of the reach offset is, to compare by: whether its drive is
    within the vehicle's limits (they are hard), whether its ZMP is in the valid region,
    then how far inside the valid region its ZMP stays [m]."""
    inside = float(regions.valid.signed_distance(zmp).min())
    return (not vehicle_limit_spans(motion, limits), inside >= 0.0, inside)


def _score(plan: Plan) -> tuple:
    return (plan.feasible, float(plan.degree.min()))


def plan_world_task(scenario: Scenario) -> Plan:
    """Level 3: derive the vehicle's motion and the arm's from the endpoint's world task.

    Returns
    -------
    Plan
        With ``plan.carry`` (a :class:`Carry`); always a plan, the best candidate (see the
        module's text), with spans where it falls short.
    """
    started = time.perf_counter()
    spec, limits = scenario.task, scenario.motion
    setting = build_setting(scenario)
    robot, regions = setting.robot, setting.regions
    task = build_world_task(spec, scenario.solver.dt, scenario.solver.rest)
    n = len(task.t)
    force = build_force(scenario.force, task.t, task.motion_start)
    e0 = robot.frozen().endpoint[0]
    reach0 = np.full(n, e0[0])
    # the rigid carry: the arm frozen, heading along the endpoint path's tangent (held at
    # rest, turning within the yaw-rate limit)
    rigid_yaw = carry_heading(task, limits.max_yaw_rate)
    rigid_motion = setting.terrain.place(carried_motion(task, reach0, float(e0[1]), rigid_yaw))
    rigid = bool(np.abs(task.position[:, 2] - e0[2]).max() <= spec.tolerance)
    task0 = _task_in_vehicle(robot, spec, task, reach0, float(e0[1]))
    q_home = np.broadcast_to(robot.q0, (n, robot.n_joints))
    if rigid:
        q_free = np.array(q_home)
        kin_free = robot.frozen(n)
    else:  # no rigid carry: the arm meets the task's height, the vehicle where it would be
        ik0 = solve_task(robot, task0, q_home, max_iterations=60)
        q_free, kin_free = ik0.q, ik0.kinematics
    zmp_free = uncorrected_zmp(setting, kin_free, rigid_motion, force)
    rigid_pose = np.column_stack([rigid_motion.position, rigid_motion.yaw])
    baseline = Baseline(zmp=zmp_free, kinematics=kin_free, motion=rigid_motion)
    degree_rigid = regions.degree(zmp_free)
    correction = correct_zmp(zmp_free, regions, scenario.stability.step)
    spans_rigid = tuple(baseline_spans(correction, task.t)
                        + vehicle_limit_spans(rigid_motion, limits, "the rigid carry"))
    feasible_rigid = rigid and bool(regions.valid.contains(
        zmp_free, tol=scenario.solver.tolerance).all()) and not spans_rigid
    heights = (float(task.position[:, 2].min()), float(task.position[:, 2].max()))
    reach = _reach_limits(robot, spec, heights)
    if not limits.holonomic and e0[0] >= LOOK_AHEAD_MIN:  # keep the endpoint ahead, steering
        reach[0] = max(reach[0], LOOK_AHEAD_MIN - e0[0])

    # the derived drive's heading: a holonomic base holds the rigid carry's first one (it
    # need not turn: corners are its endpoint's, not its own), or, where holding it leaves
    # the valid region or a limit, turns as the rigid carry does (smoothly, within the
    # yaw-rate limit); a differential drive's follows from its kinematics
    headings = ({"held": lambda offset: np.full(n, rigid_yaw[0]),
                 "turned": lambda offset: rigid_yaw} if limits.holonomic else
                {"kinematic": lambda offset: look_ahead_heading(task, e0[0] + offset,
                                                                rigid_yaw)})

    def carry_record(offset, chosen, heading="tangent"):
        return Carry(task_world=task.position, pose_free=rigid_pose, q_free=q_free, rigid=rigid,
                     feasible_rigid=feasible_rigid,
                     min_degree_rigid=float(degree_rigid.min()) if rigid else None,
                     reach_offset=offset, reach_limits=reach, chosen=chosen,
                     spans_rigid=spans_rigid, heading=heading)

    def candidate(motion, o_task, q, balance, record):
        drive = Drive(motion=motion, task=o_task, force=force, derived=True)
        p = plan_motion(setting, drive, baseline=baseline, start=Start(q), balance=balance)
        return replace(p, spans=p.spans + tuple(vehicle_limit_spans(motion, limits)),
                       carry=record)

    def carried(name, offset, q, balance, chosen):
        motion = setting.terrain.place(
            carried_motion(task, e0[0] + offset, float(e0[1]), headings[name](offset)))
        o_task = _task_in_vehicle(robot, spec, task, e0[0] + offset, float(e0[1]))
        return candidate(motion, o_task, q, balance, carry_record(offset, chosen, name))

    ik0 = solve_task(robot, task0, q_home, max_iterations=60)
    found = None
    for name, heading in headings.items():
        grade, offset, q = _reach_offset(setting, spec, task, force, correction, limits, reach,
                                         e0, heading, ik0.q)
        if found is None or grade > found[0]:
            found = (grade, name, offset, q)
        if grade[0] and grade[1]:
            break  # within the limits and the valid region: no need to turn
    _, name, offset, q = found
    candidates = [carried(name, offset, q, False, "reach")]
    free_joints = robot.n_joints - spec.dimensions
    if free_joints > 0 and not candidates[0].feasible and np.any(correction.moved):
        candidates.append(carried(name, offset, q, True, "reach+null_space"))
    best = max(candidates, key=_score)
    drivable = not any(s.reason == "vehicle_limit" for s in spans_rigid)
    if rigid and drivable:  # never worse than doing nothing: the rigid carry itself, where
        # the vehicle can drive it (else it is the comparison only: a differential drive
        # cannot follow the tangent's heading sideways)
        best = keep_better(best, lambda: candidate(rigid_motion, task0, q_free, False,
                                                   carry_record(np.zeros(n), "rigid")))
    return replace(best, seconds=time.perf_counter() - started)


def _reach_offset(setting: Setting, spec, task: WorldTask, force, correction, limits,
                  reach: np.ndarray, e0: np.ndarray, heading, q0: np.ndarray) -> tuple:
    """The reach offset δ (N,) for one heading (``heading(δ) -> ψ (N,)``): linear programmes
    about the true ZMP, a few times; the vehicle's limits hard, or, where no offset keeps
    them, as little beyond them as it can. Returns ``(grade, δ, q)``, the best iterate by
    :func:`_grade`, ``q`` (N, n) the arm meeting the task there, from ``q0``."""
    robot, regions = setting.robot, setting.regions
    n = len(task.t)
    basis = ClampedSpline.build(float(task.t[-1]), _KNOT)
    coef = np.zeros(basis.size)
    offset = np.zeros(n)
    motion = setting.terrain.place(carried_motion(task, e0[0] + offset, float(e0[1]),
                                                  heading(offset)))
    q = q0
    zmp = uncorrected_zmp(setting, robot.forward(q), motion, force)
    c, h = _linear_model(robot, spec, motion)
    best = (_grade(regions, zmp, motion, limits), offset, q)
    for _ in range(_ITERATIONS):
        if best[0][0] and best[0][1]:
            break  # inside the valid region, within the vehicle's limits
        new = _solve_offset(basis, coef, zmp, task.t, c, h, correction.target,
                            correction.moved, regions, motion, limits, reach, float(e0[0]),
                            hard=True)
        if new is None:  # no offset keeps every limit (by the linear model): the least beyond
            new = _solve_offset(basis, coef, zmp, task.t, c, h, correction.target,
                                correction.moved, regions, motion, limits, reach,
                                float(e0[0]), hard=False)
        if new is None:
            break
        coef = new
        offset = basis.sample(coef, task.t)
        motion = setting.terrain.place(carried_motion(task, e0[0] + offset, float(e0[1]),
                                                  heading(offset)))
        ik = solve_task(robot, _task_in_vehicle(robot, spec, task, e0[0] + offset,
                                                float(e0[1])), q, max_iterations=60)
        q = ik.q
        try:
            zmp = uncorrected_zmp(setting, ik.kinematics, motion, force)
        except (NumericalError, ScenarioError):  # an iterate that lifts the robot: no ZMP
            break  # (the best so far stands)
        grade = _grade(regions, zmp, motion, limits)
        if grade > best[0]:
            best = (grade, offset, q)
    return best
