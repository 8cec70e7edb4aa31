"""The two large messages of the node's loop in their wire format (CDR, little endian).

A drive ahead at the plan's ``dt`` is a ``nav_msgs/Path`` of ~1600 poses, and each cycle's
``trajectory_msgs/JointTrajectory`` carries a point per loop sample: as Python message
objects they cost 34 ms and 1 ms a cycle (rclpy's deserialisation builds one object per
pose). Here they are read and written with NumPy, a strided view over the poses, and
checked against rclpy's own serialisation in the tests.

XCDR1 rules: a 4-byte encapsulation header, then each primitive aligned to its size from
there; a string is its length with the NUL (uint32), its bytes and the NUL; a sequence is
its count (uint32), then its elements.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass

import numpy as np

__all__ = ["PathMessage", "WireError", "decode_path", "encode_path", "encode_trajectory",
           "path_count"]

_LE = b"\x00\x01\x00\x00"  # CDR, little endian


class WireError(ValueError):
    """A message that is not what its type says (truncated, a count beyond its bytes)."""


@dataclass(frozen=True)
class PathMessage:
    """A ``nav_msgs/Path`` as arrays.

    Attributes
    ----------
    stamp : int
        The path's header stamp [ns].
    frame : str
        Its header frame_id.
    t : (L,) int array
        Each pose's header stamp [ns].
    frames : set of str
        The poses' frame_ids.
    xyz : (L, 3) array
        Positions [m].
    quat : (L, 4) array
        Orientations x, y, z, w.
    """

    stamp: int
    frame: str
    t: np.ndarray
    frames: set
    xyz: np.ndarray
    quat: np.ndarray


def _align(offset: int, size: int) -> int:
    """``offset`` in the payload (after the 4-byte header) rounded up to ``size``."""
    rel = offset - 4
    return 4 + (rel + size - 1) // size * size


def _string(raw: bytes, offset: int) -> tuple[str, int]:
    name, offset, _ = _raw_string(raw, offset)
    return name, offset


def _raw_string(raw: bytes, offset: int) -> tuple[str, int, bytes]:
    """A string at ``offset``: its text, the offset after it, its bytes (without the NUL)."""
    offset = _align(offset, 4)
    if offset + 4 > len(raw):
        raise WireError("truncated before a string")
    (n,) = struct.unpack_from("<I", raw, offset)
    if n == 0 or offset + 4 + n > len(raw):
        raise WireError("a string runs past the message")
    data = bytes(raw[offset + 4:offset + 3 + n])
    return data.decode("utf-8", "replace"), offset + 4 + n, data


def path_count(raw: bytes) -> int:
    """The number of poses a serialised ``nav_msgs/Path`` declares (read before the rest)."""
    if len(raw) < 16 or raw[:4] != _LE:
        raise WireError("not a little-endian CDR message")
    _, offset = _string(raw, 12)
    offset = _align(offset, 4)
    if offset + 4 > len(raw):
        raise WireError("truncated before the poses")
    return int(struct.unpack_from("<I", raw, offset)[0])


def decode_path(raw: bytes, max_poses: int) -> PathMessage:
    """A serialised ``nav_msgs/Path`` (rclpy's raw subscription) as arrays.

    Raises
    ------
    WireError
        Malformed bytes, or more than ``max_poses`` poses (read from the count, before any
        pose is parsed).
    """
    count = path_count(raw)
    if count > max_poses:
        raise WireError(f"{count} poses, more than max_path_poses = {max_poses}")
    sec, nsec = struct.unpack_from("<iI", raw, 4)
    frame, offset = _string(raw, 12)
    offset = _align(offset, 4) + 4
    t = np.empty(count, dtype=np.int64)
    xyz, quat = np.empty((count, 3)), np.empty((count, 4))
    frames: set = set()
    if count == 0:
        return PathMessage(stamp=int(sec) * 1_000_000_000 + int(nsec), frame=frame, t=t,
                           frames=frames, xyz=xyz, quat=quat)
    offset, name, ns, pose, raw_name = _pose(raw, offset)  # the first pose, and its layout
    t[0], xyz[0], quat[0] = ns, pose[:3], pose[3:]
    frames.add(name)
    i = 1
    start = _align(offset, 4)
    size = _align(start + 12 + len(raw_name) + 1, 8) - start + 56
    rest = count - 1
    if rest and (start - 4) % 8 == 0 and start + rest * size <= len(raw):
        # the rest at once when they repeat the first's layout (its frame_id's length): a
        # pose then starts 8-aligned and has the same size
        block = np.frombuffer(raw, dtype=np.uint8, count=rest * size, offset=start)
        block = block.reshape(rest, size)
        lengths = block[:, 8:12].copy().view("<u4")[:, 0]
        same = (lengths == len(raw_name) + 1).all() and \
            (block[:, 12:12 + len(raw_name)] == np.frombuffer(raw_name, dtype=np.uint8)).all()
        if same:
            stamps = block[:, :8].copy().view("<i4")
            t[1:] = stamps[:, 0].astype(np.int64) * 1_000_000_000 + stamps[:, 1].view("<u4")
            values = block[:, size - 56:].copy().view("<f8")
            xyz[1:], quat[1:] = values[:, :3], values[:, 3:]
            i = count
    while i < count:  # otherwise one at a time (linear in the poses)
        offset, name, ns, pose, _ = _pose(raw, offset)
        t[i], xyz[i], quat[i] = ns, pose[:3], pose[3:]
        frames.add(name)
        i += 1
    return PathMessage(stamp=int(sec) * 1_000_000_000 + int(nsec), frame=frame, t=t,
                       frames=frames, xyz=xyz, quat=quat)


def _pose(raw: bytes, offset: int) -> tuple[int, str, int, np.ndarray, bytes]:
    """One PoseStamped: the offset after it, its frame_id, stamp [ns], 7 values, frame bytes."""
    offset = _align(offset, 4)
    if offset + 12 > len(raw):
        raise WireError("the poses run past the message")
    sec, nsec = struct.unpack_from("<iI", raw, offset)
    name, offset, data = _raw_string(raw, offset + 8)
    offset = _align(offset, 8)
    if offset + 56 > len(raw):
        raise WireError("the poses run past the message")
    pose = np.frombuffer(raw, dtype="<f8", count=7, offset=offset)
    return offset + 56, name, int(sec) * 1_000_000_000 + int(nsec), pose, data


def encode_trajectory(stamp: int, frame: str, names: list[str], from_start: np.ndarray,
                      q: np.ndarray, rate: np.ndarray, accel: np.ndarray) -> bytes:
    """A ``trajectory_msgs/JointTrajectory`` serialised.

    Parameters
    ----------
    stamp : int
        The header stamp [ns].
    frame : str
    names : list of str
        The n joint names.
    from_start : (P,) int array
        Each point's ``time_from_start`` [ns].
    q, rate, accel : (P, n) arrays
        Positions, velocities, accelerations (no efforts).
    """
    out = bytearray(_LE)
    out += struct.pack("<iI", stamp // 1_000_000_000, stamp % 1_000_000_000)

    def pad(size: int) -> None:
        out.extend(b"\x00" * (_align(len(out), size) - len(out)))

    def string(s: str) -> None:
        pad(4)
        b = s.encode()
        out.extend(struct.pack("<I", len(b) + 1) + b + b"\x00")

    string(frame)
    pad(4)
    out += struct.pack("<I", len(names))
    for name in names:
        string(name)
    pad(4)
    out += struct.pack("<I", len(q))
    n = q.shape[1] if q.ndim == 2 else 0
    if len(q) == 0:
        return bytes(out)

    def point(i: int) -> None:  # its layout depends on where it starts (4 or 8 aligned)
        for values in (q[i], rate[i], accel[i]):
            pad(4)
            out.extend(struct.pack("<I", n))
            if n:
                pad(8)
                out.extend(np.ascontiguousarray(values, dtype="<f8").tobytes())
        pad(4)
        out.extend(struct.pack("<I", 0))  # effort: none
        ns = int(from_start[i])
        out.extend(struct.pack("<iI", ns // 1_000_000_000, ns % 1_000_000_000))

    point(0)
    rest = len(q) - 1
    if rest and n:  # each later point starts 4 past an 8-aligned offset: one layout, one block
        size = 32 + 24 * n
        block = np.zeros((rest, size), dtype=np.uint8)
        count = np.frombuffer(struct.pack("<I", n), dtype=np.uint8)
        # (count at, values at): positions, velocities, accelerations; then the effort's
        # count (0) and time_from_start
        for at, start, values in ((0, 4, q), (4 + 8 * n, 12 + 8 * n, rate),
                                  (12 + 16 * n, 20 + 16 * n, accel)):
            block[:, at:at + 4] = count
            block[:, start:start + 8 * n] = np.ascontiguousarray(
                values[1:], dtype="<f8").view(np.uint8).reshape(rest, 8 * n)
        ns = np.asarray(from_start[1:], dtype=np.int64)
        stamps = np.column_stack([ns // 1_000_000_000, ns % 1_000_000_000]).astype("<u4")
        block[:, size - 8:] = stamps.view(np.uint8).reshape(rest, 8)
        out.extend(block.tobytes())
    else:
        for i in range(1, len(q)):
            point(i)
    return bytes(out)


def _pose_bytes(start: int, ns: int, frame: bytes, values: np.ndarray) -> bytes:
    """One PoseStamped starting at payload offset ``start`` (4-aligned)."""
    head = struct.pack("<iII", ns // 1_000_000_000, ns % 1_000_000_000, len(frame) + 1)
    head += frame + b"\x00"
    end = start + len(head)
    head += b"\x00" * (_align(end, 8) - end)
    return head + np.ascontiguousarray(values, dtype="<f8").tobytes()


def encode_path(stamp: int, frame: str, t: np.ndarray, pose: np.ndarray) -> bytes:
    """A ``nav_msgs/Path`` serialised: poses ``pose`` (L, 3) x, y [m], yaw [rad] stamped
    ``t`` (L,) [ns], all in ``frame`` (z 0, turning about z only)."""
    name = frame.encode()
    out = bytearray(_LE)
    out += struct.pack("<iII", stamp // 1_000_000_000, stamp % 1_000_000_000, len(name) + 1)
    out += name + b"\x00"
    out.extend(b"\x00" * (_align(len(out), 4) - len(out)))
    out += struct.pack("<I", len(t))
    values = np.zeros((len(t), 7))
    values[:, :2] = pose[:, :2]
    values[:, 5], values[:, 6] = np.sin(pose[:, 2] / 2), np.cos(pose[:, 2] / 2)
    if len(t) == 0:
        return bytes(out)
    out += _pose_bytes(len(out), int(t[0]), name, values[0])
    rest = len(t) - 1
    if rest:  # the others start 8-aligned, all of one size: one block
        head = 12 + len(name) + 1
        size = (head + 7) // 8 * 8 + 56
        block = np.zeros((rest, size), dtype=np.uint8)
        ns = np.asarray(t[1:], dtype=np.int64)
        stamps = np.column_stack([ns // 1_000_000_000, ns % 1_000_000_000]).astype("<i4")
        block[:, :8] = stamps.view(np.uint8).reshape(rest, 8)
        block[:, 8:12] = np.frombuffer(struct.pack("<I", len(name) + 1), dtype=np.uint8)
        block[:, 12:12 + len(name)] = np.frombuffer(name, dtype=np.uint8)
        block[:, size - 56:] = values[1:].astype("<f8").view(np.uint8).reshape(rest, 56)
        out += block.tobytes()
    return bytes(out)
