"""The resonator input filter and the learning window (model.md section 2, science.md)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from amos_common.names import TICK_RATE_HZ
from amos_learning.filters import (
    DEFAULT_FILTER_HZ,
    DEFAULT_FILTER_Q,
    Resonator,
    make_filter,
    resonator_coefficients,
)
from amos_learning.ico import IcoLearner
from amos_learning.window import delta_rho1, learning_window
from hypothesis import given
from hypothesis import strategies as st

MU = 0.35


def authors_h(t: float, f: float, q: float) -> float:
    """h(t) = (1/b) e^{at} sin(bt), a = -pi f/Q, b = sqrt((2 pi f)^2 - a^2) (Porr & Wörgötter
    2006), written out here independently of the module."""
    a = -math.pi * f / q
    b = math.sqrt((2 * math.pi * f) ** 2 - a * a)
    return math.exp(a * t) * math.sin(b * t) / b


def test_coefficients_are_the_authors_a_and_b() -> None:
    # f = 0.5 Hz, Q = 0.6: a = -pi*0.5/0.6 = -2.61799..., b = sqrt(pi^2 - a^2) = 1.73658...
    a, b = resonator_coefficients(0.5, 0.6)
    assert a == pytest.approx(-2.6179938779914944, rel=1e-12)
    assert b == pytest.approx(math.sqrt(math.pi**2 - a * a), rel=1e-12)


@pytest.mark.parametrize(("f", "q"), [(0.5, 0.6), (0.2, 1.0), (1.5, 3.0)])
def test_impulse_response_is_h_sampled_at_the_ticks_with_unit_dc_gain(f: float, q: float) -> None:
    resonator = Resonator(f, q, TICK_RATE_HZ)
    ticks = 2000  # long enough for h to have died out (decay time Q/(pi f) <= 1.6 s here)
    response = [resonator.step(1.0 if n == 0 else 0.0) for n in range(ticks)]
    assert response[0] == 0.0  # h(0) = 0: an input reaches u one tick later
    sampled = np.array([authors_h(n / TICK_RATE_HZ, f, q) for n in range(ticks)])
    # Impulse invariance: u[n] = K h(n/rate), one constant K for every n ...
    scale = response[1] / sampled[1]
    assert np.allclose(response, scale * sampled, atol=1e-12)
    # ... chosen so that the filter passes a constant unchanged: K * sum_n h(n/rate) = 1.
    assert scale * sampled.sum() == pytest.approx(1.0, abs=1e-9)
    steady = Resonator(f, q, TICK_RATE_HZ)
    assert [steady.step(1.0) for _ in range(ticks)][-1] == pytest.approx(1.0, abs=1e-9)


@pytest.mark.parametrize(
    ("kind", "f", "q", "message"),
    [
        ("resonator", 0.5, 0.5, "filter_q"),  # b = 0: no resonance
        ("resonator", 0.5, 0.3, "filter_q"),
        ("resonator", 0.0, 0.6, "filter_hz"),
        ("resonator", 7.0, 0.6, "half the tick rate"),
        ("lowpass", 0.5, 0.6, "input_filter"),
    ],
)
def test_invalid_filters_are_refused_with_a_reason(kind: str, f: float, q: float, message: str):
    with pytest.raises(ValueError, match=message):
        make_filter(kind, f, q, TICK_RATE_HZ)


@given(st.lists(st.tuples(st.sampled_from([0.0, 1.0]), st.sampled_from([0.0, 1.0])), max_size=60))
def test_input_filter_none_is_the_unfiltered_rule(ticks: list[tuple[float, float]]) -> None:
    # The paper's rule without the ceiling (rho1_max, tested in test_ico.py): up to 30 paired
    # onsets here would pass the default 2.0.
    learner = IcoLearner(mu=MU, rho1_max=math.inf)
    learner.set_input_filter("none")
    rho1, previous = 0.0, 0.0
    for u0, u1 in ticks:
        v = learner.step(u0, u1)
        if u0 - previous > 0:
            rho1 += MU * u1 * (u0 - previous)
        previous = u0
        assert learner.rho1 == rho1 and v == u0 + rho1 * u1


def test_a_refused_input_leaves_the_filter_state_unchanged() -> None:
    learner = IcoLearner(mu=MU)
    learner.set_input_filter("resonator")
    twin = IcoLearner(mu=MU)
    twin.set_input_filter("resonator")
    for _ in range(5):
        learner.step(1.0, 1.0)
        twin.step(1.0, 1.0)
    with pytest.raises(ValueError):
        learner.step(0.5, 7.0)  # the US is valid, the CS is not: nothing may move
    assert learner.step(1.0, 1.0) == twin.step(1.0, 1.0)


def filtered_by_the_closed_form(x: np.ndarray, f: float, q: float) -> np.ndarray:
    """u[n] = K * sum_{k >= 1} h(k/rate) x[n - k], K = 1 / sum_{k >= 1} h(k/rate): the filter
    as the module docstring defines it, computed by convolving with the authors' h (not by the
    module's two-pole recursion)."""
    ticks = np.arange(4000)  # h has died out long before (decay time Q/(pi f) = 0.38 s)
    h = np.array([authors_h(k / TICK_RATE_HZ, f, q) for k in ticks])
    return np.convolve(x, h)[: x.size] / h.sum()


def test_the_resonator_filters_both_inputs_before_it_learns_and_drives_v() -> None:
    # A 1 s CS from tick 20, a 2 s US from 0.5 s into it. Oracle: both inputs filtered by the
    # closed form, then the rule d rho1 = mu * u1 * max(du0, 0), v = rho0 * u0 + rho1 * u1.
    cs = np.zeros(120)
    us = np.zeros(120)
    cs[20:34] = 1.0
    us[27:55] = 1.0
    u0 = filtered_by_the_closed_form(us, DEFAULT_FILTER_HZ, DEFAULT_FILTER_Q)
    u1 = filtered_by_the_closed_form(cs, DEFAULT_FILTER_HZ, DEFAULT_FILTER_Q)
    rho1, expected_v = 0.0, []
    for n in range(cs.size):
        rho1 += MU * u1[n] * max(u0[n] - (u0[n - 1] if n else 0.0), 0.0)
        expected_v.append(u0[n] + rho1 * u1[n])
    learner = IcoLearner(mu=MU, rho1_max=math.inf)
    learner.set_input_filter("resonator")
    v = [learner.step(float(a), float(b)) for a, b in zip(us, cs)]
    assert v == pytest.approx(expected_v, abs=1e-9)
    assert learner.rho1 == pytest.approx(rho1, abs=1e-9)
    assert 0.05 * MU < rho1 < MU  # a real, partial pairing: the oracle is not trivially 0


# --- the learning window: a CS pulse at 0, a 2 s US pulse at T --------------------------------

INTERVALS = np.arange(-5.0, 15.0 + 1e-9, 1 / TICK_RATE_HZ)


def test_unfiltered_window_is_mu_exactly_while_the_cs_is_on_at_the_us_onset() -> None:
    window = learning_window(INTERVALS, "none", cs_duration_s=1.0)
    # One US onset with the CS on adds mu; the 1 s CS covers ticks 0..13 after its onset.
    on = (INTERVALS > -1e-9) & (INTERVALS < 1.0 - 1e-9)
    assert np.allclose(window[on], MU) and np.all(window[~on] == 0.0)


def test_unfiltered_window_ignores_the_interval_when_the_cs_lasts() -> None:
    window = learning_window([0.5, 5.0, 14.0], "none", cs_duration_s=None)
    assert np.allclose(window, MU)


def test_resonator_window_depends_on_the_interval_and_fades_after_the_cs() -> None:
    window = learning_window(INTERVALS, "resonator", cs_duration_s=1.0)
    peak = INTERVALS[np.argmax(window)]
    # The CS's filtered trace rises for about a third of a second (h peaks at
    # atan(b/-a)/b = 0.34 s) and lasts the pulse: the window peaks inside the pulse ...
    assert 0.0 < peak < 1.0
    assert window.max() > 0.5 * MU
    # ... learns from a US that comes after the CS has ended (a trace) ...
    assert delta_rho1(1.5, "resonator", cs_duration_s=1.0) > 0.02 * MU
    assert delta_rho1(1.5, "none", cs_duration_s=1.0) == 0.0
    # ... and fades with the filter's decay time 1/|a| = 0.38 s: nothing 4 s after the CS.
    assert np.all(np.abs(window[INTERVALS > 5.0]) < 1e-3 * MU)


def test_resonator_window_keeps_the_positive_derivative_gate() -> None:
    # Without the gate, a CS that is up while the filtered US falls (T < 0) unlearns: ICO's
    # window is negative there (measured: -0.26 at T = -1.6 s with these pulses). With it, a
    # pairing lowers rho1 only through the filtered CS's small undershoot (at most 1 % of mu).
    window = learning_window(INTERVALS, "resonator", cs_duration_s=1.0)
    assert window.min() > -0.01 * MU
    assert np.all(np.abs(window[INTERVALS < -2.5]) < 0.02 * MU)
