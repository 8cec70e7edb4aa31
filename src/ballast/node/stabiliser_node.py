"""``ballast node``: the online stabiliser as a ROS 2 node (:doc:`/guide/node`).

It listens to the robot's state (``/odom``, ``/joint_states``), the local planner's drive
ahead (``/ballast/drive_ahead``, a nav_msgs/Path whose pose stamps are the times) and the
e-stop (``/ballast/estop``), and commands the arm (``/arm_controller/joint_trajectory``)
every cycle; ``/ballast/stability`` says how it went, ``/ballast/markers`` shows it.

When a cycle runs
-----------------
Cycles are paced by ``rate`` and run on the plan's time grid, each on the odometry of its
time: a cycle runs when an odometry message arrives at least one period after the previous
cycle's, with joint states no older than it by more than half a period (else as soon as
those arrive). Its time ``t_k`` is the odometry's stamp rounded to the plan's ``dt``. A timer
at ``rate`` (the node's clock: ``/clock`` with ``use_sim_time``) is the watchdog.

What it commands
----------------
Each cycle the trajectory over the horizon, ``header.stamp = t_k``, one point every period
(the stabiliser's loop samples, where its joints are cubic between points: a joint
trajectory controller's cubic through positions and velocities reproduces them) and the
horizon's last, with positions, velocities and accelerations.

It fails safe (:doc:`/guide/node`): odometry or joint states older than ``stale_after`` on the
node's clock (by when they arrived), a drive ahead that does not cover the cycle's time, or
a message that fails its checks (:mod:`.inputs`), makes it hold the arm (one point at rest
where the arm was last told to be, stamped 0: start now) and report ERROR
naming the topic and what was wrong; it commands again once every input is good. A cycle
longer than the period is counted (``overruns``) and reported. An e-stop (``true``) makes
the next cycle the reactive response (:func:`ballast.estop.react` with no further latency:
the trigger is that cycle's time, the brake from there, the arm from its measured state),
and the cycles after it publish the rest of that response; ``false`` re-arms the stabiliser.
"""

from __future__ import annotations

import gc
import time
from dataclasses import dataclass

import numpy as np

from ..estop import Brake, react
from ..exceptions import ScenarioError
from ..levels import plan as plan_scenario
from ..online.loop import cycle_samples, horizon_samples
from ..online.stabiliser import ArmState, DriveAhead, OnlineStabiliser, VehicleState
from ..planner.problem import build_drive, build_setting
from ..ros.description import base_link
from ..scenario.schema import EStopSpec
from . import inputs
from .outgoing import ERROR, OK, WARN, diagnostics, markers
from .ros2 import require_rclpy
from .wire import WireError, decode_path, encode_trajectory

__all__ = ["TOPICS", "NodeSettings", "ParameterError", "StabiliserNode", "number_parameter",
           "run_node"]

TOPICS = {  # parameter → (default name, type)
    "odom_topic": ("/odom", "nav_msgs/msg/Odometry"),
    "joint_states_topic": ("/joint_states", "sensor_msgs/msg/JointState"),
    "drive_ahead_topic": ("/ballast/drive_ahead", "nav_msgs/msg/Path"),
    "estop_topic": ("/ballast/estop", "std_msgs/msg/Bool"),
    "trajectory_topic": ("/arm_controller/joint_trajectory",
                         "trajectory_msgs/msg/JointTrajectory"),
    "stability_topic": ("/ballast/stability", "diagnostic_msgs/msg/DiagnosticArray"),
    "markers_topic": ("/ballast/markers", "visualization_msgs/msg/MarkerArray"),
}
STALE_AFTER = 0.25  # [s]
MAX_PATH_POSES = 100_000
START_TOLERANCE = 0.05  # [m] how far the drive ahead may start from the measured pose
START_YAW_TOLERANCE = 0.1  # [rad]
# [s] the graph's topics are checked against the node's until this long after the node was
# made. Fast DDS announces a new participant a few times, then every 3 s; when the first
# announcements go unanswered the peers meet at the next one (seen up to 2.9 s on a 2-core
# machine under load, where 1.5 s missed a topic of another type already on the graph).
DISCOVERY = 4.0


class ParameterError(ScenarioError):
    """A bad ROS parameter: one line naming it and what is allowed."""


@dataclass(frozen=True)
class NodeSettings:
    """The node's parameters, checked (:doc:`/guide/node`; names as the ROS parameters)."""

    horizon: float  # [s]
    rate: float  # [Hz]
    stale_after: float  # [s]
    topics: dict  # parameter → topic name
    joint_names: tuple  # the robot's joints, as /joint_states and the trajectory name them
    odom_frame: str
    base_frame: str
    time_origin: float  # [s] the ROS time of the scenario's t = 0
    max_path_poses: int
    start_tolerance: float  # [m]
    start_yaw_tolerance: float  # [rad]


def number_parameter(node, key: str, default: float) -> float:
    """A number parameter declared and read: an integer given (``horizon:=2``) is taken as
    a float.

    Raises
    ------
    ParameterError
        Anything but a number.
    """
    from rcl_interfaces.msg import ParameterDescriptor

    node.declare_parameter(key, default, ParameterDescriptor(dynamic_typing=True))
    value = node.get_parameter(key).value
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ParameterError(f"parameter {key}: must be a number, got {value!r}")
    return float(value)


def _declare(node, scenario, robot) -> NodeSettings:
    """Declare the parameters and check them (overrides from ``--ros-args -p``)."""
    from rclpy.exceptions import InvalidParameterTypeException
    from rclpy.validate_topic_name import validate_topic_name

    spec = scenario.online
    defaults = {"horizon": spec.horizon if spec is not None else 1.6,
                "rate": spec.rate if spec is not None else 100.0,
                "stale_after": STALE_AFTER, "time_origin": float("nan"),
                "start_tolerance": START_TOLERANCE, "start_yaw_tolerance": START_YAW_TOLERANCE,
                "max_path_poses": MAX_PATH_POSES, "joint_names": list(robot.joint_names),
                "odom_frame": "odom", "base_frame": base_link(scenario, robot)}
    defaults |= {key: name for key, (name, _) in TOPICS.items()}
    known = set(defaults) | {"use_sim_time"}
    overrides = getattr(node, "_parameter_overrides", {})
    unknown = sorted(set(overrides) - known - {k for k in overrides if k.startswith("qos_")})
    if unknown:
        raise ParameterError(f"parameter {unknown[0]}: not a parameter of ballast node (it has "
                             f"{', '.join(sorted(known))})")
    values = {}
    for key, default in defaults.items():
        if isinstance(default, float):
            values[key] = number_parameter(node, key, default)
            continue
        try:
            node.declare_parameter(key, default)
        except InvalidParameterTypeException as exc:
            raise ParameterError(f"parameter {key}: {exc}".replace("\n", " ")) from None
        value = node.get_parameter(key).value
        if type(value) is not type(default) and not (isinstance(default, list)
                                                     and isinstance(value, list | tuple)):
            raise ParameterError(f"parameter {key}: must be a {type(default).__name__}, got "
                                 f"{value!r}")
        values[key] = value
    dt = float(scenario.solver.dt)
    if not np.isfinite(values["horizon"]) or values["horizon"] < 2 * dt - 1e-12:
        raise ParameterError(f"parameter horizon: must be at least 2 samples, >= {2 * dt:g} s "
                             f"(dt = {dt:g} s), got {values['horizon']:g}")
    if not np.isfinite(values["rate"]) or not 0.0 < values["rate"] <= 1.0 / dt * (1 + 1e-9):
        raise ParameterError(f"parameter rate: must be > 0 and at most 1/dt = {1.0 / dt:g} Hz, "
                             f"got {values['rate']:g}")
    for key in ("stale_after", "start_tolerance", "start_yaw_tolerance"):
        if not (np.isfinite(values[key]) and values[key] > 0.0):
            raise ParameterError(f"parameter {key}: must be > 0, got {values[key]:g}")
    if values["max_path_poses"] < 2:
        raise ParameterError(f"parameter max_path_poses: must be >= 2, got "
                             f"{values['max_path_poses']}")
    names = tuple(values["joint_names"])
    if sorted(names) != sorted(robot.joint_names):
        raise ParameterError(f"parameter joint_names: {', '.join(names) or 'none'} are not the "
                             f"joints of {scenario.name}'s robot ({', '.join(robot.joint_names)})")
    topics = {}
    for key in TOPICS:
        name = values[key]
        try:
            validate_topic_name(name)
        except Exception as exc:  # rclpy's InvalidTopicNameException
            raise ParameterError(f"parameter {key}: {name!r} is not a topic name "
                                 f"({str(exc).splitlines()[0]})") from None
        topics[key] = name
    return NodeSettings(horizon=values["horizon"], rate=values["rate"],
                        stale_after=values["stale_after"], topics=topics, joint_names=names,
                        odom_frame=values["odom_frame"], base_frame=values["base_frame"],
                        time_origin=values["time_origin"],
                        max_path_poses=int(values["max_path_poses"]),
                        start_tolerance=values["start_tolerance"],
                        start_yaw_tolerance=values["start_yaw_tolerance"])


class StabiliserNode:
    """The node: its subscriptions, its cycles, its fail-safe (see the module's text).

    Parameters
    ----------
    scenario : Scenario
        Levels 1 and 2: the robot, its regions, the task and force on the scenario's time
        grid, the e-stop's brake.
    node : rclpy.node.Node
        The node to build on (parameters already overridden by ``--ros-args``).

    Raises
    ------
    ParameterError
        A bad parameter.
    """

    def __init__(self, scenario, node):
        if scenario.level == 3:
            raise ParameterError(f"{scenario.name}: task.frame: a world task derives its own "
                                 "drive (level 3); ballast node runs a given drive (levels 1, 2)")
        self._made = time.monotonic()  # the participant's age counts from here (DISCOVERY)
        self.scenario, self.node = scenario, node
        self.setting = build_setting(scenario)
        self.robot = robot = self.setting.robot
        self.settings = s = _declare(node, scenario, robot)
        self.dt = float(scenario.solver.dt)
        self.step_ns = int(round(self.dt * 1e9))
        self.origin = None if not np.isfinite(s.time_origin) else int(round(s.time_origin * 1e9))
        self.stride = cycle_samples(s.rate, self.dt)
        self.period = self.stride * self.dt
        self.samples = horizon_samples(s.horizon, self.dt)
        self.stabiliser = OnlineStabiliser(self.setting, self.period, preview=s.horizon)
        self._order = [robot.joint_names.index(n) for n in s.joint_names]  # robot → message
        self._drive = build_drive(scenario, self.setting)
        self._plan = None  # the scenario's offline plan, for the e-stop (made at start)
        stop = scenario.estop or EStopSpec()
        self.brake = Brake(stop.decel, stop.jerk)
        self.cycles = self.overruns = 0
        self.seconds: list[float] = []
        self.faults: dict[str, str] = {}  # topic → what was wrong (until a good message)
        self.held = False
        self._odom = self._joints = self._path = None
        self._received: dict[str, int] = {}  # topic → receipt time on the node's clock [ns]
        self._last_k: int | None = None
        self._estop = None  # "pending" from the message to the next cycle, then the reactive Response
        self._status = (OK, "waiting for the first inputs", {})
        self._commanded = None  # (times [ns] (P,), joints (P, n)) of the last trajectory

    # -- start -------------------------------------------------------------------------------

    def start(self) -> None:
        """Warm up (one cycle at rest, the offline plan for the e-stop), check the topics'
        types in the graph, then subscribe and publish."""
        from diagnostic_msgs.msg import DiagnosticArray
        from nav_msgs.msg import Odometry, Path
        from sensor_msgs.msg import JointState
        from std_msgs.msg import Bool
        from trajectory_msgs.msg import JointTrajectory
        from visualization_msgs.msg import MarkerArray

        self._warm_up()
        self._plan = plan_scenario(self.scenario)
        while True:  # what discovery has found by DISCOVERY s after the node was made
            self.check_graph()
            if time.monotonic() - self._made > DISCOVERY:
                break
            time.sleep(0.1)
        node, t = self.node, self.settings.topics
        self.pub_trajectory = node.create_publisher(JointTrajectory, t["trajectory_topic"], 10)
        self.pub_stability = node.create_publisher(DiagnosticArray, t["stability_topic"], 10)
        self.pub_markers = node.create_publisher(MarkerArray, t["markers_topic"], 10)
        node.create_subscription(Odometry, t["odom_topic"], self._on_odometry, 10)
        node.create_subscription(JointState, t["joint_states_topic"], self._on_joints, 10)
        node.create_subscription(Path, t["drive_ahead_topic"], self._on_path, 10, raw=True)
        node.create_subscription(Bool, t["estop_topic"], self._on_estop, 10)
        self.timer = node.create_timer(self.period, self._on_timer)
        gc.collect()  # what start made, out of the collector's way: a full collection of the
        gc.freeze()  # imported libraries' objects took up to a few ms in a cycle
        node.get_logger().info(
            f"ballast node: {self.scenario.name}, H = {self.settings.horizon:g} s, "
            f"{self.settings.rate:g} Hz; listening on {t['odom_topic']}, "
            f"{t['joint_states_topic']}, {t['drive_ahead_topic']}, {t['estop_topic']}")

    def _warm_up(self) -> None:
        """One cycle standing still at the initial posture (compiles what the cycle needs),
        forgotten after."""
        zero = np.zeros(3)
        pose = np.zeros((self.samples + 1, 3))
        self.stabiliser.cycle(VehicleState(zero, zero, zero),
                              ArmState(self.robot.q0.copy(), np.zeros(self.robot.n_joints)),
                              DriveAhead(t=self.dt * np.arange(self.samples + 1), pose=pose))
        self.stabiliser.reset()

    def check_graph(self) -> None:
        """Each topic already in the graph must carry the type the node needs.

        Raises
        ------
        ParameterError
        """
        seen = dict(self.node.get_topic_names_and_types())
        for key, (_, kind) in TOPICS.items():
            name = self.settings.topics[key]
            types = seen.get(name)
            if types and kind not in types:
                raise ParameterError(f"parameter {key}: {name} carries {', '.join(types)}; "
                                     f"ballast node needs {kind}")

    # -- inputs ------------------------------------------------------------------------------

    def _now(self) -> int:
        return self.node.get_clock().now().nanoseconds

    def _take(self, key: str, read):
        """Run a reader; a failure is the topic's fault (hold, ERROR) until its next good
        message, and the topic's history forgotten (its next stamp is taken afresh)."""
        topic = self.settings.topics[key]
        try:
            value = read(topic)
        except Exception as exc:  # noqa: BLE001 - untrusted input: any failure is its fault
            what = str(exc) if isinstance(exc, inputs.InputError) else f"{topic}: {exc}" \
                if isinstance(exc, WireError) else f"{topic}: unreadable ({type(exc).__name__}: {exc})"
            self.faults[key] = what
            self._forget(key)
            self._hold(what)
            return None
        self.faults.pop(key, None)
        self._received[key] = self._now()
        return value

    def _forget(self, key: str) -> None:
        if key == "odom_topic":  # its next stamp is taken afresh: a restarted clock too
            self._odom = None
            self._last_k = None
        elif key == "joint_states_topic":
            self._joints = None
        else:
            self._path = None

    def _on_odometry(self, msg) -> None:
        s = self.settings
        before = None if self._odom is None else self._odom.stamp
        reading = self._take("odom_topic", lambda topic: inputs.odometry(
            msg, topic, s.odom_frame, s.base_frame, before))
        if reading is None:
            return
        if self.origin is None:
            self._set_origin(reading.stamp)
        self._odom = reading
        self._maybe_cycle()

    def _on_joints(self, msg) -> None:
        before = self._joints
        reading = self._take("joint_states_topic", lambda topic: inputs.joint_state(
            msg, topic, self.robot.joint_names, before, self.period))
        if reading is not None:
            self._joints = reading
            self._maybe_cycle()

    def _set_origin(self, stamp: int) -> None:
        """``time_origin`` left unset: 0 when the first odometry's stamp [ns] lies on the
        scenario's drive (stamps in the scenario's time, or a simulated clock), else that
        stamp (stamps on the robot's clock: the drive starts with the first odometry)."""
        end = int(round(float(self._drive.motion.t[-1]) * 1e9))
        self.origin = 0 if 0 <= stamp <= end else stamp
        self.node.get_logger().info(f"ballast node: time_origin {self.origin * 1e-9:.9f} s (the "
                                    "ROS time of the scenario's t = 0)")

    def _on_path(self, raw: bytes) -> None:
        s = self.settings
        before = None if self._path is None else self._path.stamp
        reading = self._take("drive_ahead_topic", lambda topic: inputs.path(
            decode_path(raw, s.max_path_poses), topic, s.odom_frame, before))
        if reading is not None:
            self._path = reading
            self._maybe_cycle()

    def _on_estop(self, msg) -> None:
        if msg.data and self._estop is None:
            self._estop = "pending"  # the next cycle reacts
        elif not msg.data and self._estop is not None:
            self._estop = None
            self.stabiliser.reset()

    def _on_timer(self) -> None:
        problem = self._problem(path=self._estop is None)
        if problem is not None:
            self._hold(problem)
        else:
            self._maybe_cycle()
            self._publish_status()

    def _problem(self, path: bool = True) -> str | None:
        """Why the node cannot command now (a fault, a missing or stale input), or None;
        ``path``: the drive ahead counts."""
        faults = [v for k, v in self.faults.items() if path or k != "drive_ahead_topic"]
        if faults:
            return faults[0]
        now = self._now()
        for key in ("odom_topic", "joint_states_topic", "drive_ahead_topic"):
            topic = self.settings.topics[key]
            if key == "drive_ahead_topic" and not path:
                continue
            if key not in self._received:
                return f"{topic}: nothing received yet"
            if key == "drive_ahead_topic":  # judged by what it covers, at each cycle
                continue
            age = (now - self._received[key]) * 1e-9
            if age > self.settings.stale_after:
                return (f"{topic}: stale, the last message {age:.3f} s ago (stale_after = "
                        f"{self.settings.stale_after:g} s)")
        return None

    # -- cycles ------------------------------------------------------------------------------

    def _maybe_cycle(self) -> None:
        odom, joints = self._odom, self._joints
        reacting = self._estop is not None  # the reactive response needs no drive ahead
        if odom is None or joints is None or (self._path is None and not reacting) \
                or self._problem(path=not reacting) is not None or self.origin is None:
            return
        k = int(round((odom.stamp - self.origin) / self.step_ns))
        if self._last_k is not None and k < self._last_k + self.stride:
            return  # at most one cycle a period
        if joints.stamp < odom.stamp - self.step_ns * self.stride // 2:
            return  # the arm's state of this time is still on its way
        try:
            self._cycle(k)
        except Exception as exc:  # noqa: BLE001 - whatever went wrong, the node holds and says
            self.node.get_logger().error(f"ballast node: the cycle at t_k = {k * self.dt:.3f} s "
                                         f"failed: {type(exc).__name__}: {exc}")
            self._hold(f"the cycle failed ({type(exc).__name__}: {exc})")

    def _cycle(self, k: int) -> None:
        started = time.perf_counter()
        self._last_k = k
        if self._estop == "pending":
            self._react(k, started)
            return
        if self._estop is not None:
            self._publish_reactive(k, started)
            return
        s = self.settings
        try:
            poses = inputs.drive_ahead(self._path, s.topics["drive_ahead_topic"], k=k,
                                       dt=self.dt, samples=self.samples, origin=self.origin,
                                       at=self._odom.pose, tolerance=s.start_tolerance,
                                       yaw_tolerance=s.start_yaw_tolerance)
        except inputs.InputError as exc:  # this cycle's drive ahead: hold, and try the next
            self._hold(str(exc))
            return
        if self.held:  # commanding again after a hold: the previous cycles were not executed
            self.stabiliser.reset()
            self.held = False
        ahead = self.drive_ahead(k, poses)
        cycle = self.stabiliser.cycle(self.vehicle(poses), self.arm(), ahead)
        if not all(np.isfinite(v).all() for v in (cycle.q, cycle.rate, cycle.accel)):
            self.stabiliser.reset()
            self._hold("the cycle's trajectory is not finite")
            return
        idx = self.knots(len(cycle.t))
        self._publish_trajectory(k, idx, cycle.q[idx], cycle.rate[idx], cycle.accel[idx])
        self._judge(k, started, cycle.zmp, cycle.t_loop)

    def vehicle(self, poses: np.ndarray) -> VehicleState:
        """The vehicle's state from the latest odometry and the cycle's drive ahead
        (:func:`.inputs.vehicle_state`)."""
        return VehicleState(*inputs.vehicle_state(self._odom, poses, self.dt))

    def arm(self) -> ArmState:
        """The arm's state from the latest joint states (the robot's joint order)."""
        return ArmState(self._joints.q.copy(), self._joints.rate.copy())

    def drive_ahead(self, k: int, poses: np.ndarray) -> DriveAhead:
        """The cycle's :class:`DriveAhead` at sample ``k``: the poses, and the scenario's task
        and force on the same samples of its time grid."""
        drive = self._drive
        rows = np.minimum(np.arange(k, k + self.samples + 1), len(drive.motion.t) - 1)
        rows = np.maximum(rows, 0)
        return DriveAhead(t=self.dt * np.arange(k, k + self.samples + 1), pose=poses,
                          task=None if drive.task is None else drive.task.at(rows),
                          force=None if drive.force is None else drive.force.at(rows))

    def knots(self, length: int) -> np.ndarray:
        """The samples a trajectory carries: one every period, and the horizon's last."""
        return np.unique(np.r_[np.arange(0, length, self.stride), length - 1])

    def _publish_trajectory(self, k, idx, q, rate, accel) -> None:
        self._commanded = (self.origin + k * self.step_ns + idx * self.step_ns, q)
        order = self._order
        raw = encode_trajectory(self.origin + k * self.step_ns, "", list(self.settings.joint_names),
                                idx * self.step_ns, q[:, order], rate[:, order],
                                accel[:, order])
        self.pub_trajectory.publish(raw)

    def _judge(self, k: int, started: float, zmp: np.ndarray, t_zmp: np.ndarray,
               extra: dict | None = None) -> None:
        seconds = time.perf_counter() - started
        self.cycles += 1
        self.seconds.append(seconds)
        overran = seconds > self.period
        self.overruns += int(overran)
        regions = self.setting.regions
        ahead = zmp[:-1] if len(zmp) > 2 else zmp
        finite = np.isfinite(ahead).all()
        degree = float(regions.degree(ahead).min()) if finite else float("nan")
        feasible = bool(finite and regions.valid.contains(ahead).all())
        if not finite or degree < 0.0:
            level, message = ERROR, ("no ZMP on the horizon" if not finite else
                                     f"the ZMP leaves the support polygon ahead (degree {degree:.3f})")
        elif not feasible or overran:
            level, message = WARN, ("the ZMP leaves the valid region ahead" if not feasible else
                                    f"cycle overran: {seconds * 1e3:.1f} ms > "
                                    f"{self.period * 1e3:g} ms")
        else:
            level, message = OK, "balancing"
        now = zmp[0] if len(zmp) else np.full(2, np.nan)
        after = zmp[1] if len(zmp) > 1 else now
        values = {"t": (self.origin + k * self.step_ns) * 1e-9, "degree": degree,
                  "zmp_x": float(now[0]), "zmp_y": float(now[1]),
                  "zmp_next_x": float(after[0]), "zmp_next_y": float(after[1]),
                  "zmp_next_t": float(t_zmp[1] if len(t_zmp) > 1 else t_zmp[0]),
                  "feasible": feasible, "cycle_seconds": seconds, "cycles": self.cycles,
                  "overruns": self.overruns, "estop": self._estop is not None,
                  "held": False} | (extra or {})
        self._status = (level, message, values)
        self._publish_status(zmp_ahead=zmp)

    def _publish_status(self, zmp_ahead: np.ndarray | None = None) -> None:
        level, message, values = self._status
        stamp = self.node.get_clock().now().to_msg()
        self.pub_stability.publish(diagnostics(stamp, level, message, values, self.scenario.name))
        if zmp_ahead is not None or values.get("held"):
            now = None if values.get("held") else np.array([values["zmp_x"], values["zmp_y"]])
            regions = self.setting.regions
            self.pub_markers.publish(markers(
                stamp, self.settings.base_frame, now,
                np.empty((0, 2)) if zmp_ahead is None else zmp_ahead,
                regions.stable.vertices, regions.valid.vertices, level))

    def hold_position(self) -> np.ndarray:
        """Where the arm is told to stay (n,), the robot's joint order: the last trajectory
        commanded, at the latest odometry's time (within it), else the latest joint state's
        angles, else the initial posture."""
        if self._commanded is not None:
            times, q = self._commanded
            now = times[0] if self._odom is None else np.clip(self._odom.stamp, times[0],
                                                              times[-1])
            return np.array([np.interp(now, times, q[:, j]) for j in range(q.shape[1])])
        if self._joints is not None:
            return self._joints.q.copy()
        return self.robot.q0.copy()

    def _hold(self, why: str) -> None:
        """Hold the arm and report ERROR. The hold is one point, at rest, where the arm was
        last told to be, a period ahead, stamped 0 (a joint trajectory controller starts it
        now; ros2_controllers' JTC on Jazzy ignores an empty trajectory)."""
        from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

        if not hasattr(self, "pub_trajectory"):
            return
        q = self.hold_position()[self._order]
        point = JointTrajectoryPoint(positions=[float(v) for v in q],
                                     velocities=[0.0] * len(q), accelerations=[0.0] * len(q))
        ns = int(self.period * 1e9)
        point.time_from_start.sec, point.time_from_start.nanosec = ns // 10**9, ns % 10**9
        msg = JointTrajectory(joint_names=list(self.settings.joint_names), points=[point])
        self.pub_trajectory.publish(msg)
        self.held = True
        self._status = (ERROR, f"holding the arm: {why}",
                        {"held": True, "reason": why, "cycles": self.cycles,
                         "overruns": self.overruns, "estop": self._estop is not None})
        self._publish_status()

    # -- the e-stop --------------------------------------------------------------------------

    def _react(self, k: int, started: float) -> None:
        """The reactive response triggered at sample ``k`` (this cycle's) from the arm's
        measured state, published at once."""
        response = react(self._plan, k * self.dt, self.brake, latency=0.0,
                         arm=(self._joints.q, self._joints.rate))
        self._estop = response
        self._publish_reactive(k, started)

    def _publish_reactive(self, k: int, started: float) -> None:
        """The reactive response's joints from sample ``k`` (held at rest past its end)."""
        response = self._estop
        rows = np.clip(np.arange(k, k + self.samples + 1), 0, len(response.q) - 1)
        ahead = response.q[rows]
        rate = np.gradient(ahead, self.dt, axis=0)
        accel = np.gradient(rate, self.dt, axis=0)
        idx = self.knots(len(ahead))
        self._publish_trajectory(k, idx, ahead[idx], rate[idx], accel[idx])
        self._judge(k, started, response.zmp[rows[idx]], self.dt * (k + idx),
                    {"estop_trigger": response.t_trigger})


def _stop_on_signals() -> list:
    """SIGINT and SIGTERM stop the node, whatever this process inherited: a process started
    in the background of a shell without job control (``cmd &`` in a script, ``nohup``)
    inherits SIGINT ignored, and Python, and rclpy after it, leave it so; the node would then
    never stop on ``ros2 launch``'s or a supervisor's SIGINT. Returns the list a signal
    appends to; the spin loop, woken every 0.1 s, ends when it is not empty (shutting the
    context down from the handler raced the executor's wait set: RCLError)."""
    import signal

    stopped: list = []

    def stop(signum, frame):
        stopped.append(signum)

    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, stop)
    return stopped


def run_node(scenario, ros_args: list[str]) -> int:
    """Run ``ballast node`` until interrupted (SIGINT, SIGTERM). Returns the exit status.

    Raises
    ------
    ParameterError
        A bad parameter (exit 2 from the command line).
    """
    rclpy = require_rclpy()
    from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor

    context = rclpy.Context()
    rclpy.init(args=["ballast_node", "--ros-args", *ros_args] if ros_args else None,
               context=context)
    stopped = _stop_on_signals()
    node = None
    try:
        node = rclpy.create_node("ballast", context=context)
        ballast = StabiliserNode(scenario, node)
        ballast.start()
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        try:  # woken every 0.1 s: on sim time with no /clock nothing else would wake it
            while context.ok() and not stopped:
                executor.spin_once(timeout_sec=0.1)
        except (KeyboardInterrupt, ExternalShutdownException):
            pass
        seconds = np.array(ballast.seconds) if ballast.seconds else np.zeros(1)
        node.get_logger().info(
            f"ballast node: {ballast.cycles} cycles, {ballast.overruns} overran; cycle p50 "
            f"{np.percentile(seconds, 50) * 1e3:.2f} ms, p99 {np.percentile(seconds, 99) * 1e3:.2f} ms")
    finally:
        if node is not None:
            node.destroy_node()
        if context.ok():
            context.try_shutdown()
    return 0
