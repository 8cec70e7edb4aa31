"""``ballast init``: a commented scenario for a robot from its URDF, checked by planning it.

- :mod:`.robots`: which URDF ``--urdf`` names (a path, ``package://``, an
  example-robot-data robot's name);
- :mod:`.joints`: its joints split into ballast and held joints, with the reasons;
- :mod:`.text`: the scenario file's text, every choice commented;
- :mod:`.make`: the steps, the atomic write and the check by planning;
- :mod:`.report`: what it found and what to look at, as lines for a person.
"""

from .make import InitResult, init_scenario
from .report import report_lines

__all__ = ["InitResult", "init_scenario", "report_lines"]
