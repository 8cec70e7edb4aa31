"""Benchmark problems: a ZMP reference for the paper's robot, at any number of samples N.

Every problem is (robot, vehicle motion, ZMP target in O'), the input of ballast's
compensation; the vehicle is at rest at both ends and so is the target.

- ``paper``: the corrected ZMP of the ``paper`` scenario (the 3 m S-curve), sampled so
  that the horizon has N samples;
- ``step``: the vehicle parked, the ZMP stepped 4 cm forward for 2 s and back;
- ``random``: the vehicle parked, a random smooth ZMP profile (seeded) within ±4 cm x̄,
  ±3 cm ȳ around the static ZMP, over 20 s.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass
from importlib import resources

import numpy as np

import ballast
from ballast.model import RobotModel, build_model
from ballast.motion import VehicleMotion
from ballast.motion.build import build_motion
from ballast.stability.build import build_regions
from ballast.stability.potential import correct_zmp
from ballast.stability.zmp import zmp_vehicle_frame

__all__ = ["Problem", "make_problem"]


@dataclass(frozen=True)
class Problem:
    name: str
    robot: RobotModel
    motion: VehicleMotion
    target: np.ndarray  # (N, 2) [m]

    @property
    def samples(self) -> int:
        return len(self.motion.t)


def _paper_dict() -> dict:
    return tomllib.loads(resources.files("ballast.scenario").joinpath("builtin", "paper.toml").read_text())


def _parked(robot: RobotModel, duration: float, n: int) -> tuple[VehicleMotion, np.ndarray]:
    t = np.linspace(0.0, duration, n)
    z2, z1 = np.zeros((n, 2)), np.zeros(n)
    motion = VehicleMotion(t=t, position=z2, velocity=z2, acceleration=z2, yaw=z1, yaw_rate=z1,
                           speed=z1, path_accel=z1, lateral_accel=z1, motion_start=0.0,
                           motion_end=duration)
    p = robot.forward(robot.q0[None]).particles[0]
    static = (robot.masses @ p)[:2] / robot.total_mass
    return motion, np.tile(static, (n, 1))


def make_problem(name: str, n: int) -> Problem:
    """The problem ``name`` with (about) ``n`` samples."""
    data = _paper_dict()
    if name == "paper":
        duration = 4.75  # [s] 2.75 s of motion and 1 s of rest each side
        data["solver"]["dt"] = duration / (n - 1)
        sc = ballast.scenario_from_dict(data)
        robot = build_model(sc)
        motion = build_motion(sc)
        p0 = robot.forward(robot.q0[None]).particles
        free = zmp_vehicle_frame(robot.masses, np.broadcast_to(p0, (len(motion.t), *p0.shape[1:])),
                                 motion.position, motion.yaw, motion.dt)
        target = correct_zmp(free, build_regions(sc, robot), sc.stability.step).target
        return Problem(name, robot, motion, target)
    robot = build_model(ballast.scenario_from_dict(data))
    if name == "step":
        motion, target = _parked(robot, 8.0, n)
        t = motion.t
        target[:, 0] += 0.04 * ((t >= 3.0) & (t < 5.0))
        return Problem(name, robot, motion, target)
    if name == "random":
        motion, target = _parked(robot, 20.0, n)
        t = motion.t
        rng = np.random.default_rng(20261212)
        freq = rng.uniform(0.05, 1.5, size=(24, 2))  # [Hz]
        phase = rng.uniform(0, 2 * np.pi, size=(24, 2))
        amp = rng.uniform(0.2, 1.0, size=(24, 2))
        wave = (amp[None] * np.sin(2 * np.pi * freq[None] * t[:, None, None] + phase[None])).sum(1)
        window = np.sin(np.pi * np.clip((t - 1.0) / 18.0, 0.0, 1.0)) ** 2  # rest at both ends
        wave *= window[:, None] / np.abs(wave * window[:, None]).max(axis=0)
        target += wave * np.array([0.04, 0.03])
        return Problem(name, robot, motion, target)
    raise ValueError(f"unknown problem {name!r}")
