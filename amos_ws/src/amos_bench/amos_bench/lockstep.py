"""Lockstep speed: real-time factor (simulated s / wall s) of the simulation alone, the whole
graph in one process and the nodes as processes; the wall time of the default experiment."""

from __future__ import annotations

import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from amos_common.names import TICK_RATE_HZ

from amos_bench.common import MemoryLog, private_namespace


def sim_only(ticks: int, v: float = 0.5) -> dict[str, Any]:
    """The physics floor: the simulation with its predator scenario, stepped by scripted
    commands from the locomotion network, no ROS."""
    from amos_cpg.motor import LocomotionController
    from amos_sim_bridge.simulation import AmosSimulation, ScenarioConfig, SimConfig
    from amos_studies.closed_loop import ClosedLoop

    sim = AmosSimulation(SimConfig(), ScenarioConfig(), seed=0)
    with ClosedLoop(sim, LocomotionController()) as loop:
        loop.run(v, 10)  # warm-up: first contacts, caches
        start_sim, start = sim.time, time.perf_counter()
        loop.run(v, ticks)
        wall = time.perf_counter() - start
        simulated = sim.time - start_sim
    return {
        "ticks": ticks,
        "wall_s": round(wall, 3),
        "ms_per_tick": round(wall / ticks * 1000.0, 3),
        "rtf": round(simulated / wall, 2),
    }


def graph(
    attacks: int,
    out_dir: Path,
    in_process: bool,
    launcher: Sequence[str],
    memory: MemoryLog,
) -> dict[str, Any]:
    """One experiment run (``experiment.run``) in lockstep: the real-time factor of its
    stepping phase (first to last tick, as for the simulation alone) and the wall time of the
    whole run (start-up, discovery, the run, the report)."""
    from amos_experiment.experiment import ExperimentConfig, run

    config = ExperimentConfig(
        attacks=attacks,
        namespace=private_namespace("lockstep"),
        launcher=tuple(launcher),
    )
    last_sample = {"t": 0.0}
    #: (wall, sim) at the first and the latest tick the recorder has seen: the stepping phase,
    #: without the start-up the experiment's own realtime_factor includes.
    first: list[float] = []
    latest: list[float] = []

    def observe(supervisor: Any) -> None:
        now = time.monotonic()
        recorder = supervisor.recorder
        if recorder.ticks > 0:
            if not first:
                first[:] = (now, recorder.sim_time)
            latest[:] = (now, recorder.sim_time)
        if now - last_sample["t"] > 0.5:
            last_sample["t"] = now
            memory.sample(supervisor.processes)

    start = time.perf_counter()
    result = run(config, out_dir, in_process=in_process, out=lambda _: None, supervise=observe)
    wall = time.perf_counter() - start
    metrics = result.metrics
    stepping_wall = latest[0] - first[0]
    stepped = latest[1] - first[1]
    ticks = round(stepped * TICK_RATE_HZ)
    return {
        "attacks": attacks,
        "ticks": ticks,
        "sim_s": round(stepped, 2),
        "stepping_wall_s": round(stepping_wall, 3),
        "ms_per_tick": round(stepping_wall / max(1, ticks) * 1000.0, 3),
        "rtf": round(stepped / stepping_wall, 2),
        "run_wall_s": round(wall, 2),
        "rtf_with_start_up": metrics["realtime_factor"],
        "attacks_to_learn": metrics["attacks_to_learn"],
    }
