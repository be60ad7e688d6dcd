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
