"""The learning experiment on the emulated robot: ``experiment.sh --robot emulated``.

The controller (preprocess_node, ico_node, cpg_node on the wall clock) drives the robot through
hardware_bridge_node, as on the real AMOS, and the bus is ``bus_emulator --physics sim``: the
PyBullet AMOS with the predator scenario behind a pty, stepped in real time at 14 Hz. The order
is the one a user follows: the controller first, then the bus, then the bridge (limp), then the
arming (``~/torque_on``). The scenario log the emulator writes (one JSON line per physics step)
says how each attack ended; rho1 comes from ``learning/rho1`` and the US onsets from
``preprocess/us``, as the controller saw them. Everything is stopped with SIGINT, the bus last,
so that the bridge can still turn torque off when it exits.

metrics.json: per attack ``ended_by`` (the scenario's word: outrun, caught, gave_up, timeout),
``us_onsets`` (US onsets: the predator came within IR7 range), ``caught`` (at least one US
onset), ``escaped_on_the_sound`` (outrun with no US onset: the escape began on the CS) and
``rho1_after`` (rho1 when the attack's retreat ended); ``escaped_from_attack``: the first attack
from which every later one was escaped on the sound (None if the last was not); the exit codes
and the wall time. Under the default attack end (``pursuit``) an attack ends ``outrun`` also when
the robot was caught: the reflex escape the US sets off outruns the speaker in the end.
"""

from __future__ import annotations

import json
import subprocess
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TextIO

import rclpy
from amos_common.lifecycle import make_executor, tear_down
from amos_common.names import DEFAULT_NAMESPACE, NodeNames, Topics
from amos_common.qos import LATCHED_QOS, TICK_QOS
from amos_cpg.cpg import DEFAULT_PROFILE
from amos_learning.ico import DEFAULT_MU
from amos_sim_bridge.predator import ScenarioConfig
from rclpy.context import Context
from rclpy.executors import Executor
from rclpy.node import Node
from std_msgs.msg import Float32
from std_srvs.srv import Trigger

from amos_experiment import node_launch

BRIDGE = NodeNames.HARDWARE_BRIDGE
EMULATOR = "bus_emulator"
CONTROLLER = (NodeNames.PREPROCESS, NodeNames.ICO, NodeNames.CPG)
#: Wall-clock allowance per attack (a caught attack takes about 18 s of simulated time).
SECONDS_PER_ATTACK = 30.0
#: Wall-clock allowance of each start-up step (the controller, the link, the service).
STARTUP_TIMEOUT_S = 60.0
#: Phases during which an attack is on (the scenario's lead, approach and retreat).
ATTACK_PHASES = ("lead", "approach", "retreat")
#: What the bridge logs when it turned torque off on its way out.
TORQUE_OFF_LINE = "torque off on every servo"
#: What the bridge logs when it stops following the controller (a servo silent or in error).
HOLDING_LINE = "holding the standing posture"
#: Bridge log lines kept in metrics.json (the first of its errors).
ERRORS_KEPT = 5


class StoppedError(Exception):
    """A stop signal (Ctrl-C, SIGTERM) arrived during the run."""


def emulator_command(launcher: Sequence[str], out_dir: Path, seed: int) -> list[str]:
    """The bus with the simulated AMOS behind it, its link and scenario log in ``out_dir``."""
    return [
        *node_launch.program(launcher, EMULATOR),
        "--link",
        str(out_dir / "bus"),
        "--physics",
        "sim",
        "--seed",
        str(seed),
        "--scenario-log",
        str(out_dir / "scenario.jsonl"),
    ]


def bridge_command(
    launcher: Sequence[str], namespace: str, port: Path, bus_watchdog_s: float | None = None
) -> list[str]:
    """hardware_bridge_node on ``port``, limp until ``~/torque_on`` (its Bus Watchdog period
    the package default unless ``bus_watchdog_s`` is given)."""
    parameters: dict[str, Any] = {"port": str(port)}
    if bus_watchdog_s is not None:
        parameters["bus_watchdog_s"] = bus_watchdog_s
    return node_launch.node_command(launcher, BRIDGE, namespace, parameters)


def controller_parameters(
    out_dir: Path, mu: float, profile: str, weight_file: str
) -> dict[str, dict[str, Any]]:
    """The simulation experiment's controller parameters, on the wall clock (no /clock)."""
    from amos_experiment.experiment import ExperimentConfig

    parameters = ExperimentConfig(mu=mu, profile=profile).node_parameters(out_dir)
    parameters = {name: {**parameters[name], "use_sim_time": False} for name in CONTROLLER}
    parameters[NodeNames.ICO]["weight_file"] = weight_file
    return parameters


@dataclass
class Attack:
    index: int
    ended_by: str = "none"
    us_onsets: int = 0
    rho1_after: float | None = None
    end_sim_time_s: float | None = None

    def as_dict(self) -> dict[str, Any]:
        return {
            "index": self.index,
            "ended_by": self.ended_by,
            "rho1_after": self.rho1_after,
            "us_onsets": self.us_onsets,
            "caught": self.us_onsets > 0,
            "escaped_on_the_sound": self.ended_by == "outrun" and self.us_onsets == 0,
            "end_sim_time_s": self.end_sim_time_s,
        }


@dataclass
class ScenarioFollower:
    """Reads the scenario log as it grows and keeps what each attack came to."""

    log: TextIO
    attacks: dict[int, Attack] = field(default_factory=dict)
    status: dict[str, Any] = field(default_factory=dict)
    _pending: str = ""

    def read(self, rho1: float | None) -> None:
        """Take in the lines written since the last read (``rho1``: its latest value)."""
        self._pending += self.log.read()
        *lines, self._pending = self._pending.split("\n")
        for line in lines:
            if line.strip():
                self._take(json.loads(line), rho1)

    def _take(self, record: dict[str, Any], rho1: float | None) -> None:
        self.status = record
        index = int(record["attack"])
        if index < 1:
            return
        attack = self.attacks.setdefault(index, Attack(index))
        if record["ended_by"] != "none":
            attack.ended_by = record["ended_by"]
        over = record["phase"] not in ATTACK_PHASES
        if over and attack.end_sim_time_s is None:
            attack.rho1_after = rho1
            attack.end_sim_time_s = float(record["sim_time"])

    @property
    def in_attack(self) -> int:
        """The attack on now (0 outside attacks)."""
        on = self.status.get("phase") in ATTACK_PHASES
        return int(self.status["attack"]) if on else 0

    def done(self, attacks: int) -> bool:
        ended = self.attacks.get(attacks)
        return bool(self.status.get("finished")) or (
            ended is not None and ended.end_sim_time_s is not None
        )


class ExperimentObserver(Node):
    """This process's view of the graph: rho1 (latched), the US onsets, and the arming."""

    def __init__(self, context: Context, namespace: str) -> None:
        super().__init__("emulated_experiment", namespace=namespace, context=context)
        self.rho1: float | None = None
        self.us_onsets: list[float] = []
        self._us = 0.0
        self.create_subscription(Float32, Topics.RHO1, self._on_rho1, LATCHED_QOS)
        self.create_subscription(Float32, Topics.US, self._on_us, TICK_QOS)
        self.torque_on = self.create_client(Trigger, f"{BRIDGE}/torque_on")

    def _on_rho1(self, message: Float32) -> None:
        self.rho1 = float(message.data)

    def _on_us(self, message: Float32) -> None:
        if message.data >= 0.5 > self._us:
            self.us_onsets.append(time.time())
        self._us = float(message.data)

    def controller_ready(self) -> bool:
        """rho1 heard, and the joint commands and CS published."""
        topics = (Topics.JOINT_COMMANDS, Topics.CS)
        return self.rho1 is not None and all(self.count_publishers(t) for t in topics)


@dataclass
class Run:
    """The processes of one run and what is needed to watch them."""

    out_dir: Path
    executor: Executor
    observer: ExperimentObserver
    stop_signal: Callable[[], int | None]
    processes: dict[str, subprocess.Popen] = field(default_factory=dict)

    def start(self, name: str, command: list[str]) -> None:
        self.processes[name] = node_launch.start_node(command, self.out_dir / f"{name}.log")

    def check(self) -> None:
        """Raise if a stop was asked for or a process has exited."""
        if self.stop_signal() is not None:
            raise StoppedError(f"signal {self.stop_signal()}")
        for name, process in self.processes.items():
            if process.poll() is not None:
                raise RuntimeError(f"{name} exited with {process.returncode}; see {self.out_dir}")

    def wait_until(self, ready: Callable[[], bool], what: str, timeout_s: float) -> None:
        deadline = time.monotonic() + timeout_s
        while not ready():
            self.check()
            if time.monotonic() > deadline:
                raise TimeoutError(f"{what} not within {timeout_s} s; see {self.out_dir}")
            self.executor.spin_once(timeout_sec=0.05)

    def stop(self) -> dict[str, int | None]:
        """SIGINT to the controller and the bridge, then to the bus; the exit codes."""
        bus = [p for name, p in self.processes.items() if name == EMULATOR]
        node_launch.stop_nodes(p for name, p in self.processes.items() if name != EMULATOR)
        node_launch.stop_nodes(bus)
        return {name: process.returncode for name, process in self.processes.items()}


def _arm(run: Run) -> str:
    """Call the bridge's ``~/torque_on`` as a user would; its message (RuntimeError if
    refused)."""
    run.wait_until(run.observer.torque_on.service_is_ready, "~/torque_on", STARTUP_TIMEOUT_S)
    future = run.observer.torque_on.call_async(Trigger.Request())
    run.wait_until(future.done, "the answer of ~/torque_on", STARTUP_TIMEOUT_S)
    response = future.result()
    if not response.success:
        raise RuntimeError(f"~/torque_on refused: {response.message}")
    return response.message


def _follow(run: Run, follower: ScenarioFollower, attacks: int, timeout_s: float) -> None:
    """Read the scenario log and count US onsets per attack until the last attack is over."""
    counted = 0
    deadline = time.monotonic() + timeout_s
    while not follower.done(attacks):
        run.check()
        if time.monotonic() > deadline:
            raise TimeoutError(f"the scenario did not finish within {timeout_s:.0f} s")
        run.executor.spin_once(timeout_sec=0.1)
        follower.read(run.observer.rho1)
        onsets = run.observer.us_onsets
        current = follower.in_attack
        if current:
            follower.attacks[current].us_onsets += len(onsets) - counted
        counted = len(onsets)


def escaped_from(attacks: list[dict[str, Any]]) -> int | None:
    """The first attack from which every later one was escaped on the sound (None if the last
    was not)."""
    first = None
    for attack in attacks:
        if not attack["escaped_on_the_sound"]:
            first = None
        elif first is None:
            first = attack["index"]
    return first


def run_emulated(
    out_dir: Path,
    *,
    seed: int = 0,
    mu: float = DEFAULT_MU,
    attacks: int = ScenarioConfig().attacks,
    profile: str = DEFAULT_PROFILE,
    namespace: str = DEFAULT_NAMESPACE,
    launcher: Sequence[str] = (),
    weight_file: str = "",
    bus_watchdog_s: float | None = None,
    stop_signal: Callable[[], int | None] = lambda: None,
    out: Callable[[str], None] = print,
) -> dict[str, Any]:
    """Run the experiment on the emulated robot in real time; write and return metrics.json.

    bus_emulator plays the default scenario, so ``attacks`` can only be fewer than its
    attacks (the run then stops after attack ``attacks``). A stop signal ends the run early:
    everything is stopped and the metrics say ``stopped``. ``bus_watchdog_s`` sets the
    bridge's Bus Watchdog period (default: the bridge's own).
    """
    most = ScenarioConfig().attacks
    if not 1 <= attacks <= most:
        raise ValueError(f"bus_emulator plays {most} attacks: attacks must be 1..{most}")
    out_dir.mkdir(parents=True, exist_ok=True)
    context = Context()
    rclpy.init(context=context)
    executor = make_executor(context=context)
    observer = ExperimentObserver(context, namespace)
    executor.add_node(observer)
    run = Run(out_dir, executor, observer, stop_signal)
    follower: ScenarioFollower | None = None
    started = time.monotonic()
    stopped = None
    try:
        follower = _start_and_arm(
            run, out_dir, seed, mu, profile, namespace, launcher, weight_file, bus_watchdog_s
        )
        out(f"armed at simulated t = {follower.status.get('sim_time', 0.0):.1f} s; following")
        _follow(run, follower, attacks, STARTUP_TIMEOUT_S + attacks * SECONDS_PER_ATTACK)
    except StoppedError as error:
        stopped = str(error)
    finally:
        exit_codes = run.stop()
        tear_down(executor, [observer], context)
        if follower is not None:
            follower.log.close()
    wall = time.monotonic() - started
    return _write_metrics(out_dir, follower, exit_codes, attacks, seed, mu, profile, wall, stopped)


def _start_and_arm(
    run: Run,
    out_dir: Path,
    seed: int,
    mu: float,
    profile: str,
    namespace: str,
    launcher: Sequence[str],
    weight_file: str,
    bus_watchdog_s: float | None,
) -> ScenarioFollower:
    """The controller, then the bus (waited for its link), then the bridge, then arming."""
    parameters = controller_parameters(out_dir, mu, profile, weight_file)
    for name in CONTROLLER:
        run.start(name, node_launch.node_command(launcher, name, namespace, parameters[name]))
    run.wait_until(run.observer.controller_ready, "the controller", STARTUP_TIMEOUT_S)
    link, log_path = out_dir / "bus", out_dir / "scenario.jsonl"
    for stale in (link, log_path):
        stale.unlink(missing_ok=True)
    run.start(EMULATOR, emulator_command(launcher, out_dir, seed))
    run.wait_until(lambda: link.exists() and log_path.exists(), "the bus link", STARTUP_TIMEOUT_S)
    run.start(BRIDGE, bridge_command(launcher, namespace, link, bus_watchdog_s))
    message = _arm(run)
    follower = ScenarioFollower(open(log_path, encoding="utf-8"))
    follower.read(run.observer.rho1)
    if message:
        (out_dir / "arming.txt").write_text(message + "\n")
    return follower


def _write_metrics(
    out_dir: Path,
    follower: ScenarioFollower | None,
    exit_codes: dict[str, int | None],
    attacks: int,
    seed: int,
    mu: float,
    profile: str,
    wall_s: float,
    stopped: str | None,
) -> dict[str, Any]:
    found = follower.attacks if follower is not None else {}
    per_attack = [found[k].as_dict() for k in sorted(found) if k <= attacks]
    status = follower.status if follower is not None else {}
    result = {
        "robot": "emulated",
        "attacks": per_attack,
        "escaped_from_attack": escaped_from(per_attack),
        "seed": seed,
        "mu": mu,
        "profile": profile,
        "wall_time_s": round(wall_s, 1),
        "sim_time_s": status.get("sim_time"),
        "finished": bool(status.get("finished")),
        "exit_codes": exit_codes,
        "stopped": stopped,
    }
    errors = bridge_errors(out_dir)
    result["bridge_held"] = any(HOLDING_LINE in line for line in errors)
    result["bridge_errors"] = len(errors)
    result["bridge_first_errors"] = errors[:ERRORS_KEPT]
    (out_dir / "metrics.json").write_text(json.dumps(result, indent=2) + "\n")
    return result


def bridge_errors(out_dir: Path) -> list[str]:
    """The ERROR lines of the bridge's log (a servo that did not answer, a tripped watchdog, the
    robot holding its standing posture, torque off that did not reach a servo)."""
    path = out_dir / f"{BRIDGE}.log"
    lines = path.read_text(errors="replace").splitlines() if path.exists() else []
    return [line for line in lines if line.startswith("[ERROR]")]


def print_summary(result: dict[str, Any], out_dir: Path) -> None:
    """The run in a few lines, in the words of the simulation's summary."""
    print(f"results in {out_dir}")
    for attack in result["attacks"]:
        rho1 = attack["rho1_after"]
        print(
            f"  attack {attack['index']}: {'caught' if attack['caught'] else 'escaped'} "
            f"(ended_by {attack['ended_by']}), US onsets {attack['us_onsets']}, "
            f"rho1 after {'?' if rho1 is None else f'{rho1:.2f}'}, "
            f"CS escape {attack['escaped_on_the_sound']}"
        )
    keys = ("escaped_from_attack", "wall_time_s", "sim_time_s", "exit_codes", "bridge_held")
    for key in (*keys, "bridge_errors", "stopped"):
        print(f"  {key}: {result.get(key)}")
