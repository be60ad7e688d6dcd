"""The phase switching network (PSN) between the CPG and the CTr and FTi (and VRN) pathways.

A feed-forward network of twelve tanh neurons, updated synchronously once per tick, so each
layer adds one tick of delay (docs/model.md §3, the AMOS II values). With activations ``n`` and
outputs ``σ(n) = tanh(n)``, CPG outputs ``c0, c1`` and phase input ``I3``::

    n0 = −I3 + 1                     n1 = I3
    n2 = 0.5·c0 − 5·σ(n0)            n3 = 0.5·c1 − 5·σ(n1)
    n4 = 0.5·c1 − 5·σ(n0)            n5 = 0.5·c0 − 5·σ(n1)
    n6..n9 = 0.5·σ(n2..n5) + 0.5
    n10 = 3·(σ(n6) + σ(n7)) − 1.35   n11 = 3·(σ(n8) + σ(n9)) − 1.35

``n0``/``n1`` gate the two branches (−5 inhibits a branch). With I3 = 1 only n2 and n4 pass,
so the output σ(n10) follows c0 and σ(n11) follows c1; with I3 = 0 only n3 and n5 pass and the
two are swapped. The outputs follow the CPG two ticks late (c enters n2..n5 in the tick it is
given), a change of I3 reaches them three ticks late. Outputs lie in about ±0.5 for |c| ≤ 1.

σ(n10) drives the CTr joints, σ(n11) the FTi stroke (and the TC joints, through the VRNs): since
c0 leads c1 by a quarter period, the FTi signal lags the CTr signal by π/2 with I3 = 1 and leads
it by π/2 with I3 = 0, which is what the paper asks of the PSN (motor.py).
"""

from __future__ import annotations

import numpy as np
from amos_common.validation import finite

#: Number of PSN neurons n0..n11.
N_NEURONS = 12


class PhaseSwitchingNetwork:
    """The 12-neuron PSN; :meth:`step` once per tick returns the outputs (σ(n10), σ(n11))."""

    def __init__(self) -> None:
        self._n = np.zeros(N_NEURONS)

    @property
    def activations(self) -> np.ndarray:
        """Activations n0..n11 after the last step (a copy)."""
        return self._n.copy()

    @property
    def outputs(self) -> tuple[float, float]:
        """(σ(n10), σ(n11)) after the last step."""
        return float(np.tanh(self._n[10])), float(np.tanh(self._n[11]))

    def reset(self) -> None:
        """All activations back to zero."""
        self._n = np.zeros(N_NEURONS)

    def step(self, c0: float, c1: float, i3: float) -> tuple[float, float]:
        """One synchronous update from CPG outputs ``c0, c1`` and phase input ``I3``.

        Returns (σ(n10), σ(n11)): with I3 = 1, σ(n10) follows c0 and σ(n11) follows c1;
        with I3 = 0 they are swapped. Raises ``ValueError`` for non-finite inputs.
        """
        c0 = finite("c0", c0)
        c1 = finite("c1", c1)
        i3 = finite("I3", i3)
        o = np.tanh(self._n)
        n = np.empty(N_NEURONS)
        n[0] = -i3 + 1.0
        n[1] = i3
        n[2] = 0.5 * c0 - 5.0 * o[0]
        n[3] = 0.5 * c1 - 5.0 * o[1]
        n[4] = 0.5 * c1 - 5.0 * o[0]
        n[5] = 0.5 * c0 - 5.0 * o[1]
        n[6:10] = 0.5 * o[2:6] + 0.5
        n[10] = 3.0 * (o[6] + o[7]) - 1.35
        n[11] = 3.0 * (o[8] + o[9]) - 1.35
        self._n = n
        return self.outputs
