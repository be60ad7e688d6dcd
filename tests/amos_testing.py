"""The test rig, in one place: graphs of nodes spun in the test's process, probes, node
processes started as a user starts them, and the small helpers the node tests share.

No sleeping and hoping: everything waits for discovery, matching or an answer, with a bound.
"""

from __future__ import annotations

import itertools
import os
import shutil
import signal
import subprocess
import time
import uuid
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import rclpy
from amos_bench.common import descendants
from amos_common.lifecycle import make_executor, tear_down
from amos_common.names import Topics
from amos_common.qos import TICK_QOS
from amos_experiment.node_launch import start_node, stop_nodes
from rcl_interfaces.msg import SetParametersResult
from rcl_interfaces.srv import SetParameters
from rclpy.context import Context
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile
from std_msgs.msg import Float32

#: The repository root (scripts/, the README).
ROOT = Path(__file__).resolve().parents[1]
#: Upstream ROS 2 packages that amos_ws/src holds only because the PyPI wheels lack them
#: (built there on the wheels, skipped on a sourced Jazzy): in the workspace, not the project.
UPSTREAM_PACKAGES = frozenset({"tf2_msgs"})

_counter = itertools.count()

#: Set by CI (.ci/run): a test that cannot run here fails instead of skipping, so that CI never
#: passes with a part of the suite silently left out.
STRICT_SKIPS_ENV = "AMOS_STRICT_SKIPS"


def skip_or_fail(reason: str) -> None:
    """Skip the calling test with ``reason``, or fail it when $AMOS_STRICT_SKIPS is set."""
    import pytest

    if os.environ.get(STRICT_SKIPS_ENV, "") not in ("", "0"):
        pytest.fail(f"{reason} ({STRICT_SKIPS_ENV} is set: this test must run here)")
    pytest.skip(reason)


def unprivileged(function: Callable[[], Any]) -> Any:
    """``function()`` with file permissions in force: as root, in a forked child that first drops
    to the user nobody (root ignores read and write permissions); as any other user, here. The
    child's result or exception comes back through a pipe. Paths it touches must be reachable by
    nobody (see :func:`world_reachable_dir`)."""
    import pickle

    if os.geteuid() != 0:
        return function()
    read_end, write_end = os.pipe()
    pid = os.fork()
    if pid == 0:  # the child: never returns into pytest
        os.close(read_end)
        try:
            os.setgroups([])
            os.setgid(65534)
            os.setuid(65534)
            outcome = (True, function())
        except BaseException as error:  # reported to the parent, which re-raises it
            outcome = (False, error)
        with os.fdopen(write_end, "wb") as stream:
            pickle.dump(outcome, stream)
        os._exit(0)
    os.close(write_end)
    with os.fdopen(read_end, "rb") as stream:
        ok, value = pickle.load(stream)
    os.waitpid(pid, 0)
    if not ok:
        raise value
    return value


def world_reachable_dir() -> Path:
    """A new folder under the system temp folder that any user may enter and write to (a test's
    tmp_path sits in a folder only its owner may enter)."""
    import tempfile

    path = Path(tempfile.mkdtemp(prefix="amos-test-"))
    path.chmod(0o777)
    return path


def die_with_parent() -> None:
    """For ``subprocess.Popen(preexec_fn=...)``: the child gets SIGTERM when its parent dies,
    so that a test run that is killed leaves no node running (Linux; elsewhere a no-op)."""
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        pr_set_pdeathsig = 1
        libc.prctl(pr_set_pdeathsig, signal.SIGTERM)
    except (OSError, AttributeError):
        pass


def stack_dump(pid: int) -> str:
    """The Python and native stacks of process ``pid`` (py-spy), for the report of a test that
    found it stuck; a note instead where py-spy is missing or may not attach."""
    py_spy = shutil.which("py-spy")
    if py_spy is None:
        return "(no stack: py-spy is not installed)"
    try:
        dump = subprocess.run(
            [py_spy, "dump", "--native", "--pid", str(pid)],
            capture_output=True,
            text=True,
            timeout=30,
        )
    except subprocess.TimeoutExpired:
        return f"(no stack: py-spy did not finish on pid {pid})"
    return dump.stdout + dump.stderr


def copy_of_the_project(target: Path) -> None:
    """The project's files (tracked and new, not ignored ones) copied to ``target``."""
    files = subprocess.run(
        ["git", "ls-files", "--cached", "--others", "--exclude-standard", "-z"],
        cwd=ROOT,
        capture_output=True,
        check=True,
    ).stdout.split(b"\0")
    for name in filter(None, files):
        source = ROOT / name.decode()
        if source.is_file():
            destination = target / name.decode()
            destination.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(source, destination)


def environment(**changes: str | None) -> dict[str, str]:
    """This process's environment with ``changes``: a value sets a variable, None removes it."""
    env = dict(os.environ)
    for name, value in changes.items():
        if value is None:
            env.pop(name, None)
        else:
            env[name] = value
    return env


#: Seconds :func:`query` waits for an answer before it sends its request again.
QUERY_RESEND_S = 5.0


def unique_namespace(prefix: str = "amos_test") -> str:
    """A namespace no other test (or test run) uses: nodes in it see only each other's topics."""
    return f"/{prefix}_{os.getpid()}_{next(_counter)}_{uuid.uuid4().hex[:6]}"


class Graph:
    """Nodes of one test spun together by one executor in a private rclpy context."""

    def __init__(self, namespace: str | None = None, executor_kind: str | None = None) -> None:
        self.namespace = namespace or unique_namespace()
        self.context = Context()
        rclpy.init(context=self.context)
        # By default the executor the nodes use in production (AMOS_EXECUTOR), so that tests
        # exercise it; "single" for a probe whose callbacks take the MessageInfo.
        self.executor = make_executor(self.context, kind=executor_kind)
        self.nodes: list[Node] = []

    def add(self, node_class: Callable[..., Node], **parameters: Any) -> Any:
        """Create ``node_class`` in this graph's namespace with the given parameter overrides."""
        overrides = [Parameter(k, value=v) for k, v in parameters.items()]
        node = node_class(
            context=self.context, namespace=self.namespace, parameter_overrides=overrides
        )
        self.executor.add_node(node)
        self.nodes.append(node)
        return node

    def probe(self) -> Probe:
        probe = Probe(self)
        self.executor.add_node(probe)
        self.nodes.append(probe)
        return probe

    def spin_until(self, predicate: Callable[[], bool], timeout_s: float = 10.0) -> None:
        """Spin until ``predicate()`` holds; fail the test with AssertionError after the timeout."""
        deadline = time.monotonic() + timeout_s
        while not predicate():
            if time.monotonic() > deadline:
                raise AssertionError(f"condition not met within {timeout_s} s")
            self.executor.spin_once(timeout_sec=0.01)

    def close(self) -> None:
        tear_down(self.executor, self.nodes, self.context)


class Probe(Node):
    """A test's hands: publishes and records topics of the graph's namespace."""

    def __init__(self, graph: Graph) -> None:
        super().__init__(
            f"probe_{uuid.uuid4().hex[:6]}",
            namespace=graph.namespace,
            context=graph.context,
            start_parameter_services=False,
        )
        self.graph = graph
        self.received: dict[str, list[Any]] = {}
        self._probe_publishers: dict[str, Any] = {}

    def record(self, topic: str, message_type: type, qos: QoSProfile = TICK_QOS) -> list[Any]:
        messages: list[Any] = []
        self.received[topic] = messages
        self.create_subscription(message_type, topic, messages.append, qos)
        return messages

    def publisher(self, topic: str, message_type: type, qos: QoSProfile = TICK_QOS) -> Any:
        if topic not in self._probe_publishers:
            self._probe_publishers[topic] = self.create_publisher(message_type, topic, qos)
        return self._probe_publishers[topic]

    def wait_for_subscribers(self, topic: str, count: int = 1, timeout_s: float = 10.0) -> None:
        publisher = self._probe_publishers[topic]
        self.graph.spin_until(lambda: publisher.get_subscription_count() >= count, timeout_s)

    def wait_for_publishers(self, topic: str, count: int = 1, timeout_s: float = 10.0) -> None:
        """Wait until ``count`` publishers of ``topic`` exist and those spun in this graph have
        matched a subscription (so that their next message is not lost)."""
        full_name = self.resolve_topic_name(topic)

        def matched() -> bool:
            local = [
                publisher
                for node in self.graph.nodes
                for publisher in node.publishers
                if publisher.topic_name == full_name
            ]
            return self.count_publishers(topic) >= count and all(
                p.get_subscription_count() > 0 for p in local
            )

        self.graph.spin_until(matched, timeout_s)


@contextmanager
def graph(namespace: str | None = None) -> Iterator[Graph]:
    """A Graph for the duration of a ``with`` block."""
    instance = Graph(namespace)
    try:
        yield instance
    finally:
        instance.close()


def send_tick(graph, probe, values: dict[str, float], outputs: list, timeout_s: float = 10.0):
    """Publish one tick's inputs and spin until the node under test answered it."""
    before = len(outputs)
    for topic, value in values.items():
        probe.publisher(topic, Float32).publish(Float32(data=float(value)))
    graph.spin_until(lambda: len(outputs) > before, timeout_s)
    return outputs[-1]


def connect(graph, probe, inputs: list[str], outputs: dict[str, type]) -> dict[str, list]:
    recorded = {topic: probe.record(topic, kind) for topic, kind in outputs.items()}
    for topic in inputs:
        probe.publisher(topic, Float32)
        probe.wait_for_subscribers(topic)
    for topic in outputs:
        probe.wait_for_publishers(topic)
    return recorded


def query(graph: Graph, client: Any, request: Any, timeout_s: float = 60.0) -> Any:
    """The answer of ``client``'s service to ``request``, which may be sent more than once (a
    query: it must change nothing). The client can see the service ready before the server has
    matched the client's response reader, and a response sent then is lost (seen once in CI:
    no answer in 60 s); so the request is sent again every QUERY_RESEND_S until one answers."""
    deadline = time.monotonic() + timeout_s
    graph.spin_until(client.service_is_ready, timeout_s)
    while True:
        future = client.call_async(request)
        try:
            graph.spin_until(future.done, min(QUERY_RESEND_S, max(deadline - time.monotonic(), 0)))
            return future.result()
        except AssertionError:
            client.remove_pending_request(future)
            if time.monotonic() > deadline:
                raise AssertionError(f"no answer from {client.srv_name} in {timeout_s} s") from None


def set_parameter(
    graph: Graph, node_name: str, name: str, value: Any, probe: Probe | None = None
) -> SetParametersResult:
    """``ros2 param set`` from a probe (the graph's last node unless given): the node's answer,
    with ``successful`` and, when it refused, the ``reason``."""
    probe = graph.nodes[-1] if probe is None else probe
    client = probe.create_client(SetParameters, f"{graph.namespace}/{node_name}/set_parameters")
    graph.spin_until(client.service_is_ready)
    future = client.call_async(
        SetParameters.Request(parameters=[Parameter(name, value=value).to_parameter_msg()])
    )
    graph.spin_until(future.done)
    return future.result().results[0]


class Commander:
    """Answers each tick's sensors (IR7 comes last in a tick) with ``script(tick)``, as the
    controller would, stamped with the tick's /clock (as cpg_node stamps its commands); a
    script returning None leaves that tick unanswered."""

    def __init__(self, probe: Probe, script: Callable[[int], Any]) -> None:
        from amos_common.tick_clock import TickClock
        from sensor_msgs.msg import JointState

        self.tick = 0
        self.script = script
        self.publisher = probe.publisher(Topics.JOINT_COMMANDS, JointState)
        self.clock = TickClock(probe)
        probe.create_subscription(Float32, Topics.IR7, self._answer, 10)

    def _answer(self, _: Float32) -> None:
        command = self.script(self.tick)
        self.tick += 1
        if command is not None:
            if self.clock.stamp is not None:
                command.header.stamp = self.clock.stamp
            self.publisher.publish(command)


class VAnswerer:
    """Stands in for the learner: answers each tick's sensors (sensors/ir7) with a v, so that
    cpg_node and the bridge can run in lockstep without preprocessing and learning."""

    def __init__(self, probe: Probe, v: float = 0.0) -> None:
        self.v = v
        self.ticks = 0
        self._publisher = probe.publisher(Topics.V, Float32)
        probe.create_subscription(Float32, Topics.IR7, self._answer, TICK_QOS)

    def _answer(self, _: Float32) -> None:
        self._publisher.publish(Float32(data=float(self.v)))
        self.ticks += 1


#: Latched like the publisher of rho1, and deep enough to keep every value for counting.
EVERY_RHO1 = QoSProfile(depth=100, durability=DurabilityPolicy.TRANSIENT_LOCAL)


def ico_outputs(graph, probe) -> dict[str, list]:
    """Record v and rho1, connect cs and us, and wait for the rho1 latched at start."""
    recorded = {
        Topics.V: probe.record(Topics.V, Float32),
        Topics.RHO1: probe.record(Topics.RHO1, Float32, EVERY_RHO1),
    }
    for topic in (Topics.CS, Topics.US):
        probe.publisher(topic, Float32)
        probe.wait_for_subscribers(topic)
    probe.wait_for_publishers(Topics.V)
    graph.spin_until(lambda: len(recorded[Topics.RHO1]) >= 1)
    return recorded


def start_bridge(graph: Graph, **parameters: Any) -> Any:
    """sim_bridge_node in lockstep without predator or controller, for scripted commands."""
    from amos_sim_bridge.sim_bridge_node import SimBridgeNode

    defaults = {
        "mode": "lockstep",
        "scenario.enabled": False,
        "lockstep_wait_for_controller": False,
        "stop_when_finished": False,
    }
    return graph.add(SimBridgeNode, **{**defaults, **parameters})


def stamp_s(message: Any) -> float:
    """The stamp of ``message``'s header, in seconds."""
    return message.header.stamp.sec + message.header.stamp.nanosec * 1e-9


def stop_process(process: subprocess.Popen, timeout_s: float = 10.0) -> None:
    """SIGSTOP ``process`` and wait until the kernel has stopped it and every process under it
    ('T' in /proc/PID/stat): a bounded wait of microseconds, not a guess at a duration."""
    process.send_signal(signal.SIGSTOP)
    deadline = time.monotonic() + timeout_s
    while not all(_state(pid) in ("T", "t") for pid in descendants(process.pid)):
        assert time.monotonic() < deadline, f"process {process.pid} did not stop"


def _state(pid: int) -> str:
    with open(f"/proc/{pid}/stat") as handle:
        return handle.read().rsplit(")", 1)[1].split()[0]


class NodeProcess:
    """One executable started through scripts/ros2run.sh, as a user would start it, in a
    session of its own (``node_launch.start_node``) that ends when the test run does."""

    def __init__(self, package: str, executable: str, *ros_args: str, log_dir: Path) -> None:
        self.name = executable
        self.stdout_path = log_dir / f"{executable}.{os.getpid()}.{id(self)}.out"
        command = [str(ROOT / "scripts" / "ros2run.sh"), package, executable]
        if ros_args:
            command += ["--ros-args", *ros_args]
        self.process = start_node(command, self.stdout_path, preexec_fn=die_with_parent)

    def output(self) -> str:
        return self.stdout_path.read_text()

    def send_signal(self, signum: int) -> None:
        self.process.send_signal(signum)

    def stop(self, signum: int = signal.SIGINT, timeout_s: float = 15.0) -> int:
        """``signum`` to the script alone (that it passes the signal on is under test), then,
        after ``timeout_s``, its stacks into the output and SIGKILL to its session."""

        def report_stuck(process: subprocess.Popen) -> None:
            with open(self.stdout_path, "a") as out:
                out.write(f"\n[test] still running {timeout_s} s after {signum!r}:\n")
                out.write(stack_dump(process.pid))

        stop_nodes([self.process], timeout_s, signum, report_stuck, whole_group=False)
        return self.process.returncode
