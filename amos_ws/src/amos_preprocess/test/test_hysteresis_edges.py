"""The hysteresis network's edges: the refusals by name, the start, the threshold's equality,
the noise generator's clipping and the measurement's grid and never-on case
(amos_preprocess.hysteresis): the survivors of scripts/mutate.sh hysteresis (docs/testing.md).
Expected values from the docstrings, by hand."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from amos_preprocess.hysteresis import (
    DEFAULT_WEIGHTS,
    RAMP_STEP_PER_TICK,
    HysteresisNetwork,
    measure_characteristics,
    noisy_input,
    normalise,
)


def test_h1_must_excite_h2_strictly() -> None:
    with pytest.raises(ValueError, match=r"^weights.h1_to_h2 must be > 0"):
        replace(DEFAULT_WEIGHTS, h1_to_h2=0.0).validate()


def test_an_output_threshold_outside_zero_to_one_is_refused_by_name() -> None:
    with pytest.raises(ValueError, match=r"^weights.output_threshold must lie strictly between"):
        replace(DEFAULT_WEIGHTS, output_threshold=1.0).validate()


@pytest.mark.parametrize(
    ("raw", "low", "high", "name"),
    [(0.5, math.nan, 1.0, "raw_min"), (0.5, 0.0, math.inf, "raw_max"), (math.nan, 0, 1, "raw")],
)
def test_a_non_finite_reading_or_bound_is_refused_by_name(
    raw: float, low: float, high: float, name: str
) -> None:
    with pytest.raises(ValueError, match=rf"^{name} must be a finite number"):
        normalise(raw, low, high)


def test_a_new_network_shows_o_zero() -> None:
    assert HysteresisNetwork().output == 0.0


def test_o_switches_on_when_h2_equals_the_threshold() -> None:
    # "O outputs 1 when sigma(a_H2) >= theta_O": put theta_O exactly at H2's resting output.
    resting_h2 = HysteresisNetwork().hidden_outputs[1]
    network = HysteresisNetwork(replace(DEFAULT_WEIGHTS, output_threshold=resting_h2))
    assert network.step(0.0) == 1.0


def test_noisy_input_accepts_zero_ticks_and_zero_sigma() -> None:
    rng = np.random.default_rng(0)
    assert noisy_input(rng, 0).shape == (0,)
    assert np.array_equal(noisy_input(rng, 3, mean=0.25, sigma=0.0), [0.25, 0.25, 0.25])


@pytest.mark.parametrize(("mean", "clipped"), [(-1.0, 0.0), (2.0, 1.0)])
def test_noisy_input_is_clipped_to_zero_to_one(mean: float, clipped: float) -> None:
    values = noisy_input(np.random.default_rng(0), 4, mean=mean, sigma=0.0)
    assert np.array_equal(values, [clipped] * 4)


@pytest.mark.parametrize(
    ("arguments", "message"),
    [
        ({"ticks": -1}, r"^ticks must be >= 0, got -1$"),
        ({"ticks": 1, "mean": math.nan}, r"^mean must be a finite number"),
        ({"ticks": 1, "sigma": math.inf}, r"^sigma must be a finite number"),
        ({"ticks": 1, "sigma": -0.1}, r"^sigma must be >= 0, got -0.1$"),
    ],
)
def test_noisy_input_refuses_by_name(arguments: dict, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        noisy_input(np.random.default_rng(0), **arguments)


def test_the_rate_must_be_finite_and_positive_and_one_hertz_is_a_rate() -> None:
    with pytest.raises(ValueError, match=r"^rate_hz must be a finite number"):
        measure_characteristics(rate_hz=math.nan)
    one_hz = measure_characteristics(rate_hz=1.0)
    assert one_hz["prolongation_s"] == one_hz["prolongation_ticks"]


def test_the_thresholds_lie_on_the_ramps_grid() -> None:
    # The ramp climbs RAMP_STEP_PER_TICK per tick from 0: each threshold is a whole number of
    # steps (a grid of another size puts them between).
    measured = measure_characteristics()
    for key in ("on_threshold", "off_threshold"):
        steps = measured[key] / RAMP_STEP_PER_TICK
        assert abs(steps - round(steps)) < 1e-6, key


def test_a_network_that_never_switches_on_measures_nan_and_inf() -> None:
    deaf = replace(DEFAULT_WEIGHTS, input_to_h1=1e-3)
    measured = measure_characteristics(deaf)
    assert math.isnan(measured["on_threshold"]) and math.isnan(measured["off_threshold"])
    assert math.isnan(measured["hysteresis_width"])
    assert measured["step_on_delay_ticks"] == math.inf
    assert math.isnan(measured["prolongation_ticks"])


def test_the_measurement_drives_the_network_with_full_input_one_not_more() -> None:
    """The steps and holds of the measurement are at input 1 (the docstring's "0 -> 1", "at 1").
    A memoryless network that input 1 leaves just short of switching on tells 1 from more: by
    hand, at x = 1 sigma(a_H1) = sigma(2 - 2) = 0.5 and sigma(a_H2) = sigma(4 * 0.5 - 3) =
    0.27 < theta_O = 0.5, so O never switches on; at x = 2 sigma(a_H2) = sigma(4 * 0.88 - 3) =
    0.63 would."""
    short = replace(
        DEFAULT_WEIGHTS,
        input_to_h1=2.0,
        h1_self=0.0,
        h1_bias=-2.0,
        h1_to_h2=4.0,
        h2_self=0.0,
        h2_bias=-3.0,
    )
    network = HysteresisNetwork(short)
    assert [network._step_normalised(2.0) for _ in range(3)][-1] == 1.0  # more would switch it
    measured = measure_characteristics(short)
    assert measured["step_on_delay_ticks"] == math.inf
    assert math.isnan(measured["off_threshold"])  # never on after the hold: nothing to ramp off
    assert math.isnan(measured["prolongation_ticks"])
