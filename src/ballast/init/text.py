"""The scenario file ``ballast init`` writes: TOML with a comment on every choice.

Every value carries its unit and where it came from (the URDF, the collision geometry,
or a default to start from); what the user should check says so. Units are the
scenario's: [deg] for revolute and continuous joints, [m] for prismatic ones, SI
otherwise.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .joints import JointInfo, JointSplit

__all__ = ["Drive", "SupportFound", "scenario_text"]

_COMMENT_COLUMN = 35


@dataclass(frozen=True)
class Drive:
    """The drive to start from: accelerate, cruise, brake along X, and the e-stop.

    The values are a moderate indoor drive, not the robot's: 0.5 m/s, about 0.05 g to
    speed up and 0.1 g to stop, an e-stop at 0.15 g.
    """

    goal: float = 2.0  # [m] along X from the origin
    max_speed: float = 0.5  # [m/s]
    max_accel: float = 0.5  # [m/s²]
    max_decel: float = 1.0  # [m/s²]
    max_jerk: float = 5.0  # [m/s³]
    estop_decel: float = 1.5  # [m/s²]
    estop_jerk: float = 15.0  # [m/s³]
    estop_latency: float = 0.05  # [s]
    estop_triggers: int = 20
    dt: float = 0.005  # [s] the jerk ramps (0.1 s) are 20 samples
    rest: float = 1.0  # [s]


@dataclass(frozen=True)
class SupportFound:
    """The support polygon and where it comes from.

    Attributes
    ----------
    polygon : (V, 2) array
        The hull's vertices in O' [m], as ``ballast plan`` uses them.
    sources : list of (str, (K, 2) array)
        Each contributing collision shape and its ground points [m].
    explicit : bool
        The geometry touches nothing: ``polygon`` is the footprint of the lowest shapes,
        written as ``contacts``.
    lowest : float
        The lowest shape's height [m] (0 when shapes touch).
    safety_room, prohibitive_margin : float
        [m] from the polygon's inscribed circle.
    inradius : float
        [m]
    """

    polygon: np.ndarray
    sources: list
    explicit: bool
    lowest: float
    safety_room: float
    prohibitive_margin: float
    inradius: float


def _s(value: str) -> str:
    return json.dumps(value, ensure_ascii=False)


def _num(value: float) -> str:
    text = f"{value:.6g}"
    return text if any(c in text for c in ".e") or "inf" in text else text + ".0"


def _line(code: str, comment: str = "") -> str:
    if not comment:
        return code
    return f"{code:<{_COMMENT_COLUMN - 1}} # {comment}" if len(code) < _COMMENT_COLUMN - 1 \
        else f"{code}  # {comment}"


def _wrapped(text: str, width: int = 88) -> list[str]:
    """``text`` as comment lines."""
    import textwrap

    return [f"# {line}" for line in textwrap.wrap(text, width - 2)]


def _unit_value(joint: JointInfo, value: float) -> float:
    return value if joint.prismatic else math.degrees(value)


def _limits(joint: JointInfo) -> str:
    """The URDF's limits of a joint, in the scenario's units."""
    p, v, e = ("m", "m/s", "N") if joint.prismatic else ("deg", "deg/s", "N m")
    if math.isfinite(joint.lower):
        pos = f"[{_unit_value(joint, joint.lower):.4g}, {_unit_value(joint, joint.upper):.4g}] {p}"
    else:
        pos = "unbounded"
    vel = f"{_unit_value(joint, joint.velocity):.4g} {v}" if math.isfinite(joint.velocity) \
        else "no speed limit"
    eff = f"{joint.effort:.4g} {e}" if math.isfinite(joint.effort) else "no effort limit"
    return f"{pos}, {vel}, {eff}"


def scenario_text(name: str, urdf: str, urdf_how: str, base_link: str, base_reason: str,
                  split: JointSplit, posture: dict[str, float], posture_reason: str,
                  support: SupportFound,
                  payload: float | None, drive: Drive) -> str:
    """The scenario file's text.

    Parameters
    ----------
    name : str
        The scenario's name.
    urdf : str
        ``[robot] urdf`` as written (a ``package://`` URI or a path relative to the file).
    urdf_how, base_reason : str
        How the URDF and the base link were found, for the comments.
    base_link : str
    split : JointSplit
    posture : dict
        Joint name → initial value, SI; only the non-zero ones are written.
    posture_reason : str
        How it was chosen.
    support : SupportFound
    payload : float or None
        [kg] at the endpoint.
    drive : Drive
    """
    joints = split.joints
    out = [f"# {name}: written by `ballast init` from {urdf} ({urdf_how}).",
           "# Check it: `ballast plan` this file (feasible or not, and why), `ballast estop` it",
           "# (an unplanned stop at any moment). Every key: docs: reference/scenario.",
           f"name = {_s(name)}", "", "[robot]",
           _line(f"urdf = {_s(urdf)}", "resolved in the installed packages"
                 if urdf.startswith("package://") else "a path, relative to this file's folder"
                 if not Path(urdf).is_absolute() else "an absolute path"),
           _line(f"base_link = {_s(base_link)}", f"O': {base_reason}; X' forward, Z' up"),
           _line("ballast_joints = [" + ", ".join(_s(j) for j in split.ballast) + "]",
                 "the arm, base to endpoint: the planner moves these"),
           _line(f"endpoint = {_s(split.endpoint)}", split.endpoint_reason),
           "# passive_joints = []             # further joints of the vehicle (a caster's swivel",
           "                                  # without collision shape): no limit checked on them",
           "",
           "# The joints found, with the URDF's limits (position, speed, effort):"]
    width = max(len(j) for j in joints)
    for j in split.ballast:
        out.append(f"#   ballast  {j:<{width}}  {joints[j].kind:<10}  {_limits(joints[j])}")
    groups: dict[str, list[str]] = {}
    for j, reason in split.held.items():
        groups.setdefault(reason, []).append(j)
    for reason, names in groups.items():
        out.append(f"#   held, {reason}:")
        out += [f"#   held     {j:<{width}}  {joints[j].kind:<10}  {_limits(joints[j])}"
                for j in names]
    out += ["# Held joints stay at their posture; their efforts are checked against their",
            "# limits, except a passive joint's.", ""]

    out.append(_line("[robot.posture]", "[deg], [m] prismatic; unlisted joints are 0"))
    out += _wrapped(posture_reason + "; set the robot's working posture")
    shown = {j: round(_unit_value(joints[j], v), 5 if joints[j].prismatic else 3)
             for j, v in posture.items()}
    listed = [(j, v) for j, v in shown.items() if v != 0.0]
    for j, v in listed:
        out.append(f"{j} = {_num(v)}")
    if not listed:
        out.append("# (every joint at 0)")
    out.append("")

    out.append("# [robot.limits] tightens the URDF's limits (same units), e.g. for the ballast joints:")
    out.append("# [robot.limits]")
    for j in split.ballast:
        if math.isfinite(joints[j].lower):
            lo, hi = (_unit_value(joints[j], x) for x in (joints[j].lower, joints[j].upper))
            out.append(f"# {j} = [{lo:.4g}, {hi:.4g}]")
    missing = [j for j in split.ballast if not math.isfinite(joints[j].velocity)]
    out.append("# [robot.limits.velocity]         # [deg/s] or [m/s]")
    out += [f"# {j} = ...                    # the URDF gives no speed limit" for j in missing]
    out.append("# [robot.limits.accel]            # [deg/s²] or [m/s²]: the URDF gives none")
    out.append("# [robot.limits.effort]           # [N m] or [N], a ballast or held joint")
    out.append("")

    if payload is not None:
        out += [_line("[robot.payload]", "--payload: a point mass at the endpoint"),
                f"link = {_s(split.endpoint)}",
                _line(f"mass = {_num(payload)}", "[kg]"),
                _line("offset = [0.0, 0.0, 0.0]", "[m] in that link's frame"), ""]

    if support.explicit:
        out += ["# The support polygon: NO collision shape touches the ground at this posture",
                f"# (the lowest is {support.lowest * 1e3:.1f} mm above it). These contacts are the",
                "# footprint of the lowest shapes, an upper bound of the real support: replace",
                "# them by the wheels' and casters' contact points [m] in O'.",
                "[robot.support]",
                "contacts = [" + ", ".join(f"[{x:.6f}, {y:.6f}]" for x, y in support.polygon)
                + "]"]
    else:
        out += ["# The support polygon, from the collision geometry as `ballast plan` derives it:",
                "# the lowest points of every shape within 2 mm of the ground at the posture,",
                "# their convex hull [m] in O' (summary.json's support, in this order):"]
        owners = _vertex_shapes(support)
        out += [f"#   {i}: [{x:.4f}, {y:.4f}]" + (f"  ({', '.join(owners[i])})" if owners[i] else "")
                for i, (x, y) in enumerate(support.polygon)]
        out.append("# from the shapes:")
        for shape, points in support.sources:
            at = ", ".join(f"[{x:.4f}, {y:.4f}]" for x, y in np.unique(np.round(points, 4),
                                                                    axis=0)[:4])
            more = f" (+{len(points) - 4})" if len(np.unique(np.round(points, 4), axis=0)) > 4 \
                else ""
            out.append(f"#   {shape}: {at}{more}")
        wheels = [i for i, names in enumerate(owners)
                  if any("wheel" in n and "caster" not in n for n in names)]
        guess = wheels or [0, 1]
        out += ["# [robot.support]",
                _line(f"# driven = {guess}", "the contacts (indices above) that transmit "
                      "traction; default all"),
                "#   " + (f"{guess}: the contacts of the shapes named as wheels (not casters); "
                          "check them" if wheels else
                          "an example: name the driven wheels' contacts (casters roll freely)")]
    out.append("")

    out += ["[motion]                           # a drive to start from: accelerate, cruise, brake",
            _line('kind = "s-curve"', "point to point along a straight line"),
            _line("start = [0.0, 0.0]", "[m] world"),
            _line(f"goal = [{_num(drive.goal)}, 0.0]", "[m]"),
            _line(f"max_speed = {_num(drive.max_speed)}", "[m/s]"),
            _line(f"max_accel = {_num(drive.max_accel)}", "[m/s²]"),
            _line(f"max_decel = {_num(drive.max_decel)}", "[m/s²] braking: about 0.1 g, a firm stop"),
            _line(f"max_jerk = {_num(drive.max_jerk)}", "[m/s³]"), ""]
    out += ["[stability]",
            _line(f"safety_room = {_num(support.safety_room)}",
                  f"[m] {support.safety_room / support.inradius:.0%} of the support's inscribed "
                  f"radius ({support.inradius:.3f} m)"),
            _line(f"prohibitive_margin = {_num(support.prohibitive_margin)}",
                  f"[m] {support.prohibitive_margin / support.inradius:.0%} of it"),
            _line("step = 0.002", "ΔS [m]"),
            "# friction = 0.6                  # the ground's μ: checks that the wheels do not slip",
            ""]
    out += ["[estop]                            # for `ballast estop`: an unplanned stop",
            _line(f"decel = {_num(drive.estop_decel)}",
                  "[m/s²] the brake (`ballast estop --find-decel` finds the hardest)"),
            _line(f"jerk = {_num(drive.estop_jerk)}", "[m/s³] how fast it builds up"),
            _line(f"latency = {_num(drive.estop_latency)}",
                  "[s] until the arm's controller knows"),
            _line(f"triggers = {drive.estop_triggers}", "trigger times over the drive"), ""]
    out += ["[solver]",
            _line(f"dt = {_num(drive.dt)}", "[s]"),
            _line(f"rest = {_num(drive.rest)}", "[s] padded before and after the drive"), ""]
    return "\n".join(out)


def _vertex_shapes(support: SupportFound) -> list[list[str]]:
    """For each vertex of the support polygon, the collision shapes whose ground points
    hold it (within 0.1 mm)."""
    return [[name for name, points in support.sources
             if len(points) and np.min(np.linalg.norm(np.asarray(points) - vertex, axis=1)) < 1e-4]
            for vertex in support.polygon]
