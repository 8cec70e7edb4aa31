"""``make demo``'s closed loop (:doc:`/guide/node`): ``ballast node`` and ``ballast sim-robot`` as two
processes on this machine's ROS 2 graph, then what the bag holds.

    python tools/closed_loop.py late-brake --out runs/late-brake-node [--estop-at T]

The node runs on the simulated robot's clock (``use_sim_time``); it is stopped (SIGINT) when
the drive ends, or if the robot fails. Exit status: the simulated robot's.
"""

from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
from pathlib import Path


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario")
    parser.add_argument("--out", type=Path, required=True)
    parser.add_argument("--estop-at", type=float)
    args = parser.parse_args()
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    ballast = [sys.executable, "-m", "ballast"]
    node = subprocess.Popen([*ballast, "node", args.scenario, "--ros-args",
                             "-p", "use_sim_time:=true"], stderr=subprocess.PIPE, text=True)
    try:
        sim = [*ballast, "sim-robot", args.scenario, "--out", str(args.out)]
        if args.estop_at is not None:
            sim += ["--estop-at", str(args.estop_at)]
        code = subprocess.call(sim)
    finally:
        node.send_signal(signal.SIGINT)
        try:
            _, err = node.communicate(timeout=30)
        except subprocess.TimeoutExpired:
            node.kill()
            _, err = node.communicate()
    said = [line for line in err.splitlines() if "ballast node:" in line]
    print("\n".join(said[-1:]))  # the node's own count of cycles and overruns
    if node.returncode != 0:
        print(err, file=sys.stderr)
        return node.returncode or 1
    bag = args.out / "bag"
    if bag.is_dir():
        from rosbags.rosbag2 import Reader

        with Reader(bag) as reader:
            print(f"{bag}: {reader.message_count} messages, "
                  f"{reader.duration * 1e-9:.2f} s of the robot's clock")
            for conn in sorted(reader.connections, key=lambda c: c.topic):
                print(f"  {conn.topic:<36} {conn.msgtype:<40} {conn.msgcount}")
    return code


if __name__ == "__main__":
    sys.exit(main())
