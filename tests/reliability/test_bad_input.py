"""Bad input on every subscribed topic of every node: garbage values, malformed joint commands,
a tenfold rate, bursts and silence. No node crashes (each still answers good input afterwards),
each refusal is a clear warning logged at most once per throttle period, and the outputs stay
finite and inside their documented ranges.

The nodes are spun in this process; their log lines (rcutils writes them to stderr) are read
with pytest's ``capfd``.
"""

from __future__ import annotations

import math
import time
from collections.abc import Iterator
from contextlib import contextmanager

import numpy as np
import pytest
from amos_common.names import TICK_RATE_HZ, WARN_THROTTLE_S, Topics
from amos_common.robot import JOINT_LIMITS, JOINT_NAMES
from amos_cpg.cpg_node import CpgNode
from amos_learning.ico_node import IcoNode
from amos_preprocess.preprocess_node import PreprocessNode
from amos_testing import Commander, connect, ico_outputs, send_tick, start_bridge
from diagnostic_msgs.msg import DiagnosticArray
from sensor_msgs.msg import JointState
from std_msgs.msg import Float32

pytestmark = [pytest.mark.reliability, pytest.mark.graph]

#: Bad messages sent in a row: far more than the warnings a throttled node may log for them.
BAD_COUNT = 50
BURST = 100
LOWER = np.array([JOINT_LIMITS[name][0] for name in JOINT_NAMES])
UPPER = np.array([JOINT_LIMITS[name][1] for name in JOINT_NAMES])


def bad_values(count: int, high: float) -> list[float]:
    """NaN, ±inf and values far outside [., high], cycled to ``count`` values."""
    kinds = [math.nan, math.inf, -math.inf, 1e3 * high + 1e3, -1e6, 3e38]
    return [kinds[i % len(kinds)] for i in range(count)]


def warnings_of(log: str, node: str, text: str) -> list[str]:
    """The warning lines of ``node`` (or of its per-input child loggers) that contain ``text``."""
    lines = log.splitlines()
    return [line for line in lines if line.startswith("[WARN]") and node in line and text in line]


@contextmanager
def timed() -> Iterator[list[float]]:
    """The seconds the ``with`` block took (appended to the yielded list when it ends), on the
    clock rclpy's log throttle reads: the system clock (rclpy.clock.Clock() in
    rclpy.impl.rcutils_logger)."""
    span: list[float] = []
    start = time.time()
    try:
        yield span
    finally:
        span.append(time.time() - start)


def most_throttled_warnings(seconds: float, throttle_s: float = WARN_THROTTLE_S) -> int:
    """The most lines a warning throttled to one per ``throttle_s`` can log within ``seconds``:
    the first at once, each later one at least ``throttle_s`` after the one before."""
    return 1 + math.floor(seconds / throttle_s)


def assert_throttled_warning(log: str, node: str, text: str, seconds: float) -> None:
    """``text`` warned at least once, and no more often than the throttle allows in the
    ``seconds`` the bad input took (so the check holds on a machine of any speed)."""
    lines = warnings_of(log, node, text)
    most = most_throttled_warnings(seconds)
    assert 1 <= len(lines) <= most, (
        f"{len(lines)} warnings '{text}' of {node} for {BAD_COUNT} bad messages in {seconds:.1f} s"
        f" (at most {most}):\n{log}"
    )


def spin_through_diagnostics_reports(graph, reports: list, node: str, count: int = 2) -> None:
    """Spin until ``node`` has published ``count`` more /diagnostics reports (one a second by a
    timer of its own): the node's timers ran a full period, in which a node that made up ticks
    on a timer would have published one. ``reports`` records /diagnostics."""
    full_name = f"{graph.namespace}/{node}"

    def of_node() -> int:
        return sum(1 for r in reports if any(s.name == full_name for s in r.status))

    target = of_node() + count
    graph.spin_until(lambda: of_node() >= target, timeout_s=10 * count)


def spin_until_quiet(graph, messages: list, quiet_s: float = 0.3, timeout_s: float = 10) -> None:
    """Spin until ``messages`` has not grown for ``quiet_s`` (a burst has been answered)."""
    state = {"count": -1, "since": time.monotonic()}

    def quiet() -> bool:
        now = time.monotonic()
        if len(messages) != state["count"]:
            state["count"], state["since"] = len(messages), now
        return now - state["since"] > quiet_s

    graph.spin_until(quiet, timeout_s)


def at_tenfold_rate(graph, ticks: int, publish) -> None:
    """Call ``publish(i)`` ``ticks`` times at ten times the tick rate, spinning in between."""
    period = 1.0 / (10 * TICK_RATE_HZ)
    start = time.monotonic()
    for i in range(ticks):
        publish(i)
        due = start + (i + 1) * period
        graph.spin_until(lambda due=due: time.monotonic() >= due, timeout_s=5)


# --- preprocess_node --------------------------------------------------------------------------
def test_preprocess_refuses_bad_readings_of_each_sensor_with_its_own_throttled_warning(
    graph, capfd
) -> None:
    graph.add(PreprocessNode)
    probe = graph.probe()
    out = connect(graph, probe, [Topics.AW, Topics.IR7], {Topics.CS: Float32, Topics.US: Float32})
    for _ in range(10):
        send_tick(graph, probe, {Topics.AW: 0.9, Topics.IR7: 0.0}, out[Topics.US])
    assert out[Topics.CS][-1].data == 1.0
    with timed() as aw_s:
        for raw in bad_values(BAD_COUNT, 1.0):
            send_tick(graph, probe, {Topics.AW: raw, Topics.IR7: 0.0}, out[Topics.US])
    # Right after AW, IR7 goes bad too: its warning must not be hidden by AW's.
    with timed() as ir7_s:
        for raw in bad_values(BAD_COUNT, 1.0):
            send_tick(graph, probe, {Topics.AW: 0.9, Topics.IR7: raw}, out[Topics.US])
    cs = [m.data for m in out[Topics.CS]]
    us = [m.data for m in out[Topics.US]]
    assert len(cs) == len(us) == 10 + 2 * BAD_COUNT  # once per tick, none lost
    assert set(cs) <= {0.0, 1.0} and set(us) <= {0.0, 1.0}
    assert cs[10:] == [1.0] * 2 * BAD_COUNT  # the last good AW (0.9) held, CS stays on
    assert us == [0.0] * len(us)  # garbage on IR7 never fakes an object behind the robot
    log = capfd.readouterr().err
    assert_throttled_warning(log, "preprocess_node", "aw reading refused", aw_s[0])
    assert_throttled_warning(log, "preprocess_node", "ir7 reading refused", ir7_s[0])
    # Still answers good input: an object close behind switches the US on.
    for _ in range(10):
        send_tick(graph, probe, {Topics.AW: 0.0, Topics.IR7: 0.9}, out[Topics.US])
    assert out[Topics.US][-1].data == 1.0


def test_preprocess_survives_bursts_a_tenfold_rate_and_silence(graph) -> None:
    graph.add(PreprocessNode)
    probe = graph.probe()
    out = connect(graph, probe, [Topics.AW, Topics.IR7], {Topics.CS: Float32, Topics.US: Float32})
    reports = probe.record(Topics.DIAGNOSTICS, DiagnosticArray)
    aw, ir7 = probe.publisher(Topics.AW, Float32), probe.publisher(Topics.IR7, Float32)
    # A burst on one topic: the joiner keeps the newest and computes one tick.
    for _ in range(BURST):
        aw.publish(Float32(data=0.9))
    ir7.publish(Float32(data=0.0))
    graph.spin_until(lambda: len(out[Topics.US]) == 1)
    # A burst on both topics.
    for _ in range(BURST):
        aw.publish(Float32(data=0.9))
        ir7.publish(Float32(data=0.9))
    spin_until_quiet(graph, out[Topics.US])
    assert 1 < len(out[Topics.US]) <= 1 + BURST
    # Ten times the tick rate: every tick is answered.
    before = len(out[Topics.US])

    def publish(_: int) -> None:
        aw.publish(Float32(data=0.0))
        ir7.publish(Float32(data=0.0))

    at_tenfold_rate(graph, 70, publish)
    graph.spin_until(lambda: len(out[Topics.US]) >= before + 70)
    # Silence publishes nothing (no made-up ticks) ...
    count = len(out[Topics.US])
    spin_through_diagnostics_reports(graph, reports, "preprocess_node")
    assert len(out[Topics.US]) == count
    for topic in (Topics.CS, Topics.US):
        assert {m.data for m in out[topic]} <= {0.0, 1.0}
    # ... and the next tick is answered as usual, once per tick.
    for _ in range(10):
        send_tick(graph, probe, {Topics.AW: 0.9, Topics.IR7: 0.0}, out[Topics.US])
    assert len(out[Topics.US]) == count + 10
    assert out[Topics.CS][-1].data == 1.0 and out[Topics.US][-1].data == 0.0


# --- ico_node ---------------------------------------------------------------------------------
def ico_settle(graph, out) -> list[float]:
    """Wait until the published rho1 values (latched: a slow reader may skip some) are all in;
    return them."""
    spin_until_quiet(graph, out[Topics.RHO1], quiet_s=0.2)
    return [m.data for m in out[Topics.RHO1]]


def test_ico_refuses_bad_cs_and_us_with_throttled_warnings_and_rho1_unchanged(graph, capfd) -> None:
    graph.add(IcoNode)
    probe = graph.probe()
    out = ico_outputs(graph, probe)
    for _ in range(3):
        send_tick(graph, probe, {Topics.CS: 1.0, Topics.US: 0.0}, out[Topics.V])
    # Garbage US while the CS is on: an onset must not be made up from it.
    with timed() as us_s:
        for value in bad_values(BAD_COUNT, 1.0):
            send_tick(graph, probe, {Topics.CS: 1.0, Topics.US: value}, out[Topics.V])
    # Garbage CS with the US off, then together with a real US onset: a tick whose CS was
    # refused is not learned from (the weight is never unlearned, so a guess must not teach it).
    with timed() as cs_s:
        for value in bad_values(BAD_COUNT, 1.0):
            send_tick(graph, probe, {Topics.CS: value, Topics.US: 0.0}, out[Topics.V])
        send_tick(graph, probe, {Topics.CS: math.nan, Topics.US: 1.0}, out[Topics.V])
    send_tick(graph, probe, {Topics.CS: 1.0, Topics.US: 1.0}, out[Topics.V])
    assert set(ico_settle(graph, out)) == {0.0}
    v = [m.data for m in out[Topics.V]]
    assert len(v) == 3 + 2 * BAD_COUNT + 2
    assert all(math.isfinite(x) and 0.0 <= x <= 1.0 for x in v)
    log = capfd.readouterr().err
    assert_throttled_warning(log, "ico_node", "us refused", us_s[0])
    assert_throttled_warning(log, "ico_node", "cs refused", cs_s[0])
    # Good input afterwards: a paired onset is learned as usual.
    send_tick(graph, probe, {Topics.CS: 1.0, Topics.US: 0.0}, out[Topics.V])
    send_tick(graph, probe, {Topics.CS: 1.0, Topics.US: 1.0}, out[Topics.V])
    assert ico_settle(graph, out)[-1] == pytest.approx(0.35)


def test_ico_learns_an_onset_once_however_often_it_is_repeated(graph) -> None:
    graph.add(IcoNode)
    probe = graph.probe()
    out = ico_outputs(graph, probe)
    cs, us = probe.publisher(Topics.CS, Float32), probe.publisher(Topics.US, Float32)
    send_tick(graph, probe, {Topics.CS: 1.0, Topics.US: 0.0}, out[Topics.V])
    # One paired onset delivered as a burst of identical ticks ...
    for _ in range(BURST):
        cs.publish(Float32(data=1.0))
        us.publish(Float32(data=1.0))
    spin_until_quiet(graph, out[Topics.V])
    # ... and then at ten times the tick rate.
    at_tenfold_rate(
        graph, 70, lambda _: (cs.publish(Float32(data=1.0)), us.publish(Float32(data=1.0)))
    )
    spin_until_quiet(graph, out[Topics.V])
    assert 1 + 1 < len(out[Topics.V]) <= 1 + BURST + 70
    rho1 = ico_settle(graph, out)
    assert {round(x, 6) for x in rho1} == {0.0, 0.35} and rho1[-1] == pytest.approx(0.35)
    assert all(math.isfinite(m.data) and 0.0 <= m.data <= 1.35 + 1e-6 for m in out[Topics.V])
    # Still answers: US off, CS alone now drives v = rho1.
    for _ in range(3):
        send_tick(graph, probe, {Topics.CS: 1.0, Topics.US: 0.0}, out[Topics.V])
    assert out[Topics.V][-1].data == pytest.approx(0.35)


# --- cpg_node ---------------------------------------------------------------------------------
def cpg_connect(graph, probe) -> list[JointState]:
    commands = probe.record(Topics.JOINT_COMMANDS, JointState)
    probe.publisher(Topics.V, Float32)
    probe.wait_for_subscribers(Topics.V)
    probe.wait_for_publishers(Topics.JOINT_COMMANDS)
    return commands


def assert_commands_safe(commands: list[JointState]) -> None:
    assert all(list(c.name) == list(JOINT_NAMES) for c in commands)
    positions = np.array([c.position for c in commands])
    assert positions.shape == (len(commands), len(JOINT_NAMES))
    assert np.all(np.isfinite(positions))
    assert np.all((positions >= LOWER) & (positions <= UPPER))


def test_cpg_refuses_bad_v_with_a_throttled_warning_and_keeps_commands_in_limits(
    graph, capfd
) -> None:
    graph.add(CpgNode)
    probe = graph.probe()
    commands = cpg_connect(graph, probe)
    for _ in range(20):
        send_tick(graph, probe, {Topics.V: 1.0}, commands)
    with timed() as bad_s:
        for value in bad_values(BAD_COUNT, 10.0):
            send_tick(graph, probe, {Topics.V: value}, commands)
    assert len(commands) == 20 + BAD_COUNT  # every tick answered, holding the last good v
    assert_commands_safe(commands)
    assert_throttled_warning(capfd.readouterr().err, "cpg_node", "v refused", bad_s[0])
    # Still answers good input, and keeps oscillating.
    for _ in range(20):
        send_tick(graph, probe, {Topics.V: 0.0}, commands)
    assert_commands_safe(commands)
    tc = [c.position[JOINT_NAMES.index("TR1")] for c in commands[-20:]]
    assert max(tc) - min(tc) > 0.1


def test_cpg_survives_bursts_a_tenfold_rate_and_silence(graph) -> None:
    graph.add(CpgNode)
    probe = graph.probe()
    commands = cpg_connect(graph, probe)
    reports = probe.record(Topics.DIAGNOSTICS, DiagnosticArray)
    v = probe.publisher(Topics.V, Float32)
    for i in range(BURST):
        v.publish(Float32(data=(9.9, -9.9, 1.0, 0.0)[i % 4]))
    graph.spin_until(lambda: len(commands) == BURST)
    at_tenfold_rate(graph, 70, lambda i: v.publish(Float32(data=(9.9, -9.9)[i % 2])))
    graph.spin_until(lambda: len(commands) == BURST + 70)
    count = len(commands)
    spin_through_diagnostics_reports(graph, reports, "cpg_node")
    assert len(commands) == count  # silence: no made-up ticks
    send_tick(graph, probe, {Topics.V: 0.5}, commands)
    assert len(commands) == count + 1
    assert_commands_safe(commands)


# --- sim_bridge_node --------------------------------------------------------------------------
GOOD = JointState(name=["TR1", "CR1"], position=[0.3, 0.2])
BAD_COMMANDS = [
    JointState(),  # empty: no joint at all
    JointState(name=list(JOINT_NAMES)),  # names without positions
    JointState(name=list(JOINT_NAMES), position=[0.1] * 3),  # mismatched arrays
    JointState(name=["TR1", "NOT_A_JOINT"], position=[0.1, 0.2]),  # unknown name
    JointState(name=["TR1", "TR1"], position=[0.1, 0.9]),  # ambiguous: a name twice
    JointState(name=["TR1"], position=[math.nan]),
    JointState(name=["TR1"], position=[math.inf]),
    JointState(name=["CR1"], position=[-math.inf]),
    JointState(name=["TR1"], position=[1e6]),  # far beyond the joint limit
    JointState(name=["FL3"], position=[-50.0]),
]


def assert_states_safe(bridge, states: list[JointState]) -> None:
    positions = np.array([s.position for s in states])
    assert np.all(np.isfinite(positions))
    assert np.all(np.isfinite([s.velocity for s in states]))
    assert np.all(np.isfinite([s.effort for s in states]))
    lower, upper = bridge.sim.joint_limits()
    servos = positions[:, : len(JOINT_NAMES)]  # the servos; the tibia springs follow them
    assert np.all((servos >= lower - 0.05) & (servos <= upper + 0.05))


def test_sim_bridge_refuses_bad_commands_with_a_throttled_warning_and_never_applies_them(
    graph, capfd
) -> None:
    # command_timeout_s: 0.3 s of simulated time (about 4 ticks) without a valid command.
    bridge = start_bridge(graph, command_timeout_s=0.3)
    probe = graph.probe()
    states = probe.record(Topics.JOINT_STATES, JointState)
    phase = {"bad_from": 5, "good_from": 5 + BAD_COUNT}

    def script(tick: int) -> JointState:
        if phase["bad_from"] <= tick < phase["good_from"]:
            return BAD_COMMANDS[(tick - phase["bad_from"]) % len(BAD_COMMANDS)]
        return GOOD

    with timed() as bad_s:  # from before the first bad command to after the last one is taken
        commander = Commander(probe, script)
        graph.spin_until(lambda: commander.tick >= phase["bad_from"] + 1, timeout_s=30)
        assert bridge.sim.joint_command()[JOINT_NAMES.index("TR1")] == pytest.approx(0.3)
        graph.spin_until(lambda: commander.tick >= phase["good_from"] + 1, timeout_s=60)
    # Lockstep kept ticking on refused commands; none was applied, and refused commands do not
    # count as a live controller: the robot went back to the standing posture.
    assert np.all(bridge.sim.joint_command() == bridge.sim.standing_posture())
    log = capfd.readouterr().err
    assert_throttled_warning(log, "sim_bridge_node", "joint command refused", bad_s[0])
    assert warnings_of(log, "sim_bridge_node", "holding the standing posture")
    # Good commands again are applied.
    graph.spin_until(lambda: commander.tick >= phase["good_from"] + 3, timeout_s=30)
    assert bridge.sim.joint_command()[JOINT_NAMES.index("TR1")] == pytest.approx(0.3)
    assert_states_safe(bridge, states)


def test_sim_bridge_survives_silence_and_a_burst_of_commands_in_lockstep(graph, capfd) -> None:
    bridge = start_bridge(graph, lockstep_timeout_s=0.05, command_timeout_s=0.2)
    probe = graph.probe()
    states = probe.record(Topics.JOINT_STATES, JointState)
    silent = {"from": 5, "to": 25}  # the controller stops answering for 20 ticks

    def script(tick: int) -> JointState | None:
        return None if silent["from"] <= tick < silent["to"] else GOOD

    with timed() as run_s:
        commander = Commander(probe, script)
        graph.spin_until(lambda: commander.tick >= silent["to"] + 5, timeout_s=30)
    log = capfd.readouterr().err
    # Lockstep stepped on after each timeout, warning once per throttle period, and held the
    # standing posture; the answers that came back were applied again.
    timeouts = warnings_of(log, "sim_bridge_node", "lockstep: no joint command")
    assert 1 <= len(timeouts) <= most_throttled_warnings(run_s[0]), log
    assert warnings_of(log, "sim_bridge_node", "holding the standing posture")
    assert bridge.sim.joint_command()[JOINT_NAMES.index("TR1")] == pytest.approx(0.3)
    # A burst of commands, good and bad, at once.
    rng = np.random.default_rng(1)
    for i in range(BURST):
        command = BAD_COMMANDS[i % len(BAD_COMMANDS)] if i % 3 == 0 else None
        if command is None:
            command = JointState(
                name=list(JOINT_NAMES), position=rng.uniform(LOWER, UPPER).tolist()
            )
        commander.publisher.publish(command)
    after_burst = commander.tick
    graph.spin_until(lambda: commander.tick >= after_burst + BURST + 10, timeout_s=30)
    assert bridge.sim.joint_command()[JOINT_NAMES.index("TR1")] == pytest.approx(0.3)
    assert_states_safe(bridge, states)


def test_sim_bridge_in_realtime_ticks_on_its_clock_not_on_each_command(graph) -> None:
    """A burst of 140 commands, as fast as they can be sent, reaches a realtime bridge: it
    applies the newest and keeps ticking on its own clock, at most once per 1/14 s of the time
    the burst took to arrive, however long that was. (A bridge that stepped on each command, as
    lockstep does, would tick about 140 times.)"""
    bridge = start_bridge(graph, mode="realtime")
    probe = graph.probe()
    states = probe.record(Topics.JOINT_STATES, JointState)
    publisher = probe.publisher(Topics.JOINT_COMMANDS, JointState)
    probe.wait_for_subscribers(Topics.JOINT_COMMANDS)
    graph.spin_until(lambda: len(states) >= 1, timeout_s=30)
    tc = JOINT_NAMES.index("TR1")
    values = [0.2 + 0.1 * math.sin(i / 3) for i in range(140)]
    with timed() as burst_s:
        tick_before = bridge.sim.tick
        for value in values:
            publisher.publish(JointState(name=["TR1"], position=[value]))
        graph.spin_until(lambda: bridge.sim.joint_command()[tc] == values[-1], timeout_s=30)
        ticks = bridge.sim.tick - tick_before
    # Its own clock: one tick per period of the burst's time, plus one begun at either end.
    assert ticks <= burst_s[0] * TICK_RATE_HZ + 2, (ticks, burst_s[0])
    assert_states_safe(bridge, states)
