"""Node processes as the experiment and the benchmarks start and stop them."""

from __future__ import annotations

import os
import signal
import sys
import time
from pathlib import Path

from amos_common.names import NodeNames
from amos_experiment.node_launch import (
    kill_group,
    node_command,
    ros_value,
    start_node,
    stop_nodes,
)


def test_parameter_values_as_written_on_a_ros_command_line() -> None:
    assert [ros_value(v) for v in (True, False, 3, 0.35, "/tmp/a b")] == [
        "true",
        "false",
        "3",
        "0.35",
        "'/tmp/a b'",
    ]


def test_node_command_through_a_launcher() -> None:
    command = node_command(
        ("scripts/ros2run.sh",), NodeNames.ICO, "/amos", {"mu": 1.0, "learning_enabled": False}
    )
    assert command == [
        "scripts/ros2run.sh",
        "amos_learning",
        "ico_node",
        "--ros-args",
        "-r",
        "__ns:=/amos",
        "-p",
        "mu:=1.0",
        "-p",
        "learning_enabled:=false",
    ]


def test_node_command_without_a_launcher_runs_the_installed_executable() -> None:
    program = Path(node_command((), NodeNames.CPG, "/amos", {})[0])
    assert program.parts[-3:] == ("lib", "amos_cpg", "cpg_node")
    assert program.is_file()


def test_stop_nodes_kills_a_process_that_ignores_sigint(tmp_path: Path) -> None:
    ignores = (
        "import signal, time; signal.signal(signal.SIGINT, signal.SIG_IGN); "
        "print('up', flush=True); time.sleep(60)"
    )
    # Started as from a script's background job, which inherits SIGINT ignored: the polite one
    # must still get the default (Python's KeyboardInterrupt).
    inherited = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        stubborn = start_node([sys.executable, "-c", ignores], tmp_path / "stubborn.log")
        polite = start_node(
            [sys.executable, "-c", "import time; print('up', flush=True); time.sleep(60)"],
            tmp_path / "polite.log",
        )
    finally:
        signal.signal(signal.SIGINT, inherited)
    deadline = time.monotonic() + 30
    # Both are up (the stubborn one's SIGINT handler is set), so that the polite one stops on
    # SIGINT at once even on a loaded machine, and only the stubborn one outlives the timeout.
    while not all("up" in (tmp_path / log).read_text() for log in ("stubborn.log", "polite.log")):
        assert time.monotonic() < deadline and stubborn.poll() is None
        time.sleep(0.01)
    stuck: list = []
    stop_nodes([stubborn, polite], timeout_s=2.0, on_stuck=stuck.append)
    assert polite.returncode != 0 and stubborn.returncode == -9
    assert stuck == [stubborn]  # told before the kill, and only about the one that was killed


def test_a_restarted_node_appends_to_its_log(tmp_path: Path) -> None:
    log = tmp_path / "node.log"
    for text, append in (("first", False), ("second", True)):
        process = start_node([sys.executable, "-c", f"print('{text}')"], log, append=append)
        assert process.wait(timeout=30) == 0
    assert log.read_text().split() == ["first", "second"]


#: A shell that starts a child in its session and reports the child's pid, then waits for it.
_PARENT_AND_CHILD = (
    "import subprocess, sys, time; child = subprocess.Popen([sys.executable, '-c', "
    "'import time; time.sleep(60)']); print(child.pid, flush=True); child.wait()"
)


def _start_parent_and_child(log: Path) -> tuple[object, int]:
    parent = start_node([sys.executable, "-c", _PARENT_AND_CHILD], log)
    deadline = time.monotonic() + 30
    while not log.read_text().strip():
        assert time.monotonic() < deadline and parent.poll() is None
        time.sleep(0.01)
    return parent, int(log.read_text().split()[0])


def _gone(pid: int) -> bool:
    deadline = time.monotonic() + 10
    while time.monotonic() < deadline:
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            return True
        time.sleep(0.01)
    return False


def test_kill_group_reaches_every_process_of_the_session(tmp_path: Path) -> None:
    parent, child = _start_parent_and_child(tmp_path / "group.log")
    kill_group(parent)
    assert parent.wait(timeout=30) == -signal.SIGKILL
    assert _gone(child)
    kill_group(parent)  # a session that is gone: nothing to do


def test_stop_nodes_can_signal_the_leader_alone(tmp_path: Path) -> None:
    parent, child = _start_parent_and_child(tmp_path / "leader.log")
    try:
        stop_nodes([parent], timeout_s=30.0, signum=signal.SIGTERM, whole_group=False)
        assert parent.returncode == -signal.SIGTERM
        os.kill(child, 0)  # the child did not get the signal: it still runs
    finally:
        os.kill(child, signal.SIGKILL)
