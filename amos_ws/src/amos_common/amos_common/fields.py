"""Dataclass fields that carry their own documentation (pure Python).

A configuration dataclass of a pure module declares each field with :func:`described`; the
node turns the fields into ROS parameters (``amos_common.parameters.specs_of``) and the
documentation is generated from the same metadata, so the meaning of a field is written once.
"""

from __future__ import annotations

import dataclasses
from typing import Any


def described(
    default: Any,
    description: str,
    unit: str = "",
    minimum: float | None = None,
    maximum: float | None = None,
    choices: tuple[str, ...] = (),
) -> Any:
    """A dataclass field with ``default`` whose metadata hold its description, unit, range and,
    for a string, the values it may take."""
    metadata: dict[str, Any] = {"description": description, "unit": unit}
    if choices:
        metadata["choices"] = tuple(choices)
    if minimum is not None:
        metadata["minimum"] = minimum
    if maximum is not None:
        metadata["maximum"] = maximum
    if isinstance(default, (list, dict, set)):
        raise ValueError("described() takes immutable defaults (use a tuple)")
    return dataclasses.field(default=default, metadata=metadata)
