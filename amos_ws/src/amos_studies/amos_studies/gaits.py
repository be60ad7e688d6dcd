"""The gait table: every walking pattern on the simulated robot, measured (``scripts/gaits.sh``).

``python -m amos_studies.gaits [--v 0 1] [--seeds 0 1 2] [--out DIR] [--docs]`` walks the
robot in the open world with ``LocomotionController(pattern=...)`` at a fixed learner output v,
in lockstep (the controller and the simulation alternate in this one process, without ROS), and
writes to DIR (default ``results/gaits``):

* ``gaits.json``: every run;
* ``gaits.md``: the table, one row per pattern and v (mean over the seeds, and the spread);
* ``figure_gaits.png``: every pattern's path from one start point, one panel per v;
* ``figure_patterns.png``: the joint commands of each pattern (controller only, no physics).

``--docs`` also writes the table, the figures and the sideways check into ``docs/``
(docs/gaits.md, docs/figure_gaits.png, docs/figure_patterns.png).

Definitions (all over the measuring window, after ``settle_s`` of walking):

- body-frame velocity (vx, vy): the robot's centre of mass moved, tick by tick, expressed in the
  heading the front body part had at the start of that tick, averaged (m/s; +x forward,
  +y left; REP 103);
- yaw rate: heading change of the front body part per second (deg/s, + = turning left);
- slip: mean horizontal speed of the loaded feet (``gait_check.foot_slips``), m/s;
- leg contacts: ticks on which links of two different legs touched (self-collision is on);
- fell: ``gait_check.has_fallen`` on any tick.

Why not ``gait_check.measure_gait``: that measure is for the straight ``escape`` walk, the net
displacement of the front body part along its heading at the start of the window (speed, drift
and yaw per metre walked, the figures docs/simulation.md, science's speed prediction and the
walking tests state) and it times the window (ms/tick); here every pattern is measured, turning
and sideways ones too, whose net displacement along the start heading says nothing, so the
centre of mass is integrated in each tick's heading (body frame), and leg contacts and the path
are recorded on every tick, which would enter the gait check's timing. Both walk through
``closed_loop.ClosedLoop`` and share ``window_ticks``, ``foot_slips`` and ``has_fallen``.

The seed drives only the sensor noise, which these open-loop patterns do not read; so that the
seeds differ, seed k also starts the robot heading k·137.5° (seed 0: +x).

The sideways check walks ``sideways_left`` and ``sideways_right`` until the body has moved 2 m
(or 120 s) and reports the largest heading change on the way.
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
from amos_common.robot import JOINT_NAMES
from amos_cpg.motor import LocomotionController
from amos_cpg.patterns import PATTERNS
from amos_description.geometry import yaw_of
from amos_sim_bridge.simulation import AmosSimulation, SimConfig

from amos_studies.closed_loop import ClosedLoop, window_ticks
from amos_studies.gait_check import foot_slips, has_fallen, wrap_angle

DEFAULT_VS: tuple[float, ...] = (0.0, 1.0)
DEFAULT_SEEDS: tuple[int, ...] = (0, 1, 2)
DEFAULT_SETTLE_S = 4.0
DEFAULT_DURATION_S = 12.0
#: Seed k starts the robot heading k times this (deg): the golden angle, so headings never repeat.
SEED_HEADING_DEG = 137.5
SIDEWAYS_CHECK_M = 2.0
SIDEWAYS_CHECK_MAX_S = 120.0
#: The figure of the joint commands: these joints, over this many ticks after a warm-up.
SIGNAL_JOINTS = ("TR1", "CR1", "FR1", "FL1")
SIGNAL_TICKS = 42
SIGNAL_WARMUP_TICKS = 200


@dataclass(frozen=True)
class PatternRun:
    pattern: str
    v: float
    seed: int
    vx_m_s: float
    vy_m_s: float
    yaw_rate_deg_s: float
    slip_m_s: float
    leg_contact_ticks: int
    fell: bool
    #: Heading of the front body part at the end (rad, world frame).
    final_heading_rad: float = 0.0
    #: The centre of mass in the world frame, once per tick from the start (settling included).
    path: list[tuple[float, float]] = field(repr=False, default_factory=list)


def start_heading(seed: int) -> float:
    """The start heading (rad) of seed ``seed``."""
    return math.radians((seed * SEED_HEADING_DEG) % 360.0)


def measure_pattern(
    pattern: str,
    v: float,
    seed: int = 0,
    duration_s: float = DEFAULT_DURATION_S,
    settle_s: float = DEFAULT_SETTLE_S,
) -> PatternRun:
    """Walk ``pattern`` at learner output ``v`` for ``settle_s + duration_s``; measure the
    window (module docstring)."""
    config = SimConfig(start_yaw_rad=start_heading(seed))
    settle_ticks, ticks = window_ticks(config.rate_hz, settle_s, duration_s)
    controller = LocomotionController(pattern=pattern)
    with ClosedLoop(AmosSimulation(config, scenario=None, seed=seed), controller) as loop:
        path = [tuple(loop.sim.centre_of_mass()[:2])]
        for _ in loop.walk(v, settle_ticks):
            path.append(tuple(loop.sim.centre_of_mass()[:2]))
        return _measure_window(loop, pattern, v, seed, ticks, duration_s, path)


def _measure_window(
    loop: ClosedLoop,
    pattern: str,
    v: float,
    seed: int,
    ticks: int,
    duration_s: float,
    path: list[tuple[float, float]],
) -> PatternRun:
    """Walk ``ticks`` more ticks at ``v`` and measure them (module docstring); ``path`` is the
    centre of mass so far, continued here."""
    sim = loop.sim
    forward = sideways = turned = 0.0
    slips: list[float] = []
    contacts = 0
    fell = False
    previous = np.array(path[-1])
    heading = yaw_of(sim.body_pose()[1])
    for _ in loop.walk(v, ticks):
        here = sim.centre_of_mass()[:2]
        path.append(tuple(here))
        dx, dy = here - previous
        forward += math.cos(heading) * dx + math.sin(heading) * dy
        sideways += -math.sin(heading) * dx + math.cos(heading) * dy
        new_heading = yaw_of(sim.body_pose()[1])
        turned += wrap_angle(new_heading - heading)
        previous, heading = here, new_heading
        slips.extend(foot_slips(sim))
        contacts += bool(sim.leg_contacts())
        fell |= has_fallen(sim)
    return PatternRun(
        pattern=pattern,
        v=v,
        seed=seed,
        vx_m_s=forward / duration_s,
        vy_m_s=sideways / duration_s,
        yaw_rate_deg_s=math.degrees(turned) / duration_s,
        slip_m_s=float(np.mean(slips)) if slips else 0.0,
        leg_contact_ticks=contacts,
        fell=fell,
        final_heading_rad=heading,
        path=[(float(x), float(y)) for x, y in path],
    )


@dataclass(frozen=True)
class SidewaysCheck:
    pattern: str
    v: float
    distance_m: float
    time_s: float
    #: Largest |heading − start heading| on the way (deg).
    max_heading_change_deg: float
    #: Mean speed over the walk (m/s) and the forward pattern's vx at the same v (m/s).
    speed_m_s: float


def sideways_check(pattern: str, v: float, seed: int = 0) -> SidewaysCheck:
    """Walk ``pattern`` from rest until the centre of mass is ``SIDEWAYS_CHECK_M`` away."""
    controller = LocomotionController(pattern=pattern)
    sim = AmosSimulation(SimConfig(start_yaw_rad=start_heading(seed)), scenario=None, seed=seed)
    with ClosedLoop(sim, controller) as loop:
        start = sim.centre_of_mass()[:2]
        heading0 = yaw_of(sim.body_pose()[1])
        worst = 0.0
        distance = 0.0
        while sim.time < SIDEWAYS_CHECK_MAX_S and distance < SIDEWAYS_CHECK_M:
            loop.tick(v)
            distance = float(np.linalg.norm(sim.centre_of_mass()[:2] - start))
            worst = max(worst, abs(wrap_angle(yaw_of(sim.body_pose()[1]) - heading0)))
        return SidewaysCheck(
            pattern, v, distance, sim.time, math.degrees(worst), distance / sim.time
        )


@dataclass(frozen=True)
class TableRow:
    pattern: str
    v: float
    runs: list[PatternRun]

    def mean(self, name: str) -> float:
        return float(np.mean([getattr(run, name) for run in self.runs]))

    def spread(self, name: str) -> float:
        values = [getattr(run, name) for run in self.runs]
        return float(max(values) - min(values))


def gait_table(
    vs: Sequence[float] = DEFAULT_VS,
    seeds: Sequence[int] = DEFAULT_SEEDS,
    patterns: Sequence[str] = PATTERNS,
    duration_s: float = DEFAULT_DURATION_S,
    settle_s: float = DEFAULT_SETTLE_S,
    progress=print,
) -> list[TableRow]:
    rows = []
    for v in vs:
        for pattern in patterns:
            runs = [measure_pattern(pattern, v, seed, duration_s, settle_s) for seed in seeds]
            rows.append(TableRow(pattern, v, runs))
            progress(f"  {pattern:24s} v={v:g}: " + _cells(rows[-1]).replace(" | ", "  "))
    return rows


def _signed(value: float, digits: int) -> str:
    """``value`` with its sign, ``digits`` decimals, and no "−0.000" for what rounds to zero."""
    rounded = round(value, digits)
    return f"{rounded + 0.0:+.{digits}f}" if rounded != 0 else f"{0.0:.{digits}f}"


def _cells(row: TableRow) -> str:
    fell = sum(run.fell for run in row.runs)
    return " | ".join(
        (
            f"{_signed(row.mean('vx_m_s'), 3)} ± {row.spread('vx_m_s') / 2:.3f}",
            f"{_signed(row.mean('vy_m_s'), 3)} ± {row.spread('vy_m_s') / 2:.3f}",
            f"{_signed(row.mean('yaw_rate_deg_s'), 1)} ± {row.spread('yaw_rate_deg_s') / 2:.1f}",
            f"{row.mean('slip_m_s'):.3f}",
            f"{sum(run.leg_contact_ticks for run in row.runs)}",
            f"{fell} of {len(row.runs)}" if fell else "no",
        )
    )


TABLE_HEADER = (
    "| pattern | v | vx (m/s) | vy (m/s) | yaw rate (°/s) | foot slip (m/s) | "
    "leg-to-leg contact ticks | falls |\n|---|---|---|---|---|---|---|---|"
)


def table_markdown(rows: Sequence[TableRow]) -> str:
    lines = [TABLE_HEADER]
    lines += [f"| `{row.pattern}` | {row.v:g} | {_cells(row)} |" for row in rows]
    return "\n".join(lines)


def sideways_markdown(checks: Sequence[SidewaysCheck], rows: Sequence[TableRow]) -> str:
    forward = {row.v: row.mean("vx_m_s") for row in rows if row.pattern == "forward"}
    lines = [
        "| pattern | v | 2 m in (s) | speed (m/s) | share of forward vx at that v | "
        "largest heading change (°) |",
        "|---|---|---|---|---|---|",
    ]
    for check in checks:
        share = check.speed_m_s / forward[check.v] if forward.get(check.v) else math.nan
        lines.append(
            f"| `{check.pattern}` | {check.v:g} | {check.time_s:.1f} | {check.speed_m_s:.3f} | "
            f"{share:.0%} | {check.max_heading_change_deg:.1f} |"
        )
    return "\n".join(lines)


#: Twelve distinguishable colours, one per pattern (tab10 and two more).
_COLOURS = (
    *(f"C{i}" for i in range(10)),
    "black",
    "olive",
)
#: A path shorter than this (m) counts as "on the spot" in the figure.
_ON_THE_SPOT_M = 0.1


def draw_trajectories(rows: Sequence[TableRow], path: Path, seed: int = 0) -> None:
    """Every pattern's centre-of-mass path from one start point (seed ``seed``), per v, with an
    arrow along the final heading; the patterns that stay on the spot are listed with their yaw
    rate."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    vs = sorted({row.v for row in rows})
    figure, axes = plt.subplots(1, len(vs), figsize=(6.4 * len(vs), 6.4), squeeze=False)
    for axis, v in zip(axes[0], vs):
        span = 0.0
        spot = []
        for row in (r for r in rows if r.v == v):
            run = next(r for r in row.runs if r.seed == seed)
            xy = np.array(run.path) - run.path[0]
            span = max(span, float(np.abs(xy).max()))
            colour = _COLOURS[PATTERNS.index(row.pattern) % len(_COLOURS)]
            style = "--" if "sideways" in row.pattern or "diagonal" in row.pattern else "-"
            axis.plot(xy[:, 0], xy[:, 1], style, color=colour, label=row.pattern, linewidth=1.5)
            if float(np.linalg.norm(xy[-1])) < _ON_THE_SPOT_M:
                spot.append(f"{row.pattern}: {_signed(row.mean('yaw_rate_deg_s'), 0)}°/s")
        for row in (r for r in rows if r.v == v):
            run = next(r for r in row.runs if r.seed == seed)
            end = np.array(run.path[-1]) - run.path[0]
            if float(np.linalg.norm(end)) >= _ON_THE_SPOT_M:
                colour = _COLOURS[PATTERNS.index(row.pattern) % len(_COLOURS)]
                length = 0.08 * span
                axis.annotate(
                    "",
                    xy=end
                    + length
                    * np.array([np.cos(run.final_heading_rad), np.sin(run.final_heading_rad)]),
                    xytext=end,
                    arrowprops={"arrowstyle": "->", "color": colour, "lw": 1.5},
                )
        axis.plot(0, 0, "k^", markersize=9)
        axis.text(
            0.02,
            0.02,
            "on the spot:\n" + "\n".join(spot),
            transform=axis.transAxes,
            fontsize=7,
            va="bottom",
        )
        seconds = (len(run.path) - 1) / TICK_RATE_HZ
        axis.set_title(f"v = {v:g}: centre of mass over {seconds:.0f} s from ▲ (heading +x)")
        axis.set_aspect("equal")
        axis.grid(alpha=0.3)
        axis.set_xlabel("x (m)")
        axis.set_ylabel("y (m)")
    axes[0][-1].legend(fontsize=7, loc="center left", bbox_to_anchor=(1.0, 0.5))
    figure.suptitle("Every walking pattern from one start point (arrows: the final heading)")
    figure.tight_layout()
    figure.savefig(path, dpi=100)
    plt.close(figure)


def draw_joint_signals(path: Path, v: float = 0.0) -> None:
    """The commands of ``SIGNAL_JOINTS`` in every pattern (controller only), 3 s at ``v``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    columns = 3
    rows = math.ceil(len(PATTERNS) / columns)
    figure, axes = plt.subplots(
        rows, columns, figsize=(13, 2.3 * rows), sharex=True, sharey=True, squeeze=False
    )
    index = [JOINT_NAMES.index(name) for name in SIGNAL_JOINTS]
    styles = ("-", "-", "-", "--")
    t = np.arange(SIGNAL_TICKS) / TICK_RATE_HZ
    for axis, pattern in zip(axes.flat, PATTERNS):
        controller = LocomotionController(pattern=pattern)
        for _ in range(SIGNAL_WARMUP_TICKS):
            controller.step(v)
        q = np.array([controller.step(v) for _ in range(SIGNAL_TICKS)])
        for name, i, style in zip(SIGNAL_JOINTS, index, styles):
            axis.plot(t, q[:, i], style, label=name, linewidth=1.3)
        inputs = controller.inputs
        axis.set_title(
            f"{pattern}: I1..I5 = {inputs.i1:g}, {inputs.i2:g}, {inputs.i3:g}, "
            f"{inputs.i4:g}, {inputs.i5:g}",
            fontsize=8,
        )
        axis.grid(alpha=0.3)
    for axis in axes.flat[len(PATTERNS) :]:
        axis.set_visible(False)
    axes[0][0].legend(fontsize=7, ncol=4, loc="lower left")
    for axis in axes[-1]:
        axis.set_xlabel("time (s)")
    for axis in axes[:, 0]:
        axis.set_ylabel("rad")
    figure.suptitle(
        f"Joint commands per walking pattern at v = {v:g} (right front leg, FL1 dashed)"
    )
    figure.tight_layout()
    figure.savefig(path, dpi=100)
    plt.close(figure)


DOC_HEADER = """# The walking patterns, measured

Generated by `./scripts/gaits.sh --docs` (`amos_studies/gaits.py`, whose docstring defines
every column): the open world, lockstep, {seeds} seeds (seed k starts heading k·137.5°),
{settle:g} s of settling, then {duration:g} s measured. Mean ± half the spread over the seeds.
The design of the patterns: [locomotion.md](locomotion.md).

![every pattern's path from one start point](figure_gaits.png)

"""


def write_outputs(
    rows: Sequence[TableRow],
    checks: Sequence[SidewaysCheck],
    out_dir: Path,
    docs_dir: Path | None,
    seeds: Sequence[int],
    settle_s: float,
    duration_s: float,
) -> None:
    out_dir.mkdir(parents=True, exist_ok=True)
    runs = [asdict(run) for row in rows for run in row.runs]
    summary = {"runs": runs, "sideways_check": [asdict(check) for check in checks]}
    (out_dir / "gaits.json").write_text(json.dumps(summary, indent=1) + "\n")
    text = (
        DOC_HEADER.format(seeds=len(seeds), settle=settle_s, duration=duration_s)
        + table_markdown(rows)
        + "\n\n## Sideways: 2 m from rest\n\n"
        + sideways_markdown(checks, rows)
        + "\n\n## The joint commands of each pattern\n\n"
        + "![joint commands per pattern](figure_patterns.png)\n"
    )
    (out_dir / "gaits.md").write_text(text)
    draw_trajectories(rows, out_dir / "figure_gaits.png", seed=seeds[0])
    draw_joint_signals(out_dir / "figure_patterns.png")
    if docs_dir is not None:
        for name in ("gaits.md", "figure_gaits.png", "figure_patterns.png"):
            (docs_dir / name).write_bytes((out_dir / name).read_bytes())


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--v", type=float, nargs="+", default=list(DEFAULT_VS))
    parser.add_argument("--seeds", type=int, nargs="+", default=list(DEFAULT_SEEDS))
    parser.add_argument("--patterns", nargs="+", choices=PATTERNS, default=list(PATTERNS))
    parser.add_argument("--duration", type=float, default=DEFAULT_DURATION_S, help="s measured")
    parser.add_argument("--settle", type=float, default=DEFAULT_SETTLE_S, help="s before")
    parser.add_argument("--out", type=Path, default=Path("results") / "gaits")
    parser.add_argument("--docs", action="store_true", help="also write docs/gaits.md, figures")
    parser.add_argument("--docs-dir", type=Path, default=Path("docs"), help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.docs and sorted(args.patterns) != sorted(PATTERNS):
        parser.error("--docs needs every pattern")
    print(f"gait table: {len(args.patterns)} patterns, v {args.v}, seeds {args.seeds}")
    rows = gait_table(args.v, args.seeds, args.patterns, args.duration, args.settle)
    checks = []
    if {"sideways_left", "sideways_right"} <= set(args.patterns):
        for v in args.v:
            for pattern in ("sideways_left", "sideways_right"):
                checks.append(sideways_check(pattern, v, seed=args.seeds[0]))
                print(f"  sideways check {pattern} v={v:g}: {checks[-1]}")
    write_outputs(
        rows,
        checks,
        args.out,
        args.docs_dir if args.docs else None,
        args.seeds,
        args.settle,
        args.duration,
    )
    print(table_markdown(rows))
    if checks:
        print(sideways_markdown(checks, rows))
    print(f"written to {args.out}" + (f" and {args.docs_dir}" if args.docs else ""))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
