"""End-to-end latency of the controller: raw sensor message in, the joint command it causes out.

A probe publishes ``sensors/aw`` and ``sensors/ir7`` at 14 Hz in a private namespace and times
each ``joint_commands`` message against the send that caused it, through the three hops
preprocess -> ico -> cpg. The nodes run either as separate processes (started as ``ros2 run``
would) or spun with the probe in this one process.
"""

from __future__ import annotations

import itertools
import os
import subprocess
import sys
import time
import uuid
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import rclpy
from amos_common.lifecycle import make_executor, tear_down
from amos_common.names import TICK_RATE_HZ, Topics
from amos_common.qos import TICK_QOS
from amos_experiment.node_launch import start_node, stop_nodes
from rclpy.context import Context
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Float32

from amos_bench import common
from amos_bench.common import CONTROLLER, MemoryLog, private_namespace

#: Answers that must come through before the measurement starts (the last hops may still be
#: matching when the probe first sees the whole chain in the graph; first calls are slow).
WARMUP_TICKS = 14
#: The sound is on for this many ticks of every cycle (the preprocessing sees both levels).
SOUND_CYCLE_TICKS = (28, 42)


class TimedProbe(Node):
    """Sends one message a tick (``_publish``) and times the answer that comes back
    (``_on_answer``); subclasses say what is sent and where the answer comes from."""

    def __init__(self, name: str, context: Context, namespace: str, rate_hz: float) -> None:
        super().__init__(
            f"{name}_{uuid.uuid4().hex[:6]}",
            namespace=namespace,
            context=context,
            start_parameter_services=False,
        )
        self.period_s = 1.0 / rate_hz
        self.latencies_ms: list[float] = []
        #: Sends whose answer had not come when the next tick was due.
        self.missed = 0
        #: Answers that came with no send pending.
        self.unmatched = 0
        self._pending: float | None = None

    def chain_ready(self) -> bool:
        raise NotImplementedError

    def _publish(self) -> None:
        raise NotImplementedError

    def start(self) -> None:
        self.create_timer(self.period_s, self._send)

    def reset(self) -> None:
        self.latencies_ms.clear()
        self.missed = self.unmatched = 0

    def _send(self) -> None:
        if self._pending is not None:
            self.missed += 1
        self._pending = time.perf_counter()
        self._publish()

    def _on_answer(self, message: Any) -> None:
        now = time.perf_counter()
        if self._pending is None:
            self.unmatched += 1
            return
        self.latencies_ms.append((now - self._pending) * 1000.0)
        self._pending = None


class LatencyProbe(TimedProbe):
    """Publishes the raw AW and IR7 readings once per tick; times each joint command."""

    def __init__(self, context: Context, namespace: str, rate_hz: float = TICK_RATE_HZ) -> None:
        super().__init__("bench_probe", context, namespace, rate_hz)
        self.aw_pub = self.create_publisher(Float32, Topics.AW, TICK_QOS)
        self.ir7_pub = self.create_publisher(Float32, Topics.IR7, TICK_QOS)
        self.create_subscription(JointState, Topics.JOINT_COMMANDS, self._on_answer, TICK_QOS)
        self._ticks = 0

    def chain_ready(self) -> bool:
        """Every hop of the chain has a publisher and a subscriber, the probe's ends too."""
        if self.aw_pub.get_subscription_count() == 0 or self.ir7_pub.get_subscription_count() == 0:
            return False
        if self.count_publishers(Topics.JOINT_COMMANDS) == 0:
            return False
        return all(
            self.count_publishers(t) > 0 and self.count_subscribers(t) > 0
            for t in (Topics.CS, Topics.US, Topics.V)
        )

    def _publish(self) -> None:
        on_ticks, cycle = SOUND_CYCLE_TICKS
        aw = 0.9 if self._ticks % cycle < on_ticks else 0.05
        self._ticks += 1
        self.aw_pub.publish(Float32(data=aw))
        self.ir7_pub.publish(Float32(data=0.0))


def _measure(
    executor: Any, probe: TimedProbe, duration_s: float, check: Any = lambda: None
) -> dict[str, Any]:
    """Wait for the chain, let ``probe`` warm up, then time it."""
    common.spin_until(executor, probe.chain_ready, 60.0, "discovery of the chain", check)
    probe.start()
    common.spin_until(
        executor,
        lambda: len(probe.latencies_ms) >= WARMUP_TICKS,
        60.0,
        f"{WARMUP_TICKS} joint commands",
        check,
    )
    probe.reset()
    common.spin_for(executor, duration_s, check)
    result = common.summary(probe.latencies_ms)
    result.update(missed=probe.missed, unmatched=probe.unmatched, duration_s=duration_s)
    return result


def one_process(duration_s: float, executor_kind: str | None = None) -> dict[str, Any]:
    """The three nodes and the probe spun by one executor in this process."""
    from amos_cpg.cpg_node import CpgNode
    from amos_learning.ico_node import IcoNode
    from amos_preprocess.preprocess_node import PreprocessNode

    context = Context()
    rclpy.init(context=context)
    executor = make_executor(context=context, kind=executor_kind)
    namespace = private_namespace("latency_one")
    nodes: list[Node] = []
    try:
        for node_class in (PreprocessNode, IcoNode, CpgNode):
            nodes.append(node_class(context=context, namespace=namespace))
        probe = LatencyProbe(context, namespace)
        nodes.append(probe)
        for node in nodes:
            executor.add_node(node)
        return _measure(executor, probe, duration_s)
    finally:
        tear_down(executor, nodes, context)


def processes(
    duration_s: float,
    launcher: Sequence[str],
    log_dir: Path,
    memory: MemoryLog,
    executor_kind: str,
    executables: Sequence[str] = CONTROLLER,
) -> dict[str, Any]:
    """The three nodes as separate processes (or, with ``executables`` the composed
    controller, in one process of their own); the probe in this process."""
    namespace = private_namespace("latency_proc")
    context = Context()
    rclpy.init(context=context)
    executor = make_executor(context=context, kind=executor_kind)
    probe = LatencyProbe(context, namespace)
    executor.add_node(probe)
    env = {"AMOS_EXECUTOR": executor_kind}
    try:
        with common.node_processes(launcher, namespace, executables, log_dir, env=env) as running:

            def check() -> None:
                common.check_alive(running, log_dir)
                memory.sample(running)

            result = _measure(executor, probe, duration_s, check)
            memory.sample(running)
            return result
    finally:
        tear_down(executor, [probe], context)


#: The relays' topics: the probe publishes the first and times the last.
FLOOR_TOPICS = ("floor/in", "floor/a", "floor/b", "floor/out")


class FloorProbe(TimedProbe):
    """Publishes one Float32 a tick into the relay chain and times its arrival at the end."""

    def __init__(self, context: Context, namespace: str, rate_hz: float = TICK_RATE_HZ) -> None:
        super().__init__("bench_floor_probe", context, namespace, rate_hz)
        self.pub = self.create_publisher(Float32, FLOOR_TOPICS[0], TICK_QOS)
        self.create_subscription(Float32, FLOOR_TOPICS[-1], self._on_answer, TICK_QOS)

    def chain_ready(self) -> bool:
        if self.pub.get_subscription_count() == 0:
            return False
        return all(
            self.count_publishers(t) > 0 and self.count_subscribers(t) > 0 for t in FLOOR_TOPICS
        )

    def _publish(self) -> None:
        self.pub.publish(Float32(data=0.5))


def transport_floor(duration_s: float, log_dir: Path, executor_kind: str) -> dict[str, Any]:
    """Three relay processes that only pass a Float32 on: four deliveries between processes,
    the floor of the controller chain's latency with this executor on this machine."""
    namespace = private_namespace("latency_floor")
    context = Context()
    rclpy.init(context=context)
    executor = make_executor(context=context, kind=executor_kind)
    probe = FloorProbe(context, namespace)
    executor.add_node(probe)
    log_dir.mkdir(parents=True, exist_ok=True)
    env = {**os.environ, "AMOS_EXECUTOR": executor_kind}
    relays: list[subprocess.Popen] = []
    try:
        for i, (source, target) in enumerate(itertools.pairwise(FLOOR_TOPICS)):
            command = [sys.executable, "-m", "amos_bench.relay", source, target]
            command += ["--ros-args", "-r", f"__ns:={namespace}"]
            relays.append(start_node(command, log_dir / f"relay{i}.log", env=env))
        result = _measure(executor, probe, duration_s)
    finally:
        stop_nodes(relays)
        tear_down(executor, [probe], context)
    return result
