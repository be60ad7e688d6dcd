"""What the servos are told each tick: limp, arming, following the controller, or holding.

The robot is never moved unasked (docs/hardware.md, "Arming and E-stop"):

- ``LIMP``: torque off, no goal written. Where the bridge starts (unless ``torque_on_start``),
  and where ``~/torque_off``, a lost port or a reboot put it; it stays there, latched, until
  ``~/torque_on``.
- ``ARMING``: torque has just come on with goal = present position; the goal then moves from
  where the joints were to the standing posture over ``arm_duration_s`` (a smooth ramp, no jump).
- ``ARMED``: the goal is the newest valid joint command; without one for ``command_timeout_s``
  the standing posture.
- ``HOLDING``: a fault (a servo that stopped answering, a hardware error): the standing posture,
  whatever the controller says, until ``~/torque_on`` arms again or ``~/reboot`` goes limp.

Pure (numpy): the node feeds it the time, the joint angles and the commands, and writes what
:meth:`TorqueSupervisor.goal` returns.
"""

from __future__ import annotations

import enum
import math

import numpy as np


class Mode(enum.Enum):
    LIMP = "limp"
    ARMING = "arming"
    ARMED = "armed"
    HOLDING = "holding"


def smooth_ramp(fraction: float) -> float:
    """0 -> 1 with zero slope at both ends (3s^2 - 2s^3), for s clipped to [0, 1]."""
    s = min(max(fraction, 0.0), 1.0)
    return s * s * (3.0 - 2.0 * s)


class TorqueSupervisor:
    """The bridge's arming state and the goal it writes each tick."""

    def __init__(
        self, standing: np.ndarray, arm_duration_s: float, command_timeout_s: float
    ) -> None:
        if arm_duration_s <= 0 or command_timeout_s <= 0:
            raise ValueError("arm_duration_s and command_timeout_s must be positive")
        self.standing = np.asarray(standing, dtype=float).copy()
        self.arm_duration_s = float(arm_duration_s)
        self.command_timeout_s = float(command_timeout_s)
        self.mode = Mode.LIMP
        #: Why the robot is limp or holding (empty while arming or armed).
        self.reason = "not armed yet"
        self._ramp_start = self.standing.copy()
        self._ramp_t0 = 0.0
        self._command: np.ndarray | None = None
        self._command_time = -math.inf
        #: True while ARMED and holding the standing posture for want of a command.
        self.timed_out = False

    @property
    def torque_on(self) -> bool:
        return self.mode is not Mode.LIMP

    def arm(self, now: float, present: np.ndarray) -> None:
        """Torque has come on with goal = ``present``: ramp from there to standing. Joints whose
        angle is unknown (NaN) start at the standing posture."""
        present = np.asarray(present, dtype=float)
        self._ramp_start = np.where(np.isfinite(present), present, self.standing)
        self._ramp_t0 = now
        self._command = None
        self._command_time = -math.inf
        self.mode = Mode.ARMING
        self.reason = ""

    def go_limp(self, reason: str) -> None:
        """Torque is off: nothing is written until :meth:`arm`."""
        self.mode = Mode.LIMP
        self.reason = reason
        self.timed_out = False

    def hold(self, reason: str) -> None:
        """A fault: hold the standing posture until re-armed (no effect while limp)."""
        if self.mode is Mode.LIMP:
            return
        if self.mode is not Mode.HOLDING:
            self.reason = reason
        self.mode = Mode.HOLDING
        self.timed_out = False

    def command(self, now: float, target: np.ndarray) -> None:
        """A valid joint command arrived (20 joint angles)."""
        self._command = np.asarray(target, dtype=float).copy()
        self._command_time = now

    def goal(self, now: float) -> np.ndarray | None:
        """The 20 joint angles to write this tick, or None (limp: write nothing)."""
        if self.mode is Mode.LIMP:
            return None
        if self.mode is Mode.HOLDING:
            return self.standing.copy()
        if self.mode is Mode.ARMING:
            fraction = (now - self._ramp_t0) / self.arm_duration_s
            if fraction < 1.0:
                weight = smooth_ramp(fraction)
                return self._ramp_start + weight * (self.standing - self._ramp_start)
            self.mode = Mode.ARMED
        fresh = (
            self._command is not None
            and self._command_time >= self._ramp_t0 + self.arm_duration_s
            and now - self._command_time <= self.command_timeout_s
        )
        self.timed_out = not fresh
        return self._command.copy() if fresh else self.standing.copy()
