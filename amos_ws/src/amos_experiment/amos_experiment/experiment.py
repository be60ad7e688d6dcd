"""The experiment as a function: run the graph through the predator scenario, record it and
write the report (timeseries.csv, metrics.json, figure.png, the bag).

    result = run(ExperimentConfig(attacks=3), Path("out"))

By default the four nodes run as separate processes, started as ``ros2 run`` would start them
(the package prefix from the ament index, then lib/PKG/EXE), and this process records. With
``composed`` the three controller nodes run in one process (amos_bringup's amos_controller)
beside the bridge's; with ``in_process`` every node is spun in this one process instead. The
command line is :mod:`amos_experiment.run_experiment`; the benchmarks, the soak and the sweeps
call :func:`run` directly.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import signal
import subprocess
import threading
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import rclpy
from amos_common.lifecycle import make_executor, tear_down
from amos_common.names import DEFAULT_NAMESPACE, SCENARIO_PHASES, NodeNames, Topics
from amos_cpg.cpg import DEFAULT_PROFILE
from amos_cpg.patterns import DEFAULT_PATTERN
from amos_description.state_publisher_node import StatePublisherNode
from amos_learning.ico import DEFAULT_MU
from amos_recorder.recorder_node import RecorderNode
from amos_recorder.recording import COLUMNS
from amos_sim_bridge.predator import ScenarioConfig
from amos_sim_bridge.world import DEFAULT_WORLD
from rclpy.context import Context
from rclpy.executors import Executor
from rclpy.parameter import Parameter

from amos_experiment import figure, metrics, node_launch
from amos_experiment.node_launch import COMPOSED_CONTROLLER, merged_parameters

#: The graph's nodes, in the order they start (the simulation, which owns the tick, last).
EXECUTABLES = (NodeNames.PREPROCESS, NodeNames.ICO, NodeNames.CPG, NodeNames.SIM_BRIDGE)
#: What the recorder must hear from the controller and the state publisher before the
#: simulation may start.
CONTROLLER_TOPICS = (Topics.CS, Topics.US, Topics.RHO1, Topics.V, Topics.JOINT_COMMANDS)
STATE_TOPICS = (Topics.ROBOT_DESCRIPTION, Topics.TF_STATIC, Topics.TF)
#: Progress is printed at each attack change and at least this often (simulated seconds).
PROGRESS_EVERY_S = 10.0


@dataclass(frozen=True)
class ExperimentConfig:
    profile: str = DEFAULT_PROFILE
    attacks: int = ScenarioConfig().attacks
    mu: float = DEFAULT_MU
    seed: int = 0
    realtime: bool = False
    namespace: str = DEFAULT_NAMESPACE
    #: The robot's surroundings (sim_bridge_node ``world``), its walking pattern and whether it
    #: avoids obstacles (cpg_node ``pattern``, ``reactive``).
    world: str = DEFAULT_WORLD
    pattern: str = DEFAULT_PATTERN
    reactive: bool = False
    #: The three controller nodes in one process (amos_controller) instead of three.
    composed: bool = False
    #: Extra sim_bridge_node parameters, e.g. {"scenario.max_attack_s": 20.0}.
    bridge_parameters: dict[str, Any] = field(default_factory=dict)
    #: Extra ico_node parameters, e.g. {"input_filter": "resonator", "rho1_initial": 0.7}.
    ico_parameters: dict[str, Any] = field(default_factory=dict)
    #: End the run at the first attack escaped on the sound alone (for sweeps that only need
    #: attacks_to_learn); ``attacks`` stays the most it runs.
    stop_when_learned: bool = False
    #: Draw figure.png (sweeps skip it: it costs about a second a run).
    draw_figure: bool = True
    #: Starts each node as ``launcher PKG EXE ARGS`` (e.g. scripts/ros2run.sh, or ros2 run);
    #: empty = exec lib/PKG/EXE under the package's ament prefix, as ros2 run does.
    launcher: tuple[str, ...] = ()
    #: Per-executable launchers overriding ``launcher``, e.g. the simulation on another host:
    #: {"sim_bridge_node": ("ip", "netns", "exec", "robot", "scripts/ros2run.sh")}.
    launchers: dict[str, tuple[str, ...]] = field(default_factory=dict)
    #: Wall-clock limit of the whole run, and of the discovery before it.
    timeout_s: float = 1800.0
    discovery_timeout_s: float = 60.0

    @property
    def approach_speed_m_s(self) -> float:
        """The predator's approach speed: walking faster than this is escaping."""
        default = ScenarioConfig().approach_speed_m_s
        return float(self.bridge_parameters.get("scenario.approach_speed_m_s", default))

    def conditions(self) -> dict[str, Any]:
        """What metrics.json records about the run besides profile, mu and seed."""
        scenario = ScenarioConfig()
        bridge = self.bridge_parameters
        return {
            "protocol": bridge.get("scenario.protocol", scenario.protocol),
            "attack_end": bridge.get("scenario.attack_end", scenario.attack_end),
            "input_filter": self.ico_parameters.get("input_filter", "none"),
            "approach_speed_m_s": self.approach_speed_m_s,
        }

    def node_parameters(self, out_dir: Path) -> dict[str, dict[str, Any]]:
        """Parameters of each node, by executable name (with ``composed``, also those of the
        composed controller). The controller runs on the simulation's clock (/clock), so every
        stamp of the graph is simulated time."""
        sim_time = {"use_sim_time": True}
        parameters = {
            NodeNames.PREPROCESS: {**sim_time},
            NodeNames.ICO: {
                **sim_time,
                "mu": self.mu,
                "weight_file": str(out_dir / "rho1.json"),
                **self.ico_parameters,
            },
            NodeNames.CPG: {
                **sim_time,
                "profile": self.profile,
                "pattern": self.pattern,
                "reactive": self.reactive,
            },
            NodeNames.SIM_BRIDGE: {
                "mode": "realtime" if self.realtime else "lockstep",
                # The controller and this process's recorder: no tick before both listen.
                "lockstep_min_subscribers": 2,
                "seed": self.seed,
                "world": self.world,
                "scenario.attacks": self.attacks,
                **self.bridge_parameters,
            },
        }
        if self.composed:
            parameters[COMPOSED_CONTROLLER] = merged_parameters(parameters, EXECUTABLES[:-1])
        return parameters


@dataclass
class RunResult:
    columns: dict[str, list[float]]
    metrics: dict[str, Any]
    out_dir: Path


class Supervisor:
    """What a test may do to a running experiment: kill a node process and start it again."""

    def __init__(
        self,
        recorder: RecorderNode,
        processes: dict[str, subprocess.Popen],
        config: ExperimentConfig,
        out_dir: Path,
    ) -> None:
        self.recorder = recorder
        self.processes = processes
        self.stopped: set[str] = set()
        self._config = config
        self._out_dir = out_dir

    @property
    def sim_time(self) -> float:
        return self.recorder.sim_time

    def kill(self, executable: str, signum: int = signal.SIGKILL) -> None:
        self.stopped.add(executable)
        os.killpg(self.processes[executable].pid, signum)
        self.processes[executable].wait()

    def restart(self, executable: str) -> None:
        parameters = self._config.node_parameters(self._out_dir)
        self.processes.update(
            _start_processes(self._config, parameters, self._out_dir, (executable,), append=True)
        )
        self.stopped.discard(executable)


def _progress_printer(config: ExperimentConfig, out: Callable[[str], None]) -> Callable:
    last = {"attack": -1.0, "t": -math.inf}

    def report(recorder: RecorderNode) -> None:
        rows = recorder.table.rows
        scenario = recorder.scenario
        if not rows or scenario is None:
            return
        row = rows[-1]
        attack = scenario.attack
        if attack == last["attack"] and row["t"] - last["t"] < PROGRESS_EVERY_S:
            return
        last.update(attack=attack, t=row["t"])
        out(
            f"[{config.profile}] attack {int(attack)} of {config.attacks} "
            f"({scenario.phase_name}), t = {row['t']:6.1f} s, rho1 = {row['rho1']:.2f}, "
            f"v = {row['v']:.2f}, speed = {row['forward_speed']:.3f} m/s, "
            f"predator {row['predator_distance']:.2f} m"
        )

    return report


def _learned_check(config: ExperimentConfig) -> Callable[[RecorderNode], bool]:
    """With ``stop_when_learned``: true once an attack that ended was escaped on the sound
    alone (checked when a pause begins, i.e. once per attack)."""
    last = {"phase": -1}
    pause = SCENARIO_PHASES.index("pause")

    def learned(recorder: RecorderNode) -> bool:
        if not config.stop_when_learned or recorder.scenario is None:
            return False
        phase = int(recorder.scenario.phase)
        began = phase == pause and last["phase"] != pause
        last["phase"] = phase
        if not began or not recorder.table.rows:
            return False
        columns = {name: recorder.table.column(name) for name in COLUMNS}
        attacks = metrics.attack_metrics(columns, config.approach_speed_m_s)
        return bool(attacks) and metrics.escaped_on_the_sound(attacks[-1])

    return learned


def _never_stopped() -> int | None:
    return None


def check_stop(stop_signal: Callable[[], int | None]) -> None:
    signum = stop_signal()
    if signum is not None:
        raise StopRequestedError(signal.Signals(signum).name)


def _spin_until_finished(
    executor: Executor,
    recorder: RecorderNode,
    config: ExperimentConfig,
    out: Callable[[str], None],
    alive: Callable[[], str | None] = lambda: None,
    stop_signal: Callable[[], int | None] = _never_stopped,
) -> None:
    report = _progress_printer(config, out)
    learned = _learned_check(config)
    deadline = time.monotonic() + config.timeout_s
    while not recorder.finished and not learned(recorder):
        check_stop(stop_signal)
        executor.spin_once(timeout_sec=0.1)
        report(recorder)
        problem = alive()
        if problem:
            raise RuntimeError(problem)
        if time.monotonic() > deadline:
            raise TimeoutError(f"the experiment did not finish within {config.timeout_s} s")


def _make_node(node_class: type, context: Context, namespace: str, values: dict[str, Any]):
    overrides = [Parameter(k, value=v) for k, v in values.items()]
    return node_class(context=context, namespace=namespace, parameter_overrides=overrides)


def run(
    config: ExperimentConfig,
    out_dir: Path,
    *,
    in_process: bool = False,
    out: Callable[[str], None] = print,
    supervise: Callable[[Supervisor], None] | None = None,
    stop_signal: Callable[[], int | None] = _never_stopped,
) -> RunResult:
    """Run one experiment and write timeseries.csv, metrics.json, figure.png and the bag.

    The robot starts untrained: a weight file left in ``out_dir`` by an earlier run is kept as
    rho1.previous.json, not reused. ``stop_signal`` is polled between spins: once it returns a
    signal number, every node is stopped, the recording closed with what it holds, and
    :class:`StopRequestedError` raised.
    """
    _set_aside_earlier_weight(out_dir, out)
    context = Context()
    rclpy.init(context=context)
    # $AMOS_EXECUTOR picks it, as in every node process (amos_common.lifecycle.make_executor).
    executor = make_executor(context=context)
    recorder = _make_node(
        RecorderNode, context, config.namespace, {"out_dir": str(out_dir), "use_sim_time": True}
    )
    # The robot's frames for the recording (and a viewer), as robot_state_publisher gives them.
    state_publisher = _make_node(
        StatePublisherNode, context, config.namespace, {"use_sim_time": True}
    )
    executor.add_node(recorder)
    executor.add_node(state_publisher)
    nodes: list[Any] = [state_publisher]
    processes: dict[str, subprocess.Popen] = {}
    supervisor = Supervisor(recorder, processes, config, out_dir)
    try:
        _start_graph(
            context, executor, recorder, config, out_dir, in_process, nodes, processes, stop_signal
        )
        started = time.monotonic()
        alive = _liveness(supervisor, supervise, out_dir)
        _spin_until_finished(executor, recorder, config, out, alive, stop_signal)
        wall = time.monotonic() - started
    finally:
        # A second Ctrl-C must not cut the stop short and leave nodes running.
        with _signals_held():
            node_launch.stop_nodes(processes.values())
            tear_down(executor, [recorder, *nodes], context)  # the recorder last
    return _write_report(recorder, config, out_dir, wall)


def _set_aside_earlier_weight(out_dir: Path, out: Callable[[str], None]) -> None:
    out_dir.mkdir(parents=True, exist_ok=True)
    weight_file = out_dir / "rho1.json"
    if weight_file.exists():
        weight_file.replace(out_dir / "rho1.previous.json")
        out(f"kept the earlier run's weight file as {out_dir / 'rho1.previous.json'}")


def _start_graph(
    context: Context,
    executor: Executor,
    recorder: RecorderNode,
    config: ExperimentConfig,
    out_dir: Path,
    in_process: bool,
    nodes: list[Any],
    processes: dict[str, subprocess.Popen],
    stop_signal: Callable[[], int | None],
) -> None:
    """The controller first; the simulation (which owns the tick) only once the recorder has
    discovered every controller publisher, so that no tick goes unrecorded. What starts is
    added to ``nodes`` (in-process) or ``processes`` as it starts, for the caller to stop."""
    parameters = config.node_parameters(out_dir)
    controller, bridge = EXECUTABLES[:-1], EXECUTABLES[-1:]
    if in_process:
        started = _start_in_process(context, config, parameters, controller)
        for node in started:
            executor.add_node(node)
        nodes += started
    elif config.composed:
        processes.update(_start_processes(config, parameters, out_dir, (COMPOSED_CONTROLLER,)))
    else:
        processes.update(_start_processes(config, parameters, out_dir, controller))
    _wait_for_publishers(
        executor,
        recorder,
        CONTROLLER_TOPICS + STATE_TOPICS,
        config.discovery_timeout_s,
        stop_signal,
    )
    if in_process:
        nodes += _start_in_process(context, config, parameters, bridge)
        executor.add_node(nodes[-1])
    else:
        processes.update(_start_processes(config, parameters, out_dir, bridge))


def _liveness(
    supervisor: Supervisor, supervise: Callable[[Supervisor], None] | None, out_dir: Path
) -> Callable[[], str | None]:
    """Called between spins: lets ``supervise`` act, then names a node process that exited
    without being stopped by it (None while every one runs)."""

    def alive() -> str | None:
        if supervise is not None:
            supervise(supervisor)
        for name, process in supervisor.processes.items():
            if process.poll() is not None and name not in supervisor.stopped:
                return f"{name} exited with {process.returncode}; see {out_dir}"
        return None

    return alive


def _write_report(
    recorder: RecorderNode, config: ExperimentConfig, out_dir: Path, wall: float
) -> RunResult:
    """metrics.json (and figure.png) of what the recorder holds."""
    if not recorder.table.rows:
        raise RuntimeError(f"no tick was recorded; see the node logs in {out_dir}")
    columns = {name: recorder.table.column(name) for name in recorder.table.rows[0]}
    result = metrics.summary(
        columns,
        profile=config.profile,
        mu=config.mu,
        seed=config.seed,
        wall_time_s=wall,
        escape_speed_m_s=config.approach_speed_m_s,
        conditions=config.conditions(),
    )
    result.update(world=config.world, pattern=config.pattern, reactive=config.reactive)
    if config.world != DEFAULT_WORLD:
        result.update(metrics.obstacle_summary(columns))
    (out_dir / "metrics.json").write_text(json.dumps(result, indent=2) + "\n")
    if config.draw_figure:
        figure.draw([(columns, result)], out_dir / "figure.png")
    return RunResult(columns, result, out_dir)


class StopRequestedError(Exception):
    """SIGINT or SIGTERM stopped the experiment."""


@contextlib.contextmanager
def _signals_held() -> Iterator[None]:
    """SIGINT and SIGTERM ignored for the duration (in the main thread only)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {s: signal.signal(s, signal.SIG_IGN) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)


def _wait_for_publishers(
    executor: Executor,
    recorder: RecorderNode,
    topics: tuple[str, ...],
    timeout_s: float,
    stop_signal: Callable[[], int | None] = _never_stopped,
) -> None:
    deadline = time.monotonic() + timeout_s
    while not recorder.hears(topics):
        check_stop(stop_signal)
        if time.monotonic() > deadline:
            missing = [t for t in topics if not recorder.hears((t,))]
            raise TimeoutError(f"no publisher of {missing} matched within {timeout_s} s")
        executor.spin_once(timeout_sec=0.05)


def _start_in_process(
    context: Context,
    config: ExperimentConfig,
    parameters: dict[str, dict[str, Any]],
    executables: tuple[str, ...],
) -> list[Any]:
    from amos_cpg.cpg_node import CpgNode
    from amos_learning.ico_node import IcoNode
    from amos_preprocess.preprocess_node import PreprocessNode
    from amos_sim_bridge.sim_bridge_node import SimBridgeNode

    classes = {
        NodeNames.PREPROCESS: PreprocessNode,
        NodeNames.ICO: IcoNode,
        NodeNames.CPG: CpgNode,
        NodeNames.SIM_BRIDGE: SimBridgeNode,
    }
    return [
        _make_node(classes[name], context, config.namespace, parameters[name])
        for name in executables
    ]


def _start_processes(
    config: ExperimentConfig,
    parameters: dict[str, dict[str, Any]],
    out_dir: Path,
    executables: tuple[str, ...],
    append: bool = False,
) -> dict[str, subprocess.Popen]:
    processes = {}
    for executable in executables:
        launcher = config.launchers.get(executable, config.launcher)
        command = node_launch.node_command(
            launcher, executable, config.namespace, parameters[executable]
        )
        processes[executable] = node_launch.start_node(
            command, out_dir / f"{executable}.log", append=append
        )
    return processes
