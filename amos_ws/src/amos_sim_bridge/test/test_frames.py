"""The TF frames computed from the robot description equal PyBullet's link frames."""

from __future__ import annotations

import numpy as np
import pybullet
import pytest
from amos_common.names import Frames
from amos_sim_bridge.frames import (
    RobotFrames,
    odometry_transform,
    quaternion_from_rpy,
    quaternion_multiply,
    rotate,
    twist_in_child_frame,
)
from amos_sim_bridge.pybullet_io import captured_c_output
from amos_sim_bridge.robot_model import (
    BASE_LINK,
    PYBULLET_URDF_PATH,
    ROOT_LINK,
    SPRING_JOINT_NAMES,
    URDF_PATH,
)

BASE_POSITION = (0.3, -0.2, 0.5)
BASE_ORIENTATION = quaternion_from_rpy(0.1, -0.2, 0.7)


def _world_poses(frames: RobotFrames, positions: dict[str, float]) -> dict[str, tuple]:
    """Every link in the odom frame, by chaining odom -> base_link -> ... -> link."""
    odom = odometry_transform(BASE_POSITION, BASE_ORIENTATION)
    poses = {odom.child: (np.array(odom.translation), odom.rotation)}
    transforms = frames.static_transforms() + frames.moving_transforms(positions)
    pending = list(transforms)
    while pending:
        for t in list(pending):
            if t.parent in poses:
                origin, rotation = poses[t.parent]
                poses[t.child] = (
                    origin + rotate(rotation, t.translation),
                    quaternion_multiply(rotation, t.rotation),
                )
                pending.remove(t)
    return poses


def test_rpy_quaternion_matches_pybullet() -> None:
    for rpy in [(0.3, 0.0, 0.0), (0.0, -0.4, 0.0), (0.1, 0.2, -2.5)]:
        assert quaternion_from_rpy(*rpy) == pytest.approx(
            pybullet.getQuaternionFromEuler(rpy), abs=1e-12
        )


def test_description_frames_give_every_link_where_pybullet_puts_it() -> None:
    frames = RobotFrames.from_urdf(URDF_PATH)
    assert frames.static_transforms()[0].parent == ROOT_LINK == Frames.BASE
    rng = np.random.default_rng(3)
    positions = {name: float(rng.uniform(-0.6, 0.6)) for name in frames.movable_names}
    positions.update({name: float(rng.uniform(-0.02, 0.005)) for name in SPRING_JOINT_NAMES})
    poses = _world_poses(frames, positions)

    with captured_c_output():
        client = pybullet.connect(pybullet.DIRECT)
    try:
        robot = pybullet.loadURDF(
            str(PYBULLET_URDF_PATH),
            BASE_POSITION,
            BASE_ORIENTATION,
            useFixedBase=True,
            flags=pybullet.URDF_USE_INERTIA_FROM_FILE,
            physicsClientId=client,
        )
        links = {}
        for index in range(pybullet.getNumJoints(robot, physicsClientId=client)):
            info = pybullet.getJointInfo(robot, index, physicsClientId=client)
            if info[1].decode() in positions:
                pybullet.resetJointState(
                    robot, index, positions[info[1].decode()], physicsClientId=client
                )
            links[info[12].decode()] = index
        assert set(poses) == set(links) | {ROOT_LINK, BASE_LINK}
        for name, index in links.items():
            state = pybullet.getLinkState(
                robot, index, computeForwardKinematics=1, physicsClientId=client
            )
            position, orientation = poses[name]
            # Tolerance 1e-6: PyBullet's frames differ from the exact ones by up to 2e-8 (m and
            # quaternion units) here, single-precision rounding; a wrong axis, sign or origin
            # is off by centimetres.
            assert position == pytest.approx(state[4], abs=1e-6), name
            sign = np.sign(np.dot(orientation, state[5]))  # q and -q are the same rotation
            assert np.asarray(orientation) * sign == pytest.approx(state[5], abs=1e-6), name
    finally:
        pybullet.disconnect(client)
    # base_link and the front body part coincide (the fixed joint has no offset).
    assert poses[BASE_LINK][0] == pytest.approx(BASE_POSITION)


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
