"""The robot's coordinate frames as TF would carry them (no ROS): what robot_state_publisher
computes from the robot description and joint_states, and the odometry transform.

Every joint of the URDF gives the transform parent link -> child link: the joint origin, then,
for a revolute joint at angle q, a rotation by q about its axis, for a prismatic joint at q a
translation by q along its axis. Fixed joints never change (``/tf_static``); the others change
with every joint_states (``/tf``). Odometry adds ``odom`` -> ``base_link`` (REP 105).
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple

import numpy as np
from amos_common.names import Frames

from amos_description.geometry import rotation_matrix

Vector = tuple[float, float, float]
Quaternion = tuple[float, float, float, float]


class Transform(NamedTuple):
    """``child`` in ``parent``: translation (m) and rotation (xyzw quaternion)."""

    parent: str
    child: str
    translation: Vector
    rotation: Quaternion


@dataclass(frozen=True)
class JointFrame:
    name: str
    kind: str
    parent: str
    child: str
    xyz: Vector
    rpy: Vector
    axis: Vector


def _vector(element: ET.Element | None, attribute: str, default: Vector) -> Vector:
    if element is None or element.get(attribute) is None:
        return default
    x, y, z = (float(v) for v in element.get(attribute).split())
    return (x, y, z)


def quaternion_from_rpy(roll: float, pitch: float, yaw: float) -> Quaternion:
    """URDF's fixed-axis roll, pitch, yaw (about x, then y, then z) as an xyzw quaternion."""
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return (
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
        cr * cp * cy + sr * sp * sy,
    )


def quaternion_multiply(a: Sequence[float], b: Sequence[float]) -> Quaternion:
    """The rotation ``a`` followed, in its own frame, by ``b`` (Hamilton product, xyzw)."""
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return (
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
        aw * bw - ax * bx - ay * by - az * bz,
    )


def rotate(q: Sequence[float], v: Sequence[float]) -> np.ndarray:
    """``v`` rotated by the unit quaternion ``q`` (xyzw)."""
    return rotation_matrix(q) @ np.asarray(v, dtype=float)


class RobotFrames:
    """The joint tree of a URDF and the transforms of its links for given joint positions."""

    def __init__(self, joints: Sequence[JointFrame]) -> None:
        self.joints = tuple(joints)
        self.fixed = tuple(j for j in self.joints if j.kind == "fixed")
        self.movable = tuple(j for j in self.joints if j.kind != "fixed")
        unknown = {j.kind for j in self.joints} - {"fixed", "revolute", "continuous", "prismatic"}
        if unknown:
            raise ValueError(f"joint types {sorted(unknown)} are not supported")

    @classmethod
    def from_urdf(cls, urdf: str | Path) -> RobotFrames:
        """From URDF text, or from the path of a URDF file."""
        text = Path(urdf).read_text(encoding="utf-8") if isinstance(urdf, Path) else urdf
        root = ET.fromstring(text)
        joints = []
        for joint in root.findall("joint"):
            origin = joint.find("origin")
            joints.append(
                JointFrame(
                    name=joint.get("name"),
                    kind=joint.get("type"),
                    parent=joint.find("parent").get("link"),
                    child=joint.find("child").get("link"),
                    xyz=_vector(origin, "xyz", (0.0, 0.0, 0.0)),
                    rpy=_vector(origin, "rpy", (0.0, 0.0, 0.0)),
                    axis=_vector(joint.find("axis"), "xyz", (1.0, 0.0, 0.0)),
                )
            )
        return cls(joints)

    @property
    def movable_names(self) -> tuple[str, ...]:
        return tuple(j.name for j in self.movable)

    @staticmethod
    def joint_transform(joint: JointFrame, position: float = 0.0) -> Transform:
        """Child link in parent link with the joint at ``position`` (rad or m)."""
        origin_rotation = quaternion_from_rpy(*joint.rpy)
        translation = np.asarray(joint.xyz, dtype=float)
        rotation = origin_rotation
        axis = np.asarray(joint.axis, dtype=float)
        axis = axis / np.linalg.norm(axis)
        if joint.kind in ("revolute", "continuous"):
            half = position / 2
            s = math.sin(half)
            about_axis = (axis[0] * s, axis[1] * s, axis[2] * s, math.cos(half))
            rotation = quaternion_multiply(origin_rotation, about_axis)
        elif joint.kind == "prismatic":
            translation = translation + rotate(origin_rotation, axis * position)
        return Transform(
            joint.parent,
            joint.child,
            (float(translation[0]), float(translation[1]), float(translation[2])),
            tuple(float(c) for c in rotation),
        )

    def static_transforms(self) -> list[Transform]:
        """The transforms of the fixed joints (``/tf_static``)."""
        return [self.joint_transform(joint) for joint in self.fixed]

    def moving_transforms(self, positions: Mapping[str, float]) -> list[Transform]:
        """The transforms of every movable joint at ``positions`` (by joint name; a joint not
        given is at 0)."""
        return [self.joint_transform(j, float(positions.get(j.name, 0.0))) for j in self.movable]

    def given_transforms(self, positions: Mapping[str, float]) -> list[Transform]:
        """The transforms of the movable joints that ``positions`` names, at those positions:
        what robot_state_publisher publishes on ``/tf`` for one joint_states (a joint the
        message leaves out is left out; a name the description lacks is ignored)."""
        return [
            self.joint_transform(j, float(positions[j.name]))
            for j in self.movable
            if j.name in positions
        ]


def poses_in(
    transforms: Iterable[Transform], root: str
) -> dict[str, tuple[np.ndarray, Quaternion]]:
    """Every frame's pose in ``root`` (origin m, xyzw rotation), chaining the parent -> child
    ``transforms`` out from ``root``, as a TF lookup does; ValueError for a frame that does
    not reach ``root``."""
    by_child = {t.child: t for t in transforms}
    poses: dict[str, tuple[np.ndarray, Quaternion]] = {root: (np.zeros(3), (0.0, 0.0, 0.0, 1.0))}

    def pose_of(frame: str, seen: tuple[str, ...] = ()) -> tuple[np.ndarray, Quaternion]:
        if frame in poses:
            return poses[frame]
        if frame not in by_child or frame in seen:
            raise ValueError(f"frame {frame!r} does not reach {root!r}")
        transform = by_child[frame]
        origin, orientation = pose_of(transform.parent, (*seen, frame))
        poses[frame] = (
            origin + rotate(orientation, transform.translation),
            quaternion_multiply(orientation, transform.rotation),
        )
        return poses[frame]

    for frame in by_child:
        pose_of(frame)
    return poses


def with_prefix(transforms: Sequence[Transform], prefix: str) -> list[Transform]:
    """``transforms`` with ``prefix`` before every frame name, as robot_state_publisher's
    ``frame_prefix`` (empty: unchanged)."""
    if not prefix:
        return list(transforms)
    return [t._replace(parent=prefix + t.parent, child=prefix + t.child) for t in transforms]


def odometry_transform(position: Sequence[float], orientation: Sequence[float]) -> Transform:
    """``odom`` -> ``base_link`` from the odometry pose (position m, xyzw quaternion)."""
    x, y, z = (float(v) for v in position)
    qx, qy, qz, qw = (float(v) for v in orientation)
    return Transform(Frames.ODOM, Frames.BASE, (x, y, z), (qx, qy, qz, qw))


def twist_in_child_frame(
    rotation: Sequence[float], linear: Sequence[float], angular: Sequence[float]
) -> tuple[np.ndarray, np.ndarray]:
    """A twist measured in the parent frame (world velocities), expressed in the child frame
    whose orientation in the parent is ``rotation`` (xyzw): what nav_msgs/Odometry carries,
    its twist being "in the coordinate frame given by the child_frame_id"."""
    to_child = rotation_matrix(rotation).T
    return to_child @ np.asarray(linear, dtype=float), to_child @ np.asarray(angular, dtype=float)
