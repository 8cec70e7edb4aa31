"""Physical limits (:doc:`/guide/level3`, :doc:`/guide/limits`), one class per limit, each finding where
a plan breaks
it as spans.

A robot's joint limits and its contacts' friction are checked on the plan's measures
(:mod:`ballast.stability.measures`): :class:`Slip`, :class:`JointSpeed`,
:class:`JointAccel`, :class:`JointEffort` and :class:`HeldEffort`; :func:`joint_limits`
lists those that apply, once per robot. A derived drive (level 3) is checked against
the vehicle's limits: :class:`VehicleLimit`, listed by :func:`vehicle_limits`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from ..frames import rotate_to_vehicle
from ..model import RobotModel
from ..motion import PathFrame, VehicleMotion
from ..spans import Span, mask_spans

__all__ = ["HeldEffort", "JointAccel", "JointEffort", "JointSpeed", "Limit", "Slip",
           "VehicleLimit", "joint_limits", "limit_spans", "vehicle_limits"]

_VEHICLE_TOLERANCE = 1e-6  # relative tolerance of the vehicle's limits in its spans


class Limit(Protocol):
    """A limit on a plan's measures: its spans over the samples ``t`` (N,) [s]."""

    reason: str

    def spans(self, t: np.ndarray, measures) -> list[Span]: ...


@dataclass(frozen=True)
class Slip:
    """The driven contacts need no more friction than ``mu`` (:doc:`/guide/limits`)."""

    mu: float
    reason: str = "slip"

    def spans(self, t: np.ndarray, measures) -> list[Span]:
        need = measures.required_friction  # (N,)
        return mask_spans(self.reason, need > self.mu, t, lambda a, b: (
            f"the motion needs friction {need[a:b + 1].max():.3g} > μ = {self.mu:g}: the "
            "driven wheels slip"))


@dataclass(frozen=True)
class _JointBound:
    """|a joint's value| within its limit; ``column`` is the joint's index in the measure."""

    name: str
    column: int
    limit: float  # [rad/s, rad/s², N m] or [m/s, m/s², N] for a prismatic joint
    unit: str
    reason = ""
    measure = ""  # the measures' attribute, (N, n) array

    def spans(self, t: np.ndarray, measures) -> list[Span]:
        size = np.abs(getattr(measures, self.measure)[:, self.column])
        return mask_spans(self.reason, size > self.limit, t, lambda a, b: (
            f"{self.name}: {size[a:b + 1].max():.4g} {self.unit} > its limit "
            f"{self.limit:.4g} {self.unit}"))


class JointSpeed(_JointBound):
    """A ballast joint's speed within its limit."""

    reason, measure = "joint_speed", "qd"


class JointAccel(_JointBound):
    """A ballast joint's acceleration within its limit."""

    reason, measure = "joint_accel", "qdd"


class JointEffort(_JointBound):
    """A ballast joint's effort (inverse dynamics) within its limit."""

    reason, measure = "joint_effort", "effort"


class HeldEffort(_JointBound):
    """A joint held at its posture: its effort within its limit (its name says held)."""

    reason, measure = "joint_effort", "held_effort"


def joint_limits(robot: RobotModel, friction: float | None) -> tuple[Limit, ...]:
    """The limits of :doc:`/guide/limits` that apply to ``robot``: slip where a friction coefficient
    is given, and every finite joint limit, in the order their spans are reported."""
    found: list[Limit] = [] if friction is None else [Slip(friction)]
    units = {JointSpeed: ("rad/s", "m/s"), JointAccel: ("rad/s²", "m/s²"),
             JointEffort: ("N m", "N")}
    for kind, limits in ((JointSpeed, robot.speed_limit), (JointAccel, robot.accel_limit),
                         (JointEffort, robot.effort_limit)):
        for j, name in enumerate(robot.joint_names):
            if np.isfinite(limits[j]):
                unit = units[kind][1 if robot.prismatic[j] else 0]
                found.append(kind(name, j, float(limits[j]), unit))
    for h, joint in enumerate(robot.held):
        if np.isfinite(joint.effort_limit):
            found.append(HeldEffort(f"{joint.name} (held)", h, float(joint.effort_limit),
                                    "N" if joint.prismatic else "N m"))
    return tuple(found)


def limit_spans(t: np.ndarray, limits: tuple[Limit, ...], measures) -> list[Span]:
    """Every span of ``limits`` on a plan's measures, limit by limit."""
    return [span for limit in limits for span in limit.spans(t, measures)]


@dataclass(frozen=True)
class VehicleLimit:
    """A bound on a derived drive (level 3, :doc:`/guide/level3`): ``measure(motion, frame)`` (N,) at most
    ``bound`` (with a relative tolerance of 1e-6), ``frame`` the motion along its own path
    (:func:`~ballast.motion.path_frame`)."""

    name: str
    bound: float
    unit: str
    measure: Callable[[VehicleMotion, PathFrame], np.ndarray]
    reason: str = "vehicle_limit"

    def spans(self, motion: VehicleMotion, frame: PathFrame,
              whose: str = "the derived drive") -> list[Span]:
        """Where ``motion`` (``whose``, for the sentence) breaks the bound."""
        value = self.measure(motion, frame)
        return mask_spans(self.reason, value > self.bound * (1.0 + _VEHICLE_TOLERANCE),
                          motion.t, lambda a, b: (
                              f"{whose}'s {self.name} exceeds {self.bound:g} "
                              f"{self.unit} (up to {value[a:b + 1].max():.3g})"))


def _speed(m: VehicleMotion, frame: PathFrame) -> np.ndarray:
    return np.abs(frame.speed)


def _acceleration(m: VehicleMotion, frame: PathFrame) -> np.ndarray:
    return frame.accel * frame.direction  # speeding up, forward or backing up


def _braking(m: VehicleMotion, frame: PathFrame) -> np.ndarray:
    return -frame.accel * frame.direction


def _jerk(m: VehicleMotion, frame: PathFrame) -> np.ndarray:
    return np.abs(frame.jerk)


def _lateral(m: VehicleMotion, frame: PathFrame) -> np.ndarray:
    return np.abs(frame.lateral)


def _yaw_rate(m: VehicleMotion, frame: PathFrame) -> np.ndarray:
    return np.degrees(np.abs(m.yaw_rate))


def _sideways(m: VehicleMotion, frame: PathFrame) -> np.ndarray:
    return np.abs(rotate_to_vehicle(m.velocity, m.yaw)[:, 1])


def vehicle_limits(limits) -> tuple[VehicleLimit, ...]:
    """The bounds of a derived drive's ``[motion]`` (:class:`~ballast.scenario.DerivedMotion`):
    speed, acceleration, braking and jerk along the vehicle's own path, lateral acceleration
    across it (:func:`~ballast.motion.path_frame`), yaw rate where given, and for a
    differential drive a velocity across its heading."""
    found = [VehicleLimit("speed", limits.max_speed, "m/s", _speed),
             VehicleLimit("acceleration", limits.max_accel, "m/s²", _acceleration),
             VehicleLimit("braking", limits.decel, "m/s²", _braking),
             VehicleLimit("jerk", limits.max_jerk, "m/s³", _jerk),
             VehicleLimit("lateral acceleration", limits.lateral_limit, "m/s²", _lateral)]
    if limits.max_yaw_rate is not None:
        found.append(VehicleLimit("yaw rate", limits.max_yaw_rate, "deg/s", _yaw_rate))
    if not limits.holonomic:
        found.append(VehicleLimit("sideways speed (a differential drive)", 1e-3, "m/s",
                                  _sideways))
    return tuple(found)
