"""The pulses of the learning window and its defaults (amos_learning.window), checked against
hand-worked tick counts: the survivors of scripts/mutate.sh window (docs/testing.md)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from amos_learning.ico import DEFAULT_MU
from amos_learning.window import REST_S, delta_rho1, learning_window, pulse_pair

#: A round rate for hand-worked tick counts: REST_S = 20 s is 200 ticks, 0.1 s is one tick.
RATE_HZ = 10.0
REST = 200


def _on(signal: np.ndarray) -> list[int]:
    """The ticks at which ``signal`` is on."""
    return [int(i) for i in np.flatnonzero(signal)]


def test_pulse_pair_places_the_cs_at_the_end_of_the_rest_and_the_us_t_later() -> None:
    assert REST_S * RATE_HZ == REST
    us, cs = pulse_pair(0.5, 1.0, 2.0, RATE_HZ)
    # By hand: CS from tick 200 for 10 ticks, US from 200 + 5 for 20 ticks, 200 ticks of rest
    # after the US ends at 225.
    assert _on(cs) == list(range(200, 210))
    assert _on(us) == list(range(205, 225))
    assert len(us) == len(cs) == 225 + REST


def test_pulse_pair_with_the_us_first_delays_the_cs_by_the_interval() -> None:
    us, cs = pulse_pair(-1.0, 1.0, 2.0, RATE_HZ)
    # By hand: the US starts after the rest (tick 200), the CS 10 ticks later.
    assert _on(us) == list(range(200, 220))
    assert _on(cs) == list(range(210, 220))
    assert len(us) == 220 + REST


def test_pulse_pair_keeps_a_pulse_shorter_than_a_tick_one_tick_long() -> None:
    us, cs = pulse_pair(0.5, 0.01, 0.01, RATE_HZ)
    assert _on(cs) == [200]
    assert _on(us) == [205]


@pytest.mark.parametrize(
    ("interval_s", "us_ticks", "cs_tick"),
    [
        (-3.0, range(200, 220), 230),  # the US ended 10 ticks before the CS
        (-2.0, range(200, 220), 220),  # the US ended on the CS's tick (cs_end == cs_start)
    ],
)
def test_a_lasting_cs_after_the_us_has_ended_is_one_tick(
    interval_s: float, us_ticks: range, cs_tick: int
) -> None:
    us, cs = pulse_pair(interval_s, None, 2.0, RATE_HZ)
    assert _on(us) == list(us_ticks)
    assert _on(cs) == [cs_tick]
    assert len(cs) == cs_tick + 1 + REST


def test_the_default_pair_is_the_unfiltered_1_s_cs_and_2_s_us() -> None:
    # Unfiltered rule (ico.py): a US onset while the CS is on adds exactly mu. The default CS
    # lasts 1 s: on at a US 0.5 s later, off at one 1.5 s later.
    assert delta_rho1(0.5) == pytest.approx(DEFAULT_MU, abs=1e-12)
    assert delta_rho1(1.5) == 0.0
    assert list(learning_window([0.5, 1.5])) == [delta_rho1(0.5), delta_rho1(1.5)]
    # The default US is 2 s: the same result as asking for it (the resonator sees its length).
    assert delta_rho1(0.5, "resonator") == delta_rho1(
        0.5, "resonator", cs_duration_s=1.0, us_duration_s=2.0
    )


def test_a_us_shorter_than_the_filters_rise_teaches_less_through_the_resonator() -> None:
    # rho1 grows only while the filtered US rises. The resonator (0.5 Hz, Q 0.6: omega = pi,
    # a second-order low-pass of unit DC gain) has risen by about omega^2 t^2 / 2 = 0.2 of its
    # step after t = 0.2 s, against the whole step (about 1) for a 2 s US: well under half.
    short = delta_rho1(0.5, "resonator", us_duration_s=0.2)
    assert 0.0 < short < 0.5 * delta_rho1(0.5, "resonator")


def test_the_window_through_the_resonator_is_the_same_at_any_tick_rate() -> None:
    # The rule sums mu * u1 * du0 over ticks, a Riemann-Stieltjes sum of the continuous
    # mu * integral(u1 du0): it converges as the rate rises (first order in the tick, about
    # 0.003 between 28 and 56 Hz), so 56 Hz and 140 Hz agree to within 0.004 = 1.5 % of the
    # peak. A filter or a pulse train at the wrong rate shifts the time scale by the ratio.
    intervals = [-0.5, 0.0, 0.5, 1.0, 2.0]
    fine = learning_window(intervals, "resonator", rate_hz=140.0)
    coarse = learning_window(intervals, "resonator", rate_hz=56.0)
    assert np.allclose(coarse, fine, atol=0.004)
    # And the control tick (14 Hz, the default) to within 0.012: its first-order error is about
    # twice the 14 -> 28 Hz difference (0.0054 at T = 0).
    assert np.allclose(learning_window(intervals, "resonator"), coarse, atol=0.012)


def test_a_non_finite_interval_is_refused_by_name() -> None:
    with pytest.raises(ValueError, match="interval_s must be finite, got nan"):
        delta_rho1(math.nan)
