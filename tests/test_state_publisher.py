"""state_publisher through its topics: robot_description, /tf_static and /tf as
robot_state_publisher publishes them, every live link where PyBullet has it, the frame prefix,
refused joint_states."""

from __future__ import annotations

import math

import numpy as np
import pytest
from amos_common.names import Frames, Topics
from amos_common.qos import LATCHED_QOS, TF_QOS
from amos_common.robot import JOINT_NAMES
from amos_description.frames import Transform, poses_in
from amos_description.robot_model import BASE_LINK, URDF_PATH
from amos_description.state_publisher_node import StatePublisherNode
from amos_testing import Commander, start_bridge
from builtin_interfaces.msg import Time
from rclpy.qos import DurabilityPolicy, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_msgs.msg import String
from tf2_msgs.msg import TFMessage

pytestmark = pytest.mark.graph

#: Ticks the test answers; then the lockstep bridge waits for the next command and the
#: simulated world stands still, so PyBullet can be asked where every link is.
ANSWERED_TICKS = 20


def _posture(tick: int) -> JointState | None:
    """A posture with every servo away from zero (each by its own angle), held; None (no
    answer) from ANSWERED_TICKS on."""
    if tick >= ANSWERED_TICKS:
        return None
    positions = [0.25 * math.sin(1.0 + 0.7 * i) for i in range(len(JOINT_NAMES))]
    return JointState(name=list(JOINT_NAMES), position=positions)


def _stamp(message) -> tuple[int, int]:
    return (message.header.stamp.sec, message.header.stamp.nanosec)


def _chain(transforms: list) -> dict[str, tuple[np.ndarray, tuple]]:
    """Every frame's pose in the root frame of ``transforms`` (the one that is no child)."""
    (root,) = {t.header.frame_id for t in transforms} - {t.child_frame_id for t in transforms}
    edges = []
    for t in transforms:
        v, q = t.transform.translation, t.transform.rotation
        edges.append(
            Transform(t.header.frame_id, t.child_frame_id, (v.x, v.y, v.z), (q.x, q.y, q.z, q.w))
        )
    return poses_in(edges, root)


def test_live_frames_put_every_link_where_pybullet_has_it(graph) -> None:
    """/tf_static once, /tf of the tick's joint_states (stamped with its stamp) and odom ->
    base_link, chained from odom: each link of the robot where PyBullet's own forward
    kinematics puts it, at the tick the world stands still on."""
    bridge = start_bridge(graph, lockstep_timeout_s=300.0)
    graph.add(StatePublisherNode)
    probe = graph.probe()
    tf = probe.record(Topics.TF, TFMessage, TF_QOS)
    static = probe.record(Topics.TF_STATIC, TFMessage, LATCHED_QOS)
    states = probe.record(Topics.JOINT_STATES, JointState)
    Commander(probe, _posture)

    def last_tick_in() -> bool:
        if len(states) <= ANSWERED_TICKS or not static:
            return False
        stamped = [t for m in tf for t in m.transforms if _stamp(t) == _stamp(states[-1])]
        return len(stamped) == 1 + len(states[-1].name)  # odom -> base_link, every joint

    graph.spin_until(last_tick_in, timeout_s=120)
    assert len(states) == ANSWERED_TICKS + 1, "the world did not stand still"
    last = _stamp(states[-1])
    live = [t for m in tf for t in m.transforms if _stamp(t) == last]
    poses = _chain(live + list(static[-1].transforms))

    client, robot = bridge.sim._client, bridge.sim.robot
    links = {BASE_LINK: client.getBasePositionAndOrientation(robot)}
    for index in range(client.getNumJoints(robot)):
        name = client.getJointInfo(robot, index)[12].decode()
        state = client.getLinkState(robot, index, computeForwardKinematics=1)
        links[name] = (state[4], state[5])
    assert set(poses) == set(links) | {Frames.ODOM, Frames.BASE}
    for name, (position, orientation) in links.items():
        got_position, got_orientation = poses[name]
        # 1e-6: PyBullet's frames are single-precision-rounded (about 1e-8 here); a wrong
        # axis, sign, origin or joint is off by millimetres or more.
        assert got_position == pytest.approx(position, abs=1e-6), name
        sign = np.sign(np.dot(got_orientation, orientation))  # q and -q: one rotation
        assert np.asarray(got_orientation) * sign == pytest.approx(orientation, abs=1e-6), name


def test_the_description_and_fixed_frames_are_latched_with_robot_state_publishers_qos(
    graph,
) -> None:
    """A subscriber that joins later still gets both; the QoS is tf2's and
    robot_state_publisher's (reliable; depth 1 transient local for the description and
    /tf_static, depth 100 volatile for /tf; from their sources, rclcpp::QoS(1)
    .transient_local(), tf2_ros::StaticBroadcasterQoS and DynamicBroadcasterQoS)."""
    publisher = graph.add(StatePublisherNode)
    probe = graph.probe()
    full = {
        Topics.ROBOT_DESCRIPTION: publisher.resolve_topic_name(Topics.ROBOT_DESCRIPTION),
        Topics.TF_STATIC: Topics.TF_STATIC,
        Topics.TF: Topics.TF,
    }
    offered = {}

    def all_discovered() -> bool:
        for topic, name in full.items():
            infos = [
                i
                for i in probe.get_publishers_info_by_topic(name)
                if i.node_name == publisher.get_name()
            ]
            if infos:
                offered[topic] = infos[0].qos_profile
        return len(offered) == len(full)

    graph.spin_until(all_discovered, timeout_s=30)
    for topic in (Topics.ROBOT_DESCRIPTION, Topics.TF_STATIC):
        assert offered[topic].durability == DurabilityPolicy.TRANSIENT_LOCAL, topic
        assert offered[topic].reliability == ReliabilityPolicy.RELIABLE, topic
    assert offered[Topics.TF].durability == DurabilityPolicy.VOLATILE
    assert offered[Topics.TF].reliability == ReliabilityPolicy.RELIABLE
    # The history depth is not announced in discovery: read it from the node's publishers.
    depths = {
        p.topic_name: p.qos_profile.depth
        for p in publisher.publishers
        if p.topic_name in full.values()
    }
    assert depths == {full[Topics.ROBOT_DESCRIPTION]: 1, Topics.TF_STATIC: 1, Topics.TF: 100}

    # Joining after both were published: the latched messages still arrive.
    description = probe.record(Topics.ROBOT_DESCRIPTION, String, LATCHED_QOS)
    static = probe.record(Topics.TF_STATIC, TFMessage, LATCHED_QOS)
    graph.spin_until(lambda: description and static, timeout_s=30)
    assert description[0].data == URDF_PATH.read_text(encoding="utf-8")
    pairs = {(t.header.frame_id, t.child_frame_id) for t in static[0].transforms}
    assert pairs == {(Frames.BASE, BASE_LINK), ("tail", "tail_tip")}


def _joint_states(names: list[str], positions: list[float], sec: int) -> JointState:
    message = JointState(name=names, position=positions)
    message.header.stamp = Time(sec=sec, nanosec=500)
    return message


def test_only_the_named_joints_move_and_every_frame_carries_the_prefix(graph) -> None:
    """As robot_state_publisher: a joint_states naming two joints gives their two frames (a
    name the description lacks is ignored), stamped with its stamp, each frame prefixed."""
    graph.add(StatePublisherNode, frame_prefix="fleet/robot1/")
    probe = graph.probe()
    tf = probe.record(Topics.TF, TFMessage, TF_QOS)
    static = probe.record(Topics.TF_STATIC, TFMessage, LATCHED_QOS)
    states = probe.publisher(Topics.JOINT_STATES, JointState)
    probe.wait_for_subscribers(Topics.JOINT_STATES)
    states.publish(_joint_states(["TR1", "BJ", "no_such_joint"], [0.4, -0.2, 1.0], sec=7))
    graph.spin_until(lambda: tf and static, timeout_s=30)
    (message,) = tf
    children = sorted(t.child_frame_id for t in message.transforms)
    assert children == ["fleet/robot1/body_rear", "fleet/robot1/coxa_R1"]
    assert {_stamp(t) for t in message.transforms} == {(7, 500)}
    assert all(t.header.frame_id.startswith("fleet/robot1/") for t in message.transforms)
    static_frames = {
        f for t in static[-1].transforms for f in (t.header.frame_id, t.child_frame_id)
    }
    assert static_frames == {
        "fleet/robot1/base_link",
        "fleet/robot1/body_front",
        "fleet/robot1/tail",
        "fleet/robot1/tail_tip",
    }


def test_bad_joint_states_are_refused_with_a_warning_and_the_next_good_one_is_published(
    graph, capfd
) -> None:
    publisher = graph.add(StatePublisherNode)
    probe = graph.probe()
    tf = probe.record(Topics.TF, TFMessage, TF_QOS)
    states = probe.publisher(Topics.JOINT_STATES, JointState)
    probe.wait_for_subscribers(Topics.JOINT_STATES)
    states.publish(_joint_states(["TR1", "TR2"], [0.1], sec=1))  # a position missing
    states.publish(_joint_states(["TR1"], [math.nan], sec=2))
    states.publish(_joint_states(["TR1"], [0.1], sec=3))
    graph.spin_until(lambda: tf, timeout_s=30)
    assert [_stamp(m.transforms[0]) for m in tf] == [(3, 500)]
    assert publisher._events.total.get("joint_states_refused", 0) == 2
    log = capfd.readouterr().err
    assert "joint_states refused (2 names but 1 positions)" in log, log


def _installed(package: str) -> bool:
    from ament_index_python.packages import PackageNotFoundError, get_package_share_directory

    try:
        get_package_share_directory(package)
    except PackageNotFoundError:
        return False
    return True


#: Ours everywhere; ROS 2's robot_state_publisher too where it is installed (a Jazzy machine):
#: the launch file starts whichever is there, so both must give the same topics.
PUBLISHERS = [("amos_description", "state_publisher")] + (
    [("robot_state_publisher", "robot_state_publisher")]
    if _installed("robot_state_publisher")
    else []
)


@pytest.mark.parametrize(("package", "executable"), PUBLISHERS, ids=[p for p, _ in PUBLISHERS])
def test_either_state_publisher_gives_the_descriptions_frames_with_the_same_qos(
    graph, node_processes, tmp_path, package, executable
) -> None:
    """Started as its own process, as the launch file starts it, with the URDF (a parameter
    for robot_state_publisher) and a prefix: /tf_static holds the fixed joints, /tf one frame
    per movable joint that a joint_states names, all prefixed, with the QoS of the others."""
    import yaml
    from amos_description.frames import RobotFrames

    prefix = "rb7/"
    parameters = tmp_path / "state.yaml"
    values = {"frame_prefix": prefix}
    if package == "robot_state_publisher":
        values["robot_description"] = URDF_PATH.read_text(encoding="utf-8")
    parameters.write_text(yaml.safe_dump({"/**": {"ros__parameters": values}}))
    node_processes(
        package,
        executable,
        "-r",
        f"__ns:={graph.namespace}",
        "-r",
        f"__node:=state_{package}",
        "--params-file",
        str(parameters),
    )
    probe = graph.probe()
    tf = probe.record(Topics.TF, TFMessage, TF_QOS)
    static = probe.record(Topics.TF_STATIC, TFMessage, LATCHED_QOS)
    states = probe.publisher(Topics.JOINT_STATES, JointState)
    probe.wait_for_subscribers(Topics.JOINT_STATES, timeout_s=60)
    frames = RobotFrames.from_urdf(URDF_PATH)
    names = list(frames.movable_names)
    states.publish(_joint_states(names, [0.1] * len(names), sec=3))
    graph.spin_until(lambda: tf and static, timeout_s=60)

    fixed = {(prefix + t.parent, prefix + t.child) for t in frames.static_transforms()}
    assert {(t.header.frame_id, t.child_frame_id) for t in static[-1].transforms} == fixed
    movable = {(prefix + t.parent, prefix + t.child) for t in frames.moving_transforms({})}
    assert {(t.header.frame_id, t.child_frame_id) for t in tf[0].transforms} == movable
    assert {_stamp(t) for t in tf[0].transforms} == {(3, 500)}

    def durability() -> dict[str, set]:
        return {
            topic: {
                i.qos_profile.durability
                for i in probe.get_publishers_info_by_topic(topic)
                if i.node_name == f"state_{package}"
            }
            for topic in (Topics.TF_STATIC, Topics.TF)
        }

    # An endpoint's node name comes with its participant's discovery info, which can reach the
    # graph after its first messages: wait for both to be named before reading their QoS.
    graph.spin_until(lambda: all(durability().values()), timeout_s=60)
    assert durability() == {
        Topics.TF_STATIC: {DurabilityPolicy.TRANSIENT_LOCAL},
        Topics.TF: {DurabilityPolicy.VOLATILE},
    }
