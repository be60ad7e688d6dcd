"""Joint angles <-> servo units: each servo's direction and offset, and the joint limits in counts.

A joint's angle q (radians, zero = the standing posture, docs/interfaces.md) is the servo's
angle through the calibration of that servo:

    servo angle = offset + direction * q          (direction +1 or -1, offset in rad)
    counts      = 2048 + round(servo angle * 4096 / 2 pi)

and back, q = direction * ((counts - 2048) * 2 pi / 4096 - offset). Velocities and efforts take
the direction's sign only. Pure (numpy); docs/hardware.md says how the offsets are measured.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from amos_common.robot import JOINT_LIMITS, JOINT_NAMES

from amos_hardware.control_table import (
    AMPERE_PER_CURRENT_UNIT,
    CENTRE_COUNTS,
    COUNTS_PER_TURN,
    RAD_PER_COUNT,
    RAD_S_PER_VELOCITY_UNIT,
    TORQUE_CONSTANT_NM_PER_A,
)

JOINT_COUNT = len(JOINT_NAMES)
#: Protocol 2.0 device IDs a servo may have (0xFD..0xFF are reserved: broadcast and the like).
MAX_SERVO_ID = 252


@dataclass(frozen=True)
class Calibration:
    """The servo ID, direction and offset of every joint, in the order of JOINT_NAMES."""

    ids: tuple[int, ...] = tuple(range(1, JOINT_COUNT + 1))
    directions: tuple[int, ...] = (1,) * JOINT_COUNT
    offsets_rad: tuple[float, ...] = (0.0,) * JOINT_COUNT

    def __post_init__(self) -> None:
        for name, values in (
            ("servo_ids", self.ids),
            ("servo_directions", self.directions),
            ("servo_offsets_rad", self.offsets_rad),
        ):
            if len(values) != JOINT_COUNT:
                raise ValueError(
                    f"{name} needs {JOINT_COUNT} values (one per joint), got {len(values)}"
                )
        bad_ids = [i for i in self.ids if not 0 <= i <= MAX_SERVO_ID]
        if bad_ids:
            raise ValueError(f"servo_ids must lie in 0..{MAX_SERVO_ID}, got {bad_ids}")
        if len(set(self.ids)) != len(self.ids):
            raise ValueError(f"servo_ids must be unique, got {list(self.ids)}")
        if any(d not in (1, -1) for d in self.directions):
            raise ValueError(f"servo_directions must be +1 or -1, got {list(self.directions)}")
        if any(not math.isfinite(o) or abs(o) > math.pi for o in self.offsets_rad):
            raise ValueError(
                f"servo_offsets_rad must be finite and within [-pi, pi], got {self.offsets_rad}"
            )

    @property
    def _direction(self) -> np.ndarray:
        return np.asarray(self.directions, dtype=float)

    def counts_of(self, q: np.ndarray | Sequence[float]) -> np.ndarray:
        """Goal counts of the 20 servos for the joint angles ``q`` (no clamping)."""
        servo = np.asarray(self.offsets_rad) + self._direction * np.asarray(q, dtype=float)
        return CENTRE_COUNTS + np.round(servo * COUNTS_PER_TURN / (2.0 * math.pi)).astype(int)

    def angles_of(self, counts: np.ndarray | Sequence[float]) -> np.ndarray:
        """Joint angles (rad) of the 20 servos' Present Position ``counts``."""
        servo = (np.asarray(counts, dtype=float) - CENTRE_COUNTS) * RAD_PER_COUNT
        return self._direction * (servo - np.asarray(self.offsets_rad))

    def velocities_of(self, units: np.ndarray | Sequence[float]) -> np.ndarray:
        """Joint velocities (rad/s) of the servos' Present Velocity (0.229 rpm units)."""
        return self._direction * np.asarray(units, dtype=float) * RAD_S_PER_VELOCITY_UNIT

    def efforts_of(self, units: np.ndarray | Sequence[float]) -> np.ndarray:
        """Joint torques (N m) estimated from the servos' Present Current (2.69 mA units)."""
        amperes = np.asarray(units, dtype=float) * AMPERE_PER_CURRENT_UNIT
        return self._direction * amperes * TORQUE_CONSTANT_NM_PER_A

    def count_limits(self) -> tuple[np.ndarray, np.ndarray]:
        """(lowest, highest) goal counts of each servo: the joint limits through the calibration
        (a reversed servo's lowest count is its joint's upper limit)."""
        lower = np.array([JOINT_LIMITS[name][0] for name in JOINT_NAMES])
        upper = np.array([JOINT_LIMITS[name][1] for name in JOINT_NAMES])
        a, b = self.counts_of(lower), self.counts_of(upper)
        return np.minimum(a, b), np.maximum(a, b)

    def goal_counts(self, q: np.ndarray | Sequence[float]) -> np.ndarray:
        """Goal counts for ``q``, clamped to the joint limits in counts."""
        low, high = self.count_limits()
        return np.clip(self.counts_of(q), low, high)

    def offsets_for_standing(self, counts: np.ndarray | Sequence[float]) -> tuple[float, ...]:
        """The offsets that make the present ``counts`` read as q = 0 (the standing posture)."""
        servo = (np.asarray(counts, dtype=float) - CENTRE_COUNTS) * RAD_PER_COUNT
        return tuple(float(round(x, 6)) for x in servo)
