"""Properties of the learner for any input sequence (hypothesis).

test_ico.py checks binary inputs (rho1 = mu per paired onset); these take graded inputs, bad
samples mixed in, the learn flag and learning_enabled switched at random, and any usable
settings (no input filter): rho1 never decreases, grows by mu·CS·(rise of US) per tick up to
its ceiling rho1_max, and v stays finite, equal to rho0·u0 + rho1·u1 and within |rho0| + rho1_max.
"""

from __future__ import annotations

import math

import pytest
from amos_learning.ico import IcoLearner
from hypothesis import given, settings
from hypothesis import strategies as st

unit = st.floats(min_value=0.0, max_value=1.0)
#: Samples step() must refuse: not finite, or outside [0, 1].
bad = st.one_of(
    st.sampled_from([math.nan, math.inf, -math.inf]),
    st.floats(min_value=1.0, exclude_min=True, allow_infinity=False),
    st.floats(max_value=0.0, exclude_max=True, allow_infinity=False),
)
sample = st.one_of(unit, unit, unit, bad)  # mostly good samples
tick = st.tuples(sample, sample, st.booleans(), st.booleans())  # u0, u1, learn, enabled


@settings(max_examples=100, deadline=None)
@given(
    st.floats(min_value=0.0, max_value=5.0),
    st.floats(min_value=-10.0, max_value=10.0),
    st.floats(min_value=0.0, max_value=10.0),
    st.floats(min_value=0.0, max_value=10.0),
    st.lists(tick, max_size=60),
)
def test_rho1_never_decreases_and_v_stays_finite_for_any_sequence(
    mu: float,
    rho0: float,
    rho1: float,
    headroom: float,
    ticks: list[tuple[float, float, bool, bool]],
) -> None:
    rho1_max = rho1 + headroom
    learner = IcoLearner(mu=mu, rho0=rho0, rho1=rho1, rho1_max=rho1_max)
    for u0, u1, learn, enabled in ticks:
        learner.learning_enabled = enabled
        before = (learner.rho1, learner.previous_u0, learner.v)
        if not (0.0 <= u0 <= 1.0 and 0.0 <= u1 <= 1.0):
            with pytest.raises(ValueError):
                learner.step(u0, u1, learn=learn)
            assert (learner.rho1, learner.previous_u0, learner.v) == before  # untouched
            continue
        v = learner.step(u0, u1, learn=learn)
        rho1_before, previous_u0, _ = before
        gain = learner.rho1 - rho1_before
        assert gain >= 0.0  # never unlearned
        if learn and enabled:
            rule = mu * u1 * max(0.0, u0 - previous_u0)
            assert gain == pytest.approx(min(rule, rho1_max - rho1_before), abs=1e-12)
        else:
            assert gain == 0.0
        assert learner.rho1 <= rho1_max  # the ceiling (docs/model.md D13)
        assert math.isfinite(learner.rho1) and math.isfinite(v)
        assert v == learner.v == pytest.approx(rho0 * u0 + learner.rho1 * u1, abs=1e-9)
        assert abs(v) <= abs(rho0) + rho1_max + 1e-9
        assert learner.previous_u0 == u0


@settings(max_examples=60, deadline=None)
@given(st.floats(min_value=0.0, max_value=5.0), st.lists(st.tuples(unit, unit), max_size=80))
def test_total_gain_is_bounded_by_mu_times_the_rises_of_the_us(
    mu: float, ticks: list[tuple[float, float]]
) -> None:
    learner = IcoLearner(mu=mu, rho1_max=math.inf)
    rises, previous = 0.0, 0.0
    for u0, u1 in ticks:
        learner.step(u0, u1)
        rises += max(0.0, u0 - previous)
        previous = u0
    assert 0.0 <= learner.rho1 <= mu * rises + 1e-9
