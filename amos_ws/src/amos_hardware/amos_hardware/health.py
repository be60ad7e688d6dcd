"""Each servo's health as the bus reads it: answering or not since when, its hardware error bits,
its temperature and voltage; and the faults that make the bridge hold the standing posture.

Pure (no rclpy, no SDK): the node feeds it each tick's :class:`~amos_hardware.servo_bus.ServoRead`
and reports what it says on /diagnostics.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from amos_hardware.control_table import (
    BUS_WATCHDOG_TRIPPED,
    VOLT_PER_VOLTAGE_UNIT,
    hardware_error_names,
)
from amos_hardware.servo_bus import ServoRead, ServoState

#: A servo silent for longer than this (s) makes the bridge hold the standing posture.
SILENT_HOLD_S = 0.5
#: With torque on, a tick that starts later than this share of the Bus Watchdog period after
#: the one before is logged: a little more and the servos would have stopped.
LATE_TICK_SHARE = 0.5


def late_tick_warning(gap_s: float, watchdog_s: float, torque_on: bool) -> str | None:
    """The warning for a tick that starts ``gap_s`` after the previous one (None if on time
    or limp): the bridge's process was held up (a loaded host, a blocking call)."""
    if not torque_on or gap_s <= LATE_TICK_SHARE * watchdog_s:
        return None
    return (
        f"a tick began {gap_s:.3f} s after the one before: the bridge was held up, and the "
        f"servos' Bus Watchdog stops them after {watchdog_s} s without a packet"
    )


@dataclass
class ServoHealth:
    joint: str
    state: ServoState | None = None
    last_good_s: float = -math.inf
    silent_since: float | None = None

    @property
    def hardware_error(self) -> int:
        return 0 if self.state is None else self.state.hardware_error

    @property
    def watchdog_tripped(self) -> bool:
        return self.state is not None and self.state.watchdog == BUS_WATCHDOG_TRIPPED

    def label(self, dxl_id: int) -> str:
        return f"{self.joint} (servo {dxl_id})"


class BusHealth:
    """The health of every servo, by ID."""

    def __init__(self, joints_by_id: dict[int, str]) -> None:
        self.servos = {dxl_id: ServoHealth(joint) for dxl_id, joint in joints_by_id.items()}

    def update(self, now: float, read: ServoRead) -> list[str]:
        """Take one tick's read; returns what changed for the worse, one line each (to log)."""
        news = []
        for dxl_id, health in self.servos.items():
            state = read.states.get(dxl_id)
            if state is not None:
                if state.hardware_error and state.hardware_error != health.hardware_error:
                    names = ", ".join(hardware_error_names(state.hardware_error))
                    news.append(f"{health.label(dxl_id)}: hardware error: {names}")
                tripped = state.watchdog == BUS_WATCHDOG_TRIPPED
                if tripped and not health.watchdog_tripped:
                    news.append(f"{health.label(dxl_id)}: its Bus Watchdog tripped (it stopped)")
                health.state = state
                health.last_good_s = now
                health.silent_since = None
            elif dxl_id in read.silent and health.silent_since is None:
                health.silent_since = now
                news.append(f"{health.label(dxl_id)} does not answer")
        return news

    def forget(self, ids: list[int] | tuple[int, ...]) -> None:
        """Start afresh for ``ids`` (after a reboot or a new port)."""
        for dxl_id in ids:
            self.servos[dxl_id] = ServoHealth(self.servos[dxl_id].joint)

    def silent(self) -> list[int]:
        return [i for i, h in self.servos.items() if h.silent_since is not None]

    def in_error(self) -> list[int]:
        return [i for i, h in self.servos.items() if h.hardware_error]

    def problems(self, now: float) -> list[str]:
        """One line per servo that does not answer or reports a hardware error."""
        lines = []
        for dxl_id, health in self.servos.items():
            if health.silent_since is not None:
                lines.append(
                    f"{health.label(dxl_id)} not answering for {now - health.silent_since:.1f} s"
                )
            if health.hardware_error:
                names = ", ".join(hardware_error_names(health.hardware_error))
                lines.append(f"{health.label(dxl_id)} hardware error: {names}")
            if health.watchdog_tripped:
                lines.append(f"{health.label(dxl_id)} Bus Watchdog tripped: ~/torque_on re-arms")
        return lines

    def hold_reason(self, now: float) -> str | None:
        """Why the robot must hold the standing posture now, or None."""
        for dxl_id, health in self.servos.items():
            if health.silent_since is not None and now - health.silent_since > SILENT_HOLD_S:
                return f"{health.label(dxl_id)} stopped answering"
            if health.hardware_error:
                names = ", ".join(hardware_error_names(health.hardware_error))
                return f"{health.label(dxl_id)} reports a hardware error ({names})"
            if health.watchdog_tripped:
                return f"{health.label(dxl_id)}'s Bus Watchdog tripped"
        return None

    def values(self, now: float) -> dict[str, object]:
        """Per joint: temperature, voltage, hardware error and the age of the last good read."""
        values: dict[str, object] = {}
        for health in self.servos.values():
            key = health.joint
            state = health.state
            values[f"{key}.temperature_c"] = math.nan if state is None else state.temperature
            values[f"{key}.voltage_v"] = (
                math.nan if state is None else round(state.voltage * VOLT_PER_VOLTAGE_UNIT, 1)
            )
            values[f"{key}.hardware_error"] = (
                ", ".join(hardware_error_names(health.hardware_error)) or "none"
            )
            age = now - health.last_good_s
            values[f"{key}.last_good_read_s"] = round(age, 3) if math.isfinite(age) else "never"
        return values
