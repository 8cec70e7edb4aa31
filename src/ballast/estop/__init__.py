"""Unplanned emergency stops (:doc:`/guide/estop`): the braked drive (:mod:`.brake`), the arm's three
responses with the causal reactive arm (:mod:`.responses`), and the analysis over trigger
times and the hardest survivable deceleration (:mod:`.analysis`)."""

from .brake import Brake, brake_profile, braked_motion
from .responses import EStop, ReactiveArm, Response, frozen_response, planned_response, react

__all__ = ["Brake", "EStop", "ReactiveArm", "Response", "brake_profile", "braked_motion",
           "frozen_response", "planned_response", "react"]
