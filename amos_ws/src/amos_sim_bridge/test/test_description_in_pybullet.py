"""The robot description as PyBullet simulates it: the frames the description gives every link
are where PyBullet puts them, and the mirrored joint axes move the feet as the description says."""

from __future__ import annotations

import numpy as np
import pybullet
import pytest
from amos_common.names import Frames
from amos_common.robot import JOINT_NAMES, LEGS
from amos_description.frames import (
    RobotFrames,
    odometry_transform,
    poses_in,
    quaternion_from_rpy,
)
from amos_description.robot_model import (
    BASE_LINK,
    PYBULLET_URDF_PATH,
    ROOT_LINK,
    SPRING_JOINT_NAMES,
    URDF_PATH,
    foot_link,
)
from amos_description.robot_table import ROBOT
from amos_sim_bridge.pybullet_io import captured_c_output

SERVO_STEP_RAD = 0.3
BASE_POSITION = (0.3, -0.2, 0.5)
BASE_ORIENTATION = quaternion_from_rpy(0.1, -0.2, 0.7)


def _world_poses(frames: RobotFrames, positions: dict[str, float]) -> dict[str, tuple]:
    """Every link in the odom frame, by chaining odom -> base_link -> ... -> link."""
    odom = odometry_transform(BASE_POSITION, BASE_ORIENTATION)
    transforms = [odom, *frames.static_transforms(), *frames.moving_transforms(positions)]
    poses = poses_in(transforms, Frames.ODOM)
    del poses[Frames.ODOM]  # the links only, base_link first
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


@pytest.fixture(scope="module")
def hanging_robot():
    """The robot with its base fixed in the air, for kinematics."""
    with captured_c_output():
        client = pybullet.connect(pybullet.DIRECT)
        robot = pybullet.loadURDF(
            str(PYBULLET_URDF_PATH),
            useFixedBase=True,
            physicsClientId=client,
            basePosition=[0, 0, 1],
        )
    index = {}
    for j in range(pybullet.getNumJoints(robot, physicsClientId=client)):
        info = pybullet.getJointInfo(robot, j, physicsClientId=client)
        index[info[1].decode()] = j
        index[info[12].decode()] = j
    yield client, robot, index
    pybullet.disconnect(client)


def _foot_in_base(hanging_robot, joint: str, angle: float, leg: str) -> np.ndarray:
    client, robot, index = hanging_robot
    for name in JOINT_NAMES:
        pybullet.resetJointState(robot, index[name], 0.0, physicsClientId=client)
    pybullet.resetJointState(robot, index[joint], angle, physicsClientId=client)
    state = pybullet.getLinkState(
        robot, index[foot_link(leg)], computeForwardKinematics=1, physicsClientId=client
    )
    return np.asarray(state[4]) - np.array([0.0, 0.0, 1.0])


@pytest.mark.parametrize("leg", LEGS)
def test_positive_angles_swing_forward_lift_and_extend_on_both_sides(hanging_robot, leg) -> None:
    outward = 1.0 if leg[0] == "L" else -1.0
    rest = _foot_in_base(hanging_robot, f"T{leg}", 0.0, leg)
    forward = _foot_in_base(hanging_robot, f"T{leg}", SERVO_STEP_RAD, leg) - rest
    lifted = _foot_in_base(hanging_robot, f"C{leg}", SERVO_STEP_RAD, leg) - rest
    extended = _foot_in_base(hanging_robot, f"F{leg}", SERVO_STEP_RAD, leg) - rest
    assert forward[0] > 0.02, f"positive T{leg} must swing the foot forward"
    assert lifted[2] > 0.02, f"positive C{leg} must lift the foot"
    assert extended[1] * outward > 0.02, f"positive F{leg} must move the foot outward"


def test_standing_posture_puts_every_foot_straight_below_its_knee(hanging_robot) -> None:
    # The foot link's frame sits at the spring; the foot centre lies the rest of the tibia below.
    below_spring = ROBOT.tibia_length_m - ROBOT.spring_from_knee_m
    heights = [_foot_in_base(hanging_robot, "BJ", 0.0, leg)[2] - below_spring for leg in LEGS]
    assert heights == pytest.approx([-ROBOT.tibia_length_m] * len(LEGS), abs=1e-6)
