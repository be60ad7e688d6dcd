"""The TF frames computed from the robot description: which are static, which move, twists."""

from __future__ import annotations

import numpy as np
import pytest
from amos_description.frames import (
    RobotFrames,
    twist_in_child_frame,
)
from amos_description.robot_model import (
    BASE_LINK,
    SPRING_JOINT_NAMES,
    URDF_PATH,
)


def test_every_non_fixed_joint_is_movable_and_the_two_fixed_ones_are_static() -> None:
    frames = RobotFrames.from_urdf(URDF_PATH)
    assert {t.child for t in frames.static_transforms()} == {BASE_LINK, "tail_tip"}
    assert set(SPRING_JOINT_NAMES) <= set(frames.movable_names)
    assert len(frames.movable_names) == 26


def test_unknown_joint_types_are_refused() -> None:
    urdf = (
        '<robot name="r"><link name="a"/><link name="b"/>'
        '<joint name="j" type="planar"><parent link="a"/><child link="b"/></joint></robot>'
    )
    with pytest.raises(ValueError, match="planar"):
        RobotFrames.from_urdf(urdf)


def test_a_twist_is_expressed_in_the_child_frame() -> None:
    """Hand-worked: a robot yawed 90° left that moves along world +y moves forward (+x) in its
    own frame; its yaw rate is the same in both frames (the axis is z)."""
    half = np.sqrt(0.5)
    linear, angular = twist_in_child_frame((0.0, 0.0, half, half), (0.0, 0.2, 0.0), (0, 0, 0.5))
    assert linear == pytest.approx([0.2, 0.0, 0.0], abs=1e-12)
    assert angular == pytest.approx([0.0, 0.0, 0.5], abs=1e-12)
