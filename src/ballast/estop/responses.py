"""The arm's three responses to an unplanned emergency stop (:doc:`/guide/estop`).

- ``frozen``: the arm holds its angles at the trigger;
- ``reactive``: causal. Until ``t_k + latency`` the arm follows the drive's plan, bit for
  bit; from then on it knows the brake (from the vehicle's state then: the brake's profile
  depends on nothing else) and moves, from its actual angles and rates, to keep the ZMP on
  the braked drive's potential-field correction, coming to rest;
- ``planned``: the oracle, the compensated plan of the braked drive known in advance.

What the reactive arm optimises
-------------------------------
The paper's linearised ZMP equation per axis, ``z_a ẍ − g x = ψ(t)`` (eqs. 9–10, the same
heights, forcing and force terms as :mod:`ballast.compensation`), is no longer solved
periodically: the past is fixed. From the switch sample ``r`` on, the moving mass's
trajectory ``x_{r+1} … x_{N−1}`` minimises

.. math:: \\sum_{i \\ge r} \\left(\\frac{m_a}{M g}\\right)^2
          \\left(z_a \\frac{x_{i+1} - 2 x_i + x_{i-1}}{dt^2} - g x_i - ψ_i\\right)^2
          + ρ \\left(\\frac{x_{i+1} - 2 x_i + x_{i-1}}{dt^2}\\right)^2

(the ZMP's error, in metres, by the linear model, and a small price on the mass's
acceleration, ``ρ``: 1 m/s² costs as much as 1 mm of ZMP), with ``x_{r−1}, x_r`` the
drive's (the arm's actual position and rate at the switch) and the last samples equal (at
rest). This is a causal, finite-horizon least-squares preview of the known future, the
deterministic LQ problem that Kajita's preview control solves in feedback form: its
solution leaves the unstable mode ``e^{√(g/z_a) t}`` alone because the cost would grow
with it, and it pays the non-minimum-phase price (moving the mass back first pushes the
ZMP forward) only as much as the error it buys back. The normal equations are banded
(pentadiagonal), solved in O(N). As in the planner, the moving mass's target goes to the
inverse kinematics (joint limits, a level-2 task first) and the true nonlinear ZMP is fed
back into the reference (Takanishi's iteration); the most stable iterate is kept.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from functools import cached_property, partial

import numpy as np
from scipy import sparse

from ..compensation.bspline_lp import ClampedSpline, LinearProgramme, worst_in_windows
from ..compensation.ik import solve_arm_com
from ..compensation.linear import effective_heights
from ..constants import G
from ..endpoint.force import build_force
from ..endpoint.null_space import reachable_direction, task_null_space
from ..endpoint.task import EndpointTask, build_task
from ..motion import VehicleMotion
from ..planner.core import keep_better, plan_motion, unbalanced_plan
from ..planner.problem import Drive, Setting, build_setting, frozen_baseline
from ..planner.result import Plan
from ..stability.potential import correct_zmp
from ..stability.zmp import motion_zmp
from ..terrain import build_terrain
from .brake import Brake, DrivePath, brake_profile, brake_state, braked_motion, continued_motion

__all__ = ["EStop", "ReactiveArm", "Response", "frozen_response", "measured_state",
           "planned_response", "react"]

RESPONSES = ("frozen", "reactive", "planned")
_ITERATIONS = 4  # re-linearisations of the reactive arm's programme at most
_IK_STEPS = 30  # Newton steps at most: the switch joins the drive's joints, so converge
_SETTLE = 0.15  # [s] time constant of the moving mass's coast to rest, the base of its offset
_KNOT = 0.03  # [s] spacing of the offset's B-spline knots
_POINT = 0.01  # [s] spacing of the programme's points on the ZMP (and its worst sample in each)
_AFTER_STOP = 0.5  # [s] the offset moves until this long after the vehicle stops, then holds
_W_VALID = 1.0  # weight of the valid region's slack, per point
_W_PEAK = 50.0  # weight of its largest (the least stable moment)
_W_JERK = 1e-6  # [m / (m/s³)] weight of the offset's jerk
_W_ACCEL = 2e-4  # [m / (m/s²)] weight of the moving mass's acceleration, per point


@dataclass(frozen=True)
class EStop:
    """The stop's parameters (:doc:`/guide/estop`)."""

    decel: float  # [m/s²]
    jerk: float  # [m/s³]
    latency: float  # [s]

    @property
    def brake(self) -> Brake:
        return Brake(self.decel, self.jerk)


def _drive(plan: Plan) -> VehicleMotion:
    """The plan's drive as a VehicleMotion (its speed and acceleration along its path)."""
    dt = plan.dt
    v = np.gradient(plan.position, dt, axis=0)
    return VehicleMotion(t=plan.t, position=plan.position, velocity=v,
                         acceleration=np.gradient(v, dt, axis=0), yaw=plan.yaw,
                         yaw_rate=np.gradient(plan.yaw, dt), speed=plan.speed,
                         path_accel=plan.path_accel, lateral_accel=plan.lateral_accel,
                         motion_start=float(plan.scenario.solver.rest),
                         motion_end=float(plan.scenario.solver.rest + plan.motion_time))


@dataclass(frozen=True)
class Response:
    """One response of the arm to a stop.

    Attributes
    ----------
    response : str
        ``"frozen"``, ``"reactive"`` or ``"planned"``.
    t_trigger : float
        [s], snapped to the trigger's sample ``trigger``.
    switch : int
        The sample from which the arm's motion is its own (the trigger's, or for the
        reactive arm the trigger's plus the latency).
    motion : VehicleMotion
        The braked drive.
    q : (N, n) array
        [rad] or [m]
    zmp, target : (N, 2) arrays
        The ZMP by the full nonlinear model and the braked drive's corrected ZMP, in O' [m].
    degree : (N,) array
    joint_limit : bool
        A joint sat on its limit after the switch.
    left_out : int
        Samples after the trigger not judged: 2 where the arm's rates drop to zero at the
        trigger (the frozen arm: the ZMP of the 2 samples around it carries that step).
    """

    response: str
    t_trigger: float
    trigger: int
    switch: int
    motion: VehicleMotion
    q: np.ndarray
    zmp: np.ndarray
    target: np.ndarray
    degree: np.ndarray
    joint_limit: bool
    regions: object
    left_out: int = 0

    @property
    def judged(self) -> slice:
        """The samples the response is judged on: from the trigger on, ``left_out`` after."""
        return slice(self.trigger + self.left_out, None)

    @cached_property
    def measures(self) -> dict:
        """``min_degree``, ``max_outside_valid``, ``max_outside_stable`` [m], ``tipped``,
        ``joint_limit`` after the trigger (:doc:`/guide/estop`)."""
        z = self.zmp[self.judged]
        degree = self.degree[self.judged]
        valid = float(np.maximum(-self.regions.valid.signed_distance(z), 0.0).max())
        stable = float(np.maximum(-self.regions.stable.signed_distance(z), 0.0).max())
        return {"min_degree": float(degree.min()), "max_outside_valid": valid,
                "max_outside_stable": stable, "tipped": bool(degree.min() < 0.0),
                "joint_limit": bool(self.joint_limit)}


class _Context:
    """What every response of one plan shares: its robot, regions, drive and path."""

    def __init__(self, plan: Plan):
        self.plan = plan
        self.robot = plan.model
        self.regions = plan.regions
        self.scenario = plan.scenario
        self.drive = _drive(plan)
        self.path = DrivePath.of(self.drive)
        self.rest = float(plan.scenario.solver.rest)
        self.terrain = build_terrain(plan.scenario, plan.model.support)

    def braked(self, k: int, brake: Brake) -> VehicleMotion:
        """The drive braked from sample ``k`` (:func:`~.brake.braked_motion`), on the ground."""
        return self.terrain.place(braked_motion(self.drive, k, brake, self.rest, self.path))

    @cached_property
    def setting(self) -> Setting:
        """The plan's robot as the planner's core takes it (:class:`~ballast.planner.problem.Setting`)."""
        return build_setting(self.scenario)

    @cached_property
    def reach(self) -> np.ndarray:
        """(2, 2) array: the box [lower; upper] of the moving mass's horizontal centre over
        joint values within their limits (4096 random ones, seeded) [m]."""
        lo, hi = self.robot.limits[:, 0], self.robot.limits[:, 1]
        lo, hi = np.maximum(lo, -np.pi), np.minimum(hi, np.pi)
        q = lo + (hi - lo) * np.random.default_rng(0).random((4096, self.robot.n_joints))
        com = self.robot.arm_com(self.robot.forward(q))[:, :2]
        return np.vstack([com.min(axis=0), com.max(axis=0)])

    def sample(self, t_trigger: float) -> int:
        return int(np.clip(np.round(t_trigger / self.plan.dt), 0, len(self.plan.t) - 1))

    def force(self, motion: VehicleMotion):
        return build_force(self.scenario.force, motion.t, motion.motion_start)

    def task(self, motion: VehicleMotion) -> EndpointTask | None:
        task = self.scenario.task
        if task is None or task.in_world:  # level 3: the derived drive, the arm free
            return None
        return build_task(task, self.robot, motion.t, motion.motion_start)

    def held(self, motion: VehicleMotion, q_until: np.ndarray) -> np.ndarray:
        """Joints ``q_until`` (k + 1, n), then held at their last value to the end."""
        n = len(motion.t)
        return np.vstack([q_until, np.repeat(q_until[-1:], n - len(q_until), axis=0)])

    def zmp(self, motion: VehicleMotion, q: np.ndarray, force) -> np.ndarray:
        """The ZMP (N, 2); NaN where a held arm's step leaves the robot no ZMP (the
        samples around the trigger that are not judged)."""
        return motion_zmp(self.robot, self.robot.forward(q), motion, force, strict=False)

    def target(self, zmp: np.ndarray) -> np.ndarray:
        """The potential field's correction of a ZMP (NaN samples carried over from the
        sample before)."""
        ok = np.isfinite(zmp).all(axis=1)
        filled = zmp[np.maximum.accumulate(np.where(ok, np.arange(len(zmp)), 0))]
        return correct_zmp(filled, self.regions, self.scenario.stability.step).target

    def response(self, name, t, k, switch, motion, q, zmp, target, limit, left_out=0
                 ) -> Response:
        return Response(name, t, k, switch, motion, q, zmp, target, self.regions.degree(zmp),
                        limit, self.regions, left_out)


def frozen_response(context: _Context, t_trigger: float, stop: EStop) -> Response:
    """The arm holds its angles at the trigger; the vehicle brakes."""
    k = context.sample(t_trigger)
    motion = context.braked(k, stop.brake)
    force = context.force(motion)
    q = context.held(motion, context.plan.q[:k + 1])
    zmp = context.zmp(motion, q, force)
    return context.response("frozen", k * motion.dt, k, k, motion, q, zmp, context.target(zmp),
                            False, left_out=2)


def planned_response(context: _Context, t_trigger: float, stop: EStop) -> Response:
    """The oracle: the compensated plan of the braked drive, known from the start, or, where
    that is less stable after the trigger, the frozen arm's motion (which the oracle could
    choose as well): never worse than the arm doing nothing, judged as the responses are."""
    k = context.sample(t_trigger)
    motion = context.braked(k, stop.brake)
    setting = context.setting
    drive = Drive(motion=motion, task=context.task(motion), force=context.force(motion))
    baseline = frozen_baseline(setting, drive)
    p = keep_better(plan_motion(setting, drive, baseline=baseline),
                    partial(unbalanced_plan, setting, drive, baseline))
    limit = bool(any(s.reason in ("joint_limit", "task_error") for s in p.spans))
    planned = context.response("planned", k * motion.dt, k, 0, motion, p.q, p.zmp,
                               p.zmp_target, limit)
    frozen = frozen_response(context, t_trigger, stop)
    if planned.measures["min_degree"] < frozen.measures["min_degree"]:
        return replace(frozen, response="planned")
    return planned


class ReactiveArm:
    """The reactive response as a step-wise controller, for a control loop on the robot.

    Drive it sample by sample with :meth:`step`: before the stop's signal reaches it, it
    returns the drive's planned joints; at the first step with ``stop=True`` (the signal,
    ``latency`` after the trigger) it takes the vehicle's measured state (arc length along the
    drive's path, speed, acceleration), predicts the rest of the brake from it, and plans the
    arm's way to rest once; later steps return that plan's samples. Fed the same brake it
    gives exactly :func:`react`'s joints, which runs it.

    Parameters
    ----------
    plan : Plan
        The drive's plan.
    brake : Brake
    context : _Context, optional
    """

    def __init__(self, plan: Plan, brake: Brake, context: _Context | None = None):
        self.context = _Context(plan) if context is None else context
        self.brake = brake
        self.poses: list[np.ndarray] = []
        self.q: np.ndarray | None = None
        self.switch: int | None = None
        self.motion: VehicleMotion | None = None
        self.samples: int | None = None

    def step(self, pose: np.ndarray, stop: bool = False, state: tuple | None = None,
             samples: int | None = None,
             arm: tuple[np.ndarray, np.ndarray] | None = None) -> np.ndarray:
        """Joints (n,) for this sample.

        Parameters
        ----------
        pose : (3,) array
            The vehicle's measured pose x, y [m], yaw [rad] at this sample.
        stop : bool
            The stop's signal has reached the arm's controller.
        state : (arc, speed, accel), optional
            With the first ``stop``: the vehicle's measured arc length along the drive's path
            [m], speed [m/s] and acceleration [m/s²].
        samples : int, optional
            The horizon's length to plan to [samples]; default the brake's stop plus rest.
        arm : (q (n,), rate (n,)), optional
            With the first ``stop``: the arm's measured angles [rad or m] and rates [per s];
            default the plan's at this sample.
        """
        i = len(self.poses)
        self.poses.append(np.asarray(pose, dtype=float))
        plan = self.context.plan
        if self.q is None and not stop:
            return plan.q[min(i, len(plan.q) - 1)]
        if self.q is None:
            self.switch = i
            self._plan_to_rest(i, *state, samples, arm)
        return self.q[min(i, len(self.q) - 1)]

    def _plan_to_rest(self, r: int, arc: float, speed: float, accel: float,
                      samples: int | None, arm: tuple[np.ndarray, np.ndarray] | None) -> None:
        ctx = self.context
        history = np.array(self.poses)
        motion = ctx.terrain.place(continued_motion(
            ctx.path, history[:, :2], history[:, 2], ctx.drive.dt, ctx.drive.motion_start, arc,
            speed, accel, self.brake, ctx.rest, samples))
        self.motion = motion
        self.q, self.joint_limit = _reactive_joints(ctx, motion, r, arm)


def _reactive_joints(ctx: _Context, motion: VehicleMotion, r: int,
                     arm: tuple[np.ndarray, np.ndarray] | None = None
                     ) -> tuple[np.ndarray, bool]:
    """The reactive arm's joints on ``motion`` from switch sample ``r`` (see the module's
    text), and whether a joint sat on its limit after it. ``arm``: the measured angles and
    rates at ``r`` in place of the plan's (the angles at ``r − 1`` then ``q − dt q̇``)."""
    robot, plan = ctx.robot, ctx.plan
    dt = motion.dt
    force = ctx.force(motion)
    task = ctx.task(motion)
    q_fixed = plan.q[:r + 1]
    if arm is not None and r >= 1:
        q_fixed = q_fixed.copy()
        q_fixed[r] = arm[0]
        q_fixed[r - 1] = arm[0] - dt * np.asarray(arm[1])
    after = slice(r + 1, None)
    # the base: the joints coasting to rest from their angles and rates at the switch
    s = motion.t[after] - motion.t[r]
    rate = (q_fixed[-1] - q_fixed[-2]) / dt
    lo, hi = robot.limits[:, 0], robot.limits[:, 1]
    q_base = np.clip(q_fixed[-1] + np.outer(_SETTLE * (1.0 - np.exp(-s / _SETTLE)), rate), lo, hi)
    base = robot.arm_com(robot.forward(q_base))[:, :2]
    null = task_null_space(robot, task)
    sliced = None if task is None else task.at(after)
    # the offset lives from the switch to a while after the stop, then holds
    horizon = min(float(motion.t[-1]), float(motion.motion_end) + _AFTER_STOP)
    spline = ClampedSpline.build(max(horizon, float(motion.t[r]) + 4 * _KNOT), _KNOT,
                                 float(motion.t[r]))
    coef = np.zeros((2, spline.size))
    q = np.vstack([q_fixed, q_base])
    tol = ctx.scenario.solver.tolerance * robot.total_mass / robot.arm_mass
    height = effective_heights(robot, None, null)
    direction = reachable_direction(robot, null)
    lever = robot.arm_mass / robot.total_mass  # ZMP per unit shift of the moving mass
    best = (-np.inf, q, False)
    for iteration in range(_ITERATIONS):
        offset = np.column_stack([spline.sample(c, motion.t[after]) for c in coef])
        ik = solve_arm_com(robot, base + offset, q[after], tol=0.01 * tol,
                           max_iterations=_IK_STEPS, min_iterations=1, task=sliced,
                           posture=q_base)
        q = np.vstack([q_fixed, ik.q])
        zmp = ctx.zmp(motion, q, force)
        if not np.isfinite(zmp[r:]).all():
            break  # the iteration ran away: keep the best so far
        degree = float(ctx.regions.degree(zmp[r:]).min())
        if degree > best[0]:
            best = (degree, q, bool(ik.at_limit.any()))
        if iteration == _ITERATIONS - 1 or ctx.regions.valid.contains(zmp[r:], tol=0.0).all() \
                and iteration > 0:
            break
        new = _offset_programme(spline, coef, zmp, motion.t, r, height, lever, ctx.regions,
                                base, ctx.reach, direction)
        if new is None:
            break
        coef = new
    return best[1], best[2]


def _offset_programme(spline: ClampedSpline, coef: np.ndarray, zmp: np.ndarray,
                      t: np.ndarray, r: int, height: np.ndarray, lever: float, regions,
                      base: np.ndarray, reach: np.ndarray,
                      direction: np.ndarray | None = None) -> np.ndarray | None:
    """The linear programme of the reactive arm (see the module's text): the moving mass's
    offset from its coast to rest, per axis a clamped B-spline after the switch, linearised
    about the motion of ``coef`` (2, K) whose true ZMP is ``zmp`` (N, 2).

    Variables: both axes' coefficients (the first two zero: the switch's position and rate are
    the arm's own; the last three equal: at rest), the valid region's slack per point and
    its largest, |jerk| per knot interval and axis, |the mass's acceleration| per point and
    axis (priced: an arm does not throw its mass about for a millimetre of ZMP). The mass
    stays within ``reach`` (2, 2), the box of its centre of mass over the joint limits;
    ``base`` (N − r − 1, 2) is its coast to rest after the switch [m]. A task whose null
    space shifts the mass along one ``direction`` (2,) only keeps the offset along it.
    """
    k = spline.size
    dt = float(t[1] - t[0])
    stride = max(1, int(round(_POINT / dt)))
    inside = t[r + 1:] <= spline.knots[-1]
    window = zmp[r + 1:][inside]
    points = np.union1d(t[r + 1:][inside][::stride],
                        t[r + 1 + worst_in_windows(window, regions.valid, stride)])
    value, _, accel = spline.design(points)
    m, n_j = len(points), spline.jerk.shape[0]
    after = t[r + 1:]
    base_mass = np.column_stack([np.interp(points, after, base[:, j]) for j in range(2)])
    base_accel = np.column_stack([np.interp(points, after, np.gradient(np.gradient(
        base[:, j], dt), dt)) for j in range(2)])
    z0 = np.column_stack([np.interp(points, t, zmp[:, j]) for j in range(2)])
    # ZMP_lin = z0 + lever (Δ − Δ_cur) − lever h / g (Δ̈ − Δ̈_cur), per axis
    shift = [(lever * value - (lever * height[j] / G) * accel).tocsr() for j in range(2)]
    zmp_base = z0 - np.column_stack([shift[j] @ coef[j] for j in range(2)])
    lp = LinearProgramme({"coef": 2 * k, "sigma": m, "peak": 1, "omega": 2 * n_j,
                          "alpha": 2 * m})
    for normal, offset in zip(regions.valid.normals, regions.valid.offsets, strict=True):
        row = sparse.hstack([normal[0] * shift[0], normal[1] * shift[1]])
        lp.add(row, offset - zmp_base @ normal, "sigma")
    lp.add(sparse.csr_matrix((m, 2 * k)), np.zeros(m), "peak", np.zeros(m, dtype=int),
           plus=("sigma", None))  # σ_i − peak ≤ 0

    def on_axis(design, axis):
        empty = sparse.csr_matrix(design.shape)
        return sparse.hstack([design if axis == 0 else empty, design if axis == 1 else empty])

    for axis in range(2):
        index = np.arange(n_j) + axis * n_j
        lp.add(on_axis(spline.jerk, axis), np.zeros(n_j), "omega", index)
        lp.add(-on_axis(spline.jerk, axis), np.zeros(n_j), "omega", index)
        index = np.arange(m) + axis * m  # |base's + offset's acceleration| ≤ α
        lp.add(on_axis(accel, axis), -base_accel[:, axis], "alpha", index)
        lp.add(-on_axis(accel, axis), base_accel[:, axis], "alpha", index)
        lp.add(on_axis(value, axis), reach[1, axis] - base_mass[:, axis])  # within reach
        lp.add(-on_axis(value, axis), base_mass[:, axis] - reach[0, axis])
    bounds = [(None, None)] * (2 * k) + [(0.0, None)] * (lp.n - 2 * k)
    for axis in range(2):
        for i in (0, 1):
            bounds[axis * k + i] = (0.0, 0.0)
    last = np.zeros((4, 2 * k))  # at rest at the end: the last three coefficients equal
    for axis in range(2):
        for e, (a, b) in enumerate(((k - 1, k - 2), (k - 2, k - 3))):
            last[2 * axis + e, axis * k + a], last[2 * axis + e, axis * k + b] = 1.0, -1.0
    lp.add(last, np.zeros(4))
    lp.add(-last, np.zeros(4))
    if direction is not None:  # the offset along the task's one direction: n · Δ = 0
        across = sparse.hstack([-direction[1] * sparse.eye(k), direction[0] * sparse.eye(k)])
        lp.add(across, np.zeros(k))
        lp.add(-across, np.zeros(k))
    x = lp.solve({"sigma": _W_VALID, "peak": _W_PEAK, "omega": _W_JERK, "alpha": _W_ACCEL},
                 bounds)
    return None if x is None else x[:2 * k].reshape(2, k)


def measured_state(context: _Context, k: int, r: int, brake: Brake) -> tuple[float, float, float]:
    """What the vehicle's odometry reads at sample ``r`` of a stop triggered at sample ``k``:
    its arc length along the drive's path [m], speed [m/s] and acceleration [m/s²]."""
    drive = context.drive
    v0, a0 = max(float(drive.speed[k]), 0.0), float(drive.path_accel[k])
    arc, speed, accel = brake_state(brake_profile(v0, a0, brake), v0, a0,
                                    np.array([(r - k) * drive.dt]))
    return float(context.path.arc[k] + arc[0]), float(speed[0]), float(accel[0])


def react(plan: Plan, t_trigger: float, brake: Brake, latency: float | None = None,
          context: _Context | None = None,
          arm: tuple[np.ndarray, np.ndarray] | None = None) -> Response:
    """The reactive response to a stop triggered at ``t_trigger`` [s] (:doc:`/guide/estop`): causal, it
    knows nothing of the stop before ``t_trigger + latency``; from then on it knows the brake
    and brings the arm to rest (:class:`ReactiveArm`, run on the braked drive).

    Parameters
    ----------
    plan : Plan
        The drive's plan (levels 1–2; a level-3 plan's derived drive, its arm free).
    t_trigger : float
        [s], snapped to the nearest sample.
    brake : Brake
    latency : float, optional
        [s] from the trigger until the arm's controller knows; default the scenario's
        ``[estop] latency`` (0.05 s without one).
    arm : (q (n,), rate (n,)), optional
        The arm's measured angles and rates at the switch (a controller on a robot, whose
        arm is not exactly on the plan); default the plan's there.

    Returns
    -------
    Response
    """
    ctx = _Context(plan) if context is None else context
    if latency is None:
        latency = plan.scenario.estop.latency if plan.scenario.estop is not None else 0.05
    k = ctx.sample(t_trigger)
    truth = ctx.braked(k, brake)
    r = min(k + int(round(latency / plan.dt)), len(plan.t) - 2, len(truth.t) - 4)
    reactive = ReactiveArm(plan, brake, ctx)
    poses = np.column_stack([truth.position, truth.yaw])
    for i in range(r):  # the control loop up to the switch: the drive's joints
        reactive.step(poses[i])
    reactive.step(poses[r], stop=True, state=measured_state(ctx, k, r, brake),
                  samples=len(truth.t), arm=arm)
    q = reactive.q
    force = ctx.force(truth)
    zmp = ctx.zmp(truth, q, force)
    target = ctx.target(ctx.zmp(truth, ctx.held(truth, plan.q[:k + 1]), force))
    return ctx.response("reactive", k * plan.dt, k, r, truth, q, zmp, target,
                        reactive.joint_limit)
