"""
Choosing the e-stop deceleration
================================

Every plan ballast makes knows the whole drive: its arm moves before the vehicle brakes.
An emergency stop is the brake nobody planned. If it fires at any moment of the drive,
does the robot stay up, and how hard may the safety controller brake? This tutorial asks
it of the paper's drive, for an arm that freezes on a stop and for ballast's causal
*reactive* arm (:doc:`/guide/estop`).
"""

# %%
# 1. The drive, and the stop
# --------------------------
#
# ``paper-estop`` is the paper's robot and drive. The stop: a brake of 4 m/s² that builds up
# at 30 m/s³, and 20 ms from the trigger until the arm's controller knows.

import numpy as np

import ballast
from ballast import plots
from ballast.estop import EStop
from ballast.estop.analysis import analyse, hardest_decel

scenario = ballast.load_scenario("paper-estop")
plan = ballast.plan(scenario)
stop = EStop(decel=4.0, jerk=30.0, latency=0.02)  # [m/s²], [m/s³], [s]

# %%
# 2. The stop fired at every moment
# ---------------------------------
#
# ``analyse`` triggers the stop at times spread over the moving part of the drive (12 here;
# ``ballast estop`` uses 60) and compares three arms on each braked drive, every ZMP by the
# full nonlinear model: ``frozen`` holds its angles, ``reactive`` is causal (the drive's own
# arm until the controller knows, then a motion planned from its measured state), and
# ``planned`` is the oracle that knew the stop in advance.

analysis = analyse(plan, stop, 12)
for name, entry in analysis.summary()["responses"].items():
    print(f"{name:9s} min degree {entry['min_degree']:+.3f}, tips at "
          f"{entry['tipped_triggers']} of {len(analysis.triggers)} triggers")

fig = plots.estop(analysis, scenario.name)

# %%
# A stability degree below 0 is a ZMP outside the support polygon: the robot tips. The
# frozen arm tips at most triggers once the drive is at speed; the reactive arm at none.
#
# 3. The hardest brake that tips at no trigger
# --------------------------------------------
#
# ``hardest_decel`` bisects the brake's deceleration to 0.5 % with the planner as the oracle.
# For the frozen arm it checks all triggers; for the reactive arm, whose every check is a
# linear programme per trigger, we check the three triggers around its worst one, which is
# quick and an upper bound (``ballast estop --find-decel`` checks every trigger).

frozen = hardest_decel(plan, stop, analysis.triggers, "frozen")
worst = analysis.worst["reactive"].t_trigger
near = np.sort(analysis.triggers[np.argsort(abs(analysis.triggers - worst))[:3]])
reactive = hardest_decel(plan, stop, near, "reactive")
print(f"frozen arm:   tip-free up to {frozen:.2f} m/s²")
print(f"reactive arm: tip-free up to {reactive:.2f} m/s² at the triggers {near} s")

# %%
# 4. What to set on the robot
# ---------------------------
#
# If the arm's controller only holds position on a stop, set the safety controller's
# deceleration below the ``frozen`` value; if it runs ballast's reactive arm
# (:func:`ballast.react`, or :class:`ballast.estop.ReactiveArm` step by step in its loop),
# below the ``reactive`` one, with a margin for what the model leaves out (tyre slip, a
# controller slower than ``latency``). On your own drives:
#
# .. code-block:: sh
#
#    ballast estop your-robot.toml --find-decel --out runs/your-robot/estop
#    ballast verify your-robot.toml --estop T   # the worst trigger T, replayed in MuJoCo
#
# One trigger, as the robot's controller would meet it:

response = ballast.react(plan, worst, stop.brake, latency=stop.latency)
print(f"reactive arm at t = {worst:.3f} s: min degree {response.measures['min_degree']:.3f}, "
      f"joints {response.q.shape}")
