"""hardware_bridge_node through its topics and services, against the bus emulator on a pty, driven
by the real dynamixel-sdk: what it publishes, arming, E-stop, and every fault it must survive.

The emulator runs in this process (its own threads); the node is spun by the test's graph. Times
are the wall clock's (the bridge has no simulated time), so every wait is for a condition with a
generous deadline, never a sleep.
"""

from __future__ import annotations

import math
import time

import numpy as np
import pytest
from amos_common.names import Topics
from amos_common.robot import JOINT_NAMES, SENSOR_INDEX
from amos_hardware import servo_bus
from amos_hardware.bus_emulator import EmulatorLink, FirstOrderPhysics
from amos_hardware.control_table import BUS_WATCHDOG, BUS_WATCHDOG_TRIPPED, TORQUE_ENABLE
from amos_hardware.emulator import BusEmulator
from amos_hardware.hardware_bridge_node import HardwareBridgeNode
from amos_testing import query, stamp_s
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from dynamixel_sdk import port_handler
from sensor_msgs.msg import JointState
from std_msgs.msg import Float32, Float32MultiArray
from std_srvs.srv import Trigger

pytestmark = pytest.mark.graph

IDS = list(range(1, 21))
#: 0.3 rad in counts: round(0.3 * 4096 / 2 pi) = 196 (the XM430's 4096 counts a turn).
COUNTS_0_3_RAD = 196


class Rig:
    """The emulated bus, the bridge node, a probe recording its topics, and service clients."""

    def __init__(self, graph, tmp_path, prepare=None, **parameters) -> None:
        self.graph = graph
        self.bus = BusEmulator(IDS, sensor_board_id=100)
        if prepare is not None:
            prepare(self.bus)  # before the bridge opens the bus
        self.link = EmulatorLink(tmp_path / "bus", self.bus).start()
        self.physics = FirstOrderPhysics(self.bus).start()
        parameters.setdefault("arm_duration_s", 0.5)
        self.node = graph.add(HardwareBridgeNode, port=str(self.link.link), **parameters)
        self.probe = graph.probe()
        self.joints = self.probe.record(Topics.JOINT_STATES, JointState)
        self.raw = self.probe.record(Topics.SENSORS_RAW, Float32MultiArray)
        self.aw = self.probe.record(Topics.AW, Float32)
        self.ir7 = self.probe.record(Topics.IR7, Float32)
        self.diagnostics = self.probe.record(Topics.DIAGNOSTICS, DiagnosticArray)
        self.commands = self.probe.publisher(Topics.JOINT_COMMANDS, JointState)
        self.probe.wait_for_subscribers(Topics.JOINT_COMMANDS)
        self.clients = {
            name: self.probe.create_client(Trigger, f"{self.node.get_name()}/{name}")
            for name in ("torque_on", "torque_off", "reboot")
        }
        self.wait_for(lambda: len(self.joints) >= 3, "joint states")

    def close(self) -> None:
        self.node.close()  # torque off while the bus is still there; the graph destroys it
        self.physics.stop()
        self.link.stop()

    def call(self, name: str) -> Trigger.Response:
        return query(self.graph, self.clients[name], Trigger.Request(), timeout_s=20)

    def wait_for(self, predicate, what: str, timeout_s: float = 20.0) -> None:
        try:
            self.graph.spin_until(predicate, timeout_s)
        except AssertionError:
            raise AssertionError(f"no {what} within {timeout_s} s") from None

    def spin_for(self, seconds: float) -> None:
        deadline = time.monotonic() + seconds
        self.graph.spin_until(lambda: time.monotonic() > deadline, seconds + 5)

    def goal(self, dxl_id: int) -> int:
        return self.bus.servo(dxl_id).goal_position

    def torque(self, dxl_id: int) -> int:
        return self.bus.servo(dxl_id).get(TORQUE_ENABLE)

    def arm(self) -> None:
        answer = self.call("torque_on")
        assert answer.success, answer.message
        self.wait_for(lambda: self.node.supervisor.mode.value == "armed", "end of the ramp")

    def command(self, **positions: float) -> None:
        self.commands.publish(
            JointState(name=list(positions), position=[float(v) for v in positions.values()])
        )

    def wait_for_count(self, name: str, at_least: int, what: str) -> None:
        """Until a /diagnostics report says the bridge counted ``name`` at least that often."""

        def counted() -> bool:
            return any(
                kv.key == f"{name}_total" and int(kv.value) >= at_least
                for m in self.diagnostics
                for kv in m.status[0].values
            )

        self.wait_for(counted, what)

    def wait_for_status(self, words: str, timeout_s: float = 5.0):
        def said() -> bool:
            return any(
                words in s.message
                for m in self.diagnostics[-2:]
                for s in m.status
                if s.level == DiagnosticStatus.ERROR
            )

        self.wait_for(said, f"/diagnostics ERROR saying {words!r}", timeout_s)


@pytest.fixture
def rig(graph, tmp_path):
    instance = Rig(graph, tmp_path)
    yield instance
    instance.close()


def test_limp_at_start_publishes_what_the_bus_reads_and_applies_no_command(rig) -> None:
    rig.bus.servo(3).set_present_position(2048 + COUNTS_0_3_RAD)
    board = [0.01 * (k + 1) for k in range(20)]
    rig.bus.sensor_board.set_values(board)
    rig.wait_for(lambda: abs(rig.joints[-1].position[2] - 0.3) < 2e-3, "servo 3 at 0.3 rad")
    rig.wait_for(lambda: rig.ir7 and abs(rig.ir7[-1].data - 0.13) < 1e-6, "new sensors")
    assert list(rig.joints[-1].name) == list(JOINT_NAMES)
    assert rig.raw[-1].data == pytest.approx(board, abs=1e-6)  # thousandths on the wire
    assert rig.aw[-1].data == pytest.approx(board[SENSOR_INDEX["AW"]], abs=1e-6)
    assert rig.ir7[-1].data == pytest.approx(board[SENSOR_INDEX["IR7"]], abs=1e-6)
    stamp = rig.joints[-1].header.stamp
    assert abs(stamp.sec + stamp.nanosec * 1e-9 - time.time()) < 5.0  # the wall clock
    goals = [rig.goal(i) for i in IDS]
    for _ in range(10):
        rig.command(TR1=0.5, CL2=-0.4)
        rig.spin_for(0.05)
    assert [rig.goal(i) for i in IDS] == goals
    assert all(rig.torque(i) == 0 for i in IDS)
    assert rig.node.supervisor.mode.value == "limp"


def test_torque_on_starts_at_the_present_posture_and_ramps_to_standing_without_a_jump(
    rig,
) -> None:
    for dxl_id in IDS:
        rig.bus.servo(dxl_id).set_present_position(2048 + COUNTS_0_3_RAD)
    rig.wait_for(lambda: abs(rig.joints[-1].position[0] - 0.3) < 2e-3, "the bent posture")
    goals: list[int] = []
    ticks_before = len(rig.joints)
    answer = rig.call("torque_on")
    assert answer.success, answer.message
    assert all(rig.torque(i) == 1 for i in IDS)
    # Bus Watchdog armed: 0.3 s in 20 ms units.
    assert all(rig.bus.servo(i).get(BUS_WATCHDOG) == 15 for i in IDS)
    # A sync write has no reply: the emulator may apply the ramp's last goal a moment after
    # the bridge has called itself armed, so the ramp ends when both are true.
    rig.wait_for(
        lambda: (
            goals.append(rig.goal(1))
            or (rig.node.supervisor.mode.value == "armed" and goals[-1] == 2048)
        ),
        "ramp ending armed at the standing goal (2048)",
    )
    assert goals[0] == 2048 + COUNTS_0_3_RAD  # goal = present: no jump at torque on
    steps = np.abs(np.diff(goals))
    # 0.3 rad over 0.5 s with a smooth ramp (slope at most 1.5 of 3s^2 - 2s^3): a step is at
    # most 1.5 * 196 counts * (time since the last write / 0.5 s), 42 counts for a tick on time
    # (1/14 s); the ticks' own stamps say how long the longest gap of this run was.
    stamps = [stamp_s(m) for m in rig.joints]
    longest_gap = max(np.diff(stamps[ticks_before:]))
    assert steps.max() <= 1.5 * COUNTS_0_3_RAD * longest_gap / 0.5 + 1, (goals, longest_gap)
    assert steps.max() < COUNTS_0_3_RAD / 2, goals  # whatever the timing: never a jump


def test_once_armed_commands_are_followed_and_without_them_it_stands(rig) -> None:
    rig.arm()
    rig.wait_for(
        lambda: rig.command(TR2=0.3) or rig.goal(2) == 2048 + COUNTS_0_3_RAD, "TR2 at 0.3 rad"
    )
    started = time.monotonic()
    rig.wait_for(lambda: rig.goal(2) == 2048, "the standing posture after the timeout")
    assert time.monotonic() - started > 0.4  # command_timeout_s 0.5, wall clock


def test_a_bad_command_is_refused_whole_and_counted(graph, tmp_path) -> None:
    rig = Rig(graph, tmp_path, command_timeout_s=30.0)
    try:
        rig.arm()
        rig.wait_for(lambda: rig.command(TR1=0.3) or rig.goal(1) == 2048 + COUNTS_0_3_RAD, "TR1")
        # Each would move TR1 (to 0, to NaN, or to the limit 5 rad is clipped to) if applied.
        for bad in ({"TR1": 0.0, "NOPE": 0.1}, {"TR1": math.nan}, {"TR1": 5.0}):
            rig.command(**bad)
        rig.wait_for_count("commands_refused", 3, "three refusals on /diagnostics")
        assert rig.goal(1) == 2048 + COUNTS_0_3_RAD
    finally:
        rig.close()


def test_torque_off_is_latched_until_torque_on(rig) -> None:
    rig.arm()
    answer = rig.call("torque_off")
    assert answer.success, answer.message
    assert all(rig.torque(i) == 0 for i in IDS)
    goal = rig.goal(1)
    for _ in range(10):
        rig.command(TR1=0.3)
        rig.spin_for(0.05)
    assert rig.goal(1) == goal and rig.torque(1) == 0
    rig.arm()
    assert all(rig.torque(i) == 1 for i in IDS)


def test_a_silent_servo_is_nan_named_within_a_second_and_the_robot_holds(rig) -> None:
    rig.arm()
    rig.wait_for(lambda: rig.command(TR1=0.3) or rig.goal(1) == 2048 + COUNTS_0_3_RAD, "TR1")
    rig.bus.silence(2)
    silenced = time.monotonic()
    rig.wait_for(lambda: math.isnan(rig.joints[-1].position[1]), "TR2 as NaN")
    assert all(math.isfinite(p) for k, p in enumerate(rig.joints[-1].position) if k != 1)
    rig.wait_for_status("TR2 (servo 2)")
    assert time.monotonic() - silenced < 2.0  # once a second, plus one tick
    rig.wait_for(lambda: rig.command(TR1=0.3) or rig.goal(1) == 2048, "the hold")
    refused = rig.call("torque_on")
    assert not refused.success and "TR2" in refused.message
    rig.bus.silence(2, on=False)
    rig.wait_for(lambda: math.isfinite(rig.joints[-1].position[1]), "TR2 again")
    rig.arm()


def test_a_hardware_error_is_named_with_its_bits_and_reboot_clears_it(rig) -> None:
    rig.arm()
    rig.bus.set_hardware_error(4, 1 << 5)  # bit 5: overload (XM430 Hardware Error Status)
    rig.wait_for_status("CR1 (servo 4) hardware error: overload")
    rig.wait_for(lambda: rig.node.supervisor.mode.value == "holding", "the hold")
    assert not rig.call("torque_on").success
    answer = rig.call("reboot")
    assert answer.success, answer.message
    assert rig.bus.servo(4).hardware_error == 0
    assert all(rig.torque(i) == 0 for i in IDS)
    assert rig.node.supervisor.mode.value == "limp"
    rig.arm()


def test_corrupt_replies_are_counted_and_the_readings_go_on(rig) -> None:
    before = len(rig.joints)
    rig.bus.corrupt_replies(4)
    rig.wait_for_count("corrupt_replies", 1, "corrupt replies counted")
    rig.wait_for(lambda: len(rig.joints) > before + 14, "a second of joint states")
    assert all(math.isfinite(p) for p in rig.joints[-1].position)


def test_an_unplugged_adapter_stops_the_readings_and_is_reopened_limp(rig) -> None:
    rig.arm()
    rig.link.unplug()
    rig.wait_for_status("servo bus not open")
    assert rig.node.supervisor.mode.value == "limp"
    count = len(rig.joints)
    rig.spin_for(0.3)
    assert len(rig.joints) <= count + 1  # nothing made up while the port is gone
    rig.link.replug()
    rig.wait_for(lambda: len(rig.joints) > count + 3, "joint states after replugging")
    assert all(rig.torque(i) == 0 for i in IDS)
    assert rig.node.supervisor.mode.value == "limp"
    rig.arm()


def test_the_bus_watchdog_stops_the_servos_when_the_bridge_falls_silent(rig) -> None:
    rig.arm()
    deadline = time.monotonic() + 0.6  # no spinning: the bridge sends nothing for 0.6 s
    while time.monotonic() < deadline:
        time.sleep(0.01)
    assert all(rig.bus.servo(i).get(BUS_WATCHDOG) == BUS_WATCHDOG_TRIPPED for i in IDS)
    rig.wait_for_status("Bus Watchdog tripped")
    rig.arm()  # torque_on clears it
    assert all(rig.bus.servo(i).get(BUS_WATCHDOG) == 15 for i in IDS)


def test_arming_over_a_slow_link_trips_no_watchdog(graph, tmp_path, monkeypatch) -> None:
    # Every answer 20 ms late: an FTDI adapter at its factory latency timer (16 ms), or a host
    # too loaded to answer sooner. Armed servo by servo, the 0.3 s watchdogs took 20 round trips
    # (0.4 s here, whatever the machine) and the first servos' ran out before the next tick fed
    # them; CI met it on a loaded machine in the emulated experiment (servos 1 to 5 tripped).
    monkeypatch.setattr(servo_bus, "SDK_LATENCY_TIMER_MS", 50)  # the SDK waits 102 ms an answer
    monkeypatch.setattr(port_handler, "LATENCY_TIMER", port_handler.LATENCY_TIMER)  # restored
    rig = Rig(graph, tmp_path)
    try:
        rig.bus.delay_replies(0.02)
        answer = rig.call("torque_on")
        assert answer.success, answer.message
        rig.wait_for(lambda: rig.node.supervisor.mode.value != "arming", "the end of the ramp")
        rig.spin_for(0.5)  # armed ticks, each feeding every watchdog
        rig.bus.tick()
        assert [rig.bus.servo(i).get(BUS_WATCHDOG) for i in IDS] == [15] * len(IDS)
        assert rig.node.supervisor.mode.value == "armed"
    finally:
        rig.close()


def test_a_slow_usb_adapter_is_a_diagnostics_warning_that_says_how_to_fix_it(
    graph, tmp_path, monkeypatch
) -> None:
    timer = tmp_path / "latency_timer"
    timer.write_text("16\n")  # an FTDI adapter as it comes from the factory
    asked: list[str] = []
    monkeypatch.setattr(servo_bus, "latency_timer_file", lambda port: asked.append(port) or timer)
    rig = Rig(graph, tmp_path)
    try:
        said: list[str] = []

        def warned() -> bool:
            said.extend(
                s.message
                for m in rig.diagnostics[-2:]
                for s in m.status
                if s.level >= DiagnosticStatus.WARN and "latency timer" in s.message
            )
            return bool(said)

        rig.wait_for(warned, "a /diagnostics warning about the latency timer", timeout_s=5.0)
        assert asked == [str(rig.link.link)]
        assert f"echo 1 | sudo tee {timer}" in said[0]
    finally:
        rig.close()


def test_a_frozen_sensor_board_is_not_published_as_new_and_is_reported_stale(rig) -> None:
    rig.wait_for(lambda: len(rig.ir7) >= 3, "sensor readings")
    rig.bus.freeze_sensors()
    rig.spin_for(0.2)  # what was on its way when the counter stopped
    count, joints = len(rig.ir7), len(rig.joints)
    rig.wait_for_status("sensor board stale")
    rig.wait_for(lambda: len(rig.joints) > joints + 14, "a second of joint states")
    assert len(rig.ir7) == count and len(rig.raw) <= count + 1  # nothing new was published
    rig.bus.freeze_sensors(on=False)
    rig.wait_for(lambda: len(rig.ir7) > count + 3, "sensor readings after the thaw")


def test_a_voltage_drop_is_an_input_voltage_error_named_on_diagnostics(rig) -> None:
    rig.arm()
    rig.bus.set_voltage(7, 8.0)  # below the XM430's Min Voltage Limit (9.5 V)
    rig.wait_for_status("FR1 (servo 7) hardware error: input voltage")
    rig.wait_for(lambda: rig.node.supervisor.mode.value == "holding", "the hold")


def test_diagnostics_carry_each_servo_the_bus_time_overruns_torque_and_watchdog(rig) -> None:
    rig.arm()
    armed_at = time.time()  # reports come once a second: wait for one made after the arming
    rig.wait_for(lambda: rig.diagnostics and stamp_s(rig.diagnostics[-1]) > armed_at, "a report")
    values = {kv.key: kv.value for kv in rig.diagnostics[-1].status[0].values}
    for joint in JOINT_NAMES:
        assert values[f"{joint}.temperature_c"] == "30"  # the emulator's servos stay at 30 °C
        assert values[f"{joint}.voltage_v"] == "12"  # and at 12.0 V
        assert values[f"{joint}.hardware_error"] == "none"
        assert float(values[f"{joint}.last_good_read_s"]) < 1.0
    # One fast sync read of 20 servos is at least its bytes' time at 1 Mbps: 34 bytes out and
    # 20 x (15 + 11) + ... back; more than 3 ms, whatever the machine.
    assert float(values["bus_read_ms_median"]) > 3.0
    assert "ticks_overrun_total" in values
    assert values["torque"] == "armed"
    assert values["watchdog"] == "armed 0.3 s"


def test_a_servo_whose_set_up_failed_is_not_read_until_it_is_set_up_again(graph, tmp_path) -> None:
    """Its Indirect Address map was not written, so its state block is not its state: reading
    it would publish made-up numbers. It is NaN until a later set-up (one a tick) succeeds."""
    rig = Rig(graph, tmp_path, prepare=lambda bus: bus.silence(5))
    try:
        rig.bus.servo(5).set_present_position(2048 + COUNTS_0_3_RAD)
        rig.spin_for(0.3)
        assert math.isnan(rig.joints[-1].position[4])  # CR2, servo 5
        assert 5 in rig.node.bus.not_set_up
        rig.bus.silence(5, on=False)
        rig.wait_for(lambda: abs(rig.joints[-1].position[4] - 0.3) < 2e-3, "CR2 read right")
        assert not rig.node.bus.not_set_up
    finally:
        rig.close()
