"""MuJoCo as the plant of the online control loop (``ballast online --verify``, :doc:`/guide/online`).

Each cycle the loop reads the simulated state (the vehicle's pose, velocity and
acceleration, the arm's angles and rates), the stabiliser plans from it, and the simulation
follows the cycle's joints until the next cycle (:class:`ballast.sim.rig.Rig`: computed
torque, the arm's reference the cycle's cubic Hermite segments, the vehicle's the executed
drive). What it measured is judged as ``ballast verify`` judges a replay: the centre of
pressure against the prediction (the full model's ZMP of the commanded joints), wheel
loads, lift-off and tip-over; the frozen arm is replayed beside it (it has no loop to close).
"""

from __future__ import annotations

import numpy as np
from scipy.interpolate import CubicHermiteSpline, CubicSpline

from ..model import RobotModel
from ..online.run import OnlineResult
from ..online.stabiliser import ArmState, Cycle, VehicleState
from ..planner.problem import Drive, Setting
from ..scenario import Scenario
from .replay import (
    collected_warnings,
    drive_area,
    measured_replay,
    precursor_time,
    replay,
    settle,
)
from .rig import Rig
from .verify import Verification, endpoint_force

__all__ = ["MujocoPlant"]


class MujocoPlant:
    """The simulated robot, measured and driven by the online loop.

    Parameters
    ----------
    scenario : Scenario
    setting : Setting
    drive : Drive
        The executed drive: the vehicle follows it, the arm follows the cycles.
    """

    def __init__(self, scenario: Scenario, setting: Setting, drive: Drive):
        self.scenario = scenario
        self.robot: RobotModel = setting.robot
        self.support = np.asarray(self.robot.support, dtype=float)
        motion = drive.motion
        self.t = np.asarray(motion.t, dtype=float)
        self.dt = float(motion.dt)
        n = len(self.t)
        self.pose = np.column_stack([motion.position, motion.yaw])
        self._vehicle = CubicSpline(self.t, self.pose, axis=0)
        self._vehicle_d = self._vehicle.derivative(1)
        self._vehicle_dd = self._vehicle.derivative(2)
        self.q = np.empty((n, len(self.robot.q0)))
        self.q[0] = self.robot.q0
        self.terrain = setting.terrain
        self._force = endpoint_force(scenario, self.robot, self.t, self.pose,
                                      np.broadcast_to(self.robot.q0, self.q.shape), self.terrain)
        with collected_warnings() as messages:  # while it steps: here and in execute
            self.rig = Rig(self.robot, self.support, self.dt, n, messages, self.terrain,
                           drive_area(self.pose))
            r0 = np.concatenate([self.pose[0], self.robot.q0])
            rd0 = np.concatenate([self._vehicle_d(self.t[0]), np.zeros_like(self.robot.q0)])
            settle(self.rig, r0, rd0, precursor_time(self.robot),
                   None if self._force is None else self._force[0])

    def vehicle(self, k: int) -> VehicleState:
        """The simulated vehicle: world x, y [m], yaw [rad], their rates and accelerations
        (the last simulation step's)."""
        rig = self.rig
        pos, vel = rig.measured
        return VehicleState(pose=pos[:3], velocity=vel[:3],
                            acceleration=rig.data.qacc[rig.dof[:3]].copy())

    def arm(self, k: int) -> ArmState:
        """The simulated arm's angles and rates."""
        pos, vel = self.rig.measured
        return ArmState(pos[3:], vel[3:])

    def execute(self, k: int, cycle: Cycle, samples: int) -> None:
        """Simulate samples ``k … k + samples − 1`` following the cycle's joints (and the
        last sample, holding them, when the drive ends there)."""
        end = min(k + samples, len(self.t) - 1)
        self.follow(k, *cycle.executed(end - k + 1))

    def follow(self, k: int, q: np.ndarray, rate: np.ndarray) -> None:
        """Simulate from sample ``k`` following the arm's angles ``q`` (S + 1, n) and rates
        (S + 1, n) on samples ``k … k + S`` (cubic Hermite between them; the last sample is
        the next start's, or held when the drive ends there)."""
        rig, n = self.rig, len(self.t)
        end = min(k + len(q) - 1, n - 1)
        q, rate = q[:end - k + 1], rate[:end - k + 1]
        self.q[k:end + 1] = q
        rows = np.arange(k, end + (1 if end == n - 1 else 0))  # the samples simulated
        if rig.fallen_at is not None or len(rows) == 0:
            return
        # the references at every simulation step of the cycle, evaluated at once
        times = (self.t[rows, None] + rig.h * np.arange(rig.substeps)[None, :]).ravel()
        ref = [self._vehicle(times), self._vehicle_d(times), self._vehicle_dd(times)]
        if len(q) > 1:
            arm = CubicHermiteSpline(self.t[k:end + 1], q, rate, axis=0)
            arm_ref = [arm(times, d) for d in range(3)]
        else:
            arm_ref = [np.repeat(q[:1], len(times), axis=0),
                       np.zeros((len(times), q.shape[1])), np.zeros((len(times), q.shape[1]))]
        if rows[-1] == n - 1:  # the last sample holds the last angles, at rest
            held = times >= self.t[-1]
            arm_ref[0][held], arm_ref[1][held], arm_ref[2][held] = self.q[-1], 0.0, 0.0
        r, rd, rdd = (np.hstack([v, a]) for v, a in zip(ref, arm_ref, strict=True))
        with collected_warnings():
            self._step(rows, r, rd, rdd)

    def _step(self, rows: np.ndarray, r: np.ndarray, rd: np.ndarray, rdd: np.ndarray) -> None:
        """Follow the references ``(r, ṙ, r̈)`` (S · substeps, 3 + n) over samples ``rows``
        (S,), recording each sample at its first step."""
        rig = self.rig
        for i in range(len(r)):  # the simulation is sequential by nature
            j, s = rows[i // rig.substeps], i % rig.substeps
            rig.control(r[i], rd[i], rdd[i])
            if self._force is not None:
                rig.apply_force(self._force[j])
            state = rig.data.qpos.copy()
            rig.step()
            if s == 0:
                rig.record(j, state, r[i])
                if rig.fallen_at is not None:
                    return

    def executed_q(self) -> np.ndarray:
        """(N, n): the arm's joints as simulated at each sample [rad or m] (held from a fall
        on): the executed motion, whose commanded references jump by the tracking error
        (~1e-4 rad) where each cycle starts again from the measured state."""
        self.rig.end()
        return self.rig.joints[:, 3:].copy()

    def verification(self, result: OnlineResult) -> Verification:
        """The closed loop judged as ``ballast verify`` judges a replay, the frozen arm
        replayed beside it."""
        plan = result.plan
        compensated = measured_replay(self.rig, self.t, self.support)
        frozen_q = np.broadcast_to(self.robot.q0, self.q.shape)
        frozen = replay(self.robot, self.support, self.t, self.pose, frozen_q,
                        force=self._force, terrain=self.terrain)
        loads = None if plan.measures is None else plan.measures.loads
        loads_free = None if plan.measures_free is None else plan.measures_free.loads
        return Verification(scenario_name=self.scenario.name, t=self.t, zmp_free=plan.zmp_free,
                            zmp=plan.zmp, frozen=frozen, compensated=compensated,
                            regions=plan.regions, push=None, support=self.support,
                            task=plan.task, loads=loads, loads_free=loads_free)
