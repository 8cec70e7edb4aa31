"""The posture ``ballast init`` starts a robot at.

Every joint starts at the URDF's zero, or mid-range where zero is outside its limits; a
ballast joint at least :data:`ROOM` of its range inside its limits (room for the planner
to move it). At rest a joint holds what hangs from it against gravity, and a URDF's
zero often stretches an arm out horizontally, where the shoulder needs more than its
limit (PR2, TIAGo with a payload). Where a checked joint (a ballast joint, or a held
one that is not passive, with an effort limit) needs more than :data:`EFFORT_SHARE` of
its limit at rest, the ballast joints move to the posture that minimises the largest
share (a smooth maximum), from the zero, within their limits with that room, and with the
arm's link origins at least :data:`CLEARANCE` above the ground: the gravity torques
``τ = g(q)`` of the whole tree with the payload, pinocchio's
``computeGeneralizedGravity``. Held arms stay at the zero (the user's to set). The caller
checks that the arm moved into no other body (:mod:`.make`).
"""

from __future__ import annotations

import math

import numpy as np

from ..model.rigid import configuration
from .joints import JointInfo, JointSplit

__all__ = ["CLEARANCE", "EFFORT_SHARE", "ROOM", "initial_posture", "start_posture"]

ROOM = 0.1  # a ballast joint's posture at least this fraction of its range inside
EFFORT_SHARE = 0.8  # of its limit a joint may need at rest before the posture changes
CLEARANCE = 0.15  # [m] the arm's link origins stay this high above the ground
_SOFTMAX = 30.0  # sharpness of the smooth maximum of the shares
_LOW_WEIGHT = 1e3  # [1/m²] the cost of a link below CLEARANCE


def _zero(joint: JointInfo) -> float:
    return 0.0 if joint.lower <= 0.0 <= joint.upper else 0.5 * (joint.lower + joint.upper)


def _bounds(joint: JointInfo, room: float) -> tuple[float, float]:
    lo, hi = (joint.lower, joint.upper) if math.isfinite(joint.lower) else (-math.pi, math.pi)
    return lo + room * (hi - lo), hi - room * (hi - lo)


def initial_posture(info: dict[str, JointInfo]) -> dict[str, float]:
    """Every one-degree-of-freedom joint at the URDF's zero, or mid-range (SI)."""
    return {n: _zero(j) for n, j in info.items()
            if j.kind in ("revolute", "continuous", "prismatic")}


def start_posture(pin, full, split: JointSplit, payload: float | None, base_link: str,
                  hold: bool = True) -> tuple[dict[str, float], str]:
    """The posture (joint name → SI value) and a sentence saying how it was chosen.

    Parameters
    ----------
    pin : module
    full : pinocchio.Model
        The URDF's model.
    split : JointSplit
    payload : float or None
        [kg] at the endpoint's origin.
    base_link : str
        The link on the ground (O').
    hold : bool
        False: the URDF's zero whatever the efforts.
    """
    info = split.joints
    posture = initial_posture(info)
    for name in split.ballast:
        lo, hi = _bounds(info[name], ROOM)
        if math.isfinite(info[name].lower):
            posture[name] = float(np.clip(posture[name], lo, hi))
    model = pin.Model(full)
    if payload:
        frame = model.frames[model.getFrameId(split.endpoint, pin.FrameType.BODY)]
        model.appendBodyToJoint(frame.parentJoint, pin.Inertia(
            payload, frame.placement.translation, np.zeros((3, 3))), pin.SE3.Identity())
    data = model.createData()
    checked = [n for n in [*split.ballast, *split.held] if n in posture
               and math.isfinite(info[n].effort) and not split.held.get(n, "").startswith("passive")]
    free = list(split.ballast)
    carried = [i for i, f in enumerate(model.frames) if f.type == pin.FrameType.BODY
               and f.parentJoint in set(model.subtrees[model.getJointId(free[0])])]
    base = model.getFrameId(base_link, pin.FrameType.BODY)
    joints = {n: model.joints[model.getJointId(n)] for n in posture}
    limit = np.array([info[n].effort for n in checked])

    def shares(values: dict[str, float]) -> np.ndarray:
        tau = pin.computeGeneralizedGravity(model, data, configuration(pin, model, values))
        return np.abs(np.array([tau[joints[n].idx_v] for n in checked])) / limit

    zero = shares(posture) if checked else np.zeros(0)
    if not checked or zero.max() <= EFFORT_SHARE or not hold:
        return posture, "the URDF's zero (ballast joints 10 % of their range inside their limits)"
    from scipy.optimize import minimize
    from scipy.special import logsumexp

    worst = checked[int(np.argmax(zero))]

    def low(values: dict[str, float]) -> float:
        """How far the arm's links come below :data:`CLEARANCE` over the base [m²]."""
        pin.framesForwardKinematics(model, data, configuration(pin, model, values))
        ground = data.oMf[base].translation[2]
        z = np.array([data.oMf[i].translation[2] for i in carried]) - ground
        return float((np.maximum(CLEARANCE - z, 0.0) ** 2).sum())

    def cost(x: np.ndarray) -> float:
        values = posture | dict(zip(free, x, strict=True))
        s = shares(values)
        return float(logsumexp(_SOFTMAX * s) / _SOFTMAX) + _LOW_WEIGHT * low(values)  # no overflow

    bounds = [_bounds(info[n], ROOM) for n in free]
    best = minimize(cost, np.array([posture[n] for n in free]), method="L-BFGS-B",
                    bounds=bounds)
    moved = posture | {n: float(v) for n, v in zip(free, best.x, strict=True)}
    after = shares(moved)
    if after.max() >= zero.max() or low(moved) > 0.0:
        return posture, (f"the URDF's zero: {worst} needs {zero.max():.0%} of its effort "
                         "limit at rest there, and no posture of the arm needs less")
    return moved, (f"at the URDF's zero {worst} needs {zero.max():.0%} of its effort limit "
                   f"at rest; the arm moved to need at most {after.max():.0%} of any joint's")
