"""Drives that change their mind (:doc:`/guide/online`): what the local planner has announced at each time.

A scenario's ``[motion]`` is the drive the vehicle executes. With ``[online] announced`` (a
``t, x, y, yaw`` file on the plan's time axis, the same times as ``plan.csv``'s ``t``) and
``reveal`` [s], the local planner announced that other drive first: a cycle at ``t_k <
reveal`` sees the announced poses ahead, and from ``reveal`` on the executed ones. The two
must agree up to ``reveal`` (the vehicle has driven what was announced until then).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.interpolate import CubicSpline

from ..exceptions import ScenarioError
from .profile import VehicleMotion

__all__ = ["AGREE_POSITION", "AGREE_YAW", "Announcements"]

AGREE_POSITION = 1e-3  # [m] the announced drive agrees with the executed one before reveal
AGREE_YAW = 1e-3  # [rad]


@dataclass(frozen=True)
class Announcements:
    """The drive as known at each time, on the executed drive's samples.

    Attributes
    ----------
    t : (N,) array
        [s] the executed drive's samples.
    executed : (N, 3) array
        Its poses x, y [m], yaw [rad].
    announced : (N, 3) array or None
        The announced drive's poses on the same samples (a C² spline through its file's
        samples, its first and last pose held outside them); None: the executed drive was
        announced all along.
    reveal : float
        [s] from this time on the announcements are the executed drive.
    """

    t: np.ndarray
    executed: np.ndarray
    announced: np.ndarray | None = None
    reveal: float = np.inf

    @classmethod
    def of(cls, motion: VehicleMotion, announced: tuple[np.ndarray, np.ndarray] | None = None,
           reveal: float | None = None, *, name: str = "scenario") -> Announcements:
        """The announcements of an executed ``motion``, given the announced drive's samples
        ``(t (M,), pose (M, 3))`` and ``reveal`` [s].

        Raises
        ------
        ScenarioError
            ``online.reveal`` outside the drive, or an announced drive that disagrees with
            the executed one before ``reveal``.
        """
        executed = np.column_stack([motion.position, motion.yaw])
        if announced is None:
            return cls(motion.t, executed)
        t_end = float(motion.t[-1])
        if reveal is None or not 0.0 < reveal < t_end:
            raise ScenarioError(f"{name}: online.reveal: must be inside the drive, (0, "
                                f"{t_end:.3f}) s, got {reveal}")
        t_a, pose_a = announced
        spline = CubicSpline(t_a, pose_a, axis=0)
        at = np.clip(motion.t, t_a[0], t_a[-1])
        poses = spline(at)
        before = motion.t <= reveal
        gap = np.hypot(*(poses[before, :2] - executed[before, :2]).T)
        turn = np.abs(poses[before, 2] - executed[before, 2])
        if gap.max() > AGREE_POSITION or turn.max() > AGREE_YAW:
            worst = int(np.argmax(gap)) if gap.max() > AGREE_POSITION else int(np.argmax(turn))
            raise ScenarioError(
                f"{name}: online.announced: the announced drive disagrees with the executed one "
                f"before reveal ({reveal:g} s): {gap[worst] * 1e3:.1f} mm and "
                f"{np.degrees(turn[worst]):.2f} deg apart at t = {motion.t[worst]:.3f} s "
                f"(allowed {AGREE_POSITION * 1e3:g} mm, {np.degrees(AGREE_YAW):.3f} deg); its "
                "times are the plan's (plan.csv's t)")
        return cls(motion.t, executed, poses, float(reveal))

    def ahead(self, k: int, samples: int) -> np.ndarray:
        """The poses (samples + 1, 3) from sample ``k`` on as announced at ``t[k]``: the
        announced drive before ``reveal``, the executed one from then on; past the drive's
        end its last pose held (the vehicle at rest)."""
        source = self.executed if self.announced is None or self.t[k] >= self.reveal \
            else self.announced
        rows = np.minimum(np.arange(k, k + samples + 1), len(self.t) - 1)
        return source[rows]
