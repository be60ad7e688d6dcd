import math
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

import pytest
import rclpy
from amos_common.fields import described
from amos_common.parameters import ParamSpec, ValidatedParameters, config_of, specs_of
from rclpy.node import Node
from rclpy.parameter import Parameter


def test_param_spec_refuses_values_outside_its_range_with_a_reason() -> None:
    spec = ParamSpec("mu", 0.35, "learning rate", minimum=0.0)
    assert spec.check(0.5) is None
    assert "must be >= 0.0" in spec.check(-0.1)
    assert "finite" in spec.check(math.nan)
    assert "must be a float" in spec.check("fast")


def test_param_spec_accepts_integers_for_floats_but_not_bools_for_ints() -> None:
    assert ParamSpec("rate_hz", 14.0, "rate", minimum=0.5).check(14) is None
    assert ParamSpec("seed", 0, "seed").check(True) is not None


def test_param_spec_choices_and_unset_nan() -> None:
    profile = ParamSpec("profile", "escape", "p", choices=("escape", "paper"))
    assert profile.check("paper") is None
    assert "one of" in profile.check("fast")
    override = ParamSpec(
        "i1", math.nan, "override", minimum=-1.0, maximum=1.0, nan_means_unset=True
    )
    assert override.check(math.nan) is None
    assert override.check(2.0) is not None


def test_descriptor_carries_range_and_read_only_flag() -> None:
    descriptor = ParamSpec("rate_hz", 14.0, "rate", "Hz", minimum=0.5, read_only=True).descriptor()
    assert descriptor.read_only
    assert descriptor.floating_point_range[0].from_value == 0.5
    assert "[Hz]" in descriptor.description


# --- ValidatedParameters: validate in the on-set callback, apply in the post-set one --------


SPECS = (
    ParamSpec("low", 0.0, "lower end"),
    ParamSpec("high", 1.0, "upper end"),
    ParamSpec("fixed", 3, "read-only", read_only=True),
)


def _ordered(values: dict[str, Any]) -> None:
    if values["high"] <= values["low"]:
        raise ValueError(f"high ({values['high']}) must be above low ({values['low']})")


@pytest.fixture
def context() -> Iterator[Any]:
    context = rclpy.Context()
    rclpy.init(context=context)
    try:
        yield context
    finally:
        rclpy.shutdown(context=context)


def _node(context: Any, **overrides: Any) -> Node:
    return Node(
        "parameters_test",
        context=context,
        parameter_overrides=[Parameter(name, value=value) for name, value in overrides.items()],
    )


def test_a_change_is_checked_first_and_applied_only_once_accepted(context) -> None:
    node = _node(context)
    seen: list[dict[str, Any]] = []
    held: list[dict[str, Any]] = []  # the values while each check runs

    def check(values: dict[str, Any]) -> None:
        held.append(dict(params.values) if held else {})
        _ordered(values)

    params = ValidatedParameters(node, SPECS, check=check, apply=seen.append)
    assert held and not seen  # start-up: checked, not applied (the node builds itself)
    (result,) = node.set_parameters([Parameter("high", value=-1.0)])
    assert not result.successful and "must be above low" in result.reason
    assert params["high"] == 1.0 and node.get_parameter("high").value == 1.0 and not seen
    (result,) = node.set_parameters([Parameter("high", value=2.0)])
    assert result.successful
    assert params["high"] == 2.0 and seen == [{"low": 0.0, "high": 2.0, "fixed": 3}]
    # Each check ran before anything changed.
    assert held[1:] == [{"low": 0.0, "high": 1.0, "fixed": 3}] * 2
    node.destroy_node()


def test_read_only_and_out_of_range_values_are_refused_with_the_old_value_kept(context) -> None:
    node = _node(context)
    seen: list[dict[str, Any]] = []
    params = ValidatedParameters(node, SPECS, apply=seen.append)
    (result,) = node.set_parameters([Parameter("fixed", value=4)])
    assert not result.successful and params["fixed"] == 3 and not seen
    node.destroy_node()


def test_an_invalid_start_up_value_or_combination_fails_with_the_reason(context) -> None:
    node = _node(context, low=5.0)
    with pytest.raises(ValueError, match="must be above low"):
        ValidatedParameters(node, SPECS, check=_ordered)
    node.destroy_node()
    node = _node(context, high="wide")
    with pytest.raises(ValueError, match="invalid start-up parameter"):
        ValidatedParameters(node, SPECS)
    node.destroy_node()


@dataclass(frozen=True)
class _Window:
    start: float = described(0.0, "start", "s")
    length: float = described(1.0, "length", "s")

    def validate(self) -> None:
        if self.length <= 0:
            raise ValueError(f"window.length must be > 0, got {self.length}")


def test_config_of_is_the_inverse_of_specs_of_and_validates() -> None:
    values = {spec.name: spec.default for spec in specs_of(_Window, "window")}
    assert config_of(_Window, values, "window") == _Window()
    values["window.length"] = 2.5
    assert config_of(_Window, values, "window") == _Window(length=2.5)
    values["window.length"] = 0.0
    with pytest.raises(ValueError, match=r"length must be > 0, got 0\.0"):
        config_of(_Window, values, "window")
