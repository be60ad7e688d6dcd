"""scripts/echo.sh's stand-in prints exactly what the real ``ros2 topic echo`` prints, for
every topic of the graph, and it is valid YAML.

One message of each topic is taken from the running graph (lockstep, predator on), then
republished latched in a namespace of its own, so that both echoes print the same message.
"""

from __future__ import annotations

import subprocess
import sys

import pytest
import yaml
from amos_common.names import Topics
from amos_common.qos import LATCHED_QOS
from amos_cpg.cpg_node import CpgNode
from amos_description.state_publisher_node import StatePublisherNode
from amos_learning.ico_node import IcoNode
from amos_preprocess.preprocess_node import PreprocessNode
from amos_recorder.recorder_node import RECORDED_TOPICS
from amos_testing import Graph, start_bridge
from ros2_cli import LATCHED_ECHO_QOS, ros2_env

pytestmark = [pytest.mark.graph, pytest.mark.slow]


def _one_message_of_each_topic() -> dict[str, object]:
    graph = Graph()
    try:
        # The state publisher too: the recorded topics include robot_description and TF.
        for node in (PreprocessNode, IcoNode, CpgNode, StatePublisherNode):
            graph.add(node)
        start_bridge(
            graph,
            **{"scenario.enabled": True, "lockstep_wait_for_controller": True},
        )
        probe = graph.probe()
        received = {
            topic: probe.record(topic, message_type, qos)
            for topic, (message_type, qos) in RECORDED_TOPICS.items()
        }
        # Two of each, but the description and the fixed frames are published once (latched).
        once = {Topics.ROBOT_DESCRIPTION, Topics.TF_STATIC}
        graph.spin_until(
            lambda: all(len(m) >= (1 if t in once else 2) for t, m in received.items()),
            timeout_s=120,
        )
        return {topic: messages[-1] for topic, messages in received.items()}
    finally:
        graph.close()


def test_echo_prints_what_ros2_topic_echo_prints_for_every_topic() -> None:
    env = ros2_env()
    messages = _one_message_of_each_topic()
    graph = Graph()
    try:
        probe = graph.probe()
        names = {}
        for topic, message in messages.items():
            relative = topic.lstrip("/")  # /clock and /diagnostics too: in the namespace
            probe.publisher(relative, type(message), LATCHED_QOS).publish(message)
            names[topic] = f"{graph.namespace}/{relative}"
        outputs = {}
        for topic, name in names.items():
            message_type = type(messages[topic])
            type_name = f"{message_type.__module__.split('.')[0]}/msg/{message_type.__name__}"
            # The type and the QoS given: a fresh CLI process may not have discovered the
            # publisher yet, and only a transient-local subscription gets its message.
            cli = ["ros2", "topic", "echo", "--once", "--no-daemon", *LATCHED_ECHO_QOS]
            cli += [name, type_name]
            ours = [sys.executable, "-m", "amos_tools.echo", name, "--once", "--timeout", "60"]
            running = {
                kind: subprocess.Popen(command, env=env, stdout=subprocess.PIPE, text=True)
                for kind, command in (("cli", cli), ("ours", ours))
            }
            for kind, process in running.items():
                outputs[(topic, kind)] = process.communicate(timeout=120)[0]
    finally:
        graph.close()
    for topic in messages:
        cli, ours = outputs[(topic, "cli")], outputs[(topic, "ours")]
        assert ours == cli, topic
        assert ours.endswith("---\n"), topic
        document = yaml.safe_load(ours.removesuffix("---\n"))  # valid YAML
        assert isinstance(document, dict) and document, topic
