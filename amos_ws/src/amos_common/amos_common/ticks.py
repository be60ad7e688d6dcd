"""Once-per-tick joining of several inputs (pure Python, no rclpy)."""

from __future__ import annotations

from collections.abc import Iterable


class TickJoiner:
    """Collects one value per named input and releases them together once all have arrived.

    Each node computes once per tick, when its input for that tick arrives: with several input
    topics, a tick is complete when every topic has delivered since the last release. A topic that
    delivers twice before the others overwrites its value (the newest wins) and is counted in
    ``overwritten``.
    """

    def __init__(self, names: Iterable[str]) -> None:
        self._names = tuple(names)
        if not self._names:
            raise ValueError("TickJoiner needs at least one input name")
        self._values: dict[str, float] = {}
        self.overwritten = 0

    def offer(self, name: str, value: float) -> dict[str, float] | None:
        """Record ``value`` for ``name``; return every input's value when the tick is complete."""
        if name not in self._names:
            raise ValueError(f"unknown input {name!r}; expected one of {self._names}")
        if name in self._values:
            self.overwritten += 1
        self._values[name] = value
        if len(self._values) < len(self._names):
            return None
        complete, self._values = self._values, {}
        return complete
