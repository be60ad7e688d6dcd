"""The recorder reads small messages straight from their CDR bytes: the same values as
deserialize_message, for every field it uses."""

import math

import pytest
from amos_recorder.recorder_node import _cdr_clock, _cdr_float32, _cdr_odom_pose
from nav_msgs.msg import Odometry
from rclpy.serialization import deserialize_message, serialize_message
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Float32


@pytest.mark.parametrize("value", [0.0, 1.0, -0.3, 0.1, 3.4e38, -math.inf, 1e-45])
def test_float32_as_deserialized(value: float) -> None:
    data = serialize_message(Float32(data=value))
    assert _cdr_float32(data) == deserialize_message(data, Float32).data


@pytest.mark.parametrize(("sec", "nanosec"), [(0, 0), (12, 71_428_571), (2**31 - 1, 999_999_999)])
def test_clock_as_deserialized(sec: int, nanosec: int) -> None:
    message = Clock()
    message.clock.sec, message.clock.nanosec = sec, nanosec
    assert _cdr_clock(serialize_message(message)) == (sec, nanosec)


# Frame ids of every length modulo 8, so that each alignment of the pose is exercised.
@pytest.mark.parametrize("frame_id", ["", "w", "wo", "wor", "worl", "world", "world_", "world_1"])
@pytest.mark.parametrize("child_frame_id", ["", "base_link", "b"])
def test_odometry_pose_as_deserialized(frame_id: str, child_frame_id: str) -> None:
    odom = Odometry()
    odom.header.stamp.sec, odom.header.stamp.nanosec = 7, 500_000_000
    odom.header.frame_id, odom.child_frame_id = frame_id, child_frame_id
    p, q = odom.pose.pose.position, odom.pose.pose.orientation
    p.x, p.y, p.z = 1.25, -0.5, 0.125
    q.x, q.y, q.z, q.w = 0.1, -0.2, 0.3, 0.927
    odom.twist.twist.linear.x = 9.0
    expected = (7.5, 1.25, -0.5, 0.125, 0.1, -0.2, 0.3, 0.927)
    assert _cdr_odom_pose(serialize_message(odom)) == expected
