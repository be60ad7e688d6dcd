"""The calibration's edges: the refusals by field name, the ends of the ID and offset ranges,
integer counts in and out, the limits' order and the offsets' rounding
(amos_hardware.calibration): the survivors of scripts/mutate.sh calibration (docs/testing.md).
Expected values by hand from the module docstring's formulas (2048 + round(a * 4096 / 2 pi))."""

from __future__ import annotations

import math

import numpy as np
import pytest
from amos_common.robot import JOINT_LIMITS, JOINT_NAMES
from amos_hardware.calibration import JOINT_COUNT, MAX_SERVO_ID, Calibration

IDS = tuple(range(1, JOINT_COUNT + 1))


@pytest.mark.parametrize("field", ["ids", "directions", "offsets_rad"])
def test_a_field_of_the_wrong_length_is_refused_by_its_parameter_name(field: str) -> None:
    name = {"ids": "servo_ids", "directions": "servo_directions"}.get(field, "servo_offsets_rad")
    with pytest.raises(ValueError, match=rf"^{name} needs {JOINT_COUNT} values"):
        Calibration(**{field: (1, 1, 1)})


@pytest.mark.parametrize("end", [0, MAX_SERVO_ID])
def test_both_ends_of_the_id_range_are_accepted(end: int) -> None:
    assert MAX_SERVO_ID == 252
    Calibration(ids=(end, *IDS[1:]))


def test_an_offset_of_exactly_pi_is_accepted() -> None:
    Calibration(offsets_rad=(math.pi, *(0.0,) * (JOINT_COUNT - 1)))


def test_counts_of_gives_integer_counts() -> None:
    counts = Calibration().counts_of(np.zeros(JOINT_COUNT))
    assert counts.dtype.kind == "i" and np.all(counts == 2048)


def test_counts_below_the_centre_read_as_negative_angles_from_any_integer_type() -> None:
    # 2047 counts is one count below the centre: -2 pi / 4096 rad, also from an unsigned array
    # (as a register read may give), which must not wrap around.
    counts = np.full(JOINT_COUNT, 2047, dtype=np.uint16)
    assert np.allclose(Calibration().angles_of(counts), -2 * math.pi / 4096)
    assert Calibration().offsets_for_standing(counts) == (-0.001534,) * JOINT_COUNT


def test_each_servos_lowest_count_is_below_its_highest() -> None:
    low, high = Calibration().count_limits()
    lower = np.array([JOINT_LIMITS[name][0] for name in JOINT_NAMES])
    assert np.array_equal(low, 2048 + np.round(lower * 4096 / (2 * math.pi)).astype(int))
    assert np.all(low < high)


def test_the_offsets_for_standing_are_given_to_the_microradian() -> None:
    # 2051 counts: 3 * 2 pi / 4096 = 0.0046019... rad -> 0.004602 (six decimals).
    offsets = Calibration().offsets_for_standing([2051] * JOINT_COUNT)
    assert offsets == (0.004602,) * JOINT_COUNT
