"""The VRN names the input it refuses (amos_cpg.vrn): the survivors of scripts/mutate.sh vrn
(docs/testing.md). The message is amos_common.validation.finite's, with the argument's name."""

from __future__ import annotations

import math

import pytest
from amos_cpg.vrn import vrn, vrn_hidden


@pytest.mark.parametrize("function", [vrn, vrn_hidden])
def test_a_non_finite_x_is_refused_as_x(function) -> None:
    with pytest.raises(ValueError, match=r"^x must be a finite number, got nan$"):
        function(math.nan, 0.5)


@pytest.mark.parametrize("function", [vrn, vrn_hidden])
def test_a_non_finite_y_is_refused_as_y(function) -> None:
    with pytest.raises(ValueError, match=r"^y must be a finite number, got -inf$"):
        function(0.5, -math.inf)
