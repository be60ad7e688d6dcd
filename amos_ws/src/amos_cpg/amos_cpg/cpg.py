"""The SO(2) central pattern generator of AMOS, its two weight profiles and a frequency probe.

Two fully connected tanh neurons H1, H2 with no bias, updated once per control tick::

    a(t+1) = W(v) · tanh(a(t)),    o(t) = tanh(a(t)),    W = [[w11, w12], [w21, w22]]

The learner output ``v`` modulates the weights. Two profiles (docs/model.md §4):

``paper`` — the weights exactly as printed in the paper::

    w11 = w22 = 0.75·v + 1.125,   w12 = 1.5·v − 0.35,   w21 = −1.5·v + 0.35

  The network then settles to a fixed point for v ≈ 0.17–0.34 (no rhythm) and rotates the
  other way above that band.

``escape`` (default) — the behaviour the paper describes, with ``v_loc = clip(v, 0, 1)``::

    w11 = w22 = 1.125 + 0.75·v_loc,   w12 = −(0.35 + 0.8·v_loc),   w21 = +(0.35 + 0.8·v_loc)

  It equals the printed matrix at v = 0 and its transpose at v = 1 (same eigenvalues), and the
  frequency rises monotonically in between: 0.66 Hz at v = 0, 1.09 Hz at v = 1 at 14 Hz ticks.

Time is discrete: one :meth:`So2Cpg.step` is one control tick (``TICK_RATE_HZ``, 14 Hz).
"""

from __future__ import annotations

import math

import numpy as np
from amos_common.names import TICK_RATE_HZ
from amos_common.validation import finite

PROFILES: tuple[str, ...] = ("escape", "paper")
DEFAULT_PROFILE = "escape"

#: Activation (a1, a2) the CPG starts from; the golden frequencies of model.md use it.
DEFAULT_INITIAL_STATE: tuple[float, float] = (0.1, 0.1)

#: Ticks iterated by the frequency probe; the first half is discarded as transient.
DEFAULT_PROBE_TICKS = 4000

#: Peak-to-peak output below which the probe calls the network settled (fixed point).
FIXED_POINT_TOLERANCE = 1e-6


def check_profile(profile: str) -> str:
    """Return ``profile`` if it names a known profile, else raise ``ValueError``."""
    if profile not in PROFILES:
        raise ValueError(f"unknown locomotion profile {profile!r}; expected one of {PROFILES}")
    return profile


def local_drive(v: float) -> float:
    """The escape profile's bounded drive ``v_loc = clip(v, 0, 1)``."""
    return min(max(finite("v", v), 0.0), 1.0)


def cpg_weights(v: float, profile: str = DEFAULT_PROFILE) -> np.ndarray:
    """The 2×2 CPG weight matrix ``[[w11, w12], [w21, w22]]`` for learner output ``v``.

    paper:  w11 = w22 = 0.75·v + 1.125, w12 = 1.5·v − 0.35, w21 = −1.5·v + 0.35 (no clipping).
    escape: v_loc = clip(v, 0, 1); w11 = w22 = 1.125 + 0.75·v_loc,
            w12 = −(0.35 + 0.8·v_loc), w21 = +(0.35 + 0.8·v_loc).

    Raises ``ValueError`` for a non-finite ``v`` or an unknown profile.
    """
    check_profile(profile)
    v = finite("v", v)
    if profile == "paper":
        w11 = w22 = 0.75 * v + 1.125
        w12 = 1.5 * v - 0.35
        w21 = -1.5 * v + 0.35
    else:
        v_loc = local_drive(v)
        w11 = w22 = 1.125 + 0.75 * v_loc
        w12 = -(0.35 + 0.8 * v_loc)
        w21 = +(0.35 + 0.8 * v_loc)
    return np.array([[w11, w12], [w21, w22]], dtype=float)


class So2Cpg:
    """The two-neuron SO(2) oscillator, one :meth:`step` per control tick.

    ``a(t+1) = W(v) · tanh(a(t))``; the outputs ``(o1, o2) = tanh(a)`` drive the PSN and VRNs.
    For the weights of both profiles at v = 0 (and of ``escape`` at every v) the rotation is
    counter-clockwise in the (o1, o2) plane: o1 leads o2 by about a quarter period.
    """

    def __init__(
        self,
        profile: str = DEFAULT_PROFILE,
        initial_state: tuple[float, float] = DEFAULT_INITIAL_STATE,
    ) -> None:
        self.profile = profile
        state = np.array(initial_state, dtype=float)
        if state.shape != (2,) or not np.all(np.isfinite(state)):
            raise ValueError(
                f"initial_state must be two finite activations (a1, a2), got {initial_state!r}"
            )
        self._initial_state = state
        self._a = state.copy()
        self._weights = cpg_weights(0.0, self._profile)

    @property
    def profile(self) -> str:
        """Weight profile, ``escape`` or ``paper``; takes effect at the next step."""
        return self._profile

    @profile.setter
    def profile(self, profile: str) -> None:
        self._profile = check_profile(profile)

    @property
    def state(self) -> np.ndarray:
        """Activations (a1, a2) after the last step (a copy)."""
        return self._a.copy()

    @property
    def outputs(self) -> np.ndarray:
        """Outputs (o1, o2) = tanh(a) after the last step (a copy)."""
        return np.tanh(self._a)

    @property
    def weights(self) -> np.ndarray:
        """The weight matrix used by the last step (a copy)."""
        return self._weights.copy()

    def reset(self) -> None:
        """Return to the initial state."""
        self._a = self._initial_state.copy()

    def step(self, v: float) -> np.ndarray:
        """Advance one tick with the weights W(v) and return the outputs (o1, o2)."""
        self._weights = cpg_weights(v, self._profile)
        self._a = self._weights @ np.tanh(self._a)
        return self.outputs


def _settled_outputs(v: float, profile: str, ticks: int) -> np.ndarray:
    """Outputs of a fresh CPG over the second half of ``ticks`` ticks at constant ``v``."""
    if isinstance(ticks, bool) or not isinstance(ticks, int) or ticks < 100:
        raise ValueError(f"ticks must be an integer of at least 100, got {ticks!r}")
    weights = cpg_weights(v, profile)
    a = np.array(DEFAULT_INITIAL_STATE, dtype=float)
    outputs = np.empty((ticks, 2))
    for k in range(ticks):
        a = weights @ np.tanh(a)
        outputs[k] = np.tanh(a)
    return outputs[ticks // 2 :]


def phase_advance(
    v: float, profile: str = DEFAULT_PROFILE, ticks: int = DEFAULT_PROBE_TICKS
) -> float:
    """Mean rotation of the outputs per tick, in radians, measured after the transient.

    Positive: counter-clockwise in the (o1, o2) plane (o1 leads o2); negative: the reverse;
    0.0 when the network settles to a fixed point. The angle is taken about the mean output.
    """
    outputs = _settled_outputs(v, profile, ticks)
    if np.ptp(outputs, axis=0).max() < FIXED_POINT_TOLERANCE:
        return 0.0
    centred = outputs - outputs.mean(axis=0)
    angle = np.unwrap(np.arctan2(centred[:, 1], centred[:, 0]))
    return float((angle[-1] - angle[0]) / (len(angle) - 1))


def oscillation_frequency(
    v: float,
    profile: str = DEFAULT_PROFILE,
    rate_hz: float = TICK_RATE_HZ,
    ticks: int = DEFAULT_PROBE_TICKS,
) -> float:
    """Measured oscillation frequency in Hz at constant ``v`` (0.0 at a fixed point).

    ``f = |phase_advance(v)| · rate_hz / 2π``: a fresh CPG from (0.1, 0.1) is iterated for
    ``ticks`` ticks, the first half is discarded, and the mean rotation per tick is measured.
    """
    rate_hz = finite("rate_hz", rate_hz)
    if rate_hz <= 0.0:
        raise ValueError(f"rate_hz must be positive, got {rate_hz}")
    return abs(phase_advance(v, profile, ticks)) * rate_hz / (2.0 * math.pi)
