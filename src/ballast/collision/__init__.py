"""Collisions (:doc:`/guide/collisions`): the robot's bodies and the obstacles, the pairs checked, their
distances along a motion, and the step that keeps the arm clear.

- :mod:`.srdf`: an SRDF's disabled pairs;
- :mod:`.shapes`: coal's shapes for the model's geometry and the scenario's obstacles;
- :mod:`.pairs`: which pairs are checked (adjacent links, the SRDF, ``ignore`` and the
  initial posture's contacts left out, and reported);
- :mod:`.distance`: every checked pair's distance along a motion, with a broad phase;
- :mod:`.check`: a plan's check, its ``collision`` spans and summary.

The arm's step that keeps every pair at least ``margin`` apart is the compensation's
(:mod:`ballast.compensation.clearance`).
"""

from .srdf import read_srdf

__all__ = ["read_srdf"]
