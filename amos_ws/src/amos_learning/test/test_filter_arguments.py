"""The resonator's arguments: what it accepts, what it refuses by name, and that the tick rate
reaches it (amos_learning.filters): the survivors of scripts/mutate.sh filters
(docs/testing.md). Golden values from the module docstring's formulas, by hand."""

from __future__ import annotations

import math

import pytest
from amos_learning.filters import Resonator, make_filter, resonator_coefficients


def test_make_filter_designs_the_resonator_at_the_given_tick_rate() -> None:
    # a = -pi f / Q, b = sqrt((2 pi f)^2 - a^2), c1 = 2 e^(a/rate) cos(b/rate), c2 = -e^(2a/rate)
    f, q, rate = 0.5, 0.6, 56.0
    a = -math.pi * f / q
    b = math.sqrt((2 * math.pi * f) ** 2 - a * a)
    resonator = make_filter("resonator", f, q, rate)
    assert isinstance(resonator, Resonator)
    assert resonator.c1 == pytest.approx(2 * math.exp(a / rate) * math.cos(b / rate), rel=1e-12)
    assert resonator.c2 == pytest.approx(-math.exp(2 * a / rate), rel=1e-12)


def test_the_resonator_keeps_its_frequency_and_quality() -> None:
    resonator = Resonator(0.7, 0.8, 20.0)
    assert (resonator.filter_hz, resonator.filter_q) == (0.7, 0.8)


def test_an_unknown_filter_is_refused_with_the_known_ones() -> None:
    with pytest.raises(ValueError, match=r"^input_filter must be one of none, resonator, got 'x'$"):
        make_filter("x")


@pytest.mark.parametrize(
    ("filter_hz", "filter_q", "name"), [(math.nan, 0.6, "filter_hz"), (0.5, math.inf, "filter_q")]
)
def test_a_non_finite_filter_value_is_refused_by_name(
    filter_hz: float, filter_q: float, name: str
) -> None:
    with pytest.raises(ValueError, match=rf"^{name} must be a finite number"):
        resonator_coefficients(filter_hz, filter_q)


def test_a_non_finite_rate_is_refused_by_name() -> None:
    with pytest.raises(ValueError, match=r"^rate_hz must be a finite number"):
        Resonator(0.5, 0.6, math.nan)


def test_a_zero_rate_is_refused_as_such() -> None:
    with pytest.raises(ValueError, match=r"^rate_hz must be > 0, got 0.0$"):
        Resonator(0.5, 0.6, 0.0)


def test_any_positive_rate_above_twice_the_resonance_is_accepted() -> None:
    # Nyquist: f < rate / 2. A 1 Hz tick carries a 0.4 Hz resonance; 14 Hz carries 6.9 Hz.
    Resonator(0.4, 0.6, 1.0)
    Resonator(6.9, 0.6, 14.0)


def test_a_resonance_at_half_the_rate_is_refused_with_the_limit() -> None:
    with pytest.raises(ValueError, match=r"below half the tick rate \(7\.0 Hz\), got 7\.0$"):
        Resonator(7.0, 0.6, 14.0)
