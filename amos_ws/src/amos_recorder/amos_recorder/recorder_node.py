"""recorder_node: records every topic of the graph to a rosbag2 bag and one row per tick to a table.

Among the graph's topics are those a viewer (Foxglove's 3D panel, RViz through ``ros2 bag
play``) needs to show the robot walking, recorded live like the rest: ``robot_description`` and
``/tf_static`` (latched) and ``/tf`` (``odom`` -> ``base_link`` from the simulator, every link
from the state publisher), so a recorder that is killed keeps what it has written.
"""

from __future__ import annotations

import math
import shutil
import struct
import time
from pathlib import Path
from typing import Any

from amos_common.diagnostics import DiagnosticsPublisher, Report
from amos_common.lifecycle import run_node
from amos_common.loggers import input_loggers
from amos_common.names import (
    DEFAULT_NAMESPACE,
    WARN_THROTTLE_S,
    NodeNames,
    Scenario,
    Topics,
    decode_scenario,
)
from amos_common.parameters import ParamSpec, ValidatedParameters
from amos_common.qos import LATCHED_QOS, TF_QOS, TICK_QOS
from amos_common.robot import JOINT_NAMES
from amos_description.geometry import yaw_of
from diagnostic_msgs.msg import DiagnosticArray
from nav_msgs.msg import Odometry
from rclpy.node import Node
from rclpy.qos import QoSProfile
from rclpy.serialization import deserialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float32, Float32MultiArray, String
from tf2_msgs.msg import TFMessage
from visualization_msgs.msg import Marker

from amos_recorder.bag import BAG_FOLDER, BagWriter, type_name
from amos_recorder.recording import TickTable, scenario_columns

#: Every topic of the graph: relative name -> (type, QoS). /clock comes first: the bridge
#: publishes it first in each tick, and an executor that finds several messages ready takes
#: them in subscription order, so the new tick's row opens before its other values arrive.
RECORDED_TOPICS: dict[str, tuple[type, Any]] = {
    Topics.CLOCK: (Clock, TICK_QOS),
    Topics.AW: (Float32, TICK_QOS),
    Topics.IR7: (Float32, TICK_QOS),
    Topics.SENSORS_RAW: (Float32MultiArray, TICK_QOS),
    Topics.CS: (Float32, TICK_QOS),
    Topics.US: (Float32, TICK_QOS),
    Topics.RHO1: (Float32, LATCHED_QOS),
    Topics.V: (Float32, TICK_QOS),
    Topics.JOINT_COMMANDS: (JointState, TICK_QOS),
    Topics.JOINT_STATES: (JointState, TICK_QOS),
    Topics.ODOM: (Odometry, TICK_QOS),
    Topics.PREDATOR_DISTANCE: (Float32, TICK_QOS),
    Topics.SCENARIO: (Float32MultiArray, TICK_QOS),
    Topics.OBSTACLE_LEFT: (Float32, TICK_QOS),
    Topics.OBSTACLE_RIGHT: (Float32, TICK_QOS),
    Topics.OBSTACLE_DISTANCE: (Float32, TICK_QOS),
    Topics.PREDATOR_MARKER: (Marker, TICK_QOS),
    Topics.DIAGNOSTICS: (DiagnosticArray, QoSProfile(depth=100)),
    # Latched as robot_state_publisher and tf2 offer them, so they stay latched on replay.
    Topics.ROBOT_DESCRIPTION: (String, LATCHED_QOS),
    Topics.TF_STATIC: (TFMessage, LATCHED_QOS),
    Topics.TF: (TFMessage, TF_QOS),
}


def reader_qos(offered: QoSProfile) -> QoSProfile:
    """The recorder's subscription to a topic offered with ``offered`` (which the bag records):
    the same policies, with a queue at least as deep as a tick topic's. rho1 is latched at depth
    1 and published every tick: a recorder a few ticks behind the graph (in lockstep nothing
    waits for it) found only the newest in its queue and filed it ticks early."""
    return QoSProfile(
        history=offered.history,
        depth=max(offered.depth, TICK_QOS.depth),
        reliability=offered.reliability,
        durability=offered.durability,
    )


_FLOAT_COLUMNS = {
    Topics.AW: "aw_raw",
    Topics.IR7: "ir7_raw",
    Topics.CS: "cs",
    Topics.US: "us",
    Topics.RHO1: "rho1",
    Topics.V: "v",
    Topics.PREDATOR_DISTANCE: "predator_distance",
    Topics.OBSTACLE_DISTANCE: "obstacle_distance",
}
_TC_INDEX = JOINT_NAMES.index("TR1")


#: CDR encapsulation header of little-endian plain CDR (what Fast DDS writes on x86 and ARM).
_CDR_LE = b"\x00\x01"
_FLOAT32 = struct.Struct("<f")
_TIME = struct.Struct("<iI")
_UINT32 = struct.Struct("<I")
_POSE = struct.Struct("<7d")


def _cdr_float32(data: bytes) -> float:
    """std_msgs/Float32.data from the serialized message, without building a message object
    (about 30 times faster than deserialize_message; the same value)."""
    if data[:2] == _CDR_LE and len(data) >= 8:
        return _FLOAT32.unpack_from(data, 4)[0]
    return deserialize_message(data, Float32).data


def _cdr_clock(data: bytes) -> tuple[int, int]:
    """rosgraph_msgs/Clock as (sec, nanosec), from the serialized message."""
    if data[:2] == _CDR_LE and len(data) >= 12:
        return _TIME.unpack_from(data, 4)
    clock = deserialize_message(data, Clock).clock
    return clock.sec, clock.nanosec


def _cdr_header_stamp(data: bytes, message_type: type) -> tuple[int, int]:
    """header.stamp (sec, nanosec) of a message that begins with a std_msgs/Header, from the
    serialized message."""
    if data[:2] == _CDR_LE and len(data) >= 12:
        return _TIME.unpack_from(data, 4)
    stamp = deserialize_message(data, message_type).header.stamp
    return stamp.sec, stamp.nanosec


def _cdr_odom_pose(data: bytes) -> tuple[float, float, float, float, float, float, float, float]:
    """(stamp s, x, y, z, qx, qy, qz, qw) of a nav_msgs/Odometry from the serialized message:
    header.stamp, then two strings (frame ids), then pose.pose, each field aligned as plain CDR
    aligns it (to its size, counted from the end of the 4-byte encapsulation header)."""
    if data[:2] == _CDR_LE:
        try:
            sec, nanosec = _TIME.unpack_from(data, 4)
            offset = 12
            for _ in range(2):  # header.frame_id, child_frame_id
                offset += -(offset - 4) % 4
                (length,) = _UINT32.unpack_from(data, offset)
                offset += 4 + length
            offset += -(offset - 4) % 8
            return (sec + nanosec * 1e-9, *_POSE.unpack_from(data, offset))
        except struct.error:
            pass
    odom = deserialize_message(data, Odometry)
    p, q = odom.pose.pose.position, odom.pose.pose.orientation
    stamp = odom.header.stamp.sec + odom.header.stamp.nanosec * 1e-9
    return (stamp, p.x, p.y, p.z, q.x, q.y, q.z, q.w)


PARAMETERS: tuple[ParamSpec, ...] = (
    ParamSpec(
        "out_dir",
        "",
        "folder for the bag (bag/) and timeseries.csv; empty = write neither",
        read_only=True,
    ),
)


class RecorderNode(Node):
    """Subscribes to every topic of the graph (RECORDED_TOPICS): writes each message to the bag
    and keeps one row per tick (/clock) of the table (amos_recorder.recording.TickTable),
    written with the bag at close."""

    def __init__(self, **node_options: Any) -> None:
        node_options.setdefault("namespace", DEFAULT_NAMESPACE)
        super().__init__(NodeNames.RECORDER, **node_options)
        self.params = ValidatedParameters(self, PARAMETERS)
        self.table = TickTable()
        #: The newest sim/scenario message (None before the first).
        self.scenario: Scenario | None = None
        self._input_loggers = input_loggers(self, ("scenario",))
        self.ticks = 0
        self.wall_start = time.monotonic()
        self.sim_time = 0.0
        #: The newest /clock in ns: what each message of its tick is logged at in the bag.
        self._tick_ns = 0
        #: The newest tick begun (ns); -1 before the first.
        self._begun_ns = -1
        self._last_pose: tuple[float, float, float] | None = None
        self.messages = 0
        self._bag: BagWriter | None = None
        out_dir = self.params["out_dir"]
        if out_dir:
            self._bag = self._open_bag(Path(out_dir) / BAG_FOLDER)
        self._full_names = {topic: self.resolve_topic_name(topic) for topic in RECORDED_TOPICS}
        self._recorded_subscriptions: dict[str, Any] = {}
        for topic, (message_type, qos) in RECORDED_TOPICS.items():
            if self._bag is not None:
                self._bag.add_topic(self._full_names[topic], type_name(message_type), qos)
            self._recorded_subscriptions[topic] = self.create_subscription(
                message_type,
                topic,
                lambda data, t=topic, k=message_type: self._on_message(t, k, data),
                reader_qos(qos),
                raw=True,
            )
        self._diagnostics = DiagnosticsPublisher(self, self._report)

    def _open_bag(self, path: Path) -> BagWriter:
        """A new bag at ``path``; an earlier run's bag there is kept as ``bag.previous``."""
        path.parent.mkdir(parents=True, exist_ok=True)
        if path.exists():
            previous = path.with_name(f"{path.name}.previous")
            shutil.rmtree(previous, ignore_errors=True)
            path.replace(previous)
            self.get_logger().info(f"kept the earlier bag as {previous}")
        return BagWriter(path)

    def _report(self) -> Report:
        report = Report(values={"ticks": self.ticks, "messages": self.messages})
        report.values["bag"] = str(self._bag.path) if self._bag is not None else "(none)"
        return report

    def _on_message(self, topic: str, message_type: type, data: bytes) -> None:
        # The hot path of a recorded run (14 messages a tick): the small messages are read
        # straight from their CDR bytes (docs/performance.md).
        self.messages += 1
        if topic == Topics.CLOCK:  # a new tick: it and the rest of the tick are logged at it
            self._begin_tick(*_cdr_clock(data))
        elif topic == Topics.ODOM:
            self._on_odometry(data)
        stamp = self._tick_ns
        if topic in _FLOAT_COLUMNS:
            self.table.update(**{_FLOAT_COLUMNS[topic]: _cdr_float32(data)})
        elif topic == Topics.JOINT_COMMANDS:
            # The answer to the tick it is stamped with (cpg_node stamps the tick's sim time).
            command = deserialize_message(data, JointState)
            if len(command.position) > _TC_INDEX:
                answered = command.header.stamp.sec + command.header.stamp.nanosec * 1e-9
                self.table.answer(answered, m_tc=command.position[_TC_INDEX])
        elif topic == Topics.SCENARIO:
            self._on_scenario(deserialize_message(data, Float32MultiArray).data)
        if self._bag is not None:
            self._bag.write(self._full_names[topic], stamp, data)

    def _on_odometry(self, data: bytes) -> None:
        # The bridge publishes /clock first and the odometry next. An odometry of a tick not
        # yet begun means that tick's /clock comes late (a clock reader that matched the
        # bridge's writer only after the sample was written gets it again later): the
        # odometry begins the tick, so that its values and its answer find their row.
        sec, nanosec = _cdr_header_stamp(data, Odometry)
        if sec * 1_000_000_000 + nanosec > self._begun_ns:
            self._begin_tick(sec, nanosec)
        self._on_odom(*_cdr_odom_pose(data))

    def _begin_tick(self, sec: int, nanosec: int) -> None:
        """Close the open row and open the tick at sec.nanosec; a tick already begun (its late
        /clock after its odometry) is not begun again."""
        tick_ns = sec * 1_000_000_000 + nanosec
        if tick_ns == self._begun_ns:
            return
        self._begun_ns = self._tick_ns = tick_ns
        self.sim_time = sec + nanosec * 1e-9
        self.table.start_tick(self.sim_time)
        self.ticks += 1

    def _on_scenario(self, data: Any) -> None:
        try:
            self.scenario = decode_scenario(data)
        except ValueError as error:
            self._input_loggers["scenario"].warning(
                f"{error}; keeping the previous one", throttle_duration_sec=WARN_THROTTLE_S
            )
            return
        self.table.update(**scenario_columns(self.scenario))

    def _on_odom(
        self, t: float, x: float, y: float, z: float, qx: float, qy: float, qz: float, qw: float
    ) -> None:
        """Forward speed from the displacement over the tick, along the heading: the
        instantaneous twist swings with the gait and, sampled at 14 Hz, misstates the mean."""
        yaw = yaw_of((qx, qy, qz, qw))
        speed = 0.0
        if self._last_pose is not None and t > self._last_pose[2]:
            x0, y0, t0 = self._last_pose
            speed = ((x - x0) * math.cos(yaw) + (y - y0) * math.sin(yaw)) / (t - t0)
        self._last_pose = (x, y, t)
        self.table.update(forward_speed=speed, x=x, y=y)

    def hears(self, topics: tuple[str, ...]) -> bool:
        """Each of ``topics`` has a publisher, and every publisher the graph knows of has been
        matched by this recorder's subscription: its first message will be recorded. (Knowing
        of a publisher is not enough: until the subscription has matched it, a best-effort
        message from it is dropped, and a tick's row loses it.)"""
        for topic in topics:
            known = self.count_publishers(topic)
            if known == 0 or self._recorded_subscriptions[topic].get_publisher_count() < known:
                return False
        return True

    @property
    def finished(self) -> bool:
        return self.scenario is not None and self.scenario.is_finished

    def close(self) -> None:
        self.table.close_tick()
        if self.params["out_dir"]:
            self.table.write_csv(Path(self.params["out_dir"]) / "timeseries.csv")
        if self._bag is not None:
            self._bag.close()
            self._bag = None


def main(args: list[str] | None = None) -> int:
    return run_node(RecorderNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
