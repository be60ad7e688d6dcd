"""The life of a node process: the executor, Ctrl-C and SIGTERM, and a bounded teardown."""

from __future__ import annotations

import contextlib
import faulthandler
import functools
import os
import signal
import threading
from collections.abc import Callable, Sequence
from typing import Any

import rclpy
from rclpy.context import Context
from rclpy.executors import Executor, ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

from amos_common.tick_clock import shared_tick_clock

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
    """Spin until the context shuts down or ``stop_requested()`` is true, then return.

    A loop of ``spin_once`` rather than ``spin()``: rclpy 7.1's EventsExecutor.spin() polls (about
    40 % of a core while idle) and does not return when the context shuts down; its spin_once
    blocks quietly and raises ExternalShutdownException like the other executors, which here
    ends the loop like the shutdown seen between two calls."""
    context = context or executor.context
    try:
        while context.ok() and not stop_requested():
            executor.spin_once(timeout_sec=SPIN_PERIOD_S)
    except ExternalShutdownException:
        pass


class StopSignals:
    """SIGINT and SIGTERM, while installed, only record that a stop was asked for.

    They replace rclpy's own handlers, which shut the context down at once from another thread:
    that can fall while the node is still being built (its next create_* call fails) or while
    the EventsExecutor registers the node's callbacks, and a half-registered callback aborts the
    process when the executor is destroyed ("Destroying callback manager with callbacks
    remaining", exit -6). With these the main thread finishes what it is doing, then tears the
    node down and shuts the context down itself, in that order. Install from the main thread.

    A Python handler runs only when the main thread runs Python, and the stop is acted on only
    when the executor's spin returns; :meth:`watch` covers the time a spin does not return.
    """

    SIGNALS = (signal.SIGINT, signal.SIGTERM)

    def __init__(self) -> None:
        self.received: int | None = None
        self._previous: dict[int, Any] = {}
        self._lock = threading.Lock()
        self._wake: Callable[[], object] | None = None
        self._watcher: threading.Thread | None = None
        self._write_fd: int | None = None
        self._previous_wakeup_fd = -1

    def __enter__(self) -> StopSignals:
        for signum in self.SIGNALS:
            self._previous[signum] = signal.signal(signum, self._on_signal)
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.unwatch()
        for signum, handler in self._previous.items():
            signal.signal(signum, handler)
        self._previous.clear()

    def requested(self) -> bool:
        return self.received is not None

    def watch(self, wake: Callable[[], object], deadline_s: float) -> None:
        """From now on a stop signal is also seen by a thread of its own, at once, whatever the
        main thread is doing (through the signal module's wakeup fd): it records the signal,
        calls ``wake()`` (which should make the executor's spin return) and arms a deadline: if
        the process has not ended ``deadline_s`` later (a main thread stuck in a callback or in
        a spin that never returns), faulthandler prints every thread's stack and exits with
        status 1. Call from the main thread; :meth:`unwatch` ends it."""
        read_fd, self._write_fd = os.pipe()
        os.set_blocking(self._write_fd, False)
        self._wake = wake
        self._previous_wakeup_fd = signal.set_wakeup_fd(self._write_fd, warn_on_full_buffer=False)
        self._watcher = threading.Thread(
            target=self._watch, args=(read_fd, deadline_s), name="amos-stop-watch", daemon=True
        )
        self._watcher.start()

    def unwatch(self) -> None:
        """End :meth:`watch`; once this returns, ``wake`` is not called again."""
        if self._watcher is None:
            return
        with self._lock:
            self._wake = None
        signal.set_wakeup_fd(self._previous_wakeup_fd)
        os.close(self._write_fd)  # the watcher's read sees the end of the pipe
        self._watcher.join()
        self._watcher = None

    def _watch(self, read_fd: int, deadline_s: float) -> None:
        with open(read_fd, "rb", buffering=0) as pipe:
            while data := pipe.read(1):
                if data[0] not in self.SIGNALS:
                    continue
                if self.received is None:
                    self.received = data[0]
                with self._lock:
                    if self._wake is None:
                        return
                    faulthandler.dump_traceback_later(deadline_s, exit=True)
                    self._wake()

    def _on_signal(self, signum: int, _frame: object) -> None:
        self.received = signum


def _nothing() -> None:
    """A task that does nothing: queued, it makes the executor's spin_once return."""


#: Seconds a node may take from a stop signal to the end of spinning, and again from the end of
#: spinning to the end of its teardown (closing, which stores rho1 or finishes the recording,
#: then the middleware); past either, the process prints the stacks of all its threads and
#: exits with status 1.
STOP_TIMEOUT_S = 10.0


def run_node(node_factory: Callable[[], Node], args: list[str] | None = None) -> int:
    """Initialise rclpy, spin one node until Ctrl-C or SIGTERM, and shut down cleanly.

    The executor is chosen by $AMOS_EXECUTOR (see :data:`EXECUTOR_ENV`); the signals are
    handled by :class:`StopSignals`; the stop is bounded by :data:`STOP_TIMEOUT_S`."""
    return run_nodes([node_factory], args)


def run_nodes(node_factories: Sequence[Callable[[], Node]], args: list[str] | None = None) -> int:
    """:func:`run_node` for several nodes in one process, spun by one executor (a composed
    deployment): built in order, torn down in reverse order; the ROS arguments apply to each.
    Several nodes share one /clock subscription (amos_common.tick_clock.shared_tick_clock)."""
    try:
        kind = executor_kind()
    except ValueError as error:
        rclpy.logging.get_logger("amos").fatal(str(error))
        return 2
    with StopSignals() as stop:
        rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
        nodes: list[Node] = []
        executor = None
        exit_code = 0
        shared_clock = (
            shared_tick_clock(rclpy.get_default_context())
            if len(node_factories) > 1
            else contextlib.nullcontext()
        )
        try:
            with shared_clock as clock:
                for factory in node_factories:
                    nodes.append(factory())
                if clock is not None:  # one /clock subscription for them all
                    for node in nodes:
                        clock.drive(node)
            executor = make_executor(kind=kind)
            for node in nodes:
                executor.add_node(node)
            stop.watch(
                wake=functools.partial(executor.create_task, _nothing), deadline_s=STOP_TIMEOUT_S
            )
            spin_forever(executor, stop_requested=stop.requested)
            if stop.received is not None:
                for node in nodes:
                    node.get_logger().info(f"{signal.Signals(stop.received).name}: stopping")
        except ExternalShutdownException:
            pass  # rclpy.shutdown() called from a callback
        except ValueError as error:
            # Invalid start-up parameters: a clear message, no traceback.
            message = str(error)
            if len(nodes) < len(node_factories):
                logger = rclpy.logging.get_logger("amos")
                if len(node_factories) > 1:  # name the one of several that refused
                    name = getattr(node_factories[len(nodes)], "__name__", "a node")
                    message = f"{name}: {message}"
            else:
                logger = nodes[-1].get_logger()
            logger.fatal(message)
            exit_code = 2
        finally:
            # The last resort of a stop that hangs (a middleware teardown that never returns):
            # faulthandler's own thread, which needs no GIL, prints every thread's stack and
            # exits with status 1. Armed once the nodes stop spinning, whatever the reason.
            stop.unwatch()
            faulthandler.dump_traceback_later(STOP_TIMEOUT_S, exit=True)
            tear_down(executor, nodes)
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
