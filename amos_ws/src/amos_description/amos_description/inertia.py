"""Principal moments of inertia of the primitive shapes the robot is built from (pure)."""

from __future__ import annotations


def box_inertia(mass: float, size: tuple[float, float, float]) -> tuple[float, float, float]:
    """Principal moments (ixx, iyy, izz) of a solid box with edges ``size`` along x, y, z."""
    x, y, z = size
    return (mass * (y * y + z * z) / 12, mass * (x * x + z * z) / 12, mass * (x * x + y * y) / 12)


def cylinder_inertia(mass: float, radius: float, length: float) -> tuple[float, float, float]:
    """Principal moments of a solid cylinder whose axis is z."""
    side = mass * (3 * radius * radius + length * length) / 12
    return (side, side, mass * radius * radius / 2)


def sphere_inertia(mass: float, radius: float) -> tuple[float, float, float]:
    moment = 2 * mass * radius * radius / 5
    return (moment, moment, moment)
