"""The obstacle neurons: IR1..IR6 -> obstacle_left, obstacle_right (golden values measured with
``measure_obstacle_characteristics``; docs/preprocessing.md)."""

import math
from dataclasses import replace

import numpy as np
import pytest
from amos_preprocess.obstacle import (
    DEFAULT_OBSTACLE_WEIGHTS,
    ObstacleNetwork,
    ObstacleWeights,
    measure_obstacle_characteristics,
    side_inputs,
)


@pytest.fixture
def measured():
    # Measured anew for each test (0.06 s): mutmut 3 credits the calls made while a fixture is
    # set up to the first test that asks for it, so a module-wide fixture left the later tests
    # out of every mutant's run (docs/testing.md).
    return measure_obstacle_characteristics()


def test_golden_thresholds_of_the_default_weights(measured):
    """With W_s = 6 the folds lie at drives −2.585 and −3.415 (model of one logistic neuron):
    on at x = (−2.585 + 3.685)/5.5 = 0.200, off at (−3.415 + 3.685)/5.5 = 0.049; the slow
    ramps (1e-4 per tick) measure 0.213 and 0.045 (the neuron lags the ramp)."""
    pin = "regression pin, measured by measure_obstacle_characteristics on this code"
    assert measured["on_threshold"] == pytest.approx(0.213, abs=0.002), pin
    assert measured["off_threshold"] == pytest.approx(0.045, abs=0.002), pin
    assert measured["hysteresis_width"] == pytest.approx(0.168, abs=0.003), pin


def _folds_of_one_neuron(self_weight: float) -> tuple[float, float]:
    """The drives d at which a = W sigma(a) + d gains or loses its 'on' fixed point: where
    W sigma'(a) = 1, i.e. sigma = (1 -/+ sqrt(1 - 4/W)) / 2 (worked by hand, not by the module)."""
    root = math.sqrt(1.0 - 4.0 / self_weight)
    drives = []
    for s in ((1.0 - root) / 2.0, (1.0 + root) / 2.0):
        a = math.log(s / (1.0 - s))
        drives.append(a - self_weight * s)
    return drives[0], drives[1]


def test_the_thresholds_lie_beside_the_folds_of_the_bistable_neuron(measured):
    """An independent oracle for the pins above: the slow ramp switches on just after the upper
    fold and off just before the lower one (the neuron lags the ramp, and the other neuron's
    resting activity inhibits a little), never on the wrong side of a fold."""
    w = DEFAULT_OBSTACLE_WEIGHTS
    switch_on, switch_off = _folds_of_one_neuron(w.self_weight)
    x_on = (switch_on - w.bias) / w.input_weight  # 0.200 with the defaults
    x_off = (switch_off - w.bias) / w.input_weight  # 0.049
    assert x_on <= measured["on_threshold"] <= x_on + 0.02
    assert x_off - 0.01 <= measured["off_threshold"] <= x_off


def test_golden_timing_of_the_default_weights(measured):
    assert measured["step_on_ticks"] == 1  # a full reading answers at once
    assert measured["shortest_pulse_ticks"] == 1
    assert measured["release_ticks"] == 8  # a dropout of up to 7 ticks is bridged


def test_the_side_that_is_on_holds_the_other_off(measured):
    assert measured["held_off_by_other"] == 1.0
    assert measured["tie_winner_output"] == 0.0


def test_a_weaker_cross_inhibition_lets_a_strong_reading_through():
    weak = measure_obstacle_characteristics(replace(DEFAULT_OBSTACLE_WEIGHTS, cross_weight=1.5))
    assert weak["held_off_by_other"] == 0.0


def test_at_rest_and_under_sensor_noise_the_outputs_are_exactly_zero():
    """IR noise of the simulation: σ = 0.01, clipped at 0; 100 000 ticks never switch it on."""
    network = ObstacleNetwork()
    rng = np.random.default_rng(0)
    readings = np.clip(rng.normal(0.0, 0.01, size=(100_000, 6)), 0.0, 1.0)
    assert max(max(network.step(r)) for r in readings) == 0.0


def test_a_dropout_shorter_than_the_release_is_bridged():
    network = ObstacleNetwork()
    for _ in range(30):
        network.step_sides(0.5, 0.0)
    outputs = [network.step_sides(0.0, 0.0)[0] for _ in range(7)]
    assert min(outputs) > 0.0
    assert network.step_sides(0.5, 0.0)[0] > 0.5


def test_the_output_grows_as_the_obstacle_comes_closer():
    network = ObstacleNetwork()
    held = []
    for x in (0.3, 0.5, 0.8, 1.0):
        for _ in range(30):
            out = network.step_sides(x, 0.0)[0]
        held.append(out)
    assert held == sorted(held) and held[0] > 0.5 and held[-1] > 0.95


def test_each_side_reads_its_nearest_sensor_the_rear_ones_weighted():
    # IR1..IR6 = front-right, front-left, front-part right/left, rear-part right/left.
    assert side_inputs([0.1, 0.2, 0.3, 0.4, 0.5, 0.6]) == (0.6, 0.5)
    assert side_inputs([0.1, 0.2, 0.3, 0.4, 0.5, 0.6], rear_side_weight=0.5) == (0.4, 0.3)
    assert side_inputs([2.0, -1.0, 0, 0, 0, 0]) == (0.0, 1.0)  # clipped to [0, 1]
    network = ObstacleNetwork(replace(DEFAULT_OBSTACLE_WEIGHTS, rear_side_weight=0.0))
    for _ in range(10):
        assert network.step([0, 0, 0, 0, 1.0, 1.0]) == (0.0, 0.0)


def test_left_readings_drive_the_left_output_only():
    network = ObstacleNetwork()
    for _ in range(5):
        left, right = network.step([0.0, 0.6, 0.0, 0.0, 0.0, 0.0])
    assert left > 0.5 and right == 0.0


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"input_weight": 0.0}, "input_weight"),
        ({"self_weight": -1.0}, "self_weight"),
        ({"cross_weight": -1.0}, "cross_weight"),
        ({"rear_side_weight": 1.5}, "rear_side_weight"),
        ({"output_threshold": 1.0}, "output_threshold"),
        ({"bias": math.nan}, "finite"),
    ],
)
def test_unusable_weights_are_refused(changes, message):
    with pytest.raises(ValueError, match=message):
        ObstacleNetwork(ObstacleWeights(**changes))


@pytest.mark.parametrize("bad", [[0.0] * 5, [math.nan] + [0.0] * 5])
def test_missing_or_non_finite_readings_are_refused_and_the_state_kept(bad):
    network = ObstacleNetwork()
    network.step([0.0, 1.0, 0.0, 0.0, 0.0, 0.0])
    before = network.activations
    with pytest.raises(ValueError):
        network.step(bad)
    assert network.activations == before
