"""Collisions (SPEC §19): the robot's bodies and the obstacles, the pairs checked, their
distances along a motion, and the step that keeps the arm clear.

- :mod:`.srdf`: an SRDF's disabled pairs;
- :mod:`.shapes`: coal's shapes for the model's geometry and the scenario's obstacles;
- :mod:`.pairs`: which pairs are checked (adjacent links, the SRDF, ``ignore`` and the
  initial posture's contacts left out, and reported);
- :mod:`.distance`: every checked pair's distance along a motion, with a broad phase;
- :mod:`.clearance`: the arm's step that keeps every pair at least ``margin`` apart.
"""

from .srdf import read_srdf

__all__ = ["read_srdf"]
