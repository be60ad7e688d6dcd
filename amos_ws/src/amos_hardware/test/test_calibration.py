"""Joint angles <-> servo counts through each servo's direction and offset (pure)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from amos_common.robot import JOINT_LIMITS, JOINT_NAMES
from amos_hardware.calibration import JOINT_COUNT, Calibration
from hypothesis import given
from hypothesis import strategies as st


def test_joint_zero_is_the_servo_centre_and_a_quarter_turn_is_1024_counts() -> None:
    # Golden values from the XM430 control table: 4096 counts a turn, 2048 the middle.
    calibration = Calibration()
    counts = calibration.counts_of([0.0] * 19 + [math.pi / 2])
    assert list(counts[:19]) == [2048] * 19
    assert counts[19] == 2048 + 1024


def test_a_reversed_servo_with_an_offset_maps_as_offset_plus_direction_times_q() -> None:
    # Hand-worked: offset 0.5 rad, direction -1, q = 0.2 -> servo angle 0.3 rad
    # -> 2048 + round(0.3 * 4096 / 2pi) = 2048 + 196 = 2244.
    directions = (1,) * 19 + (-1,)
    offsets = (0.0,) * 19 + (0.5,)
    calibration = Calibration(directions=directions, offsets_rad=offsets)
    assert calibration.counts_of([0.0] * 19 + [0.2])[19] == 2244
    assert calibration.angles_of([2048] * 19 + [2244])[19] == pytest.approx(0.2, abs=0.002)


@given(
    st.lists(st.floats(-1.0, 1.0), min_size=JOINT_COUNT, max_size=JOINT_COUNT),
    st.lists(st.sampled_from([1, -1]), min_size=JOINT_COUNT, max_size=JOINT_COUNT),
    st.lists(st.floats(-1.0, 1.0), min_size=JOINT_COUNT, max_size=JOINT_COUNT),
)
def test_counts_and_back_lose_at_most_half_a_count(q, directions, offsets) -> None:
    calibration = Calibration(directions=tuple(directions), offsets_rad=tuple(offsets))
    back = calibration.angles_of(calibration.counts_of(q))
    assert np.max(np.abs(back - np.asarray(q))) <= math.pi / 4096 + 1e-12


def test_goals_are_clamped_to_the_joint_limits_also_on_a_reversed_servo() -> None:
    directions = tuple(-1 if i % 2 else 1 for i in range(JOINT_COUNT))
    calibration = Calibration(directions=directions)
    far = [10.0] * JOINT_COUNT
    back = calibration.angles_of(calibration.goal_counts(far))
    upper = np.array([JOINT_LIMITS[name][1] for name in JOINT_NAMES])
    assert np.all(back <= upper + math.pi / 4096)
    assert np.all(back >= upper - 2 * math.pi / 4096)


def test_velocity_and_effort_take_the_direction_and_the_units() -> None:
    # 0.229 rpm per unit; 2.69 mA per unit times 4.1 N m / 2.3 A (control_table).
    calibration = Calibration(directions=(-1,) + (1,) * 19)
    velocity = calibration.velocities_of([100] * JOINT_COUNT)
    assert velocity[1] == pytest.approx(100 * 0.229 * 2 * math.pi / 60)
    assert velocity[0] == pytest.approx(-velocity[1])
    effort = calibration.efforts_of([1000] * JOINT_COUNT)
    assert effort[1] == pytest.approx(2.69 * 4.1 / 2.3)
    assert effort[0] == pytest.approx(-effort[1])


def test_offsets_for_standing_make_the_present_counts_read_zero() -> None:
    counts = [2048 + 50 * (i - 10) for i in range(JOINT_COUNT)]
    calibration = Calibration(offsets_rad=Calibration().offsets_for_standing(counts))
    assert np.max(np.abs(calibration.angles_of(counts))) < 1e-6


@pytest.mark.parametrize(
    ("changes", "words"),
    [
        ({"ids": tuple(range(1, 20))}, "20 values"),
        ({"ids": (1,) * 20}, "unique"),
        ({"ids": (300, *tuple(range(2, 21)))}, "0..252"),
        ({"directions": (0,) + (1,) * 19}, "+1 or -1"),
        ({"offsets_rad": (math.nan,) + (0.0,) * 19}, "finite"),
    ],
)
def test_a_bad_calibration_is_refused_with_the_reason(changes, words) -> None:
    with pytest.raises(ValueError, match=words.replace("+", r"\+")):
        Calibration(**changes)
