"""Checks applied to every value a node receives (pure Python, no rclpy)."""

from __future__ import annotations

import math


def checked_value(value: float, low: float, high: float, tolerance: float = 0.0) -> float:
    """Return ``value`` clipped to [low, high], or raise ValueError saying why it is refused.

    Values outside the range by at most ``tolerance`` are clipped (sensor noise); values farther
    out, NaN and ±inf are refused.
    """
    number = float(value)
    if not math.isfinite(number):
        raise ValueError(f"non-finite value {number}")
    if number < low - tolerance or number > high + tolerance:
        raise ValueError(f"value {number:g} outside the range [{low:g}, {high:g}]")
    return min(max(number, low), high)
