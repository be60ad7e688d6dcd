"""A small stand-in for ``ros2 topic echo`` where the ros2 CLI is not installed.

Usage: python -m amos_tools.echo TOPIC [--once] [--csv] [--timeout S]
It finds the topic's type in the graph, matches the publishers' durability (so a latched topic
shows its current value), and prints each message as ``ros2 topic echo`` does: YAML (as
rosidl_runtime_py writes it) followed by ``---``.
"""

from __future__ import annotations

import argparse
import array
import importlib
import sys
import time
from collections import OrderedDict
from typing import Any

import numpy as np
import rclpy
import yaml
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy


def message_class(type_name: str) -> type:
    """The Python class of a type named like ``std_msgs/msg/Float32``."""
    package, kind, name = type_name.split("/")
    return getattr(importlib.import_module(f"{package}.{kind}"), name)


def _is_message(value: Any) -> bool:
    return hasattr(value, "get_fields_and_field_types")


def _scalar(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    return str(value)


#: What ``ros2 topic echo`` keeps of a long string or array by default (its --truncate-length).
TRUNCATE_LENGTH = 128


class _Dumper(yaml.Dumper):
    """PyYAML's dumper, with mappings kept in field order (as rosidl_runtime_py writes them)."""


_Dumper.add_representer(
    OrderedDict,
    lambda dumper, data: yaml.nodes.MappingNode(
        "tag:yaml.org,2002:map",
        [(dumper.represent_data(k), dumper.represent_data(v)) for k, v in data.items()],
    ),
)


def _plain(value: Any, truncate: int | None) -> Any:
    """A field value as plain Python data: strings and sequences cut after ``truncate`` items
    (marked with '...'), numpy numbers as Python numbers, messages as ordered mappings."""
    if isinstance(value, bytes):
        value = "".join(chr(c) for c in value)
    if isinstance(value, str):
        if truncate is not None and len(value) > truncate:
            return value[:truncate] + "..."
        return value
    if isinstance(value, (list, tuple, array.array, np.ndarray)):
        kind = tuple if isinstance(value, tuple) else list
        if truncate is not None and len(value) > truncate:
            return kind([_plain(v, truncate) for v in value[:truncate]] + ["..."])
        return kind([_plain(v, truncate) for v in value])
    if isinstance(value, np.number):
        return value.item()
    if isinstance(value, (bool, float, int)):
        return value
    return to_plain(value, truncate)


def to_plain(message: Any, truncate: int | None = TRUNCATE_LENGTH) -> OrderedDict:
    """A message as an ordered mapping of its fields (nested messages as mappings)."""
    return OrderedDict(
        (field, _plain(getattr(message, field), truncate))
        for field in message.get_fields_and_field_types()
    )


def to_yaml(message: Any, truncate: int | None = TRUNCATE_LENGTH) -> str:
    """The message as ``ros2 topic echo`` prints it: block-style YAML in field order (valid
    YAML: ``.inf``, ``.nan``, nested arrays of messages), ending with a newline."""
    return yaml.dump(
        to_plain(message, truncate),
        Dumper=_Dumper,
        allow_unicode=True,
        width=sys.maxsize,
        default_flow_style=False,
    )


def to_csv(message: Any) -> str:
    """Flatten a message to one comma-separated line, as ``ros2 topic echo --csv`` does."""
    cells: list[str] = []

    def flatten(value: Any) -> None:
        if _is_message(value):
            for field in value.get_fields_and_field_types():
                flatten(getattr(value, field))
        elif isinstance(value, (list, tuple)) or hasattr(value, "tolist"):
            for item in value.tolist() if hasattr(value, "tolist") else value:
                flatten(item)
        else:
            cells.append(value if isinstance(value, str) else _scalar(value))

    flatten(message)
    return ",".join(cells)


class EchoNode(Node):
    """Subscribes ``topic`` once a publisher offers it (with the publisher's QoS) and prints
    each message as ``ros2 topic echo`` does: YAML, or one CSV line with ``csv``."""

    def __init__(
        self, topic: str, once: bool, csv: bool, truncate: int | None = TRUNCATE_LENGTH
    ) -> None:
        super().__init__("amos_echo", start_parameter_services=False)
        self._topic = topic
        self._once = once
        self._csv = csv
        self._truncate = truncate
        self.done = False
        self.subscription = None

    def try_subscribe(self) -> bool:
        types = dict(self.get_topic_names_and_types()).get(self._topic)
        publishers = self.get_publishers_info_by_topic(self._topic)
        if not types or not publishers:
            return False
        qos = QoSProfile(depth=10)
        latched = all(
            p.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL for p in publishers
        )
        best_effort = any(
            p.qos_profile.reliability == ReliabilityPolicy.BEST_EFFORT for p in publishers
        )
        qos.durability = DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE
        qos.reliability = (
            ReliabilityPolicy.BEST_EFFORT if best_effort else ReliabilityPolicy.RELIABLE
        )
        self.subscription = self.create_subscription(
            message_class(types[0]), self._topic, self._print, qos
        )
        return True

    def _print(self, message: Any) -> None:
        if self.done:
            return
        text = to_csv(message) if self._csv else to_yaml(message, self._truncate) + "---"
        print(text, flush=True)
        if self._once:
            self.done = True


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description="Print the messages of a ROS 2 topic.")
    parser.add_argument("topic")
    parser.add_argument("--once", action="store_true", help="print one message and exit")
    parser.add_argument("--csv", action="store_true", help="one comma-separated line per message")
    parser.add_argument(
        "--full-length", action="store_true", help="do not cut long strings and arrays"
    )
    parser.add_argument(
        "--timeout", type=float, default=0.0, help="give up after S seconds (0 = wait forever)"
    )
    options = parser.parse_args(argv)
    rclpy.init()
    truncate = None if options.full_length else TRUNCATE_LENGTH
    node = EchoNode(options.topic, options.once, options.csv, truncate)
    started = time.monotonic()
    exit_code = 0
    announced = False
    try:
        while rclpy.ok() and not node.done:
            if node.subscription is None and not node.try_subscribe():
                if not announced:
                    print(f"waiting for topic {options.topic} ...", file=sys.stderr, flush=True)
                    announced = True
                rclpy.spin_once(node, timeout_sec=0.2)
            else:
                rclpy.spin_once(node, timeout_sec=0.1)
            if options.timeout and time.monotonic() - started > options.timeout:
                print(f"no message on {options.topic} within {options.timeout} s", file=sys.stderr)
                exit_code = 1
                break
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return exit_code


if __name__ == "__main__":
    sys.exit(main())
