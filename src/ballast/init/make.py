"""``ballast init``: a commented scenario for a robot from its URDF, checked by planning it.

The steps, in order: find the URDF (:mod:`.robots`); read its tree with pinocchio; place
it at a posture (every joint at the URDF's zero, or mid-range where zero is outside its
limits); find what touches the ground there (:func:`ballast.model.support.ground_points`,
the rule ``ballast plan`` applies) and so the vehicle's passive joints
(:func:`ballast.model.passive.passive_joints`); split the joints (:mod:`.joints`); move
the ballast joints inside their limits and, where the zero asks a joint for more than its
effort, the arms to a posture that holds them (:mod:`.posture`); write
the file (:mod:`.text`) atomically; load it as ``ballast plan`` would and plan it.

Bad input raises before anything is written: a :class:`~ballast.exceptions.ScenarioError`
(no URDF, a URDF that does not parse, no base link, an endpoint not in the tree, no
movable joint), or an :class:`~ballast.exceptions.OutputError` (the file exists).
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from ..exceptions import OutputError, ScenarioError
from ..model.passive import passive_joints
from ..model.rigid import collision_shapes, configuration, did_you_mean, require_pinocchio
from ..model.support import ground_points, lowest_point, support_polygon
from ..output.io import write_text_atomically
from ..stability.regions import ConvexRegion
from .joints import JointSplit, joint_infos, split_joints
from .posture import initial_posture, start_posture
from .robots import RobotSource, resolve_robot
from .text import Drive, SupportFound, scenario_text

__all__ = ["InitResult", "init_scenario"]

SAFETY_ROOM = 0.35  # of the support's inscribed radius
PROHIBITIVE_MARGIN = 0.30  # of it


@dataclass(frozen=True, eq=False)
class InitResult:
    """What ``ballast init`` wrote and what planning it gave.

    Attributes
    ----------
    path : Path
        The scenario file written.
    text : str
        Its content.
    source : RobotSource
    base_link : str
    split : JointSplit
    posture : dict
        Joint name → initial value, SI.
    support : SupportFound
    plan : Plan or None
        The file planned (None when it does not load: ``load_error``).
    load_error : str or None
        Why the written file does not load (a robot that cannot stand at the posture), or,
        with ``plan``, that it plans on another support than the one written.
    """

    path: Path
    text: str
    source: RobotSource
    base_link: str
    split: JointSplit
    posture: dict
    support: SupportFound
    plan: object | None = None
    load_error: str | None = None

    @property
    def feasible(self) -> bool:
        return self.plan is not None and self.plan.feasible


def _support(shapes, carrier, moving: set[int], parents) -> SupportFound:
    """The default support (the shapes within 2 mm of the ground), or where nothing touches,
    the footprint of the vehicle's lowest shapes, written as explicit contacts."""
    points, touching = ground_points(shapes)
    sources = [(s.name, ground_points([s])[0]) for s in shapes if s.name in touching]
    explicit, lowest = False, 0.0
    try:
        polygon = support_polygon(points)
    except ValueError:
        def on_vehicle(j: int) -> bool:
            while j > 0:
                if j in moving:
                    return False
                j = parents[j]
            return True

        vehicle = [s for s in shapes if on_vehicle(carrier[s.name])]
        if not vehicle:
            raise ScenarioError("--urdf: no collision shape on the vehicle: the support polygon "
                                "cannot be derived; give [robot.support] contacts by hand") from None
        lowest = min(lowest_point(s) for s in vehicle)
        shifted = [replace(s, position=s.position - np.array([0.0, 0.0, lowest]))
                   for s in vehicle]
        points, touching = ground_points(shifted)
        try:
            polygon = support_polygon(points)
        except ValueError:
            raise ScenarioError(f"--urdf: the collision geometry touches the ground nowhere and "
                                f"its lowest shapes ({', '.join(touching)}) span no area: give "
                                "[robot.support] contacts by hand") from None
        sources = [(s.name, ground_points([s])[0]) for s in shifted if s.name in touching]
        explicit = True
    inradius = ConvexRegion.from_points(polygon).inradius
    return SupportFound(polygon=polygon, sources=sources, explicit=explicit, lowest=lowest,
                        safety_room=round(SAFETY_ROOM * inradius, 3),
                        prohibitive_margin=round(PROHIBITIVE_MARGIN * inradius, 3),
                        inradius=inradius)


def init_scenario(target: str | Path, urdf: str, endpoint: str | None = None,
                  payload: float | None = None, base_link: str | None = None,
                  force: bool = False, drive: Drive | None = None) -> InitResult:
    """Write a commented scenario for the robot of ``urdf`` and plan it.

    Parameters
    ----------
    target : path
        The scenario file to write (``.toml``).
    urdf : str
        A path, a ``package://`` URI or an example-robot-data robot's name.
    endpoint : str, optional
        The endpoint link; default the end of the longest arm (:mod:`.joints`).
    payload : float, optional
        [kg] a point mass at the endpoint.
    base_link : str, optional
        The link whose frame is O'; default the URDF's root link.
    force : bool
        Overwrite ``target`` if it exists.
    drive : Drive, optional
        The drive to start from; default :class:`~ballast.init.text.Drive`'s.

    Raises
    ------
    ScenarioError
        Bad input, one line; nothing is written.
    OutputError
        ``target`` exists (without ``force``) or is a folder.
    """
    target, drive = Path(target), drive or Drive()
    if target.is_dir():
        raise OutputError(f"{target}: is a folder; give the scenario file's path")
    if target.exists() and not force:
        raise OutputError(f"{target}: exists; --force overwrites it")
    if payload is not None and not (math.isfinite(payload) and payload >= 0.0):
        raise ScenarioError(f"--payload: {payload:g} kg; give a mass >= 0")
    source = resolve_robot(urdf, target.parent)
    pin = require_pinocchio()
    try:
        full = pin.buildModelFromUrdf(str(source.path))
    except Exception as exc:  # pinocchio raises ValueError or RuntimeError with urdfdom's text
        raise ScenarioError(f"--urdf: {source.path}: the URDF does not parse: "
                            f"{' '.join(str(exc).split())}") from None
    links = {f.name for f in full.frames if f.type == pin.FrameType.BODY}
    if base_link is None:
        if full.nframes < 2:
            raise ScenarioError(f"--urdf: {source.path.name} has no link to be the base")
        base_link, base_reason = full.frames[1].name, "the URDF's root link"
    elif base_link not in links:
        raise ScenarioError(f"--base-link: no link '{base_link}' in {source.path.name}"
                            f"{did_you_mean(base_link, links)}")
    else:
        base_reason = "given (--base-link)"

    info = joint_infos(full)
    posture = initial_posture(info)
    try:
        shapes, carrier = collision_shapes(source.path, posture, base_link)
    except ValueError as exc:
        raise ScenarioError(f"--urdf: the collision geometry of {source.path.name} does not "
                            f"load ({exc}); ballast init derives the support from it") from None
    _, touching = ground_points(shapes)
    passive = passive_joints(list(full.names), list(full.parents),
                             [carrier[name] for name in touching])
    data = full.createData()
    pin.forwardKinematics(full, data, configuration(pin, full, posture))
    split = split_joints(pin, full, data, passive, endpoint, links)
    moving = {full.getJointId(j) for j in split.ballast}
    j = full.frames[full.getFrameId(base_link, pin.FrameType.BODY)].parentJoint
    while j > 0:
        if j in moving:
            raise ScenarioError(f"--base-link: '{base_link}' is moved by '{full.names[j]}', a "
                                "joint of the arm; O' must be fixed to the vehicle")
        j = full.parents[j]
    zero, zero_reason = start_posture(pin, full, split, payload, base_link, hold=False)
    posture, posture_reason = start_posture(pin, full, split, payload, base_link)
    support = _support(shapes, carrier, moving, list(full.parents))

    def text_at(posture: dict[str, float], reason: str) -> str:
        return scenario_text(target.stem, source.uri, source.how, base_link, base_reason,
                             split, posture, reason, support, payload, drive)

    text = text_at(posture, posture_reason)
    if posture != zero:  # moved to hold the arm: not onto the ground, not into the robot
        why = ""
        if ground_points(collision_shapes(source.path, posture, base_link)[0])[1] != touching:
            why = "it puts a body on the ground"
        else:
            inside = _intersecting(text, target) - _intersecting(text_at(zero, ""), target)
            if inside:
                why = f"{' and '.join(sorted(inside)[0])} intersect there"
        if why:
            posture = zero
            text = text_at(zero, f"{zero_reason}; {posture_reason.split(';')[0]}, and the "
                                 f"posture that holds the arm is no good: {why}")
    tomllib.loads(text)  # an invariant: the text is TOML
    write_text_atomically(target, text)
    return _check(InitResult(target, text, source, base_link, split, posture, support))


def _intersecting(text: str, target: Path) -> set[tuple[str, str]]:
    """The link pairs that intersect at the posture of a scenario's ``text`` (the collision
    check leaves them out), or an empty set where it does not load."""
    from ..collision.pairs import build_pairs
    from ..model import build_model
    from ..validation import scenario_from_dict

    try:
        scenario = scenario_from_dict(tomllib.loads(text), str(target), target.parent)
        checked = build_pairs(scenario, build_model(scenario), str(target))
    except ScenarioError:
        return set()
    if checked is None:
        return set()
    return {(a, b) for a, b, why in checked.excluded if why.startswith("within the margin")}


def _check(result: InitResult) -> InitResult:
    """Load the written file as ``ballast plan`` does and plan it."""
    from ..levels import plan
    from ..validation import load_scenario

    try:
        scenario = load_scenario(result.path)
    except ScenarioError as exc:
        return replace(result, load_error=str(exc))
    planned = plan(scenario)
    written, used = np.asarray(result.support.polygon), np.asarray(planned.model.support)
    if written.shape != used.shape or not np.allclose(used, written, atol=1e-6):
        # the posture written (inside the limits, the effort eased) is not the one the
        # support was found at, and other shapes touch the ground there
        return replace(result, plan=planned, load_error=(
            f"{result.path}: robot.support: the plan stands on {len(used)} contacts at the "
            f"posture written, not the {len(written)} found at the URDF's zero; check "
            "[robot.posture] and give [robot.support] contacts"))
    return replace(result, plan=planned)
