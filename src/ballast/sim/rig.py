"""The simulated robot, stepped one reference sample at a time.

The vehicle's drive joints and the arm's joints follow a reference by computed-torque
control: ``mj_inverse`` on a copy of the state gives the generalized forces for the
reference acceleration plus a PD correction, so the feed-forward carries the dynamics and
the PD only trims. The vehicle's lift, pitch and roll are free: wheel contacts alone hold it
up, and it may tip.

After each ``mj_step`` (semi-implicit Euler) the contact forces in ``data`` are those of the
state at the start of the step, with the controls of that step: that state and those forces
are recorded together, once per reference sample (its first simulation step).

:func:`ballast.sim.replay.replay` steps it along a whole motion known in advance;
:class:`ballast.sim.closed_loop.MujocoPlant` one control cycle at a time, each cycle's
reference made from what the simulation measured.
"""

from __future__ import annotations

import numpy as np

from ..exceptions import NumericalError
from ..frames import world_to_vehicle
from ..model import RobotModel
from ..terrain import Level, Terrain
from . import require_mujoco
from .ground import GroundFrames, fill_height_field, ground_xml
from .model import DRIVE_JOINTS, FREE_JOINTS, GROUND_CONTACT, mjcf

__all__ = ["MAX_SIM_STEP", "Rig"]

MAX_SIM_STEP = 0.001  # [s]
TRACKING_BANDWIDTH = 2 * np.pi * 4.0  # [rad/s] of the PD on top of the feed-forward; with
# the tipping joints free, faster gains can destabilise explicit integration (seen at 15 Hz)
FALLEN_ANGLE = np.radians(30.0)  # [rad] beyond this the robot is falling over: the motion
# ends (a robot lying on its side turns the drive joints' axes, and tracking them there only
# drives the integrator unstable)


class Rig:
    """The robot in MuJoCo under computed-torque control, with what it measured per sample.

    Parameters
    ----------
    robot : RobotModel
    support : (K, 2) array
        Wheel contacts in O' [m].
    dt : float
        The reference's sample period [s]; each sample is ``substeps`` simulation steps of
        at most ``MAX_SIM_STEP``.
    samples : int
        N, the reference's samples (the rows of what is recorded).
    messages : list of str
        MuJoCo's warning texts (filled by the caller's warning callback), quoted when it
        becomes unstable.
    terrain : Terrain, optional
        The ground (:doc:`/guide/terrain`); default level. On terrain the drive's traction is applied as
        the ground would transmit it, along the support plane: the tracking's force on the
        drive joints is the horizontal part of a force in that plane at O's origin, and its
        yaw torque the vertical part of a moment along the plane's normal; what those leave
        on the lift, pitch and roll joints acts on them too. The CoP is measured on the
        support plane.
    area : (2, 2) array, optional
        [min; max] of the vehicle's positions [m], which a ramps' height field covers.

    Attributes
    ----------
    cop : (N, 2) array
        Centre of pressure of the wheel normal forces, in O' [m] (NaN when airborne).
    loads : (N, K) array
        Normal force on each wheel [N].
    tilt : (N, 2) array
        Vehicle pitch and roll [rad] relative to the ground's support plane.
    com, endpoint : (N, 3) arrays
        The robot's centre of mass and the endpoint as simulated: horizontal part in O',
        height above the ground [m].
    joints : (N, 3 + n) array
        Vehicle x, y, yaw and the arm's joints as simulated [m, rad].
    error : (N, 3 + n) array
        Their tracking errors [m, rad].
    fallen_at : int or None
        The sample at which the robot was falling over (tilt beyond 30°).
    """

    def __init__(self, robot: RobotModel, support: np.ndarray, dt: float, samples: int,
                 messages: list[str], terrain: Terrain | None = None,
                 area: np.ndarray | None = None, collision=None):
        self.mujoco = mujoco = require_mujoco()
        self.substeps = max(1, int(np.ceil(dt / MAX_SIM_STEP - 1e-9)))
        self.h = dt / self.substeps
        terrain = Terrain(Level(), np.asarray(support, dtype=float)) if terrain is None \
            else terrain
        self.ground = GroundFrames(terrain)
        area = np.zeros((2, 2)) if area is None else np.asarray(area, dtype=float)
        asset, geom, field = ground_xml(terrain, area, GROUND_CONTACT)
        self.model = model = mujoco.MjModel.from_xml_string(
            mjcf(robot, support, self.h, ground=(asset, geom)))
        fill_height_field(model, field)
        self.data = mujoco.MjData(model)
        self._inv = mujoco.MjData(model)
        self._messages = messages
        names = [*DRIVE_JOINTS, *(f"q_{n}" for n in robot.joint_names)]
        self.dof = np.array([model.jnt_dofadr[model.joint(n).id] for n in names])
        self.qadr = np.array([model.jnt_qposadr[model.joint(n).id] for n in names])
        self._free_joint = np.array([model.joint(n).id for n in FREE_JOINTS])
        self._free_q = model.jnt_qposadr[self._free_joint]
        self._free_dof = model.jnt_dofadr[self._free_joint]
        self._wheel_geoms = np.array([model.geom(f"wheel{i}").id for i in range(len(support))])
        self.body_mass = model.body_mass.copy()
        self._endpoint_site = model.site("endpoint").id
        self._endpoint_body = int(model.site_bodyid[self._endpoint_site])
        self._vehicle_body = model.body("vehicle").id
        self._generalized = np.zeros(model.nv)
        self._kp, self._kd = TRACKING_BANDWIDTH**2, 2.0 * TRACKING_BANDWIDTH
        self.cop = np.full((samples, 2), np.nan)
        self.loads = np.zeros((samples, len(support)))
        self.tilt = np.zeros((samples, 2))
        self.com = np.zeros((samples, 3))
        self.endpoint = np.zeros((samples, 3))
        self.joints = np.zeros((samples, len(names)))
        self.error = np.zeros((samples, len(names)))
        self.fallen_at: int | None = None
        # SPEC §19: the checked pairs, by MuJoCo's geom ids; each pair's samples in contact
        # (nearer than the margin; touching at margin 0)
        self._pair_of: dict[tuple[int, int], int] = {}
        self.pair_names: tuple[str, ...] = ()
        self._margin = 0.0 if collision is None else collision.margin
        self._probe = None
        if collision is not None:  # a copy with the bodies, placed at each sample, never stepped
            probe = mujoco.MjModel.from_xml_string(
                mjcf(robot, support, self.h, ground=(asset, geom), collision=collision))
            fill_height_field(probe, field)
            self._probe = (probe, mujoco.MjData(probe))
            ids = [probe.geom(f"collision{g}").id for g in range(len(collision.bodies))]
            self._pair_of = {tuple(sorted((ids[a], ids[b]))): k
                             for k, (a, b) in enumerate(collision.pairs)}
            self.pair_names = collision.names
        self.touching = np.zeros((samples, len(self.pair_names)), dtype=bool)

    def place(self, r: np.ndarray) -> None:
        """Put the controlled joints at ``r`` (3 + n,), the vehicle on the ground under it,
        and compute the state."""
        self.data.qpos[self.qadr] = r
        origin, _, pitch, roll = self.ground.at(*r[:3])
        self.data.qpos[self._free_q] = origin[2], pitch, roll
        self.mujoco.mj_forward(self.model, self.data)

    def control(self, r: np.ndarray, rd: np.ndarray, rdd: np.ndarray) -> None:
        """Computed torque toward the reference ``(r, ṙ, r̈)``, each (3 + n,)."""
        data, inv = self.data, self._inv
        inv.qpos[:] = data.qpos
        inv.qvel[:] = data.qvel
        inv.qacc[:] = 0.0
        inv.qacc[self.dof] = rdd + self._kp * (r - data.qpos[self.qadr]) \
            + self._kd * (rd - data.qvel[self.dof])
        self.mujoco.mj_inverse(self.model, inv)
        data.qfrc_applied[:] = 0.0
        data.qfrc_applied[self.dof] = inv.qfrc_inverse[self.dof]
        data.xfrc_applied[:] = 0.0
        if not self.ground.level:
            self._traction_along_the_ground(r)

    def _traction_along_the_ground(self, r: np.ndarray) -> None:
        """The drive's forces ``Q_x, Q_y`` and torque ``Q_ψ`` as a force ``F`` in the support
        plane at O's origin and a moment ``c n`` along its normal: ``F_xy = (Q_x, Q_y)``,
        ``c n_z = Q_ψ``; the lift, pitch and roll joints then carry ``F_z``, ``c n·a_θ`` and
        ``c n·a_φ`` (their axes through that origin)."""
        data = self.data
        _, rot, _, _ = self.ground.at(*r[:3])
        e1, e2, n = rot[:, 0], rot[:, 1], rot[:, 2]
        qx, qy, qyaw = data.qfrc_applied[self.dof[:3]]
        a, b = np.linalg.solve(np.array([[e1[0], e2[0]], [e1[1], e2[1]]]), [qx, qy])
        force = a * e1 + b * e2
        c = qyaw / n[2]
        data.qfrc_applied[self._free_dof] += [force[2],
                                              c * (n @ data.xaxis[self._free_joint[1]]),
                                              c * (n @ data.xaxis[self._free_joint[2]])]

    def apply_force(self, force: np.ndarray) -> None:
        """The endpoint's force and moment (6,) in O-XYZ on its body, with the force's
        moment about the body's centre of mass; the controlled joints carry it
        feed-forward (the plan knows it), the free tipping joints feel it."""
        data, body, site = self.data, self._endpoint_body, self._endpoint_site
        lever = data.site_xpos[site] - data.xipos[body]
        data.xfrc_applied[body, :3] += force[:3]
        data.xfrc_applied[body, 3:] += force[3:] + np.cross(lever, force[:3])
        self._generalized[:] = 0.0
        self.mujoco.mj_applyFT(self.model, data, force[:3], force[3:], data.site_xpos[site],
                               body, self._generalized)
        data.qfrc_applied[self.dof] -= self._generalized[self.dof]

    def apply_push(self, accel_world: np.ndarray) -> None:
        """Every body gets ``m_i a``: ``accel_world`` (3,) [m/s²]."""
        self.data.xfrc_applied[:, :3] = self.body_mass[:, None] * accel_world

    def step(self) -> None:
        """One simulation step; a MuJoCo warning is a :class:`NumericalError`."""
        self.mujoco.mj_step(self.model, self.data)
        fired = [w.number for w in self.data.warning]
        if any(fired):
            bad = [self.mujoco.mjtWarning(i).name for i, c in enumerate(fired) if c]
            raise NumericalError(f"MuJoCo became unstable at t = {self.data.time:.4f} s: "
                                 f"{', '.join(bad)} ({' '.join(self._messages)})")

    def record(self, k: int, state: np.ndarray, r: np.ndarray) -> None:
        """Sample ``k``: the contact forces now in ``data`` belong to ``state`` (the qpos
        before the step); ``r`` is the reference there. Marks ``fallen_at``."""
        data, qadr = self.data, self.qadr
        ncon = data.ncon
        geoms = data.contact.geom[:ncon]
        if self._probe is not None:
            self._count_contacts(k, state)
        contact_pos, contact_frame = data.contact.pos[:ncon], data.contact.frame[:ncon, :3]
        fn = data.efc_force[data.contact.efc_address[:ncon]]
        wheel = np.argmax(geoms[:, :, None] == self._wheel_geoms[None, None, :], axis=2).max(1)
        np.add.at(self.loads[k], wheel, fn)
        xy, yaw = state[qadr[:2]][None], state[qadr[2:3]]
        origin, rot, pitch, roll = self.ground.at(xy[0, 0], xy[0, 1], yaw[0])
        self.cop[k] = _centre_of_pressure(contact_pos, contact_frame, fn, origin, rot)
        self.tilt[k] = state[self._free_q[1:]] - (pitch, roll)
        com_world = data.subtree_com[self._vehicle_body]
        self.com[k, :2] = world_to_vehicle(com_world[None, :2], xy, yaw)[0]
        self.com[k, 2] = com_world[2]
        site = data.site_xpos[self._endpoint_site]
        self.endpoint[k, :2] = world_to_vehicle(site[None, :2], xy, yaw)[0]
        self.endpoint[k, 2] = site[2]
        self.joints[k] = state[qadr]
        self.error[k] = state[qadr] - r
        if np.abs(self.tilt[k]).max() > FALLEN_ANGLE:
            self.fallen_at = k

    def _count_contacts(self, k: int, state: np.ndarray) -> None:
        """:doc:`/guide/collisions`: the probe model placed at ``state``; each checked pair nearer than the
        margin (touching at margin 0) is marked at sample ``k``."""
        probe, pdata = self._probe
        pdata.qpos[:] = state
        self.mujoco.mj_kinematics(probe, pdata)
        self.mujoco.mj_collision(probe, pdata)
        n = pdata.ncon
        if not n:
            return
        geoms = pdata.contact.geom[:n]
        near = pdata.contact.dist[:n] < max(self._margin, 1e-12)
        for g1, g2 in geoms[near]:
            k_pair = self._pair_of.get((min(g1, g2), max(g1, g2)))
            if k_pair is not None:
                self.touching[k, k_pair] = True

    def end(self) -> None:
        """After a fall: what follows is not the motion's (NaN, no load, the last tilt)."""
        k = self.fallen_at
        if k is None:
            return
        rest = slice(k + 1, None)
        self.cop[rest], self.loads[rest], self.error[rest] = np.nan, 0.0, np.nan
        self.tilt[rest], self.com[rest], self.endpoint[rest] = self.tilt[k], self.com[k], np.nan
        self.joints[rest] = self.joints[k]

    @property
    def measured(self) -> tuple[np.ndarray, np.ndarray]:
        """The controlled joints' positions and velocities now, each (3 + n,)."""
        return self.data.qpos[self.qadr].copy(), self.data.qvel[self.dof].copy()


def _centre_of_pressure(points: np.ndarray, normals: np.ndarray, fn: np.ndarray,
                        origin: np.ndarray, rot: np.ndarray) -> np.ndarray:
    """(2,) array: the point of the support plane (O' at ``origin`` with axes ``rot``) about
    which the wheels' contact forces (``fn`` along the contact ``normals``, pushing the robot
    up, at ``points``) have no moment in the plane, in O' [m]; NaN without load. On level
    ground, the centre of pressure of the normal forces."""
    up = np.where(normals[:, 2:3] < 0.0, -normals, normals)
    forces = fn[:, None] * up
    total = forces.sum(axis=0)
    den = float(rot[:, 2] @ total)
    if not den > 0.0:
        return np.full(2, np.nan)
    moment = np.cross(points - origin, forces).sum(axis=0)
    return np.array([-(rot[:, 1] @ moment) / den, (rot[:, 0] @ moment) / den])
