"""The servo bus's facts: the XM430-W350 control table, its units, and the sensor board's map.

One place for every address, size and unit that the bridge (``servo_bus``) and the emulator
(``emulator``) both use, so that the two cannot disagree (docs/hardware.md). Pure Python.

Addresses are those of the ROBOTIS X-series (XM430-W350) in Protocol 2.0; multi-byte items are
little-endian. EEPROM items can be written only while torque is off; RAM items (the Bus
Watchdog, the indirect map, the profile) are lost on a reboot or a power cycle.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class Item:
    """One control-table item: its address and size in bytes."""

    address: int
    size: int


# --- EEPROM ----------------------------------------------------------------------------------
MODEL_NUMBER = Item(0, 2)
FIRMWARE_VERSION = Item(6, 1)
ID = Item(7, 1)
BAUD_RATE = Item(8, 1)
RETURN_DELAY_TIME = Item(9, 1)  # units of 2 us; factory default 250 (500 us), set 0
OPERATING_MODE = Item(11, 1)
TEMPERATURE_LIMIT = Item(31, 1)  # deg C
MAX_VOLTAGE_LIMIT = Item(32, 2)  # 0.1 V
MIN_VOLTAGE_LIMIT = Item(34, 2)  # 0.1 V
MAX_POSITION_LIMIT = Item(48, 4)
MIN_POSITION_LIMIT = Item(52, 4)
SHUTDOWN = Item(63, 1)
#: Every address below this one is EEPROM.
EEPROM_END = 64

# --- RAM -------------------------------------------------------------------------------------
TORQUE_ENABLE = Item(64, 1)
LED = Item(65, 1)
HARDWARE_ERROR_STATUS = Item(70, 1)
BUS_WATCHDOG = Item(98, 1)  # units of 20 ms; 0 off; 0xFF once it tripped
PROFILE_VELOCITY = Item(112, 4)
GOAL_POSITION = Item(116, 4)
MOVING = Item(122, 1)
PRESENT_CURRENT = Item(126, 2)  # signed
PRESENT_VELOCITY = Item(128, 4)  # signed
PRESENT_POSITION = Item(132, 4)  # signed
PRESENT_INPUT_VOLTAGE = Item(144, 2)
PRESENT_TEMPERATURE = Item(146, 1)
INDIRECT_ADDRESS_1 = Item(168, 2)  # 20 of them, 168..207: each holds the address it mirrors
INDIRECT_DATA_1 = Item(224, 1)  # 20 of them, 224..243: the mirrored bytes
INDIRECT_COUNT = 20
#: Size of the whole control table the emulator keeps (bytes 0..CONTROL_TABLE_SIZE-1).
CONTROL_TABLE_SIZE = 256

MODEL_XM430_W350 = 1020
OPERATING_MODE_POSITION = 3
#: Factory default of Shutdown: overheating, electrical shock and overload turn torque off.
SHUTDOWN_DEFAULT = 0x34
#: What the Bus Watchdog reads after it tripped; goals are refused until 0 is written.
BUS_WATCHDOG_TRIPPED = 0xFF
BUS_WATCHDOG_UNIT_S = 0.020

# --- units -----------------------------------------------------------------------------------
COUNTS_PER_TURN = 4096
CENTRE_COUNTS = 2048
RAD_PER_COUNT = 2.0 * math.pi / COUNTS_PER_TURN
#: Present Velocity: 0.229 rev/min per unit.
RAD_S_PER_VELOCITY_UNIT = 0.229 * 2.0 * math.pi / 60.0
#: Present Current: 2.69 mA per unit.
AMPERE_PER_CURRENT_UNIT = 0.00269
VOLT_PER_VOLTAGE_UNIT = 0.1
#: Effort from current: the XM430-W350's stall torque over its stall current at 12 V
#: (4.1 N m / 2.3 A). An approximation: the real torque-current curve is not linear near stall.
TORQUE_CONSTANT_NM_PER_A = 4.1 / 2.3

# --- baud rates ------------------------------------------------------------------------------
#: The rates an X-series servo supports and dynamixel-sdk can set, with the servo's code for
#: its Baud Rate item (the servos also know 4.5 Mbps, which the SDK cannot open).
BAUD_RATE_CODES: dict[int, int] = {
    9_600: 0,
    57_600: 1,
    115_200: 2,
    1_000_000: 3,
    2_000_000: 4,
    3_000_000: 5,
    4_000_000: 6,
}
DEFAULT_BAUD_RATE = 1_000_000
#: Bits on the wire per byte: start, 8 data, stop.
BITS_PER_BYTE = 10

# --- errors ----------------------------------------------------------------------------------
#: Hardware Error Status bits (register 70).
HARDWARE_ERROR_BITS: dict[int, str] = {
    0: "input voltage",
    2: "overheating",
    3: "motor encoder",
    4: "electrical shock",
    5: "overload",
}
#: The alert bit of a status packet's error byte: the device has a hardware error.
STATUS_ALERT = 0x80
#: The low bits of a status packet's error byte (a number, not bits).
STATUS_ERRORS: dict[int, str] = {
    1: "result fail",
    2: "instruction error",
    3: "CRC error",
    4: "data range error",
    5: "data length error",
    6: "data limit error",
    7: "access error",
}


def hardware_error_names(status: int) -> list[str]:
    """The names of the bits set in a Hardware Error Status byte (unknown bits by number)."""
    return [HARDWARE_ERROR_BITS.get(bit, f"bit {bit}") for bit in range(8) if status & (1 << bit)]


# --- the sensor board ------------------------------------------------------------------------
#: The sensor board is a Protocol 2.0 device on the same bus (docs/hardware.md): a sample
#: counter, then the 20 values of ``sensors/raw`` as int16 in thousandths of their unit.
SENSOR_COUNTER = Item(126, 2)  # uint16, +1 per new sample, wraps
SENSOR_VALUES = Item(128, 40)  # 20 x int16, 128..167
SENSOR_COUNT = 20
SENSOR_SCALE = 1000.0
#: The block the bridge reads from the board each tick: counter and values, 126..167.
SENSOR_BLOCK = Item(SENSOR_COUNTER.address, SENSOR_COUNTER.size + SENSOR_VALUES.size)
#: Model number the emulated board answers a PING with (any number will do; the bridge does
#: not check it).
MODEL_SENSOR_BOARD = 0x5A01

# --- the block the bridge reads from every servo each tick -----------------------------------
#: The items the bridge reads each tick, in the order it maps them into the Indirect Data
#: block (one sync read of INDIRECT_BLOCK.size bytes per servo instead of two reads).
STATE_ITEMS: tuple[tuple[str, Item], ...] = (
    ("hardware_error", HARDWARE_ERROR_STATUS),
    ("watchdog", BUS_WATCHDOG),
    ("current", PRESENT_CURRENT),
    ("velocity", PRESENT_VELOCITY),
    ("position", PRESENT_POSITION),
    ("voltage", PRESENT_INPUT_VOLTAGE),
    ("temperature", PRESENT_TEMPERATURE),
)
#: Signed items (two's complement).
SIGNED_ITEMS = frozenset({"current", "velocity", "position"})
INDIRECT_BLOCK = Item(INDIRECT_DATA_1.address, sum(item.size for _, item in STATE_ITEMS))


def indirect_addresses() -> list[int]:
    """The address each Indirect Address slot must hold, slot by slot, for STATE_ITEMS."""
    return [item.address + k for _, item in STATE_ITEMS for k in range(item.size)]


def to_signed(value: int, size: int) -> int:
    """An unsigned little-endian integer of ``size`` bytes read as two's complement."""
    bits = 8 * size
    return value - (1 << bits) if value >= 1 << (bits - 1) else value


def to_unsigned(value: int, size: int) -> int:
    """``value`` (possibly negative) as the unsigned integer of ``size`` bytes that holds it."""
    return value & ((1 << (8 * size)) - 1)


def decode_state(block: bytes | bytearray) -> dict[str, int]:
    """The STATE_ITEMS of one servo from its indirect block (raw units, signs applied)."""
    if len(block) != INDIRECT_BLOCK.size:
        raise ValueError(f"a state block has {INDIRECT_BLOCK.size} bytes, got {len(block)}")
    values: dict[str, int] = {}
    start = 0
    for name, item in STATE_ITEMS:
        raw = int.from_bytes(block[start : start + item.size], "little")
        values[name] = to_signed(raw, item.size) if name in SIGNED_ITEMS else raw
        start += item.size
    return values


def decode_sensor_block(block: bytes | bytearray) -> tuple[int, list[float]]:
    """(sample counter, the 20 sensor values in their unit) from the board's block 126..167."""
    if len(block) != SENSOR_BLOCK.size:
        raise ValueError(f"the sensor block has {SENSOR_BLOCK.size} bytes, got {len(block)}")
    counter = int.from_bytes(block[0:2], "little")
    values = [
        to_signed(int.from_bytes(block[2 + 2 * i : 4 + 2 * i], "little"), 2) / SENSOR_SCALE
        for i in range(SENSOR_COUNT)
    ]
    return counter, values


def encode_sensor_values(values: list[float] | tuple[float, ...]) -> bytes:
    """The 20 sensor values as the board stores them (int16 thousandths, saturated)."""
    if len(values) != SENSOR_COUNT:
        raise ValueError(f"the board holds {SENSOR_COUNT} values, got {len(values)}")
    out = bytearray()
    for value in values:
        number = 0 if not math.isfinite(value) else round(value * SENSOR_SCALE)
        number = max(-32768, min(32767, number))
        out += to_unsigned(number, 2).to_bytes(2, "little")
    return bytes(out)
