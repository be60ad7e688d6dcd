"""SIGINT and SIGTERM stop a node through run_node's main thread, never half-way.

rclpy's own handlers shut the context down the moment the signal arrives, from another thread.
A signal during construction then made the node's next create_* call fail, and one while the
EventsExecutor was registering the node's callbacks aborted the process at exit (CI saw
"Destroying callback manager with callbacks remaining", exit -6). The second window is too
narrow to hit on purpose; the first is the same cause and can be hit every time, by a node
that signals itself while it is being built.
"""

from __future__ import annotations

import signal
import subprocess
import sys
import textwrap

import pytest
from amos_common.lifecycle import StopSignals
from amos_testing import unique_namespace


def _run_script(script: str, *args: str) -> subprocess.CompletedProcess:
    """Run ``script`` in a python of its own, stdout and stderr in one stream, in their order.
    The timeout is far below the 600 s the hanging-stop script would otherwise take."""
    return subprocess.run(
        [sys.executable, "-c", script, *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        timeout=60,
    )


NODE_THAT_SIGNALS_ITSELF = textwrap.dedent(
    """
    import os, signal, sys
    from amos_common.lifecycle import StopSignals, run_node
    from rclpy.node import Node
    from rclpy.signals import SignalHandlerOptions, get_current_signal_handlers_options
    from std_msgs.msg import Float32
    from std_srvs.srv import Trigger

    class SignalledWhileBuilt(Node):
        def __init__(self):
            super().__init__("signalled_while_built", namespace=sys.argv[2])
            signum = getattr(signal, sys.argv[1])
            os.kill(os.getpid(), signum)
            # os.kill runs the Python handler before it returns: StopSignals has the signal now.
            handler = signal.getsignal(signum)
            assert isinstance(getattr(handler, "__self__", None), StopSignals), handler
            assert handler.__self__.received == signum
            # No rclpy handler is installed, so no handler thread can shut the context down
            # later (what a sleep here used to give time for); the context is up.
            assert get_current_signal_handlers_options() == SignalHandlerOptions.NO
            assert self.context.ok()
            for index in range(10):
                self.create_subscription(Float32, f"in{index}", lambda message: None, 10)
                self.create_publisher(Float32, f"out{index}", 10)
            self.create_service(Trigger, "~/trigger", lambda request, response: response)
            print("built", flush=True)

        def close(self):
            print("closed", flush=True)

    raise SystemExit(run_node(SignalledWhileBuilt))
    """
)


@pytest.mark.parametrize("signal_name", ["SIGINT", "SIGTERM"])
@pytest.mark.parametrize("executor", ["events", "single"])
def test_a_signal_while_the_node_is_built_stops_it_after_it_is_built(
    signal_name: str, executor: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("AMOS_EXECUTOR", executor)
    completed = _run_script(NODE_THAT_SIGNALS_ITSELF, signal_name, unique_namespace())
    output = completed.stdout
    assert completed.returncode == 0, output
    assert "Traceback" not in output, output
    assert output.index("built") < output.index(f"{signal_name}: stopping"), output
    assert output.index(f"{signal_name}: stopping") < output.index("closed"), output


def test_stop_signals_record_the_signal_and_restore_the_handlers() -> None:
    before = {signum: signal.getsignal(signum) for signum in StopSignals.SIGNALS}
    with StopSignals() as stop:
        assert not stop.requested()
        signal.raise_signal(signal.SIGTERM)
        assert stop.requested() and stop.received == signal.SIGTERM
    assert {signum: signal.getsignal(signum) for signum in StopSignals.SIGNALS} == before


NODE_WHOSE_STOP_HANGS = textwrap.dedent(
    """
    import os, signal, sys, time
    import amos_common.lifecycle
    from rclpy.node import Node

    class HangsWhenClosed(Node):
        def __init__(self):
            super().__init__("hangs_when_closed", namespace=sys.argv[1])
            os.kill(os.getpid(), signal.SIGTERM)

        def close(self):
            time.sleep(600)  # stands for a teardown that never returns

    amos_common.lifecycle.STOP_TIMEOUT_S = 1.0
    raise SystemExit(amos_common.lifecycle.run_node(HangsWhenClosed))
    """
)


def test_a_stop_that_hangs_ends_with_every_stack_and_status_1() -> None:
    completed = _run_script(NODE_WHOSE_STOP_HANGS, unique_namespace())
    output = completed.stdout
    assert completed.returncode == 1, output
    assert "Timeout (0:00:01)!" in output, output
    assert "in close" in output and "in tear_down" in output, output


def _start_script(script: str, *args: str) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-c", script, *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )


def _signal_after(process: subprocess.Popen, line: str, signum: int) -> str:
    """Send ``signum`` once the script has printed ``line``; its whole output once it ended
    (the 60 s timeout is far above the few seconds a stop may take here)."""
    seen = []
    for printed in process.stdout:
        seen.append(printed)
        if printed.strip() == line:
            break
    process.send_signal(signum)
    rest, _ = process.communicate(timeout=60)
    return "".join(seen) + rest


# The spin does not return by itself within the test: nothing to do, and a timeout of 600 s
# (SPIN_PERIOD_S; without one, rclpy 7.1's EventsExecutor polls and holds its queue). The line
# "spinning" comes after the loop has looked for a stop, just before the spin that blocks; a
# stop then reaches the loop only if the executor is woken.
NODE_IN_A_SPIN_THAT_DOES_NOT_RETURN = textwrap.dedent(
    """
    import sys
    import amos_common.lifecycle as lifecycle
    from rclpy.node import Node

    class Idle(Node):
        def __init__(self):
            super().__init__("idle_in_spin", namespace=sys.argv[1])

        def close(self):
            print("closed", flush=True)

    class AnnouncedSpin:
        def __init__(self, executor):
            self.executor = executor
            self.context = executor.context

        def spin_once(self, timeout_sec=None):
            print("spinning", flush=True)
            self.executor.spin_once(timeout_sec=timeout_sec)

    spin_forever = lifecycle.spin_forever
    lifecycle.spin_forever = lambda executor, stop_requested: spin_forever(
        AnnouncedSpin(executor), stop_requested=stop_requested
    )
    lifecycle.SPIN_PERIOD_S = 600.0
    lifecycle.STOP_TIMEOUT_S = 3.0
    raise SystemExit(lifecycle.run_node(Idle))
    """
)


@pytest.mark.parametrize("executor", ["events", "single"])
def test_a_signal_wakes_a_spin_that_would_not_return(
    executor: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The stop watcher wakes the executor: the node stops cleanly, status 0, where the Python
    handler alone would leave it in the spin until the deadline (status 1)."""
    monkeypatch.setenv("AMOS_EXECUTOR", executor)
    process = _start_script(NODE_IN_A_SPIN_THAT_DOES_NOT_RETURN, unique_namespace())
    output = _signal_after(process, "spinning", signal.SIGTERM)
    assert process.returncode == 0, output
    assert output.index("SIGTERM: stopping") < output.index("closed"), output


NODE_STUCK_IN_A_CALLBACK = textwrap.dedent(
    """
    import sys, threading
    import amos_common.lifecycle as lifecycle
    from rclpy.node import Node

    class StuckInATimer(Node):
        def __init__(self):
            super().__init__("stuck_in_a_timer", namespace=sys.argv[1])
            self.create_timer(0.01, self.stuck_callback)

        def stuck_callback(self):
            print("stuck", flush=True)
            threading.Event().wait()  # stands for a callback that never returns

    lifecycle.STOP_TIMEOUT_S = 1.0
    raise SystemExit(lifecycle.run_node(StuckInATimer))
    """
)


def test_a_signal_to_a_node_stuck_in_a_callback_ends_it_with_every_stack_and_status_1() -> None:
    """The main thread never returns to the loop; the watcher's deadline still ends the process,
    and the stacks say where it was stuck."""
    process = _start_script(NODE_STUCK_IN_A_CALLBACK, unique_namespace())
    output = _signal_after(process, "stuck", signal.SIGINT)
    assert process.returncode == 1, output
    assert "Timeout (0:00:01)!" in output, output
    assert "in stuck_callback" in output, output
