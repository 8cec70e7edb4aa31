"""Where ``package://`` URIs point: the installed ROS-style packages.

A URDF names its meshes, and a scenario may name its URDF, as
``package://<package>/<path>``. Packages are found, in this order, in every entry of
``ROS_PACKAGE_PATH`` (a package folder, or a folder of packages), under
``<prefix>/share`` of every ``AMENT_PREFIX_PATH`` entry, and under the ``share/``
folder of the ``cmeel.prefix`` that pip packages such as ``example-robot-data``
install into site-packages. Nothing is downloaded.
"""

from __future__ import annotations

import os
import site
import sys
from functools import lru_cache
from pathlib import Path

__all__ = ["package_roots", "resolve_uri"]

_SCHEME = "package://"


def package_roots() -> list[Path]:
    """Folders that hold packages (each package is a sub-folder), in search order."""
    roots: list[Path] = []
    for entry in os.environ.get("ROS_PACKAGE_PATH", "").split(os.pathsep):
        if entry:
            p = Path(entry)
            roots += [p, p.parent]  # a folder of packages, or a package folder itself
    for entry in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep):
        if entry:
            roots.append(Path(entry) / "share")
    roots += _cmeel_shares(tuple(sys.path))
    out: list[Path] = []
    for r in roots:
        if r.is_dir() and r not in out:
            out.append(r)
    return out


@lru_cache(maxsize=4)
def _cmeel_shares(paths: tuple[str, ...]) -> list[Path]:
    candidates = [*paths, *site.getsitepackages(), site.getusersitepackages()]
    return [Path(p) / "cmeel.prefix" / "share" for p in candidates
            if (Path(p) / "cmeel.prefix" / "share").is_dir()]


def resolve_uri(value: str, base_dir: str | Path | None = None) -> Path:
    """The file a URDF reference names: a ``package://`` URI, or a path.

    Parameters
    ----------
    value : str
        ``package://<package>/<path>``, an absolute path, or a path relative to
        ``base_dir`` (the scenario file's folder).
    base_dir : path, optional

    Returns
    -------
    Path
        Absolute, existing.

    Raises
    ------
    ValueError
        One sentence: the package or the file that was not found, and where it looked.
    """
    if value.startswith(_SCHEME):
        package, _, rest = value[len(_SCHEME):].partition("/")
        roots = package_roots()
        for root in roots:
            if (root / package).is_dir():
                path = root / package / rest
                if path.is_file():
                    return path.resolve()
                raise ValueError(f"'{value}': package '{package}' is at {root / package}, but it "
                                 f"has no file {rest}")
        where = ", ".join(str(r) for r in roots) or "nowhere (none installed)"
        raise ValueError(f"'{value}': package '{package}' not found (looked in ROS_PACKAGE_PATH, "
                         f"AMENT_PREFIX_PATH and pip's cmeel prefix: {where}; "
                         f"`pip install example-robot-data` provides example-robot-data)")
    path = Path(value)
    if not path.is_absolute() and base_dir is not None:
        path = Path(base_dir) / path
    if not path.is_file():
        raise ValueError(f"'{value}': no such file ({path.resolve()})")
    return path.resolve()
