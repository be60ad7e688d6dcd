"""The learning window: the change of rho1 for one CS-US pairing, against their interval (pure).

Drives :class:`~amos_learning.ico.IcoLearner` with two binary pulses, as the preprocessing
delivers them: the CS switches on at time 0 and the US at time T (T < 0: the US comes first).
The learner starts at rest with rho1 = 0; the result is rho1 once both inputs and the filter
have settled, i.e. Delta rho1(T) for one pairing (docs/science.md, "The learning window").
"""

from __future__ import annotations

import math
from collections.abc import Iterable

import numpy as np
from amos_common.names import TICK_RATE_HZ

from amos_learning.filters import DEFAULT_FILTER_HZ, DEFAULT_FILTER_Q
from amos_learning.ico import DEFAULT_MU, IcoLearner

#: Rest before the first pulse and after the last one (s): several decay times of any filter
#: this project uses (1/|a| = 0.38 s at the default 0.5 Hz, Q 0.6).
REST_S = 20.0


def pulse_pair(
    interval_s: float,
    cs_duration_s: float | None,
    us_duration_s: float,
    rate_hz: float = TICK_RATE_HZ,
) -> tuple[np.ndarray, np.ndarray]:
    """(us, cs) per tick: the CS on from tick c for ``cs_duration_s`` (None: until the US
    ends, as in delay conditioning), the US on from tick c + round(T * rate) for
    ``us_duration_s``; ``REST_S`` of silence before and after."""
    rest = round(REST_S * rate_hz)
    shift = round(interval_s * rate_hz)
    us_ticks = max(1, round(us_duration_s * rate_hz))
    cs_start = rest + max(0, -shift)
    us_start = cs_start + shift
    us_end = us_start + us_ticks
    cs_end = us_end if cs_duration_s is None else cs_start + max(1, round(cs_duration_s * rate_hz))
    if cs_duration_s is None and cs_end <= cs_start:
        cs_end = cs_start + 1  # the US came and went before the CS: a one-tick CS after it
    total = max(us_end, cs_end) + rest
    us = np.zeros(total)
    cs = np.zeros(total)
    us[us_start:us_end] = 1.0
    cs[cs_start:cs_end] = 1.0
    return us, cs


def delta_rho1(
    interval_s: float,
    input_filter: str = "none",
    *,
    mu: float = DEFAULT_MU,
    filter_hz: float = DEFAULT_FILTER_HZ,
    filter_q: float = DEFAULT_FILTER_Q,
    cs_duration_s: float | None = 1.0,
    us_duration_s: float = 2.0,
    rate_hz: float = TICK_RATE_HZ,
) -> float:
    """The change of rho1 from one pulse pair with CS-to-US interval ``interval_s``."""
    if not math.isfinite(interval_s):
        raise ValueError(f"interval_s must be finite, got {interval_s}")
    learner = IcoLearner(mu=mu)
    learner.set_input_filter(input_filter, filter_hz, filter_q, rate_hz)
    for u0, u1 in zip(*pulse_pair(interval_s, cs_duration_s, us_duration_s, rate_hz)):
        learner.step(float(u0), float(u1))
    return learner.rho1


def learning_window(
    intervals_s: Iterable[float], input_filter: str = "none", **options: float | None
) -> np.ndarray:
    """:func:`delta_rho1` for each interval (same options)."""
    return np.array([delta_rho1(t, input_filter, **options) for t in intervals_s])
