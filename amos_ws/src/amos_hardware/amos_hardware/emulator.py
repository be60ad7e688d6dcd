"""An emulated Dynamixel Protocol 2.0 bus: XM430-W350 servos, the sensor board, wire timing.

Pure Python (no ROS, no PyBullet). :class:`BusEmulator` answers instruction packets
(``protocol.Packet``) with the bytes the devices would put on the wire and when; the pty
server in ``bus_emulator`` sends them. Devices keep a 256-byte control table laid out as in
``control_table``.

Modelling choices (docs/hardware.md, "bus emulator"):

* EEPROM (addresses < 64) is locked while Torque Enable is 1: access error (7). Writing a
  read-only item, or past the table, is an access error too; a refused write changes nothing.
* Bus Watchdog: when it holds 1..127 and no instruction including the servo arrived for
  value x 20 ms, it trips: it reads 0xFF, the goal becomes the present position (torque stays
  on, the servo holds still), Profile Velocity/Acceleration become 0, and the goal items (Goal
  PWM/Current/Velocity/Position) are read-only until 0 is written to the watchdog: a write to
  them answers data range error (4), as the e-Manual describes. A Goal Position outside the
  position limits answers data limit error (6).
* A hardware error (register 70) sets the alert bit 0x80 in every status packet of the
  device; bits that are also in Shutdown (63) turn torque off, and Torque Enable refuses 1
  (access error) until a REBOOT. A supply below Min Voltage Limit sets the input-voltage bit;
  it stays until a REBOOT (which sets it again if the supply is still out of range).
* REBOOT answers first, then clears register 70, turns torque off and resets the RAM items to
  their factory values (Bus Watchdog 0, Indirect Address k -> 224 + k - 1, i.e. each slot
  mirrors its own data byte as on a factory servo, profile 0, Goal Position := present).
* Torque Enable 0 -> 1 leaves Goal Position as it is (a real X-series servo then moves to the
  old goal): the bridge must write the goal before enabling torque.
* A read that fails (error != 0) still returns as many data bytes as asked (zeros), so that
  dynamixel_sdk's fixed-size decoding never indexes past a short packet.
* Motion (``ServoDevice.step``): first order towards the goal, time constant 0.05 s, speed
  capped at 6 rad/s (or the Profile Velocity when it is set); Present Current is proportional
  to the tracking error (4.6 A/rad, i.e. the 2.3 A stall current at 0.5 rad) with the error's
  sign, saturated at the stall current. Torque off: position and velocity stay as set.
* Silent devices hear nothing and answer nothing (like a cut cable: their watchdog trips). In
  a plain sync/bulk read the devices after a silent one still answer, each after the slot the
  silent one would have taken (real servos wait for their predecessor, then time out). In a
  fast sync/bulk read the chain stops at a silent device: the reply is cut short there (none
  at all if the first one is silent), which the SDK reports as a corrupt or missing packet.
* An instruction with a bad CRC addressed to one device is answered with CRC error (3).
* The devices' clock stops while the emulator's process does not run (:class:`StallLedger`):
  a real servo hears the bytes when the host sends them, the emulator only when it runs again,
  so without this a stalled emulator would trip watchdogs that real servos would not.
* Timing: every byte takes ``BITS_PER_BYTE`` bits at the bus baud rate; a device answers after
  the instruction has arrived, plus its Return Delay Time (register 9, x 2 us), plus its own
  bytes; in a sync/bulk read device k answers after devices 0..k-1. A device whose Baud Rate
  item differs from the bus's hears nothing. ``delay_replies`` holds every answer longer (a USB
  adapter's latency timer, a loaded host): time off the wire, so not in the statistics.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field

from amos_hardware import control_table as ct
from amos_hardware import protocol as p

#: Addresses a servo refuses to write (model, firmware, hardware error, measurements).
_SERVO_READ_ONLY = frozenset([*range(0, 7), ct.HARDWARE_ERROR_STATUS.address, *range(120, 148)])
#: The goal items the tripped Bus Watchdog makes read-only: Goal PWM, Current, Velocity (100..107)
#: and Goal Position (116..119).
_GOAL_ADDRESSES = frozenset([*range(100, 108), *range(116, 120)])
_INDIRECT_DATA = range(ct.INDIRECT_DATA_1.address, ct.INDIRECT_DATA_1.address + ct.INDIRECT_COUNT)

#: First-order servo: time constant (s), speed cap (rad/s).
SERVO_TIME_CONSTANT_S = 0.05
SERVO_MAX_SPEED_RAD_S = 6.0
#: Present Current per rad of tracking error, and its cap (the stall current).
SERVO_CURRENT_A_PER_RAD = 4.6
SERVO_STALL_CURRENT_A = 2.3
#: What an emulated servo reads for its temperature (deg C) and, at first, its supply (V).
SERVO_TEMPERATURE_C = 30
SUPPLY_VOLTS = 12.0
RETURN_DELAY_UNIT_S = 2e-6
FACTORY_RETURN_DELAY = 250


def _write_uint(table: bytearray, item: ct.Item, value: int) -> None:
    table[item.address : item.address + item.size] = ct.to_unsigned(value, item.size).to_bytes(
        item.size, "little"
    )


def _read_uint(table: bytearray | bytes, item: ct.Item) -> int:
    return int.from_bytes(table[item.address : item.address + item.size], "little")


class StallLedger:
    """The time the emulator's process was seen not running, from a heartbeat (``beat`` every
    ``period_s``): a gap between beats longer than ``threshold_s`` counts as a stall beyond
    it, and so does the gap since the last beat while it lasts. With no beat yet, no stall."""

    def __init__(self, period_s: float = 0.01, threshold_s: float = 0.03) -> None:
        if not 0.0 < period_s <= threshold_s:
            raise ValueError(f"need 0 < period_s <= threshold_s, got {period_s}, {threshold_s}")
        self.period_s = period_s
        self.threshold_s = threshold_s
        self.stalled_s = 0.0
        self._last_beat: float | None = None

    def beat(self, now: float) -> None:
        self.stalled_s += self._ongoing(now)
        self._last_beat = now if self._last_beat is None else max(self._last_beat, now)

    def device_time(self, now: float) -> float:
        """``now`` less every stall so far, the one in progress included (never goes back)."""
        return now - self.stalled_s - self._ongoing(now)

    def _ongoing(self, now: float) -> float:
        if self._last_beat is None:
            return 0.0
        return max(0.0, now - self._last_beat - self.threshold_s)


class Device:
    """A Protocol 2.0 device: a control table, PING, READ, WRITE, REBOOT.

    Subclasses set ``read_only`` / ``writable`` rules and the factory table.
    """

    model_number = 0
    firmware_version = 1

    def __init__(self, device_id: int, baud_code: int, return_delay: int) -> None:
        if not 0 <= device_id <= p.MAX_DEVICE_ID:
            raise ValueError(f"a device ID is 0..{p.MAX_DEVICE_ID}, got {device_id}")
        self.table = bytearray(ct.CONTROL_TABLE_SIZE)
        self._factory_table(device_id, baud_code, return_delay)
        self.silent = False
        self._last_heard = 0.0

    def _factory_table(self, device_id: int, baud_code: int, return_delay: int) -> None:
        _write_uint(self.table, ct.MODEL_NUMBER, self.model_number)
        _write_uint(self.table, ct.FIRMWARE_VERSION, self.firmware_version)
        _write_uint(self.table, ct.ID, device_id)
        _write_uint(self.table, ct.BAUD_RATE, baud_code)
        _write_uint(self.table, ct.RETURN_DELAY_TIME, return_delay)

    # --- items -----------------------------------------------------------------------------

    def get(self, item: ct.Item, signed: bool = False) -> int:
        """An item's value (unsigned unless ``signed``)."""
        value = _read_uint(self.table, item)
        return ct.to_signed(value, item.size) if signed else value

    def set(self, item: ct.Item, value: int) -> None:
        """Store an item's value directly (no write rules: the device's own doing)."""
        _write_uint(self.table, item, value)

    @property
    def device_id(self) -> int:
        return self.table[ct.ID.address]

    @property
    def return_delay_s(self) -> float:
        return self.table[ct.RETURN_DELAY_TIME.address] * RETURN_DELAY_UNIT_S

    @property
    def hardware_error(self) -> int:
        return 0

    def status_error(self, error: int) -> int:
        """The error byte of a status packet: ``error`` plus the alert bit if any hardware error."""
        return error | (ct.STATUS_ALERT if self.hardware_error else 0)

    def hears(self, baud_code: int) -> bool:
        """Whether the device receives the bus (not silenced, listening at its baud rate)."""
        return not self.silent and self.table[ct.BAUD_RATE.address] == baud_code

    # --- time ------------------------------------------------------------------------------

    def heard(self, now: float) -> None:
        """An instruction including this device arrived at ``now``."""
        self._last_heard = now

    def silent_for(self, now: float) -> float:
        """Seconds since the last instruction including this device."""
        return now - self._last_heard

    def update(self, now: float) -> None:
        """Bring time-driven items up to ``now`` (before the device handles anything)."""

    # --- instructions ----------------------------------------------------------------------

    def ping(self) -> bytes:
        """PING's data: model number (2 bytes) and firmware version."""
        return bytes(self.table[0:2]) + bytes((self.table[ct.FIRMWARE_VERSION.address],))

    def _physical(self, address: int) -> int:
        """Where a byte of the table really lives (indirect items redirect)."""
        return address

    def read(self, address: int, length: int) -> tuple[int, bytes]:
        """(error, data) of a READ; data always has ``length`` bytes (zeros on error)."""
        if length <= 0:
            return p.ERROR_DATA_LENGTH, b""
        if address + length > ct.CONTROL_TABLE_SIZE:
            return p.ERROR_ACCESS, bytes(length)
        table = self.table
        return p.ERROR_NONE, bytes(
            table[self._physical(a)] for a in range(address, address + length)
        )

    def write(self, address: int, data: bytes) -> int:
        """A WRITE; returns the status error (0: written; otherwise nothing changed)."""
        if not data:
            return p.ERROR_DATA_LENGTH
        if address + len(data) > ct.CONTROL_TABLE_SIZE:
            return p.ERROR_ACCESS
        trial = bytearray(self.table)
        touched: set[int] = set()
        for offset, byte in enumerate(data):
            target = self._physical(address + offset)
            trial[target] = byte
            touched.add(target)
        error = self._check_write(trial, touched)
        if error:
            return error
        before = bytes(self.table)
        self.table[:] = trial
        self._after_write(before, touched)
        return p.ERROR_NONE

    def _check_write(self, trial: bytearray, touched: set[int]) -> int:
        """The status error of a write that would make the table ``trial``."""
        if ct.ID.address in touched and trial[ct.ID.address] > p.MAX_DEVICE_ID:
            return p.ERROR_DATA_RANGE
        if ct.BAUD_RATE.address in touched and (
            trial[ct.BAUD_RATE.address] not in ct.BAUD_RATE_CODES.values()
        ):
            return p.ERROR_DATA_RANGE
        return p.ERROR_NONE

    def _after_write(self, before: bytes, touched: set[int]) -> None:
        """Side effects of an accepted write."""

    def reboot(self, now: float) -> None:
        """What REBOOT does once its status packet is sent."""


class ServoDevice(Device):
    """An XM430-W350 in position control mode, with a first-order motion model."""

    model_number = ct.MODEL_XM430_W350
    firmware_version = 48

    def __init__(
        self,
        device_id: int,
        baud_code: int = ct.BAUD_RATE_CODES[ct.DEFAULT_BAUD_RATE],
        return_delay: int = FACTORY_RETURN_DELAY,
    ) -> None:
        super().__init__(device_id, baud_code, return_delay)
        self._position = float(ct.CENTRE_COUNTS)
        self._ram_defaults()
        self.set(ct.PRESENT_INPUT_VOLTAGE, round(SUPPLY_VOLTS / ct.VOLT_PER_VOLTAGE_UNIT))
        self.set(ct.PRESENT_TEMPERATURE, SERVO_TEMPERATURE_C)
        self.set(ct.PRESENT_POSITION, ct.CENTRE_COUNTS)
        self.set(ct.GOAL_POSITION, ct.CENTRE_COUNTS)

    def _factory_table(self, device_id: int, baud_code: int, return_delay: int) -> None:
        super()._factory_table(device_id, baud_code, return_delay)
        table = self.table
        table[12] = 0xFF  # Secondary ID: none
        table[13] = 2  # Protocol Type: 2.0
        _write_uint(table, ct.Item(24, 4), 10)  # Moving Threshold (0.229 rpm)
        _write_uint(table, ct.OPERATING_MODE, ct.OPERATING_MODE_POSITION)
        _write_uint(table, ct.TEMPERATURE_LIMIT, 80)
        _write_uint(table, ct.MAX_VOLTAGE_LIMIT, 160)
        _write_uint(table, ct.MIN_VOLTAGE_LIMIT, 95)
        _write_uint(table, ct.Item(36, 2), 885)  # PWM Limit
        _write_uint(table, ct.Item(38, 2), 1193)  # Current Limit
        _write_uint(table, ct.Item(40, 4), 32767)  # Acceleration Limit
        _write_uint(table, ct.Item(44, 4), 200)  # Velocity Limit
        _write_uint(table, ct.MAX_POSITION_LIMIT, ct.COUNTS_PER_TURN - 1)
        _write_uint(table, ct.MIN_POSITION_LIMIT, 0)
        _write_uint(table, ct.SHUTDOWN, ct.SHUTDOWN_DEFAULT)

    def _ram_defaults(self) -> None:
        """The factory values of the RAM items (64..) that are not measurements."""
        table = self.table
        table[ct.EEPROM_END : 120] = bytes(120 - ct.EEPROM_END)
        table[168:244] = bytes(244 - 168)
        table[68] = 2  # Status Return Level: answer everything
        _write_uint(table, ct.Item(76, 2), 1920)  # Velocity I Gain
        _write_uint(table, ct.Item(78, 2), 100)  # Velocity P Gain
        _write_uint(table, ct.Item(84, 2), 800)  # Position P Gain
        _write_uint(table, ct.Item(100, 2), 885)  # Goal PWM
        _write_uint(table, ct.Item(102, 2), 1193)  # Goal Current
        for slot in range(ct.INDIRECT_COUNT):
            item = ct.Item(ct.INDIRECT_ADDRESS_1.address + 2 * slot, 2)
            _write_uint(table, item, ct.INDIRECT_DATA_1.address + slot)
        self.set(ct.GOAL_POSITION, round(self._position))
        self.set(ct.PRESENT_VELOCITY, 0)
        self.set(ct.PRESENT_CURRENT, 0)

    # --- state -----------------------------------------------------------------------------

    @property
    def torque_enabled(self) -> bool:
        return self.table[ct.TORQUE_ENABLE.address] == 1

    @property
    def hardware_error(self) -> int:
        return self.table[ct.HARDWARE_ERROR_STATUS.address]

    @property
    def watchdog_tripped(self) -> bool:
        return self.table[ct.BUS_WATCHDOG.address] == ct.BUS_WATCHDOG_TRIPPED

    @property
    def goal_position(self) -> int:
        return self.get(ct.GOAL_POSITION, signed=True)

    @property
    def present_position(self) -> int:
        return self.get(ct.PRESENT_POSITION, signed=True)

    def set_present_position(self, counts: float) -> None:
        """Move the shaft (tests, or the simulated physics); velocity and current unchanged."""
        self._position = float(counts)
        self.set(ct.PRESENT_POSITION, round(counts))

    def set_present_state(self, counts: float, velocity_units: int, current_units: int) -> None:
        """Position (counts), velocity (0.229 rpm units) and current (2.69 mA units) at once."""
        self.set_present_position(counts)
        self.set(ct.PRESENT_VELOCITY, velocity_units)
        self.set(ct.PRESENT_CURRENT, max(-32768, min(32767, current_units)))
        self._update_moving(velocity_units)

    def set_hardware_error(self, bits: int) -> None:
        """Register 70 := ``bits``; bits in Shutdown turn torque off."""
        self.table[ct.HARDWARE_ERROR_STATUS.address] = bits & 0xFF
        if bits & self.table[ct.SHUTDOWN.address]:
            self._torque_off()

    def set_voltage(self, volts: float) -> None:
        """The supply: Present Input Voltage, and the input-voltage error when out of limits."""
        self.set(ct.PRESENT_INPUT_VOLTAGE, max(0, round(volts / ct.VOLT_PER_VOLTAGE_UNIT)))
        self._check_voltage()

    def _check_voltage(self) -> None:
        voltage = self.get(ct.PRESENT_INPUT_VOLTAGE)
        if not self.get(ct.MIN_VOLTAGE_LIMIT) <= voltage <= self.get(ct.MAX_VOLTAGE_LIMIT):
            self.set_hardware_error(self.hardware_error | 1 << 0)

    def _torque_off(self) -> None:
        self.table[ct.TORQUE_ENABLE.address] = 0
        self.set(ct.PRESENT_VELOCITY, 0)
        self.set(ct.PRESENT_CURRENT, 0)
        self.table[ct.MOVING.address] = 0

    def _update_moving(self, velocity_units: int) -> None:
        threshold = self.get(ct.Item(24, 4))
        self.table[ct.MOVING.address] = 1 if abs(velocity_units) > threshold else 0

    # --- time ------------------------------------------------------------------------------

    def update(self, now: float) -> None:
        """Realtime Tick, and the Bus Watchdog: trips after value x 20 ms without an instruction."""
        self.set(ct.Item(120, 2), int(now * 1000.0) % 32768)
        watchdog = self.table[ct.BUS_WATCHDOG.address]
        if 0 < watchdog < ct.BUS_WATCHDOG_TRIPPED and (
            self.silent_for(now) > watchdog * ct.BUS_WATCHDOG_UNIT_S
        ):
            self.table[ct.BUS_WATCHDOG.address] = ct.BUS_WATCHDOG_TRIPPED
            self.set(ct.GOAL_POSITION, self.present_position)
            self.set(ct.Item(108, 4), 0)  # Profile Acceleration
            self.set(ct.PROFILE_VELOCITY, 0)

    def step(self, dt: float) -> None:
        """Advance the first-order motion by ``dt`` seconds (nothing moves with torque off)."""
        if dt <= 0:
            return
        if not self.torque_enabled:
            self.set(ct.PRESENT_VELOCITY, 0)
            self.set(ct.PRESENT_CURRENT, 0)
            self.table[ct.MOVING.address] = 0
            return
        error = self.goal_position - self._position
        max_speed = SERVO_MAX_SPEED_RAD_S / ct.RAD_PER_COUNT
        profile = self.get(ct.PROFILE_VELOCITY)
        if profile:
            max_speed = min(max_speed, profile * ct.RAD_S_PER_VELOCITY_UNIT / ct.RAD_PER_COUNT)
        move = error * (1.0 - math.exp(-dt / SERVO_TIME_CONSTANT_S))
        move = max(-max_speed * dt, min(max_speed * dt, move))
        self._position += move
        self.set(ct.PRESENT_POSITION, round(self._position))
        velocity_units = round(move / dt * ct.RAD_PER_COUNT / ct.RAD_S_PER_VELOCITY_UNIT)
        self.set(ct.PRESENT_VELOCITY, velocity_units)
        remaining_rad = (self.goal_position - self._position) * ct.RAD_PER_COUNT
        amperes = max(
            -SERVO_STALL_CURRENT_A,
            min(SERVO_STALL_CURRENT_A, SERVO_CURRENT_A_PER_RAD * remaining_rad),
        )
        self.set(ct.PRESENT_CURRENT, round(amperes / ct.AMPERE_PER_CURRENT_UNIT))
        self._update_moving(velocity_units)

    # --- instructions ----------------------------------------------------------------------

    def _physical(self, address: int) -> int:
        if address in _INDIRECT_DATA:
            slot = address - ct.INDIRECT_DATA_1.address
            target = _read_uint(self.table, ct.Item(ct.INDIRECT_ADDRESS_1.address + 2 * slot, 2))
            if target < ct.CONTROL_TABLE_SIZE and target not in _INDIRECT_DATA:
                return target
        return address

    def _check_write(self, trial: bytearray, touched: set[int]) -> int:
        if touched & _SERVO_READ_ONLY:
            return p.ERROR_ACCESS
        if self.torque_enabled and any(a < ct.EEPROM_END for a in touched):
            return p.ERROR_ACCESS
        error = super()._check_write(trial, touched)
        if error:
            return error
        if ct.TORQUE_ENABLE.address in touched:
            torque = trial[ct.TORQUE_ENABLE.address]
            if torque > 1:
                return p.ERROR_DATA_RANGE
            if torque == 1 and self.hardware_error & self.table[ct.SHUTDOWN.address]:
                return p.ERROR_ACCESS
        if ct.BUS_WATCHDOG.address in touched:
            watchdog = trial[ct.BUS_WATCHDOG.address]
            if watchdog > 127 or (self.watchdog_tripped and watchdog != 0):
                return p.ERROR_DATA_RANGE
        if touched & _GOAL_ADDRESSES and self.watchdog_tripped:
            still_tripped = trial[ct.BUS_WATCHDOG.address] == ct.BUS_WATCHDOG_TRIPPED
            if still_tripped:
                return p.ERROR_DATA_RANGE
        if touched & set(range(116, 120)):
            goal = ct.to_signed(_read_uint(trial, ct.GOAL_POSITION), 4)
            low = ct.to_signed(_read_uint(trial, ct.MIN_POSITION_LIMIT), 4)
            high = ct.to_signed(_read_uint(trial, ct.MAX_POSITION_LIMIT), 4)
            if not low <= goal <= high:
                return p.ERROR_DATA_LIMIT
        return p.ERROR_NONE

    def _after_write(self, before: bytes, touched: set[int]) -> None:
        if ct.TORQUE_ENABLE.address in touched and not self.torque_enabled:
            self._torque_off()

    def reboot(self, now: float) -> None:
        self.table[ct.HARDWARE_ERROR_STATUS.address] = 0
        self.table[ct.TORQUE_ENABLE.address] = 0
        self._ram_defaults()
        self._last_heard = now
        self._check_voltage()


class SensorBoardDevice(Device):
    """The sensor board: a uint16 sample counter at 126 and 20 int16 values at 128..167.

    The counter counts samples taken at ``sample_hz`` of wall time (the firmware samples at
    1 kHz, so every read sees a new count) unless frozen (stale sensors). Only ID, Baud Rate and
    Return Delay Time are writable (its own firmware answers at once: Return Delay 0).
    """

    model_number = ct.MODEL_SENSOR_BOARD
    _WRITABLE = frozenset((ct.ID.address, ct.BAUD_RATE.address, ct.RETURN_DELAY_TIME.address))

    def __init__(
        self,
        device_id: int = 100,
        baud_code: int = ct.BAUD_RATE_CODES[ct.DEFAULT_BAUD_RATE],
        sample_hz: float = 1000.0,
        now: float = 0.0,
    ) -> None:
        super().__init__(device_id, baud_code, 0)
        if not sample_hz > 0:
            raise ValueError(f"sample_hz must be > 0, got {sample_hz}")
        self.sample_hz = sample_hz
        self._start = now
        self._frozen_at: int | None = None
        self.set_values([0.0] * ct.SENSOR_COUNT)

    def set_values(self, values: Sequence[float]) -> None:
        """The 20 sensor values, in their unit (stored as int16 thousandths)."""
        start = ct.SENSOR_VALUES.address
        self.table[start : start + ct.SENSOR_VALUES.size] = ct.encode_sensor_values(tuple(values))

    def values(self) -> list[float]:
        """The 20 values the board holds, in their unit."""
        return ct.decode_sensor_block(bytes(self.table[126:168]))[1]

    def _count(self, now: float) -> int:
        return int((now - self._start) * self.sample_hz)

    def freeze(self, on: bool, now: float) -> None:
        """Stop (``on``) or restart the sample counter."""
        if on and self._frozen_at is None:
            self._frozen_at = self._count(now)
        elif not on and self._frozen_at is not None:
            self._start = now - self._frozen_at / self.sample_hz
            self._frozen_at = None

    @property
    def frozen(self) -> bool:
        return self._frozen_at is not None

    def update(self, now: float) -> None:
        count = self._frozen_at if self._frozen_at is not None else self._count(now)
        self.set(ct.SENSOR_COUNTER, count & 0xFFFF)

    def _check_write(self, trial: bytearray, touched: set[int]) -> int:
        if not touched <= self._WRITABLE:
            return p.ERROR_ACCESS
        return super()._check_write(trial, touched)

    def reboot(self, now: float) -> None:
        if self._frozen_at is None:
            self._start = now


@dataclass(frozen=True)
class Reply:
    """Bytes to put on the wire once ``delay_s`` has passed since the previous reply was sent
    (the first reply: since the instruction packet arrived)."""

    data: bytes
    delay_s: float
    #: The device answering (0xFE for a fast read's combined reply).
    device_id: int


@dataclass
class BusStats:
    """The emulator's own accounting of the bus."""

    instructions: int = 0
    corrupt_instructions: int = 0
    replies: int = 0
    bytes_in: int = 0
    bytes_out: int = 0
    #: Wire time of the last instruction and its replies: from the instruction's first byte on
    #: the wire to the last reply's last byte (seconds).
    last_transaction_s: float = 0.0
    #: Sum of every transaction's wire time.
    busy_s: float = 0.0
    by_instruction: dict[str, int] = field(default_factory=dict)


class BusEmulator:
    """Devices by ID on one bus; :meth:`handle` answers instruction packets.

    Thread-safe: every public method holds ``lock`` (the pty server, the physics thread and the
    fault hooks of a test run in different threads).
    """

    def __init__(
        self,
        servo_ids: Iterable[int] = range(1, 21),
        sensor_board_id: int | None = 100,
        baud_rate: int = ct.DEFAULT_BAUD_RATE,
        return_delay_us: float = FACTORY_RETURN_DELAY * 2.0,
        sample_hz: float = 1000.0,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        if baud_rate not in ct.BAUD_RATE_CODES:
            raise ValueError(f"baud rate {baud_rate} is not one of {sorted(ct.BAUD_RATE_CODES)}")
        return_delay = round(return_delay_us / (RETURN_DELAY_UNIT_S * 1e6))
        if not 0 <= return_delay <= 254:
            raise ValueError(f"return delay must be 0..508 us, got {return_delay_us}")
        self.baud_rate = baud_rate
        self.baud_code = ct.BAUD_RATE_CODES[baud_rate]
        self.clock = clock
        #: Fed by the pty server's heartbeat; the devices' time is ``clock()`` less its stalls.
        self.stalls = StallLedger()
        #: Called with a line for each Bus Watchdog that trips (the executable prints it).
        self.report: Callable[[str], None] = lambda _line: None
        self.lock = threading.RLock()
        self.stats = BusStats()
        self.devices: dict[int, Device] = {}
        now = clock()
        for servo_id in servo_ids:
            servo = ServoDevice(servo_id, self.baud_code, return_delay)
            servo.heard(now)
            self._add(servo)
        self.sensor_board: SensorBoardDevice | None = None
        if sensor_board_id is not None:
            self.sensor_board = SensorBoardDevice(sensor_board_id, self.baud_code, sample_hz, now)
            self._add(self.sensor_board)
        self._corrupt_count = 0
        self._corrupt_id: int | None = None
        self._reply_delay_s = 0.0
        #: Set by every sync write of Goal Position: the simulated physics steps on it.
        self.goals_written = threading.Event()

    def _add(self, device: Device) -> None:
        if device.device_id in self.devices:
            raise ValueError(f"two devices with ID {device.device_id}")
        self.devices[device.device_id] = device

    # --- access ----------------------------------------------------------------------------

    @property
    def servos(self) -> dict[int, ServoDevice]:
        """The servos by ID, in ascending ID order."""
        return {i: d for i, d in sorted(self.devices.items()) if isinstance(d, ServoDevice)}

    def servo(self, device_id: int) -> ServoDevice:
        device = self.devices[device_id]
        if not isinstance(device, ServoDevice):
            raise KeyError(f"device {device_id} is not a servo")
        return device

    def wire_time_s(self, byte_count: int) -> float:
        """Seconds ``byte_count`` bytes take on this bus."""
        return p.wire_time_s(byte_count, self.baud_rate)

    def step(self, dt: float) -> None:
        """Advance every servo's first-order motion by ``dt`` and check the watchdogs."""
        with self.lock:
            self.tick()
            for servo in self.servos.values():
                servo.step(dt)

    def tick(self, now: float | None = None) -> None:
        """Bring every device's time-driven items (watchdog, counters) up to ``now``."""
        with self.lock:
            self._update_devices(self.clock() if now is None else now)

    def beat(self, now: float | None = None) -> None:
        """The heartbeat of the process serving the bus (see :class:`StallLedger`)."""
        with self.lock:
            self.stalls.beat(self.clock() if now is None else now)

    def _update_devices(self, now: float) -> float:
        """Every device brought up to ``now``; returns the devices' time at ``now``."""
        device_time = self.stalls.device_time(now)
        for device in self.devices.values():
            tripped = isinstance(device, ServoDevice) and device.watchdog_tripped
            device.update(device_time)
            if isinstance(device, ServoDevice) and device.watchdog_tripped and not tripped:
                self.report(
                    f"servo {device.device_id}: Bus Watchdog tripped, "
                    f"{device.silent_for(device_time):.3f} s without an instruction"
                )
        return device_time

    # --- fault hooks -----------------------------------------------------------------------

    def silence(self, device_id: int, on: bool = True) -> None:
        """Make a device hear and answer nothing (``on``), or bring it back."""
        with self.lock:
            self.devices[device_id].silent = on

    def corrupt_replies(self, count: int, device_id: int | None = None) -> None:
        """Flip a CRC byte of the next ``count`` replies (of ``device_id`` only, if given)."""
        with self.lock:
            self._corrupt_count = max(0, int(count))
            self._corrupt_id = device_id

    def delay_replies(self, seconds: float) -> None:
        """Hold every answer for ``seconds`` more before its first byte reaches the host, as a
        USB adapter's latency timer (an FTDI's is 16 ms from the factory) or a loaded host does;
        0 ends it."""
        if not seconds >= 0.0:
            raise ValueError(f"a reply delay must be >= 0 s, got {seconds}")
        with self.lock:
            self._reply_delay_s = float(seconds)

    def set_hardware_error(self, device_id: int, bits: int) -> None:
        """Register 70 of a servo := ``bits`` (those in its Shutdown turn torque off)."""
        with self.lock:
            self.servo(device_id).set_hardware_error(bits)

    def set_voltage(self, device_id: int, volts: float) -> None:
        """A servo's supply; out of its limits sets the input-voltage hardware error bit."""
        with self.lock:
            self.servo(device_id).set_voltage(volts)

    def freeze_sensors(self, on: bool = True) -> None:
        """Stop (``on``) or restart the sensor board's sample counter (stale sensors)."""
        with self.lock:
            if self.sensor_board is None:
                raise KeyError("this bus has no sensor board")
            self.sensor_board.freeze(on, self.stalls.device_time(self.clock()))

    # --- the bus ---------------------------------------------------------------------------

    def handle(self, packet: p.Packet | p.CorruptPacket, now: float | None = None) -> list[Reply]:
        """The replies to one received instruction packet, each with the delay it must wait."""
        with self.lock:
            now = self._update_devices(self.clock() if now is None else now)
            stats = self.stats
            stats.bytes_in += len(packet.raw)
            instruction_s = self.wire_time_s(len(packet.raw))
            if isinstance(packet, p.CorruptPacket):
                stats.corrupt_instructions += 1
                replies = self._crc_error(packet, now)
            else:
                stats.instructions += 1
                stats.by_instruction[packet.name] = stats.by_instruction.get(packet.name, 0) + 1
                replies = self._dispatch(packet, now)
            if replies:
                first = replies[0]
                replies[0] = Reply(first.data, first.delay_s + instruction_s, first.device_id)
            replies = [self._maybe_corrupt(reply) for reply in replies]
            stats.replies += len(replies)
            stats.bytes_out += sum(len(r.data) for r in replies)
            # The first reply's delay already holds the instruction's own wire time.
            stats.last_transaction_s = sum(r.delay_s for r in replies) if replies else instruction_s
            stats.busy_s += stats.last_transaction_s
            if replies and self._reply_delay_s:  # time off the wire: not in the bus's statistics
                first = replies[0]
                replies[0] = Reply(first.data, first.delay_s + self._reply_delay_s, first.device_id)
            return replies

    def _maybe_corrupt(self, reply: Reply) -> Reply:
        if self._corrupt_count <= 0:
            return reply
        if self._corrupt_id is not None and reply.device_id not in (
            self._corrupt_id,
            p.BROADCAST_ID,
        ):
            return reply
        self._corrupt_count -= 1
        data = bytearray(reply.data)
        data[-1] ^= 0xFF
        return Reply(bytes(data), reply.delay_s, reply.device_id)

    def _listener(self, device_id: int) -> Device | None:
        """The device with this ID if it can hear the bus."""
        device = self.devices.get(device_id)
        return device if device is not None and device.hears(self.baud_code) else None

    def _status(self, device: Device, error: int, data: bytes = b"") -> Reply:
        """A device's status packet, delayed by its Return Delay Time and its own bytes."""
        raw = p.build_status(device.device_id, device.status_error(error), data)
        return Reply(raw, device.return_delay_s + self.wire_time_s(len(raw)), device.device_id)

    def _crc_error(self, packet: p.CorruptPacket, now: float) -> list[Reply]:
        device = self._listener(packet.device_id)
        if device is None:
            return []
        device.heard(now)
        return [self._status(device, p.ERROR_CRC)]

    def _dispatch(self, packet: p.Packet, now: float) -> list[Reply]:
        instruction, params = packet.instruction, packet.params
        if packet.device_id == p.BROADCAST_ID:
            return self._broadcast(instruction, params, now)
        device = self._listener(packet.device_id)
        if device is None:
            return []
        device.heard(now)
        if instruction == p.INST_PING:
            return [self._status(device, p.ERROR_NONE, device.ping())]
        if instruction == p.INST_READ:
            if len(params) != 4:
                return [self._status(device, p.ERROR_DATA_LENGTH)]
            address, length = _word(params, 0), _word(params, 2)
            error, data = device.read(address, length)
            return [self._status(device, error, data)]
        if instruction == p.INST_WRITE:
            if len(params) < 3:
                return [self._status(device, p.ERROR_DATA_LENGTH)]
            old_id = device.device_id
            error = device.write(_word(params, 0), params[2:])
            reply = self._status(device, error)
            self._rekey(old_id, device)
            return [reply]
        if instruction == p.INST_REBOOT:
            reply = self._status(device, p.ERROR_NONE)
            device.reboot(now)
            return [reply]
        return [self._status(device, p.ERROR_INSTRUCTION)]

    def _rekey(self, old_id: int, device: Device) -> None:
        """Follow a device whose ID item was written (refused if the new ID is taken)."""
        new_id = device.device_id
        if new_id == old_id:
            return
        if new_id in self.devices:
            device.table[ct.ID.address] = old_id
            return
        del self.devices[old_id]
        self.devices[new_id] = device

    def _broadcast(self, instruction: int, params: bytes, now: float) -> list[Reply]:
        if instruction == p.INST_PING:
            replies = []
            for device_id in sorted(self.devices):
                device = self._listener(device_id)
                if device is not None:
                    device.heard(now)
                    replies.append(self._status(device, p.ERROR_NONE, device.ping()))
            return replies
        if instruction == p.INST_WRITE and len(params) >= 3:
            for device_id in list(self.devices):
                device = self._listener(device_id)
                if device is not None:
                    device.heard(now)
                    device.write(_word(params, 0), params[2:])
                    self._rekey(device_id, device)
            return []
        if instruction == p.INST_REBOOT:
            for device_id in list(self.devices):
                device = self._listener(device_id)
                if device is not None:
                    device.heard(now)
                    device.reboot(now)
            return []
        if instruction in (p.INST_SYNC_READ, p.INST_FAST_SYNC_READ) and len(params) >= 5:
            address, length = _word(params, 0), _word(params, 2)
            requests = [(device_id, address, length) for device_id in params[4:]]
            if instruction == p.INST_SYNC_READ:
                return self._group_read(requests, now)
            return self._fast_read(requests, now)
        if instruction in (p.INST_BULK_READ, p.INST_FAST_BULK_READ) and len(params) % 5 == 0:
            requests = [
                (params[i], _word(params, i + 1), _word(params, i + 3))
                for i in range(0, len(params), 5)
            ]
            if instruction == p.INST_BULK_READ:
                return self._group_read(requests, now)
            return self._fast_read(requests, now)
        if instruction == p.INST_SYNC_WRITE and len(params) >= 4:
            address, length = _word(params, 0), _word(params, 2)
            body = params[4:]
            if length == 0 or len(body) % (length + 1):
                return []
            for i in range(0, len(body), length + 1):
                self._group_write(body[i], address, body[i + 1 : i + 1 + length], now)
            if address == ct.GOAL_POSITION.address:
                self.goals_written.set()
            return []
        if instruction == p.INST_BULK_WRITE:
            i = 0
            while i + 5 <= len(params):
                device_id, address, length = params[i], _word(params, i + 1), _word(params, i + 3)
                self._group_write(device_id, address, params[i + 5 : i + 5 + length], now)
                i += 5 + length
            return []
        return []

    def _group_write(self, device_id: int, address: int, data: bytes, now: float) -> None:
        device = self._listener(device_id)
        if device is not None:
            device.heard(now)
            device.write(address, data)
            self._rekey(device_id, device)

    def _group_read(self, requests: list[tuple[int, int, int]], now: float) -> list[Reply]:
        """Sync/bulk read: one status packet per device, in turn; a silent device's slot is
        waited out by the next one."""
        replies: list[Reply] = []
        carried = 0.0
        for device_id, address, length in requests:
            device = self._listener(device_id)
            if device is None:
                known = self.devices.get(device_id)
                delay = known.return_delay_s if known is not None else 0.0
                carried += delay + self.wire_time_s(p.FRAMING_BYTES + 2 + length)
                continue
            device.heard(now)
            error, data = device.read(address, length)
            reply = self._status(device, error, data)
            replies.append(Reply(reply.data, reply.delay_s + carried, reply.device_id))
            carried = 0.0
        return replies

    def _fast_read(self, requests: list[tuple[int, int, int]], now: float) -> list[Reply]:
        """Fast sync/bulk read: one status packet written by the devices in turn, cut short at
        the first silent device."""
        packet = p.fast_status_prefix(sum(length for _, _, length in requests), len(requests))
        delay = self.wire_time_s(len(packet))
        answered = 0
        for device_id, address, length in requests:
            device = self._listener(device_id)
            if device is None:
                break
            device.heard(now)
            error, data = device.read(address, length)
            part = p.fast_status_part(packet, device.status_error(error), device_id, data)
            packet += part
            delay += device.return_delay_s + self.wire_time_s(len(part))
            answered += 1
        # The devices after a silent one still hear the instruction (watchdog).
        for device_id, _, _ in requests[answered + 1 :]:
            device = self._listener(device_id)
            if device is not None:
                device.heard(now)
        if answered == 0:
            return []
        return [Reply(packet, delay, p.BROADCAST_ID)]


def _word(data: bytes, offset: int) -> int:
    return data[offset] | (data[offset + 1] << 8)
