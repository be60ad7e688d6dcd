"""amos_controller: the three controller nodes in one process, the composed deployment.

    ros2 run amos_bringup amos_controller [--with-bridge] [--ros-args ...]

preprocess_node, ico_node and cpg_node (and with ``--with-bridge`` sim_bridge_node) are built
in this one process and spun by one executor: the same node names, topics, parameters and
services as the separate processes, at the cost of one Python interpreter and one rclpy instead
of three (docs/performance.md). ROS arguments apply to every node of the process: ``-p
mu:=0.5`` reaches ico_node, the only one that declares ``mu`` (no two of the nodes share a
parameter name), ``--params-file`` files with ``/**/<node_name>:`` keys reach their node, and
``-r __ns:=/x`` moves them all. ico_node keeps rho1 in $ROS_HOME/amos/<namespace>/rho1.json
unless ``-p weight_file:=`` says otherwise (empty: not stored). Ctrl-C or SIGTERM stops them
all; ico_node stores rho1 first.
"""

from __future__ import annotations

import functools
import sys
from collections.abc import Callable

from amos_common.lifecycle import run_nodes
from rclpy.node import Node

WITH_BRIDGE = "--with-bridge"


def controller_nodes(with_bridge: bool = False) -> list[Callable[..., Node]]:
    """The node factories of the composed process, in the order of the data flow. ico_node
    keeps its weight by default ($ROS_HOME/amos/<namespace>/rho1.json)."""
    from amos_cpg.cpg_node import CpgNode
    from amos_learning.ico_node import IcoNode
    from amos_preprocess.preprocess_node import PreprocessNode

    storing_ico_node = functools.partial(IcoNode, store_by_default=True)
    storing_ico_node.__name__ = IcoNode.__name__  # what a refusal at start-up names
    nodes: list[Callable[..., Node]] = [PreprocessNode, storing_ico_node, CpgNode]
    if with_bridge:
        from amos_sim_bridge.sim_bridge_node import SimBridgeNode

        nodes.append(SimBridgeNode)
    return nodes


def main(args: list[str] | None = None) -> int:
    argv = list(sys.argv if args is None else args)
    ros_start = argv.index("--ros-args") if "--ros-args" in argv else len(argv)
    with_bridge = WITH_BRIDGE in argv[:ros_start]
    if with_bridge:
        argv.remove(WITH_BRIDGE)
    return run_nodes(controller_nodes(with_bridge), argv)


if __name__ == "__main__":
    raise SystemExit(main())
