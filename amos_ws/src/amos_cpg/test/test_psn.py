"""The phase switching network: I3 routes the CPG outputs straight or crossed, with delay."""

import math

import numpy as np
import pytest
from amos_cpg.cpg import So2Cpg
from amos_cpg.psn import PhaseSwitchingNetwork

#: The CPG outputs reach the PSN outputs two ticks later (two layers after the input layer).
DELAY = 2


def _run(i3, ticks=400, v=0.0):
    cpg, psn = So2Cpg(), PhaseSwitchingNetwork()
    c, p = [], []
    for _ in range(ticks):
        c0, c1 = cpg.step(v)
        c.append((c0, c1))
        p.append(psn.step(c0, c1, i3))
    return np.array(c)[100:], np.array(p)[100:]


def _corr(a, b):
    return float(np.corrcoef(a, b)[0, 1])


@pytest.mark.parametrize("v", [0.0, 1.0])
def test_i3_one_lets_n10_follow_c0_and_n11_follow_c1(v):
    c, p = _run(1.0, v=v)
    assert _corr(p[DELAY:, 0], c[:-DELAY, 0]) > 0.995
    assert _corr(p[DELAY:, 1], c[:-DELAY, 1]) > 0.995
    assert abs(_corr(p[DELAY:, 0], c[:-DELAY, 1])) < 0.2


@pytest.mark.parametrize("v", [0.0, 1.0])
def test_i3_zero_swaps_the_two_outputs(v):
    c, p = _run(0.0, v=v)
    assert _corr(p[DELAY:, 0], c[:-DELAY, 1]) > 0.995
    assert _corr(p[DELAY:, 1], c[:-DELAY, 0]) > 0.995
    assert abs(_corr(p[DELAY:, 0], c[:-DELAY, 0])) < 0.2


def test_outputs_lag_each_other_by_a_quarter_period_and_i3_reverses_the_lag():
    _, straight = _run(1.0)
    _, crossed = _run(0.0)
    # a quarter period at 0.66 Hz and 14 Hz is about 5 ticks: n10 leads n11 with I3 = 1
    lag = 5
    assert _corr(straight[:-lag, 0], straight[lag:, 1]) > 0.95
    assert _corr(crossed[lag:, 0], crossed[:-lag, 1]) > 0.95


def test_outputs_are_increasing_in_their_input_and_bounded_by_about_one_half():
    psn = PhaseSwitchingNetwork()
    previous = -np.inf
    for c in np.linspace(-1.0, 1.0, 21):
        for _ in range(5):
            n10, _ = psn.step(c, 0.0, 1.0)
        assert n10 > previous
        assert abs(n10) < 0.52
        previous = n10


def test_a_step_of_the_cpg_reaches_the_outputs_after_two_ticks():
    psn = PhaseSwitchingNetwork()
    for _ in range(10):
        psn.step(0.0, 0.0, 1.0)
    rest = psn.outputs
    assert psn.step(1.0, 0.0, 1.0) == rest
    assert psn.step(1.0, 0.0, 1.0) == rest
    assert psn.step(1.0, 0.0, 1.0)[0] > rest[0] + 0.1


def test_reset_clears_every_activation():
    psn = PhaseSwitchingNetwork()
    psn.step(0.7, -0.3, 1.0)
    psn.reset()
    np.testing.assert_array_equal(psn.activations, np.zeros(12))


@pytest.mark.parametrize("bad", [math.nan, math.inf])
def test_non_finite_inputs_are_refused(bad):
    psn = PhaseSwitchingNetwork()
    for args in [(bad, 0.0, 1.0), (0.0, bad, 1.0), (0.0, 0.0, bad)]:
        with pytest.raises(ValueError, match="finite"):
            psn.step(*args)
