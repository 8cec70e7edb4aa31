"""
Ballast on the robot: the online stabiliser
===========================================

On a robot nobody hands the planner the whole drive: the navigation stack announces the
drive a horizon ahead, and the vehicle and the arm drift from their commands. The *online
stabiliser* plans in the control loop: every cycle it takes the measured state and the
drive ahead over ``[t, t + H]`` and returns the arm's joint trajectory over the horizon
(:doc:`/guide/online`). This tutorial writes that loop by hand, as a robot's controller
would run it, and then shows the ROS 2 node that runs it on a robot (:doc:`/guide/node`).
"""

# %%
# 1. The robot, built once
# ------------------------
#
# ``paper-online`` is the paper's drive, known 1.6 s ahead, at 100 Hz. The stabiliser is
# built once for the robot; the drive is what the local planner will announce.

import numpy as np
from matplotlib.figure import Figure

import ballast
from ballast.online import DriveAhead, IdealPlant, OnlineStabiliser
from ballast.online.run import executed_plan
from ballast.planner.problem import build_drive, build_setting

scenario = ballast.load_scenario("paper-online")
horizon, rate = scenario.online.horizon, scenario.online.rate  # [s], [Hz]
setting = build_setting(scenario)  # the robot: its model, regions, limits
drive = build_drive(scenario, setting)  # the drive, sampled at the plan's dt
motion = drive.motion
dt = motion.dt
stabiliser = OnlineStabiliser(setting, period=1.0 / rate)
print(f"H = {horizon} s at {rate:g} Hz: {int(round(horizon / dt))} samples ahead, "
      f"a cycle every {round(1 / (rate * dt))} samples")

# %%
# 2. The control loop
# -------------------
#
# Each cycle: read the vehicle's state (pose, velocity, acceleration) and the arm's (angles,
# rates), take the drive ahead, call :meth:`~ballast.online.OnlineStabiliser.cycle`, send
# the trajectory. Here the plant is ideal (the joints do what they are told, the vehicle
# follows its drive); on a robot the measurements come from odometry and joint states, and
# ``ballast verify``'s MuJoCo can stand in for the robot (``ballast online --verify``).

plant = IdealPlant(motion, setting.robot.q0)
pose = np.column_stack([motion.position, motion.yaw])  # x, y [m], yaw [rad]
ahead_samples = int(round(horizon / dt))
stride = int(round(1.0 / (rate * dt)))
n = len(motion.t)
seconds = []
for k in range(0, n - 1, stride):
    rows = np.minimum(np.arange(k, k + ahead_samples + 1), n - 1)  # at rest past the end
    ahead = DriveAhead(t=motion.t[0] + dt * np.arange(k, k + ahead_samples + 1),
                       pose=pose[rows])
    cycle = stabiliser.cycle(plant.vehicle(k), plant.arm(k), ahead)
    plant.execute(k, cycle, stride)  # the robot runs the first period of the trajectory
    seconds.append(cycle.seconds)

seconds = np.array(seconds) * 1e3
print(f"{len(seconds)} cycles, wall time p50 {np.percentile(seconds, 50):.1f} ms, "
      f"p99 {np.percentile(seconds, 99):.1f} ms (the period: {1e3 / rate:.0f} ms)")

# %%
# 3. What the robot did
# ---------------------
#
# The executed joints as a plan: its ZMP by the full model, beside the frozen arm's on the
# same drive, and the offline plan that knew the whole drive in advance.

executed = executed_plan(setting, drive, plant.executed_q())
offline = ballast.plan(scenario)
print(f"min stability degree: frozen arm {executed.summary()['min_degree_free']:.3f}, "
      f"online {executed.summary()['min_degree']:.3f}, offline {offline.summary()['min_degree']:.3f}")

fig = Figure(figsize=(7.0, 3.5), layout="constrained")
ax = fig.subplots()
ax.plot(executed.t, executed.degree_free, label="arm frozen")
ax.plot(executed.t, executed.degree, label=f"online stabiliser, H = {horizon:g} s")
ax.plot(offline.t, offline.degree, "--", label="offline plan (the whole drive known)")
ax.axhline(0.5, color="grey", lw=0.8, label="the valid region's edge")
ax.set(xlabel="t [s]", ylabel="stability degree")
ax.legend(loc="lower left")

# %%
# The stabiliser stays near the valid region's edge where the frozen arm leaves it: it sees
# the brake 1.6 s ahead, and the arm starts to move before the vehicle brakes, as the
# offline plan's does. A shorter horizon sees less: below about 0.4 s it can do worse than
# the frozen arm (:doc:`/guide/online` measures H from 0.1 s to the whole drive).
#
# 4. On the robot: ``ballast node``
# ---------------------------------
#
# ``ballast node`` runs this loop as a ROS 2 node (extra ``ros2``): it reads ``/odom``,
# ``/joint_states`` and the local planner's ``/ballast/drive_ahead`` (a ``nav_msgs/Path`` of
# stamped poses), sends ``/arm_controller/joint_trajectory`` every cycle, reports on
# ``/ballast/stability`` and holds the arm when its inputs go stale. To try it without a
# robot, ``ballast sim-robot`` is MuJoCo publishing what a robot would:
#
# .. code-block:: sh
#
#    pip install 'ballast[ros2]'
#    ballast node late-brake --ros-args -p use_sim_time:=true          # terminal 1
#    ballast sim-robot late-brake --out runs/late-brake-node          # terminal 2
#
# On a robot, run only the node on the robot's clock and remap its topics onto the robot's
# odometry, joint states, local planner and arm controller (:doc:`/guide/node`).
