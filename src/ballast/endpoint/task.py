"""Level 2 (:doc:`/guide/task`): the endpoint's task, which has priority over the balance.

A task is a target for the endpoint over the whole sampled horizon, in O':

- ``hold``: where the initial posture puts it (and, with ``orientation``, how it is
  turned), constant;
- ``trajectory``: a CSV file of ``t, x, y, z`` [s, m, m, m] in O', ``t`` from the start
  of the vehicle's motion, resampled to the plan's step with a C² cubic spline; before
  its first and after its last sample the endpoint holds there (through the rest
  padding). The orientation, if held, is the initial one.

The inverse kinematics (:mod:`ballast.compensation.ik`) meets the task first and
moves the arm's mass toward the linear step's target only in the task's null space.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.interpolate import CubicSpline

from ..frames import rotation_vector
from ..motion.bag import read_if_bag
from ..motion.trajectory import read_time_series

__all__ = ["EndpointTask", "build_task", "read_task_trajectory", "task_error"]

TASK_COLUMNS = ("t", "x", "y", "z")


def read_task_trajectory(path: str | Path, topic: str | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Read and check a task file: ``t`` (M,) [s] and the endpoint ``xyz`` (M, 3) [m] in O'
    (in O-XYZ for a world task): a CSV file, or a bag's ``topic`` of the endpoint's poses
    (geometry_msgs/PoseStamped; their positions, :mod:`ballast.motion.bag`).

    Raises
    ------
    ValueError
        One line saying what is wrong with the file.
    """
    bag = read_if_bag(path, topic, example="/endpoint_pose")
    if bag is not None:
        return bag[0], bag[1]
    data = read_time_series(path, TASK_COLUMNS, "s, m, m, m")
    return data[:, 0], data[:, 1:]


@dataclass(frozen=True)
class EndpointTask:
    """The endpoint's target over the horizon, in O'.

    Attributes
    ----------
    position : (N, 3) array
        [m]
    rotation : (N, 3, 3) array or None
        The endpoint frame's orientation, when it is held.
    tolerance : float
        [m] allowed |endpoint − task|.
    """

    position: np.ndarray
    rotation: np.ndarray | None
    tolerance: float

    @property
    def dimensions(self) -> int:
        return 3 if self.rotation is None else 6

    def at(self, rows: np.ndarray) -> EndpointTask:
        """The task on some of its samples: ``rows`` indices (M,) (repeats allowed) or a slice."""
        return EndpointTask(self.position[rows],
                            None if self.rotation is None else self.rotation[rows],
                            self.tolerance)


def build_task(spec, model, t: np.ndarray, motion_start: float) -> EndpointTask:
    """The task of a ``[task]`` description over the sample times ``t`` (N,) [s].

    Parameters
    ----------
    spec : TaskSpec
    model : RobotModel
    t : (N,) array
        Sample times [s], rest included.
    motion_start : float
        When the vehicle starts to move [s]: the task file's ``t = 0``.
    """
    frozen = model.frozen()
    n = len(t)
    if spec.kind == "hold":
        position = np.broadcast_to(frozen.endpoint[0], (n, 3))
    else:
        t_task, xyz = read_task_trajectory(spec.file, spec.topic)
        spline = CubicSpline(t_task, xyz, axis=0)
        local = np.clip(t - motion_start, t_task[0], t_task[-1])
        position = spline(local)
    rotation = None
    if spec.orientation:
        rotation = np.broadcast_to(model.endpoint_orientation(frozen)[0], (n, 3, 3))
    return EndpointTask(position=position, rotation=rotation, tolerance=float(spec.tolerance))


def task_error(task: EndpointTask, endpoint: np.ndarray,
               orientation: np.ndarray | None = None) -> np.ndarray:
    """(N, 3) or (N, 6) array: the task's error, ``target − endpoint`` [m], and with the
    orientation held the rotation vector of ``R_target R_endpointᵀ`` [rad] (in O')."""
    e = task.position - endpoint
    if task.rotation is None:
        return e
    r_err = task.rotation @ np.swapaxes(orientation, 1, 2)
    return np.hstack([e, rotation_vector(r_err)])
