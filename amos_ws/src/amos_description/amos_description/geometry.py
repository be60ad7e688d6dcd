"""Rotations and planar helpers shared by the simulation, the sensors and the analysis (numpy)."""

from __future__ import annotations

import math

import numpy as np


def rotation_matrix(quaternion: tuple[float, ...] | list[float] | np.ndarray) -> np.ndarray:
    """3x3 rotation matrix (body to world) of an xyzw quaternion."""
    x, y, z, w = quaternion
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def yaw_of(quaternion: tuple[float, ...] | list[float] | np.ndarray) -> float:
    """Heading (rad, about +z) of an xyzw quaternion."""
    x, y, z, w = quaternion
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def horizontal(vector: np.ndarray) -> np.ndarray:
    """The (x, y) part of a world vector."""
    return np.array([vector[0], vector[1]], dtype=float)
