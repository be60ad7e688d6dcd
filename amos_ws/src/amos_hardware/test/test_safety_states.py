"""The arming supervisor's reported state and its boundaries (amos_hardware.safety): the
survivors of scripts/mutate.sh safety (docs/testing.md). Expected values from the module
docstring's rules, by hand; times chosen so that the sums are exact in floating point."""

from __future__ import annotations

import numpy as np
import pytest
from amos_hardware.safety import Mode, TorqueSupervisor

STANDING = np.zeros(20)
COMMAND = np.full(20, 0.3)


def _armed_at_zero(arm_s: float = 1.0, timeout_s: float = 0.5) -> TorqueSupervisor:
    supervisor = TorqueSupervisor(STANDING, arm_duration_s=arm_s, command_timeout_s=timeout_s)
    supervisor.arm(0.0, np.zeros(20))
    return supervisor


@pytest.mark.parametrize(("arm_s", "timeout_s"), [(0.0, 1.0), (1.0, 0.0), (-1.0, -1.0)])
def test_a_duration_that_is_not_positive_is_refused(arm_s: float, timeout_s: float) -> None:
    with pytest.raises(
        ValueError, match=r"^arm_duration_s and command_timeout_s must be positive$"
    ):
        TorqueSupervisor(STANDING, arm_duration_s=arm_s, command_timeout_s=timeout_s)


def test_a_new_supervisor_says_why_it_is_limp_and_has_not_timed_out() -> None:
    supervisor = TorqueSupervisor(STANDING, arm_duration_s=1.0, command_timeout_s=0.5)
    assert supervisor.reason == "not armed yet"
    assert supervisor.timed_out is False


def test_arming_clears_the_reason_and_going_limp_sets_it() -> None:
    supervisor = _armed_at_zero()
    assert supervisor.reason == ""
    supervisor.go_limp("~/torque_off")
    assert supervisor.reason == "~/torque_off"


@pytest.mark.parametrize("leave", ["go_limp", "hold"])
def test_leaving_armed_clears_timed_out(leave: str) -> None:
    supervisor = _armed_at_zero()
    supervisor.goal(2.0)  # armed, no command: standing for want of one
    assert supervisor.timed_out is True
    getattr(supervisor, leave)("a fault")
    assert supervisor.timed_out is False


def test_the_ramp_ends_exactly_after_arm_duration_and_a_command_then_is_followed() -> None:
    supervisor = _armed_at_zero(arm_s=1.0)
    supervisor.command(1.0, COMMAND)  # at t0 + arm_duration_s: not a command of the ramp
    assert np.array_equal(supervisor.goal(1.0), COMMAND)
    assert supervisor.mode is Mode.ARMED


def test_a_command_sent_during_the_ramp_is_not_followed_after_it() -> None:
    supervisor = _armed_at_zero(arm_s=1.0, timeout_s=0.5)
    supervisor.command(0.75, COMMAND)
    # At 1.0 the command is only 0.25 s old, but it came during the ramp: standing.
    assert np.array_equal(supervisor.goal(1.0), STANDING)
    assert supervisor.timed_out is True


def test_goals_are_float_angles_whatever_numbers_came_in() -> None:
    supervisor = TorqueSupervisor([0] * 20, arm_duration_s=1.0, command_timeout_s=0.5)
    supervisor.arm(0.0, [0] * 20)
    supervisor.command(1.0, [1] * 20)
    followed = supervisor.goal(1.0)
    assert followed.dtype == np.float64 and np.array_equal(followed, np.ones(20))
    supervisor.hold("a fault")
    holding = supervisor.goal(1.1)
    assert holding.dtype == np.float64 and np.array_equal(holding, np.zeros(20))
