"""The check every robot bridge applies to a joint command before it acts on it (pure Python).

A command names any subset of the 20 joints (the others keep their previous target). The whole
message is refused, with the reason, when it has no names, more or fewer positions than names,
an unknown or a duplicate name, a non-finite position, or a position more than
``LIMIT_TOLERANCE_RAD`` beyond its joint's limit (docs/interfaces.md, Joints); a smaller
overshoot is accepted, and the bridge clips it to the limit.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from amos_common.robot import JOINT_LIMITS, JOINT_NAMES

#: Commanded positions beyond a joint limit by at most this much are clipped to it (rounding);
#: farther out the command is refused as garbage.
LIMIT_TOLERANCE_RAD = 0.1

_INDEX = {name: i for i, name in enumerate(JOINT_NAMES)}


class CommandRefusedError(ValueError):
    """A joint command that no bridge may apply; the message says why."""


def checked_command(
    names: Sequence[str], positions: Sequence[float], previous: Sequence[float]
) -> list[float]:
    """The 20 joint targets after the command (``previous`` for the joints it does not name),
    or CommandRefusedError saying why the whole command is refused."""
    if not names:
        raise CommandRefusedError("no joint names")
    if len(names) != len(positions):
        raise CommandRefusedError(f"{len(names)} names but {len(positions)} positions")
    unknown = [n for n in names if n not in _INDEX]
    if unknown:
        raise CommandRefusedError(f"unknown joint names {unknown[:5]}")
    if len(set(names)) != len(names):
        raise CommandRefusedError("duplicate joint names")
    values = [float(p) for p in positions]
    if not all(math.isfinite(p) for p in values):
        raise CommandRefusedError("non-finite positions")
    outside = [
        name
        for name, p in zip(names, values)
        if p < JOINT_LIMITS[name][0] - LIMIT_TOLERANCE_RAD
        or p > JOINT_LIMITS[name][1] + LIMIT_TOLERANCE_RAD
    ]
    if outside:
        raise CommandRefusedError(f"positions far beyond the limits of {outside[:5]}")
    target = [float(p) for p in previous]
    for name, p in zip(names, values):
        target[_INDEX[name]] = p
    return target
