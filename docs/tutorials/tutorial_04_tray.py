"""
Carrying a tray across a room
=============================

A robot carries a 20 kg tray from the kitchen door to a table across the room. Only the
tray's path is given: it must go at the tray's height, around one corner, gently. How
should the vehicle drive and the arm move, together, so that the robot stays up and the
vehicle keeps its own limits? This is the paper's level 3: only the endpoint's task is
given, and the vehicle's motion is derived with the arm's (:doc:`/guide/level3`).
"""

# %%
# 1. The robot and the tray's path
# --------------------------------
#
# The robot of the built-in ``tray-carry``: the paper's vehicle with a four-joint arm (yaw,
# shoulder, elbow, wrist) holding the tray. We give its path through the room in the world
# frame: 3.5 m ahead from where the tray starts, then 2 m to the left, around a corner of
# 0.6 m radius, with the tray's own speed, acceleration and jerk limits; and the vehicle's
# limits, a differential drive.

import ballast
from ballast import plots
from ballast.scenario import read_toml

data, source, base_dir = read_toml("tray-carry")
x0, y0, height = data["task"]["waypoints"][0]  # [m] where the initial posture holds it
data["task"].update(
    waypoints=[[x0, y0, height], [x0 + 3.5, y0, height], [x0 + 3.5, y0 + 2.0, height]],
    corner_radius=0.6,  # [m]
    max_speed=1.0, max_accel=2.5, max_jerk=15.0, max_lateral_accel=1.0)  # the tray's
data["motion"].update(max_speed=1.5, max_accel=3.0, max_jerk=25.0, holonomic=False)
scenario = ballast.scenario_from_dict(data, "tray-across-the-room", base_dir)
print(f"level {scenario.level}: the tray's path given, the vehicle's motion derived")

# %%
# 2. Plan it
# ----------
#
# The planner compares every candidate with the *rigid carry*: the arm frozen, the vehicle
# alone carrying the tray along its path. Its new ballast is the *reach offset* δ: how far
# the arm reaches ahead of the vehicle, so that when the tray brakes the heavy vehicle may
# brake less and catch up under it while the arm draws the tray back over the wheels.

plan = ballast.plan(scenario)
s = plan.summary()
rigid = s["min_degree_rigid"]
print(f"feasible: {plan.feasible}")
print("min stability degree, rigid carry → derived: "
      + (f"{rigid:.3f}" if rigid is not None else "—") + f" → {s['min_degree']:.3f}")
print(f"reach offset δ from {s['level3']['reach_offset_min'] * 1e3:.0f} to "
      f"{s['level3']['reach_offset_max'] * 1e3:.0f} mm; heading: {s['level3']['heading']}")

# %%
# The tray's path, the vehicle's derived path beside the rigid carry's, and both stability
# degrees against time:

fig = plots.carry(plan)

# %%
# The valid region's edge is at degree 0.5 here (a safety room of 0.1 m on a 0.4 m wide
# support). Where the rigid carry dips below it while turning and stopping, the derived
# motion stays on it: the vehicle lags the tray and catches up, and the arm's reach changes
# over the range printed above.
#
# 3. Further
# ----------
#
# - ``ballast verify`` replays the plan in MuJoCo with the tray's task checked at every
#   sample (:doc:`/guide/verify`).
# - A shelf beside the path: ``[[obstacle]]`` and ``[collision]`` keep the arm and the tray
#   clear of it (:doc:`/guide/collisions`; the built-in ``tray-shelf``).
# - Pushing a cart instead of carrying a tray: the cart's force on the hand, ``[force]``
#   (:doc:`/guide/forces`; the built-in ``tiago-push``).
