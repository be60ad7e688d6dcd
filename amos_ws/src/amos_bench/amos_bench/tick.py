"""Tick regularity in realtime mode: the whole graph as processes, the bridge on the wall clock.

The bridge runs as ``amos_bench.bridge``: the sim_bridge_node class, parameters and
executor, with the start and end of each tick callback timed inside the process. The tick is
the start of the callback (what the timer and the executor achieve); a probe also records the
DDS source timestamp of each ``sensors/aw`` message, the tick's last publication (what a
subscriber sees: later by the simulation step, and jittered by the step's own variation).
Alongside runs a plain 14 Hz sleep loop in a process of its own (amos_bench.reference): what any
loop on this machine achieves at the same moment, so that the machine's share is visible.

From each series of times:
- ``std_ms``: the standard deviation of the period between consecutive ticks;
- ``worst_late_ms``: the largest lateness against the ideal grid of the rate, in phase with the
  ticks (a constant offset is not lateness); ``missed_ticks``: periods with no tick at all
  (see tick_statistics)."""

from __future__ import annotations

import sys
import time
import uuid
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import rclpy
from amos_common.lifecycle import make_executor, tear_down
from amos_common.names import TICK_RATE_HZ, NodeNames, Topics
from amos_common.qos import TICK_QOS
from rclpy.context import Context
from rclpy.node import Node
from std_msgs.msg import Float32

from amos_bench import bridge, common
from amos_bench.common import CONTROLLER, MemoryLog, private_namespace

#: Ticks ignored at the start (the controller's first answers, the first predator attack).
WARMUP_S = 2.0


class TickProbe(Node):
    """Notes, for each ``sensors/aw`` of the bridge, when it was sent (its source timestamp)
    and when it arrived here: the bridge's tick times and their delivery."""

    def __init__(self, context: Context, namespace: str) -> None:
        super().__init__(
            f"bench_tick_probe_{uuid.uuid4().hex[:6]}",
            namespace=namespace,
            context=context,
            start_parameter_services=False,
        )
        self.source_ns: list[int] = []
        self.arrival_s: list[float] = []
        self.create_subscription(Float32, Topics.AW, self._on_aw, TICK_QOS)

    def _on_aw(self, message: Float32, info: Any) -> None:
        self.arrival_s.append(time.monotonic())
        self.source_ns.append(int(info["source_timestamp"]))

    def reset(self) -> None:
        self.source_ns.clear()
        self.arrival_s.clear()


#: A tick this much before its slot on the grid still counts as on time (jitter).
EARLY_TOLERANCE_S = 0.003


def tick_statistics(times_s: Sequence[float], rate_hz: float = TICK_RATE_HZ) -> dict[str, Any]:
    """Period statistics, lateness and missed ticks (ms) of tick times ``times_s``.

    Lateness is measured against the grid t0 + phase + k / rate_hz, with the phase the ticks'
    typical position within a period (their circular mean), so that a constant offset is not
    lateness. Each tick belongs to the last slot that began before it (less a small tolerance
    for early jitter); a slot with no tick is missed (the ROS timer skips a period it overran
    instead of firing twice), and the tick after it counts as that slot's, late by a period or
    more."""
    times = np.asarray(times_s, dtype=float)
    if times.size < 3:
        return {"ticks": int(times.size), "std_ms": None, "worst_late_ms": None}
    period = 1.0 / rate_hz
    periods_ms = np.diff(times) * 1000.0
    elapsed = times - times[0]
    angles = 2.0 * np.pi * np.mod(elapsed, period) / period
    phase = np.mod(np.angle(np.mean(np.exp(1j * angles))), 2.0 * np.pi) / (2.0 * np.pi) * period
    slots = np.floor((elapsed - phase + EARLY_TOLERANCE_S) / period)
    # A tick after a missed slot is counted as that slot's tick, so a period late or more.
    skipped = np.concatenate(([0.0], np.maximum(np.diff(slots) - 1.0, 0.0)))
    lateness_ms = (np.maximum(elapsed - phase - slots * period, 0.0) + skipped * period) * 1000.0
    missed = int(skipped.sum())
    return {
        "ticks": int(times.size),
        "mean_period_ms": round(float(periods_ms.mean()), 4),
        "std_ms": round(float(periods_ms.std()), 4),
        #: 1.4826 x the median absolute deviation: the std a single stall does not dominate.
        "robust_std_ms": round(
            float(1.4826 * np.median(np.abs(periods_ms - np.median(periods_ms)))), 4
        ),
        "min_period_ms": round(float(periods_ms.min()), 3),
        "max_period_ms": round(float(periods_ms.max()), 3),
        "median_late_ms": round(float(np.median(lateness_ms)), 3),
        "p99_late_ms": round(float(np.percentile(lateness_ms, 99)), 3),
        "worst_late_ms": round(float(lateness_ms.max()), 3),
        "late_over_10ms": int(np.sum(lateness_ms > 10.0)),
        "missed_ticks": missed,
    }


def realtime(
    duration_s: float,
    launcher: Sequence[str],
    log_dir: Path,
    memory: MemoryLog,
    executor_kind: str,
    loaded: bool = False,
) -> dict[str, Any]:
    """Run the whole graph in realtime mode for ``duration_s`` (after a warm-up); with
    ``loaded``, a CPU burner keeps one core busy for the whole run."""
    namespace = private_namespace("tick")
    context = Context()
    rclpy.init(context=context)
    # The probe reads the DDS source timestamps, which rclpy 7.1's EventsExecutor cannot pass
    # to a callback (SystemError): it is always spun by the waitset executor. Its own timing
    # does not enter the figures.
    executor = make_executor(context=context, kind="single")
    probe = TickProbe(context, namespace)
    executor.add_node(probe)
    parameters = {NodeNames.SIM_BRIDGE: {"mode": "realtime", "stop_when_finished": False}}
    log_dir.mkdir(parents=True, exist_ok=True)
    tick_log = log_dir / "bridge_ticks.txt"
    env = {"AMOS_EXECUTOR": executor_kind, bridge.LOG_ENV: str(tick_log)}
    programs = {NodeNames.SIM_BRIDGE: [sys.executable, "-m", "amos_bench.bridge"]}
    try:
        with (
            common.cpu_burner(loaded),
            common.node_processes(
                launcher,
                namespace,
                (*CONTROLLER, NodeNames.SIM_BRIDGE),
                log_dir,
                parameters,
                env,
                programs,
            ) as running,
        ):

            def check() -> None:
                common.check_alive(running, log_dir)
                memory.sample(running)

            common.spin_until(
                executor, lambda: len(probe.source_ns) > 0, 60.0, "the first tick", check
            )
            common.spin_for(executor, WARMUP_S, check)
            probe.reset()
            window = (time.monotonic_ns(), 0)
            with common.reference_loop("sleep", duration_s) as reference:
                common.spin_for(executor, duration_s, check)
            window = (window[0], time.monotonic_ns())
            memory.sample(running)
    finally:
        tear_down(executor, [probe], context)
    # The bridge's own record: when each tick callback started (the tick) and ended.
    starts, ends = [], []
    for start, end in bridge.read_tick_log(tick_log):
        if window[0] <= start <= window[1]:
            starts.append(start * 1e-9)
            ends.append(end * 1e-9)
    result = tick_statistics(starts)
    result["clock"] = "start of the bridge's tick callback (timed inside the bridge process)"
    durations_ms = (np.asarray(ends) - np.asarray(starts)) * 1000.0
    result["callback_ms"] = common.summary(durations_ms)
    # What subscribers see: the publication of sensors/aw, the last message of a tick, after
    # the simulation step (so the step's own jitter adds to it).
    source = [ns * 1e-9 for ns in probe.source_ns]
    stamped = bool(source) and all(ns > 0 for ns in probe.source_ns)
    result["published"] = tick_statistics(source if stamped else probe.arrival_s)
    result["published"]["clock"] = "DDS source timestamp" if stamped else "probe arrival"
    #: A plain 14 Hz sleep loop run alongside: the machine's floor under the same conditions.
    result["reference_sleep_loop"] = reference.result
    result.update(duration_s=duration_s, loaded=loaded)
    return result
