"""The input neurons' checks name what they refuse (amos_cpg.inputs): the survivors of
scripts/mutate.sh inputs (docs/testing.md). The messages are the ones the docstrings promise."""

from __future__ import annotations

import math

import pytest
from amos_cpg.inputs import LocomotionInputs, check_overrides


def test_a_non_finite_input_neuron_is_refused_by_its_upper_case_name() -> None:
    with pytest.raises(ValueError, match=r"^I3 must be a finite number, got nan$"):
        LocomotionInputs(i1=0.0, i2=0.0, i3=math.nan, i4=0.0, i5=0.0)


def test_a_non_finite_override_is_refused_by_name() -> None:
    with pytest.raises(ValueError, match=r"^override i2 must be a finite number, got inf$"):
        check_overrides({"i2": math.inf})


@pytest.mark.parametrize("value", [-1.5, -1.0 - 1e-9, 1.0 + 1e-9, 1.5])
def test_an_override_outside_minus_one_to_one_is_refused(value: float) -> None:
    with pytest.raises(ValueError, match=r"^override i4 must lie in \[-1, 1\]"):
        check_overrides({"i4": value})


def test_the_ends_of_minus_one_to_one_are_accepted() -> None:
    assert check_overrides({"i4": -1.0, "i5": 1.0}) == {"i4": -1.0, "i5": 1.0}
