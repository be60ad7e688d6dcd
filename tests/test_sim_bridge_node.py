"""sim_bridge_node through its topics with its own scripted joint commands (no controller)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from amos_common.names import ATTACK_ENDINGS, SCENARIO_FIELDS, SCENARIO_PROTOCOLS, Topics
from amos_common.robot import JOINT_NAMES, SENSOR_LABELS, TRIPOD_A
from amos_testing import Commander, stamp_s, start_bridge
from nav_msgs.msg import Odometry
from sensor_msgs.msg import JointState
from std_msgs.msg import Float32, Float32MultiArray

pytestmark = pytest.mark.graph

GAIT_HZ = 1.0
RATE_HZ = 14.0


def tripod_command(tick: int) -> JointState:
    """A plain sinusoidal tripod: the leg lifts (CTr) while it swings forward (TC)."""
    positions = np.zeros(len(JOINT_NAMES))
    phase = 2 * math.pi * GAIT_HZ * tick / RATE_HZ
    for side in "RL":
        for leg in (1, 2, 3):
            shift = 0.0 if f"{side}{leg}" in TRIPOD_A else math.pi
            positions[JOINT_NAMES.index(f"T{side}{leg}")] = 0.3 * math.sin(phase + shift)
            lift = max(0.0, math.cos(phase + shift))
            positions[JOINT_NAMES.index(f"C{side}{leg}")] = 0.35 * lift
    return JointState(name=list(JOINT_NAMES), position=positions.tolist())


def test_scripted_tripod_walks_the_robot_forward_in_lockstep(graph) -> None:
    bridge = start_bridge(graph)
    probe = graph.probe()
    odom = probe.record(Topics.ODOM, Odometry)
    raw = probe.record(Topics.SENSORS_RAW, Float32MultiArray)
    commander = Commander(probe, tripod_command)
    graph.spin_until(lambda: len(odom) >= 14 * 8, timeout_s=120)
    x = [m.pose.pose.position.x for m in odom]
    y = [m.pose.pose.position.y for m in odom]
    # A floor, not a figure: this plain tripod walks 1.29 m in 8 s in the simulator alone
    # (measured, seed 0); standing, or slipping on the spot, stays far below 0.1 m.
    assert x[-1] - x[0] > 0.1, f"moved only {x[-1] - x[0]:.3f} m forward in 8 s"
    assert abs(y[-1] - y[0]) < 0.5 * (x[-1] - x[0])
    # Lockstep: the simulation never ran ahead of the commands that answer its ticks.
    assert len(odom) <= commander.tick + 1
    assert bridge.sim.tick <= commander.tick
    assert raw[-1].layout.dim[0].label == "sensors:" + " ".join(SENSOR_LABELS)
    assert len(raw[-1].data) == 20


HELD_TR1_RAD = 0.5


def test_bad_joint_commands_are_refused_and_never_applied(graph) -> None:
    """A good command puts TR1 at 0.5 rad; each bad one would move it (to 0.1, to NaN, or to
    the 1.22 rad limit that 1e6 is clipped to) if any part of it were applied."""
    tr1 = JOINT_NAMES.index("TR1")

    def script(tick: int) -> JointState:
        if tick < 20:
            return JointState(name=["TR1"], position=[HELD_TR1_RAD])
        kind = tick % 4
        if kind == 0:
            return JointState(name=["TR1", "NOT_A_JOINT"], position=[0.1, 0.2])
        if kind == 1:
            return JointState(name=list(JOINT_NAMES), position=[0.1])
        if kind == 2:
            return JointState(name=list(JOINT_NAMES), position=[math.nan] * len(JOINT_NAMES))
        return JointState(name=["TR1"], position=[1e6])  # far beyond the joint limit

    # The command watchdog would stand the robot up after 0.5 s of refused commands.
    bridge = start_bridge(graph, command_timeout_s=1000.0)
    probe = graph.probe()
    states = probe.record(Topics.JOINT_STATES, JointState)
    Commander(probe, script)
    graph.spin_until(lambda: len(states) >= 60, timeout_s=60)
    positions = np.array([s.position for s in states])
    assert np.all(np.isfinite(positions))
    assert bridge.sim.joint_command()[tr1] == HELD_TR1_RAD
    # The servo reached 0.5 rad during the good commands and stays there (2 rad/s servo).
    assert np.allclose(positions[20:, tr1], HELD_TR1_RAD, atol=0.02)


def test_when_commands_stop_the_robot_returns_to_the_standing_posture(graph) -> None:
    """Walk for 3 s, then stop commanding: after command_timeout_s of simulated time the bridge
    holds the standing posture (all joints 0) instead of the last command."""
    walking_ticks = 42
    # Lockstep steps on after lockstep_timeout_s without an answer: a short one keeps it brisk.
    bridge = start_bridge(graph, command_timeout_s=0.3, lockstep_timeout_s=0.05)
    probe = graph.probe()
    states = probe.record(Topics.JOINT_STATES, JointState)
    odom = probe.record(Topics.ODOM, Odometry)
    Commander(probe, lambda tick: tripod_command(tick) if tick < walking_ticks else None)
    graph.spin_until(lambda: len(states) >= walking_ticks + 30, timeout_s=60)
    walking = np.array([s.position for s in states[10:walking_ticks]])
    assert np.abs(walking).max() > 0.2, "the script walked the robot"
    # 0.3 s = 4.2 ticks without a command, then the servos (2 rad/s) need < 0.3 s to get home.
    assert np.allclose(states[-1].position, 0.0, atol=0.05)
    assert np.array_equal(bridge.sim.joint_command(), np.zeros(len(JOINT_NAMES)))
    assert odom[-1].pose.pose.position.z > 0.08  # standing, not fallen


def test_predator_distance_is_published_each_tick(graph) -> None:
    start_bridge(graph, **{"scenario.enabled": True})
    probe = graph.probe()
    distance = probe.record(Topics.PREDATOR_DISTANCE, Float32)
    odom = probe.record(Topics.ODOM, Odometry)
    commander = Commander(probe, tripod_command)
    graph.spin_until(lambda: commander.tick >= 10, timeout_s=60)
    graph.spin_until(lambda: len(distance) == len(odom) == commander.tick + 1, timeout_s=10)
    values = [m.data for m in distance]
    # Before the first attack (at 3 s) the speaker waits park_distance_m = 3.0 m behind the
    # tail tip (ScenarioConfig); the robot, scripted to walk, moves away from it slowly.
    assert all(math.isfinite(d) for d in values)
    assert values[0] == pytest.approx(3.0, abs=0.01)
    assert all(3.0 - 0.01 <= d <= 3.5 for d in values)


def test_obstacle_distance_is_infinite_in_the_open_world(graph) -> None:
    start_bridge(graph)
    probe = graph.probe()
    distance = probe.record(Topics.OBSTACLE_DISTANCE, Float32)
    Commander(probe, tripod_command)
    graph.spin_until(lambda: len(distance) >= 5, timeout_s=60)
    assert all(m.data == math.inf for m in distance)


def test_topics_place_every_link_and_the_predator_in_the_odom_frame(graph) -> None:
    """From the topics alone, as robot_state_publisher and a viewer see them: the tail tip,
    found through odom -> base_link -> ... -> tail_tip from the robot description and
    joint_states, lies predator_distance from the predator marker's surface."""
    from amos_common.names import Frames
    from amos_description.frames import RobotFrames, odometry_transform, poses_in
    from amos_description.robot_model import SPRING_JOINT_NAMES, URDF_PATH
    from visualization_msgs.msg import Marker

    start_bridge(graph, **{"scenario.enabled": True, "scenario.first_attack_at_s": 0.5})
    probe = graph.probe()
    odom = probe.record(Topics.ODOM, Odometry)
    states = probe.record(Topics.JOINT_STATES, JointState)
    markers = probe.record(Topics.PREDATOR_MARKER, Marker)
    distance = probe.record(Topics.PREDATOR_DISTANCE, Float32)
    Commander(probe, tripod_command)
    graph.spin_until(lambda: len(distance) >= 28 and len(markers) >= 28, timeout_s=60)
    tick = -1
    last = odom[tick]
    assert (last.header.frame_id, last.child_frame_id) == (Frames.ODOM, Frames.BASE)
    assert list(states[tick].name) == [*JOINT_NAMES, *SPRING_JOINT_NAMES]
    assert markers[tick].header.frame_id == Frames.ODOM
    assert markers[tick].header.stamp == last.header.stamp == states[tick].header.stamp

    frames = RobotFrames.from_urdf(URDF_PATH)
    p, q = last.pose.pose.position, last.pose.pose.orientation
    base = odometry_transform((p.x, p.y, p.z), (q.x, q.y, q.z, q.w))
    joints = dict(zip(states[tick].name, states[tick].position))
    transforms = [base, *frames.static_transforms(), *frames.moving_transforms(joints)]
    poses = poses_in(transforms, Frames.ODOM)
    tip = poses["tail_tip"][0]
    speaker = markers[tick].pose.position
    radius = markers[tick].scale.x / 2
    horizontal = math.hypot(speaker.x - tip[0], speaker.y - tip[1]) - radius
    # float32 of the distance; the tail tip from the description's frames (exact).
    assert horizontal == pytest.approx(distance[tick].data, abs=1e-4)


def test_every_node_reports_on_diagnostics_once_a_simulated_second(graph) -> None:
    """/diagnostics: the bridge says when it stands for want of commands, once per 14 ticks."""
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus

    # Nobody answers: lockstep steps on its timeout (short here), and the robot stands.
    start_bridge(graph, command_timeout_s=0.2, lockstep_timeout_s=0.05)
    probe = graph.probe()
    reports = probe.record(Topics.DIAGNOSTICS, DiagnosticArray)
    states = probe.record(Topics.JOINT_STATES, JointState)
    name = f"{graph.namespace}/sim_bridge_node"
    mine = []

    def three_reports() -> bool:
        mine[:] = [r for r in reports if r.status[0].name == name]
        return len(mine) >= 3

    graph.spin_until(three_reports, timeout_s=120)
    stamps = [stamp_s(r) for r in mine]
    assert np.diff(stamps) == pytest.approx([1.0] * (len(stamps) - 1), abs=1e-6)  # 14 ticks
    status = mine[-1].status[0]
    values = {kv.key: kv.value for kv in status.values}
    assert status.level == DiagnosticStatus.WARN
    assert "standing" in status.message and values["standing"] == "true"
    assert int(values["lockstep_timeouts_total"]) >= 14
    assert len(states) >= 14


def standing(_: int) -> JointState:
    return JointState(name=list(JOINT_NAMES), position=[0.0] * len(JOINT_NAMES))


#: One attack from 0.6 m on a robot that stands still (the scripted commander holds it).
QUICK_SCENARIO = {
    "scenario.enabled": True,
    "scenario.attacks": 1,
    "scenario.start_distance_m": 0.6,
    "scenario.first_attack_at_s": 0.5,
    "scenario.pause_s": 1.0,
    "scenario.retreat_distance_m": 0.7,
    "stop_when_finished": True,
}
#: The preprocessing switches the CS on above this AW reading (docs/preprocessing.md).
CS_ON_THRESHOLD = 0.42


@pytest.mark.parametrize("protocol", SCENARIO_PROTOCOLS)
def test_each_protocol_orders_sound_and_infrared_as_documented(graph, protocol: str) -> None:
    start_bridge(graph, **QUICK_SCENARIO, **{"scenario.protocol": protocol})
    probe = graph.probe()
    scenario = probe.record(Topics.SCENARIO, Float32MultiArray)
    aw = probe.record(Topics.AW, Float32)
    ir7 = probe.record(Topics.IR7, Float32)
    Commander(probe, standing)
    field = {name: i for i, name in enumerate(SCENARIO_FIELDS)}
    graph.spin_until(lambda: bool(scenario) and scenario[-1].data[field["finished"]] > 0.5, 120)
    graph.spin_until(lambda: len(aw) >= len(scenario) and len(ir7) >= len(scenario))
    label = scenario[-1].layout.dim[0].label
    assert "protocols:" + ",".join(SCENARIO_PROTOCOLS) in label
    assert "endings:" + ",".join(ATTACK_ENDINGS) in label
    assert {m.data[field["protocol"]] for m in scenario} == {SCENARIO_PROTOCOLS.index(protocol)}
    assert ATTACK_ENDINGS[int(scenario[-1].data[field["ended_by"]])] == "caught"
    sound = np.array([m.data[field["sound_on"]] > 0.5 for m in scenario])
    heard = np.array([m.data for m in aw[: len(scenario)]]) > CS_ON_THRESHOLD
    near = np.array([m.data for m in ir7[: len(scenario)]]) > 0.1
    first_near = int(np.flatnonzero(near)[0]) if near.any() else None
    if protocol in ("delay", "trace"):
        # The sound before the speaker comes near; once IR7 reads 0.6 (0.14 m, past the half
        # range where trace_gap_s = 0 stops it) it still plays in delay conditioning only.
        close = int(np.flatnonzero(np.array([m.data for m in ir7]) > 0.6)[0])
        assert heard[:first_near].any()
        assert heard[close] == (protocol == "delay")
    elif protocol == "backward":
        assert heard.any() and int(np.flatnonzero(heard)[0]) > first_near
    elif protocol == "unpaired":
        assert heard.any() and not (heard & near).any()
    elif protocol == "cs_only":
        assert heard.any() and first_near is None
    elif protocol == "us_only":
        assert not heard.any() and not sound.any() and near.any()
    elif protocol == "other_tone":
        assert sound.any() and not heard.any() and near.any()


def test_lockstep_steps_only_on_the_command_stamped_with_the_current_tick(graph) -> None:
    """docs/interfaces.md, Timing: an unstamped command, one for an earlier tick and one for a
    tick to come are dropped (not applied, not taken as the answer); the one stamped with the
    tick lockstep waits for is applied and steps the simulation."""
    from amos_common.tick_clock import TickClock
    from amos_sim_bridge.sim_bridge_node import _stamp

    bridge = start_bridge(graph, lockstep_timeout_s=100.0)
    probe = graph.probe()
    clock = TickClock(probe)
    probe.record(Topics.IR7, Float32)  # lockstep starts once its sensors have a listener
    publisher = probe.publisher(Topics.JOINT_COMMANDS, JointState)
    probe.wait_for_subscribers(Topics.JOINT_COMMANDS)
    tr1 = JOINT_NAMES.index("TR1")

    def command(value: float, stamp=None) -> JointState:
        message = JointState(name=["TR1"], position=[value])
        if stamp is not None:
            message.header.stamp = stamp
        return message

    graph.spin_until(lambda: clock.stamp is not None, 30)  # tick 0 is out
    publisher.publish(command(0.1, clock.stamp))
    graph.spin_until(lambda: bridge.sim.tick == 1 and clock.seconds > 0.0, 30)
    strays = [command(0.4), command(0.4, _stamp(0.0)), command(0.4, _stamp(5.0))]
    for stray in strays:
        publisher.publish(stray)
    graph.spin_until(lambda: bridge.event_totals.get("stray_commands", 0) == len(strays), 30)
    assert bridge.sim.tick == 1 and bridge.sim.joint_command()[tr1] == 0.1
    publisher.publish(command(0.2, clock.stamp))
    graph.spin_until(lambda: bridge.sim.tick == 2, 30)
    assert bridge.sim.joint_command()[tr1] == 0.2


def test_odometry_twist_is_in_base_link_while_the_robot_turns(graph) -> None:
    """nav_msgs/Odometry carries its twist in child_frame_id (base_link): for a turning robot
    the twist, carried back into odom by the heading, must retrace the path of the poses."""
    from amos_cpg.motor import LocomotionController
    from amos_description.geometry import yaw_of

    start_bridge(graph)
    probe = graph.probe()
    odom = probe.record(Topics.ODOM, Odometry)
    controller = LocomotionController(pattern="turn_left")

    def turning(_tick: int) -> JointState:
        return JointState(name=list(JOINT_NAMES), position=list(controller.step(1.0, None)))

    Commander(probe, turning)
    graph.spin_until(lambda: len(odom) >= 14 * 12, timeout_s=180)
    yaw = np.unwrap([yaw_of(_quaternion(m)) for m in odom])
    assert yaw[-1] - yaw[0] > math.radians(60), "the robot did not turn"
    dt = 1.0 / RATE_HZ
    position = np.array([[m.pose.pose.position.x, m.pose.pose.position.y] for m in odom])
    body = np.array([[m.twist.twist.linear.x, m.twist.twist.linear.y] for m in odom])
    # The body-frame velocities carried back into odom by each tick's heading, and integrated
    # (trapezoids): they must retrace the path the poses took. Read as odom-frame velocities
    # instead, they would point up to 60 degrees off by the end.
    world = np.stack(
        [
            np.cos(yaw) * body[:, 0] - np.sin(yaw) * body[:, 1],
            np.sin(yaw) * body[:, 0] + np.cos(yaw) * body[:, 1],
        ],
        axis=1,
    )
    travelled = np.sum((world[1:] + world[:-1]) / 2.0, axis=0) * dt
    displacement = position[-1] - position[0]
    # Measured here: 0.25 m of the poses' 0.31 m (sampling one instant per tick of a swaying
    # gait falls short), against 0.003 m with the twist left in odom: 0.1 m tells them apart.
    assert travelled == pytest.approx(displacement, abs=0.1)
    turned = float(np.sum([m.twist.twist.angular.z for m in odom][1:]) * dt)
    # The yaw rate is the same in both frames (planar turning): measured 8.1 of 9.3 rad.
    assert turned == pytest.approx(yaw[-1] - yaw[0], rel=0.2)


def _quaternion(message: Odometry) -> tuple[float, float, float, float]:
    o = message.pose.pose.orientation
    return (o.x, o.y, o.z, o.w)
