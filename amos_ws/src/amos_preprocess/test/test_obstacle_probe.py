"""measure_obstacle_characteristics on weight sets whose answers are known in closed form or by a
few ticks worked by hand (amos_preprocess.obstacle): the survivors of scripts/mutate.sh
obstacle in the probe (docs/testing.md). The default weights switch in one tick and saturate,
so they cannot show the probe's grid, its nan for "never" or a count of more than one tick."""

from __future__ import annotations

import math
from dataclasses import replace

import pytest
from amos_preprocess.obstacle import DEFAULT_OBSTACLE_WEIGHTS, measure_obstacle_characteristics


def _static_unit(threshold: float) -> dict[str, float]:
    """W_s = W_x = 0, W_in = 1, theta_O = 0.5: no memory, a_L = x_L - threshold in the tick of
    the reading, so o_L > 0 exactly when x_L > threshold (sigma(a) > 0.5 iff a > 0)."""
    weights = replace(
        DEFAULT_OBSTACLE_WEIGHTS,
        self_weight=0.0,
        cross_weight=0.0,
        input_weight=1.0,
        bias=-threshold,
    )
    return measure_obstacle_characteristics(weights)


@pytest.mark.parametrize(
    ("threshold", "on", "off"),
    [(0.50005, 0.5001, 0.5), (0.99985, 0.9999, 0.9998), (0.00005, 0.0001, 0.0)],
)
def test_the_ramps_report_the_grid_points_either_side_of_a_sharp_threshold(threshold, on, off):
    """The ramps step x by 1e-4 over [0, 1], both ends included: on at the first grid point
    above the threshold, off at the first one below it on the way down."""
    measured = _static_unit(threshold)
    assert measured["on_threshold"] == pytest.approx(on, abs=1e-9)
    assert measured["off_threshold"] == pytest.approx(off, abs=1e-9)
    assert measured["step_on_ticks"] == 1.0  # no memory: on in the tick of the reading
    assert measured["release_ticks"] == 1.0
    assert measured["shortest_pulse_ticks"] == 1.0


def test_a_threshold_just_above_the_ramps_end_is_never_reached():
    """x never exceeds 1 on the ramps (threshold 1.00005): nan, and no step or pulse at x = 1
    switches it on (inf)."""
    measured = _static_unit(1.00005)
    assert math.isnan(measured["on_threshold"])
    assert math.isnan(measured["hysteresis_width"])
    assert measured["step_on_ticks"] == math.inf
    assert measured["shortest_pulse_ticks"] == math.inf


def test_a_unit_on_already_at_zero_is_never_off_on_the_ramp_and_one_tick_is_its_shortest_pulse():
    # Threshold -0.00005: o_L > 0 at x = 0; the down-ramp ends at x = 0 without finding it off;
    # pulses are counted from one tick (a zero-tick pulse is no pulse).
    measured = _static_unit(-0.00005)
    assert measured["on_threshold"] == 0.0
    assert math.isnan(measured["off_threshold"])
    assert measured["release_ticks"] == math.inf
    assert measured["shortest_pulse_ticks"] == 1.0


def test_a_bistable_side_that_x_1_cannot_switch_on_is_never_found_on():
    """W_s = 6 with Theta = -8.5: at x = 1 the drive is 5.5 - 8.5 = -3.0, below the upper fold
    (-2.585, module docstring), so from rest no reading in [0, 1] switches it on; the hold at
    x = 1 leaves it off too, and the down-ramp cannot find a switch-off below x = 1."""
    measured = measure_obstacle_characteristics(replace(DEFAULT_OBSTACLE_WEIGHTS, bias=-8.5))
    assert math.isnan(measured["on_threshold"])
    assert not measured["off_threshold"] < 1.0
    assert measured["step_on_ticks"] == math.inf
    assert measured["shortest_pulse_ticks"] == math.inf


def test_a_weak_input_needs_two_ticks_of_reading_worked_by_hand():
    """W_in = 3, W_s = W_x = 6, Theta = -3.685, theta_O = 0.5. At rest a = Theta (W_s = W_x),
    sigma(Theta) = 0.0245 on both sides.
    Tick 1 at x_L = 1: a_L = 3 + 6(0.0245) - 6(0.0245) - 3.685 = -0.685, sigma = 0.335: off.
    Tick 2 at x_L = 1: a_L = 3 + 6(0.335) - 6(0.0245) - 3.685 = 1.18, sigma = 0.765: on.
    A one-tick pulse: tick 2 at x_L = 0 gives a_L = -1.82 (sigma 0.14), and from there the
    self-excitation (at most 6·0.14) never brings a_L back above 0: off for good. So the step
    takes 2 ticks and the shortest pulse is 2 ticks; a step of both sides together never
    switches the left on (a_L = a_R = -0.685 every tick: the self and cross terms cancel)."""
    measured = measure_obstacle_characteristics(replace(DEFAULT_OBSTACLE_WEIGHTS, input_weight=3.0))
    assert measured["step_on_ticks"] == 2.0
    assert measured["shortest_pulse_ticks"] == 2.0
