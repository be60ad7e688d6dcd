"""Load: lockstep results do not depend on a busy machine; realtime keeps its 14 Hz."""

from __future__ import annotations

import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from amos_common.names import TICK_RATE_HZ, Topics
from amos_experiment.run_experiment import ExperimentConfig, run
from rosgraph_msgs.msg import Clock

pytestmark = [pytest.mark.reliability, pytest.mark.graph, pytest.mark.slow]
SHORT_SCENARIO = {"scenario.max_attack_s": 25.0, "scenario.pause_s": 1.0}


@pytest.fixture
def busy_core() -> Iterator[None]:
    """Keeps one core busy (this machine has two) for the duration of a test."""
    burner = subprocess.Popen([sys.executable, "-c", "while True: pass"])
    try:
        yield
    finally:
        burner.kill()
        burner.wait()


def _short_run(tmp_path: Path, name: str) -> dict:
    config = ExperimentConfig(
        attacks=1, namespace=f"/load_{name}_{tmp_path.name}", bridge_parameters=SHORT_SCENARIO
    )
    return run(config, tmp_path / name, in_process=True, out=lambda _: None).columns


def test_lockstep_results_are_the_same_under_load(tmp_path: Path, request) -> None:
    idle = _short_run(tmp_path, "idle")
    request.getfixturevalue("busy_core")
    loaded = _short_run(tmp_path, "loaded")
    assert len(idle["t"]) == len(loaded["t"]) > 100
    for column in ("cs", "us", "rho1", "v", "m_tc", "x", "y", "predator_distance"):
        assert np.array_equal(
            np.asarray(idle[column]), np.asarray(loaded[column]), equal_nan=True
        ), column


def test_realtime_keeps_the_tick_rate_with_the_other_core_busy(graph, node_processes, busy_core):
    node_processes(
        "amos_sim_bridge",
        "sim_bridge_node",
        "-r",
        f"__ns:={graph.namespace}",
        "-p",
        "mode:=realtime",
        "-p",
        "scenario.enabled:=false",
    )
    probe = graph.probe()
    arrivals: list[float] = []
    probe.create_subscription(Clock, Topics.CLOCK, lambda _: arrivals.append(time.monotonic()), 100)
    graph.spin_until(lambda: len(arrivals) >= 5 * TICK_RATE_HZ + 1, timeout_s=30)
    period = 1.0 / TICK_RATE_HZ
    times = np.asarray(arrivals[1:])  # the first tick may come at any phase
    lateness = times - (times[0] + period * np.arange(times.size))
    assert lateness.max() < period, f"a tick came {lateness.max() * 1e3:.1f} ms late"
    assert np.mean(np.diff(times)) == pytest.approx(period, rel=0.02)
