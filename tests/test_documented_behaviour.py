"""Behaviours the documentation promises, each checked as a user would meet it."""

from __future__ import annotations

import json
import math
import os
import subprocess
from pathlib import Path

import pytest
from ament_index_python.packages import get_package_share_directory
from amos_common.names import NodeNames, Topics
from amos_learning.ico_node import IcoNode
from amos_testing import ROOT, ico_outputs, query, send_tick
from amos_tools import paramdoc
from rcl_interfaces.srv import GetParameters
from rclpy.parameter import parameter_value_to_python
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Float32

pytestmark = pytest.mark.graph


def _same(value: object, default: object) -> bool:
    if isinstance(default, float) and math.isnan(default):
        return isinstance(value, float) and math.isnan(value)
    if isinstance(default, tuple):
        return list(value) == list(default)  # type: ignore[arg-type]
    return value == default


@pytest.mark.parametrize("entry", paramdoc.nodes(), ids=lambda entry: entry.executable)
def test_each_node_starts_with_its_installed_params_file_at_the_documented_defaults(
    graph, node_processes, entry, tmp_path
) -> None:
    """`ros2 run PKG EXE --ros-args --params-file share/PKG/config/PKG.yaml` (as run_nodes.sh
    starts them): nothing refused, and every parameter reads back as docs/parameters.md says.
    The hardware bridge's port is the one exception: a test never opens a serial device that
    may be a real robot's, so it gets a path where nothing is."""
    params_file = Path(get_package_share_directory(entry.package)) / "config"
    params_file /= f"{entry.package}.yaml"
    no_robot = []
    if entry.executable == NodeNames.HARDWARE_BRIDGE:
        no_robot = ["-p", f"port:={tmp_path / 'no_bus_here'}"]
    process = node_processes(
        entry.package,
        entry.executable,
        "-r",
        f"__ns:={graph.namespace}",
        "--params-file",
        str(params_file),
        *no_robot,
    )
    probe = graph.probe()
    client = probe.create_client(
        GetParameters, f"{graph.namespace}/{entry.executable}/get_parameters"
    )
    names = [spec.name for spec in entry.specs]
    answer = query(graph, client, GetParameters.Request(names=names))
    values = [parameter_value_to_python(v) for v in answer.values]
    wrong = {
        spec.name: value
        for spec, value in zip(entry.specs, values)
        if not _same(value, spec.default) and not (no_robot and spec.name == "port")
    }
    assert not wrong, f"{entry.executable} does not start at its documented defaults: {wrong}"
    output = process.output()
    assert "refused" not in output and "invalid" not in output, output


def test_lockstep_bridge_waits_for_the_controller_chain_before_its_first_tick(graph) -> None:
    """Lockstep starts only when preprocess, ico and cpg are in the graph (docs/interfaces.md)."""
    from amos_cpg.cpg_node import CpgNode
    from amos_preprocess.preprocess_node import PreprocessNode
    from amos_sim_bridge.sim_bridge_node import SimBridgeNode

    # A long lockstep timeout: the bridge would start without the graph after 5 of them.
    bridge = graph.add(
        SimBridgeNode,
        mode="lockstep",
        lockstep_timeout_s=100.0,
        **{"scenario.enabled": False},
    )
    probe = graph.probe()
    clock = probe.record(Topics.CLOCK, Clock)
    probe.record(Topics.IR7, Float32)  # a listener of the sensors, but no controller chain
    # A bridge without the gate starts at its first watchdog round (20 ms); give it 25 rounds.
    for _ in range(50):
        graph.executor.spin_once(timeout_sec=0.01)
    assert not clock and bridge.sim.tick == 0
    for node_class in (PreprocessNode, IcoNode, CpgNode):
        graph.add(node_class)
    graph.spin_until(lambda: bridge.sim.tick >= 5, timeout_s=60)
    assert clock


def test_a_weight_file_that_cannot_be_moved_aside_stays_byte_identical(
    graph, tmp_path, monkeypatch, capfd
) -> None:
    weight_file = tmp_path / "rho1.json"
    content = b'{"format": "amos-ros rho1", "version": 1, "rho1": '  # truncated: corrupt
    weight_file.write_bytes(content)

    def refuse(*args: object) -> None:
        raise PermissionError(13, "Permission denied")

    monkeypatch.setattr(os, "rename", refuse)  # what a read-only folder does to the move
    graph.add(IcoNode, weight_file=str(weight_file))
    probe = graph.probe()
    out = ico_outputs(graph, probe)
    monkeypatch.undo()
    for cs, us in [(1, 0), (1, 1), (1, 0), (1, 1)]:
        send_tick(graph, probe, {Topics.CS: cs, Topics.US: us}, out[Topics.V])
    graph.spin_until(lambda: len(out[Topics.RHO1]) == len(out[Topics.V]) + 1)
    assert out[Topics.RHO1][-1].data == pytest.approx(0.70)  # it learns, in memory
    assert weight_file.read_bytes() == content  # but never writes over what may be a weight
    assert "rho1 will NOT be stored this run" in capfd.readouterr().err


def test_the_first_tick_after_a_restart_is_not_learned_from(graph, tmp_path) -> None:
    """A US already on at the first tick began before the node saw it: no onset, no learning."""
    graph.add(IcoNode, weight_file=str(tmp_path / "rho1.json"))
    probe = graph.probe()
    out = ico_outputs(graph, probe)
    send_tick(graph, probe, {Topics.CS: 1.0, Topics.US: 1.0}, out[Topics.V])
    graph.spin_until(lambda: len(out[Topics.RHO1]) == len(out[Topics.V]) + 1)
    assert out[Topics.RHO1][-1].data == 0.0
    assert out[Topics.V][-1].data == pytest.approx(1.0)  # v = rho0*1 + 0*1: the reflex acts
    for cs, us in [(1, 0), (1, 1)]:  # a real onset afterwards is learned from
        send_tick(graph, probe, {Topics.CS: cs, Topics.US: us}, out[Topics.V])
    graph.spin_until(lambda: len(out[Topics.RHO1]) == len(out[Topics.V]) + 1)
    assert out[Topics.RHO1][-1].data == pytest.approx(0.35)


def test_echo_sh_prints_the_latched_rho1_once(graph, tmp_path) -> None:
    """scripts/echo.sh TOPIC --once, started after the value was published, prints it at once
    (rho1 is latched) in ros2 topic echo's format, then exits 0."""
    (tmp_path / "rho1.json").write_text(
        json.dumps({"format": "amos-ros rho1", "version": 1, "rho1": 0.7})
    )
    graph.add(IcoNode, weight_file=str(tmp_path / "rho1.json"))
    probe = graph.probe()
    ico_outputs(graph, probe)
    command = [str(ROOT / "scripts" / "echo.sh"), f"{graph.namespace}/{Topics.RHO1}", "--once"]
    echo = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    # Spin this graph (the publisher) while the echo process discovers it and prints.
    graph.spin_until(lambda: echo.poll() is not None, timeout_s=60)
    out, err = echo.communicate()
    assert echo.returncode == 0, err
    assert out.splitlines()[:2] == ["data: 0.699999988079071", "---"]
