"""Input filters of the learner: ICO's resonator (Porr & Wörgötter 2006) or none (docs/model.md §2).

In ICO learning as its authors define it, each input x_j is passed through a band-pass
resonator before it is correlated, u_j = x_j * h, with the impulse response

    h(t) = (1/b) * exp(a t) * sin(b t),   a = -pi f / Q,   b = sqrt((2 pi f)^2 - a^2),

f the resonance frequency (Hz) and Q its quality factor; b is real only for Q > 1/2.

Discretisation (``Resonator``), at the control tick Delta = 1/rate: impulse invariance, i.e.
the filter's discrete impulse response is h sampled at the ticks, so that

    u[n] = K * sum_{k >= 1} h(k Delta) * x[n - k]

(h(0) = 0: an input reaches u one tick later). The sampled h obeys the two-pole recursion

    u[n] = c1 * u[n-1] + c2 * u[n-2] + g * x[n-1],
    c1 = 2 exp(a Delta) cos(b Delta),  c2 = -exp(2 a Delta),

and K is chosen so that a constant input gives the same constant output (unit DC gain:
g = 1 - c1 - c2). The authors' h has the DC gain 1/(2 pi f)^2; the normalisation only rescales
mu, and it keeps v = rho0*u0 + rho1*u1 on the scale of the unfiltered rule (a sustained CS gives
u1 -> 1), so the locomotion reads the same v either way.

``NoFilter`` passes the input through unchanged: the learner then computes exactly the rule it
has without filters.
"""

from __future__ import annotations

import math

from amos_common.names import TICK_RATE_HZ
from amos_common.validation import finite

#: The values of ico_node's ``input_filter``.
INPUT_FILTERS = ("none", "resonator")
DEFAULT_INPUT_FILTER = "none"
#: Our choice (the paper is silent): a time scale (impulse response peak after 0.34 s, decay
#: time 0.38 s) near the preprocessing's prolongation, short enough that the reflex still
#: drives the escape within half a second.
DEFAULT_FILTER_HZ = 0.5
#: Our choice: a well-damped resonator (Q must exceed 1/2 for a real b); its step response
#: overshoots by under 1 %.
DEFAULT_FILTER_Q = 0.6
MIN_FILTER_Q = 0.5


def resonator_coefficients(filter_hz: float, filter_q: float) -> tuple[float, float]:
    """(a, b) of h(t) = (1/b) e^{a t} sin(b t) for the resonance ``filter_hz`` (f) and the
    quality factor ``filter_q`` (Q)."""
    f = finite("filter_hz", filter_hz)
    q = finite("filter_q", filter_q)
    if f <= 0:
        raise ValueError(f"filter_hz must be > 0, got {f}")
    if q <= MIN_FILTER_Q:
        raise ValueError(
            f"filter_q must be > {MIN_FILTER_Q} (b = sqrt((2 pi f)^2 - a^2) real), got {q}"
        )
    a = -math.pi * f / q
    b = math.sqrt((2 * math.pi * f) ** 2 - a * a)
    return a, b


class NoFilter:
    """u = x."""

    def step(self, x: float) -> float:
        return x

    def reset(self) -> None:
        pass


class Resonator:
    """The resonator at the tick rate, normalised to unit DC gain (see the module docstring)."""

    def __init__(
        self,
        filter_hz: float = DEFAULT_FILTER_HZ,
        filter_q: float = DEFAULT_FILTER_Q,
        rate_hz: float = TICK_RATE_HZ,
    ) -> None:
        rate = finite("rate_hz", rate_hz)
        if rate <= 0:
            raise ValueError(f"rate_hz must be > 0, got {rate}")
        if not filter_hz < rate / 2:
            raise ValueError(
                f"filter_hz must be below half the tick rate ({rate / 2} Hz), got {filter_hz}"
            )
        self.filter_hz = float(filter_hz)
        self.filter_q = float(filter_q)
        self.a, self.b = resonator_coefficients(filter_hz, filter_q)
        dt = 1.0 / rate
        self.c1 = 2.0 * math.exp(self.a * dt) * math.cos(self.b * dt)
        self.c2 = -math.exp(2.0 * self.a * dt)
        self.gain = 1.0 - self.c1 - self.c2
        self.reset()

    def reset(self) -> None:
        self._u1 = 0.0  # u[n-1]
        self._u2 = 0.0  # u[n-2]
        self._x1 = 0.0  # x[n-1]

    def step(self, x: float) -> float:
        """Take x[n], return u[n] (which depends on the inputs up to x[n-1])."""
        u = self.c1 * self._u1 + self.c2 * self._u2 + self.gain * self._x1
        self._u2, self._u1, self._x1 = self._u1, u, float(x)
        return u


def make_filter(
    kind: str,
    filter_hz: float = DEFAULT_FILTER_HZ,
    filter_q: float = DEFAULT_FILTER_Q,
    rate_hz: float = TICK_RATE_HZ,
) -> NoFilter | Resonator:
    """The filter named ``kind`` (one of :data:`INPUT_FILTERS`)."""
    if kind == "none":
        return NoFilter()
    if kind == "resonator":
        return Resonator(filter_hz, filter_q, rate_hz)
    raise ValueError(f"input_filter must be one of {', '.join(INPUT_FILTERS)}, got {kind!r}")
