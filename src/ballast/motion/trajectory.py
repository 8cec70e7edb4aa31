"""Recorded vehicle trajectories: a CSV file with columns ``t, x, y, yaw`` [s, m, m, rad],
or a topic of a ROS bag (:mod:`ballast.motion.bag`, :doc:`/guide/bags`).

Any sample rate, uniform or not. The file must start and end at rest: ballast pads
``[solver] rest`` seconds of standstill before and after, holding the first and last
pose, and resamples with a C² spline (:func:`ballast.motion.motion_from_samples`).
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from .bag import read_if_bag

__all__ = ["REQUIRED_COLUMNS", "read_announced", "read_time_series", "read_trajectory"]

REQUIRED_COLUMNS = ("t", "x", "y", "yaw")
MIN_SAMPLES = 4
REST_SPEED = 0.01  # [m/s] and [rad/s]: slower than this at the ends counts as at rest


def read_time_series(path: str | Path, columns: tuple[str, ...], units: str) -> np.ndarray:
    """Read and check a CSV file of samples against time: the named ``columns`` (the
    first is ``t``, strictly increasing), at least ``MIN_SAMPLES`` rows, finite values.

    Returns
    -------
    (M, len(columns)) array

    Raises
    ------
    ValueError
        One line saying what is wrong with the file; ``units`` names the columns' units.
    """
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"file: {path} does not exist")
    try:
        with path.open(newline="") as fh:
            header = [h.strip() for h in next(csv.reader(fh), [])]
    except (OSError, UnicodeDecodeError) as exc:
        raise ValueError(f"file: cannot read {path} ({exc})") from None
    missing = [c for c in columns if c not in header]
    if missing:
        raise ValueError(f"file: {path.name} lacks column(s) {', '.join(missing)}; its header "
                         f"must name {', '.join(columns)} [{units}]")
    try:
        data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2,
                          usecols=[header.index(c) for c in columns])
    except ValueError as exc:
        raise ValueError(f"file: {path.name} has a value that is not a number ({exc})") from None
    if len(data) < MIN_SAMPLES:
        raise ValueError(f"file: {path.name} has {len(data)} samples; at least {MIN_SAMPLES} "
                         "are needed")
    if not np.all(np.isfinite(data)):
        row = int(np.flatnonzero(~np.isfinite(data).all(axis=1))[0])
        raise ValueError(f"file: {path.name} has NaN or inf on data row {row + 1}")
    dt = np.diff(data[:, 0])
    if np.any(dt <= 0.0):
        row = int(np.flatnonzero(dt <= 0.0)[0])
        raise ValueError(f"file: {path.name}: t must increase strictly (data rows {row + 1} and "
                         f"{row + 2}: {data[row, 0]} then {data[row + 1, 0]} s)")
    return data


def read_trajectory(path: str | Path, topic: str | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Read and check a trajectory file: a CSV file, or a bag's ``topic`` (default
    ``/odom``) of poses (:func:`ballast.motion.bag.read_pose_topic`).

    Returns
    -------
    t : (M,) array
        [s]
    pose : (M, 3) array
        x, y [m], yaw [rad].

    Raises
    ------
    ValueError
        One line saying what is wrong with the file.
    """
    path = Path(path)
    bag = read_if_bag(path, topic, default="/odom")
    if bag is not None:
        t, position, yaw = bag
        pose = np.column_stack([position[:, :2], yaw])
    else:
        data = read_time_series(path, REQUIRED_COLUMNS, "s, m, m, rad")
        t, pose = data[:, 0], data[:, 1:]
    for end, (i, j) in (("start", (0, 1)), ("end", (-2, -1))):
        rate = np.abs(pose[j] - pose[i]) / (t[j] - t[i])
        if np.hypot(rate[0], rate[1]) > REST_SPEED or rate[2] > REST_SPEED:
            raise ValueError(
                f"file: {path.name} is not at rest at its {end} (speed {np.hypot(*rate[:2]):.3g} "
                f"m/s, yaw rate {rate[2]:.3g} rad/s); record it from and to a standstill, "
                "ballast pads [solver] rest seconds of standstill around it")
    return t, pose


def read_announced(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """An announced drive (:doc:`/guide/online`, ``[online] announced``): a ``t, x, y, yaw`` CSV file on
    the plan's time axis, not necessarily at rest at its ends (a drive as a local planner
    announced it).

    Returns
    -------
    t : (M,) array
        [s]
    pose : (M, 3) array
        x, y [m], yaw [rad] (unwrapped).

    Raises
    ------
    ValueError
        One line saying what is wrong with the file.
    """
    data = read_time_series(path, REQUIRED_COLUMNS, "s, m, m, rad")
    return data[:, 0], np.column_stack([data[:, 1:3], np.unwrap(data[:, 3])])
