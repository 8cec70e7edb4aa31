"""The scenario schema (:doc:`/reference/scenario`, :doc:`/guide/urdf`): what a scenario file may say, as
immutable descriptions.

Parsing a file gives a :class:`Scenario`, a validated description with no physics:
every field has its type, range and unit, unknown keys are errors, and a robot is
given either as particles (``[vehicle]``, ``[arm]``, ``[payload]``) or by a URDF
(``[robot]``), never both. Whether that robot can stand (its centre of mass over its
support) is asked of the model built from it (:func:`ballast.model.build_model`).

Units are those of the file: SI everywhere except angles, which a scenario gives
in degrees (``limits``, ``initial``, ``posture``, ``motion.yaw``). The numerical core
works in radians; the model layer converts.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    Strict,
    ValidationInfo,
    field_validator,
    model_validator,
)

__all__ = [
    "ArmSpec",
    "CollisionSpec",
    "FileChecks",
    "DerivedMotion",
    "HeightmapTerrain",
    "PlaneTerrain",
    "RampsTerrain",
    "EStopSpec",
    "ForceSpec",
    "JointSpec",
    "MotionSpec",
    "ObstacleSpec",
    "PathMotion",
    "PayloadSpec",
    "RobotPayloadSpec",
    "RobotSpec",
    "SCurveMotion",
    "Scenario",
    "scenario_json_schema",
    "SolverSpec",
    "StabilitySpec",
    "SupportSpec",
    "TaskSpec",
    "TerrainSpec",
    "TrajectoryMotion",
    "VehicleSpec",
]

# A finite real number; ints are accepted (TOML writes ``0`` for ``0.0``), strings are not.
Real = Annotated[float, Strict(), Field(allow_inf_nan=False)]
Positive = Annotated[float, Strict(), Field(gt=0.0, allow_inf_nan=False)]
NonNegative = Annotated[float, Strict(), Field(ge=0.0, allow_inf_nan=False)]
Flag = Annotated[bool, Strict()]  # true or false, not a string or a number
Vec2 = tuple[Real, Real]
Vec3 = tuple[Real, Real, Real]

_LENGTH_EPS = 1e-9  # [m] shorter vectors count as degenerate
_SAMPLES_PER_RAMP = 5  # a jerk ramp sampled more coarsely than this is not resolved


def _check_polygon(points, key: str) -> None:
    pts = np.asarray(points, dtype=float)
    if len(pts) < 3:
        raise ValueError(f"{key}: needs at least 3 wheel contacts [x, y], got {len(pts)}")
    if np.linalg.matrix_rank(pts - pts.mean(axis=0), tol=1e-9) < 2:
        raise ValueError(f"{key}: the wheel contacts are collinear; they must span an area")


def _check_driven(driven, count: int | None, key: str) -> None:
    """``driven``: at least one index, each once, into the ``count`` contacts (when known)."""
    if driven is None:
        return
    if len(driven) < 1:
        raise ValueError(f"{key}: give at least one contact index that transmits traction")
    dup = sorted({i for i in driven if list(driven).count(i) > 1})
    if dup:
        raise ValueError(f"{key}: each contact once, repeated: {', '.join(map(str, dup))}")
    if count is not None and any(not 0 <= i < count for i in driven):
        bad = [i for i in driven if not 0 <= i < count]
        raise ValueError(f"{key}: index {bad[0]} is out of range; the support has {count} "
                         f"contacts (0 to {count - 1})")


@dataclass(frozen=True)
class FileChecks:
    """What the schema checks that needs more than the file's own text, handed in by the
    caller of :func:`~ballast.scenario.parse_scenario` (:data:`ballast.validation.FILE_CHECKS`),
    so that this layer imports nothing of ballast's physics. Each raises ``ValueError``
    (or :class:`~ballast.exceptions.ScenarioError`) with the reason.

    Attributes
    ----------
    trajectory : callable
        ``(path, topic)``: a drive's recorded poses can be read (CSV or a bag's topic).
    task_trajectory : callable
        ``(path, topic)``: an endpoint task in O' can be read.
    world_trajectory : callable
        ``(path, topic)``: a world task can be read, at rest at both ends.
    force : callable
        ``(path)``: a force file can be read.
    waypoints : callable
        ``(waypoints (K, 2), corner_radius)``: the path through them can be built.
    urdf : callable
        ``(value, base_dir) -> Path``: a URDF path or ``package://`` URI resolves.
    announced : callable
        ``(path)``: an announced drive (``t, x, y, yaw``) can be read.
    heightmap : callable
        ``(path)``: a heightmap's grid can be read (a 2-D array of finite heights).
    srdf : callable
        ``(path)``: an SRDF can be read (XML whose ``disable_collisions`` name two links).
    """

    trajectory: Callable[[Path, str | None], Any]
    task_trajectory: Callable[[Path, str | None], Any]
    world_trajectory: Callable[[Path, str | None], Any]
    force: Callable[[Path], Any]
    waypoints: Callable[[Any, float], Any]
    urdf: Callable[[str, Any], Path]
    announced: Callable[[Path], Any]
    heightmap: Callable[[Path], Any]
    srdf: Callable[[Path], Any]


def _checks(info: ValidationInfo) -> FileChecks:
    checks = (info.context or {}).get("checks")
    if checks is None:
        raise ValueError("the file checks were not handed in: parse scenarios with "
                         "ballast.load_scenario or ballast.scenario_from_dict")
    return checks


def _checked_file(value: str, info: ValidationInfo, reader) -> str:
    """A data file named in a scenario: relative to the scenario's folder, read once by
    ``reader`` (which raises with the reason); its absolute path."""
    base = (info.context or {}).get("base_dir")
    path = Path(value)
    if not path.is_absolute() and base is not None:
        path = Path(base) / path
    reader(path)
    return str(path.resolve())


class _Section(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class VehicleSpec(_Section):
    """``[vehicle]``: the vehicle particle and its wheel contacts."""

    mass: Positive  # [kg] the vehicle's, as one particle
    com: Vec3  # [m] in O': the vehicle particle's position
    support: tuple[Vec2, ...]  # [m] wheel contacts in O', the support polygon's corners
    driven: tuple[Annotated[int, Strict()], ...] | None = None  # indices into support of the contacts
    # that transmit traction (a differential drive's wheels, not its casters); default all
    box: tuple[Vec3, Vec3] | None = None  # [m] opposite corners in O' (the vehicle's body for collisions)

    @model_validator(mode="after")
    def _support_is_a_polygon(self) -> VehicleSpec:
        _check_polygon(self.support, "support")
        if self.box is not None and not all(a < b for a, b in zip(*self.box, strict=True)):
            raise ValueError(f"box: the first corner must be below the second on every axis "
                             f"[m], got {list(self.box[0])} and {list(self.box[1])}")
        _check_driven(self.driven, len(self.support), "driven")
        if self.com[2] < 0.0:
            raise ValueError(f"com: height must be >= 0 m (on or above the ground), got {self.com[2]}")
        return self


class JointSpec(_Section):
    """``[[arm.joints]]``: one revolute joint and the link it carries."""

    name: Annotated[str, Field(pattern=r"^[A-Za-z_][A-Za-z0-9_\-]*$")]
    axis: Vec3  # in the parent frame at zero angles
    link: Vec3  # [m] this joint to the next one
    mass: Positive  # [kg]
    com: Vec3  # [m] link particle, in the link frame
    limits: Vec2  # [deg] lower, upper
    initial: Real = 0.0  # [deg] the angle at the start (and the frozen arm's)
    max_speed: Positive | None = None  # [deg/s] a joint_speed span above it
    max_accel: Positive | None = None  # [deg/s²] a joint_accel span above it
    max_effort: Positive | None = None  # [N m] a joint_effort span above it
    radius: Positive | None = None  # [m] a sphere round the link's particle, checked for collisions

    @model_validator(mode="after")
    def _geometry_and_limits(self) -> JointSpec:
        if math.hypot(*self.axis) < _LENGTH_EPS:
            raise ValueError("axis: must be a non-zero vector")
        if math.hypot(*self.link) < _LENGTH_EPS:
            raise ValueError("link: must be a non-zero vector (joint to next joint or endpoint) [m]")
        lo, hi = self.limits
        if not lo < hi:
            raise ValueError(f"limits: need lower < upper [deg], got [{lo}, {hi}]")
        if not lo <= self.initial <= hi:
            raise ValueError(f"initial: {self.initial} deg is outside limits [{lo}, {hi}] deg")
        return self


class ArmSpec(_Section):
    """``[arm]``: a serial chain of revolute joints mounted at ``base``."""

    base: Vec3  # [m] in O'
    joints: Annotated[tuple[JointSpec, ...], Field(min_length=1)]

    @model_validator(mode="after")
    def _unique_names(self) -> ArmSpec:
        names = [j.name for j in self.joints]
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise ValueError(f"joints: names must be unique, repeated: {', '.join(dup)}")
        return self


class PayloadSpec(_Section):
    """``[payload]``: a particle at the arm's endpoint (mass 0 means none)."""

    mass: NonNegative = 0.0  # [kg]
    radius: Positive | None = None  # [m] a sphere round it, checked for collisions


class _Limits(_Section):
    max_speed: Positive  # [m/s]
    max_accel: Positive  # [m/s²]
    max_jerk: Positive  # [m/s³]
    max_decel: Positive | None = None  # [m/s²], default max_accel
    yaw: Real | None = None  # [deg] fixed heading (holonomic base); default along the path
    yaw_end: Real | None = None  # [deg] with yaw: turn from yaw to yaw_end in step with the path
    fastest: Flag = False  # level 3: the fastest profile the compensated plan can stabilise

    @model_validator(mode="after")
    def _yaw_pair(self) -> _Limits:
        if self.yaw_end is not None and self.yaw is None:
            raise ValueError("yaw_end: needs yaw, the heading at the start [deg]")
        return self

    @property
    def decel(self) -> float:
        """Braking limit [m/s²]."""
        return self.max_accel if self.max_decel is None else self.max_decel


class SCurveMotion(_Limits):
    """``[motion] kind = "s-curve"``: point to point along a straight line."""

    kind: Literal["s-curve"]
    start: Vec2  # [m] world
    goal: Vec2  # [m] world

    @model_validator(mode="after")
    def _goal_differs(self) -> SCurveMotion:
        if math.dist(self.start, self.goal) < 1e-6:
            raise ValueError("goal: must differ from start (a point-to-point motion needs a distance)")
        return self


class PathMotion(_Limits):
    """``[motion] kind = "path"``: waypoints joined by straight lines and smooth corners."""

    kind: Literal["path"]
    waypoints: Annotated[tuple[Vec2, ...], Field(min_length=2)]  # [m] world
    corner_radius: Positive = 0.5  # [m] minimum radius of the blended corners
    max_lateral_accel: Positive | None = None  # [m/s²] v²κ limit, default max_accel

    @model_validator(mode="after")
    def _geometry(self, info: ValidationInfo) -> PathMotion:
        _checks(info).waypoints(self.waypoints, self.corner_radius)  # raises with the reason
        return self

    @property
    def lateral_limit(self) -> float:
        """[m/s²]"""
        return self.max_accel if self.max_lateral_accel is None else self.max_lateral_accel


class TrajectoryMotion(_Section):
    """``[motion] kind = "trajectory"``: a recorded ``t, x, y, yaw`` CSV file, or a bag's
    topic of poses (:doc:`/guide/bags`; default ``/odom``)."""

    kind: Literal["trajectory"]
    topic: Annotated[str, Field(min_length=1)] | None = None  # a bag's; before file
    file: Annotated[str, Field(min_length=1)]  # relative to the scenario file

    @field_validator("file")
    @classmethod
    def _readable(cls, value: str, info: ValidationInfo) -> str:
        topic = info.data.get("topic")
        return _checked_file(value, info, lambda path: _checks(info).trajectory(path, topic))




class StabilitySpec(_Section):
    """``[stability]``: valid region, prohibitive boundary and the potential step."""

    safety_room: Positive | None = None  # [m] the valid region is the support polygon shrunk by it
    disturbance_accel: Positive | None = None  # [m/s²] a tolerated push; the safety room is the
    # quasi-static ZMP shift it causes (give this or safety_room)
    prohibitive_margin: Positive = 0.1  # [m] the support polygon grown by it: a ZMP beyond cannot be
    # recovered, and is reported
    step: Positive = 0.005  # [m] ΔS, the potential field's step that moves the ZMP into the valid region
    goal: Vec2 | None = None  # [m] in O'; default: centroid of the stable region
    friction: Positive | None = None  # [1] ground friction coefficient μ
    min_wheel_load: NonNegative | None = None  # [N] every contact keeps at least this load

    @model_validator(mode="after")
    def _one_safety_source(self) -> StabilitySpec:
        if self.safety_room is not None and self.disturbance_accel is not None:
            raise ValueError("give either safety_room [m] or disturbance_accel [m/s²], not both")
        return self


class SolverSpec(_Section):
    """``[solver]``: sampling and the nonlinear loop."""

    dt: Positive = 0.001  # [s] the plan's sample time (plan.csv's rows)
    rest: NonNegative = 1.0  # [s] padded before and after the motion
    tolerance: Positive = 1e-4  # [m] on |ZMP − corrected ZMP|
    max_iterations: Annotated[int, Strict(), Field(ge=1, le=10_000)] = 50  # of the nonlinear loop;
    # a plan that has not reached tolerance by then has a not_converged span



Name = Annotated[str, Field(min_length=1)]


_RATE_TABLES = {"velocity": "[deg/s] or [m/s]", "accel": "[deg/s²] or [m/s²]",
                "effort": "[N m] or [N]"}


class RobotPayloadSpec(_Section):
    """``[robot.payload]``: a point mass fixed to a link."""

    link: Name
    mass: NonNegative  # [kg]
    offset: Vec3 = (0.0, 0.0, 0.0)  # [m] in that link's frame
    radius: Positive | None = None  # [m] a sphere round it, checked for collisions


class SupportSpec(_Section):
    """``[robot.support]``: explicit wheel contacts (default: from the collision geometry)
    and which of them are driven (default: all)."""

    contacts: tuple[Vec2, ...] | None = None  # [m] in O'
    driven: tuple[Annotated[int, Strict()], ...] | None = None  # indices into the support

    @model_validator(mode="after")
    def _a_polygon(self) -> SupportSpec:
        if self.contacts is not None:
            _check_polygon(self.contacts, "contacts")
        _check_driven(self.driven, None if self.contacts is None else len(self.contacts),
                      "driven")
        return self


class RobotSpec(_Section):
    """``[robot]``: a robot from its URDF (:doc:`/guide/urdf`)."""

    urdf: Name  # a package:// URI (kept: a summary's spec re-resolves it where it is read),
    # or a path relative to the scenario file (made absolute)
    base_link: Name | None = None  # the link whose frame is O'; default: the root link
    ballast_joints: Annotated[tuple[Name, ...], Field(min_length=1)]
    passive_joints: tuple[Name, ...] = ()  # the vehicle's joints (wheels, casters,
    # suspension) besides those found to move a ground contact: no limit checked on them
    endpoint: Name | None = None  # the link whose origin is ee_*
    posture: dict[str, Real] = {}  # [deg] revolute and continuous, [m] prismatic
    limits: dict[str, Vec2 | dict[str, Positive]] = {}  # same units, tighter than the URDF's;
    # tables velocity [deg/s or m/s], accel [deg/s² or m/s²], effort [N m or N] (effort: a
    # ballast joint or one held at its posture)
    payload: RobotPayloadSpec | None = None
    support: SupportSpec | None = None

    @field_validator("urdf")
    @classmethod
    def _resolvable(cls, value: str, info: ValidationInfo) -> str:
        path = str(_checks(info).urdf(value, (info.context or {}).get("base_dir")))
        return value if value.startswith("package://") else path

    @model_validator(mode="after")
    def _joints_once(self) -> RobotSpec:
        names = list(self.ballast_joints)
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise ValueError(f"ballast_joints: each joint once, repeated: {', '.join(dup)}")
        passive = list(self.passive_joints)
        dup = sorted({n for n in passive if passive.count(n) > 1})
        if dup:
            raise ValueError(f"passive_joints: each joint once, repeated: {', '.join(dup)}")
        both = [n for n in passive if n in names]
        if both:
            raise ValueError(f"passive_joints: '{both[0]}' is a ballast joint; a ballast joint "
                             "moves the arm and cannot be passive")
        for name, value in self.limits.items():
            if name in _RATE_TABLES:
                if not isinstance(value, dict):
                    raise ValueError(f"limits.{name}: a table of joint = limit "
                                     f"({_RATE_TABLES[name]})")
                if name == "effort":  # a held joint's too: checked against the URDF's joints
                    continue
                unknown = sorted(set(value) - set(names))
                if unknown:
                    raise ValueError(f"limits.{name}.{unknown[0]}: not a ballast joint "
                                     f"({', '.join(names)})")
                continue
            if isinstance(value, dict):
                raise ValueError(f"limits.{name}: a position limit is [lower, upper]; tables "
                                 f"are {', '.join(_RATE_TABLES)}")
            lo, hi = value
            if not lo < hi:
                raise ValueError(f"limits.{name}: need lower < upper, got [{lo}, {hi}]")
        return self

    @property
    def position_limits(self) -> dict[str, tuple[float, float]]:
        """``[robot.limits]``'s position limits (scenario units)."""
        return {k: v for k, v in self.limits.items() if k not in _RATE_TABLES}

    def rate_limits(self, kind: str) -> dict[str, float]:
        """``[robot.limits.<kind>]``, kind ``velocity``, ``accel`` or ``effort`` (scenario
        units)."""
        return dict(self.limits.get(kind, {}))


class TaskSpec(_Section):
    """``[task]``: the endpoint's task (:doc:`/guide/task`, :doc:`/guide/level3`).

    In O' (``frame = "vehicle"``, level 2) the endpoint keeps to it while the arm
    balances the given drive; in the world (``frame = "world"``, level 3) the vehicle's
    motion is derived too (``[motion] kind = "derived"``).
    """

    kind: Literal["hold", "trajectory", "path"]
    frame: Literal["vehicle", "world"] = "vehicle"
    topic: Annotated[str, Field(min_length=1)] | None = None  # a bag's PoseStamped; before file
    file: Annotated[str, Field(min_length=1)] | None = None  # t, x, y, z [s, m, m, m], or a bag
    waypoints: tuple[Vec3, ...] | None = None  # [m] in O-XYZ, kind = "path"
    corner_radius: Positive = 0.5  # [m] of the path's blended corners
    max_speed: Positive | None = None  # [m/s] the endpoint's own limits along its path
    max_accel: Positive | None = None  # [m/s²]
    max_jerk: Positive | None = None  # [m/s³]
    max_lateral_accel: Positive | None = None  # [m/s²], default max_accel
    orientation: Flag = False  # also hold the endpoint frame's orientation
    tolerance: Positive = 0.001  # [m] allowed |endpoint − task|

    @field_validator("file")
    @classmethod
    def _readable(cls, value: str | None, info: ValidationInfo) -> str | None:
        if value is None:
            return None
        topic = info.data.get("topic")
        checks = _checks(info)
        if info.data.get("frame") == "world":  # level 3: at rest at both ends too
            return _checked_file(value, info, lambda path: checks.world_trajectory(path, topic))
        return _checked_file(value, info, lambda path: checks.task_trajectory(path, topic))

    @model_validator(mode="after")
    def _file_for_a_trajectory(self, info: ValidationInfo) -> TaskSpec:
        where = "O-XYZ" if self.frame == "world" else "O'"
        if self.kind == "trajectory" and self.file is None:
            raise ValueError(f'file: kind = "trajectory" needs file = "task.csv" (columns t, x, '
                             f"y, z [s, m, m, m] in {where})")
        if self.topic is not None and self.file is None:
            raise ValueError('topic: only a task read from a bag (file = "task.mcap") has a topic')
        if self.kind != "trajectory" and self.file is not None:
            raise ValueError(f'file: only kind = "trajectory" reads a file; "{self.kind}" does '
                             "not")
        if self.kind == "hold" and self.frame == "world":
            raise ValueError('kind: "hold" keeps the endpoint in O\'; a world task is a '
                             '"trajectory" or a "path"')
        if self.kind == "path":
            if self.frame != "world":
                raise ValueError('frame: kind = "path" is a world task: frame = "world"')
            if self.waypoints is None or len(self.waypoints) < 2:
                got = 0 if self.waypoints is None else len(self.waypoints)
                raise ValueError(f"waypoints: a path needs at least two waypoints [x, y, z] "
                                 f"[m], got {got}")
            for key in ("max_speed", "max_accel", "max_jerk"):
                if getattr(self, key) is None:
                    raise ValueError(f"{key}: a path task derives the endpoint's timing from "
                                     "its own max_speed [m/s], max_accel [m/s²] and max_jerk "
                                     "[m/s³]")
            try:
                _checks(info).waypoints([w[:2] for w in self.waypoints], self.corner_radius)
            except ValueError as exc:
                raise ValueError(f"{exc} (in the x-y plane)") from None
        elif self.waypoints is not None:
            raise ValueError('waypoints: only kind = "path" has waypoints')
        return self

    @property
    def dimensions(self) -> int:
        """How many joint motions the task takes: 3 for a position, 6 with orientation."""
        return 6 if self.orientation else 3

    @property
    def in_world(self) -> bool:
        """Level 3: the task is given in O-XYZ and the vehicle's motion is derived."""
        return self.frame == "world"

    @property
    def lateral_limit(self) -> float:
        """[m/s²] on a path task's corners."""
        return self.max_accel if self.max_lateral_accel is None else self.max_lateral_accel


class EStopSpec(_Section):
    """``[estop]`` (:doc:`/guide/estop`): an unplanned emergency stop, for ``ballast estop``."""

    decel: Positive = 3.0  # [m/s²] the brake's deceleration
    jerk: Positive = 30.0  # [m/s³] how fast the brake builds up
    latency: NonNegative = 0.05  # [s] from the trigger until the arm's controller knows
    triggers: Annotated[int, Strict(), Field(ge=1, le=100_000)] = 60  # trigger times, spread over
    # the drive's moving part


class OnlineSpec(_Section):
    """``[online]`` (:doc:`/guide/online`): the drive known only a horizon ahead, for ``ballast online``."""

    horizon: Positive = 1.6  # [s] H: how far ahead the drive is known
    rate: Positive = 100.0  # [Hz] one cycle every 1/rate s
    announced: Annotated[str, Field(min_length=1)] | None = None  # t, x, y, yaw on plan.csv's t
    reveal: Positive | None = None  # [s] from then on the executed drive is announced

    @field_validator("announced")
    @classmethod
    def _readable(cls, value: str | None, info: ValidationInfo) -> str | None:
        if value is None:
            return None
        return _checked_file(value, info, _checks(info).announced)

    @model_validator(mode="after")
    def _reveal_with_announced(self) -> OnlineSpec:
        if (self.announced is None) != (self.reveal is None):
            given, missing = ("announced", "reveal") if self.reveal is None else \
                ("reveal", "announced")
            raise ValueError(f"{missing}: online.{given} needs online.{missing} too (the drive "
                             "as first announced, and the time [s] from which the executed "
                             "one is announced)")
        return self


class DerivedMotion(_Section):
    """``[motion] kind = "derived"`` (:doc:`/guide/level3`): the vehicle's limits; its motion comes
    from the world task."""

    kind: Literal["derived"]
    max_speed: Positive  # [m/s]
    max_accel: Positive  # [m/s²]
    max_jerk: Positive  # [m/s³]
    max_decel: Positive | None = None  # [m/s²], default max_accel
    max_lateral_accel: Positive | None = None  # [m/s²], default max_accel
    max_yaw_rate: Positive | None = None  # [deg/s]
    holonomic: Flag = False  # False: a differential drive moves along its heading

    @property
    def decel(self) -> float:
        """Braking limit [m/s²]."""
        return self.max_accel if self.max_decel is None else self.max_decel

    @property
    def lateral_limit(self) -> float:
        """[m/s²]"""
        return self.max_accel if self.max_lateral_accel is None else self.max_lateral_accel


class ForceSpec(_Section):
    """``[force]`` (:doc:`/guide/forces`): what the environment exerts on the robot at its endpoint."""

    frame: Literal["world", "vehicle", "endpoint"] = "world"
    value: Vec3 | None = None  # [N]
    moment: Vec3 | None = None  # [N m]
    file: Annotated[str, Field(min_length=1)] | None = None  # t, fx, fy, fz[, tx, ty, tz]

    @field_validator("file")
    @classmethod
    def _readable(cls, value: str | None, info: ValidationInfo) -> str | None:
        if value is None:
            return None
        return _checked_file(value, info, _checks(info).force)

    @model_validator(mode="after")
    def _one_source(self) -> ForceSpec:
        if (self.value is None) == (self.file is None):
            raise ValueError("value: give either value = [fx, fy, fz] [N] or file = "
                             '"force.csv" (t, fx, fy, fz[, tx, ty, tz]), one of them')
        if self.file is not None and self.moment is not None:
            raise ValueError("moment: with a file, the moment comes from its tx, ty, tz columns")
        return self


_MAX_GRADE = 100.0  # [%] 45°: steeper is a wall, not a ramp
_MAX_SLOPE = 45.0  # [deg]


class PlaneTerrain(_Section):
    """``[terrain] kind = "plane"`` (:doc:`/guide/terrain`): the whole ground tilted, level at the world's
    origin."""

    kind: Literal["plane"]
    slope: Annotated[float, Strict(), Field(ge=0.0, lt=_MAX_SLOPE, allow_inf_nan=False)]  # [deg]
    downhill: Real = 0.0  # [deg] heading of the steepest descent in O-XY


class RampsTerrain(_Section):
    """``[terrain] kind = "ramps"``: ``[s0, s1, grade]`` segments [m, m, %] along the path's
    first leg (from its start toward its first waypoint or goal), level elsewhere; each change
    of grade blended over ``blend`` [m] centred on it."""

    kind: Literal["ramps"]
    ramps: Annotated[list[tuple[Real, Real, Real]], Field(min_length=1)]
    blend: NonNegative = 0.4  # [m]

    @model_validator(mode="after")
    def _segments(self) -> RampsTerrain:
        last = -math.inf
        for i, (s0, s1, grade) in enumerate(self.ramps):
            if not s1 > s0:
                raise ValueError(f"ramps: segment {i} [{s0:g}, {s1:g}]: s1 must be beyond s0 [m]")
            if s0 < last:
                raise ValueError(f"ramps: segment {i} starts at {s0:g} m, inside the one before "
                                 f"(ends at {last:g} m); give them in order, without overlap")
            if abs(grade) >= _MAX_GRADE:
                raise ValueError(f"ramps: segment {i}: a grade of {grade:g} % is steeper than "
                                 f"45°; grades are in % (|grade| < {_MAX_GRADE:g})")
            last = s1
        breaks = sorted({b for s0, s1, _ in self.ramps for b in (s0, s1)})
        shortest = min(np.diff(breaks)) if len(breaks) > 1 else math.inf
        if self.blend > shortest:
            raise ValueError(f"blend: {self.blend:g} m is longer than the shortest segment "
                             f"between changes of grade ({shortest:g} m); it must be <= it")
        return self


class HeightmapTerrain(_Section):
    """``[terrain] kind = "heightmap"``: a grid of heights [m] in a ``.npy`` file, rows along
    y, element ``[0, 0]`` at ``origin``, ``resolution`` [m] apart."""

    kind: Literal["heightmap"]
    file: Annotated[str, Field(min_length=1)]
    resolution: Positive  # [m]
    origin: Vec2 = (0.0, 0.0)  # [m]

    @field_validator("file")
    @classmethod
    def _readable(cls, value: str, info: ValidationInfo) -> str:
        return _checked_file(value, info, _checks(info).heightmap)


TerrainSpec = Annotated[PlaneTerrain | RampsTerrain | HeightmapTerrain,
                        Field(discriminator="kind")]


class CollisionSpec(_Section):
    """``[collision]`` (:doc:`/guide/collisions`): how close the robot's bodies may come to each other and to
    the obstacles, and the pairs that are not checked."""

    margin: NonNegative = 0.02  # [m] the least distance between bodies that may not touch
    srdf: Annotated[str, Field(min_length=1)] | None = None  # a path or package:// URI: its
    # disabled pairs are not checked
    ignore: tuple[tuple[Name, Name], ...] = ()  # link pairs not checked
    avoid: Flag = True  # False: only report (the compensation does not keep the margin)

    @field_validator("srdf")
    @classmethod
    def _readable(cls, value: str | None, info: ValidationInfo) -> str | None:
        if value is None:
            return None
        if value.startswith("package://"):  # as a URDF's: kept, re-resolved where read
            _checks(info).srdf(_checks(info).urdf(value, None))
            return value
        return _checked_file(value, info, _checks(info).srdf)


_SHAPE_SIZES = {"box": 3, "sphere": 1, "cylinder": 2}


class ObstacleSpec(_Section):
    """``[[obstacle]]`` (:doc:`/guide/collisions`): a box, sphere or cylinder fixed in the world (O-XYZ) or on
    the vehicle (O')."""

    shape: Literal["box", "sphere", "cylinder"]
    size: tuple[Positive, ...]  # [m] box sides; sphere [r]; cylinder [r, length]
    pose: tuple[Real, Real, Real, Real, Real, Real] = (0.0,) * 6  # [m, deg] x y z roll pitch yaw
    frame: Literal["world", "vehicle"] = "world"
    name: Name | None = None  # default obstacle_<index>

    @model_validator(mode="after")
    def _sized(self) -> ObstacleSpec:
        want = _SHAPE_SIZES[self.shape]
        if len(self.size) != want:
            what = {"box": "[x, y, z] sides", "sphere": "[radius]",
                    "cylinder": "[radius, length]"}[self.shape]
            raise ValueError(f"size: a {self.shape} takes {what} [m], got {len(self.size)} "
                             "values")
        return self


MotionSpec = Annotated[SCurveMotion | PathMotion | TrajectoryMotion | DerivedMotion,
                      Field(discriminator="kind")]


class Scenario(_Section):
    """A validated, immutable scenario (:doc:`/reference/scenario`)."""

    name: Annotated[str, Field(min_length=1)]
    vehicle: VehicleSpec | None = None
    arm: ArmSpec | None = None
    payload: PayloadSpec | None = None
    robot: RobotSpec | None = None
    task: TaskSpec | None = None
    force: ForceSpec | None = None
    estop: EStopSpec | None = None
    online: OnlineSpec | None = None
    terrain: TerrainSpec | None = None  # ramps, slopes, uneven ground; None: level ground
    collision: CollisionSpec | None = None  # None: a URDF robot checked at margin 0, not avoided
    obstacle: tuple[ObstacleSpec, ...] = ()  # [[obstacle]]: boxes, spheres, cylinders
    motion: MotionSpec
    stability: StabilitySpec = StabilitySpec()
    solver: SolverSpec = SolverSpec()

    @model_validator(mode="before")
    @classmethod
    def _one_robot_form(cls, data):
        if not isinstance(data, dict):
            return data
        particles = [k for k in ("vehicle", "arm", "payload") if k in data]
        if "robot" in data and particles:
            raise ValueError(f"robot: give the robot either as [robot] (a URDF) or as "
                             f"[vehicle]/[arm]/[payload] (particles), not both (found "
                             f"[{'], ['.join(particles)}] too)")
        if "robot" not in data:
            for key in ("vehicle", "arm"):
                if key not in data:
                    raise ValueError(f"{key}: required field is missing (or describe the "
                                     "robot by a URDF in [robot])")
            if "payload" not in data:
                data = {**data, "payload": {}}
        return data

    @property
    def is_urdf(self) -> bool:
        """Whether the robot is given by a URDF (``[robot]``) rather than as particles."""
        return self.robot is not None

    @property
    def level(self) -> int:
        """The paper's level: 1 (the arm free), 2 (a task in O'), 3 (a world task)."""
        if self.task is None:
            return 1
        return 3 if self.task.in_world else 2

    @model_validator(mode="after")
    def _world_task_derives_the_motion(self) -> Scenario:
        derived = isinstance(self.motion, DerivedMotion)
        world = self.task is not None and self.task.in_world
        if world and not derived:
            raise ValueError(f'motion.kind: a world task ([task] frame = "world") derives the '
                             f'vehicle\'s motion: kind must be "derived" with the vehicle\'s '
                             f'limits, not "{self.motion.kind}"')
        if derived and not world:
            raise ValueError('motion.kind: "derived" needs a world task to derive the motion '
                             'from ([task] frame = "world")')
        return self

    @model_validator(mode="after")
    def _sampling_resolves_the_motion(self) -> Scenario:
        m, dt = self.motion, self.solver.dt
        if isinstance(m, _Limits | DerivedMotion):
            ramp = min(m.max_accel, m.decel) / m.max_jerk  # [s] shortest jerk ramp
            if ramp < _SAMPLES_PER_RAMP * dt:
                raise ValueError(
                    f"solver.dt: {dt} s is too coarse for the motion: its shortest jerk ramp "
                    f"(max_accel / max_jerk) lasts {ramp:.4g} s; dt must be <= "
                    f"{ramp / _SAMPLES_PER_RAMP:.4g} s ({_SAMPLES_PER_RAMP} samples per ramp)")
        return self


def scenario_json_schema() -> dict[str, Any]:
    """The scenario file's JSON Schema (draft 2020-12): every section and key with its type,
    range and default, unknown keys refused, from :class:`Scenario` itself (so it cannot
    drift). What needs more than the file's text (a URDF's joints, a data file's columns) is
    checked when the scenario is read, not by the schema."""
    schema = Scenario.model_json_schema()
    return {"$schema": "https://json-schema.org/draft/2020-12/schema",
            "title": "ballast scenario", **{k: v for k, v in schema.items() if k != "title"}}
