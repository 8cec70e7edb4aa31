"""Online: the drive known only a horizon ahead, in the control loop (:doc:`/guide/online`).

- :mod:`.finite_horizon`: the linear step from a measured state, the unstable mode pinned;
- :mod:`.preview`: Kajita's preview servo, the baseline;
- :mod:`.stabiliser`: one cycle (:class:`OnlineStabiliser`);
- :mod:`.announced`: what the local planner has announced at each time;
- :mod:`.loop`: the control loop on a plant; :mod:`.run` and :mod:`.outputs`: ``ballast online``.
"""

from ..motion.announced import Announcements
from .loop import IdealPlant, OnlineRun, run_loop
from .run import OnlineResult, run_online
from .stabiliser import ArmState, Cycle, DriveAhead, OnlineStabiliser, VehicleState

__all__ = ["Announcements", "ArmState", "Cycle", "DriveAhead", "IdealPlant", "OnlineResult",
           "OnlineRun", "OnlineStabiliser", "VehicleState", "run_loop", "run_online"]
