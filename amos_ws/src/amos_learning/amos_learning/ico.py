"""ICO (input correlation) learning: the learner neuron of AMOS (docs/model.md §2).

Inputs, one sample per control tick:

- u0 = US, the preprocessed IR7 signal (the reflex, later input), with the fixed weight rho0;
- u1 = CS, the preprocessed AW signal (the predictive, earlier input), with the plastic weight rho1.

The learner neuron is linear,

    v = rho0 * u0 + rho1 * u1,

and rho1 follows the differential Hebbian rule

    d rho1 / dt = mu * u1 * d u0 / dt,   applied only when d u0 / dt > 0.

In discrete time with the one-step difference du0(t) = u0(t) - u0(t-1), one tick of

    rho1(t) = rho1(t-1) + mu * u1(t) * du0(t)   if du0(t) > 0, else rho1(t) = rho1(t-1),
    v(t)    = rho0 * u0(t) + rho1(t) * u1(t),

so a US onset (0 -> 1 in one tick) while the CS is on adds exactly mu to rho1 (0.35 per paired
attack with the paper's mu), and rho1 never decreases (with the resonator of filters.py the
filtered CS can dip below 0 after the sound, and rho1 then falls a little). Within a tick rho1
is updated first and v is computed with the new rho1: the attack that teaches the weight
already uses it. The US "before
the first sample" is taken as 0, so a US that is already on at the first sample counts as an
onset.

Bounded learning (ours, docs/model.md §2, D13; the paper has no bound): rho1 stops at the
ceiling ``rho1_max``,

    rho1(t) = min(rho1(t-1) + mu * u1(t) * du0(t), rho1_max),

so v = rho0 * u0 + rho1 * u1 never exceeds rho0 + rho1_max, however many attacks are paired.

Inputs are the binary outputs of the preprocessing, but any value in [0, 1] is accepted; values
outside [0, 1] are refused, because a negative u1 or a US above 1 would let rho1 shrink or jump.

Input filter (``input_filter``, amos_learning/filters.py): ``none`` (the default) uses the
inputs as they come, exactly the rule above. ``resonator`` first passes each input x_j through
ICO's resonator, u_j = x_j * h (Porr & Wörgötter 2006), and applies the same rule, gate and
output to the filtered u0, u1: the weight change then depends on the CS-to-US interval.
"""

from __future__ import annotations

import math

from amos_common.names import TICK_RATE_HZ
from amos_common.validation import finite

from amos_learning.filters import (
    DEFAULT_FILTER_HZ,
    DEFAULT_FILTER_Q,
    DEFAULT_INPUT_FILTER,
    make_filter,
)

#: The paper's learning rate: one paired US onset adds this much to rho1.
DEFAULT_MU = 0.35
#: The paper's fixed weight of the reflex input.
DEFAULT_RHO0 = 1.0
#: Ours (the paper has no bound): the ceiling of rho1. v = rho1 on the sound alone; the escape
#: profile uses v only up to 1 (it clips v to [0, 1]), and the paper profile walks fastest near
#: v = 2 (0.24 m/s at v = 2.1) and slower beyond it (0.07 m/s at 4, standing still at 6), so a
#: larger rho1 has no use; the paper's profile learns to rho1 = 1.75 (docs/model.md §4).
DEFAULT_RHO1_MAX = 2.0


def _unit_interval(name: str, value: object) -> float:
    number = finite(name, value)
    if not 0.0 <= number <= 1.0:
        raise ValueError(f"{name} must lie in [0, 1], got {number}")
    return number


class IcoLearner:
    """The learner neuron with its plastic synapse rho1.

    State: ``rho1``, the previous US sample ``previous_u0`` (starts at 0) and the last output ``v``
    (starts at 0). ``learning_enabled`` False freezes rho1; v is still computed. ``rho1_max`` is
    the ceiling learning stops at (``math.inf``: the paper's unbounded rule).
    """

    def __init__(
        self,
        mu: float = DEFAULT_MU,
        rho0: float = DEFAULT_RHO0,
        rho1: float = 0.0,
        learning_enabled: bool = True,
        rho1_max: float = DEFAULT_RHO1_MAX,
    ) -> None:
        self._mu = 0.0
        self._rho0 = 0.0
        self._rho1 = 0.0
        self._rho1_max = math.inf
        self._learning_enabled = True
        self.mu = mu
        self.rho0 = rho0
        self.rho1_max = rho1_max
        self.rho1 = rho1
        self.learning_enabled = learning_enabled
        self._previous_u0 = 0.0
        self._v = 0.0
        self.set_input_filter(DEFAULT_INPUT_FILTER)

    def set_input_filter(
        self,
        kind: str,
        filter_hz: float = DEFAULT_FILTER_HZ,
        filter_q: float = DEFAULT_FILTER_Q,
        rate_hz: float = TICK_RATE_HZ,
    ) -> None:
        """Filter both inputs with ``kind`` (``none`` or ``resonator``, amos_learning.filters),
        starting from rest; raises ValueError for an unknown kind or invalid filter values."""
        filters = (make_filter(kind, filter_hz, filter_q, rate_hz) for _ in range(2))
        self._filter0, self._filter1 = filters

    @property
    def mu(self) -> float:
        """Learning rate mu (>= 0): the change of rho1 per paired US onset."""
        return self._mu

    @mu.setter
    def mu(self, value: float) -> None:
        number = finite("mu", value)
        if number < 0.0:
            raise ValueError(f"mu must be >= 0 (a negative rate would unlearn), got {number}")
        self._mu = number

    @property
    def rho0(self) -> float:
        """Fixed weight of the reflex input u0 (1.0 in the paper)."""
        return self._rho0

    @rho0.setter
    def rho0(self, value: float) -> None:
        self._rho0 = finite("rho0", value)

    @property
    def rho1(self) -> float:
        """Plastic weight of the predictive input u1."""
        return self._rho1

    @rho1.setter
    def rho1(self, value: float) -> None:
        number = finite("rho1", value)
        if number > self._rho1_max:
            raise ValueError(f"rho1 must not exceed rho1_max = {self._rho1_max}, got {number}")
        self._rho1 = number

    @property
    def rho1_max(self) -> float:
        """The ceiling of rho1: learning stops there (``math.inf``: no ceiling)."""
        return self._rho1_max

    @rho1_max.setter
    def rho1_max(self, value: float) -> None:
        if value != math.inf:
            value = finite("rho1_max", value)
        if value < 0.0:
            raise ValueError(f"rho1_max must be >= 0, got {value}")
        if value < self._rho1:
            # Lowering the ceiling below the weight would unlearn: refused, never clipped.
            raise ValueError(
                f"rho1_max = {value} is below the learned rho1 = {self._rho1}; "
                "reset rho1 first (~/reset) to lower the ceiling"
            )
        self._rho1_max = float(value)

    @property
    def learning_enabled(self) -> bool:
        """Whether ``step`` may change rho1."""
        return self._learning_enabled

    @learning_enabled.setter
    def learning_enabled(self, value: bool) -> None:
        if not isinstance(value, bool):
            raise ValueError(f"learning_enabled must be True or False, got {value!r}")
        self._learning_enabled = value

    @property
    def v(self) -> float:
        """Output of the last ``step``: v = rho0 * u0 + rho1 * u1 (0 before the first step)."""
        return self._v

    @property
    def previous_u0(self) -> float:
        """u0 of the last ``step`` (the US sample, filtered if a filter is set; 0 before the
        first step)."""
        return self._previous_u0

    def step(self, u0: float, u1: float, learn: bool = True) -> float:
        """Take one tick's US (u0) and CS (u1), both in [0, 1]; learn; return v.

        ``learn=False`` takes the sample without learning from it: the first sample after a
        restart has no previous one, and a US already on then began before the restart.
        Raises ValueError for a non-finite or out-of-range input, leaving the state unchanged.
        """
        x0 = _unit_interval("u0 (US)", u0)
        x1 = _unit_interval("u1 (CS)", u1)
        us, cs = self._filter0.step(x0), self._filter1.step(x1)
        du0 = us - self._previous_u0
        if learn and self._learning_enabled and du0 > 0.0:
            self._rho1 = min(self._rho1 + self._mu * cs * du0, self._rho1_max)
        self._previous_u0 = us
        self._v = self._rho0 * us + self._rho1 * cs
        return self._v

    def reset(self, rho1: float) -> None:
        """Set rho1 (a learning reset, or restoring a stored weight).

        The previous US sample is kept, so a US that is on now is not taken as a new onset;
        ``v`` keeps its value until the next ``step``.
        """
        self.rho1 = rho1
