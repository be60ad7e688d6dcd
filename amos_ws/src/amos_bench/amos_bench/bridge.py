"""sim_bridge_node with its tick timed from inside the process, for the tick benchmark.

    AMOS_BENCH_TICK_LOG=FILE python -m amos_bench.bridge --ros-args ...

The same node class, parameters and executor (amos_common.lifecycle.run_node) as the sim_bridge_node
executable; the only addition: the monotonic time (ns) at which each tick callback starts and
ends, written to FILE (one "start end" line per tick) when the node stops.
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

from amos_common.lifecycle import run_node

LOG_ENV = "AMOS_BENCH_TICK_LOG"


def read_tick_log(path: Path) -> list[tuple[int, int]]:
    """The (start, end) monotonic times (ns) of each tick that ``main`` wrote to ``path``; none
    when the file is not there (the bridge did not stop cleanly)."""
    if not path.exists():
        return []
    lines = path.read_text().split("\n")
    return [
        (int(start), int(end)) for start, end in (line.split() for line in lines if line.strip())
    ]


def main(argv: list[str] | None = None) -> int:
    from amos_sim_bridge.sim_bridge_node import SimBridgeNode

    path = os.environ.get(LOG_ENV)
    if not path:
        print(f"{LOG_ENV} must name the file for the tick times", file=sys.stderr)
        return 2
    starts: list[int] = []
    ends: list[int] = []

    class TimedBridge(SimBridgeNode):
        def _tick(self) -> None:
            starts.append(time.monotonic_ns())
            super()._tick()
            ends.append(time.monotonic_ns())

    try:
        return run_node(TimedBridge, sys.argv if argv is None else argv)
    finally:
        with open(path, "w") as handle:
            handle.writelines(f"{start} {end}\n" for start, end in zip(starts, ends))


if __name__ == "__main__":
    sys.exit(main())
