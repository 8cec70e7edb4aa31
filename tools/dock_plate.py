"""Write the dock-plate built-in's heightmap, ``src/ballast/scenario/builtin/dock-plate.npy``:
a 4 cm dock plate across the drive, reached over a 0.2 m chamfer (20 %), on a 2 cm grid
(rows along y, element [0, 0] at (−1, −0.6) m). Run once; the file is committed."""

from __future__ import annotations

from pathlib import Path

import numpy as np

RESOLUTION = 0.02  # [m]
ORIGIN = (-1.0, -0.6)  # [m]
STEP, CHAMFER, AT = 0.04, 0.2, 1.5  # [m] the plate's height, its chamfer's run, where it starts


def grid() -> np.ndarray:
    x = ORIGIN[0] + RESOLUTION * np.arange(301)  # to 5 m
    y = ORIGIN[1] + RESOLUTION * np.arange(61)  # to 0.6 m
    profile = STEP * np.clip((x - AT) / CHAMFER, 0.0, 1.0)
    return np.tile(profile, (len(y), 1)).astype(np.float32)


if __name__ == "__main__":
    out = Path(__file__).resolve().parents[1] / "src/ballast/scenario/builtin/dock-plate.npy"
    np.save(out, grid())
    print(f"wrote {out}")
