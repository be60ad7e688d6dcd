"""A tick whose /clock reaches the recorder late (after the odometry the bridge publishes next)
still gets its values and its answer, in one row."""

from __future__ import annotations

import math

import rclpy
from amos_common.names import Topics
from amos_common.robot import JOINT_NAMES
from amos_recorder.recorder_node import RecorderNode
from builtin_interfaces.msg import Time
from nav_msgs.msg import Odometry
from rclpy.context import Context
from rclpy.serialization import serialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float32

TICK_NS = 71_428_571


def test_an_odometry_begins_its_tick_when_the_clock_comes_late() -> None:
    context = Context()
    rclpy.init(context=context)
    recorder = RecorderNode(context=context, namespace="/late_clock_test")
    try:

        def feed(topic: str, message) -> None:
            recorder._on_message(topic, type(message), serialize_message(message))

        def odometry(nanosec: int) -> Odometry:
            message = Odometry()
            message.header.stamp = Time(sec=0, nanosec=nanosec)
            return message

        command = JointState(name=list(JOINT_NAMES), position=[0.125] * len(JOINT_NAMES))
        command.header.stamp = Time(sec=0, nanosec=0)
        feed(Topics.ODOM, odometry(0))  # tick 0's /clock is not here yet
        feed(Topics.AW, Float32(data=0.25))
        feed(Topics.JOINT_COMMANDS, command)  # the answer to tick 0
        feed(Topics.CLOCK, Clock(clock=Time(sec=0, nanosec=0)))  # late: the same tick
        feed(Topics.CLOCK, Clock(clock=Time(sec=0, nanosec=TICK_NS)))  # on time
        feed(Topics.ODOM, odometry(TICK_NS))  # after its clock: begins nothing
        recorder.table.close_tick()
        rows = recorder.table.rows
        assert [row["t"] for row in rows] == [0.0, TICK_NS * 1e-9]
        assert rows[0]["aw_raw"] == 0.25 and rows[0]["m_tc"] == 0.125
        assert recorder.ticks == 2
        # Tick 1 had no answer yet: it repeats tick 0's (TickTable), not NaN.
        assert not math.isnan(rows[1]["m_tc"])
    finally:
        recorder.destroy_node()
        rclpy.shutdown(context=context)
