"""
Your robot from its URDF in ten minutes
=======================================

A mobile manipulator braking with a load at arm's length can tip forward. This tutorial
takes a robot you have as a URDF, here PAL Robotics' TIAGo from the ``example-robot-data``
package, tells ballast which joints may move as ballast, and plans a stop: what the ZMP
does with the arm frozen, and what the arm does to keep it in the safe part of the support
polygon.

You need the ``urdf`` extra (``pip install 'ballast[urdf]'``: pinocchio and
example-robot-data). Everything here is also a scenario file for ``ballast plan``
(:doc:`/guide/urdf`, :doc:`/reference/scenario`).
"""

# %%
# 1. Let ``ballast init`` write a first scenario
# ----------------------------------------------
#
# ``ballast init my-robot.toml --urdf ROBOT`` reads the URDF (a path, a ``package://`` URI
# or an example-robot-data robot's name), splits its joints into ballast joints (the arm
# from the base to the endpoint) and held ones, each with its reason, finds the support
# polygon in the collision geometry, and writes a commented file with a moderate drive to
# start from and an ``[estop]`` section. It then plans the file and says what to look at
# (:doc:`/guide/init`). The same from Python, for TIAGo with 2 kg in its hand:

import tempfile
from pathlib import Path

from ballast.init import init_scenario, report_lines

folder = Path(tempfile.mkdtemp())
first = init_scenario(folder / "my-tiago.toml", "tiago", payload=2.0)
print("\n".join(report_lines(first)))

# %%
# The file it wrote is an ordinary scenario: ``ballast plan``, ``verify``, ``estop`` and
# ``report`` take it as they take a built-in. Its first lines:

print("\n".join(first.path.read_text().splitlines()[:30]))

# %%
# 2. The same keys by hand
# ------------------------
#
# A scenario names the URDF, the link whose frame is the vehicle's frame O' (on the ground,
# X' forward, Z' up), the joints the planner may move (the *ballast joints*) and the
# posture of every other joint, which is held. Here the torso lift and three arm joints
# balance, with 2 kg in the hand, while the vehicle drives 2 m and stops at 0.8 m/s²: a
# harder stop than ``ballast init``'s first drive, with the arm reaching forward.

import ballast
from ballast import plots

TIAGO = "package://example-robot-data/robots/tiago_description/robots/tiago_no_hand.urdf"

my_robot = {
    "name": "my-tiago",
    "robot": {
        "urdf": TIAGO,
        "base_link": "base_footprint",
        "ballast_joints": ["torso_lift_joint", "arm_1_joint", "arm_2_joint", "arm_4_joint"],
        "endpoint": "arm_tool_link",
        # [deg], the torso [m]: the arm reaches forward, its elbow folded
        "posture": {"torso_lift_joint": 0.15, "arm_1_joint": 75.0, "arm_3_joint": -90.0,
                    "arm_4_joint": 45.0},
        "payload": {"link": "arm_tool_link", "mass": 2.0},  # [kg]
        "support": {"driven": [1, 4]},  # traction from the two wheels; casters roll freely
    },
    "motion": {"kind": "s-curve", "start": [0.0, 0.0], "goal": [2.0, 0.0],  # [m]
               "max_speed": 1.0, "max_accel": 1.0, "max_decel": 0.8,  # [m/s], [m/s²]
               "max_jerk": 20.0},  # [m/s³]
    "stability": {"safety_room": 0.065, "prohibitive_margin": 0.05, "step": 0.002},  # [m]
}
scenario = ballast.scenario_from_dict(my_robot, source="my-tiago")

# %%
# ``scenario_from_dict`` checks the scenario as ``ballast plan`` checks a file: a joint that
# is not in the URDF, a posture outside its limits or a robot whose centre of mass is not
# over its wheels is one line naming the key (:doc:`/reference/exit-status`).
#
# 3. What ballast read from the URDF
# ----------------------------------
#
# The model: every link with mass is a rigid body; every joint that is not a ballast joint is
# locked at its posture; what no ballast joint moves is the vehicle. The support polygon is
# found in the collision geometry: the shapes that touch the ground.

robot = ballast.build_model(scenario)
print(f"mass {robot.total_mass:.2f} kg, of which the ballast joints move {robot.arm_mass:.1f} kg")
print("ballast joints:", ", ".join(scenario.robot.ballast_joints))

# %%
# 4. Plan the stop
# ----------------
#
# ``ballast.plan`` returns a frozen :class:`~ballast.Plan` of arrays, time first, SI units.

plan = ballast.plan(scenario)
summary = plan.summary()
print(f"feasible: {plan.feasible}, {plan.samples} samples at {plan.dt * 1e3:.0f} ms")
print(f"stability degree, arm frozen → compensated: {summary['min_degree_free']:.3f} → "
      f"{summary['min_degree']:.3f}")
print("support polygon [m]:\n", plan.regions.stable.vertices.round(3))

# %%
# The stability degree is 1 at the support polygon's centre, 0 on its edge. With the arm
# frozen the ZMP leaves the valid region (the polygon shrunk by the safety room) while the
# vehicle brakes; the compensated arm keeps it inside. The ZMP in the vehicle's frame, with
# the support polygon (the six contacts: two wheels and four casters), the valid region and
# the prohibitive boundary:

fig = plots.zmp_path(plan)

# %%
# and against time:

fig = plots.zmp_time(plan)

# %%
# 5. What to look at next
# -----------------------
#
# - ``ballast plan my-tiago.toml --report`` writes the same plan with an HTML page: the robot
#   animated in 3D with its meshes (:doc:`/guide/report`).
# - ``ballast verify`` replays it in MuJoCo and measures the wheels' loads
#   (:doc:`/guide/verify`): TIAGo's six stiff contacts unload before the ZMP reaches the
#   polygon's edge, which is why this safety room is wide.
# - The physical limits (friction, wheel loads, joint speeds and efforts,
#   :doc:`/guide/limits`) are in the same plan:

fig = plots.limits(plan)
