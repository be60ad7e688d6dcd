"""What each node process costs: CPU time and resident memory, read from /proc (Linux).

A node started through a launcher that does not exec (``ros2 run`` on an installed ROS) is a
child of the launcher: the CPU time is summed over the process and everything below it, the
resident memory is that of its largest member (the node's interpreter, not the shell).
"""

from __future__ import annotations

import contextlib
import itertools
import math
import os
import subprocess
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from amos_bench.common import descendants, largest_status_mb

_CLOCK_TICKS_PER_S = os.sysconf("SC_CLK_TCK")
_SECONDS_PER_HOUR = 3600.0


def cpu_seconds(pid: int) -> float | None:
    """User plus system CPU time (s) of ``pid`` and its descendants; None when it is gone."""
    total, seen = 0, False
    for current in descendants(pid):
        with contextlib.suppress(OSError, ValueError, IndexError):
            with open(f"/proc/{current}/stat") as handle:
                # The command name (field 2) may hold spaces: split after its closing ')'.
                fields = handle.read().rsplit(")", 1)[1].split()
            total += int(fields[11]) + int(fields[12])  # utime, stime (fields 14 and 15)
            seen = True
    return total / _CLOCK_TICKS_PER_S if seen else None


def resident_mb(pid: int) -> float | None:
    """The largest VmRSS (MB) of ``pid`` and its descendants; None when it is gone."""
    return largest_status_mb(pid, "VmRSS:")


def least_squares_slope(xs: Sequence[float], ys: Sequence[float]) -> float | None:
    """Least-squares slope of ``ys`` over ``xs`` (None with fewer than 2 distinct xs)."""
    x = np.asarray(xs, dtype=float)
    y = np.asarray(ys, dtype=float)
    if x.size < 2 or np.ptp(x) <= 0.0:
        return None
    return float(np.polyfit(x, y, 1)[0])


def slope_per_hour(times_s: Sequence[float], values: Sequence[float]) -> float | None:
    """Least-squares slope of ``values`` over ``times_s``, per hour (None with < 2 points)."""
    slope = least_squares_slope(times_s, values)
    return None if slope is None else slope * _SECONDS_PER_HOUR


@dataclass
class Sample:
    wall_s: float
    cpu_s: float
    rss_mb: float


@dataclass
class UsageLog:
    """Samples of each named process over a run; the figures of the whole window."""

    samples: dict[str, list[Sample]] = field(default_factory=dict)

    def sample(self, processes: Mapping[str, subprocess.Popen], wall_s: float | None = None):
        now = time.monotonic() if wall_s is None else wall_s
        for name, process in processes.items():
            if process.poll() is not None:
                continue
            cpu, rss = cpu_seconds(process.pid), resident_mb(process.pid)
            if cpu is not None and rss is not None:
                self.samples.setdefault(name, []).append(Sample(now, cpu, rss))

    @property
    def last_sample_s(self) -> float:
        """When the newest sample of any process was taken (-inf before the first)."""
        times = [runs[-1].wall_s for runs in self.samples.values() if runs]
        return max(times, default=-math.inf)

    def cpu_percent(self, name: str) -> float | None:
        """CPU time over wall time between the first and the last sample, in % of one core."""
        runs = self.samples.get(name, [])
        if len(runs) < 2 or runs[-1].wall_s <= runs[0].wall_s:
            return None
        used = runs[-1].cpu_s - runs[0].cpu_s
        return round(100.0 * used / (runs[-1].wall_s - runs[0].wall_s), 2)

    def series(self, name: str) -> list[list[float]]:
        """[seconds since the first sample, CPU % since the previous sample, resident MB] per
        sample after the first (the figure's curves)."""
        runs = self.samples.get(name, [])
        points = []
        for before, after in itertools.pairwise(runs):
            span = after.wall_s - before.wall_s
            if span > 0:
                cpu = 100.0 * (after.cpu_s - before.cpu_s) / span
                points.append(
                    [round(after.wall_s - runs[0].wall_s, 1), round(cpu, 2), round(after.rss_mb, 2)]
                )
        return points

    def summary(self, name: str) -> dict[str, Any]:
        """CPU % of the window, resident memory at its start and end, the slope of memory."""
        runs = self.samples.get(name, [])
        if not runs:
            return {"samples": 0}
        slope = slope_per_hour([s.wall_s for s in runs], [s.rss_mb for s in runs])
        return {
            "samples": len(runs),
            "window_s": round(runs[-1].wall_s - runs[0].wall_s, 1),
            "cpu_percent": self.cpu_percent(name),
            "rss_mb_start": round(runs[0].rss_mb, 1),
            "rss_mb_end": round(runs[-1].rss_mb, 1),
            "rss_mb_max": round(max(s.rss_mb for s in runs), 1),
            "rss_mb_per_hour": None if slope is None else round(slope, 3),
            "series": self.series(name),
        }
