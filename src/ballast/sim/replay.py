"""Replay a motion in MuJoCo and measure what the ground feels.

The robot (:class:`ballast.sim.rig.Rig`: computed torque on the vehicle's drive joints and
the arm, the vehicle's lift, pitch and roll free) follows a reference known in advance: the
vehicle's poses and the arm's joints, interpolated by a cubic spline.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field

import numpy as np
from scipy.interpolate import CubicSpline

from ..constants import G
from ..model import RobotModel
from ..terrain import Terrain
from . import require_mujoco
from .rig import Rig

__all__ = ["Push", "Replay", "replay"]

SETTLE_TIME = 1.0  # [s] standing still before t = 0, to load the soft contacts
LIFT_OFF_LOAD = 1.0  # [N] a wheel carrying less is unloaded
LIFT_OFF_DURATION = 0.020  # [s] unloaded for this long is a lift-off
TIP_ANGLE = np.radians(10.0)  # [rad] pitch or roll beyond this is a tip-over
PINNED_DURATION = 0.5  # [s] CoP pinned on an edge with a wheel unloaded this long: tipping
PINNED_DISTANCE = 0.002  # [m] "on the edge"
PROGRESS_EVERY = 25  # samples between two progress reports


@dataclass(frozen=True)
class Push:
    """A horizontal disturbance pulse: every body gets ``m_i a(t)`` in one direction.

    ``a(t) = accel · sin(π (t − t_start) / duration)`` over ``[t_start, t_start + duration]``,
    a smooth half-sine. At its peak it is the disturbance that would accelerate the
    free robot by ``accel`` [m/s²], whose quasi-static ZMP shift is the safety room
    ``a Σ m z / (M g)`` (:doc:`/explanation/how-it-works`).

    Attributes
    ----------
    t_start, duration : float
        [s]
    accel : float
        [m/s²]
    direction_vehicle : (2,) array
        Unit direction in O'.
    """

    t_start: float
    duration: float
    accel: float
    direction_vehicle: np.ndarray

    def accel_world(self, time: float, yaw: float) -> np.ndarray:
        """The pulse's acceleration (3,) in O-XYZ at ``time`` [s], the vehicle at ``yaw``."""
        if not self.t_start <= time < self.t_start + self.duration:
            return np.zeros(3)
        c, sn = np.cos(yaw), np.sin(yaw)
        dx, dy = self.direction_vehicle
        shape = np.sin(np.pi * (time - self.t_start) / self.duration)
        return self.accel * shape * np.array([c * dx - sn * dy, sn * dx + c * dy, 0.0])


@dataclass(frozen=True)
class Replay:
    """What the simulation measured, one row per reference sample.

    Attributes
    ----------
    t : (N,) array
        [s]
    cop : (N, 2) array
        Centre of pressure of the wheel normal forces, in O' [m] (NaN when airborne).
    wheel_load : (N, K) array
        Normal force on each wheel [N].
    tilt : (N, 2) array
        Vehicle pitch and roll [rad].
    com : (N, 3) array
        The whole robot's centre of mass as simulated (tilt included), horizontal
        part in O', height above the ground [m].
    q_error : (N, n) array
        Arm joint tracking error [rad].
    endpoint : (N, 3) array
        The endpoint as simulated, horizontal part in O', height above the ground [m].
    pose_error : (N, 3) array
        Vehicle x, y [m] and yaw [rad] tracking error.
    lift_off : bool
    lift_off_time : float or None
        First time a wheel stayed unloaded for ``LIFT_OFF_DURATION`` [s].
    tipped : bool
    contacts : dict
        :doc:`/guide/collisions`: each checked pair MuJoCo found nearer than the margin (touching at margin 0;
        MuJoCo collides a mesh's convex hull), ``name →
        {"samples": how many, "first": t [s], "last": t [s]}``; empty without a check.
    """

    t: np.ndarray
    cop: np.ndarray
    wheel_load: np.ndarray
    tilt: np.ndarray
    com: np.ndarray
    q_error: np.ndarray
    endpoint: np.ndarray
    pose_error: np.ndarray
    lift_off: bool
    lift_off_time: float | None
    tipped: bool
    contacts: dict = field(default_factory=dict)

    @property
    def min_wheel_load(self) -> float:
        """[N]"""
        return float(self.wheel_load.min())


def _runs(mask: np.ndarray, min_length: int) -> np.ndarray:
    """Indices where a run of True of at least ``min_length`` samples is completed."""
    m = np.concatenate([[0], mask.astype(np.int64)])
    c = np.cumsum(m)
    run = c[min_length:] - c[:-min_length] if min_length > 0 else c[1:]
    return np.flatnonzero(run == min_length) + min_length - 1


_MESSAGES: list[str] = []  # MuJoCo's warning texts while they are collected


@contextmanager
def collected_warnings() -> Iterator[list[str]]:
    """MuJoCo's own warnings, which it would write to ``MUJOCO_LOG.TXT`` in the working
    directory, collected into the list yielded instead (a :class:`~ballast.sim.rig.Rig`
    quotes them when it raises); the previous handler is given back on leaving."""
    mujoco = require_mujoco()
    previous = mujoco.get_mju_user_warning()
    _MESSAGES.clear()
    mujoco.set_mju_user_warning(lambda text: _MESSAGES.append(str(text).strip()))
    try:
        yield _MESSAGES
    finally:
        mujoco.set_mju_user_warning(previous)


def replay(robot: RobotModel, support: np.ndarray, t: np.ndarray, pose: np.ndarray, q: np.ndarray,
           *, push: Push | None = None, lead_in: float | None = None,
           force: np.ndarray | None = None, terrain: Terrain | None = None,
           collision=None, progress=None) -> Replay:
    """Simulate the robot following a vehicle pose and joint trajectory (see :func:`_replay`),
    MuJoCo's warnings raised as a :class:`NumericalError` (:func:`collected_warnings`)."""
    with collected_warnings():
        return _replay(robot, support, t, pose, q, push=push, lead_in=lead_in, force=force,
                       terrain=terrain, collision=collision, progress=progress)


def _replay(robot: RobotModel, support: np.ndarray, t: np.ndarray, pose: np.ndarray,
            q: np.ndarray, *, push: Push | None = None, lead_in: float | None = None,
            force: np.ndarray | None = None, terrain: Terrain | None = None,
            collision=None, progress=None) -> Replay:
    """Simulate the robot following a vehicle pose and joint trajectory.

    Parameters
    ----------
    robot : Robot
    support : (K, 2) array
        Wheel contacts in O' [m].
    t : (N,) array
        Sample times [s], uniform.
    pose : (N, 3) array
        Vehicle x, y [m] and yaw [rad] in the world.
    q : (N, n) array
        Arm joint angles [rad].
    push : Push, optional
    lead_in : float, optional
        Time constant τ [s] of the lead-in. The compensated arm is already moving at
        t = 0 (the plan is non-causal); before t = 0 it follows
        ``r(t) = r0 + ṙ0 τ (exp(t/τ) − 1)``, which meets the plan with the same
        position and velocity and is at rest long before. The default is
        ``√(z_a / g)``, the time constant of the plan's own precursor.
    force : (N, 6) array, optional
        The endpoint's force [N] and moment [N m] on the robot in O-XYZ at each sample
        (held over its simulation steps), applied at the endpoint site: on its body as
        ``xfrc_applied``, the force's moment about the body's centre of mass added.
    terrain : Terrain, optional
        The ground (:doc:`/guide/terrain`); default level.
    collision : CheckedPairs, optional
        The pairs whose contacts are counted (:doc:`/guide/collisions`), without a force on the robot.
    progress : callable, optional
        ``progress(samples done, N)``, called every ``PROGRESS_EVERY`` samples and at the end
        (:mod:`ballast.output.progress`).

    Returns
    -------
    Replay

    Raises
    ------
    NumericalError
        If MuJoCo reports an instability (a warning fired; auto-reset is disabled).
    """
    dt = float(t[1] - t[0])
    n = len(t)
    rig = Rig(robot, support, dt, n, _MESSAGES, terrain, drive_area(pose), collision)
    substeps, h = rig.substeps, rig.h
    reference = CubicSpline(t, np.column_stack([pose, q]), axis=0)
    d_ref, dd_ref = reference.derivative(1), reference.derivative(2)
    # references at every simulation step, evaluated once
    times = (t[:, None] + h * np.arange(substeps)[None, :]).ravel()
    r_all, rd_all, rdd_all = reference(times), d_ref(times), dd_ref(times)
    if lead_in is None:
        lead_in = precursor_time(robot)
    settle(rig, r_all[0], rd_all[0], lead_in, None if force is None else force[0])

    for k in range(n):  # the simulation is sequential by nature
        if rig.fallen_at is not None:
            break
        if progress is not None and k % PROGRESS_EVERY == 0:
            progress(k, n)
        for s in range(substeps):
            i = k * substeps + s
            rig.control(r_all[i], rd_all[i], rdd_all[i])
            if push is not None:
                rig.apply_push(push.accel_world(times[i], rig.data.qpos[rig.qadr[2]]))
            if force is not None:
                rig.apply_force(force[k])
            state = rig.data.qpos.copy()
            rig.step()
            if s == 0:  # the forces and positions now in data belong to ``state`` at t[k]
                rig.record(k, state, r_all[i])
                if rig.fallen_at is not None:
                    break  # it is falling over: what follows is not a replay of the plan
    if progress is not None:
        progress(n, n)
    return measured_replay(rig, t, support)


def drive_area(pose: np.ndarray) -> np.ndarray:
    """(2, 2) array: [min; max] of the vehicle's x, y [m] along ``pose`` (N, 3)."""
    return np.vstack([pose[:, :2].min(axis=0), pose[:, :2].max(axis=0)])


def precursor_time(robot: RobotModel) -> float:
    """``√(z_a / g)`` [s]: the time constant of the arm's mass over the ground."""
    z_a = robot.arm_com(robot.forward(robot.q0[None]))[0, 2]
    return float(np.sqrt(max(z_a, 1e-3) / G))


def settle(rig: Rig, r0: np.ndarray, rd0: np.ndarray, lead_in: float,
           force: np.ndarray | None) -> None:
    """Before t = 0: at rest first, to load the soft contacts, then joining the reference's
    first position ``r0`` and velocity ``rd0`` smoothly (an exponential with time constant
    ``lead_in`` [s]), under the endpoint's first force (6,) where there is one."""
    h = rig.h
    settle_t = -h * np.arange(int(round(SETTLE_TIME / h)), 0, -1)  # (S,) [s], before t[0]
    grow = np.exp(settle_t / lead_in)[:, None]
    lead_r = r0 + rd0 * lead_in * (grow - 1.0)
    lead_rd = rd0 * grow
    lead_rdd = rd0 / lead_in * grow
    rig.place(lead_r[0])
    for j in range(len(settle_t)):  # the force is there from the start, as in the plan
        rig.control(lead_r[j], lead_rd[j], lead_rdd[j])
        if force is not None:
            rig.apply_force(force)
        rig.step()


def measured_replay(rig: Rig, t: np.ndarray, support: np.ndarray) -> Replay:
    """What the rig recorded along ``t`` (N,), with its lift-off and tip-over judged."""
    rig.end()
    dt = float(t[1] - t[0])
    loads, cop, tilt = rig.loads, rig.cop, rig.tilt
    unloaded = loads < LIFT_OFF_LOAD
    lift_idx = _runs(unloaded.any(axis=1), max(1, int(round(LIFT_OFF_DURATION / dt))))
    lift_off = lift_idx.size > 0
    lift_time = float(t[lift_idx[0]] - LIFT_OFF_DURATION) if lift_off else None
    edge = _distance_to_edge(cop, support)
    pinned = unloaded.any(axis=1) & (edge < PINNED_DISTANCE)
    tipped = bool(np.nanmax(np.abs(tilt)) > TIP_ANGLE) or \
        _runs(pinned, max(1, int(round(PINNED_DURATION / dt)))).size > 0
    contacts = {}
    for k in np.flatnonzero(rig.touching.any(axis=0)):
        at = np.flatnonzero(rig.touching[:, k])
        contacts[rig.pair_names[k]] = {"samples": int(len(at)), "first": float(t[at[0]]),
                                       "last": float(t[at[-1]])}
    return Replay(t=np.asarray(t), cop=cop, wheel_load=loads, tilt=tilt, com=rig.com,
                  q_error=rig.error[:, 3:], endpoint=rig.endpoint, pose_error=rig.error[:, :3],
                  lift_off=lift_off, lift_off_time=lift_time, tipped=tipped,
                  contacts=contacts)


def _distance_to_edge(p: np.ndarray, support: np.ndarray) -> np.ndarray:
    """|signed distance| of points (N, 2) to the support polygon's boundary [m] (inf for NaN)."""
    from ..stability.regions import ConvexRegion

    region = ConvexRegion.from_points(support)
    out = np.full(len(p), np.inf)
    ok = np.isfinite(p).all(axis=1)
    out[ok] = np.abs(region.signed_distance(p[ok]))
    return out
