"""Write lane-change-bag's drive: a lane change recorded as a ROS 2 bag by ballast's export.

The paper's robot of ``bend`` drives a 1 m lane change (``kind = "path"``, planned at
``STEP``); ``ballast export --rate RATE --topics /odom`` writes its odometry as a rosbag2
folder, and the folder's MCAP file becomes the built-in ``lane-change-drive.mcap``.
Run: ``python docs/make_lane_change_bag.py``.
"""

from __future__ import annotations

import shutil
import tempfile
import tomllib
from importlib import resources
from pathlib import Path

from ballast import plan
from ballast.output.io import write_plan
from ballast.ros.bag_writer import export_plan
from ballast.validation import scenario_from_dict

STEP = 0.01  # [s] the recorded plan's step
RATE = 50.0  # [Hz] of /odom: a mobile base's usual odometry rate
MOTION = {
    "kind": "path",
    "waypoints": [[0.0, 0.0], [2.0, 0.0], [3.5, 1.0], [5.5, 1.0]],  # [m]: 1 m to the left
    "corner_radius": 1.5, "max_speed": 1.5, "max_accel": 1.5, "max_jerk": 6.0,
    "max_lateral_accel": 2.0,
}


def main() -> None:
    folder = Path(str(resources.files("ballast.scenario").joinpath("builtin")))
    data = tomllib.loads((folder / "bend.toml").read_text())
    data |= {"name": "lane-change", "motion": MOTION}
    data["solver"] = data["solver"] | {"dt": STEP}
    with tempfile.TemporaryDirectory() as tmp:
        run = write_plan(plan(scenario_from_dict(data, "lane-change")), Path(tmp) / "run",
                         figures=False)
        bag = export_plan(run, fmt="mcap", rate=RATE, topics=("/odom",))
        shutil.copyfile(next(bag.glob("*.mcap")), folder / "lane-change-drive.mcap")


if __name__ == "__main__":
    main()
