"""The TF frames computed from the robot description: which are static, which move, twists."""

from __future__ import annotations

import numpy as np
import pytest
from amos_description.frames import (
    RobotFrames,
    Transform,
    twist_in_child_frame,
    with_prefix,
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


def test_given_transforms_are_those_of_the_named_movable_joints_only() -> None:
    """robot_state_publisher's /tf for one joint_states: the joints it names that the
    description moves, at their positions; others left out, unknown names ignored."""
    frames = RobotFrames.from_urdf(URDF_PATH)
    positions = {"TR1": 0.4, "BJ": -0.2, "no_such_joint": 1.0, "base_link_to_body_front": 0.3}
    given = frames.given_transforms(positions)
    assert sorted(t.child for t in given) == ["body_rear", "coxa_R1"]
    every = {t.child: t for t in frames.moving_transforms(positions)}
    assert all(t == every[t.child] for t in given)


def test_with_prefix_prefixes_both_frames_of_every_transform_and_nothing_else() -> None:
    transforms = [Transform("odom", "base_link", (1.0, 2.0, 3.0), (0.0, 0.0, 0.0, 1.0))]
    (prefixed,) = with_prefix(transforms, "fleet/robot1/")
    assert (prefixed.parent, prefixed.child) == ("fleet/robot1/odom", "fleet/robot1/base_link")
    assert (prefixed.translation, prefixed.rotation) == (transforms[0][2], transforms[0][3])
    assert with_prefix(transforms, "") == transforms
