"""Transforms (amos_description.frames) as the messages TF carries: tf2_msgs/TFMessage of
geometry_msgs/TransformStamped, the one conversion the state publisher and the simulator's
odometry transform share."""

from __future__ import annotations

from collections.abc import Sequence

from builtin_interfaces.msg import Time
from geometry_msgs.msg import TransformStamped
from tf2_msgs.msg import TFMessage

from amos_description.frames import Transform


def transform_stamped(transform: Transform, stamp: Time) -> TransformStamped:
    """``transform`` (child in parent) as a TransformStamped stamped ``stamp``."""
    message = TransformStamped()
    message.header.stamp = stamp
    message.header.frame_id = transform.parent
    message.child_frame_id = transform.child
    t, r = message.transform.translation, message.transform.rotation
    t.x, t.y, t.z = transform.translation
    r.x, r.y, r.z, r.w = transform.rotation
    return message


def tf_message(transforms: Sequence[Transform], stamp: Time) -> TFMessage:
    """One TFMessage of ``transforms``, every one stamped ``stamp``."""
    return TFMessage(transforms=[transform_stamped(t, stamp) for t in transforms])
