"""Write tiago-push's force file: the cart's reaction on TIAGo's hand along the handle's path.

The cart (mass ``CART_MASS``) rolls with the hand: the hand pushes it with ``m a + F_r t̂``
(its inertia along the path's own timing, and a rolling resistance ``F_r = c_r m g`` along
its direction of travel, faded in over the first centimetres per second), so the force ON
the robot is the opposite. The handle's timing is ballast's own for the task's path
(:func:`ballast.world_task.build_world_task`), sampled every ``STEP`` seconds from the
start of its motion. Run: ``python docs/make_tiago_push.py``.
"""

from __future__ import annotations

import tomllib
from importlib import resources
from pathlib import Path

import numpy as np

from ballast.constants import G
from ballast.endpoint.world_task import build_world_task
from ballast.scenario.schema import TaskSpec

CART_MASS = 30.0  # [kg]
ROLLING = 0.02  # [1] rolling resistance coefficient
FADE_SPEED = 0.02  # [m/s] the resistance fades in with tanh(v / FADE_SPEED)
STEP = 0.01  # [s]


def force_table() -> np.ndarray:
    """(M, 4) array: t, fx, fy, fz [s, N, N, N] on the robot, in O-XYZ."""
    folder = resources.files("ballast.scenario").joinpath("builtin")
    data = tomllib.loads(folder.joinpath("tiago-push.toml").read_text())
    task = build_world_task(TaskSpec(**data["task"]), STEP, 0.0)
    velocity = task.velocity[:, :2]
    accel = np.gradient(velocity, STEP, axis=0)
    speed = np.hypot(velocity[:, 0], velocity[:, 1])
    along = velocity / np.maximum(speed, 1e-9)[:, None]
    push = CART_MASS * accel + ROLLING * CART_MASS * G * np.tanh(speed / FADE_SPEED)[:, None] * along
    return np.column_stack([task.t, -push, np.zeros(len(task.t))])


def main() -> None:
    folder = Path(str(resources.files("ballast.scenario").joinpath("builtin")))
    np.savetxt(folder / "tiago-push-force.csv", force_table(), delimiter=",", fmt="%.6f",
               header="t,fx,fy,fz", comments="")


if __name__ == "__main__":
    main()
