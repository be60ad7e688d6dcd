"""The control table's codecs on hand-built bytes: two's complement at its edges, the servo's
state block (which items are signed), the sensor board's block and values (saturated, NaN as 0),
the hardware error names, and the refusals of blocks of the wrong size."""

from __future__ import annotations

import math

import pytest
from amos_hardware.control_table import (
    INDIRECT_BLOCK,
    SENSOR_BLOCK,
    SENSOR_COUNT,
    decode_sensor_block,
    decode_state,
    encode_sensor_values,
    hardware_error_names,
    to_signed,
    to_unsigned,
)


@pytest.mark.parametrize(
    ("raw", "size", "signed"),
    [
        (0x3F, 1, 63),
        (0x40, 1, 64),
        (0x7F, 1, 127),
        (0x80, 1, -128),
        (0xFF, 1, -1),
        (0x7FFF, 2, 32767),
        (0x8000, 2, -32768),
        (0xFFFFFFFF, 4, -1),
        (0x00000800, 4, 2048),
    ],
)
def test_two_complement_switches_sign_at_the_top_bit_exactly(raw: int, size: int, signed: int):
    assert to_signed(raw, size) == signed
    assert to_unsigned(signed, size) == raw


def _le(value: int, size: int) -> bytes:
    return to_unsigned(value, size).to_bytes(size, "little")


def test_a_state_block_reads_current_velocity_and_position_signed_and_the_rest_unsigned():
    # STATE_ITEMS order: hardware_error 1, watchdog 1, current 2, velocity 4, position 4,
    # voltage 2, temperature 1. The unsigned ones have their top bit set, the signed ones are
    # negative, so a sign applied to the wrong items shows.
    block = (
        _le(0x84, 1)
        + _le(0xFF, 1)
        + _le(-5, 2)
        + _le(-1, 4)
        + _le(-2048, 4)
        + _le(0x8001, 2)
        + _le(200, 1)
    )
    assert decode_state(block) == {
        "hardware_error": 0x84,
        "watchdog": 0xFF,
        "current": -5,
        "velocity": -1,
        "position": -2048,
        "voltage": 0x8001,
        "temperature": 200,
    }


def test_a_sensor_block_gives_its_counter_little_endian_and_the_values_in_their_unit():
    values = [0.001 * k - 0.01 for k in range(SENSOR_COUNT)]
    block = (0x1234).to_bytes(2, "little") + encode_sensor_values(values)
    counter, decoded = decode_sensor_block(block)
    assert counter == 0x1234  # not 0x3412 (big-endian), 0x12 or a byte of the first value
    assert decoded == pytest.approx(values, abs=1e-9)


def test_sensor_values_saturate_at_the_int16_range_and_a_reading_that_is_not_finite_is_0():
    values = [100.0, -100.0, math.nan, math.inf, 32.767, -32.768] + [0.5] * (SENSOR_COUNT - 6)
    encoded = encode_sensor_values(values)
    _, decoded = decode_sensor_block(bytes(2) + encoded)
    assert decoded[:6] == [32.767, -32.768, 0.0, 0.0, 32.767, -32.768]


def test_hardware_error_names_name_the_known_bits_and_number_the_others():
    assert hardware_error_names(0x21) == ["input voltage", "overload"]
    assert hardware_error_names(0x42) == ["bit 1", "bit 6"]
    assert hardware_error_names(0x100) == []  # one byte: bit 8 is not a bit of it
    assert hardware_error_names(0) == []


def test_blocks_of_the_wrong_size_are_refused_with_both_sizes():
    with pytest.raises(ValueError, match=f"has {INDIRECT_BLOCK.size} bytes, got 3"):
        decode_state(bytes(3))
    with pytest.raises(ValueError, match=f"has {SENSOR_BLOCK.size} bytes, got 5"):
        decode_sensor_block(bytes(5))
    with pytest.raises(ValueError, match=f"holds {SENSOR_COUNT} values, got 2"):
        encode_sensor_values([0.0, 0.0])
