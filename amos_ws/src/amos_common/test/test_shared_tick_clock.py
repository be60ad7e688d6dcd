"""One clock per process: the nodes of a composed process share one /clock subscription, which
gives the tick and sets every node's simulated time; a node alone keeps its own two."""

from __future__ import annotations

import time
import uuid

import pytest
import rclpy
from amos_common.lifecycle import make_executor, tear_down
from amos_common.names import Topics
from amos_common.qos import TICK_QOS
from amos_common.tick_clock import TickClock, shared_tick_clock, tick_clock
from builtin_interfaces.msg import Time
from rclpy.context import Context
from rclpy.node import Node
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock

SIM_TIME = [Parameter("use_sim_time", value=True)]


def clock_subscriptions(nodes: list[Node]) -> int:
    return sum(1 for node in nodes for sub in node.subscriptions if sub.topic_name == Topics.CLOCK)


@pytest.fixture
def context():
    context = Context()
    rclpy.init(context=context)
    yield context
    rclpy.try_shutdown(context=context)


def make_node(context: Context, name: str, sim_time: bool = True) -> Node:
    return Node(
        f"{name}_{uuid.uuid4().hex[:6]}",
        context=context,
        parameter_overrides=SIM_TIME if sim_time else [],
    )


def publish_until(executor, publisher, stamp: Time, done, timeout_s: float = 20.0) -> None:
    deadline = time.monotonic() + timeout_s
    while not done():
        assert time.monotonic() < deadline, "no /clock arrived"
        publisher.publish(Clock(clock=stamp))
        executor.spin_once(timeout_sec=0.05)


def test_composed_nodes_share_one_clock_subscription(context: Context) -> None:
    with shared_tick_clock(context) as shared:
        nodes = [make_node(context, name) for name in ("first", "second", "third")]
        ticks = [tick_clock(node) for node in nodes[1:]]
        for node in nodes:
            shared.drive(node)
    assert ticks[0] is ticks[1] is shared
    assert clock_subscriptions(nodes) == 1  # was 3 TimeSources + 2 TickClocks
    assert all(node.get_parameter("use_sim_time").value for node in nodes)
    source = Node(f"clock_source_{uuid.uuid4().hex[:6]}", context=context)
    publisher = source.create_publisher(Clock, Topics.CLOCK, TICK_QOS)
    executor = make_executor(context=context)
    try:
        for node in [*nodes, source]:
            executor.add_node(node)
        stamp = Time(sec=12, nanosec=500_000_000)
        publish_until(executor, publisher, stamp, lambda: shared.seconds == 12.5)
        assert shared.stamp == stamp
        # Every node's clock is on the tick's simulated time, as its own TimeSource made it.
        assert [node.get_clock().now().nanoseconds for node in nodes] == [12_500_000_000] * 3
        # use_sim_time still switches a node's clock: off, wall time; on again, the tick's.
        nodes[2].set_parameters([Parameter("use_sim_time", value=False)])
        assert abs(nodes[2].get_clock().now().nanoseconds * 1e-9 - time.time()) < 5.0
        assert nodes[1].get_clock().now().nanoseconds == 12_500_000_000
        nodes[2].set_parameters([Parameter("use_sim_time", value=True)])
        later = Time(sec=13)
        publish_until(executor, publisher, later, lambda: shared.seconds == 13.0)
        assert nodes[2].get_clock().now().nanoseconds == 13_000_000_000
        assert clock_subscriptions(nodes) == 1  # switching on again subscribed nothing more
    finally:
        tear_down(executor, [*nodes, source], context)


def test_a_node_alone_keeps_its_own_clock_subscriptions(context: Context) -> None:
    node = make_node(context, "alone")
    other = make_node(context, "other", sim_time=False)
    try:
        mine = tick_clock(node)
        assert isinstance(mine, TickClock) and mine is not tick_clock(other)
        # Its TimeSource's and its TickClock's, as before one clock per process.
        assert clock_subscriptions([node]) == 2
        assert clock_subscriptions([other]) == 1
    finally:
        node.destroy_node()
        other.destroy_node()


def test_composed_sharing_ends_with_the_block(context: Context) -> None:
    with shared_tick_clock(context) as shared:
        with pytest.raises(RuntimeError, match="already shares"):
            with shared_tick_clock(context):
                pass
    node = make_node(context, "after", sim_time=False)
    try:
        assert tick_clock(node) is not shared
    finally:
        node.destroy_node()
