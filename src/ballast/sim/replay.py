"""Replay a motion in MuJoCo and measure what the ground feels.

The vehicle's drive joints and the arm's joints follow reference trajectories by
computed-torque control: ``mj_inverse`` on a copy of the state gives the
generalized forces for the reference acceleration plus a PD correction, so the
feed-forward carries the dynamics and the PD only trims. The vehicle's lift,
pitch and roll are free: wheel contacts alone hold it up, and it may tip.

After each ``mj_step`` (semi-implicit Euler) the contact forces in ``data`` are
those of the state at the start of the step, with the controls of that step:
that state and those forces are recorded together.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.interpolate import CubicSpline

from ..constants import G
from ..exceptions import NumericalError
from ..frames import world_to_vehicle
from ..model import RobotModel
from . import require_mujoco
from .model import DRIVE_JOINTS, FREE_JOINTS, mjcf

__all__ = ["Push", "Replay", "replay"]

MAX_SIM_STEP = 0.001  # [s]
TRACKING_BANDWIDTH = 2 * np.pi * 4.0  # [rad/s] of the PD on top of the feed-forward; with
# the tipping joints free, faster gains can destabilise explicit integration (seen at 15 Hz)
SETTLE_TIME = 1.0  # [s] standing still before t = 0, to load the soft contacts
LIFT_OFF_LOAD = 1.0  # [N] a wheel carrying less is unloaded
LIFT_OFF_DURATION = 0.020  # [s] unloaded for this long is a lift-off
TIP_ANGLE = np.radians(10.0)  # [rad] pitch or roll beyond this is a tip-over
FALLEN_ANGLE = np.radians(30.0)  # [rad] beyond this the robot is falling over: the replay ends
# (a robot lying on its side turns the drive joints' axes, and tracking them there only
# drives the integrator unstable)
PINNED_DURATION = 0.5  # [s] CoP pinned on an edge with a wheel unloaded this long: tipping
PINNED_DISTANCE = 0.002  # [m] "on the edge"


@dataclass(frozen=True)
class Push:
    """A horizontal disturbance pulse: every body gets ``m_i a(t)`` in one direction.

    ``a(t) = accel · sin(π (t − t_start) / duration)`` over ``[t_start, t_start + duration]``,
    a smooth half-sine. At its peak it is the disturbance that would accelerate the
    free robot by ``accel`` [m/s²], whose quasi-static ZMP shift is the safety room
    ``a Σ m z / (M g)`` (SPEC §4).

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


_MESSAGES: list[str] = []  # MuJoCo's warning texts during the current replay


def replay(robot: RobotModel, support: np.ndarray, t: np.ndarray, pose: np.ndarray, q: np.ndarray,
           *, push: Push | None = None, lead_in: float | None = None,
           force: np.ndarray | None = None) -> Replay:
    """Simulate the robot following a vehicle pose and joint trajectory (see :func:`_replay`).

    MuJoCo's own warnings, which it would write to ``MUJOCO_LOG.TXT`` in the working
    directory, are collected and raised as a :class:`NumericalError` instead.
    """
    mujoco = require_mujoco()
    previous = mujoco.get_mju_user_warning()
    _MESSAGES.clear()
    mujoco.set_mju_user_warning(lambda text: _MESSAGES.append(str(text).strip()))
    try:
        return _replay(robot, support, t, pose, q, push=push, lead_in=lead_in, force=force)
    finally:
        mujoco.set_mju_user_warning(previous)


def _replay(robot: RobotModel, support: np.ndarray, t: np.ndarray, pose: np.ndarray,
            q: np.ndarray, *, push: Push | None = None, lead_in: float | None = None,
            force: np.ndarray | None = None) -> Replay:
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

    Returns
    -------
    Replay

    Raises
    ------
    NumericalError
        If MuJoCo reports an instability (a warning fired; auto-reset is disabled).
    """
    mujoco = require_mujoco()
    dt = float(t[1] - t[0])
    substeps = max(1, int(np.ceil(dt / MAX_SIM_STEP - 1e-9)))
    h = dt / substeps
    model = mujoco.MjModel.from_xml_string(mjcf(robot, support, h))
    data = mujoco.MjData(model)
    inv = mujoco.MjData(model)

    names = [*DRIVE_JOINTS, *(f"q_{n}" for n in robot.joint_names)]
    ctrl = np.array([model.jnt_dofadr[model.joint(n).id] for n in names])
    qadr = np.array([model.jnt_qposadr[model.joint(n).id] for n in names])
    free_q = np.array([model.jnt_qposadr[model.joint(n).id] for n in FREE_JOINTS])
    wheel_geoms = np.array([model.geom(f"wheel{i}").id for i in range(len(support))])
    body_mass = model.body_mass.copy()

    reference = CubicSpline(t, np.column_stack([pose, q]), axis=0)
    d_ref, dd_ref = reference.derivative(1), reference.derivative(2)
    kp, kd = TRACKING_BANDWIDTH**2, 2.0 * TRACKING_BANDWIDTH

    n = len(t)
    cop = np.full((n, 2), np.nan)
    loads = np.zeros((n, len(support)))
    tilt = np.zeros((n, 2))
    com = np.zeros((n, 3))
    endpoint = np.zeros((n, 3))
    endpoint_site = model.site("endpoint").id
    endpoint_body = int(model.site_bodyid[endpoint_site])
    generalized = np.zeros(model.nv)
    vehicle_body = model.body("vehicle").id
    err = np.zeros((n, len(names)))

    # references at every simulation step, evaluated once
    times = (t[:, None] + h * np.arange(substeps)[None, :]).ravel()
    r_all, rd_all, rdd_all = reference(times), d_ref(times), dd_ref(times)

    def control(i: int | None, ref: tuple | None = None) -> None:
        """Computed torque toward reference step ``i``, or toward ``ref = (r, ṙ, r̈)``."""
        r, rd, rdd = ref if i is None else (r_all[i], rd_all[i], rdd_all[i])
        inv.qpos[:] = data.qpos
        inv.qvel[:] = data.qvel
        inv.qacc[:] = 0.0
        inv.qacc[ctrl] = rdd + kp * (r - data.qpos[qadr]) + kd * (rd - data.qvel[ctrl])
        mujoco.mj_inverse(model, inv)
        data.qfrc_applied[:] = 0.0
        data.qfrc_applied[ctrl] = inv.qfrc_inverse[ctrl]

    def apply_force(k: int) -> None:
        """Sample ``k``'s endpoint force on the endpoint's body, with its moment about the
        body's centre of mass."""
        if force is None:
            return
        lever = data.site_xpos[endpoint_site] - data.xipos[endpoint_body]
        data.xfrc_applied[endpoint_body, :3] += force[k, :3]
        data.xfrc_applied[endpoint_body, 3:] += force[k, 3:] + np.cross(lever, force[k, :3])
        # the plan knows the force: the controlled joints carry it feed-forward (Jᵀ f less),
        # the free tipping joints feel it
        generalized[:] = 0.0
        mujoco.mj_applyFT(model, data, force[k, :3], force[k, 3:],
                          data.site_xpos[endpoint_site], endpoint_body, generalized)
        data.qfrc_applied[ctrl] -= generalized[ctrl]

    def step() -> None:
        mujoco.mj_step(model, data)
        fired = [w.number for w in data.warning]
        if any(fired):
            bad = [mujoco.mjtWarning(i).name for i, c in enumerate(fired) if c]
            raise NumericalError(f"MuJoCo became unstable at t = {data.time:.4f} s: "
                                 f"{', '.join(bad)} ({' '.join(_MESSAGES)})")

    # Lead-in before t = 0: at rest first, to load the soft contacts, then joining the
    # plan's position and velocity smoothly (an exponential with the precursor's τ).
    if lead_in is None:
        z_a = robot.arm_com(robot.forward(robot.q0[None]))[0, 2]
        lead_in = float(np.sqrt(max(z_a, 1e-3) / G))
    settle_t = -h * np.arange(int(round(SETTLE_TIME / h)), 0, -1)  # (S,) [s], before t[0]
    grow = np.exp(settle_t / lead_in)[:, None]
    lead_r = r_all[0] + rd_all[0] * lead_in * (grow - 1.0)
    lead_rd = rd_all[0] * grow
    lead_rdd = rd_all[0] / lead_in * grow
    data.qpos[qadr] = lead_r[0]
    mujoco.mj_forward(model, data)
    for j in range(len(settle_t)):  # the force is there from the start, as in the plan
        control(None, (lead_r[j], lead_rd[j], lead_rdd[j]))
        data.xfrc_applied[:] = 0.0
        apply_force(0)
        step()

    fallen_at = None
    for k in range(n):  # the simulation is sequential by nature
        if fallen_at is not None:
            break
        for s in range(substeps):
            i = k * substeps + s
            time = times[i]
            control(i)
            data.xfrc_applied[:] = 0.0
            if push is not None and push.t_start <= time < push.t_start + push.duration:
                yaw = data.qpos[qadr[2]]
                c, sn = np.cos(yaw), np.sin(yaw)
                dx, dy = push.direction_vehicle
                direction = np.array([c * dx - sn * dy, sn * dx + c * dy, 0.0])
                shape = np.sin(np.pi * (time - push.t_start) / push.duration)
                data.xfrc_applied[:, :3] = body_mass[:, None] * push.accel * shape * direction
            apply_force(k)
            state = data.qpos.copy()
            step()
            if s == 0:  # the forces and positions now in data belong to ``state`` at t[k]
                com_world = data.subtree_com[vehicle_body]
                ncon = data.ncon
                geoms = data.contact.geom[:ncon]
                fn = data.efc_force[data.contact.efc_address[:ncon]]
                pos = data.contact.pos[:ncon, :2]
                wheel = np.argmax(geoms[:, :, None] == wheel_geoms[None, None, :], axis=2).max(1)
                np.add.at(loads[k], wheel, fn)
                total = fn.sum()
                if total > 0.0:
                    cop_world = (fn @ pos) / total
                    cop[k] = world_to_vehicle(cop_world[None], state[qadr[:2]][None],
                                              state[qadr[2:3]])[0]
                tilt[k] = state[free_q[1:]]
                com[k, :2] = world_to_vehicle(com_world[None, :2], state[qadr[:2]][None],
                                              state[qadr[2:3]])[0]
                com[k, 2] = com_world[2]
                site = data.site_xpos[endpoint_site]
                endpoint[k, :2] = world_to_vehicle(site[None, :2], state[qadr[:2]][None],
                                                   state[qadr[2:3]])[0]
                endpoint[k, 2] = site[2]
                err[k] = state[qadr] - r_all[i]
                if np.abs(tilt[k]).max() > FALLEN_ANGLE:
                    fallen_at = k  # it is falling over: what follows is not a replay of the plan
                    break
    if fallen_at is not None:
        rest = slice(fallen_at + 1, None)
        cop[rest], loads[rest], err[rest] = np.nan, 0.0, np.nan
        tilt[rest], com[rest], endpoint[rest] = tilt[fallen_at], com[fallen_at], np.nan

    unloaded = loads < LIFT_OFF_LOAD
    lift_idx = _runs(unloaded.any(axis=1), max(1, int(round(LIFT_OFF_DURATION / dt))))
    lift_off = lift_idx.size > 0
    lift_time = float(t[lift_idx[0]] - LIFT_OFF_DURATION) if lift_off else None
    edge = _distance_to_edge(cop, support)
    pinned = unloaded.any(axis=1) & (edge < PINNED_DISTANCE)
    tipped = bool(np.nanmax(np.abs(tilt)) > TIP_ANGLE) or \
        _runs(pinned, max(1, int(round(PINNED_DURATION / dt)))).size > 0
    return Replay(t=np.asarray(t), cop=cop, wheel_load=loads, tilt=tilt, com=com,
                  q_error=err[:, 3:], endpoint=endpoint, pose_error=err[:, :3], lift_off=lift_off,
                  lift_off_time=lift_time, tipped=tipped)


def _distance_to_edge(p: np.ndarray, support: np.ndarray) -> np.ndarray:
    """|signed distance| of points (N, 2) to the support polygon's boundary [m] (inf for NaN)."""
    from ..stability.regions import ConvexRegion

    region = ConvexRegion.from_points(support)
    out = np.full(len(p), np.inf)
    ok = np.isfinite(p).all(axis=1)
    out[ok] = np.abs(region.signed_distance(p[ok]))
    return out
