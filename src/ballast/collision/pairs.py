"""Which pairs of bodies are checked (:doc:`/guide/collisions`), and why the others are not.

Every pair of bodies that can move relative to each other is a candidate: two parts of the
robot on different ballast joints' frames (one frame carries rigid parts whose distance
never changes), and each obstacle with each part of the robot that moves relative to it.
Left out, and reported, as MoveIt's setup assistant does: adjacent links (joined by a
joint), the SRDF's disabled pairs, the scenario's ``ignore``, and robot pairs already within
the margin at the initial posture. An obstacle that intersects the robot at the start is
the scenario's error.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..exceptions import ScenarioError
from ..model import RobotModel
from ..model.packages import resolve_uri
from ..model.rigid import did_you_mean
from ..motion import VehicleMotion
from .distance import pair_distances
from .shapes import WORLD, Bodies, bodies_of
from .srdf import read_srdf

__all__ = ["CheckedPairs", "build_pairs"]


@dataclass(frozen=True, eq=False)
class CheckedPairs:
    """The collision check of one robot among its obstacles.

    Attributes
    ----------
    bodies : Bodies
    pairs : (P, 2) int array
        The checked pairs (indices into ``bodies``).
    margin : float
        [m] the least distance allowed.
    avoid : bool
        Whether the compensation keeps the margin (else it is only reported).
    excluded : tuple of (str, str, str)
        The link pairs not checked, with the reason.
    """

    bodies: Bodies
    pairs: np.ndarray
    margin: float
    avoid: bool
    excluded: tuple

    def vehicle_frames(self, motion: VehicleMotion):
        """``(origin (N, 3), rotation (N, 3, 3))`` of O' along ``motion`` where a checked pair
        has a body in the world (the distances need O' to see it), else None."""
        if len(self.pairs) and np.any(self.bodies.frame[self.pairs] == WORLD):
            return motion.origin, motion.rotation
        return None

    @property
    def names(self) -> tuple[str, ...]:
        """(P,) each pair as ``"link_a / link_b"``."""
        links = self.bodies.links
        return tuple(f"{links[a]} / {links[b]}" for a, b in self.pairs)

    def start_check(self, source: str, robot: RobotModel, motion: VehicleMotion) -> None:
        """Raise a one-line :class:`ScenarioError` if an obstacle intersects the robot at the
        motion's first sample (the arm at its posture)."""
        with_obstacle = self.bodies.obstacle[self.pairs].any(axis=1)
        if not with_obstacle.any():
            return
        pairs = self.pairs[with_obstacle]
        d = pair_distances(self.bodies, pairs, robot.frozen(1), (motion.origin[:1],
                                                                 motion.rotation[:1]), 0.0)
        hit = np.flatnonzero((d.value[0] < 0.0) & d.exact[0])
        if len(hit):
            a, b = pairs[hit[0]]
            obstacle, part = (a, b) if self.bodies.obstacle[a] else (b, a)
            raise ScenarioError(
                f"{source}: obstacle: '{self.bodies.names[obstacle]}' intersects the robot's "
                f"{self.bodies.links[part]} at the start ({-d.value[0, hit[0]] * 1e3:.1f} mm "
                "deep); move it, or the drive's start")


def build_pairs(scenario, robot: RobotModel, source: str) -> CheckedPairs | None:
    """The pairs a scenario checks, or None where nothing is checked (a particle robot
    without radii or a box, and no obstacle).

    Raises
    ------
    ScenarioError
        An unknown link in ``collision.ignore`` (an SRDF's pair naming a link the robot
        does not have is skipped, as MoveIt warns and goes on: SRDFs are written for a whole
        robot), an obstacle named as a link or another obstacle, an ignore pair of one link,
        a vehicle-fixed obstacle that intersects the robot at its posture.
    """
    spec = scenario.collision
    obstacles = tuple(scenario.obstacle)
    if not robot.geometry or (not scenario.is_urdf and spec is None and not obstacles):
        if obstacles and not robot.geometry:
            raise ScenarioError(
                f"{source}: obstacle: the robot has no collision geometry to check them "
                "against; give the particles a radius ([[arm.joints]] radius, [payload] "
                "radius) or the vehicle a box ([vehicle] box)")
        return None
    margin = 0.0 if spec is None else spec.margin
    bodies = bodies_of(robot, obstacles)
    links = {link.name: link for link in robot.links}
    known = set(links) | set(bodies.links)
    named: set[str] = set()
    for k, name in enumerate(bodies.links[i] for i in np.flatnonzero(bodies.obstacle)):
        if name in links or name in named:  # a pair is named by its links: one name, one body
            raise ScenarioError(f"{source}: obstacle[{k}].name: '{name}' is already the name of "
                                f"{'a link of the robot' if name in links else 'an obstacle'}; "
                                "give each obstacle its own name")
        named.add(name)
    skip: dict[frozenset, str] = {}
    for link in robot.links:  # adjacent: joined by a joint
        if link.parent is not None:
            skip.setdefault(frozenset((link.name, link.parent)), "adjacent")
    if spec is not None and spec.srdf is not None:
        for a, b, reason in read_srdf(resolve_uri(spec.srdf)):
            if a in known and b in known:
                skip.setdefault(frozenset((a, b)), f"srdf: {reason or 'disabled'}")
    if spec is not None:
        for k, pair in enumerate(spec.ignore):
            for name in pair:
                if name not in known:
                    raise ScenarioError(f"{source}: collision.ignore[{k}]: no link '{name}' in "
                                        f"the robot or the obstacles{did_you_mean(name, known)}")
            if pair[0] == pair[1]:
                raise ScenarioError(f"{source}: collision.ignore[{k}]: '{pair[0]}' twice; a "
                                    "pair is two links (a link is never checked against itself)")
            skip.setdefault(frozenset(pair), "ignore")
    frame = bodies.frame
    candidates, rigid, excluded = [], [], {}
    for a in range(len(bodies)):
        for b in range(a + 1, len(bodies)):
            if bodies.obstacle[a] and bodies.obstacle[b]:
                continue
            key = frozenset((bodies.links[a], bodies.links[b]))
            if len(key) == 1:
                continue  # two shapes of one link
            if key in skip:
                excluded[tuple(sorted(key))] = skip[key]
                continue
            if frame[a] == frame[b] and frame[a] != WORLD:
                rigid.append((a, b))  # one frame carries both (a link, or an obstacle on the
                continue              # vehicle): their distance never changes
            candidates.append((a, b))
    pairs = np.array(candidates, dtype=int).reshape(-1, 2)
    # at the posture, in one distance call: the robot's moving pairs within the margin are
    # reported, not checked (they touch by design); the rigid ones are reported with their
    # constant distance; an obstacle fixed to the vehicle must not cut through the robot
    robot_pair = ~bodies.obstacle[pairs].any(axis=1)
    on_vehicle = ~robot_pair & (frame[pairs] != WORLD).all(axis=1)
    rigid = np.array(rigid, dtype=int).reshape(-1, 2)
    posture = np.concatenate([pairs[robot_pair], pairs[on_vehicle], rigid])
    moving = np.arange(len(posture)) < robot_pair.sum()
    together = np.arange(len(posture)) >= len(posture) - len(rigid)
    touching: dict[tuple, float] = {}
    constant: dict[tuple, float] = {}
    if len(posture):
        d = pair_distances(bodies, posture, robot.frozen(1), None, np.inf, least=False)
        for i, (a, b) in enumerate(posture):
            name = tuple(sorted((bodies.links[a], bodies.links[b])))
            value = float(d.value[0, i])
            if value < 0.0 and bodies.obstacle[[a, b]].any():
                _cuts(source, bodies, a, b, value)
            if together[i]:  # never checked, whatever their distance
                constant[name] = min(value, constant.get(name, np.inf))
            elif moving[i] and value < margin:
                touching[name] = min(value, touching.get(name, np.inf))
    for name, value in touching.items():
        excluded[name] = f"within the margin at the initial posture ({value * 1e3:.1f} mm)"
    for name, value in constant.items():
        if name not in touching:
            excluded[name] = f"rigid together ({value * 1e3:.1f} mm apart, always)"
    keep = np.array([tuple(sorted((bodies.links[a], bodies.links[b]))) not in touching
                     for a, b in pairs], dtype=bool)
    pairs = pairs[keep]
    return CheckedPairs(bodies=bodies, pairs=pairs, margin=margin,
                        avoid=spec is not None and spec.avoid,
                        excluded=tuple((a, b, why) for (a, b), why in sorted(excluded.items())))


def _cuts(source: str, bodies, a: int, b: int, value: float):
    """Raise: an obstacle fixed to the vehicle intersects a part of the robot at its posture."""
    obstacle, part = (a, b) if bodies.obstacle[a] else (b, a)
    raise ScenarioError(f"{source}: obstacle: '{bodies.names[obstacle]}' intersects the robot's "
                        f"{bodies.links[part]} at the initial posture ({-value * 1e3:.1f} mm "
                        "deep); move it")
