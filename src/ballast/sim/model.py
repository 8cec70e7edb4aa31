"""An MJCF model of a scenario's robot, generated (no hand-written model files).

Bodies and joints, from the world down:

- ``vehicle``: planar drive joints ``drive_x``, ``drive_y`` (world axes) and
  ``drive_yaw``, then the free joints that let it lift and tip: ``lift`` (slide z),
  ``pitch`` (about Y') and ``roll`` (about X'). The tipping hinges are anchored on
  the ground (z̄ = 0), so the drive's traction, transmitted through them, acts at
  ground level as in the ZMP model. The vehicle's inertia is that of a solid box
  over the support polygon's footprint, as tall as twice its particle's height.
- one small sphere per wheel contact, centred a radius above the support point:
  frictionless (``condim=1``), so the ground pushes only normally and the drive
  joints carry all horizontal forces ("frictionless wheels with a planar drive").
- the arm: a chain of bodies with hinge joints on the scenario's axes and links,
  each a point mass (with a tiny valid inertia) at its particle; the payload is a
  point mass at the endpoint.
"""

from __future__ import annotations

import numpy as np

from ..constants import G
from ..robot import Robot

__all__ = ["WHEEL_RADIUS", "DRIVE_JOINTS", "FREE_JOINTS", "mjcf"]

WHEEL_RADIUS = 0.02  # [m]
DRIVE_JOINTS = ("drive_x", "drive_y", "drive_yaw")
FREE_JOINTS = ("lift", "pitch", "roll")
_POINT_INERTIA = 1e-6  # [kg m²] tiny but valid inertia of a point mass
_CONTACT_SOLREF = "0.004 1"  # [s], [1] stiff, critically damped wheel contacts


def _v(x) -> str:
    return " ".join(f"{float(c):.12g}" for c in np.atleast_1d(x))


def _box_inertia(mass: float, size: np.ndarray) -> np.ndarray:
    lx, ly, lz = size
    return mass / 12.0 * np.array([ly**2 + lz**2, lx**2 + lz**2, lx**2 + ly**2])


def mjcf(robot: Robot, support: np.ndarray, timestep: float, name: str = "robot") -> str:
    """MJCF text of the robot.

    Parameters
    ----------
    robot : Robot
    support : (K, 2) array
        Wheel contacts in O' [m].
    timestep : float
        Simulation step [s].
    name : str
    """
    support = np.asarray(support, dtype=float)
    footprint = np.ptp(support, axis=0)
    height = max(2.0 * robot.vehicle_com[2], 0.05)
    inertia = _box_inertia(robot.vehicle_mass, np.array([*footprint, height]))
    wheels = "\n".join(
        f'      <geom name="wheel{i}" type="sphere" size="{WHEEL_RADIUS}" '
        f'pos="{_v([x, y, WHEEL_RADIUS])}" contype="1" conaffinity="1" condim="1" '
        f'solref="{_CONTACT_SOLREF}"/>'
        for i, (x, y) in enumerate(support))

    arm = ""
    closing = ""
    indent = "      "
    parent_to_joint = robot.base
    for i, jname in enumerate(robot.joint_names):
        arm += (f'{indent}<body name="link_{jname}" pos="{_v(parent_to_joint)}">\n'
                f'{indent}  <joint name="q_{jname}" type="hinge" axis="{_v(robot.axes[i])}" '
                f'limited="false"/>\n'
                f'{indent}  <inertial pos="{_v(robot.link_coms[i])}" mass="{robot.link_masses[i]:.12g}" '
                f'diaginertia="{_v([_POINT_INERTIA] * 3)}"/>\n')
        closing = f"{indent}</body>\n" + closing
        parent_to_joint = robot.links[i]
        indent += "  "
    if robot.payload_mass > 0.0:
        arm += (f'{indent}<body name="payload" pos="{_v(parent_to_joint)}">\n'
                f'{indent}  <inertial pos="0 0 0" mass="{robot.payload_mass:.12g}" '
                f'diaginertia="{_v([_POINT_INERTIA] * 3)}"/>\n'
                f'{indent}</body>\n')
    arm += closing

    return f"""<mujoco model="ballast-{name}">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="{timestep:.12g}" integrator="Euler" gravity="0 0 {-G}">
    <flag autoreset="disable"/>
  </option>
  <size memory="8M"/>
  <worldbody>
    <geom name="ground" type="plane" size="0 0 1" contype="1" conaffinity="1" condim="1"
          solref="{_CONTACT_SOLREF}"/>
    <body name="vehicle">
      <joint name="drive_x" type="slide" axis="1 0 0"/>
      <joint name="drive_y" type="slide" axis="0 1 0"/>
      <joint name="drive_yaw" type="hinge" axis="0 0 1"/>
      <joint name="lift" type="slide" axis="0 0 1"/>
      <joint name="pitch" type="hinge" axis="0 1 0" pos="0 0 0"/>
      <joint name="roll" type="hinge" axis="1 0 0" pos="0 0 0"/>
      <inertial pos="{_v(robot.vehicle_com)}" mass="{robot.vehicle_mass:.12g}"
                diaginertia="{_v(inertia)}"/>
{wheels}
{arm}    </body>
  </worldbody>
</mujoco>
"""
