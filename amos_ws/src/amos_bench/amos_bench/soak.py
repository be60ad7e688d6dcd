"""Soak: the graph run for a long time, watched for what only shows over time.

    python -m amos_bench.soak [--minutes N] [--attacks N] [--ceiling-attacks N] [--composed]
        [--skip-realtime] [--skip-lockstep] [--out results/soak.json] [--figure PNG]
        [--launcher CMD]
    python -m amos_bench.soak --draw results/soak.json --figure docs/figure_soak.png

Three runs, every node as its own process (or the controller composed in one), the predator
scenario on (default protocol, mu and seed):

1. ``realtime``: 14 Hz on the wall clock for ``--minutes`` (default 10), the scenario repeating.
   Per node: CPU % of one core and resident memory at the start and end of the window, with the
   least-squares slope (MB per hour). Ticks: missed and late (the bridge times its own tick
   callbacks, as in the tick benchmark); answers: the latency from a tick's /clock to the joint
   command stamped with that tick (both as this process receives them), and ticks the
   controller left unanswered.
2. ``lockstep``: ``--attacks`` attacks (default 1,000) from an untrained robot, as fast as the
   graph goes. Resident memory of each node every 100 attacks (the growth per 100 attacks), the
   attack where the sound alone first drove the escape, and whether every later attack was
   escaped the same way.
3. ``ceiling``: ``--ceiling-attacks`` paired (delay) attacks (default 200) from rho1 at its
   ceiling rho1_max, the state any number of paired US onsets leaves (docs/model.md D13):
   every attack must be escaped on the sound, and no node may refuse an input.

Each run keeps only the attack in progress: an attack is measured (amos_experiment.metrics) as
soon as the next one begins, and its ticks dropped, so a run of any length fits in memory. The
nodes' event totals (inputs refused, stray commands, ...) are read from /diagnostics.

A report, not a test: it prints a summary and writes JSON (``--out``), whatever the figures are.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import sys
import tempfile
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import rclpy
from amos_common.lifecycle import make_executor, tear_down
from amos_common.names import TICK_RATE_HZ, NodeNames, Topics
from amos_common.qos import TICK_QOS
from amos_experiment import metrics
from amos_experiment.experiment import CONTROLLER_TOPICS, ExperimentConfig
from amos_experiment.node_launch import COMPOSED_CONTROLLER
from amos_learning.ico import DEFAULT_RHO1_MAX
from amos_recorder.recorder_node import RecorderNode
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.context import Context
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState

from amos_bench import bridge, common
from amos_bench.common import CONTROLLER, MemoryLog, private_namespace
from amos_bench.tick import tick_statistics
from amos_bench.usage import UsageLog, least_squares_slope, resident_mb

#: Realtime: the window starts this long after the first tick (imports, first attack's set-up).
WARMUP_S = 10.0
#: Realtime: how often each node's CPU time and memory are read.
SAMPLE_EVERY_S = 10.0
#: Lockstep: memory is read after every this many attacks.
MEMORY_EVERY_ATTACKS = 100
#: Attacks in a realtime soak's scenario: more than any soak reaches, so it never finishes.
ENDLESS_ATTACKS = 1_000_000
#: Progress is printed at least this often (wall s).
PROGRESS_EVERY_S = 15.0
#: Tick times are kept to this many decimals to match a command's stamp to its tick.
_STAMP_DECIMALS = 6


def _seconds(stamp: Any) -> float:
    return round(stamp.sec + stamp.nanosec * 1e-9, _STAMP_DECIMALS)


class AttackLedger:
    """Per-attack figures of a run too long to keep every tick.

    :meth:`harvest` measures each attack that has ended (the next one has begun) with
    :func:`amos_experiment.metrics.attack_metrics` and drops its ticks from the table's rows,
    keeping what the attack in progress is measured against (the row before it, and the
    speed of the last ``ESCAPE_WINDOW_S`` before it)."""

    def __init__(self, escape_speed_m_s: float) -> None:
        self.escape_speed_m_s = escape_speed_m_s
        self.attacks: list[dict[str, Any]] = []
        self.ticks = 0
        self.ticks_missing = 0
        self._last_t: float | None = None
        self._counted = 0  # rows of the table already counted in ``ticks``

    def harvest(self, rows: list[dict[str, float]]) -> list[dict[str, Any]]:
        """Measure the attacks in ``rows`` that have ended; returns them. ``rows`` is cut."""
        for row in rows[self._counted :]:
            t = row["t"]
            if self._last_t is not None:
                self.ticks_missing += max(0, round((t - self._last_t) * TICK_RATE_HZ) - 1)
            self._last_t = t
            self.ticks += 1
        self._counted = len(rows)
        if not rows:
            return []
        current = rows[-1]["attack"]
        done = self.attacks[-1]["index"] if self.attacks else 0
        if not math.isfinite(current) or current <= done + 1:
            return []
        ended = [attack for attack in self._measure(rows) if done < attack["index"] < current]
        self.attacks += ended
        first_open = next(i for i, row in enumerate(rows) if row["attack"] == current)
        # Kept before it: the row it starts from (the US and rho1 before it) and the span the
        # escape judgement averages the speed over, which reaches back before its start.
        reach = rows[first_open]["t"] - metrics.ESCAPE_WINDOW_S - 1.5 / TICK_RATE_HZ
        keep = next(i for i, row in enumerate(rows) if row["t"] >= reach)
        del rows[: max(0, min(keep, first_open - 1))]
        self._counted = len(rows)
        return ended

    def _measure(self, rows: list[dict[str, float]]) -> list[dict[str, Any]]:
        columns = {name: [row[name] for row in rows] for name in rows[0]}
        return metrics.attack_metrics(columns, self.escape_speed_m_s)

    def close(self, rows: list[dict[str, float]]) -> None:
        """Measure what is left in ``rows`` once the run has finished (the last attack has no
        successor to close it)."""
        self.harvest(rows)
        if not rows:
            return
        done = self.attacks[-1]["index"] if self.attacks else 0
        self.attacks += [a for a in self._measure(rows) if a["index"] > done]

    def summary(self) -> dict[str, Any]:
        """Attacks, the first escaped on the sound alone, and whether every later one was."""
        escaped = [metrics.escaped_on_the_sound(a) for a in self.attacks]
        learned = next((a["index"] for a, e in zip(self.attacks, escaped) if e), None)
        later = [e for a, e in zip(self.attacks, escaped) if learned and a["index"] >= learned]
        return {
            "attacks": len(self.attacks),
            "attacks_to_learn": learned,
            "escaped_on_the_sound_after_learning": sum(later),
            "attacks_after_learning": len(later),
            "every_later_attack_escaped": bool(later) and all(later),
            "not_escaped_after_learning": [
                a["index"]
                for a, e in zip(self.attacks, escaped)
                if learned and a["index"] >= learned and not e
            ][:20],
            "us_onsets_total": sum(a["us_onsets"] for a in self.attacks),
            "rho1_final": self.attacks[-1]["rho1_after"] if self.attacks else None,
            "ended_by": _counts(a["ended_by"] for a in self.attacks),
            "ticks": self.ticks,
            "ticks_missing": self.ticks_missing,
        }


def _counts(values: Any) -> dict[str, int]:
    counts: dict[str, int] = {}
    for value in values:
        counts[str(value)] = counts.get(str(value), 0) + 1
    return counts


class AnswerProbe(Node):
    """Times each tick's answer (the joint command stamped with the tick's /clock) from the
    tick's /clock, as this process receives both; keeps every node's event totals from
    /diagnostics."""

    def __init__(self, context: Context, namespace: str) -> None:
        super().__init__(
            "soak_answer_probe",
            namespace=namespace,
            context=context,
            start_parameter_services=False,
        )
        self.latencies_ms: list[float] = []
        self.ticks = 0
        self.answered = 0
        self.late = 0  # answers that came after the next tick's /clock
        self.events_total: dict[str, dict[str, int]] = {}
        #: Every node heard from on /diagnostics (an empty events_total then means no event).
        self.reporting: set[str] = set()
        self._clock_at: dict[float, float] = {}
        self._early: dict[float, float] = {}  # answers that came before their tick's /clock
        self.answered_before_its_clock = 0
        self._newest = -math.inf
        self.create_subscription(Clock, Topics.CLOCK, self._on_clock, TICK_QOS)
        self.create_subscription(JointState, Topics.JOINT_COMMANDS, self._on_command, TICK_QOS)
        self.create_subscription(
            DiagnosticArray, Topics.DIAGNOSTICS, self._on_diagnostics, QoSProfile(depth=100)
        )

    def _on_clock(self, message: Clock) -> None:
        t = _seconds(message.clock)
        self._newest = max(self._newest, t)
        self.ticks += 1
        if self._early.pop(t, None) is not None:
            # Its answer came first (two writers, two paths: their order is not kept).
            self.answered += 1
            self.answered_before_its_clock += 1
            return
        self._clock_at[t] = time.monotonic()
        if len(self._clock_at) > 4 * TICK_RATE_HZ:  # answers older than a few ticks are strays
            del self._clock_at[min(self._clock_at)]

    def _on_command(self, message: JointState) -> None:
        t = _seconds(message.header.stamp)
        sent = self._clock_at.pop(t, None)
        if sent is None:
            if t > self._newest:  # before its tick's /clock reached this process
                self._early[t] = time.monotonic()
                if len(self._early) > 4 * TICK_RATE_HZ:
                    del self._early[min(self._early)]
            return
        self.latencies_ms.append((time.monotonic() - sent) * 1000.0)
        self.answered += 1
        if t < self._newest:
            self.late += 1

    def _on_diagnostics(self, message: DiagnosticArray) -> None:
        for status in message.status:
            self.reporting.add(status.name)
            totals = {
                kv.key[: -len("_total")]: int(kv.value)
                for kv in status.values
                if kv.key.endswith("_total") and kv.value.lstrip("-").isdigit()
            }
            if totals:
                self.events_total[status.name] = totals

    def reset(self) -> None:
        """Start the window: only ticks whose /clock comes from now on are counted."""
        self.latencies_ms.clear()
        self._clock_at.clear()
        self._early.clear()
        self.ticks = self.answered = self.late = self.answered_before_its_clock = 0

    def answers(self) -> dict[str, Any]:
        # The window's last tick may still be on its way when the window closes: not missing.
        pending = 1 if self._newest in self._clock_at else 0
        return {
            "latency_ms": common.summary(self.latencies_ms),
            "ticks": self.ticks,
            "answered": self.answered,
            "unanswered": self.ticks - self.answered - pending,
            "pending_at_the_end": pending,
            "answered_after_the_next_tick": self.late,
            "answered_before_its_clock": self.answered_before_its_clock,
            "measured": "tick's /clock to the joint command stamped with it, as received here",
        }


def _refused(events_total: dict[str, dict[str, int]]) -> dict[str, int]:
    """Inputs refused by any node, by node and event (only those not zero)."""
    return {
        f"{node}:{name}": count
        for node, totals in sorted(events_total.items())
        for name, count in sorted(totals.items())
        if name.endswith("_refused") and count
    }


def soak(
    kind: str,
    *,
    launcher: Sequence[str],
    log_dir: Path,
    minutes: float = 10.0,
    attacks: int = 1000,
    composed: bool = False,
    ico_parameters: dict[str, Any] | None = None,
    memory: MemoryLog | None = None,
    out: Callable[[str], None] = print,
) -> dict[str, Any]:
    """One soak run; ``kind`` is ``realtime`` (``minutes``) or ``lockstep`` (``attacks``).
    ``memory`` also gets each node's peak resident memory (the benchmark's figure)."""
    realtime = kind == "realtime"
    namespace = private_namespace(f"soak_{kind}")
    config = ExperimentConfig(
        attacks=ENDLESS_ATTACKS if realtime else attacks,
        realtime=realtime,
        namespace=namespace,
        ico_parameters=dict(ico_parameters or {}),
        bridge_parameters={"stop_when_finished": not realtime},
        composed=composed,
    )
    log_dir.mkdir(parents=True, exist_ok=True)
    parameters = config.node_parameters(log_dir)
    controller: tuple[str, ...] = CONTROLLER
    if composed:
        controller = (COMPOSED_CONTROLLER,)
    # Realtime: the bridge times its own ticks (amos_bench.bridge, as in the tick benchmark).
    tick_log = log_dir / "bridge_ticks.txt"
    programs = {NodeNames.SIM_BRIDGE: [sys.executable, "-m", "amos_bench.bridge"]}
    env = {bridge.LOG_ENV: str(tick_log)} if realtime else {}

    context = Context()
    rclpy.init(context=context)
    executor = make_executor(context=context)
    recorder = RecorderNode(
        context=context,
        namespace=namespace,
        parameter_overrides=[Parameter("use_sim_time", value=True)],
    )
    probe = AnswerProbe(context, namespace)
    for node in (recorder, probe):
        executor.add_node(node)
    ledger = AttackLedger(config.approach_speed_m_s)
    usage = UsageLog()
    memory_points: list[dict[str, Any]] = []
    started = time.monotonic()
    window: list[float] = []
    try:
        with contextlib.ExitStack() as stack:
            running = stack.enter_context(
                common.node_processes(launcher, namespace, controller, log_dir, parameters, env)
            )

            def check() -> None:
                common.check_alive(running, log_dir)

            common.spin_until(
                executor,
                lambda: recorder.hears(CONTROLLER_TOPICS),
                60.0,
                "the controller's publishers",
                check,
            )
            running.update(
                stack.enter_context(
                    common.node_processes(
                        launcher,
                        namespace,
                        (NodeNames.SIM_BRIDGE,),
                        log_dir,
                        parameters,
                        env,
                        programs if realtime else None,
                    )
                )
            )
            common.spin_until(executor, lambda: recorder.ticks > 0, 60.0, "the first tick", check)
            first_tick = time.monotonic()
            end = first_tick + WARMUP_S + minutes * 60.0
            next_sample = first_tick + WARMUP_S if realtime else first_tick
            next_progress = first_tick + PROGRESS_EVERY_S
            while True:
                executor.spin_once(timeout_sec=0.1)
                now = time.monotonic()
                for attack in ledger.harvest(recorder.table.rows):
                    if not realtime and (
                        attack["index"] == 1 or attack["index"] % MEMORY_EVERY_ATTACKS == 0
                    ):
                        point = _memory_point(attack["index"], now - first_tick, running)
                        memory_points.append(point)
                if realtime and now >= next_sample:
                    if not window:
                        window.append(now)
                        probe.reset()
                    usage.sample(running, now)
                    if memory is not None:
                        memory.sample(running)
                    next_sample += SAMPLE_EVERY_S
                if now >= next_progress:
                    out(_progress(kind, ledger, now - first_tick, minutes, attacks))
                    next_progress = now + PROGRESS_EVERY_S
                check()
                if (realtime and now >= end) or (not realtime and recorder.finished):
                    break
            if realtime:
                if time.monotonic() - usage.last_sample_s > 1.0:  # not twice at one moment
                    usage.sample(running)
                window.append(time.monotonic())
            wall = time.monotonic() - first_tick
            if realtime:  # the attack in progress is cut short: not measured
                ledger.harvest(recorder.table.rows)
            else:
                ledger.close(recorder.table.rows)
                memory_points.append(_memory_point(len(ledger.attacks), wall, running))
    finally:
        tear_down(executor, [probe, recorder], context)
    result: dict[str, Any] = {
        "kind": kind,
        "deployment": "composed" if composed else "processes",
        "wall_s": round(wall, 1),
        "sim_s": round(recorder.sim_time, 1),
        "attacks": ledger.summary(),
        "events_total": probe.events_total,
        "diagnostics_from": sorted(probe.reporting),
        "inputs_refused": _refused(probe.events_total),
        "ico_parameters": dict(ico_parameters or {}),
        "set_up_s": round(first_tick - started, 1),
    }
    if realtime:
        result["window_s"] = round(window[-1] - window[0], 1)
        result["nodes"] = {name: usage.summary(name) for name in running}
        result["answers"] = probe.answers()
        result["ticks"] = _bridge_ticks(tick_log, window)
    else:
        result["rtf"] = round(recorder.sim_time / wall, 2) if wall > 0 else None
        result["memory"] = {
            "every_attacks": MEMORY_EVERY_ATTACKS,
            "points": memory_points,
            "rss_mb_per_100_attacks": _growth_per_100_attacks(memory_points),
        }
    return result


def _memory_point(attacks: int, wall_s: float, running: dict[str, Any]) -> dict[str, Any]:
    rss = {name: resident_mb(process.pid) for name, process in running.items()}
    return {
        "attacks": attacks,
        "wall_s": round(wall_s, 1),
        "rss_mb": {k: round(v, 1) for k, v in rss.items() if v is not None},
    }


def _growth_per_100_attacks(points: list[dict[str, Any]]) -> dict[str, float | None]:
    """Least-squares slope of each node's resident memory against attacks, per 100 attacks."""
    names = sorted({name for point in points for name in point["rss_mb"]})
    growth = {}
    for name in names:
        pairs = [(p["attacks"], p["rss_mb"][name]) for p in points if name in p["rss_mb"]]
        slope = least_squares_slope([a for a, _ in pairs], [r for _, r in pairs])
        growth[name] = None if slope is None else round(slope * 100.0, 3)
    return growth


def _bridge_ticks(tick_log: Path, window: list[float]) -> dict[str, Any]:
    """Missed and late ticks of the bridge's own record, within the measured window."""
    if not tick_log.exists() or len(window) < 2:
        return {"ticks": 0}
    starts = [
        start * 1e-9
        for start, _ in bridge.read_tick_log(tick_log)
        if window[0] <= start * 1e-9 <= window[1]
    ]
    statistics = tick_statistics(starts)
    statistics["clock"] = "start of the bridge's tick callback (timed inside the bridge process)"
    return statistics


def _progress(kind: str, ledger: AttackLedger, elapsed_s: float, minutes: float, attacks: int):
    summary = ledger.summary()
    if kind == "realtime":
        total, done = minutes * 60.0 + WARMUP_S, elapsed_s
    else:
        total, done = float(attacks), float(summary["attacks"])
    fraction = min(1.0, done / total) if total > 0 else 1.0
    eta = elapsed_s * (1.0 - fraction) / fraction if fraction > 0 else math.inf
    bar = "#" * int(fraction * 30)
    learned = summary["attacks_to_learn"]
    return (
        f"[soak {kind}] [{bar:<30}] {100 * fraction:5.1f} %  attack {summary['attacks']}, "
        f"learned {'at ' + str(learned) if learned else 'not yet'}, "
        f"escaped after {summary['escaped_on_the_sound_after_learning']} of "
        f"{summary['attacks_after_learning']}; ETA {eta / 60.0:.1f} min"
    )


def print_summary(report: dict[str, Any], out: Callable[[str], None] = print) -> None:
    for name, run in report["runs"].items():
        attacks = run["attacks"]
        out(
            f"{name}: {attacks['attacks']} attacks in {run['wall_s']:.0f} s "
            f"({run['deployment']}); learned at {attacks['attacks_to_learn']}, every later "
            f"attack escaped: {attacks['every_later_attack_escaped']}; inputs refused: "
            f"{run['inputs_refused'] or 'none'}"
        )
        for node, figures in run.get("nodes", {}).items():
            out(
                f"  {node:18s} CPU {figures.get('cpu_percent')} %  RSS "
                f"{figures.get('rss_mb_start')} -> {figures.get('rss_mb_end')} MB "
                f"({figures.get('rss_mb_per_hour')} MB/h)"
            )
        if "ticks" in run:
            ticks, answers = run["ticks"], run["answers"]
            out(
                f"  ticks {ticks.get('ticks')}, missed {ticks.get('missed_ticks')}, late > 10 ms "
                f"{ticks.get('late_over_10ms')}; answer latency p50 "
                f"{answers['latency_ms']['p50']} ms, p99 {answers['latency_ms']['p99']} ms, "
                f"unanswered {answers['unanswered']}"
            )
        if "memory" in run:
            out(f"  RSS growth per 100 attacks (MB): {run['memory']['rss_mb_per_100_attacks']}")


def draw(report: dict[str, Any], path: Path) -> None:
    """The soak's figure: each node's resident memory and CPU over the realtime run, and its
    resident memory against attacks over the lockstep run."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    runs = report["runs"]
    fig, axes = plt.subplots(1, 3, figsize=(13.5, 3.8))
    realtime = runs.get("realtime", {})
    for node, figures in realtime.get("nodes", {}).items():
        series = np.asarray(figures.get("series") or [[0.0, 0.0, 0.0]], dtype=float)
        minutes = series[:, 0] / 60.0
        start = figures.get("rss_mb_start", series[0, 2])
        axes[0].plot(minutes, series[:, 2] - start, label=f"{node} (from {start:.0f} MB)")
        axes[1].plot(minutes, series[:, 1], label=node)
    axes[0].set(xlabel="realtime soak (min)", ylabel="resident memory growth (MB)")
    axes[1].set(xlabel="realtime soak (min)", ylabel=f"CPU (% of a core per {SAMPLE_EVERY_S:g} s)")
    axes[1].set_yscale("log")
    axes[1].set_yticks([1, 2, 5, 10, 20], labels=["1", "2", "5", "10", "20"])
    lockstep = runs.get("lockstep", {})
    points = lockstep.get("memory", {}).get("points", [])
    for node in sorted({name for point in points for name in point["rss_mb"]}):
        pairs = [(p["attacks"], p["rss_mb"][node]) for p in points if node in p["rss_mb"]]
        attacks, rss = zip(*pairs)
        axes[2].plot(attacks, np.asarray(rss) - rss[0], marker="o", markersize=3, label=node)
    escaped = lockstep.get("attacks", {})
    axes[2].set(
        xlabel="lockstep soak (attacks)",
        ylabel="resident memory growth (MB)",
        title=f"learned at attack {escaped.get('attacks_to_learn')}; every later one escaped: "
        f"{escaped.get('every_later_attack_escaped')}",
    )
    axes[2].title.set_fontsize(9)
    for axis in axes:
        axis.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--minutes", type=float, default=10.0, help="realtime soak (default 10)")
    parser.add_argument("--attacks", type=int, default=1000, help="lockstep soak (default 1000)")
    parser.add_argument(
        "--ceiling-attacks", type=int, default=200, help="attacks from rho1_max (default 200)"
    )
    parser.add_argument("--composed", action="store_true", help="the controller in one process")
    parser.add_argument("--skip-realtime", action="store_true")
    parser.add_argument("--skip-lockstep", action="store_true", help="skips the ceiling run too")
    parser.add_argument("--out", type=Path, default=Path("results/soak.json"))
    parser.add_argument("--launcher", default="", help="command that starts PKG EXE")
    parser.add_argument("--figure", type=Path, default=None, help="also draw the figure here")
    parser.add_argument("--draw", type=Path, default=None, help="only draw the figure of a report")
    options = parser.parse_args(argv)
    if options.draw is not None:
        draw(json.loads(options.draw.read_text()), options.figure or Path("figure_soak.png"))
        return 0
    launcher = options.launcher.split()
    runs: list[tuple[str, str, dict[str, Any]]] = []
    if not options.skip_realtime:
        runs.append(("realtime", "realtime", {"minutes": options.minutes}))
    if not options.skip_lockstep:
        runs.append(("lockstep", "lockstep", {"attacks": options.attacks}))
        if options.ceiling_attacks > 0:
            ceiling = {"rho1_initial": DEFAULT_RHO1_MAX}
            runs.append(
                (
                    "ceiling",
                    "lockstep",
                    {"attacks": options.ceiling_attacks, "ico_parameters": ceiling},
                )
            )
    report: dict[str, Any] = {"runs": {}}
    with tempfile.TemporaryDirectory(prefix="amos-soak-") as scratch:
        for name, kind, arguments in runs:
            print(f"[soak] {name}: {arguments}", flush=True)
            report["runs"][name] = soak(
                kind,
                launcher=launcher,
                log_dir=Path(scratch) / name,
                composed=options.composed,
                out=lambda line: print(line, flush=True),
                **arguments,
            )
    options.out.parent.mkdir(parents=True, exist_ok=True)
    options.out.write_text(json.dumps(report, indent=2) + "\n")
    print_summary(report)
    print(f"[soak] wrote {options.out}")
    if options.figure is not None:
        draw(report, options.figure)
        print(f"[soak] drew {options.figure}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
