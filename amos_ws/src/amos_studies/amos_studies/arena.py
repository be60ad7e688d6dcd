"""Obstacle avoidance in the arena, measured (``scripts/arena.sh``).

``python -m amos_studies.arena [--minutes 10] [--seeds 0 1 2] [--v 0] [--out DIR] [--docs]``
walks the robot in the walled arena of each seed (``amos_sim_bridge.world``) for the given
simulated time, once with the reactive avoidance on and once with it off, in lockstep: each tick
the obstacle neurons (``amos_preprocess.obstacle``) read IR1..IR6 of the last tick, the
controller (``amos_cpg``, pattern ``forward`` by default, at a fixed learner output v) answers,
the simulation steps, exactly the order of the node graph, without ROS. It writes to DIR
(default ``results/arena``) ``arena.json``, ``arena.md`` and ``figure_arena.png`` (each seed's
arena with both paths); ``--docs`` also writes docs/arena.md and docs/figure_arena.png.

Per run: the path length (``metrics.path_length``: the front body part, sampled once a
second), the smallest distance from any robot link to a wall or box, the ticks on which the
robot touched one (distance at most ``metrics.TOUCH_DISTANCE_M``), the time of the first touch,
and the share of ticks on which an obstacle neuron was on.
"""

from __future__ import annotations

import argparse
import json
import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
from amos_common.names import TICK_RATE_HZ
from amos_common.robot import SENSOR_INDEX
from amos_cpg.motor import LocomotionController
from amos_cpg.patterns import DEFAULT_PATTERN, PATTERNS
from amos_experiment.metrics import TOUCH_DISTANCE_M, path_length
from amos_preprocess.obstacle import OBSTACLE_SENSORS, ObstacleNetwork
from amos_sim_bridge.simulation import AmosSimulation

from amos_studies.closed_loop import ClosedLoop

DEFAULT_MINUTES = 10.0
DEFAULT_SEEDS: tuple[int, ...] = (0, 1, 2)
_IR_INDEX = [SENSOR_INDEX[label] for label in OBSTACLE_SENSORS]


@dataclass(frozen=True)
class ArenaRun:
    seed: int
    reactive: bool
    pattern: str
    v: float
    minutes: float
    path_length_m: float
    min_distance_m: float
    touch_ticks: int
    first_touch_s: float | None
    avoiding_share: float
    #: The front body part's (x, y), once a second.
    path: list[tuple[float, float]] = field(repr=False, default_factory=list)


def arena_run(
    seed: int,
    reactive: bool,
    minutes: float = DEFAULT_MINUTES,
    v: float = 0.0,
    pattern: str = DEFAULT_PATTERN,
) -> ArenaRun:
    """One run in the arena of ``seed`` (module docstring)."""
    if not minutes > 0:
        raise ValueError(f"minutes must be > 0, got {minutes}")
    sim = AmosSimulation(scenario=None, seed=seed, world="arena")
    controller = LocomotionController(pattern=pattern)
    network = ObstacleNetwork()
    with ClosedLoop(sim, controller) as loop:
        ticks = round(minutes * 60.0 * sim.config.rate_hz)
        xs, ys = [], []
        nearest = math.inf
        touches = 0
        first_touch = None
        avoiding = 0
        for _ in range(ticks):
            obstacles = network.step(sim.sensors().values[_IR_INDEX])
            avoiding += max(obstacles) > 0.0
            loop.tick(v, obstacles if reactive else None)
            distance = sim.obstacle_distance()
            nearest = min(nearest, distance)
            if distance <= TOUCH_DISTANCE_M:
                touches += 1
                if first_touch is None:
                    first_touch = sim.time
            position, _ = sim.body_pose()
            xs.append(float(position[0]))
            ys.append(float(position[1]))
        every = round(TICK_RATE_HZ)
        return ArenaRun(
            seed=seed,
            reactive=reactive,
            pattern=pattern,
            v=v,
            minutes=minutes,
            path_length_m=path_length(xs, ys, every),
            min_distance_m=float(nearest),
            touch_ticks=touches,
            first_touch_s=first_touch,
            avoiding_share=avoiding / ticks,
            path=list(zip(xs[::every], ys[::every])),
        )


def table_markdown(runs: Sequence[ArenaRun]) -> str:
    lines = [
        "| seed | reactive | path (m) | closest (m) | ticks touching | first touch (s) | "
        "avoiding (share of ticks) |",
        "|---|---|---|---|---|---|---|",
    ]
    for run in runs:
        first = "—" if run.first_touch_s is None else f"{run.first_touch_s:.1f}"
        lines.append(
            f"| {run.seed} | {'on' if run.reactive else 'off'} | {run.path_length_m:.1f} | "
            f"{run.min_distance_m:.3f} | {run.touch_ticks} | {first} | {run.avoiding_share:.2f} |"
        )
    return "\n".join(lines)


def draw(runs: Sequence[ArenaRun], path: Path) -> None:
    """One panel per seed: the arena, the path with avoidance on (blue) and off (red)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from amos_sim_bridge.world import arena_layout

    seeds = sorted({run.seed for run in runs})
    figure, axes = plt.subplots(1, len(seeds), figsize=(4.6 * len(seeds), 4.8), squeeze=False)
    for axis, seed in zip(axes[0], seeds):
        for box in arena_layout(seed):
            corners = box.corners()
            axis.fill(corners[:, 0], corners[:, 1], color="0.55" if box.kind == "box" else "0.3")
        for run in (r for r in runs if r.seed == seed):
            xy = np.array(run.path)
            colour = "tab:blue" if run.reactive else "tab:red"
            label = (
                f"reactive {'on' if run.reactive else 'off'}: {run.path_length_m:.0f} m, "
                f"{run.touch_ticks} ticks touching"
            )
            axis.plot(xy[:, 0], xy[:, 1], color=colour, linewidth=0.8, label=label)
        axis.plot(0, 0, "k^", markersize=8)
        axis.set_aspect("equal")
        axis.set_title(f"seed {seed}", fontsize=9)
        axis.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.02))
        axis.set_xticks([])
        axis.set_yticks([])
    minutes = runs[0].minutes
    figure.suptitle(f"{minutes:g} simulated minutes in the arena from ▲, v = {runs[0].v:g}")
    figure.tight_layout()
    figure.savefig(path, dpi=100, bbox_inches="tight")
    plt.close(figure)


DOC_HEADER = """# Obstacle avoidance in the arena, measured

Generated by `./scripts/arena.sh --docs` (`amos_studies/arena.py`, whose docstring defines
every column): pattern `{pattern}`, v = {v:g}, {minutes:g} simulated minutes per run, lockstep.
The arena of each seed: a walled 4 × 4 m square and five boxes ([simulation.md](simulation.md));
the avoidance: [locomotion.md](locomotion.md) and [preprocessing.md](preprocessing.md).

![the paths in each seed's arena](figure_arena.png)

"""


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--minutes", type=float, default=DEFAULT_MINUTES)
    parser.add_argument("--seeds", type=int, nargs="+", default=list(DEFAULT_SEEDS))
    parser.add_argument("--v", type=float, default=0.0)
    parser.add_argument("--pattern", choices=PATTERNS, default=DEFAULT_PATTERN)
    parser.add_argument("--out", type=Path, default=Path("results") / "arena")
    parser.add_argument("--docs", action="store_true", help="also write docs/arena.md, figure")
    parser.add_argument("--docs-dir", type=Path, default=Path("docs"), help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    runs = []
    for seed in args.seeds:
        for reactive in (True, False):
            runs.append(arena_run(seed, reactive, args.minutes, args.v, args.pattern))
            print(table_markdown(runs[-1:]).splitlines()[-1], flush=True)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "arena.json").write_text(json.dumps([asdict(r) for r in runs], indent=1) + "\n")
    text = DOC_HEADER.format(pattern=args.pattern, v=args.v, minutes=args.minutes)
    (args.out / "arena.md").write_text(text + table_markdown(runs) + "\n")
    draw(runs, args.out / "figure_arena.png")
    if args.docs:
        for name in ("arena.md", "figure_arena.png"):
            (args.docs_dir / name).write_bytes((args.out / name).read_bytes())
    print(table_markdown(runs))
    print(f"written to {args.out}" + (f" and {args.docs_dir}" if args.docs else ""))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
