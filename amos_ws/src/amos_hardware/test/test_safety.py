"""The arming supervisor: limp until armed, a smooth ramp to standing, commands, holds (pure)."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from amos_hardware.safety import Mode, TorqueSupervisor, smooth_ramp

STANDING = np.zeros(20)


def _supervisor(arm_s: float = 2.0, timeout_s: float = 0.5) -> TorqueSupervisor:
    return TorqueSupervisor(STANDING, arm_duration_s=arm_s, command_timeout_s=timeout_s)


def test_the_robot_is_limp_and_nothing_is_written_until_armed() -> None:
    supervisor = _supervisor()
    supervisor.command(0.0, np.full(20, 0.3))
    assert supervisor.mode is Mode.LIMP
    assert supervisor.goal(0.1) is None


def test_arming_starts_at_the_present_posture_and_reaches_standing_without_a_jump() -> None:
    supervisor = _supervisor(arm_s=2.0)
    present = np.linspace(-0.5, 0.5, 20)
    supervisor.arm(10.0, present)
    ticks = [supervisor.goal(10.0 + k / 14) for k in range(0, 30)]
    assert np.allclose(ticks[0], present)
    steps = [np.max(np.abs(b - a)) for a, b in itertools.pairwise(ticks)]
    # The largest step of 3s^2 - 2s^3 over 2 s at 14 Hz: slope 1.5 at s = 0.5, times the
    # 0.5 rad distance, times 1/28 of the ramp per tick = 0.0268 rad.
    assert max(steps) <= 1.5 * 0.5 / 28 + 1e-9
    assert np.allclose(ticks[-1], STANDING)
    assert supervisor.mode is Mode.ARMED


def test_an_unknown_joint_angle_starts_the_ramp_at_standing() -> None:
    supervisor = _supervisor()
    present = np.full(20, 0.4)
    present[3] = np.nan
    supervisor.arm(0.0, present)
    goal = supervisor.goal(0.0)
    assert goal[3] == 0.0 and goal[0] == pytest.approx(0.4)


def test_once_armed_the_newest_command_is_followed_and_standing_after_the_timeout() -> None:
    supervisor = _supervisor(arm_s=1.0, timeout_s=0.5)
    supervisor.arm(0.0, STANDING)
    supervisor.command(0.5, np.full(20, 0.2))  # during the ramp: not followed afterwards
    assert np.allclose(supervisor.goal(1.1), STANDING)
    supervisor.command(1.2, np.full(20, 0.3))
    assert np.allclose(supervisor.goal(1.3), 0.3)
    assert np.allclose(supervisor.goal(1.7), 0.3)  # 0.5 s after the command: still fresh
    assert np.allclose(supervisor.goal(1.71), STANDING)
    assert supervisor.timed_out


def test_a_hold_keeps_standing_whatever_is_commanded_until_armed_again() -> None:
    supervisor = _supervisor(arm_s=0.5)
    supervisor.arm(0.0, STANDING)
    supervisor.goal(0.6)
    supervisor.hold("TR1 (servo 1) stopped answering")
    supervisor.command(0.7, np.full(20, 0.3))
    assert np.allclose(supervisor.goal(0.8), STANDING)
    assert supervisor.reason.startswith("TR1")
    supervisor.arm(1.0, STANDING)
    supervisor.command(1.6, np.full(20, 0.3))
    assert np.allclose(supervisor.goal(1.6), 0.3)


def test_going_limp_is_latched_and_a_hold_does_not_arm() -> None:
    supervisor = _supervisor()
    supervisor.arm(0.0, STANDING)
    supervisor.go_limp("~/torque_off")
    supervisor.hold("a fault")
    supervisor.command(5.0, np.full(20, 0.1))
    assert supervisor.mode is Mode.LIMP and supervisor.goal(5.0) is None


def test_the_ramp_is_smooth_at_both_ends() -> None:
    assert smooth_ramp(-1.0) == 0.0 and smooth_ramp(2.0) == 1.0
    assert smooth_ramp(0.5) == 0.5
    assert smooth_ramp(0.01) == pytest.approx(3e-4, rel=0.01)  # slope 0 at the start
