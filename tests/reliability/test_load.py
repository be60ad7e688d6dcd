"""Load: lockstep results do not depend on a busy machine; realtime answers every tick."""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from amos_bench.common import CONTROLLER, cpu_burner
from amos_common.names import TICK_RATE_HZ, NodeNames, Topics
from amos_experiment.experiment import ExperimentConfig, run
from amos_experiment.node_launch import PACKAGES
from builtin_interfaces.msg import Time
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState

pytestmark = [pytest.mark.reliability, pytest.mark.graph, pytest.mark.slow]
SHORT_SCENARIO = {"scenario.max_attack_s": 25.0, "scenario.pause_s": 1.0}


@pytest.fixture
def busy_core() -> Iterator[None]:
    """Keeps one core busy (this machine has two) for the duration of a test."""
    with cpu_burner():
        yield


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


#: Simulated seconds of realtime ticks counted with the other core busy.
LOADED_S = 10.0


def test_realtime_graph_answers_every_tick_with_the_other_core_busy(
    graph, node_processes, busy_core, tmp_path: Path
) -> None:
    """The whole graph as processes, the bridge in realtime, a burner on the other core: the
    controller answers every tick, none is dropped under load. (How late the ticks come is a
    benchmark figure, not a test: ./scripts/bench.sh reports tick.worst_late_loaded_ms.)"""
    weights = tmp_path / "rho1.json"
    for executable in CONTROLLER:
        extra = ["-p", f"weight_file:={weights}"] if executable == NodeNames.ICO else []
        node_processes(PACKAGES[executable], executable, "-r", f"__ns:={graph.namespace}", *extra)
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
    ticks = probe.record(Topics.CLOCK, Clock)
    commands = probe.record(Topics.JOINT_COMMANDS, JointState)

    def caught_up() -> bool:
        """The newest answer is stamped with the newest tick: none is late just now."""
        return bool(commands and ticks) and commands[-1].header.stamp == ticks[-1].clock

    # cpg_node stamps each command with the newest /clock it has heard of: its tick's, or when
    # the inputs of tick k come after later ticks' /clock (a chain slower than a tick: in one
    # CI run four ticks came late and their four answers carried the fifth's stamp), the newest
    # (docs/interfaces.md, Tick identity). So the window runs from a tick the chain had caught
    # up with to another: then every answer to the window is stamped within it.
    graph.spin_until(lambda: len(commands) >= TICK_RATE_HZ and caught_up(), timeout_s=60)
    first = _nanoseconds(ticks[-1].clock)
    graph.spin_until(lambda: _nanoseconds(ticks[-1].clock) >= first + LOADED_S * 1e9, 120)
    graph.spin_until(caught_up, timeout_s=60)
    last = _nanoseconds(ticks[-1].clock)
    # The ticks the bridge published in the window, by their /clock stamps: every one of them
    # (a reliable subscription of depth 100 loses none), one per 1/14 s of simulated time.
    window = [t for t in (_nanoseconds(m.clock) for m in ticks) if first < t <= last]
    assert len(window) == round((last - first) * 1e-9 * TICK_RATE_HZ), "the probe lost /clock"

    def answered() -> list[int]:
        stamps = (_nanoseconds(c.header.stamp) for c in commands)
        return [t for t in stamps if first < t <= last]

    # As many answers as ticks (none lost), in order, none stamped before its tick. (An answer
    # still in flight at the end of the window is waited for.)
    with contextlib.suppress(AssertionError):  # the comparisons below show what is missing
        graph.spin_until(lambda: len(answered()) >= len(window), timeout_s=30)
    got = answered()
    assert len(got) == len(window), sorted(set(window) ^ set(got))
    assert got == sorted(got), "answers out of order"
    early = [(tick, answer) for tick, answer in zip(window, got) if answer < tick]
    assert early == [], "answers stamped before their tick"


def _nanoseconds(stamp: Time) -> int:
    return stamp.sec * 1_000_000_000 + stamp.nanosec
