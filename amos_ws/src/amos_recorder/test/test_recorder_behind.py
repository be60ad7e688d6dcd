"""A recorder behind the graph (a loaded machine: in lockstep nothing waits for it) still has
every value of a tick in its queue when it gets to that tick, rho1 among them: rho1 is latched
and offered at depth 1 (which the bag keeps), but the recorder's own queue is deeper.

Seen in a CI-like run under load before: ρ1 filed 4 and 14 rows before the US onset that
raised it, the bag showing the recorder's rho1 reader handed the newest value at older ticks.
"""

from __future__ import annotations

import time

import rclpy
from amos_common.lifecycle import make_executor
from amos_common.names import Topics
from amos_common.qos import LATCHED_QOS, TICK_QOS
from amos_recorder.recorder_node import RecorderNode
from builtin_interfaces.msg import Time
from rclpy.context import Context
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Float32

TICK_NS = 71_428_571
TICKS = 10
NAMESPACE = "/recorder_behind_test"


def _spin_until(executor, predicate, what: str, timeout_s: float = 10.0) -> None:
    deadline = time.monotonic() + timeout_s
    while not predicate():
        assert time.monotonic() < deadline, f"no {what} within {timeout_s} s"
        executor.spin_once(timeout_sec=0.01)


def test_ten_ticks_behind_every_rho1_lands_in_its_own_row() -> None:
    context = Context()
    rclpy.init(context=context)
    recorder = RecorderNode(context=context, namespace=NAMESPACE)
    source = Node("ticks", namespace=NAMESPACE, context=context)
    observer = Node("observer", namespace=NAMESPACE, context=context)
    # The waitset executor takes one message of each ready subscription in turn, in the
    # recorder's subscription order (/clock first). rclpy 7.1.6's EventsExecutor takes a
    # backlog that was queued before it ran topic by topic instead (measured here), which
    # says nothing about the queue's depth; in the recorded runs its events come interleaved.
    recorder_executor = make_executor(context, kind="single")
    observer_executor = make_executor(context, kind="single")
    try:
        recorder_executor.add_node(recorder)
        observer_executor.add_node(observer)
        clock = source.create_publisher(Clock, Topics.CLOCK, TICK_QOS)
        rho1 = source.create_publisher(Float32, Topics.RHO1, LATCHED_QOS)
        seen: list[float] = []
        every = QoSProfile(depth=100, durability=DurabilityPolicy.TRANSIENT_LOCAL)
        observer.create_subscription(Float32, Topics.RHO1, lambda m: seen.append(m.data), every)
        _spin_until(
            observer_executor,
            lambda: clock.get_subscription_count() == 1 and rho1.get_subscription_count() == 2,
            "recorder and observer matched",
        )
        for tick in range(TICKS):  # the recorder is not spun meanwhile: ten ticks behind
            clock.publish(Clock(clock=Time(sec=0, nanosec=tick * TICK_NS)))
            rho1.publish(Float32(data=0.125 * tick))
        # The observer, in the same process, hears them on the same path: all have arrived.
        _spin_until(observer_executor, lambda: len(seen) == TICKS, "the ten rho1 at the observer")
        _spin_until(recorder_executor, lambda: recorder.ticks == TICKS, "the ten ticks")
        for _ in range(2 * TICKS):  # what else is ready (nothing, once all twenty are taken)
            recorder_executor.spin_once(timeout_sec=0.01)
        recorder.table.close_tick()
        assert recorder.messages == 2 * TICKS
        assert [row["rho1"] for row in recorder.table.rows] == [0.125 * k for k in range(TICKS)]
    finally:
        for executor in (recorder_executor, observer_executor):
            executor.shutdown()
        for node in (recorder, source, observer):
            node.destroy_node()
        rclpy.shutdown(context=context)
