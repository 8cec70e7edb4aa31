"""
How fast may I drive with this payload?
=======================================

The vehicle's motors could drive the path faster than its payload allows: braking hard
with a heavy load at arm's length tips the robot forward. With ``[motion] fastest = true``
ballast searches the fastest jerk-limited timing of the path whose compensated plan is
feasible, within the drive's own limits, and compares it with what the robot could do with
its arm frozen (:doc:`/guide/fastest`).

You need the ``fastest`` extra (``pip install 'ballast[fastest]'``: toppra, for the
frozen arm's time-optimal baseline).
"""

# %%
# 1. The paper's robot with its drive's limits raised
# ---------------------------------------------------
#
# ``paper-fast`` is the paper's robot and 3 m path, the drive allowed 6 m/s², 3 m/s and
# 40 m/s³, so that stability, not the motors, decides. ``read_toml`` gives a built-in's
# table, which we edit before checking it as a scenario.

import ballast
from ballast import plots
from ballast.scenario import read_toml

data, source, base_dir = read_toml("paper-fast")
print(data["motion"])

# %%
# 2. The fastest drive with the paper's 60 kg payload
# ---------------------------------------------------

plan = ballast.plan(ballast.scenario_from_dict(data, source, base_dir))
s = plan.summary()
found = s["fastest"]["limits"]
print(f"the drive takes {s['duration']:.3f} s, braking at {found['decel']:.2f} m/s²")
print(f"its limits' own profile: {s['duration_limits']:.3f} s; "
      f"the arm frozen: {s['duration_frozen']:.3f} s "
      f"(toppra's time-optimal frozen arm, jerk unlimited: {s['duration_frozen_toppra']:.3f} s)")

# %%
# The speed against the arc length: the drive's own limits, the ballast arm's fastest
# drive, the frozen arm's, with the stretches where stability binds shaded.

fig = plots.speed(plan)

# %%
# 3. With a heavier or a lighter payload
# --------------------------------------
#
# The answer depends on the payload. Each plan below is a whole search (a few plans each,
# under a second here); the same loop over a grid of payloads and limits, on many cores or a
# cluster, is a sweep (:doc:`/guide/sweeps`).

for mass in (20.0, 100.0):
    data["payload"]["mass"] = mass
    p = ballast.plan(ballast.scenario_from_dict(data, f"paper-fast, {mass:g} kg", base_dir))
    s = p.summary()
    print(f"{mass:5.0f} kg: {s['duration']:.3f} s, braking at {s['fastest']['limits']['decel']:.2f} "
          f"m/s² (the arm frozen: {s['duration_frozen']:.3f} s), feasible: {p.feasible}")

# %%
# Where the braking found is the drive's own ``max_decel``, the motors bind, not stability:
# the payload is light enough. The heavier the payload, the gentler the fastest brake, and the
# frozen arm's drive slows down much faster than the ballast arm's: moving the payload back
# over the wheels is what lets the vehicle brake hard. For your robot, ``ballast plan
# your-robot.toml`` with ``fastest = true`` gives the same numbers for your path, and
# ``ballast verify`` replays the fastest drive in MuJoCo (:doc:`/guide/verify`).
