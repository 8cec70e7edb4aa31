"""An MJCF model of a scenario's robot, generated from its :class:`RobotModel` (no model files).

Bodies and joints, from the world down:

- ``vehicle``: planar drive joints ``drive_x``, ``drive_y`` (world axes) and
  ``drive_yaw``, then the free joints that let it lift and tip: ``lift`` (slide z),
  ``pitch`` (about Y') and ``roll`` (about X'). The tipping hinges are anchored on
  the ground (z̄ = 0), so the drive's traction, transmitted through them, acts at
  ground level as in the ZMP model. The vehicle's inertia is the model's (a URDF's
  merged fixed bodies); a particle vehicle gets that of a solid box over the support
  polygon's footprint, as tall as twice its particle's height.
- one small sphere per wheel contact, centred a radius above the support point:
  frictionless (``condim=1``), so the ground pushes only normally and the drive
  joints carry all horizontal forces ("frictionless wheels with a planar drive").
- the ballast joints as the model's tree: one body per joint at its placement, with a
  hinge or a slide on its axis, and the model's bodies welded to it, each with its
  mass, centre of mass and inertia (a point mass gets a tiny valid inertia).
"""

from __future__ import annotations

import numpy as np

from ..constants import G
from ..model import RobotModel

__all__ = ["DRIVE_JOINTS", "FREE_JOINTS", "GROUND_CONTACT", "LEVEL_GROUND", "WHEEL_RADIUS",
           "collision_xml", "mjcf"]

WHEEL_RADIUS = 0.02  # [m]
DRIVE_JOINTS = ("drive_x", "drive_y", "drive_yaw")
FREE_JOINTS = ("lift", "pitch", "roll")
_POINT_INERTIA = 1e-6  # [kg m²] tiny but valid inertia of a point mass
_POINT_MASS = 1e-9  # [kg] of a joint's own body (its bodies are welded children)
INTEGRATOR = "Euler"
_CONTACT_SOLREF = "0.004 1"  # [s], [1] stiff, critically damped wheel contacts


def _v(x) -> str:
    return " ".join(f"{float(c):.12g}" for c in np.atleast_1d(x))


def _box_inertia(mass: float, size: np.ndarray) -> np.ndarray:
    lx, ly, lz = size
    return mass / 12.0 * np.array([ly**2 + lz**2, lx**2 + lz**2, lx**2 + ly**2])


def _quat(rot: np.ndarray) -> str:
    from scipy.spatial.transform import Rotation

    x, y, z, w = Rotation.from_matrix(rot).as_quat()
    return _v([w, x, y, z])


def _inertial(mass: float, com: np.ndarray, inertia: np.ndarray) -> str:
    if not np.any(inertia):
        inertia = np.eye(3) * _POINT_INERTIA
    i = inertia
    full = _v([i[0, 0], i[1, 1], i[2, 2], i[0, 1], i[0, 2], i[1, 2]])
    return f'<inertial pos="{_v(com)}" mass="{mass:.12g}" fullinertia="{full}"/>'




def collision_xml(check) -> tuple[str, dict[int, str], str]:
    """The checked bodies (:doc:`/guide/collisions`) as MJCF geoms whose contacts MuJoCo detects within the
    check's margin, for a probe model that is only ever placed, never stepped (the replay's
    own model has none of them: they would push the robot), named ``collision{g}`` after
    their index in ``check.bodies``; meshes by their vertices (MuJoCo collides their convex
    hulls). Returns the assets, the geoms per frame (a ballast joint, or -1 for the vehicle)
    and the world's geoms."""
    bodies = check.bodies
    probe = f'contype="2" conaffinity="2" margin="{check.margin + 1e-4:.12g}"'
    assets, per_frame, world = [], {}, []
    for g in range(len(bodies)):
        shape = bodies.shapes[g]
        kind = type(shape).__name__
        placement = f'pos="{_v(bodies.position[g])}" quat="{_quat(bodies.rotation[g])}"'
        if kind == "Sphere":
            body = f'type="sphere" size="{shape.radius:.12g}"'
        elif kind == "Box":
            body = f'type="box" size="{_v(np.asarray(shape.halfSide))}"'
        elif kind == "Cylinder":
            body = f'type="cylinder" size="{shape.radius:.12g} {shape.halfLength:.12g}"'
        elif kind == "Capsule":
            body = f'type="capsule" size="{shape.radius:.12g} {shape.halfLength:.12g}"'
        else:  # a mesh's convex hull (coal's), which is what MuJoCo collides anyway
            points = np.asarray(shape.points(), dtype=float)
            assets.append(f'<mesh name="collision_mesh{g}" vertex="{_v(points.ravel())}"/>')
            body = f'type="mesh" mesh="collision_mesh{g}"'
        geom = f'<geom name="collision{g}" {body} {placement} {probe} rgba="0.8 0.3 0.3 0.3"/>'
        frame = int(bodies.frame[g])
        if frame == -2:
            world.append(geom)
        else:
            per_frame[frame] = per_frame.get(frame, "") + geom
    return "".join(assets), per_frame, "".join(world)


def _joint_body(robot: RobotModel, j: int, indent: str, geoms: dict | None = None) -> str:
    """The MJCF body of joint ``j``, its welded bodies and, nested, its children."""
    name = robot.joint_names[j]
    kind = "slide" if robot.prismatic[j] else "hinge"
    out = (f'{indent}<body name="link_{name}" pos="{_v(robot.placement_position[j])}" '
           f'quat="{_quat(robot.placement_rotation[j])}">\n'
           f'{indent}  <joint name="q_{name}" type="{kind}" axis="{_v(robot.axis[j])}" '
           f'limited="false"/>\n'
           f'{indent}  {_inertial(_POINT_MASS, np.zeros(3), np.zeros((3, 3)))}\n')
    if robot.endpoint_joint == j:
        out += f'{indent}  <site name="endpoint" pos="{_v(robot.endpoint_offset)}" size="0.01"/>\n'
    for b in np.flatnonzero(robot.body_joint == j):
        out += (f'{indent}  <body name="body{b}_{robot.body_names[b]}">\n'
                f'{indent}    {_inertial(robot.body_mass[b], robot.body_com[b], robot.body_inertia[b])}\n'
                f'{indent}  </body>\n')
    if geoms and j in geoms:
        out += f"{indent}  {geoms[j]}\n"
    for child in np.flatnonzero(robot.parent == j):
        out += _joint_body(robot, int(child), indent + "  ", geoms)
    return out + f"{indent}</body>\n"


GROUND_CONTACT = f'contype="1" conaffinity="1" condim="1" solref="{_CONTACT_SOLREF}"'
LEVEL_GROUND = f'<geom name="ground" type="plane" size="0 0 1" {GROUND_CONTACT}/>'


def mjcf(robot: RobotModel, support: np.ndarray, timestep: float, name: str = "robot",
         ground: tuple[str, str] = ("", LEVEL_GROUND), collision=None) -> str:
    """MJCF text of the robot.

    Parameters
    ----------
    robot : RobotModel
    support : (K, 2) array
        Wheel contacts in O' [m].
    timestep : float
        Simulation step [s].
    name : str
    ground : (str, str)
        The ground's asset and geom (:func:`ballast.sim.ground.ground_xml`); default level.
    collision : CheckedPairs, optional
        The bodies whose contacts are counted (:func:`collision_xml`): a probe model's.
    """
    support = np.asarray(support, dtype=float)
    inertia = robot.body_inertia[0]
    if not np.any(inertia):
        footprint = np.ptp(support, axis=0)
        height = max(2.0 * robot.vehicle_com[2], 0.05)
        inertia = np.diag(_box_inertia(robot.vehicle_mass, np.array([*footprint, height])))
    wheels = "\n".join(
        f'      <geom name="wheel{i}" type="sphere" size="{WHEEL_RADIUS}" '
        f'pos="{_v([x, y, WHEEL_RADIUS])}" contype="1" conaffinity="1" condim="1" '
        f'solref="{_CONTACT_SOLREF}"/>'
        for i, (x, y) in enumerate(support))
    assets, geoms, world = ("", {}, "") if collision is None else collision_xml(collision)
    arm = "".join(_joint_body(robot, int(j), "      ", geoms)
                  for j in np.flatnonzero(robot.parent < 0))
    vehicle = _inertial(robot.vehicle_mass, robot.vehicle_com, inertia) + geoms.get(-1, "")
    if robot.endpoint_joint < 0:
        vehicle += f'\n      <site name="endpoint" pos="{_v(robot.endpoint_offset)}" size="0.01"/>'

    return f"""<mujoco model="ballast-{name}">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="{timestep:.12g}" integrator="{INTEGRATOR}" gravity="0 0 {-G}">
    <flag autoreset="disable"/>
  </option>
  <size memory="64M"/>
  <asset>{ground[0]}{assets}</asset>
  <worldbody>
    {ground[1]}{world}
    <body name="vehicle">
      <joint name="drive_x" type="slide" axis="1 0 0"/>
      <joint name="drive_y" type="slide" axis="0 1 0"/>
      <joint name="drive_yaw" type="hinge" axis="0 0 1"/>
      <joint name="lift" type="slide" axis="0 0 1"/>
      <joint name="pitch" type="hinge" axis="0 1 0" pos="0 0 0"/>
      <joint name="roll" type="hinge" axis="1 0 0" pos="0 0 0"/>
      {vehicle}
{wheels}
{arm}    </body>
  </worldbody>
</mujoco>
"""
