"""Shared pieces of the benchmarks: statistics, node processes, peak memory, a CPU burner."""

from __future__ import annotations

import contextlib
import json
import os
import subprocess
import sys
import time
import uuid
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from amos_common.names import NodeNames
from amos_experiment.node_launch import node_command, start_node, stop_nodes

CONTROLLER = (NodeNames.PREPROCESS, NodeNames.ICO, NodeNames.CPG)


def private_namespace(what: str) -> str:
    """A namespace no other run uses, so that the benchmark sees only its own nodes."""
    return f"/bench_{what}_{os.getpid()}_{uuid.uuid4().hex[:6]}"


def summary(values: Sequence[float]) -> dict[str, Any]:
    """Median, p99, mean, std, min and max of ``values`` (None when there are none)."""
    data = np.asarray(values, dtype=float)
    if data.size == 0:
        return {"n": 0, "p50": None, "p99": None, "mean": None, "std": None, "max": None}
    return {
        "n": int(data.size),
        "p50": round(float(np.percentile(data, 50)), 4),
        "p99": round(float(np.percentile(data, 99)), 4),
        "mean": round(float(data.mean()), 4),
        "std": round(float(data.std()), 4),
        "min": round(float(data.min()), 4),
        "max": round(float(data.max()), 4),
    }


def descendants(pid: int) -> list[int]:
    """``pid`` and every process below it (a launcher that does not exec has the node as child)."""
    found, todo = [], [pid]
    while todo:
        current = todo.pop()
        found.append(current)
        with contextlib.suppress(OSError):
            for task in os.listdir(f"/proc/{current}/task"):
                with open(f"/proc/{current}/task/{task}/children") as handle:
                    todo += [int(child) for child in handle.read().split()]
    return found


def largest_status_mb(pid: int, key: str) -> float | None:
    """The largest ``key`` field (in kB, e.g. ``VmRSS:``) of /proc/PID/status over ``pid`` and
    its descendants, in MB; None when none of them could be read."""
    largest = None
    for current in descendants(pid):
        with contextlib.suppress(OSError, ValueError):
            with open(f"/proc/{current}/status") as handle:
                for line in handle:
                    if line.startswith(key):
                        value = int(line.split()[1]) / 1024.0
                        largest = value if largest is None else max(largest, value)
    return largest


def peak_rss_mb(pid: int) -> float | None:
    """The largest VmHWM (peak resident memory, MB) of ``pid`` and its descendants."""
    peak = largest_status_mb(pid, "VmHWM:")
    return None if peak is None else round(peak, 1)


class MemoryLog:
    """The peak resident memory of each node, over every run of the benchmark."""

    def __init__(self) -> None:
        self.peaks: dict[str, float] = {}

    def sample(self, processes: dict[str, subprocess.Popen]) -> None:
        for name, process in processes.items():
            if process.poll() is not None:
                continue
            value = peak_rss_mb(process.pid)
            if value is not None:
                self.peaks[name] = max(value, self.peaks.get(name, 0.0))


@contextlib.contextmanager
def node_processes(
    launcher: Sequence[str],
    namespace: str,
    executables: Sequence[str],
    log_dir: Path,
    parameters: dict[str, dict[str, Any]] | None = None,
    env: dict[str, str] | None = None,
    programs: dict[str, list[str]] | None = None,
) -> Iterator[dict[str, subprocess.Popen]]:
    """Start each node as its own process (a session of its own); stop them all on exit with
    SIGINT, then SIGKILL after 15 s. ``programs`` replaces the program of some executables
    (the ROS arguments are added as for the others)."""
    log_dir.mkdir(parents=True, exist_ok=True)
    processes: dict[str, subprocess.Popen] = {}
    environment = {**os.environ, **(env or {})}
    try:
        for executable in executables:
            command = node_command(
                launcher, executable, namespace, (parameters or {}).get(executable, {})
            )
            if programs and executable in programs:
                command = [*programs[executable], *command[command.index("--ros-args") :]]
            processes[executable] = start_node(
                command, log_dir / f"{executable}.log", env=environment
            )
        yield processes
    finally:
        stop_nodes(processes.values())


def check_alive(processes: dict[str, subprocess.Popen], log_dir: Path) -> None:
    for name, process in processes.items():
        if process.poll() is not None:
            raise RuntimeError(f"{name} exited with {process.returncode}; see {log_dir}")


@contextlib.contextmanager
def cpu_burner(enabled: bool = True) -> Iterator[subprocess.Popen | None]:
    """A process that keeps one core busy for the duration of the block."""
    if not enabled:
        yield None
        return
    process = subprocess.Popen([sys.executable, "-c", "while True: pass"])
    try:
        yield process
    finally:
        process.kill()
        process.wait()


class ReferenceRun:
    result: dict[str, Any] | None = None


@contextlib.contextmanager
def reference_loop(kind: str, seconds: float) -> Iterator[ReferenceRun]:
    """Run ``amos_bench.reference KIND SECONDS`` in a process of its own during the block; its
    figures are in the yielded object's ``result`` afterwards (None if it failed)."""
    run = ReferenceRun()
    command = [sys.executable, "-m", "amos_bench.reference", kind, f"{seconds:g}"]
    process = subprocess.Popen(command, stdout=subprocess.PIPE, text=True)
    try:
        yield run
        output, _ = process.communicate(timeout=seconds + 30.0)
        with contextlib.suppress(ValueError, IndexError):
            run.result = json.loads(output.strip().splitlines()[-1])
    finally:
        if process.poll() is None:
            process.kill()
            process.wait()


def spin_for(executor: Any, seconds: float, check: Callable[[], None] = lambda: None) -> None:
    """Spin ``executor`` for ``seconds`` of wall time, calling ``check`` now and then."""
    deadline = time.monotonic() + seconds
    next_check = 0.0
    while (now := time.monotonic()) < deadline:
        executor.spin_once(timeout_sec=min(0.1, deadline - now))
        if now >= next_check:
            check()
            next_check = now + 0.5


def spin_until(
    executor: Any,
    predicate: Callable[[], bool],
    timeout_s: float,
    what: str,
    check: Callable[[], None] = lambda: None,
) -> None:
    deadline = time.monotonic() + timeout_s
    next_check = 0.0
    while not predicate():
        now = time.monotonic()
        if now > deadline:
            raise TimeoutError(f"{what} not within {timeout_s} s")
        executor.spin_once(timeout_sec=0.05)
        if now >= next_check:
            check()
            next_check = now + 0.5
