"""Each servo's health as the bus reads it (amos_hardware.health), in the fast tier: before
scripts/mutate.sh health only the bridge node's graph tests reached it (docs/testing.md).

Golden values by hand: the Hardware Error Status bits of the XM430 (bit 0 input voltage,
bit 2 overheating, bit 5 overload; 0b100101 = 37), the voltage unit 0.1 V (121 -> 12.1 V),
SILENT_HOLD_S = 0.5 s.
"""

from __future__ import annotations

import math

from amos_hardware.health import SILENT_HOLD_S, BusHealth, ServoHealth, late_tick_warning
from amos_hardware.servo_bus import ServoRead, ServoState

JOINTS = {1: "tr_coxa", 2: "tr_femur"}


def _state(hardware_error: int = 0, watchdog: int = 0) -> ServoState:
    return ServoState(
        position=2048,
        velocity=0,
        current=0,
        voltage=121,
        temperature=38,
        hardware_error=hardware_error,
        watchdog=watchdog,
    )


def _read(states: dict[int, ServoState], silent: set[int] | None = None) -> ServoRead:
    return ServoRead(states=states, silent=silent or set())


def test_a_servo_never_read_has_no_error_no_trip_and_no_values() -> None:
    health = ServoHealth("tr_coxa")
    assert health.hardware_error == 0
    assert health.watchdog_tripped is False
    assert health.label(3) == "tr_coxa (servo 3)"
    bus = BusHealth(JOINTS)
    assert bus.problems(0.0) == [] and bus.hold_reason(0.0) is None
    values = bus.values(5.0)
    assert math.isnan(values["tr_coxa.temperature_c"])
    assert math.isnan(values["tr_coxa.voltage_v"])
    assert values["tr_coxa.hardware_error"] == "none"
    assert values["tr_coxa.last_good_read_s"] == "never"


def test_healthy_reads_report_nothing_and_give_the_values_in_si_units() -> None:
    bus = BusHealth(JOINTS)
    assert bus.update(1.0, _read({1: _state(), 2: _state()})) == []
    assert bus.silent() == [] and bus.in_error() == []
    assert bus.problems(1.25) == [] and bus.hold_reason(1.25) is None
    values = bus.values(1.25)
    assert values["tr_femur.temperature_c"] == 38
    assert values["tr_femur.voltage_v"] == 12.1
    assert values["tr_femur.hardware_error"] == "none"
    assert values["tr_femur.last_good_read_s"] == 0.25
    assert len(values) == 8


def test_a_new_hardware_error_is_news_once_and_holds_the_robot() -> None:
    bus = BusHealth(JOINTS)
    bus.update(0.0, _read({1: _state(), 2: _state()}))
    news = bus.update(0.1, _read({1: _state(), 2: _state(hardware_error=37)}))
    assert news == ["tr_femur (servo 2): hardware error: input voltage, overheating, overload"]
    assert bus.update(0.2, _read({1: _state(), 2: _state(hardware_error=37)})) == []
    assert bus.in_error() == [2]
    assert bus.problems(0.2) == [
        "tr_femur (servo 2) hardware error: input voltage, overheating, overload"
    ]
    assert bus.hold_reason(0.2) == (
        "tr_femur (servo 2) reports a hardware error (input voltage, overheating, overload)"
    )
    assert bus.values(0.2)["tr_femur.hardware_error"] == "input voltage, overheating, overload"


def test_a_tripped_bus_watchdog_is_news_once_and_holds_the_robot() -> None:
    bus = BusHealth(JOINTS)
    news = bus.update(0.0, _read({1: _state(watchdog=0xFF), 2: _state(watchdog=5)}))
    assert news == ["tr_coxa (servo 1): its Bus Watchdog tripped (it stopped)"]
    assert bus.update(0.1, _read({1: _state(watchdog=0xFF), 2: _state(watchdog=5)})) == []
    assert bus.servos[1].watchdog_tripped and not bus.servos[2].watchdog_tripped
    assert bus.problems(0.1) == ["tr_coxa (servo 1) Bus Watchdog tripped: ~/torque_on re-arms"]
    assert bus.hold_reason(0.1) == "tr_coxa (servo 1)'s Bus Watchdog tripped"


def test_a_silent_servo_holds_the_robot_only_after_silent_hold_s() -> None:
    assert SILENT_HOLD_S == 0.5
    bus = BusHealth(JOINTS)
    bus.update(0.0, _read({1: _state(), 2: _state()}))
    assert bus.update(1.0, _read({1: _state()}, silent={2})) == [
        "tr_femur (servo 2) does not answer"
    ]
    # Still silent: no news again, and the silence is counted from its first tick.
    assert bus.update(1.2, _read({1: _state()}, silent={2})) == []
    assert bus.silent() == [2]
    assert bus.problems(1.3) == ["tr_femur (servo 2) not answering for 0.3 s"]
    assert bus.hold_reason(1.5) is None  # exactly SILENT_HOLD_S: not yet
    assert bus.hold_reason(1.51) == "tr_femur (servo 2) stopped answering"
    assert bus.values(1.5)["tr_femur.last_good_read_s"] == 1.5
    # It answers again: no longer silent.
    assert bus.update(1.6, _read({1: _state(), 2: _state()})) == []
    assert bus.silent() == [] and bus.hold_reason(1.6) is None


def test_a_servo_missing_from_a_read_without_being_silent_changes_nothing() -> None:
    bus = BusHealth(JOINTS)
    bus.update(0.0, _read({1: _state(), 2: _state()}))
    assert bus.update(1.0, _read({1: _state()})) == []
    assert bus.silent() == []
    assert bus.values(1.0)["tr_femur.last_good_read_s"] == 1.0


def test_forget_starts_a_servo_afresh() -> None:
    bus = BusHealth(JOINTS)
    bus.update(0.0, _read({1: _state(hardware_error=4), 2: _state()}))
    bus.update(0.1, _read({2: _state()}, silent={1}))
    bus.forget([1])
    assert bus.servos[1].joint == "tr_coxa"
    assert bus.servos[1].state is None and bus.servos[1].silent_since is None
    assert bus.servos[1].last_good_s == -math.inf
    assert bus.in_error() == [] and bus.silent() == []
    assert bus.servos[2].state is not None  # the others keep their health


def test_the_age_of_the_last_good_read_is_given_to_the_millisecond() -> None:
    bus = BusHealth(JOINTS)
    bus.update(1.0, _read({1: _state(), 2: _state()}))
    assert bus.values(1.1234)["tr_coxa.last_good_read_s"] == 0.123


def test_a_tick_later_than_half_the_bus_watchdog_is_a_warning_while_torque_is_on() -> None:
    assert late_tick_warning(0.15, 0.3, torque_on=True) is None  # the boundary: not yet
    warning = late_tick_warning(0.151, 0.3, torque_on=True)
    assert warning is not None and "0.151 s" in warning and "0.3 s" in warning, warning
    assert late_tick_warning(2.0, 0.3, torque_on=False) is None  # limp: nothing can stop
