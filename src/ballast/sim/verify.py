"""Verify a plan in MuJoCo: the frozen-arm and the compensated motion, side by side.

Each replay is compared with the plan's own prediction of that motion: the
frozen arm with ``zmp_free``, the compensated arm with ``zmp``.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..collision.pairs import build_pairs
from ..constants import G
from ..endpoint.force import build_force
from ..frames import world_to_vehicle
from ..model import RobotModel, build_model
from ..motion.ground import frame_rotation
from ..output.io import check_not_a_file, read_plan_directory, write_text_atomically
from ..output.progress import stage
from ..planner.result import Plan
from ..scenario import Scenario
from ..stability.build import build_regions
from ..stability.regions import StabilityRegions
from ..terrain import Terrain, build_terrain, ground_pose
from ..validation import scenario_from_dict
from .replay import Push, Replay, replay

__all__ = ["MotionRecord", "Verification", "default_push", "endpoint_force", "verify"]

PUSH_DURATION = 0.3  # [s]


@dataclass(frozen=True)
class MotionRecord:
    """What a replay needs from a plan (from a :class:`Plan` or from its files).

    Attributes
    ----------
    scenario : Scenario
    t : (N,) array
    pose : (N, 3) array
        Vehicle x, y [m], yaw [rad].
    q : (N, n) array
        Compensated joint angles [rad].
    zmp_free, zmp : (N, 2) arrays
        Predicted ZMP of the frozen and of the compensated motion, in O' [m].
    task : (N, 3) array or None
        Levels 2 and 3: the endpoint's task in O' [m].
    pose_free, q_free : (N, 3), (N, n) arrays or None
        Level 3: the un-corrected motion (the rigid carry), whose ZMP is ``zmp_free``;
        None: the compensated drive with the arm frozen.
    """

    scenario: Scenario
    t: np.ndarray
    pose: np.ndarray
    q: np.ndarray
    zmp_free: np.ndarray
    zmp: np.ndarray
    task: np.ndarray | None = None
    pose_free: np.ndarray | None = None
    q_free: np.ndarray | None = None
    loads: np.ndarray | None = None
    loads_free: np.ndarray | None = None

    @classmethod
    def from_plan(cls, plan: Plan) -> MotionRecord:
        pose_free = q_free = None
        if plan.carry is not None:
            pose_free, q_free = plan.carry.pose_free, plan.carry.q_free
        loads = None if plan.measures is None else plan.measures.loads
        loads_free = None if plan.measures_free is None else plan.measures_free.loads
        return cls(plan.scenario, plan.t, np.column_stack([plan.position, plan.yaw]), plan.q,
                   plan.zmp_free, plan.zmp, plan.task, pose_free, q_free, loads, loads_free)

    @classmethod
    def from_directory(cls, directory: str | Path) -> MotionRecord:
        """Read ``plan.csv`` and the scenario embedded in ``summary.json``."""
        directory = Path(directory)
        summary, cols = read_plan_directory(directory)
        sc = scenario_from_dict(summary["scenario_spec"], f"{directory}/summary.json")
        names = build_model(sc).joint_names
        q = np.column_stack([cols[f"q_{name}"] for name in names])
        pose = np.column_stack([cols["x"], cols["y"], cols["yaw"]])
        task = np.column_stack([cols["task_x"], cols["task_y"], cols["task_z"]]) \
            if "task_x" in cols else None
        pose_free = q_free = None
        if sc.level == 3:  # the task in O-XYZ, the rigid carry's motion beside the plan's
            task = np.column_stack([world_to_vehicle(task[:, :2], pose[:, :2], pose[:, 2]),
                                    task[:, 2]])
            pose_free = np.column_stack([cols["x_free"], cols["y_free"], cols["yaw_free"]])
            q_free = np.column_stack([cols[f"q_free_{name}"] for name in names])
        loads = None
        if "load_0" in cols:
            loads = np.column_stack([cols[f"load_{i}"] for i in range(
                sum(k.startswith("load_") for k in cols))])
        return cls(sc, cols["t"], pose, q,
                   np.column_stack([cols["zmp_free_x"], cols["zmp_free_y"]]),
                   np.column_stack([cols["zmp_x"], cols["zmp_y"]]), task, pose_free, q_free,
                   loads)


@dataclass(frozen=True)
class Verification:
    """Frozen-arm and compensated replays of a plan and how they compare with its prediction.

    Attributes
    ----------
    scenario_name : str
    t : (N,) array
    zmp_free, zmp : (N, 2) arrays
        Predicted ZMP of the two motions [m].
    frozen, compensated : Replay
    regions : StabilityRegions
    push : Push or None
    support : (K, 2) array
        Wheel contacts in O' [m], in the order of the replays' wheel loads.
    task : (N, 3) array or None
        Level 2: the endpoint's task in O' [m].
    loads, loads_free : (N, K) arrays or None
        The predicted wheel loads of the two motions [N] (:doc:`/guide/limits`).
    collision : CheckedPairs or None
        The pairs whose MuJoCo contacts were counted (:doc:`/guide/collisions`).
    """

    scenario_name: str
    t: np.ndarray
    zmp_free: np.ndarray
    zmp: np.ndarray
    frozen: Replay
    compensated: Replay
    regions: StabilityRegions
    push: Push | None
    support: np.ndarray
    task: np.ndarray | None = None
    loads: np.ndarray | None = None
    loads_free: np.ndarray | None = None
    collision: Any = None

    def _metrics(self, rep: Replay, predicted: np.ndarray) -> dict[str, Any]:
        e = np.linalg.norm(rep.cop - predicted, axis=1)
        ok = np.isfinite(e)
        # the model holds while every wheel touches: before the replay's lift-off
        touching = ok & (self.t < (np.inf if rep.lift_off_time is None else rep.lift_off_time))
        outside = ~self.regions.stable.contains(np.nan_to_num(predicted))
        return {
            "cop_rms": float(np.sqrt(np.mean(e[ok] ** 2))) if ok.any() else None,
            "cop_max": float(e[ok].max()) if ok.any() else None,
            "cop_rms_before_lift_off": float(np.sqrt(np.mean(e[touching] ** 2)))
            if touching.any() else None,
            "predicted_lift_off_time": float(self.t[np.argmax(outside)]) if outside.any()
            else None,
            "airborne_samples": int((~ok).sum()),
            "min_wheel_load": rep.min_wheel_load,
            "lift_off": rep.lift_off,
            "lift_off_time": rep.lift_off_time,
            "tipped": rep.tipped,
            "max_tilt": float(np.nanmax(np.abs(rep.tilt))),
            "joint_tracking_rms": float(np.sqrt(np.nanmean(rep.q_error**2))),
            **({} if self.collision is None else {  # SPEC §19, per checked pair
                "contacts": rep.contacts,
                "contact_samples": int(sum(c["samples"] for c in rep.contacts.values()))}),
        }

    def summary(self) -> dict[str, Any]:
        """The verify.json record."""
        push = None if self.push is None else {
            "t_start": self.push.t_start, "duration": self.push.duration,
            "accel": self.push.accel, "direction_vehicle": list(map(float,
                                                                  self.push.direction_vehicle))}
        return {
            "scenario": self.scenario_name,
            "push": push,
            "frozen": self._metrics(self.frozen, self.zmp_free),
            "compensated": self._metrics(self.compensated, self.zmp),
            **({} if self.task is None else {"task_tracking": self._tracking()}),
            **self._load_comparison(),
        }

    def _load_comparison(self) -> dict[str, Any]:
        """Each contact's simulated normal force against the compliant-plane prediction
        (:doc:`/guide/limits`): rms and max per contact [N], while every wheel touches."""
        out = {}
        for name, rep, predicted in (("compensated", self.compensated, self.loads),
                                     ("frozen", self.frozen, self.loads_free)):
            if predicted is None:
                continue
            touching = self.t < (np.inf if rep.lift_off_time is None else rep.lift_off_time)
            if not touching.any():  # a wheel off the ground from the start: nothing to compare
                continue
            e = rep.wheel_load[touching] - predicted[touching]
            out[name] = {"rms": [float(v) for v in np.sqrt(np.mean(e**2, axis=0))],
                         "max": [float(v) for v in np.abs(e).max(axis=0)]}
        return {"wheel_loads": out} if out else {}

    def _tracking(self) -> dict[str, Any]:
        """Level 2: how far the simulated endpoint of the compensated motion is from its task."""
        e = np.linalg.norm(self.compensated.endpoint - self.task, axis=1)
        ok = np.isfinite(e)
        return {"max": float(e[ok].max()), "rms": float(np.sqrt(np.mean(e[ok] ** 2)))}

    @property
    def proven(self) -> bool:
        """The compensated motion kept every wheel on the ground and did not tip."""
        return not (self.compensated.lift_off or self.compensated.tipped)

    def write(self, directory: str | Path, *, figures: bool = True) -> Path:
        """Write ``verify.json`` and ``figures/verify.png`` into ``directory``."""
        directory = Path(directory)
        check_not_a_file(directory)
        text = json.dumps(self.summary(), indent=2) + "\n"  # before anything is written
        directory.mkdir(parents=True, exist_ok=True)
        write_text_atomically(directory / "verify.json", text)
        if figures:
            from ..output.plots import verification

            (directory / "figures").mkdir(exist_ok=True)
            fig_tmp = directory / "figures" / ".verify.png.tmp.png"
            try:
                verification(self).savefig(fig_tmp, dpi=120)
                os.replace(fig_tmp, directory / "figures" / "verify.png")
            finally:
                fig_tmp.unlink(missing_ok=True)
        return directory


def endpoint_force(scenario: Scenario, robot: RobotModel, t: np.ndarray, pose: np.ndarray,
                    q: np.ndarray, terrain: Terrain | None = None) -> np.ndarray | None:
    """(N, 6) array: the scenario's endpoint force and moment in O-XYZ along a replayed motion
    (:doc:`/guide/level3`) on its ground (default level), or None without one."""
    force = build_force(scenario.force, t, scenario.solver.rest)
    if force is None:
        return None
    rot = robot.endpoint_orientation(robot.forward(q)) if force.frame == "endpoint" else None
    zero = np.zeros(len(t))
    ground = None if terrain is None or terrain.level else \
        ground_pose(terrain.surface, pose[:, :2], pose[:, 2], terrain.support)
    frame = frame_rotation(pose[:, 2], zero if ground is None else ground.pitch,
                           zero if ground is None else ground.roll)
    return np.hstack(force.world(frame, rot))


def default_push(record: MotionRecord, regions: StabilityRegions, robot: RobotModel) -> Push:
    """The scenario's tolerated disturbance, applied where the compensated plan is least stable.

    Its size is ``disturbance_accel``, or the one the safety room stands for,
    ``a = r M g / Σ m z``. It pushes toward the nearest edge of the valid region at
    that moment, for ``PUSH_DURATION`` seconds centred on it.
    """
    st = record.scenario.stability
    if st.disturbance_accel is not None:
        accel = st.disturbance_accel
    else:
        z = robot.forward(robot.q0[None]).particles[0, :, 2]
        accel = regions.safety_room * robot.total_mass * G / float(robot.masses @ z)
    k = int(np.argmin(regions.stable.signed_distance(record.zmp)))
    edge = int(np.argmin(regions.valid.edge_distances(record.zmp[k:k + 1])[0]))
    start = float(np.clip(record.t[k] - PUSH_DURATION / 2, record.t[0],
                          record.t[-1] - PUSH_DURATION))
    return Push(t_start=start, duration=PUSH_DURATION, accel=float(accel),
                direction_vehicle=regions.valid.normals[edge].copy())


def verify(plan: Plan | MotionRecord | str | Path, *, push: bool | Push = False,
           progress=None) -> Verification:
    """Replay a plan in MuJoCo with the arm frozen and with its compensatory motion.

    Parameters
    ----------
    plan : Plan, MotionRecord, or a plan directory
    push : bool or Push
        Apply a horizontal disturbance pulse to both replays: ``True`` for
        :func:`default_push`, or a :class:`Push`.
    progress : callable, optional
        ``progress(samples replayed, 2 N)`` over both replays (:mod:`ballast.output.progress`).

    Returns
    -------
    Verification
    """
    if isinstance(plan, Plan):
        record = MotionRecord.from_plan(plan)
    elif isinstance(plan, MotionRecord):
        record = plan
    else:
        record = MotionRecord.from_directory(plan)
    sc = record.scenario
    robot = build_model(sc)
    regions = build_regions(sc, robot)
    support = np.asarray(robot.support, dtype=float)
    the_push = default_push(record, regions, robot) if push is True else (push or None)
    frozen_q = np.broadcast_to(robot.q0, record.q.shape) if record.q_free is None \
        else record.q_free
    frozen_pose = record.pose if record.pose_free is None else record.pose_free
    terrain = build_terrain(sc, support)
    check = build_pairs(sc, robot, sc.name)
    frozen = replay(robot, support, record.t, frozen_pose, frozen_q, push=the_push,
                    force=endpoint_force(sc, robot, record.t, frozen_pose, frozen_q, terrain),
                    terrain=terrain, collision=check, progress=stage(progress, 0, 2))
    compensated = replay(robot, support, record.t, record.pose, record.q, push=the_push,
                         force=endpoint_force(sc, robot, record.t, record.pose, record.q,
                                              terrain), terrain=terrain, collision=check,
                         progress=stage(progress, 1, 2))
    return Verification(scenario_name=sc.name, t=record.t, zmp_free=record.zmp_free,
                        zmp=record.zmp, frozen=frozen, compensated=compensated,
                        regions=regions, push=the_push, support=support, task=record.task,
                        loads=record.loads if the_push is None else None,
                        loads_free=record.loads_free if the_push is None else None,
                        collision=check)
