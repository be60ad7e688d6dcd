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
