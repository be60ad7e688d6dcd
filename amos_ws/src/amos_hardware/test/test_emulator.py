"""The bus emulator on a pty, driven by the real dynamixel_sdk (never a real /dev/ttyUSB*).

Expected values: the factory table and error numbers of the XM430-W350 e-Manual, the SDK's own
result codes, and packet sizes counted from the Protocol 2.0 layout (protocol.py's docstring).
"""

from __future__ import annotations

import contextlib
import json
import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import amos_hardware
import dynamixel_sdk as sdk
import pytest
import serial
from amos_hardware import control_table as ct
from amos_hardware.bus_emulator import EmulatorLink, FirstOrderPhysics
from amos_hardware.emulator import BusEmulator
from dynamixel_sdk import port_handler
from dynamixel_sdk.robotis_def import (
    COMM_RX_CORRUPT,
    COMM_RX_TIMEOUT,
    COMM_SUCCESS,
)

IDS = list(range(1, 21))
BOARD = 100


#: The SDK's packet timeout is 2 x LATENCY_TIMER + 2 ms + the bytes' wire time.
GENEROUS_LATENCY_TIMER_MS = 100
SHORT_LATENCY_TIMER_MS = 1


@contextlib.contextmanager
def short_timeouts() -> Iterator[None]:
    """A missing reply costs ~4 ms instead of ~200 ms. Only around calls expected to fail: on a
    loaded machine about 1 % of good replies come later than 4 ms (measured p99 ~4 ms)."""
    saved = port_handler.LATENCY_TIMER
    port_handler.LATENCY_TIMER = SHORT_LATENCY_TIMER_MS
    try:
        yield
    finally:
        port_handler.LATENCY_TIMER = saved


@pytest.fixture(autouse=True)
def generous_sdk_timeouts():
    """Every test starts with a ~200 ms timeout, whatever an earlier test in this process (the
    hardware bridge sets 2 ms) left in the module constant. Not the SDK's own 16 ms (a 34 ms
    timeout): the emulator serves from a thread of this process while the SDK polls the port
    holding the GIL, and on a loaded CI machine a good reply once came later than 34 ms."""
    saved = port_handler.LATENCY_TIMER
    port_handler.LATENCY_TIMER = GENEROUS_LATENCY_TIMER_MS
    yield
    port_handler.LATENCY_TIMER = saved


@pytest.fixture
def bus() -> BusEmulator:
    return BusEmulator(servo_ids=IDS, sensor_board_id=BOARD, return_delay_us=0)


@pytest.fixture
def link(tmp_path: Path, bus: BusEmulator) -> Iterator[EmulatorLink]:
    with EmulatorLink(tmp_path / "ttyAMOS", bus) as emulator:
        yield emulator


@pytest.fixture
def port(link: EmulatorLink) -> Iterator[sdk.PortHandler]:
    handler = sdk.PortHandler(str(link.link))
    assert handler.openPort()
    yield handler
    if handler.is_open:
        try:
            handler.closePort()
        except (OSError, serial.SerialException):
            pass


PH = sdk.PacketHandler(2.0)


def wait_handled(bus: BusEmulator, instructions: int, timeout: float = 5.0) -> None:
    """Wait until the emulator has handled ``instructions`` packets (writes get no reply)."""
    deadline = time.monotonic() + timeout
    while bus.stats.instructions < instructions:
        assert time.monotonic() < deadline, "the emulator did not handle the packets"
        time.sleep(0.001)


def sync_reader(
    port: sdk.PortHandler, address: int, size: int, ids: list[int]
) -> sdk.GroupSyncRead:
    reader = sdk.GroupSyncRead(port, PH, address, size)
    for servo_id in ids:
        assert reader.addParam(servo_id)
    return reader


# --- every instruction ---------------------------------------------------------------------


def test_ping_answers_the_model_numbers_and_nothing_for_an_absent_id(port: sdk.PortHandler) -> None:
    assert PH.ping(port, 1) == (ct.MODEL_XM430_W350, COMM_SUCCESS, 0)
    assert PH.ping(port, BOARD) == (ct.MODEL_SENSOR_BOARD, COMM_SUCCESS, 0)
    with short_timeouts():
        assert PH.ping(port, 42)[1] == COMM_RX_TIMEOUT


def test_broadcast_ping_finds_every_device(port: sdk.PortHandler) -> None:
    found, result = PH.broadcastPing(port)
    assert result == COMM_SUCCESS
    assert sorted(found) == [*IDS, BOARD]
    assert found[1][0] == ct.MODEL_XM430_W350


def test_read_and_write_of_1_2_and_4_bytes(port: sdk.PortHandler) -> None:
    assert PH.read1ByteTxRx(port, 2, ct.OPERATING_MODE.address) == (3, COMM_SUCCESS, 0)
    assert PH.read2ByteTxRx(port, 2, ct.MODEL_NUMBER.address) == (1020, COMM_SUCCESS, 0)
    assert PH.read4ByteTxRx(port, 2, ct.PRESENT_POSITION.address) == (2048, COMM_SUCCESS, 0)
    assert PH.write1ByteTxRx(port, 2, ct.LED.address, 1) == (COMM_SUCCESS, 0)
    assert PH.write2ByteTxRx(port, 2, ct.MIN_VOLTAGE_LIMIT.address, 100) == (COMM_SUCCESS, 0)
    assert PH.write4ByteTxRx(port, 2, ct.GOAL_POSITION.address, 1000) == (COMM_SUCCESS, 0)
    assert PH.read1ByteTxRx(port, 2, ct.LED.address)[0] == 1
    assert PH.read2ByteTxRx(port, 2, ct.MIN_VOLTAGE_LIMIT.address)[0] == 100
    assert PH.read4ByteTxRx(port, 2, ct.GOAL_POSITION.address)[0] == 1000


def test_values_holding_ff_ff_fd_survive_the_wire_both_ways(
    port: sdk.PortHandler, bus: BusEmulator
) -> None:
    """0x00FDFFFF is FF FF FD 00 on the wire: the status packet is stuffed, the SDK unstuffs."""
    bus.servo(6).set_present_position(0x00FDFFFF)
    assert PH.read4ByteTxRx(port, 6, ct.PRESENT_POSITION.address) == (0x00FDFFFF, COMM_SUCCESS, 0)
    assert PH.write4ByteTxRx(port, 6, ct.PROFILE_VELOCITY.address, 0x00FDFFFF) == (COMM_SUCCESS, 0)
    assert bus.servo(6).get(ct.PROFILE_VELOCITY) == 0x00FDFFFF


def test_unknown_instruction_is_an_instruction_error(port: sdk.PortHandler) -> None:
    assert PH.factoryReset(port, 1, 0xFF) == (COMM_SUCCESS, 2)


def test_sync_read_and_fast_sync_read_return_every_servo(
    port: sdk.PortHandler, bus: BusEmulator
) -> None:
    for servo_id in IDS:
        bus.servo(servo_id).set_present_position(1000 + servo_id)
    for fast in (False, True):
        reader = sync_reader(port, ct.PRESENT_POSITION.address, 4, IDS)
        result = reader.fastSyncRead() if fast else reader.txRxPacket()
        assert result == COMM_SUCCESS
        positions = [reader.getData(i, ct.PRESENT_POSITION.address, 4) for i in IDS]
        assert positions == [1000 + i for i in IDS]


def test_fast_sync_read_of_the_indirect_state_block(
    port: sdk.PortHandler, bus: BusEmulator
) -> None:
    addresses = ct.indirect_addresses()
    table = b"".join(a.to_bytes(2, "little") for a in addresses)
    for servo_id in IDS:
        result, error = PH.writeTxRx(
            port, servo_id, ct.INDIRECT_ADDRESS_1.address, len(table), list(table)
        )
        assert (result, error) == (COMM_SUCCESS, 0)
        bus.servo(servo_id).set_present_position(2048 - servo_id)
    bus.set_voltage(7, 11.1)
    reader = sync_reader(port, ct.INDIRECT_BLOCK.address, ct.INDIRECT_BLOCK.size, IDS)
    assert reader.fastSyncRead() == COMM_SUCCESS
    for servo_id in IDS:
        block = bytes(reader.data_dict[servo_id])
        state = ct.decode_state(block)
        assert state["position"] == 2048 - servo_id
        assert state["voltage"] == (111 if servo_id == 7 else 120)
        assert state["hardware_error"] == 0 and state["temperature"] == 30


def test_sync_write_and_bulk_write_set_goals_without_a_reply(
    port: sdk.PortHandler, bus: BusEmulator
) -> None:
    writer = sdk.GroupSyncWrite(port, PH, ct.GOAL_POSITION.address, 4)
    for servo_id in IDS:
        assert writer.addParam(servo_id, list((1500 + servo_id).to_bytes(4, "little")))
    before = bus.stats.instructions
    assert writer.txPacket() == COMM_SUCCESS
    bulk = sdk.GroupBulkWrite(port, PH)
    assert bulk.addParam(3, ct.LED.address, 1, [1])
    assert bulk.addParam(4, ct.GOAL_POSITION.address, 4, list((3333).to_bytes(4, "little")))
    assert bulk.txPacket() == COMM_SUCCESS
    wait_handled(bus, before + 2)
    # A reply would sit in the pty; the SDK's next read would still succeed, so check the stats.
    assert bus.stats.replies == 0
    assert [bus.servo(i).goal_position for i in (1, 2, 20)] == [1501, 1502, 1520]
    assert bus.servo(3).get(ct.LED) == 1 and bus.servo(4).goal_position == 3333


def test_bulk_read_and_fast_bulk_read_of_a_servo_and_the_sensor_board(
    port: sdk.PortHandler, bus: BusEmulator
) -> None:
    values = [0.001 * i - 0.005 for i in range(ct.SENSOR_COUNT)]
    assert bus.sensor_board is not None
    bus.sensor_board.set_values(values)
    bus.servo(1).set_present_position(1234)
    for fast in (False, True):
        reader = sdk.GroupBulkRead(port, PH)
        assert reader.addParam(1, ct.PRESENT_POSITION.address, 4)
        assert reader.addParam(BOARD, ct.SENSOR_BLOCK.address, ct.SENSOR_BLOCK.size)
        assert (reader.fastBulkRead() if fast else reader.txRxPacket()) == COMM_SUCCESS
        assert reader.getData(1, ct.PRESENT_POSITION.address, 4) == 1234
        _, read_values = ct.decode_sensor_block(bytes(reader.data_dict[BOARD][0]))
        assert read_values == pytest.approx(values, abs=1e-9)


# --- device rules --------------------------------------------------------------------------


def test_eeprom_is_locked_while_torque_is_on(port: sdk.PortHandler) -> None:
    assert PH.write1ByteTxRx(port, 5, ct.TORQUE_ENABLE.address, 1) == (COMM_SUCCESS, 0)
    assert PH.write1ByteTxRx(port, 5, ct.RETURN_DELAY_TIME.address, 7) == (COMM_SUCCESS, 7)
    assert PH.read1ByteTxRx(port, 5, ct.RETURN_DELAY_TIME.address)[0] == 0
    assert PH.write1ByteTxRx(port, 5, ct.TORQUE_ENABLE.address, 0) == (COMM_SUCCESS, 0)
    assert PH.write1ByteTxRx(port, 5, ct.RETURN_DELAY_TIME.address, 7) == (COMM_SUCCESS, 0)


def test_watchdog_trips_stops_the_servo_and_refuses_goals_until_cleared(
    port: sdk.PortHandler, bus: BusEmulator
) -> None:
    physics = FirstOrderPhysics(bus).start()
    try:
        assert PH.write1ByteTxRx(port, 8, ct.TORQUE_ENABLE.address, 1) == (COMM_SUCCESS, 0)
        assert PH.write1ByteTxRx(port, 8, ct.BUS_WATCHDOG.address, 2) == (COMM_SUCCESS, 0)
        assert PH.write4ByteTxRx(port, 8, ct.GOAL_POSITION.address, 4000) == (COMM_SUCCESS, 0)
        deadline = time.monotonic() + 2.0
        while bus.servo(8).get(ct.BUS_WATCHDOG) != 0xFF:  # 40 ms of silence trips it
            assert time.monotonic() < deadline, "the watchdog never tripped"
            time.sleep(0.005)
        assert PH.read1ByteTxRx(port, 8, ct.BUS_WATCHDOG.address) == (0xFF, COMM_SUCCESS, 0)
        stopped_at = PH.read4ByteTxRx(port, 8, ct.PRESENT_POSITION.address)[0]
        assert 2048 < stopped_at < 4000  # it was on its way
        assert PH.read4ByteTxRx(port, 8, ct.GOAL_POSITION.address)[0] == stopped_at
        assert PH.read1ByteTxRx(port, 8, ct.TORQUE_ENABLE.address)[0] == 1
        time.sleep(0.05)
        assert PH.read4ByteTxRx(port, 8, ct.PRESENT_POSITION.address)[0] == stopped_at
        assert PH.write4ByteTxRx(port, 8, ct.GOAL_POSITION.address, 4000) == (COMM_SUCCESS, 4)
        assert PH.write1ByteTxRx(port, 8, ct.BUS_WATCHDOG.address, 0) == (COMM_SUCCESS, 0)
        assert PH.write4ByteTxRx(port, 8, ct.GOAL_POSITION.address, 4000) == (COMM_SUCCESS, 0)
    finally:
        physics.stop()


def test_hardware_error_sets_the_alert_bit_turns_torque_off_and_reboot_clears_it(
    port: sdk.PortHandler, bus: BusEmulator
) -> None:
    PH.write1ByteTxRx(port, 9, ct.TORQUE_ENABLE.address, 1)
    overheating = 1 << 2  # in the factory Shutdown 0x34
    bus.set_hardware_error(9, overheating)
    value, result, error = PH.read1ByteTxRx(port, 9, ct.HARDWARE_ERROR_STATUS.address)
    assert (value, result) == (overheating, COMM_SUCCESS)
    assert error == ct.STATUS_ALERT
    assert PH.read4ByteTxRx(port, 9, ct.PRESENT_POSITION.address)[2] == ct.STATUS_ALERT
    assert PH.read1ByteTxRx(port, 9, ct.TORQUE_ENABLE.address)[0] == 0
    assert PH.write1ByteTxRx(port, 9, ct.TORQUE_ENABLE.address, 1) == (
        COMM_SUCCESS,
        ct.STATUS_ALERT | 7,
    )
    assert PH.read1ByteTxRx(port, 10, ct.HARDWARE_ERROR_STATUS.address) == (0, COMM_SUCCESS, 0)
    assert PH.reboot(port, 9) == (COMM_SUCCESS, ct.STATUS_ALERT)  # answered before rebooting
    assert PH.read1ByteTxRx(port, 9, ct.HARDWARE_ERROR_STATUS.address) == (0, COMM_SUCCESS, 0)
    assert PH.write1ByteTxRx(port, 9, ct.TORQUE_ENABLE.address, 1) == (COMM_SUCCESS, 0)


# --- faults --------------------------------------------------------------------------------


def test_silent_servo_fails_the_sync_reads_and_the_others_answer_alone(
    port: sdk.PortHandler, bus: BusEmulator
) -> None:
    bus.silence(7)
    reader = sync_reader(port, ct.PRESENT_POSITION.address, 4, IDS)
    # Cut short after servo 6; the generous timeout lets servos 1-6's replies arrive first
    # however loaded the machine (a short one can see nothing yet: a timeout, not corrupt).
    assert reader.fastSyncRead() == COMM_RX_CORRUPT
    with short_timeouts():
        assert reader.txRxPacket() == COMM_RX_TIMEOUT
        assert PH.read4ByteTxRx(port, 7, ct.PRESENT_POSITION.address)[1] == COMM_RX_TIMEOUT
    for servo_id in IDS:
        if servo_id != 7:
            assert PH.read4ByteTxRx(port, servo_id, ct.PRESENT_POSITION.address)[1] == COMM_SUCCESS
    bus.silence(7, False)
    assert reader.fastSyncRead() == COMM_SUCCESS


def test_corrupted_reply_is_rx_corrupt_and_the_next_one_is_fine(
    port: sdk.PortHandler, bus: BusEmulator
) -> None:
    bus.corrupt_replies(1)
    assert PH.read4ByteTxRx(port, 1, ct.PRESENT_POSITION.address)[1] == COMM_RX_CORRUPT
    assert PH.read4ByteTxRx(port, 1, ct.PRESENT_POSITION.address)[1] == COMM_SUCCESS
    bus.corrupt_replies(1)
    reader = sync_reader(port, ct.PRESENT_POSITION.address, 4, IDS)
    assert reader.fastSyncRead() == COMM_RX_CORRUPT


def test_unplug_gives_the_sdk_an_io_error_and_replug_lets_it_reopen_the_path(
    link: EmulatorLink, port: sdk.PortHandler
) -> None:
    import termios

    assert PH.ping(port, 1)[1] == COMM_SUCCESS
    link.unplug()
    assert not link.link.exists()
    # clearPort's tcflush raises termios.error (EIO); a read raises SerialException.
    with pytest.raises((serial.SerialException, OSError, termios.error)):
        PH.ping(port, 1)
    port.is_using = False
    with pytest.raises(serial.SerialException):
        sdk.PortHandler(str(link.link)).openPort()
    link.replug()
    assert link.link.is_symlink()
    with pytest.raises((serial.SerialException, OSError, termios.error)):
        PH.ping(port, 1)  # the old file descriptor stays dead
    port.is_using = False
    fresh = sdk.PortHandler(str(link.link))
    assert fresh.openPort()
    assert PH.ping(fresh, 1)[1] == COMM_SUCCESS
    fresh.closePort()


def test_sensor_board_counter_advances_with_wall_time_and_freezes(
    port: sdk.PortHandler, bus: BusEmulator
) -> None:
    def counter() -> int:
        value, result, _ = PH.read2ByteTxRx(port, BOARD, ct.SENSOR_COUNTER.address)
        assert result == COMM_SUCCESS
        return value

    first = counter()
    time.sleep(0.01)
    assert counter() - first >= 9  # 1 kHz
    bus.freeze_sensors()
    frozen = counter()
    time.sleep(0.01)
    assert counter() == frozen
    bus.freeze_sensors(False)
    time.sleep(0.005)
    assert counter() != frozen


# --- wire time -----------------------------------------------------------------------------


def test_fast_sync_read_of_20_servos_takes_the_bytes_wire_time(
    port: sdk.PortHandler, bus: BusEmulator
) -> None:
    """34 bytes out (10 framing + 4 address/length + 20 IDs), back 8 up to the 0x55 and then
    20 x [error, id, N data, 2 CRC]; 10 bits a byte at 1 Mbps (N = 14: 402 bytes, 4.02 ms)."""
    size = ct.INDIRECT_BLOCK.size
    reader = sync_reader(port, ct.INDIRECT_BLOCK.address, size, IDS)
    expected_s = (34 + 8 + 20 * (size + 4)) * 10 / 1_000_000
    elapsed = []
    for _ in range(5):
        start = time.monotonic()
        assert reader.fastSyncRead() == COMM_SUCCESS
        elapsed.append(time.monotonic() - start)
    assert bus.stats.last_transaction_s == pytest.approx(expected_s)
    assert min(elapsed) >= expected_s
    assert min(elapsed) < expected_s + 0.030  # generous: scheduling on a loaded machine


def test_return_delay_time_adds_to_every_reply_in_a_sync_read(
    port: sdk.PortHandler, bus: BusEmulator
) -> None:
    writer = sdk.GroupSyncWrite(port, PH, ct.RETURN_DELAY_TIME.address, 1)
    for servo_id in IDS:
        writer.addParam(servo_id, [250])  # 500 us, the factory value
    before = bus.stats.instructions
    assert writer.txPacket() == COMM_SUCCESS
    wait_handled(bus, before + 1)
    reader = sync_reader(port, ct.PRESENT_POSITION.address, 4, IDS)
    start = time.monotonic()
    assert reader.txRxPacket() == COMM_SUCCESS
    elapsed = time.monotonic() - start
    expected_s = (34 + 20 * 15) * 10 / 1_000_000 + 20 * 500e-6
    assert bus.stats.last_transaction_s == pytest.approx(expected_s)
    assert elapsed >= expected_s


# --- the executable ------------------------------------------------------------------------


def emulator_command(*args: str) -> tuple[list[str], dict[str, str]]:
    """``python -m amos_hardware.bus_emulator`` from the same amos_hardware as this test."""
    env = dict(os.environ)
    package_root = str(Path(amos_hardware.__file__).resolve().parents[1])
    env["PYTHONPATH"] = os.pathsep.join([package_root, env.get("PYTHONPATH", "")])
    return [sys.executable, "-m", "amos_hardware.bus_emulator", *args], env


def wait_for(predicate: object, timeout: float, what: str, process: subprocess.Popen) -> None:
    deadline = time.monotonic() + timeout
    while not predicate():  # type: ignore[operator]
        if process.poll() is not None:
            raise AssertionError(f"the emulator exited ({process.returncode}) before {what}")
        if time.monotonic() > deadline:
            raise AssertionError(f"no {what} within {timeout} s")
        time.sleep(0.02)


def stop(process: subprocess.Popen) -> int:
    process.send_signal(signal.SIGTERM)
    try:
        return process.wait(timeout=15)
    except subprocess.TimeoutExpired:
        process.kill()
        process.wait()
        raise


def test_executable_serves_the_link_obeys_the_control_fifo_and_stops_on_sigterm(
    tmp_path: Path,
) -> None:
    path, control = tmp_path / "ttyAMOS", tmp_path / "control"
    command, env = emulator_command(
        "--link", str(path), "--ids", "1-3", "--control", str(control), "--baud", "1000000"
    )
    process = subprocess.Popen(command, env=env, stdout=subprocess.PIPE, text=True)
    try:
        wait_for(lambda: path.is_symlink() and control.exists(), 20.0, "link", process)
        port = sdk.PortHandler(str(path))
        assert port.openPort()
        assert PH.ping(port, 3)[1] == COMM_SUCCESS
        with short_timeouts():
            assert PH.ping(port, 4)[1] == COMM_RX_TIMEOUT
        # Factory Return Delay Time by default: 250 x 2 us.
        assert PH.read1ByteTxRx(port, 1, ct.RETURN_DELAY_TIME.address)[0] == 250
        with open(control, "w") as fifo:
            fifo.write("silence 2\n")
        deadline = time.monotonic() + 5.0
        while PH.ping(port, 2)[1] == COMM_SUCCESS:
            assert time.monotonic() < deadline, "silence 2 did not take"
            time.sleep(0.02)
        port.closePort()
    finally:
        returncode = stop(process)
    assert returncode == 0
    assert not path.exists() and not path.is_symlink()
    assert not control.exists()


def test_a_stopped_emulator_trips_no_watchdog_and_one_left_silent_is_reported(
    tmp_path: Path,
) -> None:
    """SIGSTOP for 0.6 s (a host that does not run the emulator), while the host keeps sending:
    real servos heard every packet in time, so no watchdog may trip. Left without packets
    afterwards, servo 1's 0.3 s watchdog trips, and the emulator prints it."""
    path = tmp_path / "ttyAMOS"
    command, env = emulator_command("--link", str(path), "--ids", "1-3")
    process = subprocess.Popen(command, env=env, stdout=subprocess.PIPE, text=True)
    try:
        wait_for(path.is_symlink, 20.0, "link", process)
        port = sdk.PortHandler(str(path))
        assert port.openPort()
        assert PH.write1ByteTxRx(port, 1, ct.TORQUE_ENABLE.address, 1) == (COMM_SUCCESS, 0)
        assert PH.write1ByteTxRx(port, 1, ct.BUS_WATCHDOG.address, 15) == (COMM_SUCCESS, 0)
        goals = sdk.GroupSyncWrite(port, PH, ct.GOAL_POSITION.address, 4)  # no reply
        assert goals.addParam(1, list((2048).to_bytes(4, "little")))
        process.send_signal(signal.SIGSTOP)
        try:
            end = time.monotonic() + 0.6
            while time.monotonic() < end:  # a 14 Hz host: a goal every 70 ms
                assert goals.txPacket() == COMM_SUCCESS
                time.sleep(0.07)
        finally:
            process.send_signal(signal.SIGCONT)
        assert PH.read1ByteTxRx(port, 1, ct.BUS_WATCHDOG.address) == (15, COMM_SUCCESS, 0)
        deadline = time.monotonic() + 10.0
        while True:
            time.sleep(0.4)  # the stimulus: 0.4 s without a packet, more than servo 1's 0.3 s
            value, result, _error = PH.read1ByteTxRx(port, 1, ct.BUS_WATCHDOG.address)
            if value == 0xFF:
                break
            assert (value, result) == (15, COMM_SUCCESS) and time.monotonic() < deadline
        port.closePort()
    finally:
        assert stop(process) == 0
    printed = process.stdout.read().splitlines() if process.stdout else []
    tripped = [line for line in printed if "Bus Watchdog tripped" in line]
    assert len(tripped) == 1 and tripped[0].startswith("bus_emulator: servo 1: "), printed


@pytest.mark.slow
def test_sim_physics_moves_servos_to_their_goals_and_fills_the_sensor_board(
    tmp_path: Path,
) -> None:
    path, log = tmp_path / "ttyAMOS", tmp_path / "scenario.jsonl"
    command, env = emulator_command(
        "--link", str(path), "--physics", "sim", "--scenario-log", str(log), "--seed", "3"
    )
    process = subprocess.Popen(command, env=env, stdout=subprocess.PIPE, text=True)
    try:
        wait_for(path.is_symlink, 120.0, "link", process)
        port = sdk.PortHandler(str(path))
        assert port.openPort()

        def sensors() -> tuple[int, list[float]]:
            reader = sdk.GroupBulkRead(port, PH)
            reader.addParam(BOARD, ct.SENSOR_BLOCK.address, ct.SENSOR_BLOCK.size)
            assert reader.txRxPacket() == COMM_SUCCESS
            return ct.decode_sensor_block(bytes(reader.data_dict[BOARD][0]))

        _, before = sensors()
        goal = 2048 + 200  # 0.31 rad on joint 0, inside its limits
        assert PH.write4ByteTxRx(port, 1, ct.GOAL_POSITION.address, goal) == (COMM_SUCCESS, 0)
        assert PH.write1ByteTxRx(port, 1, ct.TORQUE_ENABLE.address, 1) == (COMM_SUCCESS, 0)
        deadline = time.monotonic() + 30.0
        while abs(PH.read4ByteTxRx(port, 1, ct.PRESENT_POSITION.address)[0] - goal) > 30:
            assert time.monotonic() < deadline, "servo 1 did not follow its goal"
            time.sleep(0.05)
        _, after = sensors()
        assert len(after) == ct.SENSOR_COUNT
        assert after != before  # the board's values come from the simulation's sensors
        assert any(abs(v) > 1e-3 for v in after)
        port.closePort()
        wait_for(lambda: len(log.read_text().splitlines()) >= 5, 30.0, "5 log lines", process)
    finally:
        returncode = stop(process)
    assert returncode == 0
    records = [json.loads(line) for line in log.read_text().splitlines()]
    assert len(records) >= 5
    assert records[-1]["sim_time"] > records[0]["sim_time"]
    assert {
        "attack",
        "phase",
        "sound_on",
        "ended_by",
        "predator_distance_m",
        "body_position",
    } <= set(records[0])
