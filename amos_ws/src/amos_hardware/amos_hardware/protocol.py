"""Dynamixel Protocol 2.0 on the wire: CRC, byte stuffing, packets and an incremental parser.

Pure Python (no ROS). Every packet, instruction or status, is::

    FF FF FD 00   header (3 bytes) and a reserved byte, always 0
    ID            the device (0..252), or 0xFE for broadcast
    LEN_L LEN_H   number of bytes after LEN: instruction + parameters + 2 (the CRC)
    INST          the instruction; 0x55 in a status packet
    PARAMS ...    byte-stuffed; in a status packet the first one is the error byte
    CRC_L CRC_H   CRC-16 (poly 0x8005, init 0, no reflection) of everything before it

Byte stuffing: wherever FF FF FD appears from the instruction on, the sender inserts an extra
FD after it, so that a header never appears inside a packet; LEN counts the stuffed bytes and
the CRC covers them. The receiver removes the extra FD.

A fast sync/bulk read reply is one status packet from ID 0xFE that several devices write in
turn: per device ``[error, id, data..., crc_l, crc_h]``, where each CRC is that of the packet
from its header up to that point and the last device's CRC is the packet's own. dynamixel_sdk
does not unstuff fast replies, so they are neither stuffed nor unstuffed here.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

from amos_hardware.control_table import BITS_PER_BYTE

# --- constants -------------------------------------------------------------------------------

HEADER = b"\xff\xff\xfd\x00"
BROADCAST_ID = 0xFE
#: The largest ID a device may have.
MAX_DEVICE_ID = 0xFC

INST_PING = 0x01
INST_READ = 0x02
INST_WRITE = 0x03
INST_REBOOT = 0x08
INST_STATUS = 0x55
INST_SYNC_READ = 0x82
INST_SYNC_WRITE = 0x83
INST_FAST_SYNC_READ = 0x8A
INST_BULK_READ = 0x92
INST_BULK_WRITE = 0x93
INST_FAST_BULK_READ = 0x9A

INSTRUCTION_NAMES: dict[int, str] = {
    INST_PING: "PING",
    INST_READ: "READ",
    INST_WRITE: "WRITE",
    INST_REBOOT: "REBOOT",
    INST_STATUS: "STATUS",
    INST_SYNC_READ: "SYNC_READ",
    INST_SYNC_WRITE: "SYNC_WRITE",
    INST_FAST_SYNC_READ: "FAST_SYNC_READ",
    INST_BULK_READ: "BULK_READ",
    INST_BULK_WRITE: "BULK_WRITE",
    INST_FAST_BULK_READ: "FAST_BULK_READ",
}

#: Status error numbers (the low 7 bits of a status packet's error byte).
ERROR_NONE = 0
ERROR_RESULT_FAIL = 1
ERROR_INSTRUCTION = 2
ERROR_CRC = 3
ERROR_DATA_RANGE = 4
ERROR_DATA_LENGTH = 5
ERROR_DATA_LIMIT = 6
ERROR_ACCESS = 7

#: Bytes of a packet that are not instruction or parameters: header 4, ID 1, LEN 2, CRC 2.
FRAMING_BYTES = 9
#: The parser refuses a LEN larger than this (dynamixel_sdk's buffers hold 1024 bytes).
MAX_LENGTH_FIELD = 1024

# --- CRC -------------------------------------------------------------------------------------

_CRC_POLYNOMIAL = 0x8005


def _crc_table() -> list[int]:
    """The 256 CRC-16 remainders of one byte shifted through the polynomial, MSB first."""
    table = []
    for byte in range(256):
        remainder = byte << 8
        for _ in range(8):
            remainder <<= 1
            if remainder & 0x10000:
                remainder ^= _CRC_POLYNOMIAL
            remainder &= 0xFFFF
        table.append(remainder)
    return table


_CRC_TABLE = _crc_table()


def crc16(data: bytes | bytearray | Iterable[int], crc: int = 0) -> int:
    """The Protocol 2.0 CRC-16 of ``data``, continuing from ``crc`` (0 starts a packet)."""
    table = _CRC_TABLE
    for byte in data:
        crc = ((crc << 8) ^ table[((crc >> 8) ^ byte) & 0xFF]) & 0xFFFF
    return crc


# --- byte stuffing ---------------------------------------------------------------------------


def add_stuffing(data: bytes | bytearray) -> bytes:
    """``data`` (instruction and parameters) with an FD inserted after every FF FF FD."""
    out = bytearray()
    for index, byte in enumerate(data):
        out.append(byte)
        if byte == 0xFD and index >= 2 and data[index - 1] == 0xFF and data[index - 2] == 0xFF:
            out.append(0xFD)
    return bytes(out)


def remove_stuffing(data: bytes | bytearray) -> bytes:
    """The inverse of :func:`add_stuffing`: drops the FD that follows every FF FF FD."""
    out = bytearray()
    for index, byte in enumerate(data):
        stuffed = (
            byte == 0xFD
            and index >= 3
            and data[index - 1] == 0xFD
            and data[index - 2] == 0xFF
            and data[index - 3] == 0xFF
        )
        if not stuffed:
            out.append(byte)
    return bytes(out)


# --- packets ---------------------------------------------------------------------------------


def _frame(device_id: int, body: bytes) -> bytes:
    """Header, ID, LEN, ``body`` (already stuffed) and the CRC."""
    if not 0 <= device_id <= 0xFF:
        raise ValueError(f"a device ID is one byte, got {device_id}")
    length = len(body) + 2
    if length > 0xFFFF:
        raise ValueError(f"packet too long ({length} bytes after LEN)")
    packet = HEADER + bytes((device_id, length & 0xFF, length >> 8)) + body
    crc = crc16(packet)
    return packet + bytes((crc & 0xFF, crc >> 8))


def build_instruction(device_id: int, instruction: int, params: bytes | bytearray = b"") -> bytes:
    """An instruction packet for ``device_id`` with ``params`` (stuffed here)."""
    return _frame(device_id, add_stuffing(bytes((instruction,)) + bytes(params)))


def build_status(device_id: int, error: int, data: bytes | bytearray = b"") -> bytes:
    """A status packet from ``device_id``: instruction 0x55, the ``error`` byte, then ``data``."""
    return _frame(device_id, add_stuffing(bytes((INST_STATUS, error)) + bytes(data)))


def fast_status_prefix(total_data_bytes: int, device_count: int) -> bytes:
    """The first 8 bytes of a fast read reply (up to and including its 0x55) for
    ``device_count`` devices returning ``total_data_bytes`` data bytes together."""
    length = 1 + total_data_bytes + 4 * device_count  # 0x55, then err+id+crc per device
    return HEADER + bytes((BROADCAST_ID, length & 0xFF, length >> 8, INST_STATUS))


def fast_status_part(packet_so_far: bytes, error: int, device_id: int, data: bytes) -> bytes:
    """One device's part of a fast read reply: ``[error, id, data..., crc_l, crc_h]``, the CRC
    being that of ``packet_so_far`` (from the header) followed by this part."""
    part = bytes((error, device_id)) + bytes(data)
    crc = crc16(part, crc16(packet_so_far))
    return part + bytes((crc & 0xFF, crc >> 8))


def build_fast_status(entries: Iterable[tuple[int, int, bytes]]) -> bytes:
    """A whole fast sync/bulk read reply for ``(error, id, data)`` entries, in order."""
    entries = list(entries)
    packet = fast_status_prefix(sum(len(data) for _, _, data in entries), len(entries))
    for error, device_id, data in entries:
        packet += fast_status_part(packet, error, device_id, data)
    return packet


@dataclass(frozen=True)
class Packet:
    """A received packet with a good CRC. ``params`` are unstuffed (except in a fast reply)."""

    device_id: int
    instruction: int
    params: bytes
    #: The bytes as they were on the wire.
    raw: bytes

    @property
    def is_status(self) -> bool:
        return self.instruction == INST_STATUS

    @property
    def error(self) -> int:
        """A status packet's error byte."""
        return self.params[0] if self.is_status and self.params else 0

    @property
    def data(self) -> bytes:
        """A status packet's data (the parameters after the error byte)."""
        return self.params[1:] if self.is_status else self.params

    @property
    def name(self) -> str:
        return INSTRUCTION_NAMES.get(self.instruction, f"0x{self.instruction:02X}")


@dataclass(frozen=True)
class CorruptPacket:
    """A packet whose CRC did not match (it is dropped); ``device_id`` may itself be wrong."""

    device_id: int
    raw: bytes


class PacketParser:
    """Incremental parser: :meth:`feed` bytes as they arrive, get the complete packets.

    Bytes before a header are skipped (counted in ``skipped_bytes``); a header whose LEN is
    impossible is taken for noise and skipped one byte at a time; a packet with a bad CRC is
    returned as a :class:`CorruptPacket` and dropped.
    """

    def __init__(self) -> None:
        self._buffer = bytearray()
        self.skipped_bytes = 0
        self.corrupt_packets = 0

    def reset(self) -> None:
        """Forget any partial packet (e.g. after the line was unplugged)."""
        self._buffer.clear()

    def feed(self, data: bytes | bytearray) -> list[Packet | CorruptPacket]:
        """Add received bytes; return the packets they completed, in order."""
        buffer = self._buffer
        buffer += data
        out: list[Packet | CorruptPacket] = []
        while True:
            start = buffer.find(HEADER)
            if start < 0:
                # Keep a possible partial header at the end (up to 3 bytes).
                keep = 0
                for size in (3, 2, 1):
                    if len(buffer) >= size and buffer[-size:] == HEADER[:size]:
                        keep = size
                        break
                self.skipped_bytes += len(buffer) - keep
                del buffer[: len(buffer) - keep]
                return out
            if start:
                self.skipped_bytes += start
                del buffer[:start]
            if len(buffer) < 7:
                return out
            length = buffer[5] | (buffer[6] << 8)
            if length < 3 or length > MAX_LENGTH_FIELD:
                self.skipped_bytes += 1
                del buffer[:1]
                continue
            total = 7 + length
            if len(buffer) < total:
                return out
            raw = bytes(buffer[:total])
            del buffer[:total]
            out.append(self._decode(raw))

    def _decode(self, raw: bytes) -> Packet | CorruptPacket:
        device_id = raw[4]
        if crc16(raw[:-2]) != raw[-2] | (raw[-1] << 8):
            self.corrupt_packets += 1
            return CorruptPacket(device_id, raw)
        instruction = raw[7]
        body = raw[8:-2]
        fast_reply = instruction == INST_STATUS and device_id == BROADCAST_ID
        if not fast_reply:
            # Unstuff with the instruction in front, as stuffing was applied from it on.
            body = remove_stuffing(raw[7:-2])[1:]
        return Packet(device_id, instruction, bytes(body), raw)


def wire_time_s(byte_count: int, baud_rate: int, bits_per_byte: int = BITS_PER_BYTE) -> float:
    """Seconds ``byte_count`` bytes take on a UART at ``baud_rate`` (start + 8 data + stop)."""
    return byte_count * bits_per_byte / baud_rate
