"""The control loop (:doc:`/guide/online`): a drive run through the online stabiliser cycle by cycle.

Every ``1 / rate`` seconds the plant is measured (the vehicle's state, the arm's angles and
rates), the drive ahead over ``[t_k, t_k + H]`` is taken as announced at ``t_k``
(:class:`~ballast.motion.announced.Announcements`), and the stabiliser's joints are executed
until the next cycle. The plant is :class:`IdealPlant` (the joints executed as commanded,
the vehicle on its drive) or MuJoCo's closed loop (:mod:`ballast.sim.closed_loop`).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from ..motion import VehicleMotion
from ..motion.announced import Announcements
from ..planner.problem import Drive, Setting
from .stabiliser import ArmState, Cycle, DriveAhead, OnlineStabiliser, VehicleState

__all__ = ["IdealPlant", "OnlineRun", "Plant", "cycle_samples", "horizon_samples", "run_loop"]


def horizon_samples(horizon: float, dt: float) -> int:
    """The horizon's samples after ``t_k``: ``⌊H / dt⌋`` (nothing after ``t_k + H``)."""
    return int(np.floor(horizon / dt + 1e-9))


def cycle_samples(rate: float, dt: float) -> int:
    """Samples per cycle: ``1 / rate`` rounded to the plan's ``dt``, at least one."""
    return max(1, int(round(1.0 / (rate * dt))))


class Plant(Protocol):
    """What the loop measures and drives."""

    def vehicle(self, k: int) -> VehicleState: ...

    def arm(self, k: int) -> ArmState: ...

    def execute(self, k: int, cycle: Cycle, samples: int) -> None: ...

    def executed_q(self) -> np.ndarray: ...


class IdealPlant:
    """The vehicle on its drive, the arm where it was commanded.

    Parameters
    ----------
    motion : VehicleMotion
        The executed drive.
    q0 : (n,) array
        The arm's joints at rest at the start.
    """

    def __init__(self, motion: VehicleMotion, q0: np.ndarray):
        self.motion = motion
        n = len(motion.t)
        self.q = np.empty((n, len(q0)))
        self.rate = np.zeros((n, len(q0)))
        self.q[0] = q0
        self._yaw_accel = np.gradient(motion.yaw_rate, motion.dt)

    def vehicle(self, k: int) -> VehicleState:
        m = self.motion
        return VehicleState(pose=np.array([*m.position[k], m.yaw[k]]),
                            velocity=np.array([*m.velocity[k], m.yaw_rate[k]]),
                            acceleration=np.array([*m.acceleration[k], self._yaw_accel[k]]))

    def arm(self, k: int) -> ArmState:
        return ArmState(self.q[k].copy(), self.rate[k].copy())

    def execute(self, k: int, cycle: Cycle, samples: int) -> None:
        """The cycle's joints on samples ``k … k + samples`` (the last is the next cycle's
        measured state)."""
        end = min(k + samples, len(self.q) - 1)
        self.q[k:end + 1], self.rate[k:end + 1] = cycle.executed(end - k + 1)

    def executed_q(self) -> np.ndarray:
        """(N, n): the joints as commanded [rad or m]."""
        return self.q


@dataclass(frozen=True)
class OnlineRun:
    """The executed motion and the cycles' wall times.

    Attributes
    ----------
    q : (N, n) array
        The executed joints [rad or m].
    seconds : (C,) array
        Each cycle's wall time [s].
    cycle_start : (C,) int array
        The sample of each cycle.
    predicted : (N, 2) array
        The ZMP each cycle predicted for the samples it executed, in O' [m] (the loop's
        samples interpolated; NaN where none fell).
    """

    q: np.ndarray
    seconds: np.ndarray
    cycle_start: np.ndarray
    predicted: np.ndarray


def run_loop(setting: Setting, drive: Drive, announcements: Announcements, *, horizon: float,
             rate: float, controller: str = "online", plant: Plant | None = None,
             progress=None) -> OnlineRun:
    """Run the drive through the stabiliser, one cycle every ``1 / rate`` s.

    Parameters
    ----------
    setting : Setting
    drive : Drive
        The executed drive, its task and force on its samples.
    announcements : Announcements
        What the local planner announces at each time.
    horizon : float
        H [s]: each cycle sees the drive over ``[t_k, t_k + H]``.
    rate : float
        [Hz]
    controller : str
        ``"online"`` or ``"preview"`` (:data:`~ballast.online.stabiliser.CONTROLLERS`).
    plant : Plant, optional
        Default :class:`IdealPlant`.
    progress : callable, optional
        ``progress(cycles run, cycles)`` after every tenth cycle and the last
        (:mod:`ballast.output.progress`).

    Returns
    -------
    OnlineRun
    """
    motion = drive.motion
    dt = motion.dt
    n = len(motion.t)
    plant = IdealPlant(motion, setting.robot.q0) if plant is None else plant
    samples = horizon_samples(horizon, dt)
    stride = cycle_samples(rate, dt)
    stabiliser = OnlineStabiliser(setting, stride * dt, controller, preview=horizon)
    starts = np.arange(0, n - 1, stride)
    seconds = np.empty(len(starts))
    predicted = np.full((n, 2), np.nan)
    t_future = motion.t[0] + dt * np.arange(n + samples + 1)  # past the end: at rest
    for c, k in enumerate(starts):
        rows = np.minimum(np.arange(k, k + samples + 1), n - 1)
        ahead = DriveAhead(t=t_future[k:k + samples + 1], pose=announcements.ahead(k, samples),
                           task=None if drive.task is None else drive.task.at(rows),
                           force=None if drive.force is None else drive.force.at(rows))
        clock = time.perf_counter()
        cycle = stabiliser.cycle(plant.vehicle(k), plant.arm(k), ahead)
        seconds[c] = time.perf_counter() - clock
        plant.execute(k, cycle, stride)
        end = min(k + stride, n - 1)
        span = motion.t[k:end + 1]
        predicted[k:end + 1] = np.column_stack(
            [np.interp(span, cycle.t_loop, cycle.zmp[:, j]) for j in range(2)])
        if progress is not None and (c % 10 == 9 or c == len(starts) - 1):
            progress(c + 1, len(starts))
    return OnlineRun(q=plant.executed_q(), seconds=seconds, cycle_start=starts, predicted=predicted)
