"""calibrate: measure each servo's offset in the standing posture and write a params file.

    ros2 run amos_hardware calibrate [--port /dev/ttyUSB0] [--baud-rate 1000000]
        [--servo-ids 1,2,...,20] [--directions FILE | --ask-directions] [--out FILE]

(or ``scripts/calibrate.sh`` with the same options). Torque goes off on every servo first; place
the robot in the standing posture by hand (coxa and femur horizontal and straight out, tibia
vertical, body and tail level: docs/interfaces.md, Joints), then press Enter. Every servo is
read; the offsets that make this posture read as zero, with the directions, the IDs, the port
and the rate, are written as a params file for ``hardware_bridge_node`` (``--params-file``).

Directions: ``--directions FILE`` takes 20 values of +1/-1 (YAML or JSON list, joint order);
``--ask-directions`` asks you to move each joint a little in its positive sense (+TC forward,
+CTr up, +FTi outward, +BJ front up, +TAIL up) and reads which way the servo turned; otherwise
every direction is +1. Exit 0 when the file was written, 1 when a servo did not answer.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from pathlib import Path

import yaml
from amos_common.names import NodeNames
from amos_common.robot import JOINT_NAMES

from amos_hardware.calibration import JOINT_COUNT, Calibration
from amos_hardware.control_table import BAUD_RATE_CODES, DEFAULT_BAUD_RATE, RAD_PER_COUNT
from amos_hardware.servo_bus import PortLostError, ServoBus

#: A joint moved by less than this (counts, ~2.6 degrees) tells no direction.
DIRECTION_MIN_COUNTS = 30


def _ids(text: str) -> tuple[int, ...]:
    ids = tuple(int(part) for part in text.split(","))
    if len(ids) != JOINT_COUNT:
        raise argparse.ArgumentTypeError(f"{JOINT_COUNT} IDs needed, got {len(ids)}")
    return ids


def _directions_file(path: Path) -> tuple[int, ...]:
    values = yaml.safe_load(path.read_text(encoding="utf-8"))
    if not isinstance(values, list) or len(values) != JOINT_COUNT:
        raise ValueError(f"{path}: a list of {JOINT_COUNT} values of +1/-1 expected")
    return tuple(int(v) for v in values)


def read_positions(bus: ServoBus) -> dict[int, int]:
    """Present Position of every servo (counts); the IDs that did not answer are missing."""
    read = bus.read_servos(time_left_s=0.5)
    return {dxl_id: state.position for dxl_id, state in read.states.items()}


def ask_directions(
    bus: ServoBus, ids: tuple[int, ...], ask: Callable[[str], str] = input
) -> tuple[int, ...]:
    """For each joint: read, let the user move it in its positive sense, read again."""
    directions = []
    for joint, dxl_id in zip(JOINT_NAMES, ids):
        before = read_positions(bus).get(dxl_id)
        ask(f"move {joint} (servo {dxl_id}) a little in its positive sense, then press Enter")
        after = read_positions(bus).get(dxl_id)
        if before is None or after is None:
            raise RuntimeError(f"{joint} (servo {dxl_id}) did not answer")
        if abs(after - before) < DIRECTION_MIN_COUNTS:
            raise RuntimeError(
                f"{joint} moved {abs(after - before)} counts "
                f"({abs(after - before) * RAD_PER_COUNT:.3f} rad): too little to tell"
            )
        directions.append(1 if after > before else -1)
    return tuple(directions)


def params_text(calibration: Calibration, port: str, baud_rate: int) -> str:
    parameters = {
        "port": port,
        "baud_rate": baud_rate,
        "servo_ids": list(calibration.ids),
        "servo_directions": list(calibration.directions),
        "servo_offsets_rad": [float(v) for v in calibration.offsets_rad],
    }
    header = (
        "# Calibration of hardware_bridge_node, written by amos_hardware's calibrate.\n"
        "# Joint order: " + " ".join(JOINT_NAMES) + "\n"
    )
    document = {f"/**/{NodeNames.HARDWARE_BRIDGE}": {"ros__parameters": parameters}}
    return header + yaml.safe_dump(document, default_flow_style=None)


def main(argv: list[str] | None = None, ask: Callable[[str], str] = input) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--port", default="/dev/ttyUSB0")
    parser.add_argument(
        "--baud-rate", type=int, default=DEFAULT_BAUD_RATE, choices=sorted(BAUD_RATE_CODES)
    )
    parser.add_argument("--servo-ids", type=_ids, default=tuple(range(1, JOINT_COUNT + 1)))
    parser.add_argument("--sensor-board-id", type=int, default=100)
    directions = parser.add_mutually_exclusive_group()
    directions.add_argument("--directions", type=Path, help="file of 20 values of +1/-1")
    directions.add_argument("--ask-directions", action="store_true")
    parser.add_argument("--out", type=Path, default=Path("amos_calibration.yaml"))
    parser.add_argument("--yes", action="store_true", help="do not wait for Enter (scripts)")
    options = parser.parse_args(sys.argv[1:] if argv is None else argv)

    bus = ServoBus(options.port, options.baud_rate, options.servo_ids, options.sensor_board_id)
    try:
        bus.open()
        bus.configure(options.servo_ids)  # torque off, and the state block it reads mapped
        if not options.yes:
            ask("torque is off: place the robot in the standing posture, then press Enter")
        counts = read_positions(bus)
        missing = [
            f"{joint} (servo {i})"
            for joint, i in zip(JOINT_NAMES, options.servo_ids)
            if i not in counts
        ]
        if missing:
            print(f"calibrate: no answer from {', '.join(missing)}", file=sys.stderr)
            return 1
        if options.directions is not None:
            signs = _directions_file(options.directions)
        elif options.ask_directions:
            signs = ask_directions(bus, options.servo_ids, ask)
        else:
            signs = (1,) * JOINT_COUNT
        offsets = Calibration().offsets_for_standing([counts[i] for i in options.servo_ids])
        calibration = Calibration(ids=options.servo_ids, directions=signs, offsets_rad=offsets)
    except (PortLostError, RuntimeError, ValueError) as error:
        print(f"calibrate: {error}", file=sys.stderr)
        return 1
    finally:
        bus.close()
    options.out.write_text(params_text(calibration, options.port, options.baud_rate))
    print(f"calibrate: wrote {options.out} (use: --ros-args --params-file {options.out})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
