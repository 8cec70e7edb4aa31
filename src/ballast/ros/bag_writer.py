"""``ballast export`` (:doc:`/guide/bags`): a plan directory as a rosbag2 folder, or as the
``FollowJointTrajectory`` goal's YAML.

The bag holds, every message stamped (header and log time) ``start_time + t`` [ns]:

- once: ``/robot_description`` (std_msgs/String, :mod:`.description`), ``/tf_static``
  (the description's fixed joints), ``/support`` and ``/valid_region``
  (geometry_msgs/PolygonStamped in the base link), ``/joint_trajectory``
  (trajectory_msgs/JointTrajectory: every plan row of the ballast joints, velocities and
  accelerations by central differences of the plan, ``time_from_start = t``);
- at ``rate`` (plan rows ``1 / rate`` apart, and the last): ``/joint_states`` (every movable
  joint, the held ones at their posture, efforts where the plan has them), ``/odom``
  (``odom`` → the base link, the twist in the base link), ``/tf`` (``odom`` → base link and
  each movable joint's parent → child link, from :meth:`RobotModel.link_poses`), ``/zmp``,
  ``/zmp_free``, ``/zmp_target`` (geometry_msgs/PointStamped in the base link) and
  ``/stability_degree`` (std_msgs/Float64).

The tf tree is the description's, rooted at the base link (links above it hang from it,
so each frame has one parent). Serialisation and storage are rosbags'; the message
definitions are ROS 2 Jazzy's.
"""

from __future__ import annotations

import shutil
import tempfile
from pathlib import Path

import numpy as np

from ..exceptions import OutputError, ScenarioError
from ..motion.bag import require_rosbags
from ..stability.zmp import second_derivative

__all__ = ["DEFAULT_RATE", "FORMATS", "TOPICS", "BagRecorder", "export_plan", "trajectory_goal"]

DEFAULT_RATE = 100.0  # [Hz]
FORMATS = ("mcap", "sqlite3", "yaml")
TOPICS = ("/robot_description", "/tf_static", "/support", "/valid_region", "/joint_trajectory",
          "/joint_states", "/odom", "/tf", "/zmp", "/zmp_free", "/zmp_target", "/stability_degree")


class _Plan:
    """What a plan directory says, with the robot's model and its regions."""

    def __init__(self, run_dir: Path):
        from ..model import build_model
        from ..output.io import read_plan_directory
        from ..stability.build import build_regions
        from ..validation import scenario_from_dict

        if not (run_dir / "plan.csv").is_file() or not (run_dir / "summary.json").is_file():
            raise ScenarioError(f"{run_dir}: holds no plan (plan.csv and summary.json, as "
                                "`ballast plan --out` or `ballast estop --at` write them)")
        summary, cols = read_plan_directory(run_dir)
        self.scenario = scenario_from_dict(summary["scenario_spec"], f"{run_dir}/summary.json")
        self.model = model = build_model(self.scenario)
        self.cols = cols
        self.t = cols["t"]
        self.dt = float(np.median(np.diff(self.t)))
        missing = [f"q_{j}" for j in model.joint_names if f"q_{j}" not in cols]
        if missing:
            raise ScenarioError(f"{run_dir}/plan.csv lacks the columns {', '.join(missing)}")
        self.q = np.column_stack([cols[f"q_{j}"] for j in model.joint_names])
        self.qd = np.column_stack([cols.get(f"qd_{j}", g) for j, g in zip(
            model.joint_names, np.gradient(self.q, self.t, axis=0).T, strict=True)])
        self.qdd = second_derivative(self.q, self.dt)
        self.regions = build_regions(self.scenario, model)
        from .description import base_link

        self.base = base_link(self.scenario, model)

    def joint_state_names(self) -> list[str]:
        """Every movable joint: the ballast joints, then those held at their posture."""
        ballast = list(self.model.joint_names)
        return ballast + [j for j in self.model.posture if j not in ballast]

    def tf_edges(self) -> list[tuple[int, int, bool]]:
        """(parent, child, fixed) link indices, the description's tree rooted at the base."""
        links = self.model.links
        index = {link.name: i for i, link in enumerate(links)}
        neighbours: dict[int, list[tuple[int, bool]]] = {i: [] for i in range(len(links))}
        for i, link in enumerate(links):
            if link.parent is not None:
                p = index[link.parent]
                neighbours[p].append((i, link.fixed))
                neighbours[i].append((p, link.fixed))
        edges, seen, todo = [], {index[self.base]}, [index[self.base]]
        while todo:
            a = todo.pop(0)
            for b, fixed in neighbours[a]:
                if b not in seen:
                    seen.add(b)
                    todo.append(b)
                    edges.append((a, b, fixed))
        return edges


def _quaternions(rotation: np.ndarray) -> np.ndarray:
    """(..., 4) x, y, z, w of rotation matrices (..., 3, 3)."""
    from scipy.spatial.transform import Rotation

    shape = rotation.shape[:-2]
    return Rotation.from_matrix(rotation.reshape(-1, 3, 3)).as_quat().reshape(*shape, 4)


class _Messages:
    """The typestore's message classes, and the few composite ones ballast builds."""

    def __init__(self):
        from rosbags.typesys import Stores, get_typestore

        self.store = get_typestore(Stores.ROS2_JAZZY)
        t = self.store.types
        self.Time, self.Duration = t["builtin_interfaces/msg/Time"], t["builtin_interfaces/msg/Duration"]
        self.Header, self.String = t["std_msgs/msg/Header"], t["std_msgs/msg/String"]
        self.Float64 = t["std_msgs/msg/Float64"]
        self.Point, self.Point32 = t["geometry_msgs/msg/Point"], t["geometry_msgs/msg/Point32"]
        self.PointStamped = t["geometry_msgs/msg/PointStamped"]
        self.Polygon, self.PolygonStamped = (t["geometry_msgs/msg/Polygon"],
                                             t["geometry_msgs/msg/PolygonStamped"])
        self.Vector3, self.Quaternion = t["geometry_msgs/msg/Vector3"], t["geometry_msgs/msg/Quaternion"]
        self.Transform = t["geometry_msgs/msg/Transform"]
        self.TransformStamped = t["geometry_msgs/msg/TransformStamped"]
        self.TFMessage = t["tf2_msgs/msg/TFMessage"]
        self.Pose, self.PoseWithCovariance = (t["geometry_msgs/msg/Pose"],
                                              t["geometry_msgs/msg/PoseWithCovariance"])
        self.Twist, self.TwistWithCovariance = (t["geometry_msgs/msg/Twist"],
                                                t["geometry_msgs/msg/TwistWithCovariance"])
        self.Odometry = t["nav_msgs/msg/Odometry"]
        self.JointState = t["sensor_msgs/msg/JointState"]
        self.JointTrajectory = t["trajectory_msgs/msg/JointTrajectory"]
        self.JointTrajectoryPoint = t["trajectory_msgs/msg/JointTrajectoryPoint"]

    def header(self, ns: int, frame: str):
        return self.Header(stamp=self.Time(sec=int(ns // 1_000_000_000),
                                           nanosec=int(ns % 1_000_000_000)), frame_id=frame)

    def duration(self, seconds: float):
        ns = int(round(seconds * 1e9))
        return self.Duration(sec=int(ns // 1_000_000_000), nanosec=int(ns % 1_000_000_000))

    def transform(self, ns: int, parent: str, child: str, p: np.ndarray, quat: np.ndarray):
        return self.TransformStamped(
            header=self.header(ns, parent), child_frame_id=child,
            transform=self.Transform(translation=self.Vector3(x=p[0], y=p[1], z=p[2]),
                                     rotation=self.Quaternion(x=quat[0], y=quat[1], z=quat[2],
                                                              w=quat[3])))

    def polygon(self, ns: int, frame: str, vertices: np.ndarray):
        points = [self.Point32(x=float(x), y=float(y), z=0.0) for x, y in vertices]
        return self.PolygonStamped(header=self.header(ns, frame), polygon=self.Polygon(points=points))

    def point(self, ns: int, frame: str, xy: np.ndarray):
        return self.PointStamped(header=self.header(ns, frame),
                                 point=self.Point(x=float(xy[0]), y=float(xy[1]), z=0.0))


def _rows(t: np.ndarray, dt: float, rate: float) -> np.ndarray:
    """Plan rows ``1 / rate`` apart (at most every row), and the last."""
    step = max(1, int(round(1.0 / (rate * dt))))
    return np.unique(np.append(np.arange(0, len(t), step), len(t) - 1))


def _stamps(t: np.ndarray, start_time: int) -> np.ndarray:
    return start_time + np.round(t * 1e9).astype(np.int64)


def _relative(position, rotation, edges):
    """Each edge's child in its parent's frame: (N, E, 3) positions and (N, E, 3, 3) turns."""
    a = np.array([e[0] for e in edges], dtype=int)
    b = np.array([e[1] for e in edges], dtype=int)
    r_parent_t = np.swapaxes(rotation[:, a], -1, -2)
    rel_p = np.einsum("nerc,nec->ner", r_parent_t, position[:, b] - position[:, a])
    return rel_p, r_parent_t @ rotation[:, b]


def trajectory_goal(plan: _Plan) -> dict:
    """The ``control_msgs/action/FollowJointTrajectory`` goal: the whole plan."""
    points = [{"positions": plan.q[i].tolist(), "velocities": plan.qd[i].tolist(),
               "accelerations": plan.qdd[i].tolist(),
               "time_from_start": {"sec": int(ns // 1_000_000_000),
                                   "nanosec": int(ns % 1_000_000_000)}}
              for i, ns in enumerate(_stamps(plan.t, 0))]
    return {"trajectory": {"joint_names": list(plan.model.joint_names), "points": points}}


def _write_yaml(plan: _Plan, path: Path) -> None:
    import yaml

    dumper = getattr(yaml, "CSafeDumper", yaml.SafeDumper)
    with path.open("w") as fh:
        fh.write("# control_msgs/action/FollowJointTrajectory goal, written by ballast export\n")
        yaml.dump(trajectory_goal(plan), fh, Dumper=dumper, default_flow_style=None,
                  sort_keys=False, width=10_000)


def _write_bag(plan: _Plan, path: Path, storage: str, rate: float, start_time: int,
               topics: tuple[str, ...]) -> None:
    from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime
    from rosbags.rosbag2 import StoragePlugin, Writer

    msg = _Messages()
    store = msg.store
    never = QosTime(0, 0)
    latched = [Qos(QosHistory.KEEP_LAST, 1, QosReliability.RELIABLE, QosDurability.TRANSIENT_LOCAL,
                   never, never, QosLiveliness.AUTOMATIC, never, False)]
    model, base = plan.model, plan.base
    names = [link.name for link in model.links]
    edges = plan.tf_edges()
    rows = _rows(plan.t, plan.dt, rate)  # the links only where a message is (row 0 among them)
    rel_p, rel_r = _relative(*model.link_poses(model.forward(plan.q[rows])), edges)
    rel_q = _quaternions(rel_r)
    static_rows = [k for k, e in enumerate(edges) if e[2]]
    moving_rows = [k for k, e in enumerate(edges) if not e[2]]
    stamps = _stamps(plan.t, start_time)
    t0 = int(stamps[0])
    cols = plan.cols
    x, y, yaw = cols["x"], cols["y"], cols["yaw"]
    vx, vy, wz = (np.gradient(v, plan.t) for v in (x, y, yaw))
    forward = np.cos(yaw) * vx + np.sin(yaw) * vy  # the twist in the base link
    lateral = -np.sin(yaw) * vx + np.cos(yaw) * vy
    zero = np.zeros_like(yaw)  # the base turns about z only: (0, 0, sin ψ/2, cos ψ/2)
    base_quat = np.column_stack([zero, zero, np.sin(yaw / 2), np.cos(yaw / 2)])
    height = cols.get("ground_z", zero)
    if "pitch" in cols:  # on terrain (SPEC §18): Rz(yaw) Ry(pitch) Rx(roll), at ground_z
        from scipy.spatial.transform import Rotation

        base_quat = Rotation.from_euler(
            "ZYX", np.column_stack([yaw, cols["pitch"], cols["roll"]])).as_quat()
    js_names = plan.joint_state_names()
    n = model.n_joints
    held = np.array([model.posture[j] for j in js_names[n:]], dtype=float)
    efforts = None
    if all(f"effort_{j}" in cols for j in js_names):
        efforts = np.column_stack([cols[f"effort_{j}"] for j in js_names])
    zmp_topics = [(topic, np.column_stack([cols[f"{key}_x"], cols[f"{key}_y"]]))
                  for topic, key in (("/zmp", "zmp"), ("/zmp_free", "zmp_free"),
                                     ("/zmp_target", "zmp_target")) if f"{key}_x" in cols]

    plugin = StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3
    with Writer(path, version=9, storage_plugin=plugin) as writer:
        def connection(topic: str, msgtype: str, qos=()):
            if topic not in topics:
                return None
            return writer.add_connection(topic, msgtype, typestore=store, offered_qos_profiles=qos)

        def put(conn, ns: int, message) -> None:
            if conn is not None:
                writer.write(conn, int(ns), store.serialize_cdr(message, conn.msgtype))

        c_desc = connection("/robot_description", "std_msgs/msg/String", latched)
        c_static = connection("/tf_static", "tf2_msgs/msg/TFMessage", latched)
        c_support = connection("/support", "geometry_msgs/msg/PolygonStamped", latched)
        c_valid = connection("/valid_region", "geometry_msgs/msg/PolygonStamped", latched)
        c_traj = connection("/joint_trajectory", "trajectory_msgs/msg/JointTrajectory")
        c_js = connection("/joint_states", "sensor_msgs/msg/JointState")
        c_odom = connection("/odom", "nav_msgs/msg/Odometry")
        c_tf = connection("/tf", "tf2_msgs/msg/TFMessage")
        c_zmp = [(connection(topic, "geometry_msgs/msg/PointStamped"), xy) for topic, xy in zmp_topics]
        c_degree = connection("/stability_degree", "std_msgs/msg/Float64")

        from .description import robot_description

        put(c_desc, t0, msg.String(data=robot_description(plan.scenario, model)))
        put(c_static, t0, msg.TFMessage(transforms=[
            msg.transform(t0, names[edges[k][0]], names[edges[k][1]], rel_p[0, k], rel_q[0, k])
            for k in static_rows]))
        put(c_support, t0, msg.polygon(t0, base, plan.regions.stable.vertices))
        put(c_valid, t0, msg.polygon(t0, base, plan.regions.valid.vertices))
        put(c_traj, t0, msg.JointTrajectory(
            header=msg.header(t0, base), joint_names=list(model.joint_names),
            points=[msg.JointTrajectoryPoint(
                positions=plan.q[i], velocities=plan.qd[i], accelerations=plan.qdd[i],
                effort=np.empty(0), time_from_start=msg.duration(plan.t[i]))
                for i in range(len(plan.t))]))
        zeros = np.zeros(len(js_names) - n)
        for r, i in enumerate(rows):
            ns = int(stamps[i])
            put(c_js, ns, msg.JointState(
                header=msg.header(ns, base), name=js_names,
                position=np.concatenate([plan.q[i], held]),
                velocity=np.concatenate([plan.qd[i], zeros]),
                effort=efforts[i] if efforts is not None else np.empty(0)))
            pose = msg.Pose(position=msg.Point(x=x[i], y=y[i], z=float(height[i])),
                            orientation=msg.Quaternion(x=base_quat[i, 0], y=base_quat[i, 1],
                                                       z=base_quat[i, 2], w=base_quat[i, 3]))
            twist = msg.Twist(linear=msg.Vector3(x=forward[i], y=lateral[i], z=0.0),
                              angular=msg.Vector3(x=0.0, y=0.0, z=wz[i]))
            put(c_odom, ns, msg.Odometry(
                header=msg.header(ns, "odom"), child_frame_id=base,
                pose=msg.PoseWithCovariance(pose=pose, covariance=np.zeros(36)),
                twist=msg.TwistWithCovariance(twist=twist, covariance=np.zeros(36))))
            put(c_tf, ns, msg.TFMessage(transforms=[
                msg.transform(ns, "odom", base, np.array([x[i], y[i], height[i]]),
                              base_quat[i]),
                *(msg.transform(ns, names[edges[k][0]], names[edges[k][1]], rel_p[r, k],
                                rel_q[r, k]) for k in moving_rows)]))
            for conn, xy in c_zmp:
                put(conn, ns, msg.point(ns, base, xy[i]))
            put(c_degree, ns, msg.Float64(data=float(cols["degree"][i])))


class BagRecorder:
    """Messages as they crossed the wire (CDR bytes, as rclpy serialises them) into a rosbag2
    folder, with ``ballast export``'s writer (rosbags, ROS 2 Jazzy's definitions).

    Parameters
    ----------
    path : path
        The bag folder to create (it must not exist).
    storage : str
        ``"mcap"`` or ``"sqlite3"``.
    """

    def __init__(self, path: str | Path, storage: str = "mcap"):
        require_rosbags()
        from rosbags.rosbag2 import StoragePlugin, Writer
        from rosbags.typesys import Stores, get_typestore

        self.path = Path(path)
        self._store = get_typestore(Stores.ROS2_JAZZY)
        plugin = StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3
        self._writer = Writer(self.path, version=9, storage_plugin=plugin)
        self._writer.open()
        self._connections: dict = {}
        self.counts: dict[str, int] = {}

    def write(self, topic: str, msgtype: str, ns: int, raw: bytes) -> None:
        """One message: its topic, type (``pkg/msg/Name``), log time [ns] and CDR bytes."""
        conn = self._connections.get(topic)
        if conn is None:
            conn = self._connections[topic] = self._writer.add_connection(
                topic, msgtype, typestore=self._store)
        self._writer.write(conn, int(ns), bytes(raw))
        self.counts[topic] = self.counts.get(topic, 0) + 1

    def close(self) -> None:
        """Write the bag's index and metadata.yaml."""
        self._writer.close()


def export_plan(run_dir: str | Path, out: str | Path | None = None, *, fmt: str = "mcap",
                rate: float = DEFAULT_RATE, start_time: int = 0,
                topics: tuple[str, ...] | None = None) -> Path:
    """Write a plan directory as a rosbag2 folder (``mcap``, ``sqlite3``) or the
    FollowJointTrajectory goal's YAML (``yaml``).

    Parameters
    ----------
    run_dir : path
        A plan directory (``plan.csv``, ``summary.json``): any level, or an e-stop
        response's (``ballast estop --at``, ``worst/<response>/``).
    out : path, optional
        The bag folder, default ``RUN_DIR/bag``, replaced if it exists; for ``yaml``
        the file, default ``RUN_DIR/trajectory.yaml``.
    fmt : {"mcap", "sqlite3", "yaml"}
    rate : float
        [Hz] of the sampled topics, at most the plan's own.
    start_time : int
        [ns] the first message's stamp.
    topics : tuple of str, optional
        Only these of :data:`TOPICS` (default: all).

    Returns
    -------
    Path
        What was written. Nothing is left half-written: the folder is written beside its
        place and renamed into it.

    Raises
    ------
    ScenarioError
        A directory without a plan, a format or rate not allowed.
    """
    require_rosbags()
    run_dir = Path(run_dir)
    if fmt not in FORMATS:
        raise ScenarioError(f"--format {fmt}: allowed are {', '.join(FORMATS)}")
    if not rate > 0.0:
        raise ScenarioError(f"--rate {rate}: must be a positive rate [Hz]")
    topics = TOPICS if topics is None else tuple(topics)
    unknown = [t for t in topics if t not in TOPICS]
    if unknown or not topics:
        raise ScenarioError(f"--topics {','.join(unknown)}: allowed are {', '.join(TOPICS)}")
    if start_time < 0:
        raise ScenarioError(f"--start-time {start_time}: must be ≥ 0 ns")
    if not run_dir.is_dir():
        raise ScenarioError(f"{run_dir}: no such plan directory")
    plan = _Plan(run_dir)
    if fmt == "yaml":
        path = Path(out) if out is not None else run_dir / "trajectory.yaml"
        if path.is_dir():
            raise OutputError(f"--out {path}: is a directory; give the YAML file's path")
        staging = path.with_name(f".{path.name}.partial")
        try:
            _write_yaml(plan, staging)
            staging.replace(path)
        except OSError as exc:
            staging.unlink(missing_ok=True)
            raise OutputError(f"--out {path}: cannot write ({exc})") from None
        return path
    path = Path(out) if out is not None else run_dir / "bag"
    if path.exists() and not path.is_dir():
        raise OutputError(f"--out {path}: is a file; give a directory for the bag")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        staging_dir = Path(tempfile.mkdtemp(prefix=f".{path.name}.", dir=path.parent))
    except OSError as exc:
        raise OutputError(f"--out {path}: cannot create ({exc.strerror})") from None
    staging = staging_dir / path.name
    try:
        _write_bag(plan, staging, fmt, rate, start_time, topics)
        if path.exists():
            shutil.rmtree(path)
        staging.rename(path)
    except OSError as exc:
        raise OutputError(f"--out {path}: cannot write the bag ({exc})") from None
    finally:
        shutil.rmtree(staging_dir, ignore_errors=True)
    return path
