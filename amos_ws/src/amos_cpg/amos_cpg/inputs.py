"""The five input neurons I1..I5 of the locomotion control and their fixed overrides.

I1 triggers the self-protective reflex; I2 inhibits the lateral (FTi) stroke; I3 switches the
phase of the PSN; I4 and I5 drive the right and the left VRN (docs/model.md §3). Which values a
walking pattern gives them is in :mod:`amos_cpg.patterns`.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

from amos_common.validation import finite

INPUT_NAMES: tuple[str, ...] = ("i1", "i2", "i3", "i4", "i5")


@dataclass(frozen=True)
class LocomotionInputs:
    """I1 reflex, I2 lateral-stroke inhibition, I3 phase switch, I4 right and I5 left VRN drive."""

    i1: float
    i2: float
    i3: float
    i4: float
    i5: float

    def __post_init__(self) -> None:
        for name in INPUT_NAMES:
            finite(name.upper(), getattr(self, name))

    def as_dict(self) -> dict[str, float]:
        return {name: float(getattr(self, name)) for name in INPUT_NAMES}


def check_overrides(overrides: Mapping[str, float] | None) -> dict[str, float]:
    """Fixed input values by name (``"i1"`` … ``"i5"``), each finite and in [−1, 1]."""
    if overrides is None:
        return {}
    checked: dict[str, float] = {}
    for name, value in overrides.items():
        if name not in INPUT_NAMES:
            raise ValueError(f"unknown input override {name!r}; expected some of {INPUT_NAMES}")
        number = finite(f"override {name}", value)
        if not -1.0 <= number <= 1.0:
            raise ValueError(f"override {name} must lie in [-1, 1], got {number}")
        checked[name] = number
    return checked
