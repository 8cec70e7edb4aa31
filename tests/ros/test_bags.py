"""ROS 2 bags (SPEC §15): plans out through `ballast export`, drives and tasks in.

What a bag holds is read back with rosbags and, for MCAP, with a second reader that
shares no code with it (the ``mcap`` package and mcap-ros2-support's decoder); the
values are compared with plan.csv's columns, and the kinematics with pinocchio's.
Bags "written by someone else" are written here with rosbags' own writer (rosbag2, ROS 1).
"""

from __future__ import annotations

import tomllib
from importlib import resources
from pathlib import Path

import numpy as np
import pytest

import ballast
from ballast.cli import main
from ballast.exceptions import ScenarioError
from ballast.model.packages import resolve_uri
from ballast.motion.build import build_motion
from ballast.output.io import read_plan_csv, write_plan

rosbags = pytest.importorskip("rosbags")
from rosbags.highlevel import AnyReader  # noqa: E402
from rosbags.rosbag2 import StoragePlugin, Writer  # noqa: E402
from rosbags.typesys import Stores, get_typestore  # noqa: E402

from ballast.ros.bag_writer import export_plan  # noqa: E402

STORE = get_typestore(Stores.ROS2_HUMBLE)  # another distribution's definitions than ballast's


def _builtin(name: str) -> dict:
    return tomllib.loads(resources.files("ballast.scenario").joinpath("builtin",
                                                                       f"{name}.toml").read_text())


def _messages(bag: Path) -> dict[str, list[tuple[int, object]]]:
    out: dict[str, list] = {}
    with AnyReader([bag]) as reader:
        for conn, stamp, raw in reader.messages():
            out.setdefault(conn.topic, []).append((stamp, reader.deserialize(raw, conn.msgtype)))
    return out


def _independent(mcap_file: Path, topics=None) -> dict[str, list[tuple[int, object]]]:
    """The MCAP file read with mcap and decoded by mcap-ros2-support: no rosbags code."""
    pytest.importorskip("mcap_ros2")
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    out: dict[str, list] = {}
    with open(mcap_file, "rb") as fh:
        reader = make_reader(fh, decoder_factories=[DecoderFactory()])
        for _, channel, message, decoded in reader.iter_decoded_messages(topics=topics):
            out.setdefault(channel.topic, []).append((message.log_time, decoded))
    return out


def _stamp(header) -> int:
    return header.stamp.sec * 1_000_000_000 + header.stamp.nanosec


def _quat_matrix(q) -> np.ndarray:
    x, y, z, w = q.x, q.y, q.z, q.w
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def _tf_tree(*messages) -> dict[str, tuple[str, np.ndarray]]:
    """child → (parent, 4×4 transform) from TFMessages."""
    tree = {}
    for msg in messages:
        for tf in msg.transforms:
            m = np.eye(4)
            m[:3, :3] = _quat_matrix(tf.transform.rotation)
            tr = tf.transform.translation
            m[:3, 3] = (tr.x, tr.y, tr.z)
            assert tf.child_frame_id not in tree, f"{tf.child_frame_id} has two parents"
            tree[tf.child_frame_id] = (tf.header.frame_id, m)
    return tree


def _in(tree, frame: str, root: str) -> np.ndarray:
    """The frame's pose in ``root``, composed along the tree."""
    m = np.eye(4)
    while frame != root:
        parent, step = tree[frame]
        m = step @ m
        frame = parent
    return m


@pytest.fixture(scope="module")
def paper_run(tmp_path_factory):
    run = tmp_path_factory.mktemp("paper") / "run"
    write_plan(ballast.plan(ballast.load_scenario("paper")), run, figures=False)
    return run, export_plan(run)


def test_the_bag_holds_every_topic_of_spec_15_at_its_rate(paper_run):
    run, bag = paper_run
    assert (bag / "metadata.yaml").is_file() and len(list(bag.glob("*.mcap"))) == 1
    msgs = _messages(bag)
    cols = read_plan_csv(run / "plan.csv")
    once = ["/robot_description", "/tf_static", "/support", "/valid_region", "/joint_trajectory"]
    rated = ["/joint_states", "/odom", "/tf", "/zmp", "/zmp_free", "/zmp_target",
             "/stability_degree"]
    assert sorted(msgs) == sorted(once + rated)
    assert all(len(msgs[t]) == 1 for t in once)
    dt = cols["t"][1] - cols["t"][0]
    for topic in rated:  # 100 Hz: every 10 ms, from the first row to the last
        stamps = np.array([s for s, _ in msgs[topic]])
        assert stamps[0] == 0 and stamps[-1] == round(cols["t"][-1] * 1e9)
        assert np.all(np.diff(stamps)[:-1] == round(max(dt, 0.01) * 1e9))
        for stamp, m in msgs[topic]:  # the header's stamp is the log time
            if hasattr(m, "header"):
                assert _stamp(m.header) == stamp
    for topic in ("/zmp", "/zmp_free", "/zmp_target", "/support", "/valid_region"):
        assert msgs[topic][0][1].header.frame_id == "base_link"


def test_joint_trajectory_and_states_are_plan_csv_rows(paper_run):
    run, bag = paper_run
    cols = read_plan_csv(run / "plan.csv")
    msgs = _messages(bag)
    traj = msgs["/joint_trajectory"][0][1]
    names = list(traj.joint_names)
    assert names == ["yaw", "pitch"]
    t = cols["t"]
    q = np.column_stack([cols[f"q_{j}"] for j in names])
    assert len(traj.points) == len(t)
    pos = np.array([p.positions for p in traj.points])
    vel = np.array([p.velocities for p in traj.points])
    acc = np.array([p.accelerations for p in traj.points])
    tfs = np.array([p.time_from_start.sec + p.time_from_start.nanosec * 1e-9 for p in traj.points])
    np.testing.assert_allclose(pos, q, rtol=0, atol=1e-12)
    np.testing.assert_allclose(tfs, t, rtol=0, atol=1e-9)
    dt = t[1] - t[0]
    central = (q[2:] - q[:-2]) / (2 * dt)  # central differences, recomputed here
    np.testing.assert_allclose(vel[1:-1], central, rtol=0, atol=1e-9)
    np.testing.assert_allclose(acc[1:-1], (q[2:] - 2 * q[1:-1] + q[:-2]) / dt**2, rtol=0,
                               atol=1e-6)
    row = {round(ti * 1e9): i for i, ti in enumerate(t)}
    for stamp, js in msgs["/joint_states"]:
        i = row[stamp]
        assert list(js.name) == names
        np.testing.assert_allclose(js.position, q[i], rtol=0, atol=1e-12)
    for stamp, odom in msgs["/odom"]:
        i = row[stamp]
        p, o = odom.pose.pose.position, odom.pose.pose.orientation
        assert (odom.header.frame_id, odom.child_frame_id) == ("odom", "base_link")
        assert p.x == pytest.approx(cols["x"][i], abs=1e-12)
        assert p.y == pytest.approx(cols["y"][i], abs=1e-12)
        assert 2 * np.arctan2(o.z, o.w) == pytest.approx(cols["yaw"][i], abs=1e-12)
    for key, topic in (("zmp", "/zmp"), ("zmp_free", "/zmp_free"), ("zmp_target", "/zmp_target")):
        for stamp, m in msgs[topic]:
            i = row[stamp]
            assert (m.point.x, m.point.y) == pytest.approx((cols[f"{key}_x"][i],
                                                            cols[f"{key}_y"][i]), abs=1e-12)
    for stamp, m in msgs["/stability_degree"]:
        assert m.data == pytest.approx(cols["degree"][row[stamp]], abs=1e-12)


def test_the_particle_robots_urdf_is_the_model_in_pinocchio(paper_run):
    """The generated URDF, read by pinocchio: its endpoint link is where ee_* says and its
    centre of mass is ballast's, along the plan; the tf tree composes to the same place in
    the world."""
    pin = pytest.importorskip("pinocchio")
    run, bag = paper_run
    cols = read_plan_csv(run / "plan.csv")
    msgs = _messages(bag)
    urdf = msgs["/robot_description"][0][1].data
    model = pin.buildModelFromXML(urdf)
    data = model.createData()
    frame = model.getFrameId("endpoint")
    sc = ballast.load_scenario("paper")
    robot = ballast.build_model(sc)
    rows = np.arange(0, len(cols["t"]), 97)
    q = np.column_stack([cols["q_yaw"], cols["q_pitch"]])
    com = robot.com(q[rows])
    for k, i in enumerate(rows):
        pin.framesForwardKinematics(model, data, q[i])
        ee = data.oMf[frame].translation
        np.testing.assert_allclose(ee, [cols["ee_x"][i], cols["ee_y"][i], cols["ee_z"][i]],
                                   atol=1e-12)
        # the root link's inertial is the universe's in pinocchio; centerOfMass leaves it out
        root, moving = model.inertias[0], sum(model.inertias[j].mass for j in range(1, model.njoints))
        whole = (root.mass * root.lever + moving * pin.centerOfMass(model, data, q[i])) \
            / (root.mass + moving)
        np.testing.assert_allclose(whole, com[k], atol=1e-12)
    static = msgs["/tf_static"][0][1]
    for stamp, tf in msgs["/tf"][::25]:
        i = round(stamp * 1e-9 / (cols["t"][1] - cols["t"][0]))
        world = _in(_tf_tree(static, tf), "endpoint", "odom")
        c, s = np.cos(cols["yaw"][i]), np.sin(cols["yaw"][i])
        ee = np.array([cols["ee_x"][i], cols["ee_y"][i], cols["ee_z"][i]])
        expected = [cols["x"][i] + c * ee[0] - s * ee[1], cols["y"][i] + s * ee[0] + c * ee[1],
                    ee[2]]
        np.testing.assert_allclose(world[:3, 3], expected, atol=1e-9)


def test_a_second_reader_decodes_the_same_values(paper_run):
    """mcap + mcap-ros2-support: no rosbags code; every message decodes, values equal."""
    run, bag = paper_run
    ours = _messages(bag)
    theirs = _independent(next(bag.glob("*.mcap")))
    assert {k: len(v) for k, v in theirs.items()} == {k: len(v) for k, v in ours.items()}
    for (s1, a), (s2, b) in zip(ours["/joint_states"], theirs["/joint_states"], strict=True):
        assert s1 == s2 and list(a.name) == list(b.name)
        assert np.array_equal(a.position, b.position) and np.array_equal(a.velocity, b.velocity)
    for (s1, a), (s2, b) in zip(ours["/odom"], theirs["/odom"], strict=True):
        assert s1 == s2 and a.pose.pose.position.x == b.pose.pose.position.x
        assert a.twist.twist.linear.x == b.twist.twist.linear.x
    pa = ours["/joint_trajectory"][0][1].points
    pb = theirs["/joint_trajectory"][0][1].points
    assert len(pa) == len(pb)
    assert all(list(x.positions) == list(y.positions) for x, y in zip(pa, pb, strict=True))
    assert ours["/robot_description"][0][1].data == theirs["/robot_description"][0][1].data


@pytest.mark.urdf
def test_tiago_bag_tf_puts_the_tool_where_ee_says_and_states_name_every_joint(tmp_path):
    pytest.importorskip("pinocchio")
    sc = ballast.load_scenario("tiago-estop")
    run = write_plan(ballast.plan(sc), tmp_path / "run", figures=False)
    bag = export_plan(run, fmt="sqlite3", rate=50.0, start_time=1_700_000_000_000_000_000)
    assert len(list(bag.glob("*.db3"))) == 1
    cols = read_plan_csv(run / "plan.csv")
    msgs = _messages(bag)
    t0 = 1_700_000_000_000_000_000
    static = msgs["/tf_static"][0][1]
    urdf = msgs["/robot_description"][0][1].data
    assert urdf == resolve_uri(sc.robot.urdf).read_text()
    import json  # the plan keeps the package:// URI: it exports where the package lives
    spec = json.loads((run / "summary.json").read_text())["scenario_spec"]
    assert spec["robot"]["urdf"].startswith("package://example-robot-data/")
    import pinocchio as pin

    full = pin.buildModelFromXML(urdf)
    movable = {full.names[j] for j in range(1, full.njoints) if full.joints[j].nq >= 1}
    row = {t0 + round(t * 1e9): i for i, t in enumerate(cols["t"])}
    assert np.all(np.diff(sorted(row)) > 0)
    for stamp, js in msgs["/joint_states"]:
        assert set(js.name) == movable  # every movable joint, the held ones at their posture
        i = row[stamp]
        for j in sc.robot.ballast_joints:
            assert js.position[list(js.name).index(j)] == pytest.approx(cols[f"q_{j}"][i],
                                                                        abs=1e-12)
        assert js.effort[list(js.name).index("arm_3_joint")] == pytest.approx(
            cols["effort_arm_3_joint"][i], abs=1e-9)
    for stamp, tf in msgs["/tf"][::20]:
        i = row[stamp]
        tree = _tf_tree(static, tf)
        tool = _in(tree, "arm_tool_link", "base_footprint")
        np.testing.assert_allclose(tool[:3, 3], [cols["ee_x"][i], cols["ee_y"][i], cols["ee_z"][i]],
                                   atol=1e-9)
        assert len(tree) == len(ballast.build_model(sc).links)  # every link, and odom → base


def test_yaml_goal_parses_into_a_follow_joint_trajectory_goal(paper_run):
    yaml = pytest.importorskip("yaml")
    run, _ = paper_run
    path = export_plan(run, fmt="yaml")
    goal = yaml.safe_load(path.read_text())
    cols = read_plan_csv(run / "plan.csv")
    traj = goal["trajectory"]
    assert traj["joint_names"] == ["yaw", "pitch"]
    assert len(traj["points"]) == len(cols["t"])
    for i in (0, 17, len(cols["t"]) - 1):
        p = traj["points"][i]
        assert set(p) == {"positions", "velocities", "accelerations", "time_from_start"}
        assert p["positions"] == [cols["q_yaw"][i], cols["q_pitch"][i]]
        assert all(isinstance(v, float) for v in p["velocities"] + p["accelerations"])
        ns = round(cols["t"][i] * 1e9)
        assert p["time_from_start"] == {"sec": ns // 10**9, "nanosec": ns % 10**9}


def _odom_bag(path: Path, t: np.ndarray, pose: np.ndarray, store=STORE, *, topic="/odom",
              ros1: bool = False) -> Path:
    """A drive recorded as nav_msgs/Odometry, written with rosbags (rosbag2 MCAP or ROS 1)."""
    Odometry = store.types["nav_msgs/msg/Odometry"]
    t_ = store.types
    if ros1:
        from rosbags.rosbag1 import Writer as Writer1

        writer = Writer1(path)
    else:
        writer = Writer(path, version=9, storage_plugin=StoragePlugin.MCAP)
    with writer:
        conn = writer.add_connection(topic, "nav_msgs/msg/Odometry", typestore=store)
        for ti, (x, y, yaw) in zip(t, pose, strict=True):
            ns = int(round(ti * 1e9)) + 1_000_000_000_000
            stamp = t_["builtin_interfaces/msg/Time"](sec=ns // 10**9, nanosec=ns % 10**9)
            msg = Odometry(
                header=t_["std_msgs/msg/Header"](stamp=stamp, frame_id="odom"),
                child_frame_id="base_link",
                pose=t_["geometry_msgs/msg/PoseWithCovariance"](
                    pose=t_["geometry_msgs/msg/Pose"](
                        position=t_["geometry_msgs/msg/Point"](x=x, y=y, z=0.0),
                        orientation=t_["geometry_msgs/msg/Quaternion"](
                            x=0.0, y=0.0, z=np.sin(yaw / 2), w=np.cos(yaw / 2))),
                    covariance=np.zeros(36)),
                twist=t_["geometry_msgs/msg/TwistWithCovariance"](
                    twist=t_["geometry_msgs/msg/Twist"](
                        linear=t_["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0),
                        angular=t_["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0)),
                    covariance=np.zeros(36)))
            data = store.serialize_ros1(msg, conn.msgtype) if ros1 else \
                store.serialize_cdr(msg, conn.msgtype)
            writer.write(conn, ns, data)
    return path


def _lane_change(t: np.ndarray) -> np.ndarray:
    """A 0.8 m lane change over 4 s, from and to rest (quintic smoothstep), heading along it."""
    s = np.clip(t / 4.0, 0.0, 1.0)
    ease = s**3 * (10 - 15 * s + 6 * s * s)
    x = 3.0 * ease
    y = 0.8 * (0.5 - 0.5 * np.cos(np.pi * ease))
    dy = 0.8 * 0.5 * np.pi * np.sin(np.pi * ease) / 3.0
    return np.column_stack([x, y, np.arctan(dy)])


def _drive_scenario(tmp_path: Path, motion: dict) -> ballast.Scenario:
    data = _builtin("bend")
    data["motion"] = motion
    data["solver"]["dt"] = 0.005
    (tmp_path / "s.toml").write_text("")
    return ballast.scenario_from_dict(data, str(tmp_path / "s.toml"), base_dir=tmp_path)


@pytest.mark.parametrize("ros1", [False, True], ids=["mcap", "ros1"])
def test_someone_elses_50_hz_odometry_with_jitter_plans_like_the_drive(tmp_path, ros1):
    """50 Hz odometry stamped with ±3 ms jitter, poses of the analytic drive at the jittered
    stamps: the resampled drive is the analytic one within the spline's error, and equals
    an independent reading of the bag (mcap's own decoder) resampled by scipy."""
    rng = np.random.default_rng(7)
    t = np.arange(0.0, 4.0 + 1e-9, 0.02) + rng.uniform(-0.003, 0.003, 201)
    t[0], t[-1] = 0.0, 4.0
    name = "drive.bag" if ros1 else "drive.mcap"
    bag = _odom_bag(tmp_path / name, t, _lane_change(t), ros1=ros1)
    if not ros1:
        bag = next(bag.glob("*.mcap"))  # a bare MCAP file, as Foxglove saves one
    sc = _drive_scenario(tmp_path, {"kind": "trajectory", "file": str(bag), "topic": "/odom"})
    m = build_motion(sc)
    rest = sc.solver.rest
    inside = (m.t >= rest) & (m.t <= rest + 4.0)
    truth = _lane_change(m.t[inside] - rest)
    np.testing.assert_allclose(m.position[inside], truth[:, :2], atol=2e-4)
    np.testing.assert_allclose(m.yaw[inside], truth[:, 2], atol=2e-4)
    assert np.all(m.position[m.t < rest] == m.position[0])  # the rest padding holds the pose
    if not ros1:
        from scipy.interpolate import CubicSpline

        rows = [(m.header.stamp.sec + m.header.stamp.nanosec * 1e-9,
                 m.pose.pose.position.x, m.pose.pose.position.y,
                 2 * np.arctan2(m.pose.pose.orientation.z, m.pose.pose.orientation.w))
                for _, m in _independent(bag, ["/odom"])["/odom"]]
        arr = np.array(rows)
        spline = CubicSpline(arr[:, 0] - arr[0, 0], arr[:, 1:], axis=0, bc_type="clamped")
        np.testing.assert_allclose(np.column_stack([m.position[inside], m.yaw[inside]]),
                                   spline(m.t[inside] - rest), atol=2e-5)
    plan = ballast.plan(sc)
    assert plan.converged


def test_a_drive_exported_and_planned_from_its_bag_is_the_csv_drive(tmp_path):
    """The same 100 Hz samples as a CSV file and as the bag ballast exports: the same
    vehicle motion (stamps are whole nanoseconds) and the same plan."""
    path_sc = _drive_scenario(tmp_path, {
        "kind": "path", "waypoints": [[0.0, 0.0], [2.0, 0.0], [3.0, 0.8]], "corner_radius": 1.0,
        "max_speed": 1.5, "max_accel": 1.5, "max_jerk": 6.0})
    run = write_plan(ballast.plan(path_sc), tmp_path / "run", figures=False)
    bag = export_plan(run, rate=100.0, topics=("/odom",))
    cols = read_plan_csv(run / "plan.csv")
    step = round(0.01 / (cols["t"][1] - cols["t"][0]))
    keep = np.unique(np.append(np.arange(0, len(cols["t"]), step), len(cols["t"]) - 1))
    np.savetxt(tmp_path / "drive.csv", np.column_stack([cols[k][keep] for k in ("t", "x", "y",
               "yaw")]), delimiter=",", header="t,x,y,yaw", comments="", fmt="%.17g")
    from_csv = ballast.plan(_drive_scenario(tmp_path, {"kind": "trajectory", "file": "drive.csv"}))
    from_bag = ballast.plan(_drive_scenario(tmp_path, {"kind": "trajectory", "file": str(bag)}))
    assert from_bag.samples == from_csv.samples
    np.testing.assert_allclose(from_bag.position, from_csv.position, atol=1e-8)
    np.testing.assert_allclose(from_bag.yaw, from_csv.yaw, atol=1e-8)
    np.testing.assert_allclose(from_bag.q, from_csv.q, atol=1e-6)
    np.testing.assert_allclose(from_bag.zmp, from_csv.zmp, atol=1e-6)


def _poses(t: np.ndarray, xyz: np.ndarray, yaw: np.ndarray | None = None) -> list:
    """geometry_msgs/PoseStamped at ``t`` [s]: positions (M, 3) [m], turned by ``yaw`` about z."""
    T = STORE.types
    yaw = np.zeros(len(t)) if yaw is None else yaw
    out = []
    for ti, p, psi in zip(t, xyz, yaw, strict=True):
        ns = int(round(ti * 1e9))
        out.append(T["geometry_msgs/msg/PoseStamped"](
            header=T["std_msgs/msg/Header"](stamp=T["builtin_interfaces/msg/Time"](
                sec=ns // 10**9, nanosec=ns % 10**9), frame_id="map"),
            pose=T["geometry_msgs/msg/Pose"](
                position=T["geometry_msgs/msg/Point"](x=p[0], y=p[1], z=p[2]),
                orientation=T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=np.sin(psi / 2),
                                                              w=np.cos(psi / 2)))))
    return out


def _pose_bag(path: Path, t: np.ndarray, xyz: np.ndarray, topic: str,
              yaw: np.ndarray | None = None) -> Path:
    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        conn = writer.add_connection(topic, "geometry_msgs/msg/PoseStamped", typestore=STORE)
        for msg in _poses(t, xyz, yaw):
            writer.write(conn, _stamp(msg.header), STORE.serialize_cdr(msg, conn.msgtype))
    return path


def test_a_level_2_task_from_a_bag_is_the_csv_task(tmp_path):
    data = _builtin("tray")
    model = ballast.build_model(ballast.load_scenario("tray"))
    start = model.frozen().endpoint[0]
    t = np.linspace(0.0, 4.0, 201)
    s = 0.5 - 0.5 * np.cos(np.pi * t / 4.0)
    xyz = start + np.column_stack([-0.02 * s, np.zeros_like(t), 0.02 * s])
    np.savetxt(tmp_path / "task.csv", np.column_stack([t, xyz]), delimiter=",",
               header="t,x,y,z", comments="", fmt="%.17g")
    bag = _pose_bag(tmp_path / "task_bag", t, xyz, "/tool_pose")
    plans = []
    for task in ({"kind": "trajectory", "file": "task.csv"},
                 {"kind": "trajectory", "file": str(bag), "topic": "/tool_pose"}):
        data["task"] = task
        (tmp_path / "s.toml").write_text("")
        plans.append(ballast.plan(ballast.scenario_from_dict(data, str(tmp_path / "s.toml"),
                                                             base_dir=tmp_path)))
    a, b = plans
    np.testing.assert_allclose(b.q, a.q, atol=1e-8)
    np.testing.assert_allclose(b.endpoint, a.endpoint, atol=1e-9)


def _bad(tmp_path, motion) -> str:
    data = _builtin("paper")
    data["motion"] = motion
    with pytest.raises(ScenarioError) as err:
        ballast.scenario_from_dict(data, "s.toml", base_dir=tmp_path)
    text = str(err.value)
    assert "\n" not in text and text.startswith("s.toml: motion.")
    return text


def test_bad_bags_are_one_line_errors(tmp_path):
    t = np.linspace(0.0, 3.0, 61)
    pose = _lane_change(t * 4.0 / 3.0)
    _odom_bag(tmp_path / "ok", t, pose)
    text = _bad(tmp_path, {"kind": "trajectory", "file": "ok", "topic": "/wheel_odom"})
    assert "motion.topic" in text and "no topic '/wheel_odom'" in text
    assert "/odom (nav_msgs/msg/Odometry)" in text
    _pose_bag(tmp_path / "points", t, np.zeros((len(t), 3)), "/pose")
    T = STORE.types
    with Writer(tmp_path / "other", version=9, storage_plugin=StoragePlugin.MCAP) as w:
        c = w.add_connection("/odom", "std_msgs/msg/Float64", typestore=STORE)
        for i in range(5):
            w.write(c, i, STORE.serialize_cdr(T["std_msgs/msg/Float64"](data=1.0), c.msgtype))
    text = _bad(tmp_path, {"kind": "trajectory", "file": "other", "topic": "/odom"})
    assert "std_msgs/msg/Float64" in text and "nav_msgs/msg/Odometry" in text
    t_bad = t.copy()
    t_bad[10] = t_bad[9]
    _odom_bag(tmp_path / "stamps", t_bad, np.zeros((len(t), 3)))
    text = _bad(tmp_path, {"kind": "trajectory", "file": "stamps"})
    assert "stamps must increase strictly" in text and "messages 10 and 11" in text
    moving = np.column_stack([t, np.zeros_like(t), np.zeros_like(t)])  # 1 m/s from the start
    _odom_bag(tmp_path / "moving", t, moving)
    assert "not at rest at its start" in _bad(tmp_path, {"kind": "trajectory", "file": "moving"})
    (tmp_path / "fake.mcap").write_text("t,x,y,yaw\n0,0,0,0\n")
    text = _bad(tmp_path, {"kind": "trajectory", "file": "fake.mcap"})
    assert "fake.mcap is not a bag" in text
    text = _bad(tmp_path, {"kind": "trajectory", "file": "nothing.mcap"})
    assert "does not exist" in text


def test_export_cli_writes_a_bag_and_refuses_a_directory_without_a_plan(tmp_path, paper_run,
                                                                        capsys):
    run, _ = paper_run
    assert main(["export", str(run), "--out", str(tmp_path / "b"), "--rate", "20"]) == 0
    assert len(_messages(tmp_path / "b")["/odom"]) == 1 + int(round(
        read_plan_csv(run / "plan.csv")["t"][-1] * 20))
    capsys.readouterr()
    (tmp_path / "empty").mkdir()
    assert main(["export", str(tmp_path / "empty")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "holds no plan" in err
    assert not (tmp_path / "empty" / "bag").exists()
    assert main(["export", str(run), "--topics", "/odom,/cmd_vel"]) == 2
    assert "/cmd_vel" in capsys.readouterr().err


def test_the_built_in_lane_change_bag_is_small_and_plans(tmp_path):
    drive = resources.files("ballast.scenario").joinpath("builtin", "lane-change-drive.mcap")
    assert Path(str(drive)).stat().st_size <= 400_000
    sc = ballast.load_scenario("lane-change-bag")
    m = build_motion(sc)
    assert np.ptp(m.position[:, 1]) == pytest.approx(1.0, abs=1e-3)  # the 1 m lane change
    summary = ballast.plan(sc).summary()
    assert summary["feasible"] and summary["min_degree"] > summary["min_degree_free"]


def test_an_e_stop_response_exports_its_own_time_grid(tmp_path):
    """`ballast estop --at T` writes one directory per response; the reactive arm's exports,
    its trajectory the response's rows (the drive's grid through the stop and rest after)."""
    assert main(["estop", "paper-estop", "--at", "2.0", "--out", str(tmp_path / "at")]) in (0, 3)
    run = tmp_path / "at" / "reactive"
    bag = export_plan(run, rate=50.0)
    cols = read_plan_csv(run / "plan.csv")
    traj = _messages(bag)["/joint_trajectory"][0][1]
    assert len(traj.points) == len(cols["t"])
    np.testing.assert_allclose([p.positions for p in traj.points],
                               np.column_stack([cols["q_yaw"], cols["q_pitch"]]), atol=1e-12)


def test_pose_stamped_and_path_drives_are_the_odometry_drive(tmp_path):
    """The same samples as nav_msgs/Odometry, geometry_msgs/PoseStamped and one nav_msgs/Path
    (an older message first, which the last one replaces): the same vehicle motion."""
    t = np.arange(0.0, 4.0 + 1e-9, 0.02)
    pose = _lane_change(t)
    _odom_bag(tmp_path / "odom", t, pose)
    xyz = np.column_stack([pose[:, :2], np.zeros(len(t))])
    poses = _poses(t, xyz, pose[:, 2])
    T = STORE.types
    _pose_bag(tmp_path / "poses", t, xyz, "/pose", pose[:, 2])
    with Writer(tmp_path / "path", version=9, storage_plugin=StoragePlugin.MCAP) as w:
        c = w.add_connection("/plan", "nav_msgs/msg/Path", typestore=STORE)
        header = T["std_msgs/msg/Header"](stamp=T["builtin_interfaces/msg/Time"](sec=0, nanosec=0),
                                          frame_id="map")
        for i, kept in enumerate((poses[:10], poses)):
            w.write(c, i, STORE.serialize_cdr(T["nav_msgs/msg/Path"](header=header, poses=kept),
                                              c.msgtype))
    motions = [build_motion(_drive_scenario(tmp_path, {"kind": "trajectory", "file": f,
                                                       "topic": topic}))
               for f, topic in (("odom", "/odom"), ("poses", "/pose"), ("path", "/plan"))]
    for m in motions[1:]:
        np.testing.assert_array_equal(m.position, motions[0].position)
        np.testing.assert_array_equal(m.yaw, motions[0].yaw)


@pytest.mark.urdf
def test_a_base_link_below_the_urdf_root_roots_the_tf_tree_there(tmp_path):
    """O' at TIAGo's base_link, a child of the URDF's root base_footprint: odom → base_link,
    the edge to base_footprint reversed (one parent per frame), and the tool where ee_* says."""
    pytest.importorskip("pinocchio")
    data = _builtin("tiago-estop")
    data["robot"]["base_link"] = "base_link"
    (tmp_path / "s.toml").write_text("")
    sc = ballast.scenario_from_dict(data, str(tmp_path / "s.toml"))
    run = write_plan(ballast.plan(sc), tmp_path / "run", figures=False)
    bag = export_plan(run, rate=20.0)
    cols = read_plan_csv(run / "plan.csv")
    msgs = _messages(bag)
    static = msgs["/tf_static"][0][1]
    row = {round(t * 1e9): i for i, t in enumerate(cols["t"])}
    for stamp, tf in msgs["/tf"][::10]:
        tree = _tf_tree(static, tf)
        assert tree["base_link"][0] == "odom" and tree["base_footprint"][0] == "base_link"
        i = row[stamp]
        tool = _in(tree, "arm_tool_link", "base_link")
        np.testing.assert_allclose(tool[:3, 3], [cols["ee_x"][i], cols["ee_y"][i], cols["ee_z"][i]],
                                   atol=1e-9)
