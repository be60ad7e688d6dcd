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

One clock per process (:func:`shared_tick_clock`): the nodes of a composed process (run_nodes
with several nodes) share one TickClock, whose one /clock subscription also sets the ROS time of
every node's clock, the work each node's own rclpy TimeSource did with a /clock subscription of
its own. Each node's ``use_sim_time`` still reads and acts as before: its TimeSource, detached
from /clock, still switches the node's clock between simulated and wall time; only the
simulated time comes from the shared subscription. A node alone in its process (``run_node``,
the tests) keeps its own TickClock and TimeSource, exactly as before.
"""

from __future__ import annotations

import contextlib
import weakref
from collections.abc import Iterator

from builtin_interfaces.msg import Time
from rclpy.clock import Clock as RosClock
from rclpy.context import Context
from rclpy.node import Node
from rclpy.time import Time as RosTime
from rosgraph_msgs.msg import Clock

from amos_common.names import Topics
from amos_common.qos import TICK_QOS


class TickClock:
    """The newest /clock a node has received (None before the first).

    ``TickClock(node)`` subscribes through ``node``; ``TickClock()`` subscribes through the
    first node it :meth:`serve`\\ s (the shared clock of a process)."""

    def __init__(self, node: Node | None = None) -> None:
        self._stamp: Time | None = None
        self._nanoseconds: int | None = None
        self._subscribed = False
        #: The ROS clocks this subscription drives (those of the nodes it :meth:`drive`\ s).
        self._ros_clocks: list[RosClock] = []
        if node is not None:
            self.serve(node)

    def serve(self, node: Node) -> TickClock:
        """Give ``node`` this clock: the first node served holds the /clock subscription."""
        if not self._subscribed:
            node.create_subscription(Clock, Topics.CLOCK, self._on_clock, TICK_QOS)
            self._subscribed = True
        return self

    def drive(self, node: Node) -> None:
        """Set the ROS time of ``node``'s clock from this subscription, in place of the node's
        own TimeSource's /clock subscription (destroyed; the TimeSource still switches the clock
        between simulated and wall time when ``use_sim_time`` changes)."""
        self.serve(node)
        time_source = getattr(node, "_time_source", None)  # rclpy.node.Node's, since Foxy
        if time_source is None:
            return  # an rclpy that keeps its TimeSource elsewhere: leave the node as it is
        time_source.detach_node()
        clock = node.get_clock()
        if self._nanoseconds is not None:
            clock.set_ros_time_override(RosTime.from_msg(self._stamp))
        self._ros_clocks.append(clock)

    def _on_clock(self, message: Clock) -> None:
        self._stamp = message.clock
        self._nanoseconds = message.clock.sec * 1_000_000_000 + message.clock.nanosec
        if self._ros_clocks:
            now = RosTime.from_msg(message.clock)
            for clock in self._ros_clocks:
                clock.set_ros_time_override(now)

    @property
    def stamp(self) -> Time | None:
        """The newest tick's simulated time as a message stamp; None while no /clock came."""
        return self._stamp

    @property
    def seconds(self) -> float | None:
        """The newest tick's simulated time in seconds; None while no /clock came."""
        return None if self._nanoseconds is None else self._nanoseconds * 1e-9


#: The shared TickClock of each context that composes several nodes (see shared_tick_clock).
_SHARED: weakref.WeakKeyDictionary[Context, TickClock] = weakref.WeakKeyDictionary()


@contextlib.contextmanager
def shared_tick_clock(context: Context) -> Iterator[TickClock]:
    """While open, every node of ``context`` that asks :func:`tick_clock` gets the one
    TickClock yielded; call its :meth:`TickClock.drive` for each node once built."""
    if context in _SHARED:
        raise RuntimeError("this context already shares a tick clock")
    _SHARED[context] = shared = TickClock()
    try:
        yield shared
    finally:
        _SHARED.pop(context, None)


def tick_clock(node: Node) -> TickClock:
    """The TickClock of ``node``: its process's shared one where :func:`shared_tick_clock` is
    open for its context, else one of its own (a subscription of its own)."""
    shared = _SHARED.get(node.context)
    return TickClock(node) if shared is None else shared.serve(node)
