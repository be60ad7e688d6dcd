"""calibrate against the emulated bus: the offsets make the posture it was read in read as zero."""

from __future__ import annotations

import math

import numpy as np
import pytest
import yaml
from amos_hardware import calibrate
from amos_hardware.bus_emulator import EmulatorLink
from amos_hardware.calibration import Calibration
from amos_hardware.control_table import TORQUE_ENABLE
from amos_hardware.emulator import BusEmulator
from dynamixel_sdk import port_handler

#: A posture the robot was placed in by hand: servo k at 2048 + 37 (k - 10) counts.
PLACED = [2048 + 37 * (k - 10) for k in range(20)]


@pytest.fixture
def link(tmp_path):
    bus = BusEmulator(range(1, 21), return_delay_us=0)
    for dxl_id, counts in zip(range(1, 21), PLACED):
        bus.servo(dxl_id).set(TORQUE_ENABLE, 1)
        bus.servo(dxl_id).set_present_position(counts)
    saved = port_handler.LATENCY_TIMER
    with EmulatorLink(tmp_path / "bus", bus) as running:
        yield running
    port_handler.LATENCY_TIMER = saved


def _parameters(path) -> dict:
    return yaml.safe_load(path.read_text())["/**/hardware_bridge_node"]["ros__parameters"]


def test_calibrate_turns_torque_off_and_writes_offsets_that_read_the_posture_as_zero(
    link, tmp_path
) -> None:
    out = tmp_path / "calibration.yaml"
    assert calibrate.main(["--port", str(link.link), "--yes", "--out", str(out)]) == 0
    assert all(link.bus.servo(i).get(TORQUE_ENABLE) == 0 for i in range(1, 21))
    values = _parameters(out)
    # Hand-worked: offset k = 37 (k - 10) counts * 2 pi / 4096 rad.
    expected = [37 * (k - 10) * 2 * math.pi / 4096 for k in range(20)]
    assert values["servo_offsets_rad"] == pytest.approx(expected, abs=1e-6)
    assert values["servo_ids"] == list(range(1, 21))
    assert values["servo_directions"] == [1] * 20
    calibration = Calibration(offsets_rad=tuple(values["servo_offsets_rad"]))
    assert np.max(np.abs(calibration.angles_of(PLACED))) < 1e-5


def test_directions_come_from_the_joint_the_user_moves(link, tmp_path) -> None:
    moved = {3: -80, 7: 80}  # servo 3 turned down when moved the positive way: reversed

    def user_moves(prompt: str) -> str:
        dxl_id = int(prompt.split("servo ")[1].split(")")[0]) if "(servo" in prompt else None
        if dxl_id is not None:
            servo = link.bus.servo(dxl_id)
            servo.set_present_position(servo.present_position + moved.get(dxl_id, 60))
        return ""

    out = tmp_path / "calibration.yaml"
    argv = ["--port", str(link.link), "--yes", "--ask-directions", "--out", str(out)]
    assert calibrate.main(argv, ask=user_moves) == 0
    directions = _parameters(out)["servo_directions"]
    assert directions[2] == -1 and directions.count(-1) == 1


def test_a_silent_servo_is_named_and_nothing_is_written(link, tmp_path, capsys) -> None:
    link.bus.silence(5)
    out = tmp_path / "calibration.yaml"
    assert calibrate.main(["--port", str(link.link), "--yes", "--out", str(out)]) == 1
    assert "CR2 (servo 5)" in capsys.readouterr().err
    assert not out.exists()
