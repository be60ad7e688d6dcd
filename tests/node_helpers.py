"""Helpers of the node tests: publish one tick, wait for the answer, set a parameter."""

from __future__ import annotations

from amos_common.names import Topics
from rcl_interfaces.srv import SetParameters
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile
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


def start_bridge(graph, **parameters):
    """sim_bridge_node in lockstep without predator or controller, for scripted commands."""
    from amos_sim_bridge.sim_bridge_node import SimBridgeNode

    defaults = {
        "mode": "lockstep",
        "scenario.enabled": False,
        "lockstep_wait_for_controller": False,
        "stop_when_finished": False,
    }
    return graph.add(SimBridgeNode, **{**defaults, **parameters})
