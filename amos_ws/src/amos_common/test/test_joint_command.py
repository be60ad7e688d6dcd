"""The one check of a joint command that every bridge applies (pure)."""

from __future__ import annotations

import math

import pytest
from amos_common.joint_command import LIMIT_TOLERANCE_RAD, CommandRefusedError, checked_command
from amos_common.robot import JOINT_LIMITS, JOINT_NAMES

PREVIOUS = [0.05] * 20


def test_a_subset_of_joints_changes_only_those_joints() -> None:
    target = checked_command(["TL2", "BJ"], [0.2, -0.1], PREVIOUS)
    changed = {JOINT_NAMES[i]: v for i, v in enumerate(target) if v != 0.05}
    assert changed == {"TL2": 0.2, "BJ": -0.1}


@pytest.mark.parametrize(
    ("names", "positions", "reason"),
    [
        ([], [], "no joint names"),
        (["TR1"], [0.1, 0.2], "1 names but 2 positions"),
        (["XX9"], [0.1], "unknown joint names"),
        (["TR1", "TR1"], [0.1, 0.1], "duplicate"),
        (["TR1"], [math.nan], "non-finite"),
        (["TR1"], [JOINT_LIMITS["TR1"][1] + LIMIT_TOLERANCE_RAD + 1e-6], "beyond the limits"),
        (["CL3"], [JOINT_LIMITS["CL3"][0] - LIMIT_TOLERANCE_RAD - 1e-6], "beyond the limits"),
    ],
)
def test_a_bad_command_is_refused_whole_with_the_reason(names, positions, reason) -> None:
    with pytest.raises(CommandRefusedError, match=reason):
        checked_command(names, positions, PREVIOUS)


def test_an_overshoot_within_the_tolerance_is_accepted_for_the_bridge_to_clip() -> None:
    edge = JOINT_LIMITS["FR2"][1] + LIMIT_TOLERANCE_RAD - 1e-6
    assert checked_command(["FR2"], [edge], PREVIOUS)[JOINT_NAMES.index("FR2")] == edge
