"""The hardware bridge against the emulated bus: bus time, CPU, memory and overruns at 14 Hz.

``bus_emulator --physics first-order`` at 1 Mbps and ``hardware_bridge_node`` each run as a
process of their own (as ``ros2 run`` starts them). The window is split in two halves: the
robot limp, then armed (``~/torque_on``) with standing commands published at 14 Hz from the
bench process. The bridge's /diagnostics (once a second) gives the bus time of its servo sync
read (the median, p99 and max of that second's ticks) and its overrun count; the CPU time and
resident memory of its process come from /proc (amos_bench.usage).

Aggregation over the window (:func:`aggregate`): the median of the per-second medians, the
99th percentile of the per-second p99s (at 14 ticks a second, each is about that second's
largest tick: an upper estimate of the ticks' p99), and the largest per-second maximum.
"""

from __future__ import annotations

import math
import statistics
import subprocess
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import rclpy
from amos_common.lifecycle import make_executor, tear_down
from amos_common.names import TICK_RATE_HZ, NodeNames, Topics
from amos_common.qos import TICK_QOS
from amos_common.robot import JOINT_NAMES
from amos_experiment.node_launch import node_command, program, start_node, stop_nodes
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.context import Context
from rclpy.node import Node
from rclpy.qos import QoSProfile
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger

from amos_bench import common
from amos_bench.common import MemoryLog, private_namespace
from amos_bench.usage import UsageLog

BRIDGE = NodeNames.HARDWARE_BRIDGE
EMULATOR = "bus_emulator"
BAUD_RATE = 1_000_000
#: Seconds after the bridge's first report before the window opens (set-up reads, imports).
WARMUP_S = 3.0
#: Seconds after ~/torque_on before the armed half is measured (the 2 s arming ramp, and 1 s).
ARM_SETTLE_S = 3.0
SAMPLE_EVERY_S = 1.0
AGGREGATION = (
    "per-second figures from the bridge's /diagnostics over the window: median = median of "
    "the per-second medians, p99 = 99th percentile of the per-second p99s (~ each second's "
    "largest of 14 ticks: an upper estimate), max = largest per-second max"
)


def _finite(reports: Sequence[Mapping[str, float]], key: str) -> list[float]:
    return [r[key] for r in reports if isinstance(r.get(key), float) and math.isfinite(r[key])]


def aggregate(reports: Sequence[Mapping[str, float]]) -> dict[str, Any]:
    """Bus time over a window from the bridge's per-second reports (``bus_read_ms_median``,
    ``bus_read_ms_p99``, ``bus_read_ms_max``); None for a figure no report gives."""
    medians = _finite(reports, "bus_read_ms_median")
    p99s = _finite(reports, "bus_read_ms_p99")
    maxima = _finite(reports, "bus_read_ms_max")
    return {
        "reports": len(reports),
        "median_ms": round(statistics.median(medians), 3) if medians else None,
        "p99_ms": round(float(np.percentile(p99s, 99)), 3) if p99s else None,
        "max_ms": round(max(maxima), 3) if maxima else None,
    }


def overrun_in_window(before: Mapping[str, float] | None, last: Mapping[str, float]) -> int:
    """Ticks overrun between the report ``before`` the window (None: since start) and the
    ``last`` one, from their ``ticks_overrun_total``."""
    start = 0.0 if before is None else before.get("ticks_overrun_total", 0.0)
    return int(last.get("ticks_overrun_total", 0.0) - start)


def _value(text: str) -> float | str:
    try:
        return float(text)
    except ValueError:
        return text


class BridgeProbe(Node):
    """Keeps the bridge's /diagnostics reports (with the time each came), calls its
    ``~/torque_on`` and publishes standing joint commands at 14 Hz once told to."""

    def __init__(self, context: Context, namespace: str) -> None:
        super().__init__(
            "hardware_bench_probe",
            namespace=namespace,
            context=context,
            start_parameter_services=False,
        )
        self.bridge_name = f"{namespace}/{BRIDGE}"
        self.reports: list[tuple[float, dict[str, float | str]]] = []
        self.commanding = False
        self.commands_sent = 0
        self.torque_on = self.create_client(Trigger, f"{self.bridge_name}/torque_on")
        self._commands = self.create_publisher(JointState, Topics.JOINT_COMMANDS, TICK_QOS)
        self.create_subscription(
            DiagnosticArray, Topics.DIAGNOSTICS, self._on_diagnostics, QoSProfile(depth=100)
        )
        self.create_timer(1.0 / TICK_RATE_HZ, self._command)

    def _on_diagnostics(self, message: DiagnosticArray) -> None:
        for status in message.status:
            if status.name == self.bridge_name:
                values = {kv.key: _value(kv.value) for kv in status.values}
                self.reports.append((time.monotonic(), values))

    def _command(self) -> None:
        if not self.commanding:
            return
        message = JointState(name=list(JOINT_NAMES), position=[0.0] * len(JOINT_NAMES))
        message.header.stamp = self.get_clock().now().to_msg()
        self._commands.publish(message)
        self.commands_sent += 1

    def between(self, start: float, end: float) -> list[dict[str, float | str]]:
        return [values for at, values in self.reports if start <= at < end]

    def last_before(self, moment: float) -> dict[str, float | str] | None:
        earlier = [values for at, values in self.reports if at < moment]
        return earlier[-1] if earlier else None


def _wait_for_emulator(
    process: subprocess.Popen, log: Path, link: Path, timeout_s: float = 30.0
) -> None:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if process.poll() is not None:
            raise RuntimeError(f"{EMULATOR} exited with {process.returncode}; see {log}")
        if link.exists() and "baud, physics" in log.read_text(errors="replace"):
            return
        time.sleep(0.1)
    raise TimeoutError(f"{EMULATOR} not serving {link} within {timeout_s} s; see {log}")


def run(
    minutes: float,
    launcher: Sequence[str],
    log_dir: Path,
    memory: MemoryLog | None = None,
    out: Callable[[str], None] = print,
) -> dict[str, Any]:
    """The hardware section's figures: ``minutes`` of window, half limp, half armed."""
    log_dir.mkdir(parents=True, exist_ok=True)
    namespace = private_namespace("hardware")
    link = log_dir / "servo_bus"
    half_s = minutes * 60.0 / 2.0
    emulator_log = log_dir / f"{EMULATOR}.log"
    emulator = start_node(
        [
            *program(launcher, EMULATOR),
            "--link",
            str(link),
            "--baud",
            str(BAUD_RATE),
            "--physics",
            "first-order",
        ],
        emulator_log,
    )
    running: dict[str, subprocess.Popen] = {EMULATOR: emulator}
    context = Context()
    rclpy.init(context=context)
    executor = make_executor(context=context)
    probe = BridgeProbe(context, namespace)
    executor.add_node(probe)
    usage = {"limp": UsageLog(), "armed": UsageLog()}
    try:
        _wait_for_emulator(emulator, emulator_log, link)
        bridge_command = node_command(
            launcher, BRIDGE, namespace, {"port": str(link), "baud_rate": BAUD_RATE}
        )
        running[BRIDGE] = start_node(bridge_command, log_dir / f"{BRIDGE}.log")

        def check() -> None:
            common.check_alive(running, log_dir)

        common.spin_until(executor, lambda: bool(probe.reports), 60.0, "the bridge's report", check)
        common.spin_for(executor, WARMUP_S, check)

        def measure(log: UsageLog, seconds: float) -> tuple[float, float]:
            start = time.monotonic()
            end = start + seconds
            next_sample = start
            while (now := time.monotonic()) < end:
                if now >= next_sample:
                    log.sample(running, now)
                    if memory is not None:
                        memory.sample({BRIDGE: running[BRIDGE]})
                    next_sample += SAMPLE_EVERY_S
                executor.spin_once(timeout_sec=min(0.1, end - now))
                check()
            log.sample(running)
            return start, time.monotonic()

        out(f"hardware: limp, {half_s:g} s")
        limp = measure(usage["limp"], half_s)
        future = probe.torque_on.call_async(Trigger.Request())
        common.spin_until(executor, future.done, 10.0, "~/torque_on", check)
        answer = future.result()
        if answer is None or not answer.success:
            raise RuntimeError(f"~/torque_on refused: {answer and answer.message}")
        probe.commanding = True
        common.spin_for(executor, ARM_SETTLE_S, check)
        out(f"hardware: armed, standing commands at {TICK_RATE_HZ:g} Hz, {half_s:g} s")
        armed = measure(usage["armed"], half_s)
        # The report covering the window's last second comes up to a second later.
        ended = time.monotonic()
        common.spin_until(
            executor, lambda: probe.reports[-1][0] > ended, 5.0, "the last report", check
        )
        last_report = probe.reports[-1][1]
        before = probe.last_before(limp[0])
        rss_max = max(
            (s.rss_mb for log in usage.values() for s in log.samples.get(BRIDGE, [])), default=None
        )
    finally:
        probe.commanding = False
        tear_down(executor, [probe], context)
        stop_nodes([running[BRIDGE]] if BRIDGE in running else [])
        stop_nodes([emulator])

    window = probe.between(limp[0], armed[1] + SAMPLE_EVERY_S)
    phases = {
        "limp": probe.between(limp[0] + SAMPLE_EVERY_S, limp[1]),
        "armed": probe.between(armed[0] + SAMPLE_EVERY_S, armed[1]),
    }

    def cpu(phase: str, name: str) -> float | None:
        return usage[phase].cpu_percent(name)

    return {
        "window_s": round(armed[1] - limp[0], 1),
        "baud_rate": BAUD_RATE,
        "physics": "first-order",
        "bus_read_ms": {**aggregate(window), "aggregation": AGGREGATION},
        "bus_read_ms_by_phase": {phase: aggregate(r) for phase, r in phases.items()},
        "cpu_percent": {"limp": cpu("limp", BRIDGE), "armed": cpu("armed", BRIDGE)},
        "cpu_percent_emulator": {"limp": cpu("limp", EMULATOR), "armed": cpu("armed", EMULATOR)},
        "rss_mb": None if rss_max is None else round(rss_max, 1),
        "ticks_overrun": overrun_in_window(before, last_report),
        "ticks_overrun_since_start": int(last_report.get("ticks_overrun_total", 0.0)),
        "corrupt_replies_total": int(last_report.get("corrupt_replies_total", 0.0)),
        "commands_refused_total": int(last_report.get("commands_refused_total", 0.0)),
        "torque_at_end": last_report.get("torque"),
        "commands_sent": probe.commands_sent,
        "measured": (
            "bus time: the bridge's servo sync read per tick; CPU: utime+stime from /proc over "
            "each half (limp; armed with standing commands at 14 Hz); RSS: largest VmRSS sampled"
        ),
    }
