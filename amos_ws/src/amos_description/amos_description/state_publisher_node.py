"""state_publisher: robot_state_publisher's three topics from the AMOS description.

For machines without robot_state_publisher (the PyPI wheels); where ROS 2 Jazzy is installed,
the launch file starts the real one with the same description and prefix. Both publish:

- ``robot_description``: the URDF (std_msgs/String; reliable, transient local, depth 1);
- ``/tf_static``: every fixed joint once (transient local, depth 1), stamped when published;
- ``/tf``: every movable joint that a ``joint_states`` names, at its position, stamped with
  that message's stamp (reliable, volatile, depth 100), as tf2's broadcasters offer them.
"""

from __future__ import annotations

import math
from typing import Any

from amos_common.diagnostics import DiagnosticsPublisher, EventCounts, Report, counts_report
from amos_common.lifecycle import run_node
from amos_common.loggers import input_loggers
from amos_common.names import DEFAULT_NAMESPACE, WARN_THROTTLE_S, NodeNames, Topics
from amos_common.parameters import ParamSpec, ValidatedParameters
from amos_common.qos import LATCHED_QOS, TF_QOS, TICK_QOS
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import String
from tf2_msgs.msg import TFMessage

from amos_description.frames import RobotFrames, with_prefix
from amos_description.robot_model import URDF_PATH
from amos_description.tf_message import tf_message

PARAMETERS: tuple[ParamSpec, ...] = (
    ParamSpec(
        "frame_prefix",
        "",
        "put before every frame name, as robot_state_publisher's frame_prefix (the launch file "
        "gives '<namespace>/' outside the default namespace)",
    ),
)


class StatePublisherNode(Node):
    """The robot description, its fixed frames (/tf_static) and, for each joint_states, the
    frames of the joints it names (/tf), computed from the URDF (amos_description.frames)."""

    def __init__(self, **node_options: Any) -> None:
        node_options.setdefault("namespace", DEFAULT_NAMESPACE)
        super().__init__(NodeNames.STATE_PUBLISHER, **node_options)
        self._description = URDF_PATH.read_text(encoding="utf-8")
        self._frames = RobotFrames.from_urdf(URDF_PATH)
        self._input_loggers = input_loggers(self, ("joint_states",))
        self._events = EventCounts()
        self._description_pub = self.create_publisher(String, Topics.ROBOT_DESCRIPTION, LATCHED_QOS)
        self._static_pub = self.create_publisher(TFMessage, Topics.TF_STATIC, LATCHED_QOS)
        self._tf_pub = self.create_publisher(TFMessage, Topics.TF, TF_QOS)
        self.params = ValidatedParameters(self, PARAMETERS, check=self._check, apply=self._apply)
        self._apply(self.params.values)  # sets self._prefix
        self._description_pub.publish(String(data=self._description))
        self.create_subscription(JointState, Topics.JOINT_STATES, self._on_joint_states, TICK_QOS)
        self._diagnostics = DiagnosticsPublisher(self, self._report)
        self.get_logger().info(
            f"publishing {self.resolve_topic_name(Topics.ROBOT_DESCRIPTION)}, {Topics.TF_STATIC} "
            f"and {Topics.TF} from {URDF_PATH.name} (frame prefix '{self._prefix}')"
        )

    def _check(self, values: dict[str, Any]) -> None:
        prefix = values["frame_prefix"]
        if any(c.isspace() for c in prefix) or prefix.startswith("/"):
            raise ValueError(
                f"frame_prefix {prefix!r}: a TF frame name has no spaces and no leading '/'"
            )

    def _apply(self, values: dict[str, Any]) -> None:
        """Take the prefix; the fixed frames are published again under it."""
        self._prefix = values["frame_prefix"]
        static = with_prefix(self._frames.static_transforms(), self._prefix)
        self._static_pub.publish(tf_message(static, self.get_clock().now().to_msg()))

    def _report(self) -> Report:
        return counts_report(self._events.take_window(), self._events.total, Report())

    def _on_joint_states(self, message: JointState) -> None:
        try:
            if len(message.position) != len(message.name):
                raise ValueError(f"{len(message.name)} names but {len(message.position)} positions")
            positions = dict(zip(message.name, message.position))
            bad = sorted(name for name, q in positions.items() if not math.isfinite(q))
            if bad:
                raise ValueError(f"not finite: {', '.join(bad)}")
        except ValueError as error:
            self._events.add("joint_states_refused")
            self._input_loggers["joint_states"].warning(
                f"joint_states refused ({error}); no /tf for it",
                throttle_duration_sec=WARN_THROTTLE_S,
            )
            return
        moving = with_prefix(self._frames.given_transforms(positions), self._prefix)
        if moving:
            self._tf_pub.publish(tf_message(moving, message.header.stamp))


def main(args: list[str] | None = None) -> int:
    return run_node(StatePublisherNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
