"""The learner before its first step and its filter's tick rate (amos_learning.ico): the
survivors of scripts/mutate.sh ico (docs/testing.md)."""

from __future__ import annotations

import math

import pytest
from amos_learning.ico import IcoLearner


def test_v_is_zero_before_the_first_step() -> None:
    # ico.py: "v ... (0 before the first step)".
    assert IcoLearner().v == 0.0
    assert IcoLearner(rho1=0.5, rho0=2.0).v == 0.0


def test_the_input_filter_is_designed_at_the_given_tick_rate() -> None:
    # By hand from filters.py's recursion: from rest, a unit step x = 1 gives u = 0 on its first
    # tick and u = g = 1 - c1 - c2 on the next, c1 = 2 e^(a/rate) cos(b/rate),
    # c2 = -e^(2a/rate), a = -pi f / Q, b = sqrt((2 pi f)^2 - a^2). With rho1 = 0, v = rho0 u0.
    f, q, rate = 0.5, 0.6, 56.0
    a = -math.pi * f / q
    b = math.sqrt((2 * math.pi * f) ** 2 - a * a)
    g = 1.0 - 2 * math.exp(a / rate) * math.cos(b / rate) + math.exp(2 * a / rate)
    learner = IcoLearner()
    learner.set_input_filter("resonator", f, q, rate)
    assert learner.step(1.0, 0.0) == 0.0
    assert learner.step(1.0, 0.0) == pytest.approx(g, rel=1e-12)
