"""The model layer: one interface, :class:`RobotModel`, for both robot forms.

- :mod:`.tree`: the interface, a tree of ballast joints carrying rigid bodies, with
  forward kinematics over whole trajectories, the moving mass and its Jacobian,
  and the bodies' angular momentum;
- :mod:`.particles`: the paper's particles (bodies without inertia);
- :mod:`.rigid`: a URDF via pinocchio (extra ``urdf``), imported only for one;
- :mod:`.support`: the support polygon from collision geometry;
- :mod:`.build`: a scenario's model, and the checks that it can stand.
"""

from .build import build_model
from .tree import Kinematics, RobotModel

__all__ = ["Kinematics", "RobotModel", "build_model"]
