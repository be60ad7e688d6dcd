"""The recording as a rosbag2 bag: ``bag/metadata.yaml`` and one MCAP file, written with
``rosbags`` (which knows the Jazzy message types, tf2_msgs included, without ROS installed).

Messages are stored as the CDR bytes that arrived. Every topic's offered QoS goes into
metadata.yaml, so that ``ros2 bag play`` offers it again: the latched ρ1, robot_description and
/tf_static stay latched on replay.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability
from rosbags.interfaces import QosTime as RosbagsTime
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

#: The Jazzy message types, as rosbags knows them.
TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
#: rosbag2's metadata format of Jazzy (with ros_distro and custom_data).
BAG_VERSION = 9
#: The folder of the bag inside a run's folder.
BAG_FOLDER = "bag"

_UNSET = RosbagsTime(0, 0)  # rmw's "default" duration: no deadline, lifespan or lease


def bag_qos(profile: QoSProfile) -> Qos:
    """An rclpy QoS profile as the rosbag2 metadata records it."""
    history = {
        HistoryPolicy.KEEP_LAST: QosHistory.KEEP_LAST,
        HistoryPolicy.KEEP_ALL: QosHistory.KEEP_ALL,
    }[profile.history]
    reliability = {
        ReliabilityPolicy.RELIABLE: QosReliability.RELIABLE,
        ReliabilityPolicy.BEST_EFFORT: QosReliability.BEST_EFFORT,
    }[profile.reliability]
    durability = {
        DurabilityPolicy.VOLATILE: QosDurability.VOLATILE,
        DurabilityPolicy.TRANSIENT_LOCAL: QosDurability.TRANSIENT_LOCAL,
    }[profile.durability]
    return Qos(
        history,
        profile.depth,
        reliability,
        durability,
        _UNSET,
        _UNSET,
        QosLiveliness.AUTOMATIC,
        _UNSET,
        False,
    )


def type_name(message_type: type) -> str:
    """``pkg/msg/Type`` of an rclpy message class."""
    return f"{message_type.__module__.split('.')[0]}/msg/{message_type.__name__}"


class BagWriter:
    """One rosbag2 bag being written. Register each topic once, then write messages to it."""

    def __init__(self, path: Path) -> None:
        self.path = Path(path)
        self._writer = Writer(self.path, version=BAG_VERSION, storage_plugin=StoragePlugin.MCAP)
        self._writer.open()
        self._connections: dict[str, Any] = {}

    def add_topic(self, topic: str, msgtype: str, qos: QoSProfile) -> None:
        self._connections[topic] = self._writer.add_connection(
            topic, msgtype, typestore=TYPESTORE, offered_qos_profiles=[bag_qos(qos)]
        )

    def write(self, topic: str, stamp_ns: int, data: bytes | memoryview) -> None:
        """Write serialized (CDR) ``data`` received on ``topic``."""
        self._writer.write(self._connections[topic], stamp_ns, data)

    def close(self) -> None:
        self._writer.close()
