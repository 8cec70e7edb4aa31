"""MuJoCo as the plant of the online control loop (``ballast online --verify``, SPEC §16).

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
from ..planner.problem import Drive, Setting, build_drive, build_setting
from ..scenario import Scenario
from . import require_mujoco
from .replay import _MESSAGES, measured_replay, precursor_time, replay, settle
from .rig import Rig
from .verify import Verification, _endpoint_force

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
        self._force = _endpoint_force(scenario, self.robot, self.t, self.pose,
                                      np.broadcast_to(self.robot.q0, self.q.shape))
        self._mujoco = require_mujoco()
        self._previous = self._mujoco.get_mju_user_warning()
        _MESSAGES.clear()
        self._mujoco.set_mju_user_warning(lambda text: _MESSAGES.append(str(text).strip()))
        self._done = False
        try:
            self.rig = Rig(self.robot, self.support, self.dt, n, _MESSAGES)
            r0 = np.concatenate([self.pose[0], self.robot.q0])
            rd0 = np.concatenate([self._vehicle_d(self.t[0]), np.zeros_like(self.robot.q0)])
            settle(self.rig, r0, rd0, precursor_time(self.robot),
                   None if self._force is None else self._force[0])
        except BaseException:
            self.close()
            raise

    def __enter__(self) -> MujocoPlant:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    @classmethod
    def for_scenario(cls, scenario: Scenario) -> MujocoPlant:
        """The plant of a scenario's executed drive."""
        setting = build_setting(scenario)
        return cls(scenario, setting, build_drive(scenario, setting))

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
        n = len(self.t)
        end = min(k + samples, n - 1)
        take = end - k + 1
        q, rate = cycle.executed(take)
        self.q[k:end + 1] = q
        tau = self.t[k:end + 1] - self.t[k]
        arm = CubicHermiteSpline(tau, q, rate, axis=0) if take > 1 else None
        last = end == n - 1
        for j in range(k, end + (1 if last else 0)):
            self._sample(j, arm, self.t[j] - self.t[k])

    def _sample(self, j: int, arm: CubicHermiteSpline | None, offset: float) -> None:
        rig = self.rig
        if self._done or rig.fallen_at is not None:
            return
        h = rig.h
        for s in range(rig.substeps):
            time = self.t[j] + s * h
            if arm is None or j == len(self.t) - 1:
                qa, qd, qdd = self.q[j], np.zeros_like(self.q[j]), np.zeros_like(self.q[j])
            else:
                x = offset + s * h
                qa, qd, qdd = arm(x), arm(x, 1), arm(x, 2)
            r = np.concatenate([self._vehicle(time), qa])
            rd = np.concatenate([self._vehicle_d(time), qd])
            rdd = np.concatenate([self._vehicle_dd(time), qdd])
            rig.control(r, rd, rdd)
            if self._force is not None:
                rig.apply_force(self._force[j])
            state = rig.data.qpos.copy()
            rig.step()
            if s == 0:
                rig.record(j, state, r)
                if rig.fallen_at is not None:
                    return

    def executed_q(self) -> np.ndarray:
        """(N, n): the arm's joints as simulated at each sample [rad or m] (held from a fall
        on): the executed motion, whose commanded references jump by the tracking error
        (~1e-4 rad) where each cycle starts again from the measured state."""
        self._release()
        self.rig.end()
        return self.rig.joints[:, 3:].copy()

    def close(self) -> None:
        """Give MuJoCo's warnings back to whoever had them (idempotent)."""
        self._release()

    def _release(self) -> None:
        if not self._done:
            self._done = True
            self._mujoco.set_mju_user_warning(self._previous)

    def verification(self, result: OnlineResult) -> Verification:
        """The closed loop judged as ``ballast verify`` judges a replay, the frozen arm
        replayed beside it."""
        self._release()
        plan = result.plan
        compensated = measured_replay(self.rig, self.t, self.support)
        frozen_q = np.broadcast_to(self.robot.q0, self.q.shape)
        frozen = replay(self.robot, self.support, self.t, self.pose, frozen_q,
                        force=self._force)
        loads = None if plan.measures is None else plan.measures.loads
        loads_free = None if plan.measures_free is None else plan.measures_free.loads
        return Verification(scenario_name=self.scenario.name, t=self.t, zmp_free=plan.zmp_free,
                            zmp=plan.zmp, frozen=frozen, compensated=compensated,
                            regions=plan.regions, push=None, support=self.support,
                            task=plan.task, loads=loads, loads_free=loads_free)
