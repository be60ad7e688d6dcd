"""One child logger per input of a node.

A node logs what is wrong with an input (a refused reading, a stray command) through the child
logger named after that input (``<node>.<input>``), so that one faulty input's throttled warning
never hides another's, and a log shows which input it was about.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

from rclpy.node import Node


def input_loggers(node: Node, inputs: Iterable[str]) -> dict[str, Any]:
    """``node``'s child logger for each of ``inputs``, by input name."""
    return {name: node.get_logger().get_child(name) for name in inputs}
