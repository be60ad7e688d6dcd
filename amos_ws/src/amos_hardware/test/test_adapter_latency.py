"""servo_bus.slow_adapter_advice: the USB adapter's latency timer, read where Linux shows it
(``/sys/bus/usb-serial/devices/ttyUSB*/latency_timer``), here from a made-up tree. An FTDI
adapter holds received bytes for 16 ms from the factory (docs/hardware.md), more than the 6 ms
the bridge waits for a reply."""

from __future__ import annotations

import pytest
from amos_hardware import servo_bus


@pytest.fixture
def adapter(tmp_path, monkeypatch):
    """A port /dev/serial/by-id/...-like link to ttyUSB3, and the setter of its latency timer."""
    device = tmp_path / "dev" / "ttyUSB3"
    device.parent.mkdir()
    device.touch()
    link = tmp_path / "by-id" / "usb-FTDI_USB__-__Serial_Converter-if00-port0"
    link.parent.mkdir()
    link.symlink_to(device)
    sysfs = tmp_path / "sys"
    monkeypatch.setattr(servo_bus, "USB_SERIAL_SYSFS", sysfs)
    timer = sysfs / "ttyUSB3" / "latency_timer"
    timer.parent.mkdir(parents=True)

    def set_timer(text: str) -> str:
        timer.write_text(text)
        return str(link)

    set_timer.file = timer  # type: ignore[attr-defined]
    return set_timer


def test_a_factory_ftdi_latency_is_found_through_the_by_id_link_with_the_fix(adapter) -> None:
    advice = servo_bus.slow_adapter_advice(adapter("16\n"))
    assert advice is not None
    assert "holds every reply for 16 ms" in advice
    assert "past the 6 ms the bridge waits" in advice  # 2 x SDK_LATENCY_TIMER_MS + 2
    assert advice.endswith(f"echo 1 | sudo tee {adapter.file}")


@pytest.mark.parametrize(("text", "slow"), [("1\n", False), ("0", False), ("2\n", True)])
def test_only_a_timer_above_1_ms_is_slow(adapter, text: str, slow: bool) -> None:
    assert (servo_bus.slow_adapter_advice(adapter(text)) is not None) == slow


def test_no_advice_where_the_kernel_shows_no_timer_or_an_unreadable_one(adapter, tmp_path) -> None:
    assert servo_bus.slow_adapter_advice(str(tmp_path / "dev" / "ttyACM0")) is None
    assert servo_bus.slow_adapter_advice(adapter("sixteen")) is None
