"""The PSN names the input it refuses (amos_cpg.psn): the survivors of scripts/mutate.sh psn
(docs/testing.md). The message is amos_common.validation.finite's, with the input's name as the
docstring writes it (c0, c1, I3)."""

from __future__ import annotations

import math

import pytest
from amos_cpg.psn import PhaseSwitchingNetwork


@pytest.mark.parametrize(
    ("inputs", "name"),
    [((math.nan, 0.0, 1.0), "c0"), ((0.0, math.inf, 1.0), "c1"), ((0.0, 0.0, math.nan), "I3")],
)
def test_a_non_finite_input_is_refused_by_its_name(inputs: tuple, name: str) -> None:
    with pytest.raises(ValueError, match=rf"^{name} must be a finite number, got "):
        PhaseSwitchingNetwork().step(*inputs)


def test_each_branch_is_inhibited_by_five_times_its_gate() -> None:
    # By hand from the equations of the module docstring: from rest, the first step gives
    # n0 = 1 - I3 and n1 = I3 (all outputs were 0); the second step gates n2..n5 with
    # -5 tanh(n0) and -5 tanh(n1). I3 = 0.5 opens both gates halfway: tanh(0.5) = 0.4621.
    c0, c1, i3 = 0.4, -0.2, 0.5
    psn = PhaseSwitchingNetwork()
    psn.step(c0, c1, i3)
    psn.step(c0, c1, i3)
    n = psn.activations
    gate = 5.0 * math.tanh(0.5)
    assert n[0] == 0.5 and n[1] == 0.5
    assert n[2] == pytest.approx(0.5 * c0 - gate, abs=1e-12)
    assert n[3] == pytest.approx(0.5 * c1 - gate, abs=1e-12)
    assert n[4] == pytest.approx(0.5 * c1 - gate, abs=1e-12)
    assert n[5] == pytest.approx(0.5 * c0 - gate, abs=1e-12)
