"""Performance benchmarks of the node graph, measured in one run on one machine.

    python -m amos_bench.bench [--quick] [--sections latency,tick,lockstep]
        [--executor events|single] [--compare-executors] [--out results/bench.json]
        [--launcher CMD] [--hardware-minutes M]

Prints a table (each figure against its target) and a JSON summary, also written to ``--out``.
A benchmark, not a test: it reports and exits 0 whatever the figures are (docs/performance.md).

1. latency: raw sensor message -> joint command through preprocess -> ico -> cpg, at 14 Hz, with
   the nodes as processes and spun in one process (median and p99);
2. tick: the realtime bridge's tick period (std) and worst lateness, whole graph as processes,
   on an idle machine and with a CPU burner on the other core;
3. lockstep: real-time factor of the simulation alone, the graph in one process and the nodes
   as processes (the default 6-attack experiment, whose wall time is reported too);
4. memory: peak resident memory (VmHWM) of every node process of the runs above;
5. cpu: the CPU time of each node process at 14 Hz realtime (the whole graph, the predator
   scenario repeating), with the nodes as separate processes and with the controller composed
   in one process (amos_bringup's amos_controller); the composed controller's latency and
   memory come from the latency section;
6. hardware: the hardware bridge against the emulated bus at 1 Mbps, half limp, half armed
   (amos_bench.hardware): bus time per tick, CPU, memory, ticks overrun.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import tempfile
import time
from dataclasses import dataclass, replace
from datetime import datetime
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np
from amos_common.lifecycle import EXECUTORS, executor_kind
from amos_common.names import NodeNames
from amos_experiment.node_launch import COMPOSED_CONTROLLER

from amos_bench import hardware, latency, lockstep, reference, soak, tick
from amos_bench.common import MemoryLog

SECTIONS = ("latency", "tick", "lockstep", "cpu", "hardware")
NODES = (NodeNames.PREPROCESS, NodeNames.ICO, NodeNames.CPG, NodeNames.SIM_BRIDGE)


@dataclass(frozen=True)
class Durations:
    latency_s: float = 60.0
    tick_s: float = 60.0
    sim_ticks: int = 1000
    attacks: int = 6
    lockstep_repeats: int = 3
    cpu_s: float = 60.0
    hardware_minutes: float = 10.0


FULL = Durations()
QUICK = Durations(
    latency_s=8.0,
    tick_s=8.0,
    sim_ticks=150,
    attacks=1,
    lockstep_repeats=1,
    cpu_s=8.0,
    hardware_minutes=0.25,
)

#: (figure, JSON key path, comparison, target, relative to): with a last element, the target is
#: that multiple of another figure (0.7 x rtf.sim_only). No comparison: reported, no target.
TARGETS: tuple[tuple[str, str, str, float, str | None], ...] = (
    ("latency, processes, median", "latency_ms.processes.p50", "<=", 2.5, None),
    ("latency, processes, p99", "latency_ms.processes.p99", "<=", 6.0, None),
    ("latency, one process, median", "latency_ms.one_process.p50", "<=", 1.5, None),
    ("latency, one process, p99", "latency_ms.one_process.p99", "", 0.0, None),
    ("latency, composed controller, median", "latency_ms.composed.p50", "<=", 1.5, None),
    ("latency, composed controller, p99", "latency_ms.composed.p99", "", 0.0, None),
    ("latency floor, 3 relays, median", "latency_ms.transport_floor_processes.p50", "", 0.0, None),
    ("realtime tick, period std", "tick.std_ms", "<=", 0.5, None),
    ("realtime tick, worst lateness", "tick.worst_late_ms", "<=", 10.0, None),
    ("realtime tick, published, period std", "tick.published_std_ms", "", 0.0, None),
    ("realtime tick, published, worst lateness", "tick.published_worst_late_ms", "", 0.0, None),
    ("plain 14 Hz sleep loop, period std", "tick.reference_std_ms", "", 0.0, None),
    ("plain 14 Hz sleep loop, worst lateness", "tick.reference_worst_late_ms", "", 0.0, None),
    ("realtime tick, period std, loaded", "tick.std_loaded_ms", "", 0.0, None),
    ("realtime tick, worst lateness, loaded", "tick.worst_late_loaded_ms", "", 0.0, None),
    ("lockstep RTF, simulation alone", "rtf.sim_only", "", 0.0, None),
    ("lockstep RTF, graph in one process", "rtf.graph_one_process", ">=", 0.7, "rtf.sim_only"),
    ("lockstep RTF, nodes as processes", "rtf.graph_processes", ">=", 0.5, "rtf.sim_only"),
    ("default experiment, wall time (s)", "experiment_wall_s", "<", 30.0, None),
    *((f"peak RSS, {node} (MB)", f"rss_mb.{node}", "<=", 120.0, None) for node in NODES),
    ("peak RSS, composed controller (MB)", "rss_mb.composed", "<=", 100.0, None),
    *(
        (f"CPU at 14 Hz, {node} (% of a core)", f"cpu_percent.{node}", "", 0.0, None)
        for node in NODES
    ),
    ("CPU at 14 Hz, the 3 controller processes", "cpu_percent.controller_processes", "", 0.0, None),
    ("CPU at 14 Hz, composed controller", "cpu_percent.composed", "<=", 3.0, None),
    ("CPU at 14 Hz, bridge beside it", "cpu_percent.composed_bridge", "", 0.0, None),
    ("hardware bridge, bus read, median (ms)", "hardware.bus_read_ms.median_ms", "", 0.0, None),
    ("hardware bridge, bus read, p99 (ms)", "hardware.bus_read_ms.p99_ms", "", 0.0, None),
    ("hardware bridge, CPU limp (% of a core)", "hardware.cpu_percent.limp", "<=", 5.0, None),
    ("hardware bridge, CPU armed (% of a core)", "hardware.cpu_percent.armed", "<=", 5.0, None),
    ("hardware bridge, RSS (MB)", "hardware.rss_mb", "<=", 120.0, None),
    ("hardware bridge, ticks overrun in the window", "hardware.ticks_overrun", "<=", 0.0, None),
    ("machine: busy loop, longest gap (ms)", "machine.busy_loop.longest_gap_ms", "", 0.0, None),
    ("machine: busy loop, time lost (%)", "machine.busy_loop.time_lost_percent", "", 0.0, None),
)


def say(text: str) -> None:
    print(f"[bench] {text}", file=sys.stderr, flush=True)


def machine() -> dict[str, Any]:
    model = platform.processor() or "unknown"
    try:
        with open("/proc/cpuinfo") as handle:
            for line in handle:
                if line.startswith("model name"):
                    model = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass

    def version(distribution: str) -> str | None:
        try:
            return metadata.version(distribution)
        except metadata.PackageNotFoundError:
            return None

    return {
        "cores": os.cpu_count(),
        "cpu_model": model,
        "kernel": platform.release(),
        "python": platform.python_version(),
        "rclpy": version("ros-jazzy-rclpy") or os.environ.get("ROS_DISTRO"),
        "pybullet": version("pybullet"),
        "rmw": os.environ.get("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp (default)"),
        "load_average_start": [round(x, 2) for x in os.getloadavg()],
    }


def _get(data: dict[str, Any], path: str) -> Any:
    for key in path.split("."):
        if not isinstance(data, dict) or key not in data:
            return None
        data = data[key]
    return data


def checks(summary: dict[str, Any]) -> list[dict[str, Any]]:
    rows = []
    for figure, path, comparison, target, relative_to in TARGETS:
        value = _get(summary, path)
        limit: float | None = target if comparison else None
        if relative_to is not None:
            base = _get(summary, relative_to)
            limit = None if base is None else round(target * base, 2)
        met = None
        if value is not None and limit is not None:
            met = {"<=": value <= limit, "<": value < limit, ">=": value >= limit}[comparison]
        target_text = ""
        if comparison:
            target_text = f"{comparison} {target}" + (f" x {relative_to}" if relative_to else "")
            if relative_to and limit is not None:
                target_text += f" = {limit}"
        rows.append(
            {"figure": figure, "key": path, "value": value, "target": target_text, "met": met}
        )
    return rows


def table(rows: list[dict[str, Any]]) -> str:
    width = max(len(r["figure"]) for r in rows)
    lines = [f"{'figure':<{width}}  {'measured':>10}  {'target':<30}  status"]
    lines.append("-" * len(lines[0]))
    for row in rows:
        value = "n/a" if row["value"] is None else f"{row['value']:.4g}"
        status = {True: "ok", False: "MISSED", None: ""}[row["met"]]
        lines.append(f"{row['figure']:<{width}}  {value:>10}  {row['target']:<30}  {status}")
    return "\n".join(lines)


def run_sections(
    sections: tuple[str, ...],
    durations: Durations,
    kind: str,
    launcher: list[str],
    scratch: Path,
    memory: MemoryLog,
) -> dict[str, Any]:
    """Every figure of the chosen sections with executor ``kind`` in every process."""
    os.environ["AMOS_EXECUTOR"] = kind
    summary: dict[str, Any] = {"executor": kind}
    if "latency" in sections:
        say(f"[{kind}] latency, nodes as processes, {durations.latency_s:g} s at 14 Hz")
        processes = latency.processes(
            durations.latency_s, launcher, scratch / f"latency-{kind}", memory, kind
        )
        say(f"[{kind}] latency, nodes in one process, {durations.latency_s:g} s at 14 Hz")
        one = latency.one_process(durations.latency_s, kind)
        floor_s = min(durations.latency_s, 30.0)
        say(f"[{kind}] latency floor: three relay processes, {floor_s:g} s at 14 Hz")
        floor = latency.transport_floor(floor_s, scratch / f"floor-{kind}", kind)
        say(f"[{kind}] latency, composed controller, {durations.latency_s:g} s at 14 Hz")
        composed = latency.processes(
            durations.latency_s,
            launcher,
            scratch / f"latency-composed-{kind}",
            memory,
            kind,
            executables=(COMPOSED_CONTROLLER,),
        )
        summary["latency_ms"] = {
            "processes": processes,
            "one_process": one,
            "composed": composed,
            "transport_floor_processes": floor,
        }
    if "tick" in sections:
        details = {}
        for loaded in (False, True):
            label = "loaded" if loaded else "idle"
            say(f"[{kind}] realtime tick, {label}, {durations.tick_s:g} s")
            details[label] = tick.realtime(
                durations.tick_s,
                launcher,
                scratch / f"tick-{label}-{kind}",
                memory,
                kind,
                loaded=loaded,
            )
        idle, busy = details["idle"], details["loaded"]
        summary["tick"] = {
            "std_ms": idle["std_ms"],
            "worst_late_ms": idle["worst_late_ms"],
            "std_loaded_ms": busy["std_ms"],
            "worst_late_loaded_ms": busy["worst_late_ms"],
            "published_std_ms": idle["published"]["std_ms"],
            "published_worst_late_ms": idle["published"]["worst_late_ms"],
            "reference_std_ms": (idle["reference_sleep_loop"] or {}).get("std_ms"),
            "reference_worst_late_ms": (idle["reference_sleep_loop"] or {}).get("worst_late_ms"),
            **details,
        }
    if "lockstep" in sections:
        # The machine's speed drifts (other guests): each of the three is run ``repeats`` times,
        # interleaved, and the medians are compared.
        runs: dict[str, list[dict[str, Any]]] = {"sim_only": [], "one_process": [], "processes": []}
        for repeat in range(durations.lockstep_repeats):
            count = f"{repeat + 1} of {durations.lockstep_repeats}"
            say(f"[{kind}] lockstep {count}, simulation alone, {durations.sim_ticks} ticks")
            runs["sim_only"].append(lockstep.sim_only(durations.sim_ticks))
            for label, in_process in (("one_process", True), ("processes", False)):
                where = "graph in one process" if in_process else "nodes as processes"
                say(f"[{kind}] lockstep {count}, {where}, {durations.attacks} attacks")
                out_dir = scratch / f"lockstep-{label}-{kind}-{repeat}"
                runs[label].append(
                    lockstep.graph(durations.attacks, out_dir, in_process, launcher, memory)
                )

        def median(label: str, key: str) -> float:
            return round(float(np.median([run[key] for run in runs[label]])), 3)

        sim_rtf = median("sim_only", "rtf")
        summary["rtf"] = {
            "sim_only": sim_rtf,
            "graph_one_process": median("one_process", "rtf"),
            "graph_processes": median("processes", "rtf"),
            "ratio_one_process": round(median("one_process", "rtf") / sim_rtf, 3),
            "ratio_processes": round(median("processes", "rtf") / sim_rtf, 3),
        }
        summary["ms_per_tick"] = {label: median(label, "ms_per_tick") for label in runs}
        summary["experiment_wall_s"] = median("processes", "run_wall_s")
        summary["lockstep"] = runs
    if "cpu" in sections:
        summary.update(cpu_figures(durations.cpu_s, kind, launcher, scratch, memory))
    if "hardware" in sections:
        minutes = durations.hardware_minutes
        say(f"[{kind}] hardware bridge on the emulated bus, {minutes:g} min")
        summary["hardware"] = hardware.run(
            minutes, launcher, scratch / f"hardware-{kind}", memory, out=say
        )
    return summary


def cpu_figures(
    seconds: float, kind: str, launcher: list[str], scratch: Path, memory: MemoryLog
) -> dict[str, Any]:
    """``cpu_percent.<node>`` with the nodes as processes, ``cpu_percent.composed`` (and the
    bridge beside it) with the controller in one process: the realtime soak's window."""
    runs = {}
    for label, composed in (("processes", False), ("composed", True)):
        say(f"[{kind}] CPU at 14 Hz realtime, {label}, {seconds:g} s")
        runs[label] = soak.soak(
            "realtime",
            launcher=launcher,
            log_dir=scratch / f"cpu-{label}-{kind}",
            minutes=seconds / 60.0,
            composed=composed,
            memory=memory,
            out=lambda _: None,
        )

    def cpu(label: str, node: str) -> float | None:
        return runs[label]["nodes"].get(node, {}).get("cpu_percent")

    separate = {node: cpu("processes", node) for node in NODES}
    controller = [separate[node] for node in NODES[:-1]]
    return {
        "cpu_percent": {
            **separate,
            "controller_processes": None if None in controller else round(sum(controller), 2),
            "composed": cpu("composed", COMPOSED_CONTROLLER),
            "composed_bridge": cpu("composed", NodeNames.SIM_BRIDGE),
        },
        "cpu": {
            label: {key: run.get(key) for key in ("window_s", "nodes", "ticks", "answers")}
            for label, run in runs.items()
        },
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="short runs, a smoke check")
    parser.add_argument(
        "--sections", default=",".join(SECTIONS), help=f"comma list of {', '.join(SECTIONS)}"
    )
    parser.add_argument(
        "--executor", choices=EXECUTORS, default=None, help="default: $AMOS_EXECUTOR or events"
    )
    parser.add_argument(
        "--compare-executors",
        action="store_true",
        help="measure with every executor; the main figures are those of --executor",
    )
    parser.add_argument("--out", type=Path, default=Path("results/bench.json"))
    parser.add_argument(
        "--launcher",
        default="",
        help="command that starts a node as LAUNCHER PKG EXE ARGS (default: as ros2 run does)",
    )
    parser.add_argument(
        "--hardware-minutes",
        type=float,
        default=None,
        help=f"window of the hardware section (default {FULL.hardware_minutes:g}, "
        f"{QUICK.hardware_minutes:g} with --quick)",
    )
    options = parser.parse_args(argv)
    sections = tuple(s.strip() for s in options.sections.split(",") if s.strip())
    unknown = [s for s in sections if s not in SECTIONS]
    if unknown:
        parser.error(f"unknown sections {unknown}; expected some of {', '.join(SECTIONS)}")
    kind = executor_kind(options.executor)
    durations = QUICK if options.quick else FULL
    if options.hardware_minutes is not None:
        durations = replace(durations, hardware_minutes=options.hardware_minutes)
    launcher = options.launcher.split()
    kinds = [kind, *(k for k in EXECUTORS if k != kind)] if options.compare_executors else [kind]

    started = time.monotonic()
    summary: dict[str, Any] = {
        "date": datetime.now().isoformat(timespec="seconds"),
        "machine": machine(),
        "quick": options.quick,
        "durations": durations.__dict__,
    }
    busy_s = 2.0 if options.quick else 10.0
    say(f"the machine: a busy loop for {busy_s:g} s (time the process is not scheduled)")
    summary["machine"]["busy_loop"] = reference.busy_loop(busy_s)
    by_executor = {}
    with tempfile.TemporaryDirectory(prefix="amos-bench-") as scratch:
        for current in kinds:
            memory = MemoryLog()
            figures = run_sections(sections, durations, current, launcher, Path(scratch), memory)
            peaks = {
                "composed" if name == COMPOSED_CONTROLLER else name: value
                for name, value in memory.peaks.items()
            }
            figures["rss_mb"] = dict(sorted(peaks.items()))
            by_executor[current] = figures
    summary.update(by_executor[kind])
    if options.compare_executors:
        summary["by_executor"] = {
            k: {"checks": checks(v), **v} for k, v in by_executor.items() if k != kind
        }
    summary["machine"]["load_average_end"] = [round(x, 2) for x in os.getloadavg()]
    summary["bench_wall_s"] = round(time.monotonic() - started, 1)
    summary["checks"] = checks(summary)

    print(json.dumps(summary, indent=2))
    print()
    info = summary["machine"]
    print(f"machine: {info['cores']} cores, {info['cpu_model']}; executor {kind}")
    print(table(summary["checks"]))
    if options.compare_executors:
        for other, figures in summary["by_executor"].items():
            print(f"\nexecutor {other}:")
            print(table(figures["checks"]))
    options.out.parent.mkdir(parents=True, exist_ok=True)
    options.out.write_text(json.dumps(summary, indent=2) + "\n")
    print(f"\nwritten to {options.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
