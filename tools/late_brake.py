"""Write the built-in ``late-brake``'s announced drive (``late-brake-announced.csv``).

The executed drive is the scenario's own: the paper's robot speeds up to 2 m/s and brakes
at 4 m/s² to stop 4 m on. The local planner had announced a longer, gentler drive (8 m,
braking at 2 m/s², the same start): the two agree until the executed brake begins. The
file samples that announced drive every 10 ms on the plan's time axis; this prints the
brake's start and the ``reveal`` (0.5 s before it) written in ``late-brake.toml``.

    python tools/late_brake.py
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ballast.motion.build import build_motion
from ballast.validation import load_scenario

HERE = Path(__file__).resolve().parents[1] / "src" / "ballast" / "scenario" / "builtin"
NOTICE = 0.5  # [s] the brake is revealed this long before it begins
STEP = 0.01  # [s] the announced file's sample step


def main() -> None:
    executed = load_scenario("late-brake")
    motion = build_motion(executed)
    announced = executed.model_copy(update={"motion": executed.motion.model_copy(
        update={"goal": [8.0, 0.0], "max_decel": 2.0}), "online": None})
    other = build_motion(announced)
    braking = np.flatnonzero(motion.path_accel < -1e-6)
    start = float(motion.t[braking[0]]) - motion.dt
    t = np.arange(0.0, float(other.t[-1]) + 1e-9, STEP)
    pose = np.column_stack([np.interp(t, other.t, other.position[:, 0]),
                            np.interp(t, other.t, other.position[:, 1]),
                            np.interp(t, other.t, other.yaw)])
    path = HERE / "late-brake-announced.csv"
    np.savetxt(path, np.column_stack([t, pose]), delimiter=",", fmt="%.6f",
               header="t,x,y,yaw", comments="")
    print(f"wrote {path}; the brake begins at {start:.3f} s: reveal = {start - NOTICE:.3f}")


if __name__ == "__main__":
    main()
