"""Which URDF ``ballast init --urdf`` names: a path, a ``package://`` URI, or a robot of
example-robot-data by the name its loaders use (``tiago``, ``tiago_dual``, ``pr2``, ``ur5``).

example-robot-data installs its robots as ``robots/<robot>_description/<robots|urdf>/
<file>.urdf`` in the pip package's share folder (found as :mod:`ballast.model.packages`
finds ``package://`` URIs; nothing is downloaded, nothing is cloned). A name is the file's
stem (``tiago_dual`` → ``tiago_dual.urdf``); the loaders' few names that are not a stem
(``ur5`` → ``ur5_robot.urdf``) are listed here. The scenario keeps the ``package://`` URI
of such a robot, so that the file works wherever example-robot-data is installed.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from ..exceptions import ScenarioError
from ..model.packages import package_roots, resolve_uri
from ..model.rigid import did_you_mean

__all__ = ["RobotSource", "example_robots", "resolve_robot"]

_PACKAGE = "example-robot-data"
# example-robot-data's loader names whose URDF's stem differs: name → (description, file)
_ALIASES = {
    "ur3": ("ur_description", "ur3_robot.urdf"),
    "ur3_limited": ("ur_description", "ur3_joint_limited_robot.urdf"),
    "ur5": ("ur_description", "ur5_robot.urdf"),
    "ur5_limited": ("ur_description", "ur5_joint_limited_robot.urdf"),
    "ur10": ("ur_description", "ur10_robot.urdf"),
    "ur10_limited": ("ur_description", "ur10_joint_limited_robot.urdf"),
    "anymal": ("anymal_b_simple_description", "anymal.urdf"),
    "anymal_c": ("anymal_c_simple_description", "anymal.urdf"),
    "anymal_kinova": ("anymal_b_simple_description", "anymal-kinova.urdf"),
    "hyq": ("hyq_description", "hyq_no_sensors.urdf"),
    "solo8": ("solo_description", "solo.urdf"),
    "talos": ("talos_data", "talos_reduced.urdf"),
    "talos_box": ("talos_data", "talos_reduced_box.urdf"),
    "talos_full": ("talos_data", "talos_full_v2.urdf"),
    "talos_full_box": ("talos_data", "talos_full_v2_box.urdf"),
    "talos_arm": ("talos_data", "talos_left_arm.urdf"),
    "hector": ("hector_description", "quadrotor_base.urdf"),
    "iris": ("iris_description", "iris_simple.urdf"),
    "asr_twodof": ("asr_twodof_description", "TwoDofs.urdf"),
}


@dataclass(frozen=True)
class RobotSource:
    """A URDF found for ``--urdf``.

    Attributes
    ----------
    path : Path
        The file, absolute.
    uri : str
        What the scenario's ``[robot] urdf`` says: the ``package://`` URI for a package's
        robot, else the path relative to the scenario's folder where the URDF is inside it,
        else the absolute path.
    how : str
        How it was found, for the user: ``"path"``, ``"package"`` or ``"example-robot-data
        name"``.
    """

    path: Path
    uri: str
    how: str


def example_robots() -> dict[str, str]:
    """Every example-robot-data robot installed: name → ``package://`` URI (empty when the
    package is not installed)."""
    out: dict[str, str] = {}
    for root in package_roots():
        robots = root / _PACKAGE / "robots"
        if not robots.is_dir():
            continue
        for urdf in sorted(robots.glob("*/*/*.urdf")):
            rel = urdf.relative_to(root / _PACKAGE).as_posix()
            out.setdefault(urdf.stem, f"package://{_PACKAGE}/{rel}")
        for name, (description, file) in _ALIASES.items():
            for sub in ("urdf", "robots"):
                if (robots / description / sub / file).is_file():
                    out[name] = f"package://{_PACKAGE}/robots/{description}/{sub}/{file}"
        break  # the first installed copy, as package:// resolves
    return out


def resolve_robot(value: str, scenario_dir: Path) -> RobotSource:
    """The URDF that ``value`` names.

    Parameters
    ----------
    value : str
        A path (absolute, or relative to the working directory), a ``package://`` URI, or
        an example-robot-data robot's name.
    scenario_dir : Path
        The folder the scenario is written into (a path is written relative to it).

    Raises
    ------
    ScenarioError
        One line: no such file, no such package, or no robot of that name (with the
        nearest name).
    """
    if value.startswith("package://"):
        try:
            return RobotSource(resolve_uri(value), value, "package")
        except ValueError as exc:
            raise ScenarioError(f"--urdf: {exc}") from None
    path = Path(value).expanduser()
    if path.is_file():
        path = path.resolve()
        inside = path.is_relative_to(scenario_dir.resolve())
        uri = path.relative_to(scenario_dir.resolve()).as_posix() if inside else str(path)
        return RobotSource(path, uri, "path")
    if path.suffix == ".urdf" or len(path.parts) > 1:
        raise ScenarioError(f"--urdf: '{value}': no such file ({path.resolve()})")
    robots = example_robots()
    if value in robots:
        return RobotSource(resolve_uri(robots[value]), robots[value], "example-robot-data name")
    if not robots:
        raise ScenarioError(f"--urdf: '{value}' is neither a file nor a robot of "
                            "example-robot-data, which is not installed (`pip install "
                            "example-robot-data`)")
    raise ScenarioError(f"--urdf: '{value}' is neither a file nor a robot of "
                        f"example-robot-data{did_you_mean(value, robots)}")
