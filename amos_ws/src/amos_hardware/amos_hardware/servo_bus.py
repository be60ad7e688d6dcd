"""The servo bus through dynamixel-sdk: set-up, one read of every servo and of the sensor board
per tick, the goal write, torque, the Bus Watchdog and reboots. No rclpy.

What it handles of the SDK (docs/hardware.md, "The bus"):

- one silent servo fails a whole (fast) sync read and the SDK then reports 0 for every servo:
  a failed group read is never decoded; the servos are read one by one instead, and the silent
  ones are left out of the group until they answer again (one probe per tick);
- group reads drop the status packets' alert bit: Hardware Error Status is part of the block
  read from each servo (through the Indirect Address map), so it is read explicitly each tick;
- the SDK times replies out with its ``LATENCY_TIMER`` constant (16 ms, a 34 ms timeout): set to
  2 ms here, a 6 ms timeout (the USB adapter's own latency timer must be 1 ms); and it polls
  the port without blocking, which costs a core while it waits: the port here blocks for up to
  ``READ_BLOCK_S`` per read;
- a port that vanished raises and stays "busy": :class:`PortLostError` is raised, and the bus is
  opened anew with a new port object;
- the SDK is not thread-safe: call everything from one thread.
"""

from __future__ import annotations

import os
import termios
import time
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import dynamixel_sdk
from dynamixel_sdk import port_handler as sdk_port

from amos_hardware.control_table import (
    BAUD_RATE_CODES,
    BUS_WATCHDOG,
    BUS_WATCHDOG_UNIT_S,
    GOAL_POSITION,
    HARDWARE_ERROR_STATUS,
    INDIRECT_ADDRESS_1,
    INDIRECT_BLOCK,
    OPERATING_MODE,
    OPERATING_MODE_POSITION,
    PRESENT_POSITION,
    RETURN_DELAY_TIME,
    SENSOR_BLOCK,
    STATUS_ALERT,
    TORQUE_ENABLE,
    Item,
    decode_sensor_block,
    decode_state,
    indirect_addresses,
    to_signed,
    to_unsigned,
)

PROTOCOL_VERSION = 2.0
#: dynamixel-sdk's reply timeout is 2 x its LATENCY_TIMER (ms) + 2 ms + the bytes' time. 2 ms:
#: a silent servo costs 6 ms a tick; with 1 ms (4 ms) about 1 % of the emulator's good replies
#: came too late on a loaded 2-core machine.
SDK_LATENCY_TIMER_MS = 2
#: Longest a single read of the port blocks (s); the SDK's own timeout decides when to give up.
READ_BLOCK_S = 0.002
#: Fast sync reads that fail in a row before the bus falls back to plain sync reads.
FAST_READ_FAILURES_BEFORE_FALLBACK = 3
#: A servo silent for this long (s) is read on its own once in a while instead of in every
#: group read (where each of its timeouts would fail the group and cost the tick a fall-back).
LEFT_OUT_AFTER_SILENT_S = 1.0
#: Tries of one set-up read or write before the servo counts as not answering.
INSTRUCTION_ATTEMPTS = 3
#: How long a rebooted servo may take to answer again (s).
REBOOT_ANSWER_S = 2.0

#: Where Linux shows each USB-serial adapter (ttyUSB*), its ``latency_timer`` (ms) among them.
USB_SERIAL_SYSFS = Path("/sys/bus/usb-serial/devices")
#: Longest USB latency timer (ms) the bridge takes without a warning (docs/hardware.md: 1 ms).
ADAPTER_LATENCY_TIMER_MAX_MS = 1

#: What a vanished port raises through pyserial: SerialException (an OSError), or termios.error
#: from the flush the SDK does before each packet.
PORT_ERRORS = (OSError, termios.error)

COMM_SUCCESS = dynamixel_sdk.COMM_SUCCESS
COMM_RX_CORRUPT = dynamixel_sdk.COMM_RX_CORRUPT


class PortLostError(Exception):
    """The port raised (the adapter was unplugged, the device vanished): open the bus again."""


class ServoRefusedError(Exception):
    """A servo did not answer an instruction, or refused it (the message says which)."""


@dataclass(frozen=True)
class ServoState:
    """One servo's block, in its raw units (control_table.STATE_ITEMS)."""

    position: int
    velocity: int
    current: int
    voltage: int
    temperature: int
    hardware_error: int
    #: Bus Watchdog: 0 off, its period in 20 ms units while armed, 0xFF once it tripped.
    watchdog: int = 0
    #: The status packet carried the alert bit (only known for a servo read on its own).
    alert: bool = False


@dataclass
class ServoRead:
    """What one tick's read of the servos gave."""

    states: dict[int, ServoState] = field(default_factory=dict)
    #: IDs that did not answer this tick.
    silent: set[int] = field(default_factory=set)
    #: Replies that arrived corrupt (bad CRC, truncated), retried or not.
    corrupt: int = 0
    #: Seconds the read took on the wall clock.
    duration_s: float = 0.0


def latency_timer_file(port: str) -> Path:
    """Where Linux shows the latency timer of the USB-serial adapter behind ``port``
    (``/dev/ttyUSB0``, or a link to it such as ``/dev/serial/by-id/...``)."""
    return USB_SERIAL_SYSFS / os.path.basename(os.path.realpath(port)) / "latency_timer"


def slow_adapter_advice(port: str) -> str | None:
    """What to do when the adapter behind ``port`` holds received bytes longer than
    ADAPTER_LATENCY_TIMER_MAX_MS before the host sees them; None when it does not, or when the
    kernel shows no latency timer for it (a pty, a CDC-ACM board, not Linux)."""
    path = latency_timer_file(port)
    try:
        latency_ms = int(path.read_text().strip())
    except (OSError, ValueError):
        return None
    if latency_ms <= ADAPTER_LATENCY_TIMER_MAX_MS:
        return None
    timeout_ms = 2 * SDK_LATENCY_TIMER_MS + 2
    return (
        f"the USB adapter holds every reply for {latency_ms} ms (its latency timer): the bus is "
        f"slow, and past the {timeout_ms} ms the bridge waits for a reply the servos seem "
        f"silent; set it to {ADAPTER_LATENCY_TIMER_MAX_MS} ms: "
        f"echo {ADAPTER_LATENCY_TIMER_MAX_MS} | sudo tee {path}"
    )


class _BlockingPort(dynamixel_sdk.PortHandler):
    """dynamixel-sdk's port, but each read waits for its bytes for up to READ_BLOCK_S instead of
    returning at once (the SDK loops on reads until its own timeout: a busy wait otherwise)."""

    def setupPort(self, cflag_baud: int) -> bool:  # noqa: N802 (the SDK's name)
        ready = super().setupPort(cflag_baud)
        self.ser.timeout = READ_BLOCK_S
        return ready


class ServoBus:
    """The servos ``servo_ids`` and the sensor board ``sensor_board_id`` on ``port``."""

    def __init__(
        self, port: str, baud_rate: int, servo_ids: Sequence[int], sensor_board_id: int
    ) -> None:
        if baud_rate not in BAUD_RATE_CODES:
            raise ValueError(
                f"baud rate {baud_rate} is not one the servos and the SDK share: "
                f"{', '.join(str(b) for b in BAUD_RATE_CODES)}"
            )
        sdk_port.LATENCY_TIMER = SDK_LATENCY_TIMER_MS
        self.port_name = port
        self.baud_rate = baud_rate
        self.servo_ids = tuple(servo_ids)
        self.sensor_board_id = sensor_board_id
        self._packets = dynamixel_sdk.PacketHandler(PROTOCOL_VERSION)
        self._port: _BlockingPort | None = None
        self._group: dynamixel_sdk.GroupSyncRead | None = None
        self._grouped: tuple[int, ...] = ()
        self._fast_failures = 0
        self._probe_next = 0
        self._silent_since: dict[int, float] = {}
        self._not_set_up: set[int] = set()

    # --- the port ------------------------------------------------------------------------
    @property
    def is_open(self) -> bool:
        return self._port is not None

    def open(self) -> None:
        """Open the port at the baud rate; PortLostError when it cannot be opened."""
        self.close()
        self._silent_since.clear()
        self._not_set_up.clear()
        port = _BlockingPort(self.port_name)
        try:
            opened = port.openPort() and port.setBaudRate(self.baud_rate)
        except PORT_ERRORS as error:
            raise PortLostError(f"cannot open {self.port_name}: {error}") from None
        if not opened:
            raise PortLostError(f"cannot open {self.port_name} at {self.baud_rate} baud")
        self._port = port
        self._fast_failures = 0
        self.regroup(self.servo_ids)

    def close(self) -> None:
        port, self._port = self._port, None
        self._group = None
        if port is not None and port.ser is not None:
            try:
                port.closePort()
            except PORT_ERRORS:
                pass  # the device is gone already

    def _call(self, function, *args):
        """Call an SDK function on the open port; PortLostError (the port closed) if it raises."""
        if self._port is None:
            raise PortLostError("the port is not open")
        try:
            return function(self._port, *args)
        except PORT_ERRORS as error:
            self.close()
            raise PortLostError(f"{self.port_name}: {error}") from None

    def _port_busy(self) -> None:
        # An SDK call interrupted half way leaves the port marked busy for good.
        if self._port is not None:
            self._port.is_using = False

    # --- set-up ----------------------------------------------------------------------------
    def ping(self, dxl_id: int) -> int | None:
        """The model number of ``dxl_id``, or None when it does not answer."""
        model, result, _error = self._call(self._packets.ping, dxl_id)
        self._port_busy()
        return model if result == COMM_SUCCESS else None

    def configure(self, ids: Iterable[int]) -> list[str]:
        """Torque off and the set-up of each servo in ``ids``: Return Delay Time 0 and position
        mode (EEPROM, written only where they differ), the Indirect Address map of the state
        block, the Bus Watchdog off. Returns the problems met (one line per servo).

        A servo whose set-up failed is not read (its state block would not be the one mapped:
        its readings would be made up) until a later set-up succeeds: :meth:`read_servos` tries
        one such servo again each tick."""
        problems = []
        for dxl_id in ids:
            try:
                self._set_up(dxl_id)
            except ServoRefusedError as error:
                self._not_set_up.add(dxl_id)
                problems.append(str(error))
            else:
                self._not_set_up.discard(dxl_id)
        self.regroup(self._grouped or self.servo_ids)
        return problems

    def _set_up(self, dxl_id: int) -> None:
        self._write(dxl_id, TORQUE_ENABLE, 0)
        self._write_if_differs(dxl_id, RETURN_DELAY_TIME, 0)
        self._write_if_differs(dxl_id, OPERATING_MODE, OPERATING_MODE_POSITION)
        for slot, address in enumerate(indirect_addresses()):
            target = INDIRECT_ADDRESS_1.address + INDIRECT_ADDRESS_1.size * slot
            self._write(dxl_id, Item(target, 2), address)
        self._write(dxl_id, BUS_WATCHDOG, 0)

    @property
    def not_set_up(self) -> set[int]:
        """Servos whose set-up failed: they are not read until it succeeds."""
        return set(self._not_set_up)

    def _write(self, dxl_id: int, item: Item, value: int) -> None:
        """Write ``value`` and wait for the servo's answer (up to INSTRUCTION_ATTEMPTS tries)."""
        writers = {
            1: self._packets.write1ByteTxRx,
            2: self._packets.write2ByteTxRx,
            4: self._packets.write4ByteTxRx,
        }
        for _attempt in range(INSTRUCTION_ATTEMPTS):
            result, error = self._call(writers[item.size], dxl_id, item.address, value)
            self._port_busy()
            if result == COMM_SUCCESS:
                break
        if result != COMM_SUCCESS:
            raise ServoRefusedError(
                f"servo {dxl_id}: writing address {item.address} failed "
                f"({self._packets.getTxRxResult(result)})"
            )
        if error & ~STATUS_ALERT:
            raise ServoRefusedError(
                f"servo {dxl_id}: writing address {item.address} refused "
                f"({self._packets.getRxPacketError(error)})"
            )

    def _read(self, dxl_id: int, item: Item) -> int:
        """Read one item of one servo (up to INSTRUCTION_ATTEMPTS tries)."""
        for _attempt in range(INSTRUCTION_ATTEMPTS):
            data, result, _error = self._call(
                self._packets.readTxRx, dxl_id, item.address, item.size
            )
            self._port_busy()
            if result == COMM_SUCCESS:
                return int.from_bytes(bytes(data), "little")
        raise ServoRefusedError(
            f"servo {dxl_id}: reading address {item.address} failed "
            f"({self._packets.getTxRxResult(result)})"
        )

    def _write_if_differs(self, dxl_id: int, item: Item, value: int) -> None:
        if self._read(dxl_id, item) != value:
            self._write(dxl_id, item, value)

    # --- each tick -------------------------------------------------------------------------
    def regroup(self, ids: Iterable[int]) -> None:
        """Read ``ids`` with one group read from now on (the others one by one, as probes)."""
        wanted = tuple(i for i in self.servo_ids if i in set(ids) and i not in self._not_set_up)
        if wanted == self._grouped and self._group is not None:
            return
        self._grouped = wanted
        if self._port is None:
            self._group = None
            return
        group = dynamixel_sdk.GroupSyncRead(
            self._port, self._packets, INDIRECT_BLOCK.address, INDIRECT_BLOCK.size
        )
        for dxl_id in wanted:
            group.addParam(dxl_id)
        self._group = group

    def read_servos(self, time_left_s: float) -> ServoRead:
        """Read every servo's state block: one group read of the answering servos (fast sync
        read, falling back to sync read), retried once on a corrupt reply while ``time_left_s``
        allows; on failure each servo on its own; and one probe of a servo that was silent."""
        started = time.perf_counter()
        read = ServoRead()
        if self._grouped and not self._group_read(read, started, time_left_s):
            for dxl_id in self._grouped:
                self._single_read(dxl_id, read)
        if self._not_set_up:  # one set-up again per tick; it is read from the next on
            retry = sorted(self._not_set_up)[self._probe_next % len(self._not_set_up)]
            self.configure([retry])
        outside = [
            i for i in self.servo_ids if i not in self._grouped and i not in self._not_set_up
        ]
        if outside:
            probe = outside[self._probe_next % len(outside)]
            self._probe_next += 1
            self._single_read(probe, read)
        read.silent |= (set(outside) - set(read.states)) | self._not_set_up
        now = time.monotonic()
        for dxl_id in self.servo_ids:
            if dxl_id in read.silent:
                self._silent_since.setdefault(dxl_id, now)
            else:
                self._silent_since.pop(dxl_id, None)
        # A servo that missed a reply or two stays in the group read (and so in every goal
        # write, which keeps its Bus Watchdog fed); one silent for longer is left out of it.
        self.regroup(
            [
                i
                for i in self.servo_ids
                if now - self._silent_since.get(i, now) < LEFT_OUT_AFTER_SILENT_S
            ]
        )
        read.duration_s = time.perf_counter() - started
        return read

    def _group_read(self, read: ServoRead, started: float, time_left_s: float) -> bool:
        for attempt in range(2):
            result = self._group_once()
            if result == COMM_SUCCESS:
                for dxl_id in self._grouped:
                    block = bytes(self._group.data_dict[dxl_id])
                    read.states[dxl_id] = _state_of(decode_state(block))
                return True
            if result == COMM_RX_CORRUPT:
                read.corrupt += 1
            elapsed = time.perf_counter() - started
            if attempt == 0 and (result != COMM_RX_CORRUPT or elapsed > time_left_s / 2):
                return False
        return False

    def _group_once(self) -> int:
        group = self._group
        if self._fast_failures < FAST_READ_FAILURES_BEFORE_FALLBACK:
            result = self._call(lambda _port: _malformed_as_corrupt(group.fastSyncRead))
            self._port_busy()
            if result == COMM_SUCCESS:
                self._fast_failures = 0
                return result
            self._fast_failures += 1
        result = self._call(lambda _port: group.txRxPacket())
        self._port_busy()
        return result

    def _single_read(self, dxl_id: int, read: ServoRead) -> None:
        for _attempt in range(2):
            data, result, error = self._call(
                self._packets.readTxRx, dxl_id, INDIRECT_BLOCK.address, INDIRECT_BLOCK.size
            )
            self._port_busy()
            if result == COMM_SUCCESS:
                state = _state_of(decode_state(bytes(data)), alert=bool(error & STATUS_ALERT))
                read.states[dxl_id] = state
                read.silent.discard(dxl_id)
                return
            if result != COMM_RX_CORRUPT:
                break
            read.corrupt += 1
        read.silent.add(dxl_id)

    def read_sensors(self) -> tuple[int, list[float]] | None:
        """(sample counter, the 20 values of ``sensors/raw``) from the board, None if it did
        not answer (or answered corrupt twice)."""
        for _attempt in range(2):
            data, result, _error = self._call(
                self._packets.readTxRx,
                self.sensor_board_id,
                SENSOR_BLOCK.address,
                SENSOR_BLOCK.size,
            )
            self._port_busy()
            if result == COMM_SUCCESS:
                return decode_sensor_block(bytes(data))
            if result != COMM_RX_CORRUPT:
                return None
        return None

    def write_goals(self, goals: dict[int, int]) -> None:
        """One sync write of Goal Position (counts) to the servos in ``goals``."""
        self._sync_write(GOAL_POSITION, goals)

    def _sync_write(self, item: Item, values: dict[int, int]) -> None:
        if not values:
            return
        writer = dynamixel_sdk.GroupSyncWrite(self._port, self._packets, item.address, item.size)
        for dxl_id, value in values.items():
            writer.addParam(
                dxl_id, list(to_unsigned(int(value), item.size).to_bytes(item.size, "little"))
            )
        self._call(lambda _port: writer.txPacket())
        self._port_busy()

    # --- torque, watchdog, reboot ---------------------------------------------------------
    def set_torque(self, ids: Sequence[int], on: bool) -> list[int]:
        """Torque on or off on ``ids`` at once (one sync write), then checked servo by servo
        and written again where it did not take. Returns the IDs still not in that state."""
        value = 1 if on else 0
        failed = list(ids)
        for _round in range(INSTRUCTION_ATTEMPTS):  # a reply missed once is not a failure
            self._sync_write(TORQUE_ENABLE, dict.fromkeys(failed, value))
            still = []
            for dxl_id in failed:
                try:
                    if self._read(dxl_id, TORQUE_ENABLE) != value:
                        self._write(dxl_id, TORQUE_ENABLE, value)
                except ServoRefusedError:
                    still.append(dxl_id)
            failed = still
            if not failed:
                break
        return failed

    def hold_present(self, ids: Sequence[int], states: dict[int, ServoState]) -> None:
        """Goal Position = Present Position on ``ids`` (before torque comes on: no jump)."""
        self._sync_write(GOAL_POSITION, {i: states[i].position for i in ids if i in states})

    def clear_watchdog(self, ids: Sequence[int]) -> None:
        """Bus Watchdog 0 on ``ids``: off, and a tripped one (0xFF) cleared."""
        self._sync_write(BUS_WATCHDOG, dict.fromkeys(ids, 0))

    def arm_watchdog(self, ids: Sequence[int], period_s: float) -> list[int]:
        """Arm the Bus Watchdog with ``period_s`` on ``ids``; returns the IDs that did not take it.

        All at once: one sync write, checked with one group read. A servo's countdown starts when
        it is armed and is fed only by instructions that include it, so armed one by one the
        first servos ran out while the last were still being written (20 round trips: 0.4 s
        with a 16 ms USB latency timer, and more than 0.3 s on a loaded host)."""
        units = max(1, min(127, round(period_s / BUS_WATCHDOG_UNIT_S)))
        failed = list(ids)
        for _round in range(INSTRUCTION_ATTEMPTS):  # a reply missed once is not a failure
            self._sync_write(BUS_WATCHDOG, dict.fromkeys(failed, units))
            values = self._group_read_item(BUS_WATCHDOG, failed)
            failed = [i for i in failed if values.get(i) != units]
            if not failed:
                return []
        # One silent servo fails the whole group read: name the servos that did not take it,
        # one by one (arming is refused now, so no countdown is at stake); all of them if each
        # did after all (then the group read, which arming needs, is what fails).
        missing = [i for i in failed if not self._holds(i, BUS_WATCHDOG, units)]
        return missing or failed

    def _holds(self, dxl_id: int, item: Item, value: int) -> bool:
        """Whether ``dxl_id`` answers that ``item`` holds ``value``."""
        try:
            return self._read(dxl_id, item) == value
        except ServoRefusedError:
            return False

    def _group_read_item(self, item: Item, ids: Sequence[int]) -> dict[int, int]:
        """``item`` of each of ``ids`` by one sync read (every servo hears it at once); the
        values of those that answered, none if one did not (the SDK then fails the read)."""
        group = dynamixel_sdk.GroupSyncRead(self._port, self._packets, item.address, item.size)
        for dxl_id in ids:
            group.addParam(dxl_id)
        result = self._call(lambda _port: group.txRxPacket())
        self._port_busy()
        if result != COMM_SUCCESS:
            return {}
        return {i: int(group.getData(i, item.address, item.size)) for i in ids}

    def read_watchdog(self, dxl_id: int) -> int:
        return self._read(dxl_id, BUS_WATCHDOG)

    def read_hardware_error(self, dxl_id: int) -> int:
        return self._read(dxl_id, HARDWARE_ERROR_STATUS)

    def present_position(self, dxl_id: int) -> int:
        return to_signed(self._read(dxl_id, PRESENT_POSITION), PRESENT_POSITION.size)

    def reboot(self, ids: Sequence[int]) -> list[int]:
        """Reboot ``ids`` and wait until each answers again; returns those that did not."""
        for dxl_id in ids:
            self._call(self._packets.reboot, dxl_id)
            self._port_busy()
        deadline = time.monotonic() + REBOOT_ANSWER_S
        waiting = list(ids)
        while waiting and time.monotonic() < deadline:
            waiting = [i for i in waiting if self.ping(i) is None]
            if waiting:
                time.sleep(0.05)
        return waiting


def _malformed_as_corrupt(read) -> int:
    """The SDK indexes a fast sync read's reply without checking its length: a reply cut
    short raises IndexError inside it. That is a corrupt reply, not a crash."""
    try:
        return read()
    except IndexError:
        return COMM_RX_CORRUPT


def _state_of(values: dict[str, int], alert: bool = False) -> ServoState:
    return ServoState(alert=alert, **values)
