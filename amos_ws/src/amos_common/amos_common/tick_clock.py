"""The identity of a tick: the simulated time the bridge publishes on /clock first in each tick.

The controller's topics between the bridge and cpg_node (CS, US, v) are std_msgs/Float32, which
carry no stamp; a node that must know which tick it is computing (cpg_node, to stamp the joint
command that answers the tick; ico_node, to tell a silence from a stall) takes it from its own
subscription of /clock: the newest tick it has heard of. In lockstep that is exactly the tick
whose sensors caused the input: the bridge publishes /clock(k) before the sensors of tick k, and
/clock(k+1) only after the command answering tick k has reached it (docs/interfaces.md, Timing).

The subscription is reliable and independent of ``use_sim_time`` (rclpy's own one, for the
node's clock, is best effort with a depth of 1), so the stamp is the tick's simulated time
whether the node's clock runs on simulated or on wall time.
"""

from __future__ import annotations

from builtin_interfaces.msg import Time
from rclpy.node import Node
from rosgraph_msgs.msg import Clock

from amos_common.names import Topics
from amos_common.qos import TICK_QOS


class TickClock:
    """The newest /clock a node has received (None before the first)."""

    def __init__(self, node: Node) -> None:
        self._stamp: Time | None = None
        self._nanoseconds: int | None = None
        node.create_subscription(Clock, Topics.CLOCK, self._on_clock, TICK_QOS)

    def _on_clock(self, message: Clock) -> None:
        self._stamp = message.clock
        self._nanoseconds = message.clock.sec * 1_000_000_000 + message.clock.nanosec

    @property
    def stamp(self) -> Time | None:
        """The newest tick's simulated time as a message stamp; None while no /clock came."""
        return self._stamp

    @property
    def seconds(self) -> float | None:
        """The newest tick's simulated time in seconds; None while no /clock came."""
        return None if self._nanoseconds is None else self._nanoseconds * 1e-9
