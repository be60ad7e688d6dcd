"""Helpers of the node tests: publish one tick, wait for the answer, set a parameter."""

from __future__ import annotations

from rcl_interfaces.srv import SetParameters
from rclpy.parameter import Parameter
from std_msgs.msg import Float32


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


def set_parameter(graph, node_name: str, name: str, value) -> bool:
    probe = graph.nodes[-1]
    client = probe.create_client(SetParameters, f"{graph.namespace}/{node_name}/set_parameters")
    graph.spin_until(client.service_is_ready)
    future = client.call_async(
        SetParameters.Request(parameters=[Parameter(name, value=value).to_parameter_msg()])
    )
    graph.spin_until(future.done)
    return future.result().results[0].successful
