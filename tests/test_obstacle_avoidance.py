"""Obstacle avoidance through the topics: IR1..IR6 on sensors/raw -> preprocess_node's obstacle
neurons -> cpg_node ``reactive`` -> the robot in the arena, in lockstep."""

from __future__ import annotations

import math

import numpy as np
import pytest
from amos_common.names import Topics
from amos_common.robot import SENSOR_INDEX, SENSOR_LABELS
from amos_cpg.cpg_node import CpgNode
from amos_cpg.motor import LocomotionController
from amos_description.geometry import yaw_of
from amos_preprocess.obstacle import ObstacleNetwork
from amos_preprocess.preprocess_node import PreprocessNode
from amos_testing import VAnswerer, set_parameter, start_bridge
from nav_msgs.msg import Odometry
from sensor_msgs.msg import JointState
from std_msgs.msg import Float32, Float32MultiArray, MultiArrayDimension

pytestmark = pytest.mark.graph

IR_LABELS = ("IR1", "IR2", "IR3", "IR4", "IR5", "IR6")


def raw_message(ir: dict[str, float]) -> Float32MultiArray:
    values = np.zeros(len(SENSOR_LABELS))
    for label, value in ir.items():
        values[SENSOR_INDEX[label]] = value
    message = Float32MultiArray(data=[float(v) for v in values])
    message.layout.dim = [MultiArrayDimension(label="sensors:" + " ".join(SENSOR_LABELS))]
    return message


def test_preprocess_turns_the_infrared_readings_into_the_two_obstacle_outputs(graph) -> None:
    graph.add(PreprocessNode)
    probe = graph.probe()
    left = probe.record(Topics.OBSTACLE_LEFT, Float32)
    right = probe.record(Topics.OBSTACLE_RIGHT, Float32)
    raw = probe.publisher(Topics.SENSORS_RAW, Float32MultiArray)
    probe.wait_for_subscribers(Topics.SENSORS_RAW)
    probe.wait_for_publishers(Topics.OBSTACLE_LEFT)
    probe.wait_for_publishers(Topics.OBSTACLE_RIGHT)
    # A box ahead on the left, then one on the right too (a corner), then garbage, then nothing.
    script = (
        [{"IR2": 0.5}] * 6 + [{"IR2": 0.5, "IR1": 0.8}] * 6 + [{"IR2": math.nan}] * 3 + [{}] * 12
    )
    golden = ObstacleNetwork()
    expected = []
    held = [0.0] * 6
    for readings in script:
        message = raw_message(readings)
        values = [message.data[SENSOR_INDEX[label]] for label in IR_LABELS]
        if all(math.isfinite(v) for v in values):
            held = values
        expected.append(golden.step(held))
        before = len(right)
        raw.publish(message)
        graph.spin_until(lambda before=before: len(right) > before)
    outputs = list(zip([m.data for m in left], [m.data for m in right]))
    np.testing.assert_allclose(outputs, expected, atol=1e-6)  # Float32 on the wire
    assert outputs[5][0] > 0.5 and outputs[5][1] == 0.0
    assert outputs[11][1] == 0.0  # the corner: the left side won and holds the right off
    assert outputs[14][0] > 0.5  # the garbage ticks held the last good readings
    assert outputs[-1] == (0.0, 0.0)


def test_bad_infrared_and_obstacle_inputs_are_refused_with_a_throttled_warning(
    graph, capfd
) -> None:
    graph.add(PreprocessNode)
    graph.add(CpgNode, reactive=True)
    probe = graph.probe()
    left = probe.record(Topics.OBSTACLE_LEFT, Float32)
    commands = probe.record(Topics.JOINT_COMMANDS, JointState)
    raw = probe.publisher(Topics.SENSORS_RAW, Float32MultiArray)
    v = probe.publisher(Topics.V, Float32)
    for topic in (Topics.SENSORS_RAW, Topics.V):
        probe.wait_for_subscribers(topic)
    probe.wait_for_publishers(Topics.JOINT_COMMANDS)
    probe.wait_for_publishers(Topics.OBSTACLE_LEFT)
    bad = [raw_message({"IR2": math.inf}), Float32MultiArray(data=[0.5] * 7)]
    for k in range(20):
        raw.publish(bad[k % 2])
        v.publish(Float32(data=0.0))
        graph.spin_until(lambda k=k: len(commands) > k)
    # The obstacle outputs went out every tick (holding the readings of rest: 0).
    assert len(left) == 20 and all(m.data == 0.0 for m in left)
    log = capfd.readouterr().err
    refused = [line for line in log.splitlines() if "sensors/raw refused" in line]
    assert 1 <= len(refused) <= 3, log


def _reactive_cpg(graph) -> tuple[CpgNode, list[JointState], dict[str, object]]:
    """cpg_node with reactive on, its commands recorded, publishers of v and both obstacles."""
    node = graph.add(CpgNode, reactive=True)
    probe = graph.probe()
    commands = probe.record(Topics.JOINT_COMMANDS, JointState)
    publishers = {
        topic: probe.publisher(topic, Float32)
        for topic in (Topics.V, Topics.OBSTACLE_LEFT, Topics.OBSTACLE_RIGHT)
    }
    for topic in publishers:
        probe.wait_for_subscribers(topic)
    probe.wait_for_publishers(Topics.JOINT_COMMANDS)
    return node, commands, publishers


def test_reactive_cpg_refuses_bad_obstacle_outputs_and_holds_the_last_ones(graph, capfd) -> None:
    _, commands, publishers = _reactive_cpg(graph)
    golden = LocomotionController()
    expected = []
    for tick, left in enumerate([1.0] * 3 + [math.nan, 7.0, -1.0] * 5):
        expected.append(golden.step(0.0, (1.0, 0.0)))  # the 1.0 held through the garbage
        publishers[Topics.V].publish(Float32(data=0.0))
        publishers[Topics.OBSTACLE_LEFT].publish(Float32(data=left))
        publishers[Topics.OBSTACLE_RIGHT].publish(Float32(data=0.0))
        graph.spin_until(lambda tick=tick: len(commands) > tick)
    np.testing.assert_allclose([c.position for c in commands], expected, atol=1e-12)
    log = capfd.readouterr().err
    refused = [line for line in log.splitlines() if "obstacle_left refused" in line]
    assert 1 <= len(refused) <= 3, log


def test_reactive_cpg_waits_for_v_and_both_obstacles_and_turns_away(graph) -> None:
    node, commands, publishers = _reactive_cpg(graph)
    golden = LocomotionController()
    expected = []
    for tick in range(60):
        obstacles = (1.0, 0.0) if tick >= 20 else (0.0, 0.0)
        expected.append(golden.step(0.0, obstacles))
        publishers[Topics.V].publish(Float32(data=0.0))
        publishers[Topics.OBSTACLE_LEFT].publish(Float32(data=obstacles[0]))
        if tick == 0:  # v and one obstacle output: the tick is not complete yet
            graph.spin_until(lambda: node._pending.keys() == {"v", "obstacle_left"})
            assert commands == []
        publishers[Topics.OBSTACLE_RIGHT].publish(Float32(data=obstacles[1]))
        graph.spin_until(lambda tick=tick: len(commands) > tick)
    positions = np.array([c.position for c in commands])
    np.testing.assert_allclose(positions, expected, atol=1e-12)
    # Reactive off (set at run time): the obstacle outputs are ignored, each v answered at once.
    assert set_parameter(graph, "cpg_node", "reactive", False).successful
    count = len(commands)
    for _ in range(5):
        expected.append(golden.step(0.0))
        publishers[Topics.OBSTACLE_LEFT].publish(Float32(data=1.0))
        publishers[Topics.V].publish(Float32(data=0.0))
        graph.spin_until(lambda count=count: len(commands) > count)
        count = len(commands)
    positions = np.array([c.position for c in commands])
    np.testing.assert_allclose(positions, expected, atol=1e-12)


def _arena_run(graph, reactive: bool, seconds: float) -> tuple[list[float], list[Odometry]]:
    start_bridge(graph, world="arena", seed=ARENA_SEED)
    graph.add(PreprocessNode)
    graph.add(CpgNode, reactive=reactive)
    probe = graph.probe()
    distance = probe.record(Topics.OBSTACLE_DISTANCE, Float32)
    odom = probe.record(Topics.ODOM, Odometry)
    VAnswerer(probe, v=1.0)
    graph.spin_until(lambda: len(distance) >= seconds * 14, timeout_s=240)
    return [m.data for m in distance], odom


#: This seed's arena has the nearest obstacle 1.4 m ahead of the start (docs/arena.md).
ARENA_SEED = 2


def test_in_the_arena_the_reactive_robot_turns_away_and_never_touches(graph) -> None:
    """v = 1 (fast walking, 0.17 m/s) for 20 s. Reactive off, the same walk touches an obstacle
    after about 6 s (the next test)."""
    distance, odom = _arena_run(graph, reactive=True, seconds=20)
    assert min(distance) > 0.002
    yaws = [
        yaw_of(
            [
                o.pose.pose.orientation.x,
                o.pose.pose.orientation.y,
                o.pose.pose.orientation.z,
                o.pose.pose.orientation.w,
            ]
        )
        for o in odom
    ]
    assert max(abs(y) for y in yaws) > math.radians(45)  # it turned away


def test_in_the_arena_without_avoidance_the_robot_walks_into_an_obstacle(graph) -> None:
    distance, _ = _arena_run(graph, reactive=False, seconds=20)
    assert min(distance) <= 0.002
