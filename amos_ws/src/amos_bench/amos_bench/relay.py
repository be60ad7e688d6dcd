"""A node that only passes std_msgs/Float32 on: the transport floor of the latency benchmark.

    python -m amos_bench.relay IN_TOPIC OUT_TOPIC --ros-args -r __ns:=/NS

Three relays in a row, between a probe's publisher and its subscriber, make four deliveries
between processes, as sensors -> preprocess -> ico -> cpg -> probe does, with no computation and
one message per hop. Spun by the executor $AMOS_EXECUTOR picks, like every node.
"""

from __future__ import annotations

import sys
import uuid

import rclpy
from amos_common.lifecycle import run_node
from amos_common.qos import TICK_QOS
from rclpy.node import Node
from std_msgs.msg import Float32


class Relay(Node):
    """Publishes on ``out_topic`` each message it receives on ``in_topic``, untouched."""

    def __init__(self, in_topic: str, out_topic: str) -> None:
        super().__init__(f"bench_relay_{uuid.uuid4().hex[:6]}", start_parameter_services=False)
        publisher = self.create_publisher(Float32, out_topic, TICK_QOS)
        self.create_subscription(Float32, in_topic, publisher.publish, TICK_QOS)


def main(argv: list[str] | None = None) -> int:
    args = sys.argv if argv is None else argv
    plain = rclpy.utilities.remove_ros_args(args)
    if len(plain) != 3:
        print(__doc__, file=sys.stderr)
        return 2
    return run_node(lambda: Relay(plain[1], plain[2]), args)


if __name__ == "__main__":
    sys.exit(main())
