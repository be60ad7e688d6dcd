"""Small rclpy helpers every AMOS node uses: QoS, parameter declaration, main()."""

from __future__ import annotations

import faulthandler
import math
import os
import signal
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import rclpy
from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    ParameterType,
    SetParametersResult,
)
from rclpy.context import Context
from rclpy.exceptions import ParameterException
from rclpy.executors import Executor, ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions

#: Per-tick data: reliable, so that lockstep never loses a tick; the queue is deep enough
#: (7 s at 14 Hz) that a recorder falling behind under load catches up without losing data.
TICK_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=100,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)
#: Latched state (rho1): a subscriber that joins late still gets the current value.
LATCHED_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=1,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)

#: Seconds between two repeats of the same warning.
WARN_THROTTLE_S = 2.0

_TYPES = {
    bool: ParameterType.PARAMETER_BOOL,
    int: ParameterType.PARAMETER_INTEGER,
    float: ParameterType.PARAMETER_DOUBLE,
    str: ParameterType.PARAMETER_STRING,
    tuple: ParameterType.PARAMETER_DOUBLE_ARRAY,
}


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
        descriptor = ParameterDescriptor(
            name=self.name, type=_TYPES[kind], description=text, read_only=self.read_only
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
        if kind is float and not math.isfinite(value):
            return f"{self.name} must be finite, got {value}"
        if self.minimum is not None and value < self.minimum:
            return f"{self.name} must be >= {self.minimum}, got {value}"
        if self.maximum is not None and value > self.maximum:
            return f"{self.name} must be <= {self.maximum}, got {value}"
        if self.choices and value not in self.choices:
            return f"{self.name} must be one of {', '.join(self.choices)}, got {value!r}"
        return None

    def _check_array(self, value: Any) -> str | None:
        try:
            numbers = [float(v) for v in value]
        except (TypeError, ValueError):
            return f"{self.name} must be a list of numbers, got {value!r}"
        if not numbers:
            return f"{self.name} must not be empty"
        for number in numbers:
            if not math.isfinite(number):
                return f"{self.name} must hold finite numbers, got {number}"
            if self.minimum is not None and number < self.minimum:
                return f"{self.name} values must be >= {self.minimum}, got {number}"
            if self.maximum is not None and number > self.maximum:
                return f"{self.name} values must be <= {self.maximum}, got {number}"
        return None


class ValidatedParameters:
    """Declares a node's parameters from specs and refuses invalid values with a reason.

    ``on_change(values)`` may refuse a combination by raising ValueError; it is called with
    the full set of values the node would have after the change.
    """

    def __init__(
        self,
        node: Node,
        specs: Sequence[ParamSpec],
        on_change: Callable[[dict[str, Any]], None] | None = None,
    ) -> None:
        self._node = node
        self._specs = {spec.name: spec for spec in specs}
        self._on_change = on_change
        self.values: dict[str, Any] = {}
        for spec in specs:
            try:
                node.declare_parameter(spec.name, spec.default, spec.descriptor())
            except ParameterException as error:
                # A start-up value of the wrong type or outside the declared range.
                raise ValueError(f"invalid start-up parameter: {error}") from None
        for spec in specs:
            value = _normalised(spec, node.get_parameter(spec.name).value)
            reason = spec.check(value)
            if reason is not None:
                raise ValueError(f"invalid start-up parameter: {reason}")
            self.values[spec.name] = value
        if on_change is not None:
            on_change(dict(self.values))
        node.add_on_set_parameters_callback(self._validate)

    def __getitem__(self, name: str) -> Any:
        return self.values[name]

    def _validate(self, parameters: list[Parameter]) -> SetParametersResult:
        proposed = dict(self.values)
        for parameter in parameters:
            spec = self._specs.get(parameter.name)
            if spec is None:
                continue
            if spec.read_only:
                return self._refuse(f"{spec.name} is read-only after start")
            value = parameter.value
            if (
                type(spec.default) is float
                and isinstance(value, int)
                and not isinstance(value, bool)
            ):
                value = float(value)
            reason = spec.check(value)
            if reason is not None:
                return self._refuse(reason)
            proposed[spec.name] = value
        if self._on_change is not None:
            try:
                self._on_change(dict(proposed))
            except ValueError as error:
                return self._refuse(str(error))
        self.values = proposed
        return SetParametersResult(successful=True)

    def _refuse(self, reason: str) -> SetParametersResult:
        self._node.get_logger().warning(f"parameter change refused: {reason}")
        return SetParametersResult(successful=False, reason=reason)


def _normalised(spec: ParamSpec, value: Any) -> Any:
    """Integers given for a float parameter become floats; arrays become tuples of floats."""
    kind = type(spec.default)
    if kind is float and isinstance(value, int) and not isinstance(value, bool):
        return float(value)
    if kind is tuple and value is not None and not isinstance(value, str):
        try:
            return tuple(float(v) for v in value)
        except (TypeError, ValueError):
            return value
    return value


def finite_or_none(value: float) -> float | None:
    """The value as a float when it is a finite number, else None."""
    try:
        number = float(value)
    except (TypeError, ValueError):
        return None
    return number if math.isfinite(number) else None


#: Environment variable that picks the executor of every AMOS process: ``events`` (rclpy's
#: EventsExecutor, the default: it dispatches from C++ and costs a fraction of the waitset
#: executor's time per message; docs/performance.md) or ``single`` (SingleThreadedExecutor).
EXECUTOR_ENV = "AMOS_EXECUTOR"
EXECUTORS = ("events", "single")
DEFAULT_EXECUTOR = "events"
#: spin_once timeout of :func:`spin_forever` (s): how long a stop request (SIGINT, SIGTERM)
#: may wait before the loop sees it. An idle ico_node used 0.17 / 0.27 / 0.57 % of a core
#: with 1 / 0.25 / 0.1 s.
SPIN_PERIOD_S = 0.25


def executor_kind(kind: str | None = None) -> str:
    """The executor to use: ``kind`` if given, else $AMOS_EXECUTOR, else the default."""
    chosen = (kind or os.environ.get(EXECUTOR_ENV, "") or DEFAULT_EXECUTOR).strip().lower()
    if chosen not in EXECUTORS:
        raise ValueError(
            f"{EXECUTOR_ENV}={chosen!r} is not an executor; expected one of {', '.join(EXECUTORS)}"
        )
    return chosen


def make_executor(context: Context | None = None, kind: str | None = None) -> Executor:
    """A new executor of the chosen kind (see :data:`EXECUTOR_ENV`) for ``context``; the
    SingleThreadedExecutor where this rclpy has no EventsExecutor (an older Jazzy)."""
    if executor_kind(kind) == "events":
        try:
            from rclpy.experimental import EventsExecutor
        except ImportError:
            rclpy.logging.get_logger("amos").warning(
                "this rclpy has no EventsExecutor: using the SingleThreadedExecutor"
            )
        else:
            return EventsExecutor(context=context)
    return SingleThreadedExecutor(context=context)


def spin_forever(
    executor: Executor,
    context: Context | None = None,
    stop_requested: Callable[[], bool] = lambda: False,
) -> None:
    """Spin until the context shuts down or ``stop_requested()`` is true.

    A loop of ``spin_once`` rather than ``spin()``: rclpy 7.1's EventsExecutor.spin() polls (about
    40 % of a core while idle) and does not return when the context shuts down; its spin_once
    blocks quietly and raises ExternalShutdownException like the other executors."""
    context = context or executor.context
    while context.ok() and not stop_requested():
        executor.spin_once(timeout_sec=SPIN_PERIOD_S)


class StopSignals:
    """SIGINT and SIGTERM, while installed, only record that a stop was asked for.

    They replace rclpy's own handlers, which shut the context down at once from another thread:
    that can fall while the node is still being built (its next create_* call fails) or while
    the EventsExecutor registers the node's callbacks, and a half-registered callback aborts the
    process when the executor is destroyed ("Destroying callback manager with callbacks
    remaining", exit -6). With these the main thread finishes what it is doing, then tears the
    node down and shuts the context down itself, in that order. Install from the main thread.
    """

    SIGNALS = (signal.SIGINT, signal.SIGTERM)

    def __init__(self) -> None:
        self.received: int | None = None
        self._previous: dict[int, Any] = {}

    def __enter__(self) -> StopSignals:
        for signum in self.SIGNALS:
            self._previous[signum] = signal.signal(signum, self._on_signal)
        return self

    def __exit__(self, *exc_info: object) -> None:
        for signum, handler in self._previous.items():
            signal.signal(signum, handler)
        self._previous.clear()

    def requested(self) -> bool:
        return self.received is not None

    def _on_signal(self, signum: int, _frame: object) -> None:
        self.received = signum


#: Seconds a node may take from the end of spinning to the end of its teardown (closing, which
#: stores rho1 or finishes the recording, then the middleware); past it the process prints the
#: stacks of all its threads and exits with status 1.
STOP_TIMEOUT_S = 10.0


def run_node(node_factory: Callable[[], Node], args: list[str] | None = None) -> int:
    """Initialise rclpy, spin one node until Ctrl-C or SIGTERM, and shut down cleanly.

    The executor is chosen by $AMOS_EXECUTOR (see :data:`EXECUTOR_ENV`); the signals are
    handled by :class:`StopSignals`; the stop is bounded by :data:`STOP_TIMEOUT_S`."""
    try:
        kind = executor_kind()
    except ValueError as error:
        rclpy.logging.get_logger("amos").fatal(str(error))
        return 2
    with StopSignals() as stop:
        rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
        node = None
        executor = None
        exit_code = 0
        try:
            node = node_factory()
            executor = make_executor(kind=kind)
            executor.add_node(node)
            spin_forever(executor, stop_requested=stop.requested)
            if stop.received is not None:
                node.get_logger().info(f"{signal.Signals(stop.received).name}: stopping")
        except ExternalShutdownException:
            pass  # rclpy.shutdown() called from a callback
        except ValueError as error:
            # Invalid start-up parameters: a clear message, no traceback.
            logger = node.get_logger() if node is not None else rclpy.logging.get_logger("amos")
            logger.fatal(str(error))
            exit_code = 2
        finally:
            # The last resort of a stop that hangs (a middleware teardown that never returns):
            # faulthandler's own thread, which needs no GIL, prints every thread's stack and
            # exits with status 1. Armed once the node stops spinning, whatever the reason.
            faulthandler.dump_traceback_later(STOP_TIMEOUT_S, exit=True)
            tear_down(executor, [node] if node is not None else [])
            faulthandler.cancel_dump_traceback_later()
    return exit_code


def tear_down(
    executor: Executor | None, nodes: Sequence[Node], context: Context | None = None
) -> None:
    """Close (where a node has ``close()``), remove and destroy ``nodes``, last first; then shut
    the executor and the context down."""
    for node in reversed(nodes):
        close = getattr(node, "close", None)
        if close is not None:
            close()
        if executor is not None:
            executor.remove_node(node)
        node.destroy_node()
    if executor is not None:
        executor.shutdown()
    rclpy.try_shutdown(context=context)
