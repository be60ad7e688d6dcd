"""measure_obstacle_characteristics drives the network exactly as its docstring says
(amos_preprocess.obstacle): checked on stand-in networks whose outputs are scripted, so that the
inputs the probe gives and what it makes of the outputs are seen directly. The real network with
its default weights saturates and switches in a tick, and cannot tell, for example, a hold at
x_L = 1 from one at 2, or a side on for one tick of a phase from one on at its end (survivors
of scripts/mutate.sh obstacle, docs/testing.md)."""

from __future__ import annotations

import math

import pytest
from amos_preprocess import obstacle
from amos_preprocess.obstacle import DEFAULT_OBSTACLE_WEIGHTS, measure_obstacle_characteristics

RAMP = [k * 1e-4 for k in range(10_001)]  # 1e-4 a tick over [0, 1], both ends included
HOLD = 200  # ticks of each hold


class ScriptedNetwork:
    """Records every call; o_L is ``left(x_L, x_R, self)`` (o_R is 0), which may look at
    ``resets`` (so far), ``since_reset`` (ticks before this one since the last reset),
    ``previous`` (the last call's inputs) and ``run`` (ticks at x_L = 1 in a row, this one
    included)."""

    def __init__(self, left) -> None:
        self.left = left
        self.calls: list = []
        self.resets = self.since_reset = self.run = 0
        self.previous: tuple[float, float] | None = None

    def __call__(self, weights):  # stands in for the class: the probe builds one network
        return self

    def reset(self) -> None:
        self.calls.append("reset")
        self.resets += 1
        self.since_reset = self.run = 0
        self.previous = None

    def step_sides(self, x_left: float, x_right: float) -> tuple[float, float]:
        self.run = self.run + 1 if x_left == 1.0 else 0
        output = self.left(x_left, x_right, self)
        self.calls.append((x_left, x_right))
        self.since_reset += 1
        self.previous = (x_left, x_right)
        return output, 0.0


def _measure(monkeypatch, left):
    network = ScriptedNetwork(left)
    monkeypatch.setattr(obstacle, "ObstacleNetwork", network)
    return measure_obstacle_characteristics(DEFAULT_OBSTACLE_WEIGHTS), network.calls


def test_the_probe_gives_the_inputs_of_its_docstring_phase_by_phase(monkeypatch) -> None:
    # o_L on while x_L >= 0.5, whatever the other side: each phase ends where it should.
    measured, calls = _measure(monkeypatch, lambda x_left, x_right, net: float(x_left >= 0.5))
    up = [(x, 0.0) for x in RAMP if x < 0.5] + [(0.5, 0.0)]
    down = [(x, 0.0) for x in reversed(RAMP) if x >= 0.5] + [(0.4999, 0.0)]
    expected = [
        *up,  # the up-ramp from rest, the other side 0, until o_L > 0
        *[(1.0, 0.0)] * HOLD,  # the hold at 1
        *down,  # the down-ramp, until o_L = 0
        "reset",
        (1.0, 0.0),  # the step to 1: on at once
        *[(1.0, 0.0)] * HOLD,
        (0.0, 0.0),  # the drop to 0: off at once
        "reset",
        (1.0, 0.0),  # a pulse of one tick, then 100 ticks at 0
        *[(0.0, 0.0)] * 100,
        "reset",
        *[(0.0, 1.0)] * HOLD,  # the other side on
        *[(1.0, 1.0)] * HOLD,  # then this side's reading too
        "reset",
        (1.0, 0.0),  # the tie: this side a tick earlier
        *[(1.0, 1.0)] * HOLD,
    ]
    assert len(calls) == len(expected)
    mismatched = [
        k
        for k, (call, wanted) in enumerate(zip(calls, expected))
        if (call == "reset") != (wanted == "reset")
        or (wanted != "reset" and max(abs(a - b) for a, b in zip(call, wanted)) > 1e-9)
    ]
    assert not mismatched, [(k, calls[k], expected[k]) for k in mismatched[:5]]
    assert measured["shortest_pulse_ticks"] == 1.0
    assert measured["held_off_by_other"] == 0.0  # on in that phase (the script ignores x_R)


def test_a_pulse_may_switch_the_side_on_up_to_100_ticks_after_it_ends(monkeypatch) -> None:
    # In the pulses (from the second reset on), o_L comes on at the tick of index 102 only:
    # the last of the 100 ticks at 0 after a 3-tick pulse (a 2-tick pulse's trial ends at 101).
    def left(x_left, x_right, net):
        return float(net.resets >= 2 and net.since_reset == 102)

    measured, _ = _measure(monkeypatch, left)
    assert measured["shortest_pulse_ticks"] == 3.0


@pytest.mark.parametrize(("needed", "shortest"), [(19, 19.0), (20, math.inf)])
def test_pulses_are_tried_up_to_19_ticks_long(monkeypatch, needed, shortest) -> None:
    def left(x_left, x_right, net):
        return float(net.resets >= 2 and net.run >= needed)

    measured, _ = _measure(monkeypatch, left)
    assert measured["shortest_pulse_ticks"] == shortest


def test_a_side_on_at_any_tick_while_the_other_holds_it_is_not_held_off(monkeypatch) -> None:
    # o_L on only at the first tick of "this side's reading too", off for the 199 after.
    def left(x_left, x_right, net):
        return float((x_left, x_right) == (1.0, 1.0) and net.previous == (0.0, 1.0))

    measured, _ = _measure(monkeypatch, left)
    assert measured["held_off_by_other"] == 0.0
