"""Parameters declared once, with a descriptor, and validated on every change.

A node lists its parameters as :class:`ParamSpec` s (default, description, unit, range,
read-only flag, choices); :class:`ValidatedParameters` declares them, refuses an invalid
value with a reason, keeping the old one, and applies an accepted one; :func:`config_of` builds
a configuration dataclass back from the values. docs/parameters.md and each package's
config/<package>.yaml are generated from the same specs (``python -m amos_tools.paramdoc``).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, TypeVar

from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    ParameterType,
    SetParametersResult,
)
from rclpy.exceptions import ParameterException
from rclpy.node import Node
from rclpy.parameter import Parameter

from amos_common.validation import finite

T = TypeVar("T")

_TYPES = {
    bool: ParameterType.PARAMETER_BOOL,
    int: ParameterType.PARAMETER_INTEGER,
    float: ParameterType.PARAMETER_DOUBLE,
    str: ParameterType.PARAMETER_STRING,
    tuple: ParameterType.PARAMETER_DOUBLE_ARRAY,
}


def is_integer_array(value: Any) -> bool:
    """A tuple default of integers declares an integer array parameter (others: doubles)."""
    return (
        isinstance(value, tuple)
        and bool(value)
        and all(isinstance(v, int) and not isinstance(v, bool) for v in value)
    )


@dataclass(frozen=True)
class ParamSpec:
    """One declared parameter: its default, meaning, unit, range and mutability."""

    name: str
    default: Any
    description: str
    unit: str = ""
    minimum: float | None = None
    maximum: float | None = None
    read_only: bool = False
    choices: tuple[str, ...] = ()
    #: A float parameter whose NaN means "not set" (e.g. an input override that is off).
    nan_means_unset: bool = False

    def descriptor(self) -> ParameterDescriptor:
        kind = type(self.default)
        text = self.description + (f" [{self.unit}]" if self.unit else "")
        if self.choices:
            text += f" (one of: {', '.join(self.choices)})"
        kind_code = (
            ParameterType.PARAMETER_INTEGER_ARRAY
            if is_integer_array(self.default)
            else _TYPES[kind]
        )
        descriptor = ParameterDescriptor(
            name=self.name, type=kind_code, description=text, read_only=self.read_only
        )
        bounded = self.minimum is not None or self.maximum is not None
        if bounded and self.nan_means_unset:
            # rclpy would refuse NaN against a range: state it and check it ourselves.
            descriptor.description += f" (range {self.minimum}..{self.maximum}, or .nan)"
        elif kind is float and bounded:
            descriptor.floating_point_range = [
                FloatingPointRange(
                    from_value=-math.inf if self.minimum is None else float(self.minimum),
                    to_value=math.inf if self.maximum is None else float(self.maximum),
                    step=0.0,
                )
            ]
        if kind is int and (self.minimum is not None or self.maximum is not None):
            descriptor.integer_range = [
                IntegerRange(
                    from_value=-(2**31) if self.minimum is None else int(self.minimum),
                    to_value=2**31 - 1 if self.maximum is None else int(self.maximum),
                    step=1,
                )
            ]
        return descriptor

    def check(self, value: Any) -> str | None:
        """Return why ``value`` is refused, or None when it is acceptable."""
        kind = type(self.default)
        if kind is tuple:
            return self._check_array(value)
        if kind is float and isinstance(value, int) and not isinstance(value, bool):
            value = float(value)
        if not isinstance(value, kind) or (kind is int and isinstance(value, bool)):
            return f"{self.name} must be a {kind.__name__}, got {value!r}"
        if kind is float and math.isnan(value) and self.nan_means_unset:
            return None
        if kind is float:
            try:
                finite(self.name, value)
            except ValueError as error:
                return str(error)
        if self.minimum is not None and value < self.minimum:
            return f"{self.name} must be >= {self.minimum}, got {value}"
        if self.maximum is not None and value > self.maximum:
            return f"{self.name} must be <= {self.maximum}, got {value}"
        if self.choices and value not in self.choices:
            return f"{self.name} must be one of {', '.join(self.choices)}, got {value!r}"
        return None

    def _check_array(self, value: Any) -> str | None:
        if is_integer_array(self.default) and not is_integer_array(value):
            return f"{self.name} must be a non-empty list of integers, got {value!r}"
        try:
            numbers = [float(v) for v in value]
        except (TypeError, ValueError):
            return f"{self.name} must be a list of numbers, got {value!r}"
        if not numbers:
            return f"{self.name} must not be empty"
        for number in numbers:
            try:
                finite(f"each value of {self.name}", number)
            except ValueError as error:
                return str(error)
            if self.minimum is not None and number < self.minimum:
                return f"{self.name} values must be >= {self.minimum}, got {number}"
            if self.maximum is not None and number > self.maximum:
                return f"{self.name} values must be <= {self.maximum}, got {number}"
        return None


class ValidatedParameters:
    """Declares a node's parameters from specs and refuses invalid values with a reason.

    As in ros2/demos, a change is validated in the on-set callback and applied in the post-set
    callback, which rclpy calls only once the change has been accepted:

    - ``check(values)`` may refuse a combination by raising ValueError. It is called with the
      full set of values the node would have after the change, and changes nothing.
    - ``apply(values)`` is called with the full set of values after each accepted change.

    At start-up the values (and ``check``) are checked as well: an invalid one raises
    ValueError with the reason. ``apply`` is not called at start-up: the node builds its state
    from :attr:`values` (or calls its apply once) when it is ready to.
    """

    def __init__(
        self,
        node: Node,
        specs: Sequence[ParamSpec],
        check: Callable[[dict[str, Any]], None] | None = None,
        apply: Callable[[dict[str, Any]], None] | None = None,
    ) -> None:
        self._node = node
        self._specs = {spec.name: spec for spec in specs}
        self._check = check
        self._apply = apply
        self.values: dict[str, Any] = _start_up_values(node, specs)
        if check is not None:
            check(dict(self.values))
        node.add_on_set_parameters_callback(self._validate)
        node.add_post_set_parameters_callback(self._commit)

    def __getitem__(self, name: str) -> Any:
        return self.values[name]

    def _validate(self, parameters: list[Parameter]) -> SetParametersResult:
        """The on-set callback: refuses with a reason, or accepts; changes nothing."""
        proposed = dict(self.values)
        for parameter in parameters:
            spec = self._specs.get(parameter.name)
            if spec is None:
                continue
            if spec.read_only:
                return self._refuse(f"{spec.name} is read-only after start")
            value = _normalised(spec, parameter.value)
            reason = spec.check(value)
            if reason is not None:
                return self._refuse(reason)
            proposed[spec.name] = value
        if self._check is not None:
            try:
                self._check(dict(proposed))
            except ValueError as error:
                return self._refuse(str(error))
        return SetParametersResult(successful=True)

    def _commit(self, parameters: list[Parameter]) -> None:
        """The post-set callback: the accepted change becomes the values, then is applied."""
        values = dict(self.values)
        for parameter in parameters:
            spec = self._specs.get(parameter.name)
            if spec is not None:
                values[spec.name] = _normalised(spec, parameter.value)
        self.values = values
        if self._apply is not None:
            self._apply(dict(values))

    def _refuse(self, reason: str) -> SetParametersResult:
        self._node.get_logger().warning(f"parameter change refused: {reason}")
        return SetParametersResult(successful=False, reason=reason)


def _start_up_values(node: Node, specs: Sequence[ParamSpec]) -> dict[str, Any]:
    """Declare ``specs`` on ``node`` and return their start-up values, each checked; raises
    ValueError naming the first invalid one."""
    for spec in specs:
        try:
            node.declare_parameter(spec.name, spec.default, spec.descriptor())
        except ParameterException as error:
            # A start-up value of the wrong type or outside the declared range.
            raise ValueError(f"invalid start-up parameter: {error}") from None
    values = {}
    for spec in specs:
        value = _normalised(spec, node.get_parameter(spec.name).value)
        reason = spec.check(value)
        if reason is not None:
            raise ValueError(f"invalid start-up parameter: {reason}")
        values[spec.name] = value
    return values


def _normalised(spec: ParamSpec, value: Any) -> Any:
    """Integers given for a float parameter become floats; arrays become tuples of floats."""
    kind = type(spec.default)
    if kind is float and isinstance(value, int) and not isinstance(value, bool):
        return float(value)
    if kind is tuple and is_integer_array(spec.default) and not isinstance(value, str):
        try:
            return tuple(value)
        except TypeError:
            return value
    if kind is tuple and value is not None and not isinstance(value, str):
        try:
            return tuple(float(v) for v in value)
        except (TypeError, ValueError):
            return value
    return value


def specs_of(
    config_type: type, prefix: str, *, read_only: bool = False, default: Any = None
) -> list[ParamSpec]:
    """One ParamSpec ``<prefix>.<field>`` per field of the dataclass ``config_type``, its default
    taken from ``default`` (an instance; the class's defaults when None) and its description,
    unit and range from the field's metadata (see ``amos_common.fields.described``)."""
    instance = config_type() if default is None else default
    specs = []
    for field in dataclasses.fields(config_type):
        value = getattr(instance, field.name)
        if isinstance(value, tuple):
            value = tuple(float(v) for v in value)
        elif (
            isinstance(value, int)
            and not isinstance(value, bool)
            and field.type
            in (
                "float",
                float,
            )
        ):
            value = float(value)
        meta = field.metadata
        specs.append(
            ParamSpec(
                f"{prefix}.{field.name}",
                value,
                meta.get("description", field.name.replace("_", " ")),
                unit=meta.get("unit", ""),
                minimum=meta.get("minimum"),
                maximum=meta.get("maximum"),
                read_only=read_only,
                choices=meta.get("choices", ()),
            )
        )
    return specs


def config_of(config_type: type[T], values: Mapping[str, Any], prefix: str) -> T:
    """The dataclass ``config_type`` built from the parameters ``<prefix>.<field>`` in
    ``values`` (the inverse of :func:`specs_of`), validated by its ``validate()`` when it has
    one (which raises ValueError with the reason)."""
    config = config_type(
        **{
            field.name: values[f"{prefix}.{field.name}"]
            for field in dataclasses.fields(config_type)
        }
    )
    validate = getattr(config, "validate", None)
    if validate is not None:
        validate()
    return config
