"""Stability measures beyond the ZMP's place (:doc:`/guide/limits`), each a function of the same
trajectory arrays: the ground reaction and the friction it needs (:mod:`.friction`), the
load on every wheel (:mod:`.wheel_loads`) and the Force-Angle measure (:mod:`.force_angle`).
"""

from .force_angle import force_angle
from .friction import required_friction
from .measures import Measures, measure
from .wheel_loads import load_halfplanes, wheel_loads

__all__ = ["Measures", "force_angle", "load_halfplanes", "measure",
           "required_friction", "wheel_loads"]
