"""cpg_node through its topics, spun in one process."""

from __future__ import annotations

import numpy as np
import pytest
from amos_common.names import Topics
from amos_common.robot import JOINT_NAMES
from amos_cpg.cpg_node import CpgNode
from amos_testing import send_tick, set_parameter
from sensor_msgs.msg import JointState
from std_msgs.msg import Float32

pytestmark = pytest.mark.graph


def _tc_signal(commands: list[JointState]) -> np.ndarray:
    index = JOINT_NAMES.index("TR1")
    return np.array([c.position[index] for c in commands])


def _frequency_and_amplitude(signal: np.ndarray, rate_hz: float = 14.0) -> tuple[float, float]:
    centred = signal - signal.mean()
    crossings = np.flatnonzero((centred[:-1] < 0) & (centred[1:] >= 0))
    frequency = (len(crossings) - 1) / ((crossings[-1] - crossings[0]) / rate_hz)
    return frequency, (signal.max() - signal.min()) / 2


def test_faster_drive_raises_tc_frequency_and_amplitude(graph) -> None:
    from amos_cpg.motor import LocomotionController

    graph.add(CpgNode)
    probe = graph.probe()
    commands = probe.record(Topics.JOINT_COMMANDS, JointState)
    probe.publisher(Topics.V, Float32)
    probe.wait_for_subscribers(Topics.V)
    probe.wait_for_publishers(Topics.JOINT_COMMANDS)
    drive = [0.0] * 200 + [1.0] * 400
    for v in drive:
        send_tick(graph, probe, {Topics.V: v}, commands)
    assert all(list(c.name) == list(JOINT_NAMES) for c in commands)
    # The node steps the controller with the v it received, unscaled: its commands are those of
    # the pure LocomotionController (whose rhythm test_cpg.py checks) driven by the same v.
    pure = LocomotionController()
    expected = np.array([pure.step(v, None) for v in drive])
    assert np.allclose([c.position for c in commands], expected, rtol=0.0, atol=1e-12)
    f_normal, a_normal = _frequency_and_amplitude(_tc_signal(commands[60:200]))
    f_fast, a_fast = _frequency_and_amplitude(_tc_signal(commands[260:]))
    # docs/model.md's escape table: 0.66 Hz / 0.16 rad at v = 0, 1.09 Hz / 0.255 rad at v = 1.
    # Over 24 periods the zero crossings give the frequency to one tick in 340 (0.3 %); v = 0.8
    # would give 1.04 Hz and 0.247 rad.
    # The table's numbers are regression pins: the pure controller's own output, not derived
    # independently (the node's commands are checked against that controller above).
    pin = "regression pin from docs/model.md's table (measured on the pure controller)"
    assert f_normal == pytest.approx(0.66, abs=0.02), pin
    assert f_fast == pytest.approx(1.09, abs=0.02), pin
    assert a_normal == pytest.approx(0.16, abs=0.002), pin
    assert a_fast == pytest.approx(0.255, abs=0.002), pin


def test_unknown_profile_is_refused_and_paper_takes_effect_at_run_time(graph) -> None:
    node = graph.add(CpgNode)
    probe = graph.probe()
    commands = probe.record(Topics.JOINT_COMMANDS, JointState)
    probe.publisher(Topics.V, Float32)
    probe.wait_for_subscribers(Topics.V)
    probe.wait_for_publishers(Topics.JOINT_COMMANDS)
    assert not set_parameter(graph, "cpg_node", "profile", "sprint").successful
    assert node.get_parameter("profile").value == "escape"
    for _ in range(200):
        send_tick(graph, probe, {Topics.V: 1.0}, commands)
    _, escape_swing = _frequency_and_amplitude(_tc_signal(commands[100:200]))
    assert set_parameter(graph, "cpg_node", "profile", "paper").successful
    for _ in range(200):
        send_tick(graph, probe, {Topics.V: 1.0}, commands)
    # At v = 1 the printed VRN drive I4 = I5 = -1 + v is 0: no TC swing at all in `paper`
    # (docs/model.md §4 item 2), against 0.255 rad in `escape` (docs/locomotion.md's table).
    paper_tc = _tc_signal(commands[300:])
    assert escape_swing == pytest.approx(0.255, abs=0.005), "regression pin (locomotion.md)"
    assert np.ptp(paper_tc) < 1e-6


def test_each_command_is_stamped_with_the_tick_it_answers(graph) -> None:
    """docs/interfaces.md, Timing: the stamp of a joint command is the simulated time of the
    newest /clock (the tick whose v it answers), whether or not the node runs on sim time;
    before any /clock, the node's own clock (here wall time)."""
    import time

    from builtin_interfaces.msg import Time
    from rosgraph_msgs.msg import Clock

    graph.add(CpgNode)  # use_sim_time false: its own clock is the wall clock
    probe = graph.probe()
    commands = probe.record(Topics.JOINT_COMMANDS, JointState)
    probe.publisher(Topics.V, Float32)
    clock = probe.publisher(Topics.CLOCK, Clock)
    probe.wait_for_subscribers(Topics.V)
    probe.wait_for_subscribers(Topics.CLOCK)
    probe.wait_for_publishers(Topics.JOINT_COMMANDS)
    before = time.time_ns()
    send_tick(graph, probe, {Topics.V: 0.0}, commands)
    after = time.time_ns()
    stamp = commands[-1].header.stamp
    # No /clock yet: the node's wall clock (the system clock, as time.time_ns), read while the
    # tick was being answered, whatever that took.
    assert before <= stamp.sec * 1_000_000_000 + stamp.nanosec <= after
    stamps = []
    for tick in (5, 6, 7):
        stamp = Time(sec=tick // 14, nanosec=round((tick % 14) / 14 * 1e9))
        clock.publish(Clock(clock=stamp))
        send_tick(graph, probe, {Topics.V: 0.5}, commands)
        stamps.append(stamp)
    assert [c.header.stamp for c in commands[1:]] == stamps
