"""Long-running lockstep: a command that does not answer the current tick, and a learner process
that stalls, change nothing the run computes (docs/interfaces.md, Timing; docs/soak.md).

The controller runs as processes (as deployed); the bridge and the recorder are spun by this
test, so that a disturbance happens at an exact tick: the bridge calls a hook just before it
publishes a tick's sensors, while the controller waits for them.
"""

from __future__ import annotations

import math
import signal
import time
import warnings
from collections.abc import Callable
from pathlib import Path

import pytest
from amos_common.names import TICK_RATE_HZ, NodeNames, Topics
from amos_common.robot import JOINT_NAMES
from amos_experiment.experiment import CONTROLLER_TOPICS
from amos_experiment.node_launch import PACKAGES
from amos_recorder.recorder_node import RecorderNode
from amos_sim_bridge.sim_bridge_node import SimBridgeNode, _stamp
from amos_testing import Graph, NodeProcess, query, stop_process
from sensor_msgs.msg import JointState

pytestmark = [pytest.mark.reliability, pytest.mark.graph, pytest.mark.slow]

CONTROLLER = (NodeNames.PREPROCESS, NodeNames.ICO, NodeNames.CPG)
#: One attack, short: the robot is caught once (rho1 0 -> 0.35).
SCENARIO = {
    "scenario.attacks": 1,
    "scenario.first_attack_at_s": 1.0,
    "scenario.max_attack_s": 20.0,
    "scenario.pause_s": 0.5,
}
#: Long enough that the bridge waits for a stalled controller instead of stepping on.
PATIENT_S = 60.0
#: Wall time the harness gives tick 0 for its answer before it starts the run again (an
#: answer takes milliseconds; only a lost tick waits this long).
START_ANSWER_S = 10.0
#: Starts tried: with two busy loops beside it, 4 of 7 starts here lost tick 0.
START_ATTEMPTS = 5
STALL_S = 3.0
TICK_S = 1.0 / TICK_RATE_HZ


class HookedBridge(SimBridgeNode):
    """sim_bridge_node that calls ``before_tick(tick)`` just before publishing each tick, and
    does not start while ``held``."""

    before_tick: Callable[[int], None] = staticmethod(lambda tick: None)
    held = True

    def _graph_ready(self) -> bool:
        return not self.held and super()._graph_ready()

    def _publish_tick(self) -> None:
        self.before_tick(self.sim.tick)
        super()._publish_tick()


class StartLostError(Exception):
    """Tick 0 went unanswered: the start race of docs/reliability.md, Known limits."""


def lockstep_run(
    log_dir: Path,
    before_tick: Callable[[int, dict], None] | None = None,
    between_spins: Callable[[dict], None] | None = None,
) -> tuple[list[dict[str, float]], dict]:
    """One lockstep run of SCENARIO; returns the recorder's rows and what the hooks kept in
    ``state`` (the controller's processes under ``processes``, a matched publisher of joint
    commands under ``commands``).

    A run whose tick 0 is never answered is started again from scratch (at most
    START_ATTEMPTS times): under load this harness, which makes the bridge in the test's
    process, loses tick 0 now and then (docs/reliability.md, Known limits), and what the tests
    here check begins only after the start. No tick of a run that was kept was ever lost."""
    for attempt in range(1, START_ATTEMPTS + 1):
        try:
            return _lockstep_run_once(log_dir / f"attempt{attempt}", before_tick, between_spins)
        except StartLostError as error:
            warnings.warn(f"attempt {attempt}: {error}; starting again", stacklevel=2)
    raise AssertionError(f"tick 0 went unanswered in all {START_ATTEMPTS} starts")


def _lockstep_run_once(
    log_dir: Path,
    before_tick: Callable[[int, dict], None] | None,
    between_spins: Callable[[dict], None] | None,
) -> tuple[list[dict[str, float]], dict]:
    log_dir.mkdir(parents=True)
    graph = Graph()
    processes: dict[str, NodeProcess] = {}
    state: dict = {"processes": processes}
    try:
        # The controller first, as the scripts and the launch file start it: the processes
        # meet each other while the bridge is built (PyBullet, seconds).
        for executable in CONTROLLER:
            processes[executable] = NodeProcess(
                PACKAGES[executable],
                executable,
                "-r",
                f"__ns:={graph.namespace}",
                "-p",
                "use_sim_time:=true",
                log_dir=log_dir,
            )
        recorder = graph.add(RecorderNode, use_sim_time=True)
        probe = graph.probe()
        state["commands"] = probe.publisher(Topics.JOINT_COMMANDS, JointState)
        bridge = graph.add(
            HookedBridge,
            mode="lockstep",
            lockstep_min_subscribers=2,
            lockstep_timeout_s=PATIENT_S,
            **SCENARIO,
        )
        if before_tick is not None:
            bridge.before_tick = lambda tick: before_tick(tick, state)
        probe.wait_for_subscribers(Topics.JOINT_COMMANDS, count=2)  # the bridge, the recorder
        graph.spin_until(lambda: recorder.hears(CONTROLLER_TOPICS), 60)
        answer_from_every_controller_node(graph, probe)
        bridge.held = False
        try:
            graph.spin_until(lambda: bridge.sim.tick > 0, START_ANSWER_S)
        except AssertionError:
            heard = {
                k: recorder.table._current[k] for k in ("t", "aw_raw", "cs", "us", "v", "m_tc")
            }
            raise StartLostError(
                f"no answer to tick 0 within {START_ANSWER_S} s; the recorder's open row: {heard}"
            ) from None

        def finished() -> bool:
            if between_spins is not None:
                between_spins(state)
            return recorder.finished

        graph.spin_until(finished, timeout_s=240)
        recorder.table.close_tick()
        totals = bridge.event_totals
        state["lockstep_timeouts"] = totals.get("lockstep_timeouts", 0)
        state["stray_commands"] = totals.get("stray_commands", 0)
        return recorder.table.rows, state
    finally:
        for process in processes.values():
            process.stop()
        graph.close()


def answer_from_every_controller_node(graph: Graph, probe) -> None:
    """Call each controller node's list_parameters from a client made after the bridge. The
    bridge's own check sees only its side of the matching: a controller reader that has not yet
    matched the bridge's writer drops tick 0, and the bridge waits in vain. A node announces its
    endpoints in order on reliable discovery streams, so a node that answers a client made after
    the bridge has taken in the bridge's endpoints too, both ways."""
    from rcl_interfaces.srv import ListParameters

    for executable in CONTROLLER:
        client = probe.create_client(
            ListParameters, f"{graph.namespace}/{executable}/list_parameters"
        )
        assert query(graph, client, ListParameters.Request()) is not None, executable


@pytest.fixture(scope="module")
def undisturbed(tmp_path_factory: pytest.TempPathFactory) -> list[dict[str, float]]:
    rows, state = lockstep_run(tmp_path_factory.mktemp("undisturbed"))
    assert (state["lockstep_timeouts"], state["stray_commands"]) == (0, 0)
    return rows


def paired_onset_tick(rows: list[dict[str, float]]) -> int:
    """The tick at which the US first rises with the CS on (where rho1 learns)."""
    for index in range(1, len(rows)):
        if rows[index]["us"] > rows[index - 1]["us"] and rows[index]["cs"] == 1.0:
            return index
    raise AssertionError("the run has no paired US onset")


def assert_same_run(rows: list[dict[str, float]], reference: list[dict[str, float]]) -> None:
    """Every value of every row equal (lockstep runs are bit-identical; NaN = not yet heard)."""

    def same(a: float, b: float) -> bool:
        return a == b or (math.isnan(a) and math.isnan(b))

    assert len(rows) == len(reference)
    for index, (row, expected) in enumerate(zip(rows, reference)):
        differing = {k: (row[k], expected[k]) for k in row if not same(row[k], expected[k])}
        assert not differing, f"tick {index}: {differing}"


def test_undisturbed_run_learns_once(undisturbed) -> None:
    """The reference: caught once, one paired onset, rho1 0.35 (mu) from that tick on."""
    onset = paired_onset_tick(undisturbed)
    assert undisturbed[onset - 1]["rho1"] == 0.0
    assert undisturbed[-1]["rho1"] == pytest.approx(0.35)


def test_a_burst_of_stray_commands_mid_run_changes_nothing(undisturbed, tmp_path) -> None:
    """Unstamped, stale, off-grid and far-future commands, all with a posture of their own,
    sent just before a tick while the bridge waits for its answer: the bridge applies none and
    takes none as the answer, and the recorder files none, so every row is the same."""
    burst_at = paired_onset_tick(undisturbed) - 20

    def burst(tick: int, state: dict) -> None:
        if tick != burst_at:
            return
        now = tick * TICK_S
        stamps = [None, now - 5 * TICK_S, now - TICK_S, now + 0.5 * TICK_S, now + 1e4]
        for stamp in stamps * 4:
            command = JointState(name=list(JOINT_NAMES), position=[0.3] * len(JOINT_NAMES))
            if stamp is not None:
                command.header.stamp = _stamp(stamp)
            state["commands"].publish(command)
        state["sent"] = len(stamps) * 4

    rows, state = lockstep_run(tmp_path, before_tick=burst)
    assert state["sent"] == 20
    assert_same_run(rows, undisturbed)
    # All of them reached the bridge, and it dropped them; no answer was lost meanwhile.
    assert state["stray_commands"] == 20 and state["lockstep_timeouts"] == 0


def test_a_learner_stalled_for_3_s_in_lockstep_learns_the_same(undisturbed, tmp_path) -> None:
    """SIGSTOP the ico_node process for 3 s of wall time (longer than input_timeout_s, 1 s)
    just before the tick of the paired US onset, then SIGCONT: the graph waits for it, and the
    staleness it judges in simulated time sees one tick, not a silence. It learns at that tick
    as without the pause (rho1 0.35), and every row is the same. Judged on the wall clock, the
    tick would count as the first after a silence and not be learned from."""
    onset = paired_onset_tick(undisturbed)
    pause: dict[str, float] = {}

    def stall(tick: int, state: dict) -> None:
        if tick != onset or pause:
            return
        process = state["processes"][NodeNames.ICO].process
        stop_process(process)
        pause["stopped_at"] = time.monotonic()

    def resume(state: dict) -> None:
        if pause and "resumed_at" not in pause:
            if time.monotonic() - pause["stopped_at"] >= STALL_S:
                state["processes"][NodeNames.ICO].process.send_signal(signal.SIGCONT)
                pause["resumed_at"] = time.monotonic()

    rows, state = lockstep_run(tmp_path, before_tick=stall, between_spins=resume)
    assert pause["resumed_at"] - pause["stopped_at"] >= STALL_S
    assert state["lockstep_timeouts"] == 0  # the bridge waited for the stalled learner
    assert rows[onset]["rho1"] == pytest.approx(0.35)
    assert_same_run(rows, undisturbed)
