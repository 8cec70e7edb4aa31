"""Scenario files (SPEC §6): a TOML file becomes a validated, immutable :class:`Scenario`.

This is the boundary of the library: everything past it trusts its input.
Every error is a :class:`~ballast.exceptions.ScenarioError` whose message is a
single line naming the source, the field and what is allowed. Unknown keys are
errors, so a misspelt key is never ignored.

Units are those of the file: SI everywhere except angles, which a scenario gives
in degrees (``limits``, ``initial``, ``motion.yaw``). The numerical core works in
radians; :mod:`ballast.robot` converts.

Sections ``[vehicle]``, ``[arm]`` and ``[motion]`` are required. ``[payload]``
(default: no payload), ``[stability]`` (default: the paper's values) and
``[solver]`` (default: the SPEC §6 values) may be left out.
"""

from __future__ import annotations

import math
import re
import tomllib
from importlib import resources
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    Strict,
    ValidationError,
    ValidationInfo,
    field_validator,
    model_validator,
)

from .exceptions import ScenarioError

__all__ = [
    "Scenario",
    "builtin_scenarios",
    "load_scenario",
    "scenario_from_dict",
]

# A finite real number; ints are accepted (TOML writes ``0`` for ``0.0``), strings are not.
Real = Annotated[float, Strict(), Field(allow_inf_nan=False)]
Positive = Annotated[float, Strict(), Field(gt=0.0, allow_inf_nan=False)]
NonNegative = Annotated[float, Strict(), Field(ge=0.0, allow_inf_nan=False)]
Vec2 = tuple[Real, Real]
Vec3 = tuple[Real, Real, Real]

_LENGTH_EPS = 1e-9  # [m] shorter vectors count as degenerate
_SAMPLES_PER_RAMP = 5  # a jerk ramp sampled more coarsely than this is not resolved


class _Section(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class VehicleSpec(_Section):
    """``[vehicle]``: the vehicle particle and its wheel contacts."""

    mass: Positive  # [kg]
    com: Vec3  # [m] in O'
    support: tuple[Vec2, ...]  # [m] wheel contacts in O'

    @model_validator(mode="after")
    def _support_is_a_polygon(self) -> VehicleSpec:
        pts = np.asarray(self.support, dtype=float)
        if len(pts) < 3:
            raise ValueError(f"support: needs at least 3 wheel contacts [x, y], got {len(pts)}")
        centred = pts - pts.mean(axis=0)
        # Twice the largest triangle area is a scale-aware collinearity test.
        if np.linalg.matrix_rank(centred, tol=1e-9) < 2:
            raise ValueError("support: the wheel contacts are collinear; they must span an area")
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
    limits: Vec2  # [deg]
    initial: Real = 0.0  # [deg]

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


class _Limits(_Section):
    max_speed: Positive  # [m/s]
    max_accel: Positive  # [m/s²]
    max_jerk: Positive  # [m/s³]
    max_decel: Positive | None = None  # [m/s²], default max_accel
    yaw: Real | None = None  # [deg] fixed heading (holonomic base); default along the path
    yaw_end: Real | None = None  # [deg] with yaw: turn from yaw to yaw_end in step with the path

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
    def _geometry(self) -> PathMotion:
        from .path import waypoint_path

        waypoint_path(self.waypoints, self.corner_radius)  # raises with the reason
        return self

    @property
    def lateral_limit(self) -> float:
        """[m/s²]"""
        return self.max_accel if self.max_lateral_accel is None else self.max_lateral_accel


class TrajectoryMotion(_Section):
    """``[motion] kind = "trajectory"``: a recorded ``t, x, y, yaw`` CSV file."""

    kind: Literal["trajectory"]
    file: Annotated[str, Field(min_length=1)]  # relative to the scenario file

    @field_validator("file")
    @classmethod
    def _readable(cls, value: str, info: ValidationInfo) -> str:
        from .trajectory import read_trajectory

        base = (info.context or {}).get("base_dir")
        path = Path(value)
        if not path.is_absolute() and base is not None:
            path = Path(base) / path
        read_trajectory(path)  # raises with the reason
        return str(path.resolve())


MotionSpec = Annotated[SCurveMotion | PathMotion | TrajectoryMotion, Field(discriminator="kind")]


class StabilitySpec(_Section):
    """``[stability]``: valid region, prohibitive boundary and the potential step."""

    safety_room: Positive | None = None  # [m]
    disturbance_accel: Positive | None = None  # [m/s²]
    prohibitive_margin: Positive = 0.1  # [m]
    step: Positive = 0.005  # ΔS [m]
    goal: Vec2 | None = None  # [m] in O'; default: centroid of the stable region

    @model_validator(mode="after")
    def _one_safety_source(self) -> StabilitySpec:
        if self.safety_room is not None and self.disturbance_accel is not None:
            raise ValueError("give either safety_room [m] or disturbance_accel [m/s²], not both")
        return self


class SolverSpec(_Section):
    """``[solver]``: sampling and the nonlinear loop."""

    dt: Positive = 0.001  # [s]
    rest: NonNegative = 1.0  # [s] padded before and after the motion
    tolerance: Positive = 1e-4  # [m] on |ZMP − corrected ZMP|
    max_iterations: Annotated[int, Strict(), Field(ge=1, le=10_000)] = 50


class Scenario(_Section):
    """A validated, immutable scenario (SPEC §6)."""

    name: Annotated[str, Field(min_length=1)]
    vehicle: VehicleSpec
    arm: ArmSpec
    payload: PayloadSpec = PayloadSpec()
    motion: MotionSpec
    stability: StabilitySpec = StabilitySpec()
    solver: SolverSpec = SolverSpec()

    @model_validator(mode="after")
    def _sampling_resolves_the_motion(self) -> Scenario:
        m, dt = self.motion, self.solver.dt
        if isinstance(m, _Limits):
            ramp = min(m.max_accel, m.decel) / m.max_jerk  # [s] shortest jerk ramp
            if ramp < _SAMPLES_PER_RAMP * dt:
                raise ValueError(
                    f"solver.dt: {dt} s is too coarse for the motion: its shortest jerk ramp "
                    f"(max_accel / max_jerk) lasts {ramp:.4g} s; dt must be <= "
                    f"{ramp / _SAMPLES_PER_RAMP:.4g} s ({_SAMPLES_PER_RAMP} samples per ramp)")
        return self

    @model_validator(mode="after")
    def _physically_possible(self) -> Scenario:
        # Imported here: robot and regions are the numerical core, built on a valid scenario.
        from .regions import ConvexRegion
        from .robot import Robot

        robot = Robot.from_scenario(self)
        stable = ConvexRegion.from_points(self.vehicle.support)
        com = robot.com(robot.q0[None, :])[0]
        if stable.signed_distance(com[None, :2])[0] <= 0.0:
            raise ValueError(
                f"vehicle: the robot's centre of mass at rest ({com[0]:.3f}, {com[1]:.3f}) m "
                "is not inside the support polygon"
            )
        room = robot.safety_room(self.stability.safety_room, self.stability.disturbance_accel)
        if room >= stable.inradius:
            raise ValueError(
                f"stability: safety room {room:.4f} m leaves no valid region "
                f"(must be < {stable.inradius:.4f} m, the support polygon's inradius)"
            )
        valid = stable.offset(-room)
        if self.stability.step >= valid.inradius:
            raise ValueError(
                f"stability.step: ΔS = {self.stability.step} m would jump over the valid "
                f"stable region; it must be < {valid.inradius:.4f} m (its inradius)")
        if valid.signed_distance(com[None, :2])[0] < 0.0:
            raise ValueError(
                f"arm: the ZMP at rest ({com[0]:.3f}, {com[1]:.3f}) m is outside the valid "
                "stable region; choose an initial posture closer to the support's centre"
            )
        if self.stability.goal is not None:
            if valid.signed_distance(np.asarray([self.stability.goal]))[0] < 0.0:
                raise ValueError("stability.goal: must lie inside the valid stable region")
        return self


_MOTION_KINDS = {"s-curve", "path", "trajectory"}


def _format_loc(loc: tuple[Any, ...]) -> str:
    out = ""
    for part in loc:
        if out == "motion" and part in _MOTION_KINDS:  # the discriminated union's tag
            continue
        if isinstance(part, int):
            out += f"[{part}]"
        elif not out:
            out = str(part)
        elif str(part).startswith(("function-", "tagged-union")):
            continue
        else:
            out += f".{part}"
    return out or "(top level)"


def _format_error(source: str, err: ValidationError) -> str:
    errors = err.errors(include_url=False)
    first = errors[0]
    loc = _format_loc(tuple(first["loc"]))
    msg = first["msg"].removeprefix("Value error, ")
    if first["type"] in {"union_tag_invalid", "union_tag_not_found"}:
        ctx = first.get("ctx", {})
        loc = f"{loc}.{str(ctx.get('discriminator', 'kind')).strip(chr(39))}"
        allowed = str(ctx.get("expected_tags", ", ".join(sorted(_MOTION_KINDS)))).replace("'", "")
        got = f"{ctx['tag']!r} is not allowed" if "tag" in ctx else "required field is missing"
        msg = f"{got}; allowed: {allowed}"
    elif first["type"] == "extra_forbidden":
        msg = "unknown key (check the spelling against SPEC §6)"
    elif first["type"] == "missing":
        msg = "required field is missing"
    elif "input" in first and first["type"] not in {"value_error", "assertion_error"}:
        shown = repr(first["input"])
        msg = f"{msg} (got {shown if len(shown) < 60 else shown[:57] + '...'})"
    named = re.match(r"^([A-Za-z_][A-Za-z0-9_.]*): (.*)$", msg)
    if named and first["type"] == "value_error":  # a validator that names its field
        loc = named.group(1) if loc == "(top level)" else f"{loc}.{named.group(1)}"
        msg = named.group(2)
    more = f" (+{len(errors) - 1} more)" if len(errors) > 1 else ""
    return f"{source}: {loc}: {msg}{more}"


def scenario_from_dict(data: dict[str, Any], source: str = "<scenario>",
                       base_dir: str | Path | None = None) -> Scenario:
    """Validate a scenario given as a nested mapping (the parsed TOML).

    Parameters
    ----------
    data : dict
        The scenario's keys, exactly as in the TOML file.
    source : str
        Where it came from, used in error messages.
    base_dir : path, optional
        What relative file names (a trajectory's ``file``) are relative to.

    Raises
    ------
    ScenarioError
        One line naming ``source``, the field and what is allowed.
    """
    if "name" not in data:
        data = {**data, "name": Path(source).stem or "scenario"}
    try:
        return Scenario.model_validate(data, context={"base_dir": base_dir})
    except ValidationError as err:
        raise ScenarioError(_format_error(source, err)) from None


def builtin_scenarios() -> dict[str, str]:
    """The built-in scenarios: ``{name: one-line description}``."""
    out = {}
    for entry in sorted(resources.files("ballast.scenarios").iterdir(), key=lambda p: p.name):
        if entry.name.endswith(".toml"):
            first = entry.read_text(encoding="utf-8").splitlines()[0]
            out[entry.name.removesuffix(".toml")] = first.lstrip("# ").strip()
    return out


def load_scenario(name_or_path: str | Path) -> Scenario:
    """Load a built-in scenario by name, or a scenario file by path.

    Parameters
    ----------
    name_or_path : str or Path
        A built-in name (see :func:`builtin_scenarios`) or a path to a TOML file.

    Returns
    -------
    Scenario
        Validated and immutable.

    Raises
    ------
    ScenarioError
        If the file does not exist, is not valid TOML, or fails validation.
    """
    text: str
    key = str(name_or_path)
    builtin = resources.files("ballast.scenarios").joinpath(f"{key}.toml")
    path = Path(name_or_path)
    if not key.endswith(".toml") and "/" not in key and builtin.is_file():
        source, text = f"{key} (built-in)", builtin.read_text(encoding="utf-8")
    elif path.is_file():
        source = str(path)
        try:
            text = path.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as exc:
            raise ScenarioError(f"{source}: cannot read the file ({exc})") from None
    else:
        names = ", ".join(builtin_scenarios())
        raise ScenarioError(f"{key}: no such scenario file, and not a built-in ({names})")
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{source}: invalid TOML: {exc}") from None
    return scenario_from_dict(data, source, base_dir=path.parent if path.is_file() else None)
