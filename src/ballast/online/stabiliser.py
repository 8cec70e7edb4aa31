"""The online stabiliser: one cycle of the control loop (:doc:`/guide/online`).

Built once for a robot (a :class:`~ballast.planner.problem.Setting`), it is called every
cycle with what the robot knows then: the time ``t_k``, the vehicle's measured state, the
arm's measured angles and rates, and the drive ahead over ``[t_k, t_k + H]`` as the local
planner announces it (timed poses), with the task and the force ahead where the scenario
has them. It returns the arm's joint trajectory over the horizon.

One cycle is the paper's Fig. 2 on the horizon:

1. the frozen arm's ZMP on the drive ahead (eqs. 1–3, the full model);
2. its potential-field correction (eq. 4), the target;
3. the arm's motion by the same nonlinear loop as the planner
   (:func:`ballast.compensation.loop.compensate`: Takanishi's iteration, the full model's
   ZMP fed back), whose linear step is the finite-horizon solution from the measured state
   (:mod:`ballast.online.finite_horizon`) instead of the periodic one.

What it optimises and assumes
-----------------------------
The ZMP's distance to the corrected target over the horizon, in the least-squares sense,
with a small price on the moving mass's acceleration, from the arm's measured state; the
unstable mode of the ZMP equation is pinned by a terminal condition: the mass's capture
point ends the horizon where it balances the last target. Beyond ``t_k + H`` it assumes the
drive goes on as it is at ``t_k + H`` and the target holds; it uses nothing later.

Within a cycle the horizon is sampled at the cycle's period (``1 / rate``, a multiple of
the plan's ``dt``, at least two samples on the horizon): the nonlinear loop runs on those
samples, and the joints are interpolated back to ``dt``. The joints' acceleration at
``t_k`` is a state, carried from the previous cycle's trajectory (zero at first): with the
measured angles and rates it pins the loop's first three samples, so that the ZMP at ``t_k``
goes on from where the previous cycle took it (chosen afresh each cycle, it made a sawtooth
at the cycle rate, ~8 mm on late-brake). The first segment, the one a cycle executes, has
its acceleration going linearly from that state to the loop's at the next sample (with it
held, a vehicle's jerk moved the ZMP ~3 mm between samples); cubic Hermite segments through
the loop's angles and rates follow. The inverse kinematics is warm-started from the
previous cycle's joints near ``t_k``, moved on to the new cycle's samples, and from a posture
path beyond (the measured joints relaxing to the initial posture, which a redundant arm's
null space is pulled toward). The nonlinear loop's
correction of the reference is derived again each cycle and not carried over: the ZMP at
the cycle's start is fixed by the measured state, and an offset carried from cycle to cycle
would integrate an error there that no cycle can remove (tried: the arm then oscillates).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from functools import partial

import numpy as np
from scipy.interpolate import CubicHermiteSpline

from ..compensation.loop import compensate
from ..endpoint.force import EndpointForce
from ..endpoint.null_space import reachable_direction, target_along, task_null_space
from ..endpoint.task import EndpointTask
from ..exceptions import NumericalError
from ..motion import VehicleMotion
from ..planner.problem import Setting
from ..stability.potential import correct_zmp
from ..stability.zmp import motion_zmp
from .finite_horizon import finite_horizon_step
from .preview import PreviewState, preview_from_state

__all__ = ["CONTROLLERS", "ArmState", "Cycle", "DriveAhead", "OnlineStabiliser",
           "VehicleState"]

CONTROLLERS = ("online", "preview")  # the linear step: finite-horizon, or Kajita's servo
ITERATIONS = 2  # the nonlinear loop's iterations per cycle: a linear step, then one with the
# full model's error fed back
_RETURN = 0.5  # [s] time constant of a redundant arm's null space back to its initial posture
_JOIN = 0.2  # [s] how long after t_k the previous cycle's joints start the inverse kinematics


@dataclass(frozen=True)
class VehicleState:
    """The vehicle's measured state at a cycle: pose, velocity and acceleration in the world.

    Attributes
    ----------
    pose : (3,) array
        x, y [m], yaw [rad].
    velocity : (3,) array
        ẋ, ẏ [m/s], yaw rate [rad/s].
    acceleration : (3,) array
        ẍ, ÿ [m/s²], yaw acceleration [rad/s²].

    The stabiliser takes the acceleration at ``t_k`` from here, and the poses from ``t_k``
    on from the announced drive (the navigation stack tracks it; only the acceleration and
    the yaw move the ZMP in O').
    """

    pose: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray


@dataclass(frozen=True)
class ArmState:
    """The arm's measured joints: angles ``q`` (n,) [rad or m] and rates (n,) [per s]."""

    q: np.ndarray
    rate: np.ndarray


@dataclass(frozen=True)
class DriveAhead:
    """The drive ahead as announced at ``t[0]`` (the cycle's time), with what the scenario
    says of the endpoint over the same samples.

    Attributes
    ----------
    t : (L + 1,) array
        [s], at the plan's ``dt``, from ``t_k`` to at most ``t_k + H``.
    pose : (L + 1, 3) array
        x, y [m], yaw [rad] (row 0: the measured pose).
    task : EndpointTask or None
        Level 2: the endpoint's task in O' on these samples.
    force : EndpointForce or None
        The endpoint's force on these samples.
    """

    t: np.ndarray
    pose: np.ndarray
    task: EndpointTask | None = None
    force: EndpointForce | None = None


@dataclass(frozen=True)
class Cycle:
    """One cycle's answer.

    Attributes
    ----------
    t : (L + 1,) array
        [s], the horizon's samples at the plan's ``dt``.
    q, rate, accel : (L + 1, n) arrays
        The arm's joint trajectory: angles, rates and accelerations; row 0 is the measured
        state.
    zmp : (M, 2) array
        Its predicted ZMP in O' on the cycle's own samples ``t_loop`` [m] (full model).
    target : (M, 2) array
        The corrected target there [m].
    t_loop : (M,) array
        [s] the nonlinear loop's samples (step ``1 / rate``), from ``t_k``.
    seconds : float
        Wall time of the cycle [s].
    """

    t: np.ndarray
    q: np.ndarray
    rate: np.ndarray
    accel: np.ndarray
    zmp: np.ndarray
    target: np.ndarray
    t_loop: np.ndarray
    seconds: float = 0.0

    def executed(self, samples: int) -> tuple[np.ndarray, np.ndarray]:
        """Angles and rates (samples, n) from ``t_k`` on: past the horizon's end (a horizon
        shorter than the cycle) the last angles held, at rest."""
        take = min(samples, len(self.q))
        q = np.vstack([self.q[:take], np.repeat(self.q[-1:], samples - take, axis=0)])
        rate = np.vstack([self.rate[:take], np.zeros((samples - take, self.q.shape[1]))])
        return q, rate


@dataclass
class _Warm:
    """What a cycle hands the next: its loop's samples and joints, and the preview servo's
    state along them."""

    t: np.ndarray
    q: np.ndarray
    servo: np.ndarray | None = None  # (M − 1, 2, 4)
    t_out: np.ndarray | None = None  # (L + 1,) the cycle's output samples [s]
    accel: np.ndarray | None = None  # (L + 1, n) the joints' acceleration there


def _moved_on(t_old: np.ndarray, values: np.ndarray, t_new: np.ndarray) -> np.ndarray:
    """Values on ``t_old`` (M, ...) at ``t_new``, linear between samples, the last one held."""
    flat = values.reshape(len(t_old), -1)
    out = np.column_stack([np.interp(t_new, t_old, flat[:, j]) for j in range(flat.shape[1])])
    return out.reshape((len(t_new),) + values.shape[1:])


class OnlineStabiliser:
    """The arm's controller in the loop: :meth:`cycle` once per control period.

    Parameters
    ----------
    setting : Setting
        The robot (built once: :func:`~ballast.planner.problem.build_setting`).
    period : float
        [s] the control period ``1 / rate``: the loop's sample step on the horizon (a
        multiple of the plan's ``dt``).
    controller : str
        ``"online"`` (the finite-horizon step) or ``"preview"`` (Kajita's servo looking
        ``preview`` ahead, in the same loop).
    preview : float
        [s] the preview servo's look-ahead (the horizon), for ``controller = "preview"``.
    iterations : int
        The nonlinear loop's iterations per cycle.
    """

    def __init__(self, setting: Setting, period: float, controller: str = "online",
                 preview: float = 1.6, iterations: int = ITERATIONS):
        if controller not in CONTROLLERS:
            raise ValueError(f"controller: {controller!r} is not one of {', '.join(CONTROLLERS)}")
        self.setting = setting
        self.robot = setting.robot
        self.dt = float(setting.scenario.solver.dt)
        self.period = float(period)
        self.controller = controller
        self.preview = float(preview)
        self.iterations = int(iterations)
        self.lever = self.robot.arm_mass / self.robot.total_mass
        self._warm: _Warm | None = None

    def reset(self) -> None:
        """Forget the previous cycles (the warm start and the servo's state)."""
        self._warm = None

    def _loop_samples(self, drive: DriveAhead) -> np.ndarray:
        """Indices into ``drive.t`` of the loop's samples from t_k: every ``stride``-th, at
        least two after t_k (shorter horizons sample finer)."""
        last = len(drive.t) - 1
        stride = max(1, min(int(round(self.period / self.dt)), last // 2))
        return np.arange(0, last + 1, stride)

    def cycle(self, vehicle: VehicleState, arm: ArmState, drive: DriveAhead) -> Cycle:
        """The arm's joint trajectory over the horizon (see the module's text).

        Parameters
        ----------
        vehicle : VehicleState
            Measured at ``drive.t[0]``.
        arm : ArmState
            Measured at ``drive.t[0]``.
        drive : DriveAhead
            The drive ahead, at least 2 samples after ``t_k``.

        Returns
        -------
        Cycle
        """
        started = time.perf_counter()
        robot, regions = self.robot, self.setting.regions
        pick = self._loop_samples(drive)
        h = float(drive.t[pick[1]] - drive.t[0]) if len(pick) > 1 else self.dt
        # the loop's samples: one step before t_k, then t_k, … on the announced drive; the
        # step before is placed so that the acceleration at t_k (a central difference) is
        # the measured one. Only the acceleration moves the ZMP in O': a measured pose or
        # velocity a little off the announced drive, mixed with it, would differentiate to
        # a spurious acceleration (1 mm off over 10 ms is 10 m/s²)
        before = 2.0 * drive.pose[0] - drive.pose[pick[1]] + vehicle.acceleration * h**2
        pose = np.vstack([before, drive.pose[0], drive.pose[pick[1:]]])
        t_loop = np.concatenate([[drive.t[0] - h], drive.t[pick]])
        q_now = np.asarray(arm.q, dtype=float)
        m = len(t_loop)
        motion = self.setting.terrain.place(_loop_motion(t_loop, pose))
        rows = np.concatenate([[0], pick])  # the sample before t_k repeats t_k's
        task = None if drive.task is None else drive.task.at(rows)
        force = None if drive.force is None else drive.force.at(rows)
        frozen = robot.frozen(m)
        try:
            zmp_free = motion_zmp(robot, frozen, motion, force)
        except NumericalError:  # a force that lifts the robot: the target is the frozen arm's
            zmp_free = np.zeros((m, 2))
        correction = correct_zmp(zmp_free, regions, self.setting.step)
        target = correction.target
        null = task_null_space(robot, task)
        if task is not None:
            direction = reachable_direction(robot, null)
            if direction is not None:
                target = target_along(direction, zmp_free, target)
        rate_now = np.asarray(arm.rate, dtype=float)
        # a redundant arm's null space: from the measured joints back to the initial posture
        # over the horizon, so that it moves on from them without a jump in rate
        back = np.exp(-np.maximum(t_loop - t_loop[1], 0.0) / _RETURN)[:, None]
        posture = robot.q0 + (q_now - robot.q0) * back
        # the inverse kinematics starts near t_k from the previous cycle's joints (joining the
        # measured state), beyond from the posture: a redundant arm warm-started all along
        # the horizon drifts, cycle after cycle, into another branch of its null space
        q_start = posture.copy()
        if self._warm is not None:
            warm = _moved_on(self._warm.t, self._warm.q, t_loop)
            near = np.exp(-np.maximum(t_loop - t_loop[1], 0.0) / _JOIN)[:, None]
            q_start += (warm + (q_now - warm[1]) - posture) * near
        servo_out: list = []
        if self.controller == "online":
            # the joints' acceleration at t_k is the previous cycle's there (a state, as the
            # preview servo's): the ZMP at t_k then goes on from where the previous cycle
            # took it, instead of each cycle choosing it again (a sawtooth at the cycle rate)
            accel_now = self._accel_at(float(drive.t[0]), q_now)
            pin = partial(_pinned, q_now=q_now, rate=rate_now, h=h, accel=accel_now)
            q_start = pin(q_start)
            com = robot.arm_com(robot.forward(q_start[:3]))[:, :2]
            start_mass = np.vstack([com[1], (com[2] - com[0]) / (2.0 * h)])
            mass_accel = (com[2] - 2.0 * com[1] + com[0]) / h**2
            step = partial(_online_step, start=start_mass, lever=self.lever, accel=mass_accel)
        else:
            start_mass = _mass_state(robot, q_now, rate_now)
            step = partial(_preview_step, start=start_mass, state=self._servo_state(t_loop[1]),
                           preview=self.preview, out=servo_out)
            pin = partial(_pinned, q_now=q_now, rate=rate_now, h=h)
            q_start = pin(q_start)
        judged = np.ones(m, dtype=bool)  # not the sample before t_k, nor the horizon's last
        judged[0] = judged[-1] = False
        try:
            comp = compensate(robot, motion, target, tolerance=self.setting.tolerance,
                              max_iterations=self.iterations, linear_step=step, task=task,
                              force=force, q_start=q_start,
                              score=lambda z: float(regions.degree(z[judged]).min()),
                              pin=pin, judged=judged, posture=posture)
            q_loop, zmp = comp.q, comp.zmp
            servo = None if not servo_out else _servo_after(servo_out[0][1], comp.mass_target,
                                                            start_mass[1], h)
        except NumericalError:  # not one iterate with a ZMP: the previous plan goes on
            q_loop, zmp, servo = pin(q_start), np.full((m, 2), np.nan), None
        if self.controller == "online" and task is None:
            # never worse than doing nothing: where the compensation's horizon is less stable
            # than the arm going back to its posture (from the measured state, as the null
            # space does), the arm goes back
            back = pin(posture)
            try:
                zmp_back = motion_zmp(robot, robot.forward(back), motion, force)
            except NumericalError:
                zmp_back = None
            if zmp_back is not None and _least(regions, zmp, judged) < _least(regions, zmp_back,
                                                                                judged):
                q_loop, zmp = back, zmp_back
        q, rate, accel = _hermite(t_loop[1:], q_loop[1:], rate_now, drive.t, robot.limits)
        self._warm = _Warm(t_loop, q_loop, servo, drive.t, accel)
        return Cycle(t=drive.t, q=q, rate=rate, accel=accel, zmp=zmp[1:], target=target[1:],
                     t_loop=t_loop[1:], seconds=time.perf_counter() - started)

    def _accel_at(self, t_now: float, q_now: np.ndarray) -> np.ndarray:
        """The joints' acceleration (n,) at ``t_now`` on the previous cycle's trajectory
        (zero at first, and past its horizon)."""
        warm = self._warm
        if warm is None or warm.accel is None or t_now > warm.t_out[-1]:
            return np.zeros_like(q_now)
        return _moved_on(warm.t_out, warm.accel, np.array([t_now]))[0]

    def _servo_state(self, t_now: float) -> PreviewState:
        """The preview servo's integral and mass acceleration at ``t_now``, as the previous
        cycle left them (at rest at first)."""
        warm = self._warm
        if warm is None or warm.servo is None:
            return PreviewState.at_rest()
        servo = _moved_on(warm.t[1:], warm.servo, np.array([t_now]))[0]  # (2, 4)
        return PreviewState(integral=servo[:, 0], accel=servo[:, 3])


def _least(regions, zmp: np.ndarray, judged: np.ndarray) -> float:
    """The least stability degree of a horizon's ZMP (M, 2) on its judged samples; -inf
    where it has none."""
    value = float(np.min(regions.degree(zmp[judged])))
    return value if np.isfinite(value) else -np.inf


def _servo_after(first: np.ndarray, mass: np.ndarray, rate: np.ndarray, h: float
                 ) -> np.ndarray:
    """The preview servo's states (M − 1, 2, 4) to carry to the next cycle: its integral from
    the cycle's first run (on the target itself: the nonlinear loop's corrections are derived
    again each cycle and would wind the integral up), its acceleration over the first segment
    the one the arm executes, from the loop's at t_k to the loop's at the next knot (from the
    kept iterate's ``mass`` (M, 2) and the measured rate (2,) [m/s])."""
    out = first.copy()
    out[0, :, 3] = 2.0 * (mass[2] - mass[1] - rate * h) / h**2
    out[1, :, 3] = (mass[3] - 2.0 * mass[2] + mass[1]) / h**2 if len(mass) > 3 else out[0, :, 3]
    return out


def _mass_state(robot, q: np.ndarray, rate: np.ndarray) -> np.ndarray:
    """(2, 2): the arm's horizontal mass in O' [m] and its rate [m/s] at joints ``q`` moving
    at ``rate`` (a central difference over ±1 ms of the motion)."""
    eps = 1e-3
    com = robot.arm_com(robot.forward(np.vstack([q, q - rate * eps, q + rate * eps])))[:, :2]
    return np.vstack([com[0], (com[2] - com[1]) / (2.0 * eps)])


def _pinned(q: np.ndarray, *, q_now: np.ndarray, rate: np.ndarray, h: float,
            accel: np.ndarray | None = None) -> np.ndarray:
    """The loop's joints with the measured state pinned: ``q_1`` the measured angles, and
    ``q_0 = q_2 − 2 h q̇`` so that the rate's central difference at t_k is the measured rate;
    with ``accel`` (the joints' acceleration at t_k, a state) ``q_0, q_2 = q_1 ∓ h q̇ + h² q̈ / 2``."""
    q = np.array(q)
    q[1] = q_now
    if accel is not None and len(q) > 2:
        q[2] = q_now + h * rate + 0.5 * h**2 * accel
        q[0] = q_now - h * rate + 0.5 * h**2 * accel
    else:
        q[0] = q[2] - 2.0 * h * rate
    return q


def _online_step(psi, height, dt, *, start, lever, accel):
    return finite_horizon_step(psi, height, dt, start, lever, accel)


def _preview_step(psi, height, dt, *, start, state, preview, out):
    x, xi = preview_from_state(psi, height, dt, start, state, preview)
    out.append((x, xi))
    return x


def _loop_motion(t: np.ndarray, pose: np.ndarray) -> VehicleMotion:
    """The loop's samples as a :class:`VehicleMotion` (the loop reads only the poses; the
    rates are central differences)."""
    dt = float(t[1] - t[0])
    v = np.gradient(pose[:, :2], dt, axis=0)
    a = np.gradient(v, dt, axis=0)
    speed = np.hypot(v[:, 0], v[:, 1])
    return VehicleMotion(t=t, position=pose[:, :2], velocity=v, acceleration=a, yaw=pose[:, 2],
                         yaw_rate=np.gradient(pose[:, 2], dt), speed=speed,
                         path_accel=np.zeros(len(t)), lateral_accel=np.zeros(len(t)),
                         motion_start=float(t[0]), motion_end=float(t[-1]))


def _hermite(t_knots: np.ndarray, q_knots: np.ndarray, rate_now: np.ndarray, t: np.ndarray,
             limits: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Joints at ``t`` (L + 1,) through ``q_knots`` (M, n) at ``t_knots`` from the measured
    rate ``rate_now``, within the joint limits (n, 2).

    The first segment is the one a cycle executes: its acceleration goes linearly from the
    loop's at t_k (the second difference through the measured state, which the loop's ZMP
    at t_k was computed with) to the loop's at the next knot, so that the executed ZMP
    follows the loop's from knot to knot (with the acceleration held over the segment, a
    vehicle's jerk of 8 m/s³ moves the ZMP ~3 mm between 10 ms knots, unanswered). It ends
    a fraction of a microradian off the next knot, ``(a_2 − a_1) h² / 6``; from there cubic
    Hermite segments go through the knots, their rates central differences. A joint at its
    limit is held there, at rest."""
    if len(t_knots) < 2:
        q = np.broadcast_to(q_knots[0], (len(t), q_knots.shape[1])).copy()
        return q, np.zeros_like(q), np.zeros_like(q)
    h = t_knots[1] - t_knots[0]
    a1 = 2.0 * (q_knots[1] - q_knots[0] - h * rate_now) / h**2
    a2 = (q_knots[2] - 2.0 * q_knots[1] + q_knots[0]) / h**2 if len(t_knots) > 2 else a1
    jerk = (a2 - a1) / h
    # the first segment, and where it is the only one, on to the horizon's end
    first = np.searchsorted(t, t_knots[1], side="right") if len(t_knots) > 2 else len(t)
    q = np.empty((len(t), q_knots.shape[1]))
    rate, accel = np.empty_like(q), np.empty_like(q)
    tau = np.maximum(t[:first] - t_knots[0], 0.0)[:, None]
    q[:first] = q_knots[0] + rate_now * tau + a1 * tau**2 / 2 + jerk * tau**3 / 6
    rate[:first] = rate_now + a1 * tau + jerk * tau**2 / 2
    accel[:first] = a1 + jerk * tau
    if first < len(t):
        knots = q_knots[1:].copy()
        knots[0] = q_knots[0] + rate_now * h + a1 * h**2 / 2 + jerk * h**3 / 6
        rates = np.gradient(q_knots, t_knots, axis=0)[1:]
        rates[0] = rate_now + a1 * h + jerk * h**2 / 2
        # samples past the last knot (a horizon not a multiple of the loop's step, less
        # than one step) on the last segment's cubic: angle and rate continuous
        spline = CubicHermiteSpline(t_knots[1:], knots, rates, axis=0, extrapolate=True)
        tt = t[first:]
        q[first:], rate[first:], accel[first:] = spline(tt), spline(tt, 1), spline(tt, 2)
    lo, hi = limits[:, 0], limits[:, 1]
    outside = (q < lo) | (q > hi)
    q = np.clip(q, lo, hi)
    rate = np.where(outside, 0.0, rate)
    accel = np.where(outside, 0.0, accel)
    return q, rate, accel
