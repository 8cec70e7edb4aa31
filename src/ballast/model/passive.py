"""Passive joints: the joints that belong to the vehicle, not to the arm (:doc:`/guide/limits`).

A URDF of a mobile manipulator hangs its wheels, casters and suspension from the base as
joints like any other. ballast's inverse dynamics is that of a tree rooted at the
vehicle (O'), with the ground reaction acting on the vehicle as a whole: it gives the
ZMP, the wheel loads and the friction the drive needs. A joint between the base and a
body that touches the ground is not loaded by what hangs from it: it transmits part of
the ground reaction (a suspension spring the robot's weight, a wheel its traction, a
caster's swivel nothing at all), which a tree rooted at the vehicle does not distribute
to it. Its effort from that tree (for TIAGo dual's suspension, the wheel hanging from the
base: 116 N) is not what it carries, and a limit on it says nothing; its speed and
acceleration are the vehicle's. What such a joint carries is checked where the vehicle's
loads are: the wheel loads and the required friction.

So a joint that is not a ballast joint is **passive** when its subtree holds a collision
shape that touches the ground at the posture (the default support's rule,
:mod:`ballast.model.support`: a lowest point within 2 mm of the ground plane), whether or
not the scenario gives its contacts explicitly; or when the scenario lists it in
``[robot] passive_joints`` (a swivel whose caster has no collision shape, a spring the
geometry does not show). No effort, speed or acceleration limit applies to a passive
joint; a ballast joint cannot be one (a ballast joint that moves a ground contact is an
error where the model is built).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

__all__ = ["GROUND_CONTACT", "SCENARIO", "passive_joints"]

GROUND_CONTACT = "moves a ground contact"  # the reason of a joint found from the geometry
SCENARIO = "scenario"  # the reason of a joint the scenario lists


def passive_joints(names: Sequence[str], parents: Sequence[int], contacts: Iterable[int],
                   listed: Iterable[str] = ()) -> dict[str, str]:
    """The passive joints of a kinematic tree and why.

    Parameters
    ----------
    names : sequence of str
        Joint ``j``'s name, ``names[0]`` the root (pinocchio's ``model.names``).
    parents : sequence of int
        Joint ``j``'s parent joint, 0 for one on the root (pinocchio's ``model.parents``).
    contacts : iterable of int
        The joints that carry a collision shape touching the ground (its ``parentJoint``).
    listed : iterable of str
        The scenario's ``passive_joints``.

    Returns
    -------
    dict
        Name → reason, :data:`GROUND_CONTACT` for every joint on the path from the root
        to a touching shape, :data:`SCENARIO` for the others listed; in the tree's order.
    """
    found = set()
    for j in contacts:
        while j > 0:
            found.add(j)
            j = parents[j]
    listed = set(listed)
    out = {}
    for j in range(1, len(names)):
        if j in found:
            out[names[j]] = GROUND_CONTACT
        elif names[j] in listed:
            out[names[j]] = SCENARIO
    return out
