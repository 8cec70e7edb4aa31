"""``ballast report``: self-contained HTML pages (extra ``report``: plotly, trimesh).

- :mod:`.page`: a plan directory's page (the robot in 3D, the ZMP, every analysis the
  plan has, its summary and MuJoCo's);
- :mod:`.shapes`: the robot as it looks (URDF meshes, particle spheres);
- :mod:`.sections`: the plots of each analysis (fastest drive, world task, limits);
- :mod:`.tables`: numbers with their units (:mod:`ballast.output.labels`);
- :mod:`.other`: the pages of an e-stop analysis, a sweep, and two runs compared;
- :mod:`.write`: which page a directory gets, written atomically.
"""

from .page import MAX_FRAMES, build_report
from .write import write_report

__all__ = ["MAX_FRAMES", "build_report", "write_report"]
