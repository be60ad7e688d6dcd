"""servo_bus.ServoBus.arm_watchdog against the bus emulator on a pty, with the real
dynamixel-sdk: which servos it names when arming fails. A silent servo fails the whole group
read it checks with (the SDK gives no data when one status packet is missing), so without a
look servo by servo every servo was named."""

from __future__ import annotations

from pathlib import Path

from amos_hardware import control_table as ct
from amos_hardware.bus_emulator import EmulatorLink
from amos_hardware.emulator import BusEmulator
from amos_hardware.servo_bus import ServoBus
from dynamixel_sdk import port_handler

IDS = list(range(1, 21))


def test_a_silent_servo_is_the_only_one_named_when_the_watchdog_is_not_armed(
    tmp_path: Path, monkeypatch
) -> None:
    monkeypatch.setattr(port_handler, "LATENCY_TIMER", port_handler.LATENCY_TIMER)  # restored
    emulated = BusEmulator(IDS, sensor_board_id=100)
    with EmulatorLink(tmp_path / "bus", emulated) as link:
        bus = ServoBus(str(link.link), ct.DEFAULT_BAUD_RATE, IDS, 100)
        bus.open()
        try:
            assert bus.configure(IDS) == []
            emulated.silence(7)
            assert bus.arm_watchdog(IDS, 0.3) == [7]
            assert [emulated.servo(i).get(ct.BUS_WATCHDOG) for i in IDS if i != 7] == [15] * 19
            emulated.silence(7, on=False)
            assert bus.arm_watchdog(IDS, 0.3) == []
        finally:
            bus.close()
