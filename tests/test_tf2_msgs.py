"""tf2_msgs as the bridge's /tf uses it: the upstream Jazzy definitions, from wherever they come.

On the PyPI set-up setup.sh builds amos_ws/src/tf2_msgs with the wheels' rosidl; on a sourced
Jazzy it is the system's. Either way a TFMessage must go from one rclpy node to another intact,
and the type must be upstream's: its name, fields and type hash (RIHS01, which covers every
nested type and is what DDS peers compare) are checked against rosbags, which carries the
Jazzy definitions on its own, and a message rclpy serialises must read back in rosbags.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from ament_index_python.packages import get_package_share_directory
from geometry_msgs.msg import TransformStamped
from rclpy.node import Node
from rclpy.qos import QoSProfile
from rclpy.serialization import serialize_message
from rosbags.interfaces import Nodetype
from rosbags.typesys import Stores, get_typestore
from tf2_msgs.msg import TF2Error, TFMessage

TYPE_NAME = "tf2_msgs/msg/TFMessage"
#: The bridge's /tf publisher and the recorder's /tf topic offer this QoS.
TF_QOS = QoSProfile(depth=100)
TYPESTORE = get_typestore(Stores.ROS2_JAZZY)


class _TfPublisher(Node):
    def __init__(self, **kwargs) -> None:
        super().__init__("tf_publisher", **kwargs)
        self.publisher = self.create_publisher(TFMessage, "tf", TF_QOS)


def _transform(parent: str, child: str, sec: int, nanosec: int, xyz, xyzw) -> TransformStamped:
    message = TransformStamped()
    message.header.stamp.sec, message.header.stamp.nanosec = sec, nanosec
    message.header.frame_id, message.child_frame_id = parent, child
    t, r = message.transform.translation, message.transform.rotation
    t.x, t.y, t.z = xyz
    r.x, r.y, r.z, r.w = xyzw
    return message


# Floats only: Jazzy checks no field type unless ROS_PYTHON_CHECK_FIELDS=1, and an int in a
# float64 field goes to the wire as garbage on Python 3.12 (0 became 5e-324 here).
SENT = TFMessage(
    transforms=[
        _transform(
            "odom", "base_link", 12, 345_678_901, (1.25, -0.5, 0.0625), (0.0, 0.0, 0.6, 0.8)
        ),
        _transform("base_link", "leg_R1", 12, 345_678_901, (0.1, -0.2, 0.3), (0.5, 0.5, 0.5, 0.5)),
    ]
)


def _fields(transform) -> tuple:
    t, r = transform.transform.translation, transform.transform.rotation
    stamp = transform.header.stamp
    return (
        (stamp.sec, stamp.nanosec),
        transform.header.frame_id,
        transform.child_frame_id,
        (t.x, t.y, t.z),
        (r.x, r.y, r.z, r.w),
    )


@pytest.mark.graph
def test_a_tf_message_goes_from_one_node_to_another_with_every_field(graph) -> None:
    sender = graph.add(_TfPublisher)
    probe = graph.probe()
    received = probe.record("tf", TFMessage, TF_QOS)
    probe.wait_for_publishers("tf")
    # The type as the graph names it is the one rosbags (and so a bag or a viewer) knows.
    types = dict(probe.get_topic_names_and_types())
    assert types[f"{graph.namespace}/tf"] == [TYPE_NAME]
    assert TYPE_NAME in TYPESTORE.fielddefs
    sender.publisher.publish(SENT)
    graph.spin_until(lambda: len(received) == 1)
    (message,) = received
    assert [_fields(t) for t in message.transforms] == [_fields(t) for t in SENT.transforms]
    assert message == SENT


def _rosidl_type(node: tuple) -> str:
    """A rosbags field type in the spelling of rosidl's get_fields_and_field_types()."""
    kind, detail = node
    if kind == Nodetype.BASE:
        name, bound = detail
        return f"{name}<={bound}" if bound else name
    if kind == Nodetype.NAME:
        package, _, name = detail.split("/")
        return f"{package}/{name}"
    if kind == Nodetype.SEQUENCE:
        inner, bound = detail
        return f"sequence<{_rosidl_type(inner)}{f', {bound}' if bound else ''}>"
    inner, length = detail
    return f"{_rosidl_type(inner)}[{length}]"


@pytest.mark.parametrize("message_type", [TFMessage, TF2Error], ids=lambda t: t.__name__)
def test_fields_constants_and_type_hash_are_upstream_jazzys(message_type: type) -> None:
    name = f"tf2_msgs/msg/{message_type.__name__}"
    constants, fields = TYPESTORE.fielddefs[name]
    assert message_type.get_fields_and_field_types() == {
        field: _rosidl_type(node) for field, node in fields
    }
    assert {c: getattr(message_type, c) for c, _, _ in constants} == {
        c: value for c, _, value in constants
    }
    # The hash rosidl generated from the .msg that was built (installed beside it).
    share = Path(get_package_share_directory("tf2_msgs"))
    description = json.loads((share / "msg" / f"{message_type.__name__}.json").read_text())
    hashes = {h["type_name"]: h["hash_string"] for h in description["type_hashes"]}
    assert hashes[name] == TYPESTORE.hash_rihs01(name)


def test_a_message_rclpy_serialises_reads_back_in_rosbags() -> None:
    message = TYPESTORE.deserialize_cdr(serialize_message(SENT), TYPE_NAME)
    # rosbags' message objects have the same attributes as rclpy's.
    assert [_fields(t) for t in message.transforms] == [_fields(t) for t in SENT.transforms]
