"""The result of planning: :class:`Plan`, a frozen record of arrays (compute → result → plot)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..frames import vehicle_to_world
from ..model import RobotModel
from ..motion.ground import frame_rotation
from ..scenario import Scenario
from ..spans import Span
from ..stability.regions import StabilityRegions

__all__ = ["Plan"]






@dataclass(frozen=True)
class Plan:
    """A planned motion: every quantity of :doc:`/guide/paper`, the regions and the convergence history.

    All arrays have time as their first axis, N samples at step ``dt``.

    Attributes
    ----------
    scenario : Scenario
        What was planned.
    t : (N,) array
        [s]
    position : (N, 2) array
        Vehicle origin in the world [m].
    yaw : (N,) array
        Vehicle heading [rad].
    speed, path_accel, lateral_accel : (N,) arrays
        The vehicle's speed [m/s] and its acceleration along and across (positive to
        the left of) its direction of travel [m/s²].
    joint_names : tuple of str
    q : (N, n) array
        Joint angles [rad].
    endpoint : (N, 3) array
        Arm endpoint in O' [m].
    endpoint_free : (3,) array
        The frozen arm's endpoint in O' [m].
    model : RobotModel
        The robot that was planned for.
    task : (N, 3) array or None
        Level 2: the endpoint's task in O' [m].
    task_orientation_error : (N,) array or None
        With the orientation held: the endpoint frame's angle from its target [rad].
    zmp_free, zmp_target, zmp : (N, 2) arrays
        Un-corrected (arm frozen), corrected (potential method) and achieved
        (nonlinear model of the compensated motion) ZMP in O' [m].
    degree_free, degree : (N,) arrays
        Stability degrees of ``zmp_free`` and ``zmp``.
    regions : StabilityRegions
    moved_path : (K, 2) array
        One sample's ZMP moved path S → G by eq. 4 [m].
    moved_path_time : float
        The time of that sample [s].
    history : (K,) array
        ``max |zmp − zmp_target|`` per iteration of the nonlinear loop [m].
    converged : bool
    stop_reason : str
    tolerance : float
        [m]
    spans : tuple of Span
        Where the plan fails; empty when feasible.
    seconds : float
        Planning wall time [s].
    stage_seconds : dict
        Wall time [s] of each stage of the planner.
    motion_time : float
        The vehicle's motion time, rest excluded [s].
    drive : ballast.level3.fastest.FastestDrive or None
        The fastest drive: how it was found, and its baselines.
    force, moment : (N, 3) arrays or None
        The endpoint's force [N] and moment [N m] on the robot, in O-XYZ (:doc:`/guide/level3`).
    carry : ballast.level3.derived.Carry or None
        Level 3: the world task and the rigid carry it is compared with.
    estop : dict or None
        An emergency stop's response (``ballast estop``): which, when, and its measures.
    measures, measures_free : ballast.stability.Measures or None
        The physical measures (:doc:`/guide/limits`) of the plan and of its un-corrected motion.
    friction : float or None
        The ground's friction coefficient μ, when given.
    zmp_reference : (N, 2) array or None
        The nonlinear loop's final ZMP reference of the linear step, in O' [m]: a warm
        start for a neighbouring drive (the fastest search's).
    ground : GroundPose or None
        The ground under the vehicle (:doc:`/guide/terrain`): height, pitch and roll; None on level
        ground.
    clearance : Clearance or None
        The collision check (:doc:`/guide/collisions`): the least distance of the checked pairs at each
        sample, the closest pair; None where nothing is checked.
    """

    scenario: Scenario
    t: np.ndarray
    position: np.ndarray
    yaw: np.ndarray
    speed: np.ndarray
    path_accel: np.ndarray
    lateral_accel: np.ndarray
    joint_names: tuple[str, ...]
    q: np.ndarray
    endpoint: np.ndarray
    endpoint_free: np.ndarray
    model: RobotModel
    task: np.ndarray | None
    task_orientation_error: np.ndarray | None
    zmp_free: np.ndarray
    zmp_target: np.ndarray
    zmp: np.ndarray
    degree_free: np.ndarray
    degree: np.ndarray
    regions: StabilityRegions
    moved_path: np.ndarray
    moved_path_time: float
    history: np.ndarray
    converged: bool
    stop_reason: str
    tolerance: float
    spans: tuple[Span, ...] = field(default_factory=tuple)
    seconds: float = 0.0
    stage_seconds: dict = field(default_factory=dict)
    motion_time: float = float("nan")
    drive: Any = None
    force: np.ndarray | None = None
    moment: np.ndarray | None = None
    carry: Any = None
    estop: dict | None = None
    measures: Any = None
    measures_free: Any = None
    friction: float | None = None
    zmp_reference: np.ndarray | None = None
    ground: Any = None
    clearance: Any = None

    # -- derived -------------------------------------------------------------------------
    @property
    def dt(self) -> float:
        return float(self.t[1] - self.t[0])

    @property
    def scenario_name(self) -> str:
        return self.scenario.name

    @property
    def zmp_world(self) -> np.ndarray:
        """(N, 2) array: the achieved ZMP in the world frame [m] (eq. 3; on terrain, the
        point of the support plane, seen from above)."""
        if self.ground is None:
            return vehicle_to_world(self.zmp, self.position, self.yaw)
        return self._to_world(np.column_stack([self.zmp, np.zeros(len(self.t))]))[:, :2]

    @property
    def endpoint_world(self) -> np.ndarray:
        """(N, 3) array: the endpoint in O-XYZ [m] (eq. 3)."""
        if self.ground is None:
            return vehicle_to_world(self.endpoint[:, None, :], self.position, self.yaw)[:, 0]
        return self._to_world(self.endpoint)

    def _to_world(self, points: np.ndarray) -> np.ndarray:
        """Points (N, 3) in O' to O-XYZ on the plan's ground, ``o + R p̄``."""
        g = self.ground
        rot = frame_rotation(self.yaw, g.pitch, g.roll)
        origin = np.column_stack([self.position, g.height])
        return origin + np.einsum("nij,nj->ni", rot, points)

    @property
    def samples(self) -> int:
        return len(self.t)

    @property
    def residual(self) -> float:
        """``max |zmp − zmp_target|`` [m]."""
        return float(np.linalg.norm(self.zmp - self.zmp_target, axis=1).max())

    @property
    def feasible(self) -> bool:
        return not self.spans

    @property
    def iterations(self) -> int:
        return len(self.history)

    @property
    def task_error(self) -> float | None:
        """max |endpoint − task| [m], or None without a task."""
        if self.task is None:
            return None
        return float(np.linalg.norm(self.endpoint - self.task, axis=1).max())

    def summary(self) -> dict[str, Any]:
        """The summary.json record (:doc:`/guide/paper`), JSON-ready."""
        free_peak = int(np.argmax(np.abs(self.zmp_free[:, 0])))
        return {
            "scenario": self.scenario_name,
            "samples": self.samples,
            "dt": self.dt,
            "converged": bool(self.converged),
            "iterations": self.iterations,
            "residual": self.residual,
            "feasible": self.feasible,
            "min_degree_free": float(self.degree_free.min()),
            "min_degree": float(self.degree.min()),
            "seconds": float(self.seconds),
            "stage_seconds": {k: float(v) for k, v in self.stage_seconds.items()},
            "tolerance": self.tolerance,
            "stop_reason": self.stop_reason,
            "zmp_free_peak_x": float(self.zmp_free[free_peak, 0]),
            "zmp_free_peak_time": float(self.t[free_peak]),
            "zmp_free_max_abs_y": float(np.abs(self.zmp_free[:, 1]).max()),
            "zmp_max_abs_x": float(np.abs(self.zmp[:, 0]).max()),
            "zmp_max_abs_y": float(np.abs(self.zmp[:, 1]).max()),
            "safety_room": self.regions.safety_room,
            "prohibitive_margin": self.regions.prohibitive_margin,
            "duration": self.motion_time,
            "horizon": float(self.t[-1]),
            # The solution is non-causal and periodic: with finite rest the arm is not
            # exactly at its initial posture at the first and last sample.
            "start_offset": float(np.linalg.norm(self.endpoint[0] - self.endpoint_free)),
            "end_offset": float(np.linalg.norm(self.endpoint[-1] - self.endpoint_free)),
            "history": [float(h) for h in self.history],
            "spans": [s.as_dict() for s in self.spans],
            **({} if self.task is None else {
                "task_error": self.task_error,
                **({} if self.task_orientation_error is None else {
                    "task_orientation_error": float(self.task_orientation_error.max())})}),
            "robot_form": self.model.form,
            "posture": {k: float(v) for k, v in self.model.posture.items()},
            "support": np.asarray(self.model.support, dtype=float).tolist(),
            "scenario_spec": self.scenario.model_dump(mode="json", exclude_none=True),
            **({} if self.drive is None else self.drive.summary()),
            **({} if self.carry is None else self.carry.summary()),
            **({} if self.estop is None else {"estop": self.estop}),
            **self._physical_summary(),
            **self._terrain_summary(),
            **({} if self.clearance is None else self.clearance.summary(self.t)),
            "level": self.scenario.level,
        }

    def _terrain_summary(self) -> dict[str, Any]:
        """:doc:`/guide/terrain`: the steepest slope the vehicle met [rad], when, and its greatest pitch
        and roll [rad]."""
        g = self.ground
        if g is None:
            return {}
        slope = g.slope
        k = int(np.argmax(slope))
        return {"terrain": self.scenario.terrain.kind, "steepest_slope": float(slope[k]),
                "steepest_slope_time": float(self.t[k]),
                "max_abs_pitch": float(np.abs(g.pitch).max()),
                "max_abs_roll": float(np.abs(g.roll).max())}

    def _physical_summary(self) -> dict[str, Any]:
        """The physical limits' summary (:doc:`/guide/limits`): friction, wheel loads, Force-Angle, each
        joint's peaks."""
        m, f = self.measures, self.measures_free
        if m is None:
            return {}
        out: dict[str, Any] = {
            "max_required_friction": float(np.max(m.required_friction)),
            "friction": self.friction,
            "min_wheel_load": float(m.loads.min()),
            "min_wheel_load_free": None if f is None else float(f.loads.min()),
            "min_force_angle": float(m.force_angle.min()),
            "min_force_angle_free": None if f is None else float(f.force_angle.min()),
            "joints": {},
        }
        model = self.model
        for j, name in enumerate(self.joint_names):
            entry = {}
            for key, values, limit in (("speed", m.qd, model.speed_limit),
                                       ("accel", m.qdd, model.accel_limit),
                                       ("effort", m.effort, model.effort_limit)):
                peak = float(np.abs(values[:, j]).max())
                entry[f"peak_{key}"] = peak
                entry[f"{key}_limit"] = float(limit[j]) if np.isfinite(limit[j]) else None
                entry[f"{key}_ratio"] = peak / float(limit[j]) if np.isfinite(limit[j]) else None
            out["joints"][name] = entry
        for h, joint in enumerate(model.held):  # held at their posture: efforts only
            peak = float(np.abs(m.held_effort[:, h]).max())
            finite = np.isfinite(joint.effort_limit)
            out["joints"][joint.name] = {
                "held": True, "peak_effort": peak,
                "effort_limit": float(joint.effort_limit) if finite else None,
                "effort_ratio": peak / joint.effort_limit if finite else None,
                **({} if joint.passive is None else {"passive": joint.passive})}
        out["passive_joints"] = dict(model.passive)  # the vehicle's: no limit checked
        return out

    def columns(self) -> dict[str, np.ndarray]:
        """plan.csv's columns in :doc:`/guide/paper` order: name → (N,) array, SI units."""
        cols = {"t": self.t, "x": self.position[:, 0], "y": self.position[:, 1], "yaw": self.yaw}
        if self.ground is not None:  # SPEC §18
            cols |= {"pitch": self.ground.pitch + 0.0, "roll": self.ground.roll + 0.0,
                     "ground_z": self.ground.height}
        for i, name in enumerate(self.joint_names):
            cols[f"q_{name}"] = self.q[:, i]
        cols |= {
            "ee_x": self.endpoint[:, 0], "ee_y": self.endpoint[:, 1], "ee_z": self.endpoint[:, 2],
        }
        if self.carry is not None:  # level 3: the endpoint and its task in O-XYZ
            world = self.endpoint_world
            cols |= {"ee_world_x": world[:, 0], "ee_world_y": world[:, 1],
                     "ee_world_z": world[:, 2], "task_x": self.carry.task_world[:, 0],
                     "task_y": self.carry.task_world[:, 1], "task_z": self.carry.task_world[:, 2]}
        elif self.task is not None:
            cols |= {"task_x": self.task[:, 0], "task_y": self.task[:, 1],
                     "task_z": self.task[:, 2]}
        cols |= {
            "zmp_free_x": self.zmp_free[:, 0], "zmp_free_y": self.zmp_free[:, 1],
            "zmp_target_x": self.zmp_target[:, 0], "zmp_target_y": self.zmp_target[:, 1],
            "zmp_x": self.zmp[:, 0], "zmp_y": self.zmp[:, 1],
            "degree_free": self.degree_free, "degree": self.degree,
        }
        if self.clearance is not None and len(self.clearance.names):  # SPEC §19
            cols["min_distance"] = self.clearance.distance
        if self.force is not None:
            cols |= {f"f_{a}": self.force[:, k] for k, a in enumerate("xyz")}
            cols |= {f"tau_{a}": self.moment[:, k] for k, a in enumerate("xyz")}
        if self.carry is not None:
            cols |= self.carry.columns(self.joint_names)
        m = self.measures
        if m is not None:  # SPEC §14
            cols["required_friction"] = np.minimum(m.required_friction, 1e9)  # finite in CSV
            cols |= {f"load_{i}": m.loads[:, i] for i in range(m.loads.shape[1])}
            cols |= {f"qd_{name}": m.qd[:, j] for j, name in enumerate(self.joint_names)}
            cols |= {f"effort_{name}": m.effort[:, j] for j, name in enumerate(self.joint_names)}
            cols |= {f"effort_{h.name}": m.held_effort[:, k]
                     for k, h in enumerate(self.model.held)}
            if self.measures_free is not None:
                cols["force_angle_free"] = self.measures_free.force_angle
            cols["force_angle"] = m.force_angle
        return cols
