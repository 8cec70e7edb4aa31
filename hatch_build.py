"""Wheel build hook: numba's cache for the kernels of a first ``ballast plan paper``.

numba compiles each kernel on its first call (about 9 s for the 13 that planning the paper's
robot and writing its plan need) and caches the machine code next to the source, keyed by
the source file's contents, the CPU and numba's version. This hook plans ``paper`` once
while the wheel is built, with the cache sent to a temporary directory, and puts those
files into the wheel beside the modules they belong to (``ballast/**/__pycache__``). A
``pip install .`` on this machine then answers its first command from the cache; on
another CPU or numba the files do not match and numba compiles as before.

Editable installs skip it (their cache fills in the source tree on first use), and so does
``BALLAST_NO_JIT_CACHE=1``. If planning fails, the wheel is built without the cache and
the build says why.

This module is also the build backend (``pyproject.toml``: ``backend-path``): hatchling's,
but a wheel's build environment gets numpy, numba, scipy and pydantic too, which planning
needs; an editable install's does not.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import hatchling.build as _hatchling
from hatchling.builders.hooks.plugin.interface import BuildHookInterface

# the PEP 517 hooks hatchling defines here (its metadata hooks only outside pip), re-exported
globals().update({name: getattr(_hatchling, name) for name in _hatchling.__all__
                  if name != "__all__"})
_hatchling_requires = _hatchling.get_requires_for_build_wheel

# what planning paper imports (a subset of [project] dependencies; keep the same bounds)
_PLANNING_REQUIRES = ["numpy>=1.26", "numba>=0.60", "scipy>=1.11", "pydantic>=2.5"]


def get_requires_for_build_wheel(config_settings: dict | None = None) -> list[str]:
    """PEP 517: hatchling's requirements, and what the hook needs to plan paper."""
    return [*_hatchling_requires(config_settings), *_PLANNING_REQUIRES]

_WARM = """
import sys
import ballast
from ballast import write_plan
write_plan(ballast.plan(ballast.load_scenario("paper")), sys.argv[1], figures=False)
"""


class CustomBuildHook(BuildHookInterface):
    """Fills numba's cache for a standard (not editable) wheel."""

    def initialize(self, version: str, build_data: dict) -> None:
        self._cache = None
        if version == "editable" or os.environ.get("BALLAST_NO_JIT_CACHE"):
            return
        src = Path(self.root, "src").resolve()
        cache = Path(tempfile.mkdtemp(prefix="ballast-numba-"))
        self._cache = cache
        env = {**os.environ, "NUMBA_CACHE_DIR": str(cache),
               "PYTHONPATH": os.pathsep.join([str(src), os.environ.get("PYTHONPATH", "")])}
        run = subprocess.run([sys.executable, "-c", _WARM, str(cache / "plan")], env=env,
                             capture_output=True, text=True)
        if run.returncode != 0:
            last = (run.stderr.strip().splitlines() or ["no output"])[-1]
            self.app.display_warning(f"ballast: numba's cache not built into the wheel ({last}); "
                                     "the first command will compile its kernels")
            return
        included = 0
        for package in [src / "ballast", *(p for p in (src / "ballast").rglob("*") if p.is_dir())]:
            # numba's NUMBA_CACHE_DIR layout: <dir name>_<sha1 of the dir's absolute path>
            key = f"{package.name}_{hashlib.sha1(str(package).encode()).hexdigest()}"
            for f in sorted((cache / key).glob("*.nb[ic]")):
                inside = package.relative_to(src).as_posix()
                build_data["force_include"][str(f)] = f"{inside}/__pycache__/{f.name}"
                included += 1
        if not included:  # numba laid its cache out otherwise: nothing matched
            self.app.display_warning("ballast: numba's cache was built but none of it matched "
                                     "the package's folders; the wheel carries no cache")

    def finalize(self, version: str, build_data: dict, artifact_path: str) -> None:
        if self._cache is not None:
            shutil.rmtree(self._cache, ignore_errors=True)
