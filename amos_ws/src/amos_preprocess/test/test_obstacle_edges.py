"""The obstacle neurons' edges (amos_preprocess.obstacle): refusals by name, the limits of each
weight's range, the resting state, the two sides' symmetry; the survivors of
scripts/mutate.sh obstacle (docs/testing.md). Each expected value comes from the module's
docstring or the equations it states, worked by hand in the comments, not from its output."""

from __future__ import annotations

import math
from dataclasses import replace

import pytest
from amos_preprocess.obstacle import DEFAULT_OBSTACLE_WEIGHTS, ObstacleNetwork, ObstacleWeights


def _logistic(a: float) -> float:
    return 1.0 / (1.0 + math.exp(-a))


def test_a_non_finite_weight_is_refused_by_its_field_name() -> None:
    with pytest.raises(ValueError, match=r"^obstacle\.bias must be a finite number, got nan$"):
        ObstacleNetwork(ObstacleWeights(bias=math.nan))


@pytest.mark.parametrize("threshold", [0.0, 1.0])
def test_an_output_threshold_at_either_end_is_refused_as_such(threshold: float) -> None:
    # "strictly between 0 and 1": at 0 every resting sigma counts as on, at 1 it divides by 0.
    message = rf"^obstacle\.output_threshold must lie strictly between 0 and 1, got {threshold}$"
    with pytest.raises(ValueError, match=message):
        ObstacleNetwork(ObstacleWeights(output_threshold=threshold))


@pytest.mark.parametrize(
    "changes",
    [
        {"input_weight": 0.5},  # "> 0": any positive gain
        {"self_weight": 0.0},  # ">= 0": no self-excitation, no hysteresis, still a network
        {"cross_weight": 0.0},  # ">= 0": the sides independent
        {"rear_side_weight": 1.0},  # "in [0, 1]": the rear sensors count fully
        {"rear_side_weight": 0.0},
    ],
)
def test_weights_at_the_ends_of_their_documented_ranges_are_accepted(changes) -> None:
    ObstacleNetwork(replace(DEFAULT_OBSTACLE_WEIGHTS, **changes))


def test_a_wrong_number_of_readings_is_refused_listing_the_sensors() -> None:
    message = r"^need the 6 readings IR1, IR2, IR3, IR4, IR5, IR6, got 5$"
    with pytest.raises(ValueError, match=message):
        ObstacleNetwork().step([0.0] * 5)


def test_a_non_finite_reading_is_refused_by_its_sensor_label() -> None:
    with pytest.raises(ValueError, match=r"^IR3 must be a finite number, got nan$"):
        ObstacleNetwork().step([0.0, 0.0, math.nan, 0.0, 0.0, 0.0])


@pytest.mark.parametrize(
    ("inputs", "name"), [((math.nan, 0.0), "x_left"), ((0.0, math.inf), "x_right")]
)
def test_a_non_finite_side_input_is_refused_by_its_name(inputs, name) -> None:
    with pytest.raises(ValueError, match=rf"^{name} must be a finite number"):
        ObstacleNetwork().step_sides(*inputs)


def test_the_outputs_are_zero_before_the_first_step_and_after_a_reset() -> None:
    network = ObstacleNetwork()
    assert network.outputs == (0.0, 0.0)
    for _ in range(10):
        network.step_sides(1.0, 0.4)
    assert network.outputs[0] > 0.0  # on: the reset below has something to undo
    network.reset()
    assert network.outputs == (0.0, 0.0)
    assert network.activations == ObstacleNetwork().activations


def test_at_rest_with_the_defaults_each_activation_is_the_bias() -> None:
    # With W_s = W_x (6 and 6) the silent symmetric map is a = (W_s - W_x)·sigma(a) + Theta
    # = Theta: the resting activations are the bias itself, exactly.
    bias = DEFAULT_OBSTACLE_WEIGHTS.bias
    assert ObstacleNetwork().activations == (bias, bias)


def test_at_rest_is_the_off_fixed_point_of_the_silent_network() -> None:
    """W_s = 6, W_x = 2: both sides silent and equal, a = 4·sigma(a) + Theta. On
    [Theta, Theta + 1] the right side minus a falls (4·sigma' < 1 there) from 4·sigma(Theta) > 0
    to 4·sigma(-2.685) - 1 = -0.75: one root, the "off" state, found here by bisection."""
    weights = replace(DEFAULT_OBSTACLE_WEIGHTS, self_weight=6.0, cross_weight=2.0)
    theta = weights.bias
    low, high = theta, theta + 1.0
    for _ in range(200):
        middle = 0.5 * (low + high)
        if 4.0 * _logistic(middle) + theta - middle > 0.0:
            low = middle
        else:
            high = middle
    network = ObstacleNetwork(weights)
    rest = network.activations
    assert rest == pytest.approx((low, low), abs=1e-12)
    assert network.step_sides(0.0, 0.0) == (0.0, 0.0)
    assert network.activations == pytest.approx(rest, abs=1e-12)  # a fixed point: stays


def test_the_right_side_is_the_mirror_of_the_left() -> None:
    """The equations are the same for both sides with L and R swapped: swapped inputs give
    swapped outputs, to the bit, at every tick (each side on in turn, the other driven too)."""
    # Left on, a silence longer than the release (8 ticks), right on, then both driven.
    sequence = [(0.9, 0.3)] * 10 + [(0.0, 0.0)] * 20 + [(0.2, 0.8)] * 10 + [(0.6, 0.5)] * 5
    straight, mirrored = ObstacleNetwork(), ObstacleNetwork()
    seen_on = set()
    for x_left, x_right in sequence:
        left, right = straight.step_sides(x_left, x_right)
        assert mirrored.step_sides(x_right, x_left) == (right, left)
        assert mirrored.activations == straight.activations[::-1]
        seen_on |= {side for side, out in (("L", left), ("R", right)) if out > 0.0}
    assert seen_on == {"L", "R"}
