"""The workspace as colcon built it, and each executable as a user starts it."""

from __future__ import annotations

import signal
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
from amos_testing import ROOT

INSTALL = ROOT / "amos_ws" / "install"
EXECUTABLES = {
    "amos_preprocess": "preprocess_node",
    "amos_learning": "ico_node",
    "amos_cpg": "cpg_node",
    "amos_sim_bridge": "sim_bridge_node",
    "amos_recorder": "recorder_node",
}
PACKAGES = ["amos_common", *EXECUTABLES]


@pytest.mark.parametrize("package", PACKAGES)
def test_colcon_installed_package_with_ament_hooks(package: str) -> None:
    share = INSTALL / package / "share"
    assert (share / "ament_index" / "resource_index" / "packages" / package).is_file()
    manifest = ET.parse(share / package / "package.xml").getroot()
    assert manifest.get("format") == "3"
    assert manifest.findtext("name") == package
    assert manifest.find("export/build_type").text == "ament_python"


@pytest.mark.parametrize(("package", "executable"), EXECUTABLES.items())
def test_executable_and_params_file_installed(package: str, executable: str) -> None:
    exe = INSTALL / package / "lib" / package / executable
    assert exe.is_file() and exe.stat().st_mode & 0o111
    params = INSTALL / package / "share" / package / "config" / f"{package}.yaml"
    assert params.is_file()


def _wait_for_node(graph, name: str, namespace: str, timeout_s: float = 30.0) -> None:
    probe = graph.probe()
    graph.spin_until(lambda: (name, namespace) in probe.get_node_names_and_namespaces(), timeout_s)


@pytest.mark.graph
@pytest.mark.parametrize(("package", "executable"), EXECUTABLES.items())
@pytest.mark.parametrize("stop_signal", [signal.SIGINT, signal.SIGTERM], ids=["sigint", "sigterm"])
def test_executable_joins_graph_and_stops_cleanly(
    graph, node_processes, package: str, executable: str, stop_signal: int
) -> None:
    process = node_processes(package, executable, "-r", f"__ns:={graph.namespace}")
    _wait_for_node(graph, executable, graph.namespace)
    assert process.stop(stop_signal) == 0, process.output()
    output = process.output()
    assert "Traceback" not in output, output


@pytest.mark.graph
def test_default_namespace_is_amos(graph, node_processes) -> None:
    # A unique node name keeps this test apart from any other graph on the machine.
    name = f"ico_node_{Path(graph.namespace).name}"
    process = node_processes("amos_learning", "ico_node", "-r", f"__node:={name}")
    _wait_for_node(graph, name, "/amos")
    assert process.stop() == 0
