"""Crashes, restarts and silence: the graph reaches a safe state and recovers by itself."""

from __future__ import annotations

import json
import math
import signal
from pathlib import Path

import pytest
from amos_common.names import Topics
from amos_experiment.experiment import EXECUTABLES, ExperimentConfig, Supervisor, run
from amos_experiment.node_launch import PACKAGES
from amos_learning.ico_node import IcoNode
from amos_testing import ROOT, ico_outputs, send_tick, stamp_s
from nav_msgs.msg import Odometry
from sensor_msgs.msg import JointState

pytestmark = [pytest.mark.reliability, pytest.mark.graph]


@pytest.mark.slow
def test_ico_node_killed_mid_experiment_resumes_its_weight(tmp_path: Path) -> None:
    """kill -9 ico_node after the first paired onset; restarted, it carries on from the file."""
    events: dict[str, float] = {}

    def crash_after_first_onset(supervisor: Supervisor) -> None:
        rows = supervisor.recorder.table.rows
        if "killed" not in events and rows and rows[-1]["rho1"] >= 0.35:
            events["killed"] = supervisor.sim_time
            events["rho1_published"] = rows[-1]["rho1"]
            supervisor.kill("ico_node", signal.SIGKILL)
            supervisor.restart("ico_node")

    config = ExperimentConfig(
        attacks=3,
        namespace=f"/crash_{tmp_path.name}",
        launcher=(str(ROOT / "scripts" / "ros2run.sh"),),
    )
    result = run(config, tmp_path, out=lambda _: None, supervise=crash_after_first_onset)
    assert "killed" in events
    log = (tmp_path / "ico_node.log").read_text()
    assert log.count("nothing stored") == 1  # the first start
    assert f"rho1 = {events['rho1_published']:g} restored" in log
    assert json.loads((tmp_path / "rho1.json").read_text())["rho1"] == pytest.approx(0.70)
    # The experiment completed and still shows the learning.
    rho1 = [a["rho1_after"] for a in result.metrics["attacks"]]
    assert rho1 == pytest.approx([0.35, 0.70, 0.70], abs=1e-6)
    assert result.metrics["attacks_to_learn"] == 3


def _start_realtime_graph(node_processes, namespace: str) -> dict:
    processes = {}
    for executable in EXECUTABLES:
        args = ["-r", f"__ns:={namespace}"]
        if executable == "sim_bridge_node":
            args += ["-p", "scenario.enabled:=false", "-p", "command_timeout_s:=0.5"]
        processes[executable] = node_processes(PACKAGES[executable], executable, *args)
    return processes


def _walked(odom: list, since: int) -> float:
    return odom[-1].pose.pose.position.x - odom[since].pose.pose.position.x


def _first_after_restart(odom: list, since: int) -> int | None:
    for index in range(max(since, 1), len(odom)):
        if stamp_s(odom[index]) < stamp_s(odom[index - 1]):
            return index
    return None


@pytest.mark.slow
@pytest.mark.parametrize("victim", ["preprocess_node", "cpg_node", "sim_bridge_node"])
def test_graph_recovers_when_a_node_is_restarted(graph, node_processes, victim: str) -> None:
    """Realtime graph: kill -9 one node; the robot stands still (safe posture) while it is gone
    and walks again once it is back, without restarting any other node."""
    processes = _start_realtime_graph(node_processes, graph.namespace)
    probe = graph.probe()
    odom = probe.record(Topics.ODOM, Odometry)
    commands = probe.record(Topics.JOINT_COMMANDS, JointState)
    # Both subscriptions must be receiving before the walk is measured.
    graph.spin_until(lambda: len(commands) >= 3 * 14 and len(odom) >= 14, timeout_s=60)
    start = len(odom) - 1
    graph.spin_until(lambda: len(odom) > start + 28, timeout_s=30)
    assert _walked(odom, start) > 0.05  # walking before the crash

    processes[victim].send_signal(signal.SIGKILL)
    processes[victim].process.wait()
    if victim != "sim_bridge_node":
        # No commands: after command_timeout_s the bridge holds the standing posture.
        graph.spin_until(lambda: len(odom) > start + 28 + 28, timeout_s=30)
        standing = len(odom) - 1
        graph.spin_until(lambda: len(odom) > standing + 14, timeout_s=30)
        assert abs(_walked(odom, standing)) < 0.02
    args = ["-r", f"__ns:={graph.namespace}"]
    if victim == "sim_bridge_node":
        args += ["-p", "scenario.enabled:=false"]
    node_processes(PACKAGES[victim], victim, *args)
    if victim == "sim_bridge_node":
        # The new bridge starts a new simulation at the origin: odometry still queued from the
        # old one must not count. Its first message is the one whose sim time goes back.
        killed_at = len(odom)
        graph.spin_until(lambda: _first_after_restart(odom, killed_at) is not None, timeout_s=60)
    # Commands flowing again (driven by the new ticks) before the walk is measured.
    before = len(commands)
    graph.spin_until(lambda: len(commands) > before + 28, timeout_s=60)
    resumed = len(odom) - 1
    # 3 s of walking at the normal speed (about 0.06 m/s) against 0.02 m when standing; the
    # margin covers a gait slowed by late commands on a loaded machine.
    graph.spin_until(lambda: len(odom) > resumed + 42, timeout_s=30)
    assert _walked(odom, resumed) > 0.05  # walking again
    for name, process in processes.items():
        if name != victim:
            assert process.process.poll() is None, f"{name} died: {process.output()}"


ONE_TICK_NS = 1_000_000_000 // 14


class ClockedLearner:
    """ico_node driven by a /clock of the test's own, as a simulation drives it: silences and
    fresh ticks are simulated time, so how fast this machine sends them decides nothing."""

    def __init__(self, graph) -> None:
        from rosgraph_msgs.msg import Clock

        self.graph = graph
        self.node = graph.add(IcoNode, input_timeout_s=1.0)
        self.probe = graph.probe()
        out = ico_outputs(graph, self.probe)
        self.v, self.rho1 = out[Topics.V], out[Topics.RHO1]
        self.clock = self.probe.publisher(Topics.CLOCK, Clock)
        self.probe.wait_for_subscribers(Topics.CLOCK)

    def send_at(self, ns: int, cs: float, us: float) -> None:
        """One tick at simulated time ``ns``: its /clock (first, as the bridge publishes it,
        and taken by the node before the inputs), then its inputs."""
        from builtin_interfaces.msg import Time
        from rosgraph_msgs.msg import Clock

        stamp = Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)
        self.clock.publish(Clock(clock=stamp))
        self.graph.spin_until(lambda: self.node._tick_clock.seconds == ns * 1e-9)
        send_tick(self.graph, self.probe, {Topics.CS: cs, Topics.US: us}, self.v)

    def newest_rho1(self) -> float:
        # rho1 is published once at start and once per tick.
        self.graph.spin_until(lambda: len(self.rho1) == len(self.v) + 1)
        return self.rho1[-1].data


def test_learner_does_not_learn_from_the_first_tick_after_silence(graph) -> None:
    learner = ClockedLearner(graph)
    now = 0
    for _ in range(3):
        now += ONE_TICK_NS
        learner.send_at(now, 1.0, 0.0)
    # The upstream node goes silent for 1.5 s, longer than input_timeout_s, and comes back
    # with the US on: that step happened while nobody was looking.
    now += 1_500_000_000
    learner.send_at(now, 1.0, 1.0)
    assert learner.newest_rho1() == 0.0
    assert learner.v[-1].data == pytest.approx(1.0)
    # Fresh ticks (1/14 s apart) learn again: a new onset is learned.
    learner.send_at(now + ONE_TICK_NS, 1.0, 0.0)
    learner.send_at(now + 2 * ONE_TICK_NS, 1.0, 1.0)
    assert learner.newest_rho1() == pytest.approx(0.35)
    assert all(math.isfinite(m.data) for m in learner.v)


def _start_ico(graph, weight_file: Path):
    graph.add(IcoNode, weight_file=str(weight_file))
    probe = graph.probe()
    out = ico_outputs(graph, probe)
    return probe, out[Topics.V], out[Topics.RHO1]


@pytest.mark.parametrize(
    "content", [b'{"format": "amos-ros rho1", "version": 1, "rh', b"\x00\xff garbage"]
)
def test_broken_weight_file_is_moved_aside_and_never_overwritten(graph, tmp_path, content) -> None:
    weight_file = tmp_path / "rho1.json"
    weight_file.write_bytes(content)
    probe, v, rho1 = _start_ico(graph, weight_file)
    assert rho1[0].data == 0.0  # started from rho1_initial
    corrupt = tmp_path / "rho1.json.corrupt"
    assert corrupt.read_bytes() == content  # kept for a human to inspect
    for cs, us in [(1, 0), (1, 1)]:
        send_tick(graph, probe, {Topics.CS: cs, Topics.US: us}, v)
    graph.spin_until(lambda: len(rho1) == len(v) + 1)
    assert json.loads(weight_file.read_text())["rho1"] == pytest.approx(0.35)
    assert corrupt.read_bytes() == content


def test_unwritable_weight_file_is_reported_kept_in_memory_and_stored_once_writable(
    graph, tmp_path, capfd
) -> None:
    blocker = tmp_path / "not_a_folder"
    blocker.write_text("a regular file where the weight file's folder should be")
    weight_file = blocker / "rho1.json"
    probe, v, rho1 = _start_ico(graph, weight_file)
    for cs, us in [(1, 0), (1, 1), (1, 0), (1, 1)]:
        send_tick(graph, probe, {Topics.CS: cs, Topics.US: us}, v)
    graph.spin_until(lambda: len(rho1) == len(v) + 1)
    assert rho1[-1].data == pytest.approx(0.70)  # learning goes on; nothing crashed
    assert blocker.read_text().startswith("a regular file")
    # Reported (once: the error is throttled), at the first onset it could not store.
    assert f"could not store rho1 = 0.35 in {weight_file}" in capfd.readouterr().err
    # The folder becomes writable: the next tick's retry stores what was learned meanwhile.
    blocker.unlink()
    blocker.mkdir()
    send_tick(graph, probe, {Topics.CS: 0, Topics.US: 0}, v)
    assert json.loads(weight_file.read_text())["rho1"] == pytest.approx(0.70)


def test_a_simulated_clock_that_goes_back_is_not_learned_across(graph) -> None:
    """A new simulation restarts /clock at 0 while the learner runs: the US step between the
    old simulation's last tick and the new one's first happened in no one tick, so it teaches
    nothing (the `0.0 <= gap` guard of ico_node._fresh_tick); the ticks after it learn again."""
    learner = ClockedLearner(graph)
    for k in range(3):
        learner.send_at(50_000_000_000 + k * ONE_TICK_NS, 1.0, 0.0)  # the old one, at 50 s
    learner.send_at(ONE_TICK_NS, 1.0, 1.0)  # the new one: back by 50 s, the US is on
    assert learner.newest_rho1() == 0.0
    assert learner.node._events.total["silences"] == 1  # reported on /diagnostics
    learner.send_at(2 * ONE_TICK_NS, 1.0, 0.0)
    learner.send_at(3 * ONE_TICK_NS, 1.0, 1.0)
    assert learner.newest_rho1() == pytest.approx(0.35)
