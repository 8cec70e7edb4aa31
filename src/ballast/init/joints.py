"""A URDF's joints split into ballast joints and held joints, with the reasons.

The **arm** is the chain of movable joints from the base to the endpoint; its joints are
the ballast joints. Every other movable joint is held at its posture, for one of these
reasons:

- **passive**: it moves a ground contact (a wheel, a caster, a suspension:
  :mod:`ballast.model.passive`); it belongs to the vehicle;
- **beyond the endpoint**: the hand or gripper the arm carries;
- **off the arm**: another branch of the tree (a head, another arm, a sensor mount);
- **not one degree of freedom**: a floating, planar or spherical joint.

Without ``--endpoint`` the arm is the longest chain (in joints) of the tree once the
vehicle's joints are left out, cut at its **wrist**: a joint from which two or more
joints branch (the fingers of a hand, the jaws of a gripper) that all lie closer to it
than :data:`HAND_FRACTION` of the arm's length up to it (the sum of the distances between
its joints' origins, base to wrist: a torso from which the arms and the head branch is no
wrist). Its endpoint is the link the hand hangs from; an arm without a hand
ends at its last joint's link, followed down its fixed joints while they do not branch.
Arms of equal length (a dual-arm robot) are taken in the order of their wrist joints'
names, and the choice is said.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..exceptions import ScenarioError
from ..model.rigid import _kind, did_you_mean

__all__ = ["HAND_FRACTION", "JointInfo", "JointSplit", "joint_infos", "split_joints"]

HAND_FRACTION = 0.5  # a hand reaches at most this fraction of the arm that carries it
_ONE_DOF = ("revolute", "continuous", "prismatic")


@dataclass(frozen=True)
class JointInfo:
    """One movable joint as the URDF gives it.

    Attributes
    ----------
    name, kind : str
        ``kind``: ``"revolute"``, ``"continuous"``, ``"prismatic"`` or pinocchio's name.
    lower, upper : float
        Position limits [rad] or [m]; ±inf where none (a continuous joint).
    velocity, effort : float
        The URDF's limits [rad/s, N m] or [m/s, N]; inf where it gives none (0).
    """

    name: str
    kind: str
    lower: float
    upper: float
    velocity: float
    effort: float

    @property
    def prismatic(self) -> bool:
        return self.kind == "prismatic"


@dataclass(frozen=True)
class JointSplit:
    """The ballast joints and the held joints of a URDF.

    Attributes
    ----------
    ballast : tuple of str
        The arm's joints, base to endpoint.
    held : dict
        Every other movable joint → why it is held.
    endpoint : str
        The endpoint link.
    endpoint_reason : str
        How the endpoint was chosen, a sentence.
    joints : dict
        Name → :class:`JointInfo`, every movable joint in the tree's order.
    """

    ballast: tuple[str, ...]
    held: dict[str, str]
    endpoint: str
    endpoint_reason: str
    joints: dict[str, JointInfo] = field(default_factory=dict)


def joint_infos(full) -> dict[str, JointInfo]:
    """Every movable joint of pinocchio's model ``full`` of a URDF, in the tree's order."""
    return {full.names[j]: _info(full, j) for j in range(1, full.njoints) if full.joints[j].nv}


def _info(full, j: int) -> JointInfo:
    joint, kind = full.joints[j], _kind(full.joints[j])
    lo, hi = -math.inf, math.inf
    if kind in ("revolute", "prismatic"):
        a, b = float(full.lowerPositionLimit[joint.idx_q]), float(full.upperPositionLimit[joint.idx_q])
        lo, hi = (a, b) if a < b else (lo, hi)
    v = float(full.velocityLimit[joint.idx_v]) if joint.nv else 0.0
    e = float(full.effortLimit[joint.idx_v]) if joint.nv else 0.0
    return JointInfo(full.names[j], kind, lo, hi, v if v > 0.0 else math.inf,
                     e if e > 0.0 else math.inf)


def split_joints(pin, full, data, passive: dict[str, str], endpoint: str | None,
                 links: set[str]) -> JointSplit:
    """Split the joints of pinocchio's model ``full`` of a URDF (``data`` placed at the
    posture), ``passive`` its vehicle's joints (name → reason).

    Raises
    ------
    ScenarioError
        One line: no movable joint besides the vehicle's, an endpoint not in the tree
        (with the nearest link), or one no arm joint moves.
    """
    n = full.njoints
    info = joint_infos(full)
    arm_like = [j for j in range(1, n) if full.names[j] in info
                and info[full.names[j]].kind in _ONE_DOF and full.names[j] not in passive]
    if not arm_like:
        if passive:
            raise ScenarioError(f"--urdf: no movable joint but the vehicle's: each of "
                                f"{', '.join(list(passive)[:4])}{', ...' if len(passive) > 4 else ''}"
                                " moves a body on the ground at the URDF's zero; nothing can "
                                "balance")
        raise ScenarioError("--urdf: no movable joint (revolute, continuous or prismatic): "
                            "nothing can balance")
    usable = set(arm_like)
    children = {j: [c for c in range(1, n) if full.parents[c] == j and c in usable]
                for j in range(n)}

    def path(j: int) -> list[int]:  # the usable joints from the root to j
        out = []
        while j > 0:
            if j in usable:
                out.append(j)
            j = full.parents[j]
        return out[::-1]

    def is_wrist(a: int) -> bool:
        if len(children[a]) < 2:
            return False
        origin = data.oMi[a].translation
        hand = max(np.linalg.norm(data.oMi[b].translation - origin)
                   for b in full.subtrees[a][1:] if b in usable)
        chain = path(a)
        arm = sum(np.linalg.norm(data.oMi[b].translation - data.oMi[c].translation)
                  for b, c in zip(chain[:-1], chain[1:], strict=True))
        return hand <= HAND_FRACTION * arm

    if endpoint is not None:
        if endpoint not in links:
            raise ScenarioError(f"--endpoint: no link '{endpoint}' in the URDF"
                                f"{did_you_mean(endpoint, links)}")
        last = full.frames[full.getFrameId(endpoint, pin.FrameType.BODY)].parentJoint
        on_path = []
        j = last
        while j > 0:
            on_path.append(j)
            j = full.parents[j]
        moved_by = [full.names[j] for j in on_path if full.names[j] in passive]
        if moved_by:
            raise ScenarioError(f"--endpoint: '{endpoint}' is moved by '{moved_by[0]}', a "
                                "joint of the vehicle (it moves a ground contact); give a link "
                                "of the arm")
        chain = path(last)
        if not chain:
            raise ScenarioError(f"--endpoint: no joint moves '{endpoint}' (it is fixed to the "
                                "vehicle); give a link of the arm")
        cut, reason = chain[-1], "given (--endpoint)"
        hand = is_wrist(cut) and last == cut
    else:
        leaves = [j for j in arm_like if not children[j]]
        ends = set()
        for leaf in leaves:
            cut = leaf
            for a in path(leaf)[:-1][::-1]:  # the deepest wrist above the leaf
                if is_wrist(a):
                    cut = a
                    break
            ends.add(cut)
        longest = max(len(path(c)) for c in ends)
        tied = sorted((c for c in ends if len(path(c)) == longest), key=lambda c: full.names[c])
        cut, chain = tied[0], path(tied[0])
        hand = is_wrist(cut)
        reason = f"the end of the longest chain of movable joints ({longest} joints"
        reason += f", {'a hand beyond it' if hand else 'no hand'})"
        if len(tied) > 1:
            others = ", ".join(full.names[c] for c in tied[1:])
            reason += (f"; {len(tied)} arms of that length, the first by its wrist joint's "
                       f"name ({full.names[cut]}; also {others}: --endpoint picks another)")
        endpoint = _hand_link(pin, full, cut) if hand else _tool_link(pin, full, cut)
    ballast = tuple(full.names[j] for j in chain)
    beyond = set(full.subtrees[cut][1:])
    held: dict[str, str] = {}
    for name, joint in info.items():
        j = full.getJointId(name)
        if name in ballast:
            continue
        if name in passive:
            held[name] = f"passive: {passive[name]} (the vehicle's; no limit checked)"
        elif joint.kind not in _ONE_DOF:
            held[name] = f"a {joint.kind} joint, not one degree of freedom"
        elif j in beyond:
            held[name] = "beyond the endpoint: the hand or gripper" if hand \
                else "beyond the endpoint"
        else:
            branch = j
            while full.parents[branch] > 0 and full.parents[branch] not in chain:
                branch = full.parents[branch]
            held[name] = f"off the arm: the branch of {full.names[branch]}"
    return JointSplit(ballast, held, endpoint, reason, info)


def _body_children(pin, full) -> dict[int, list[tuple[int, bool]]]:
    """Body frame → its child body frames, each with whether its joint is fixed."""
    out: dict[int, list[tuple[int, bool]]] = {}
    for i, f in enumerate(full.frames):
        if f.type == pin.FrameType.BODY and i > 0:
            via = full.frames[f.parentFrame]
            if f.parentFrame > 0:
                out.setdefault(via.parentFrame, []).append(
                    (i, via.type == pin.FrameType.FIXED_JOINT))
    return out


def _child_link(pin, full, j: int) -> int:
    """The body frame of joint ``j``'s child link."""
    joint_frame = full.getFrameId(full.names[j], pin.FrameType.JOINT)
    return next(i for i, f in enumerate(full.frames)
                if f.type == pin.FrameType.BODY and f.parentFrame == joint_frame)


def _tool_link(pin, full, j: int) -> str:
    """An arm without a hand: its last joint's link, down its fixed joints while they do not
    branch."""
    children = _body_children(pin, full)
    link = _child_link(pin, full, j)
    while len(children.get(link, [])) == 1 and children[link][0][1]:
        link = children[link][0][0]
    return full.frames[link].name


def _hand_link(pin, full, wrist: int) -> str:
    """The link the hand hangs from: the deepest link every joint branching from the wrist
    hangs from."""
    def ancestors(body: int) -> list[int]:  # the body and the bodies above it, down to up
        out = [body]
        while full.frames[body].parentFrame > 0:
            body = full.frames[full.frames[body].parentFrame].parentFrame
            out.append(body)
        return out

    roots = [c for c in range(1, full.njoints) if full.parents[c] == wrist]
    chains = [ancestors(full.frames[full.getFrameId(full.names[c], pin.FrameType.JOINT)]
                        .parentFrame) for c in roots]
    common = set(chains[0]).intersection(*map(set, chains[1:]))
    return full.frames[next(b for b in chains[0] if b in common)].name
