"""Node processes started as ``ros2 run`` starts them, each in a session of its own, and stopped.

Used by the experiment runner and the benchmarks alike.
"""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path
from typing import Any

from ament_index_python.packages import get_package_prefix
from amos_common import lifecycle
from amos_common.names import NodeNames

#: The executable of the composed controller: preprocess_node, ico_node and cpg_node in one
#: process (amos_bringup.controller).
COMPOSED_CONTROLLER = "amos_controller"
#: Package of each node executable.
PACKAGES = {
    NodeNames.PREPROCESS: "amos_preprocess",
    NodeNames.ICO: "amos_learning",
    NodeNames.CPG: "amos_cpg",
    NodeNames.SIM_BRIDGE: "amos_sim_bridge",
    COMPOSED_CONTROLLER: "amos_bringup",
    NodeNames.HARDWARE_BRIDGE: "amos_hardware",
    "bus_emulator": "amos_hardware",
}
#: Seconds a node has to stop after SIGINT before it is killed: beyond the bound a node sets
#: itself (amos_common.lifecycle.STOP_TIMEOUT_S, after which it exits printing its stacks).
STOP_TIMEOUT_S = lifecycle.STOP_TIMEOUT_S + 5.0


def ros_value(value: Any) -> str:
    """``value`` as written after ``-p NAME:=`` on a ROS command line."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return f"'{value}'"
    return repr(value)


def merged_parameters(
    parameters: dict[str, dict[str, Any]], executables: Sequence[str]
) -> dict[str, Any]:
    """The parameters of several nodes for one process (the composed controller), where each
    ``-p`` reaches every node and each takes those it declares: a name given two different
    values cannot be merged (ValueError)."""
    merged: dict[str, Any] = {}
    for executable in executables:
        for name, value in parameters.get(executable, {}).items():
            if name in merged and merged[name] != value:
                raise ValueError(f"{name} differs between the composed nodes ({executables})")
            merged[name] = value
    return merged


def program(launcher: Sequence[str], executable: str) -> list[str]:
    """How ``ros2 run`` starts ``executable`` of the graph: ``launcher PKG EXE``, or, with no
    launcher, lib/PKG/EXE under the package's ament prefix."""
    package = PACKAGES[executable]
    if launcher:
        return [*launcher, package, executable]
    return [os.path.join(get_package_prefix(package), "lib", package, executable)]


def node_command(
    launcher: Sequence[str], executable: str, namespace: str, parameters: dict[str, Any]
) -> list[str]:
    """The command line that starts one node as ``ros2 run`` would: ``launcher PKG EXE``, or,
    with no launcher, lib/PKG/EXE under the package's ament prefix; then its ROS arguments."""
    command = [*program(launcher, executable), "--ros-args", "-r", f"__ns:={namespace}"]
    for name, value in parameters.items():
        command += ["-p", f"{name}:={ros_value(value)}"]
    return command


def start_node(
    command: Sequence[str],
    log_path: Path,
    *,
    append: bool = False,
    env: dict[str, str] | None = None,
    preexec_fn: Callable[[], None] | None = None,
) -> subprocess.Popen:
    """Start ``command`` in a session of its own (its process group: :func:`stop_nodes` and
    :func:`kill_group` reach every process it starts), its output to ``log_path`` (appended to
    with ``append``, so that a restarted node keeps the first run's output); ``preexec_fn`` runs
    in the child before the command. SIGINT is the default in the child even when this process
    ignores it (as a job a script puts in the background does), so that :func:`stop_nodes`
    reaches it."""

    def child_setup() -> None:
        signal.signal(signal.SIGINT, signal.SIG_DFL)
        if preexec_fn is not None:
            preexec_fn()

    with open(log_path, "a" if append else "w") as log:
        return subprocess.Popen(
            list(command),
            stdout=log,
            stderr=subprocess.STDOUT,
            start_new_session=True,
            env=env,
            preexec_fn=child_setup,
        )


def kill_group(process: subprocess.Popen) -> None:
    """SIGKILL to the session :func:`start_node` started ``process`` in (none if it is gone);
    the caller reaps ``process``."""
    with contextlib.suppress(ProcessLookupError):
        os.killpg(process.pid, signal.SIGKILL)


def stop_nodes(
    processes: Iterable[subprocess.Popen],
    timeout_s: float = STOP_TIMEOUT_S,
    signum: int = signal.SIGINT,
    on_stuck: Callable[[subprocess.Popen], None] | None = None,
    *,
    whole_group: bool = True,
) -> None:
    """``signum`` to the session of each process still running (so that a launcher that does
    not exec, like ros2 run on an installed ROS, passes it on; with ``whole_group=False`` to the
    process alone, for a test that the launcher passes it on), then SIGKILL to the session after
    ``timeout_s``; ``on_stuck(process)`` is called just before a process is killed."""
    processes = list(processes)
    for process in processes:
        if process.poll() is None:
            if whole_group:
                with contextlib.suppress(ProcessLookupError):
                    os.killpg(process.pid, signum)
            else:
                process.send_signal(signum)
    for process in processes:
        try:
            process.wait(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            if on_stuck is not None:
                on_stuck(process)
            kill_group(process)
            process.wait()
