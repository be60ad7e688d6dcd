"""Properties of the preprocessing network for any finite input (hypothesis).

test_hysteresis.py already checks that O is binary for any finite reading with the default
weights; these check the hidden states too, for any usable weights and raw range, and the two
sides of the hysteresis band for any input sequence (not only noise of one shape).
"""

from __future__ import annotations

import math

from amos_preprocess.hysteresis import DEFAULT_WEIGHTS, HOLD_ON_TICKS, HysteresisNetwork
from amos_preprocess.hysteresis import HysteresisWeights as Weights
from hypothesis import given, settings
from hypothesis import strategies as st

finite = st.floats(allow_nan=False, allow_infinity=False)
usable_weights = st.builds(
    Weights,
    input_to_h1=st.floats(min_value=0.01, max_value=20.0),
    h1_self=st.floats(min_value=0.0, max_value=20.0),
    h1_bias=st.floats(min_value=-20.0, max_value=20.0),
    h1_to_h2=st.floats(min_value=0.01, max_value=20.0),
    h2_self=st.floats(min_value=0.0, max_value=20.0),
    h2_bias=st.floats(min_value=-20.0, max_value=20.0),
    output_threshold=st.floats(min_value=0.01, max_value=0.99),
)

#: Normalised inputs at most this high never switch O on from rest (on-threshold ≈ 0.42) ...
BELOW_ON = 0.39
#: ... and inputs at least this high never switch it off once on (off-threshold ≈ 0.32).
ABOVE_OFF = 0.34


def assert_bounded(network: HysteresisNetwork, w: Weights) -> None:
    """Each activation is bias + a non-negative sum of weights times values in [0, 1]."""
    a_h1, a_h2 = network.state
    eps = 1e-9 * (1.0 + abs(w.h1_bias) + abs(w.h2_bias) + w.input_to_h1 + w.h1_to_h2)
    assert w.h1_bias - eps <= a_h1 <= w.input_to_h1 + w.h1_self + w.h1_bias + eps
    assert w.h2_bias - eps <= a_h2 <= w.h1_to_h2 + w.h2_self + w.h2_bias + eps
    assert all(0.0 <= h <= 1.0 for h in network.hidden_outputs)
    assert network.output in (0.0, 1.0)


@settings(max_examples=80, deadline=None)
@given(
    usable_weights,
    st.floats(min_value=-1e6, max_value=1e6),
    st.floats(min_value=1e-3, max_value=1e6),
    st.lists(finite, max_size=40),
)
def test_states_and_outputs_stay_finite_and_bounded_for_any_finite_readings(
    weights: Weights, raw_min: float, span: float, readings: list[float]
) -> None:
    network = HysteresisNetwork(weights, raw_min=raw_min, raw_max=raw_min + span)
    assert_bounded(network, weights)
    for raw in readings:
        output = network.step(raw)
        assert output == network.output
        assert all(math.isfinite(a) for a in network.state)
        assert_bounded(network, weights)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(min_value=0.0, max_value=BELOW_ON), max_size=60))
def test_readings_below_the_band_never_switch_the_output_on(readings: list[float]) -> None:
    network = HysteresisNetwork(DEFAULT_WEIGHTS)
    assert [network.step(x) for x in readings] == [0.0] * len(readings)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(min_value=ABOVE_OFF, max_value=1.0), max_size=60))
def test_readings_above_the_band_never_switch_the_output_off(readings: list[float]) -> None:
    network = HysteresisNetwork(DEFAULT_WEIGHTS)
    for _ in range(HOLD_ON_TICKS):
        network.step(1.0)
    assert network.output == 1.0
    assert [network.step(x) for x in readings] == [1.0] * len(readings)
