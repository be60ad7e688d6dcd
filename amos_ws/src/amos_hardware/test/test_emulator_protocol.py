"""protocol.py: CRC, byte stuffing, packet building and parsing, against independent references.

Golden values come from (a) a bitwise CRC-16 written here from the polynomial's definition
(not the table protocol.py uses), (b) the REBOOT and PING packets of ID 1 as printed in the
ROBOTIS e-Manual's Protocol 2.0 examples, and (c) the bytes dynamixel_sdk itself writes to a
port, captured with a fake port object.
"""

from __future__ import annotations

import pytest
from amos_hardware import protocol
from dynamixel_sdk import PacketHandler


def bitwise_crc16(data: bytes) -> int:
    """CRC-16, polynomial x^16 + x^15 + x^2 + 1 (0x8005), init 0, MSB first, bit by bit."""
    crc = 0
    for byte in data:
        crc ^= byte << 8
        for _ in range(8):
            crc = ((crc << 1) ^ 0x8005) if crc & 0x8000 else crc << 1
            crc &= 0xFFFF
    return crc


class CapturingPort:
    """Just enough of dynamixel_sdk's PortHandler to record what txPacket writes."""

    def __init__(self) -> None:
        self.is_using = False
        self.written: list[bytes] = []

    def clearPort(self) -> None:  # noqa: N802 (the SDK's name)
        pass

    def writePort(self, packet: list[int]) -> int:  # noqa: N802
        self.written.append(bytes(packet))
        return len(packet)

    def setPacketTimeout(self, packet_length: int) -> None:  # noqa: N802
        pass


# e-Manual examples: REBOOT of ID 1 and PING of ID 1.
EMANUAL_REBOOT_ID1 = bytes.fromhex("fffffd00010300082f4e")
EMANUAL_PING_ID1 = bytes.fromhex("fffffd0001030001194e")


def test_crc16_matches_a_bitwise_implementation_on_varied_data() -> None:
    samples = [b"", b"\x00", b"\xff\xff\xfd\x00\x01\x03\x00\x08", bytes(range(256)), b"\x55" * 77]
    for data in samples:
        assert protocol.crc16(data) == bitwise_crc16(data)


def test_crc16_reproduces_the_emanual_reboot_and_ping_packets() -> None:
    for packet in (EMANUAL_REBOOT_ID1, EMANUAL_PING_ID1):
        assert bitwise_crc16(packet[:-2]) == packet[-2] | packet[-1] << 8  # the reference itself
        assert protocol.crc16(packet[:-2]) == packet[-2] | packet[-1] << 8
    assert protocol.build_instruction(1, protocol.INST_REBOOT) == EMANUAL_REBOOT_ID1
    assert protocol.build_instruction(1, protocol.INST_PING) == EMANUAL_PING_ID1


def test_crc16_continues_from_a_partial_value() -> None:
    data = bytes(range(40))
    assert protocol.crc16(data[17:], protocol.crc16(data[:17])) == bitwise_crc16(data)


@pytest.mark.parametrize(
    ("plain", "stuffed"),
    [
        (b"\x01\x02", b"\x01\x02"),
        (b"\xff\xff\xfd", b"\xff\xff\xfd\xfd"),
        (b"\xff\xff\xfd\xfd", b"\xff\xff\xfd\xfd\xfd"),
        (b"\xff\xff\xfd\xff\xff\xfd", b"\xff\xff\xfd\xfd\xff\xff\xfd\xfd"),
        (b"\xff\xff\xff\xfd", b"\xff\xff\xff\xfd\xfd"),
        (b"\xff\xfd\xff\xff", b"\xff\xfd\xff\xff"),
    ],
)
def test_stuffing_inserts_fd_after_every_header_pattern_and_removing_undoes_it(
    plain: bytes, stuffed: bytes
) -> None:
    assert protocol.add_stuffing(plain) == stuffed
    assert protocol.remove_stuffing(stuffed) == plain


def test_instruction_packets_are_byte_for_byte_what_dynamixel_sdk_writes() -> None:
    handler, port = PacketHandler(2.0), CapturingPort()
    handler.write4ByteTxOnly(port, 3, 116, 0x12345678)
    handler.syncReadTx(port, 224, 14, list(range(1, 21)), 20, True)
    port.is_using = False  # the SDK frees the port when it has read the reply
    handler.bulkReadTx(port, [1, 132, 0, 4, 0, 100, 126, 0, 42, 0], 10, False)
    expected = [
        protocol.build_instruction(3, protocol.INST_WRITE, bytes([116, 0, 0x78, 0x56, 0x34, 0x12])),
        protocol.build_instruction(
            protocol.BROADCAST_ID,
            protocol.INST_FAST_SYNC_READ,
            bytes([224, 0, 14, 0, *range(1, 21)]),
        ),
        protocol.build_instruction(
            protocol.BROADCAST_ID,
            protocol.INST_BULK_READ,
            bytes([1, 132, 0, 4, 0, 100, 126, 0, 42, 0]),
        ),
    ]
    assert port.written == expected


def test_the_sdk_sends_ff_ff_fd_unstuffed_and_the_parser_still_reads_it() -> None:
    """dynamixel_sdk 4.1.0's addStuffing rebinds a local list when it stuffs, so txPacket sends
    the parameters unstuffed (its CRC covers what it sends). A servo that consumes LEN bytes
    and unstuffs only FF FF FD FD reads FF FF FD 00 right; so does the parser."""
    handler, port = PacketHandler(2.0), CapturingPort()
    handler.write4ByteTxOnly(port, 3, 112, 0x00FDFFFF)
    sent = port.written[0]
    assert sent[10:14] == b"\xff\xff\xfd\x00"  # not stuffed (the SDK's behaviour)
    packet = protocol.PacketParser().feed(sent)[0]
    assert isinstance(packet, protocol.Packet)
    assert packet.params == bytes([112, 0, 0xFF, 0xFF, 0xFD, 0x00])


def test_parser_returns_sdk_packets_unstuffed_across_split_feeds() -> None:
    params = bytes([112, 0, 0xFF, 0xFF, 0xFD, 0x00])
    raw = protocol.build_instruction(3, protocol.INST_WRITE, params)
    parser = protocol.PacketParser()
    packets = []
    for byte in raw:
        packets += parser.feed(bytes([byte]))
    assert len(packets) == 1
    packet = packets[0]
    assert isinstance(packet, protocol.Packet)
    assert (packet.device_id, packet.instruction, packet.params) == (3, protocol.INST_WRITE, params)


def test_parser_skips_garbage_before_a_header() -> None:
    raw = protocol.build_instruction(5, protocol.INST_PING)
    parser = protocol.PacketParser()
    packets = parser.feed(b"\x00\x13\xff\xff\xfe" + raw + b"\xff")
    assert [(p.device_id, p.instruction) for p in packets] == [(5, protocol.INST_PING)]
    assert parser.skipped_bytes == 5


def test_parser_reports_a_bad_crc_and_drops_only_that_packet() -> None:
    good = protocol.build_instruction(2, protocol.INST_PING)
    bad = bytearray(protocol.build_instruction(1, protocol.INST_PING))
    bad[-1] ^= 0x01
    packets = protocol.PacketParser().feed(bytes(bad) + good)
    assert isinstance(packets[0], protocol.CorruptPacket)
    assert packets[0].device_id == 1
    assert isinstance(packets[1], protocol.Packet) and packets[1].device_id == 2


def test_status_packet_is_what_the_sdk_accepts_for_a_stuffed_read() -> None:
    """The SDK's own removeStuffing and CRC check accept our stuffed status packet."""
    data = bytes([0xFF, 0xFF, 0xFD, 0x00])
    raw = protocol.build_status(7, 0, data)
    assert len(raw) == 11 + len(data) + 1  # one stuffed byte
    handler = PacketHandler(2.0)
    assert handler.updateCRC(0, list(raw), len(raw) - 2) == raw[-2] | raw[-1] << 8
    unstuffed = handler.removeStuffing(list(raw))
    assert bytes(unstuffed[9:13]) == data
    parsed = protocol.PacketParser().feed(raw)[0]
    assert isinstance(parsed, protocol.Packet) and parsed.data == data and parsed.error == 0


def test_fast_status_parts_carry_the_running_crc_of_the_packet_so_far() -> None:
    entries = [(0, 1, b"\x10\x20"), (0x80, 2, b"\x30\x40"), (0, 3, b"\xff\xff\xfd")]
    packet = protocol.build_fast_status(entries)
    length = packet[5] | packet[6] << 8
    assert len(packet) == 7 + length
    assert packet[4] == protocol.BROADCAST_ID and packet[7] == protocol.INST_STATUS
    offset = 8
    for error, device_id, data in entries:
        assert packet[offset] == error and packet[offset + 1] == device_id
        end = offset + 2 + len(data)
        assert packet[offset + 2 : end] == data  # not stuffed
        assert packet[end] | packet[end + 1] << 8 == bitwise_crc16(packet[:end])
        offset = end + 2
    assert offset == len(packet)


def test_wire_time_is_ten_bits_per_byte() -> None:
    assert protocol.wire_time_s(100, 1_000_000) == pytest.approx(1e-3)
    assert protocol.wire_time_s(96, 9_600) == pytest.approx(0.1)
