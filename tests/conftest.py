"""Shared fixtures. scripts/test.sh sets the isolation (domain, discovery, log dir); these
defaults only make a bare `pytest` run safe too."""

from __future__ import annotations

import os
import signal
import subprocess
import tempfile
from collections.abc import Iterator
from pathlib import Path

import pytest
from amos_common.testing import die_with_parent, stack_dump

ROOT = Path(__file__).resolve().parents[1]
os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
os.environ.setdefault("ROS_LOG_DIR", tempfile.mkdtemp(prefix="amos-ros-log-"))


@pytest.fixture
def graph(request: pytest.FixtureRequest) -> Iterator[object]:
    """A test graph; ``@pytest.mark.parametrize("graph", ["single"], indirect=True)`` picks its
    executor (e.g. the waitset one, for a probe whose callbacks take the MessageInfo)."""
    from amos_common.testing import Graph

    instance = Graph(executor_kind=getattr(request, "param", None))
    try:
        yield instance
    finally:
        instance.close()


class NodeProcess:
    """One executable started through scripts/ros2run.sh, as a user would start it."""

    def __init__(self, package: str, executable: str, *ros_args: str, log_dir: Path) -> None:
        self.name = executable
        self.stdout_path = log_dir / f"{executable}.{os.getpid()}.{id(self)}.out"
        self._out = open(self.stdout_path, "w")
        command = [str(ROOT / "scripts" / "ros2run.sh"), package, executable]
        if ros_args:
            command += ["--ros-args", *ros_args]
        self.process = subprocess.Popen(
            command,
            stdout=self._out,
            stderr=subprocess.STDOUT,
            start_new_session=True,
            preexec_fn=die_with_parent,
        )

    def output(self) -> str:
        if not self._out.closed:
            self._out.flush()
        return self.stdout_path.read_text()

    def send_signal(self, signum: int) -> None:
        self.process.send_signal(signum)

    def stop(self, signum: int = signal.SIGINT, timeout_s: float = 15.0) -> int:
        if self.process.poll() is None:
            self.process.send_signal(signum)
            try:
                self.process.wait(timeout_s)
            except subprocess.TimeoutExpired:
                self._out.write(f"\n[test] still running {timeout_s} s after {signum!r}:\n")
                self._out.write(stack_dump(self.process.pid))
                os.killpg(self.process.pid, signal.SIGKILL)
                self.process.wait()
        self._out.close()
        return self.process.returncode


@pytest.fixture
def node_processes(tmp_path: Path) -> Iterator[list[NodeProcess]]:
    """Start with ``start(pkg, exe, *ros_args)``; every process is stopped at the end."""
    started: list[NodeProcess] = []

    def start(package: str, executable: str, *ros_args: str) -> NodeProcess:
        process = NodeProcess(package, executable, *ros_args, log_dir=tmp_path)
        started.append(process)
        return process

    yield start  # type: ignore[misc]
    for process in started:
        process.stop(signal.SIGKILL if process.process.poll() is None else signal.SIGINT)
