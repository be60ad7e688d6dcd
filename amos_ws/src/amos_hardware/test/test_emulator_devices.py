"""emulator.py without a pty: device rules, motion, watchdog timing and wire accounting, on a
fake clock. Expected values come from the XM430-W350 e-Manual (factory table, watchdog unit
20 ms, Return Delay unit 2 us) and from counting packet bytes by hand."""

from __future__ import annotations

import math

import pytest
from amos_hardware import control_table as ct
from amos_hardware import protocol as p
from amos_hardware.emulator import BusEmulator, ServoDevice, StallLedger


class FakeClock:
    def __init__(self) -> None:
        self.now = 100.0

    def __call__(self) -> float:
        return self.now


def make_bus(**kwargs: object) -> tuple[BusEmulator, FakeClock]:
    clock = FakeClock()
    bus = BusEmulator(clock=clock, **kwargs)  # type: ignore[arg-type]
    return bus, clock


def send(bus: BusEmulator, device_id: int, instruction: int, params: bytes = b"") -> list[p.Packet]:
    """Hand an instruction to the bus; the replies, parsed."""
    raw = p.build_instruction(device_id, instruction, params)
    packet = p.PacketParser().feed(raw)[0]
    replies = bus.handle(packet)
    parsed = []
    for reply in replies:
        parsed += p.PacketParser().feed(reply.data)
    return parsed


def write(bus: BusEmulator, device_id: int, item: ct.Item, value: int) -> int:
    data = ct.to_unsigned(value, item.size).to_bytes(item.size, "little")
    (reply,) = send(bus, device_id, p.INST_WRITE, item.address.to_bytes(2, "little") + data)
    return reply.error


def read(bus: BusEmulator, device_id: int, item: ct.Item) -> tuple[int, int]:
    params = item.address.to_bytes(2, "little") + item.size.to_bytes(2, "little")
    (reply,) = send(bus, device_id, p.INST_READ, params)
    return reply.error, int.from_bytes(reply.data, "little")


def test_factory_table_is_an_xm430_w350_with_the_requested_id_and_baud() -> None:
    servo = ServoDevice(9, baud_code=ct.BAUD_RATE_CODES[57_600])
    expected = {
        ct.MODEL_NUMBER: 1020,
        ct.ID: 9,
        ct.BAUD_RATE: 1,
        ct.RETURN_DELAY_TIME: 250,
        ct.OPERATING_MODE: 3,
        ct.SHUTDOWN: 0x34,
        ct.MAX_POSITION_LIMIT: 4095,
        ct.MIN_POSITION_LIMIT: 0,
        ct.TEMPERATURE_LIMIT: 80,
        ct.MAX_VOLTAGE_LIMIT: 160,
        ct.MIN_VOLTAGE_LIMIT: 95,
        ct.PRESENT_INPUT_VOLTAGE: 120,
        ct.PRESENT_POSITION: 2048,
        ct.GOAL_POSITION: 2048,
        ct.TORQUE_ENABLE: 0,
        ct.BUS_WATCHDOG: 0,
    }
    assert {item: servo.get(item) for item in expected} == expected
    assert 25 <= servo.get(ct.PRESENT_TEMPERATURE) <= 35


def test_first_order_motion_reaches_the_goal_with_the_time_constant_and_speed_cap() -> None:
    servo = ServoDevice(1)
    servo.set(ct.TORQUE_ENABLE, 1)
    servo.set(ct.GOAL_POSITION, 2048 + 20)  # small step: not speed-limited
    for _ in range(5):
        servo.step(0.01)  # one time constant
    assert servo.present_position == round(2048 + 20 * (1 - math.exp(-1)))
    # A big step is capped at 6 rad/s: 0.1 s moves at most 0.6 rad.
    servo.set(ct.GOAL_POSITION, 4000)
    start = servo.present_position
    for _ in range(10):
        servo.step(0.01)
    moved_rad = (servo.present_position - start) * ct.RAD_PER_COUNT
    assert 0.55 < moved_rad <= 0.6 + ct.RAD_PER_COUNT
    velocity = servo.get(ct.PRESENT_VELOCITY, signed=True) * ct.RAD_S_PER_VELOCITY_UNIT
    assert velocity == pytest.approx(6.0, rel=0.02)
    # Current: proportional to the remaining error, saturated at the stall current.
    current_a = servo.get(ct.PRESENT_CURRENT, signed=True) * ct.AMPERE_PER_CURRENT_UNIT
    assert current_a == pytest.approx(2.3, abs=0.01)


def test_torque_off_holds_still_and_set_present_position_moves_the_shaft() -> None:
    servo = ServoDevice(1)
    servo.set(ct.GOAL_POSITION, 3000)
    servo.step(0.5)
    assert servo.present_position == 2048
    servo.set_present_position(1000)
    servo.step(0.5)
    assert servo.present_position == 1000


def test_watchdog_trips_after_value_times_20_ms_without_an_instruction() -> None:
    bus, clock = make_bus(return_delay_us=0)
    assert write(bus, 1, ct.TORQUE_ENABLE, 1) == 0
    assert write(bus, 1, ct.GOAL_POSITION, 3000) == 0
    assert write(bus, 1, ct.BUS_WATCHDOG, 5) == 0  # 100 ms
    bus.servo(1).set_present_position(2500)
    clock.now += 0.099
    bus.tick()
    assert bus.servo(1).get(ct.BUS_WATCHDOG) == 5
    assert read(bus, 1, ct.BUS_WATCHDOG) == (0, 5)  # a read is an instruction: restarts it
    clock.now += 0.101
    bus.tick()
    servo = bus.servo(1)
    assert servo.get(ct.BUS_WATCHDOG) == 0xFF
    assert servo.goal_position == 2500 and servo.torque_enabled
    # Packets to other servos do not feed servo 1's watchdog; servo 2's is off.
    assert read(bus, 2, ct.BUS_WATCHDOG) == (0, 0)


def beat_until(bus: BusEmulator, clock: FakeClock, end: float, period_s: float = 0.01) -> None:
    """The pty server's heartbeat, running on time until ``end``."""
    while clock.now + period_s <= end + 1e-9:
        clock.now += period_s
        bus.beat()


def test_a_stall_of_the_emulator_itself_trips_no_watchdog_but_silence_still_does() -> None:
    """Stopped for 0.5 s (descheduled on a loaded host), the emulator reads the bridge's next
    packet only when it runs again: real servos heard it in time. With the heartbeat on time,
    0.3 s without an instruction still trips, and the trip is reported once."""
    bus, clock = make_bus()
    lines: list[str] = []
    bus.report = lines.append
    bus.beat()
    assert write(bus, 1, ct.TORQUE_ENABLE, 1) == 0
    assert write(bus, 1, ct.BUS_WATCHDOG, 15) == 0  # 300 ms
    beat_until(bus, clock, clock.now + 0.05)
    clock.now += 0.5  # the process stalled: no beat, no packet read
    assert read(bus, 1, ct.BUS_WATCHDOG) == (0, 15)
    bus.beat()
    beat_until(bus, clock, clock.now + 0.29)
    bus.tick()
    assert bus.servo(1).get(ct.BUS_WATCHDOG) == 15 and lines == []
    beat_until(bus, clock, clock.now + 0.03)
    bus.tick()
    bus.tick()
    assert bus.servo(1).get(ct.BUS_WATCHDOG) == 0xFF
    assert len(lines) == 1 and lines[0].startswith("servo 1: Bus Watchdog tripped, 0.3"), lines


def test_the_stall_ledger_counts_gaps_beyond_its_threshold_and_never_goes_back() -> None:
    ledger = StallLedger(period_s=0.01, threshold_s=0.03)
    assert ledger.device_time(5.0) == 5.0  # no heartbeat yet: no stall
    times = []
    for now in (0.0, 0.01, 0.035, 0.065, 0.1, 0.2, 0.25, 0.3, 0.31):
        times.append(ledger.device_time(now))
        ledger.beat(now)
        times.append(ledger.device_time(now))
    # Gaps of 0.025..0.035 s are jitter (0.005 over the threshold at 0.1); 0.1 s is a stall of
    # 0.07 s; 0.05 s gaps are 0.02 s each.
    assert ledger.stalled_s == pytest.approx(0.005 + 0.07 + 0.02 + 0.02)
    assert times == sorted(times)
    assert ledger.device_time(0.32) == pytest.approx(0.32 - ledger.stalled_s)
    assert ledger.device_time(0.41) == pytest.approx(0.31 + 0.03 - ledger.stalled_s)
    with pytest.raises(ValueError):
        StallLedger(period_s=0.05, threshold_s=0.03)


def test_tripped_watchdog_refuses_goals_with_range_error_until_zero_is_written() -> None:
    bus, clock = make_bus()
    write(bus, 1, ct.TORQUE_ENABLE, 1)
    write(bus, 1, ct.BUS_WATCHDOG, 1)
    clock.now += 0.05
    assert write(bus, 1, ct.GOAL_POSITION, 3000) == p.ERROR_DATA_RANGE
    assert write(bus, 1, ct.BUS_WATCHDOG, 3) == p.ERROR_DATA_RANGE  # only 0 clears it
    assert write(bus, 1, ct.BUS_WATCHDOG, 0) == 0
    assert write(bus, 1, ct.GOAL_POSITION, 3000) == 0


def test_goal_outside_the_position_limits_is_a_data_limit_error() -> None:
    bus, _ = make_bus()
    write(bus, 1, ct.MAX_POSITION_LIMIT, 3000)
    assert write(bus, 1, ct.GOAL_POSITION, 3001) == p.ERROR_DATA_LIMIT
    assert bus.servo(1).goal_position == 2048


def test_sync_write_feeds_the_watchdog_of_the_servos_it_includes_only() -> None:
    bus, clock = make_bus()
    for servo_id in (1, 2):
        write(bus, servo_id, ct.BUS_WATCHDOG, 2)  # 40 ms
    params = bytes([116, 0, 4, 0, 1, *(2048).to_bytes(4, "little")])
    for _ in range(5):
        clock.now += 0.03
        assert send(bus, p.BROADCAST_ID, p.INST_SYNC_WRITE, params) == []
    assert bus.servo(1).get(ct.BUS_WATCHDOG) == 2
    assert bus.servo(2).get(ct.BUS_WATCHDOG) == 0xFF


def test_indirect_data_mirrors_the_addresses_it_points_at_for_reads_and_writes() -> None:
    bus, _ = make_bus()
    servo = bus.servo(4)
    for slot, address in enumerate(range(116, 120)):  # slots 1..4 -> Goal Position
        assert write(bus, 4, ct.Item(168 + 2 * slot, 2), address) == 0
    assert write(bus, 4, ct.Item(224, 4), 1234) == 0
    assert servo.goal_position == 1234
    servo.set(ct.GOAL_POSITION, 777)
    assert read(bus, 4, ct.Item(224, 4)) == (0, 777)
    # The rules of the target apply: out of limits through the indirect item too.
    assert write(bus, 4, ct.Item(224, 4), 5000) == p.ERROR_DATA_LIMIT


def test_voltage_drop_sets_the_input_voltage_bit_without_turning_torque_off() -> None:
    bus, _ = make_bus()
    write(bus, 2, ct.TORQUE_ENABLE, 1)
    bus.set_voltage(2, 9.0)
    error, status = read(bus, 2, ct.HARDWARE_ERROR_STATUS)
    assert status == 1 and error & ct.STATUS_ALERT
    assert read(bus, 2, ct.PRESENT_INPUT_VOLTAGE) == (ct.STATUS_ALERT, 90)
    assert bus.servo(2).torque_enabled  # input voltage is not in the default Shutdown
    bus.set_voltage(2, 12.0)
    send(bus, 2, p.INST_REBOOT)
    assert read(bus, 2, ct.HARDWARE_ERROR_STATUS) == (0, 0)


def test_reboot_resets_ram_keeps_eeprom_and_sets_goal_to_present() -> None:
    bus, _ = make_bus()
    write(bus, 3, ct.RETURN_DELAY_TIME, 0)
    write(bus, 3, ct.Item(168, 2), 132)
    write(bus, 3, ct.BUS_WATCHDOG, 10)
    write(bus, 3, ct.PROFILE_VELOCITY, 50)
    write(bus, 3, ct.TORQUE_ENABLE, 1)
    bus.servo(3).set_present_position(1500)
    (reply,) = send(bus, 3, p.INST_REBOOT)
    assert reply.error == 0
    servo = bus.servo(3)
    assert servo.get(ct.RETURN_DELAY_TIME) == 0  # EEPROM kept
    assert servo.get(ct.Item(168, 2)) == 224  # factory: slot 1 mirrors its own data byte
    assert servo.get(ct.BUS_WATCHDOG) == 0 and servo.get(ct.PROFILE_VELOCITY) == 0
    assert not servo.torque_enabled and servo.goal_position == 1500


def test_sync_read_wire_timing_counts_bytes_and_return_delays_in_turn() -> None:
    bus, _ = make_bus(return_delay_us=500)
    ids = list(range(1, 21))
    raw = p.build_instruction(p.BROADCAST_ID, p.INST_SYNC_READ, bytes([224, 0, 14, 0, *ids]))
    replies = bus.handle(p.PacketParser().feed(raw)[0])
    assert [r.device_id for r in replies] == ids
    instruction_bytes = 14 + 20  # framing 10 + address/length 4, then one byte per ID
    reply_bytes = 11 + 14  # framing 9 + 0x55 + error, then the data
    assert len(raw) == instruction_bytes and all(len(r.data) == reply_bytes for r in replies)
    assert replies[0].delay_s == pytest.approx((instruction_bytes + reply_bytes) * 1e-5 + 500e-6)
    assert sum(r.delay_s for r in replies) == pytest.approx(
        (instruction_bytes + 20 * reply_bytes) * 1e-5 + 20 * 500e-6
    )
    assert bus.stats.last_transaction_s == pytest.approx(sum(r.delay_s for r in replies))


def test_delayed_replies_wait_longer_before_their_first_byte_but_not_on_the_wire() -> None:
    bus, _ = make_bus(return_delay_us=0)
    raw = p.build_instruction(p.BROADCAST_ID, p.INST_SYNC_READ, bytes([224, 0, 14, 0, 1, 2]))
    on_time = bus.handle(p.PacketParser().feed(raw)[0])
    bus.delay_replies(0.016)
    late = bus.handle(p.PacketParser().feed(raw)[0])
    # The delay comes once, before the first answer; the second follows the first as before.
    assert [r.delay_s for r in late] == pytest.approx(
        [on_time[0].delay_s + 0.016, on_time[1].delay_s]
    )
    assert bus.stats.last_transaction_s == pytest.approx(sum(r.delay_s for r in on_time))
    bus.delay_replies(0.0)
    assert bus.handle(p.PacketParser().feed(raw)[0])[0].delay_s == pytest.approx(on_time[0].delay_s)
    with pytest.raises(ValueError, match="must be >= 0"):
        bus.delay_replies(-0.001)


def test_fast_sync_read_is_cut_short_at_a_silent_servo() -> None:
    bus, _ = make_bus(return_delay_us=0)
    bus.silence(3)
    raw = p.build_instruction(
        p.BROADCAST_ID, p.INST_FAST_SYNC_READ, bytes([132, 0, 4, 0, 1, 2, 3, 4])
    )
    (reply,) = bus.handle(p.PacketParser().feed(raw)[0])
    declared = 7 + (reply.data[5] | reply.data[6] << 8)
    assert declared == 8 + 4 * (4 + 4)
    assert len(reply.data) == 8 + 2 * (4 + 4)  # servos 1 and 2 only
    bus.silence(1)
    assert bus.handle(p.PacketParser().feed(raw)[0]) == []


def test_a_servo_at_another_baud_rate_hears_nothing() -> None:
    bus, _ = make_bus()
    assert write(bus, 5, ct.BAUD_RATE, ct.BAUD_RATE_CODES[57_600]) == 0  # answered at the old rate
    assert send(bus, 5, p.INST_PING) == []


def test_sensor_board_counter_follows_the_clock_at_sample_hz_and_freezes() -> None:
    bus, clock = make_bus()
    start = read(bus, 100, ct.SENSOR_COUNTER)[1]
    clock.now += 0.0105
    assert read(bus, 100, ct.SENSOR_COUNTER)[1] - start == 10
    bus.freeze_sensors()
    clock.now += 1.0
    frozen = read(bus, 100, ct.SENSOR_COUNTER)[1]
    assert frozen - start == 10
    bus.freeze_sensors(False)
    clock.now += 0.002
    assert read(bus, 100, ct.SENSOR_COUNTER)[1] - frozen == 2
    assert write(bus, 100, ct.SENSOR_COUNTER, 0) == p.ERROR_ACCESS
