"""The AMOS node graph: ros2 launch amos_bringup amos.launch.py [robot:=sim|hardware]
[mode:=realtime|lockstep] [namespace:=amos] [predator:=true|false] [use_sim_time:=true|false]
[composed:=false|true] [port:=/dev/ttyUSB0] [baud_rate:=1000000] [weight_file:=PATH|none]
[params_file:=FILE] [log_level:=info] [respawn:=false|true] [rviz:=false|true]
[state_publisher:=auto|robot_state_publisher|amos]

Starts preprocess_node, ico_node and cpg_node, each with its package's params file
(share/<pkg>/config/<pkg>.yaml), then params_file:= (a user's YAML, on top), and the robot: with
robot:=sim (the default) sim_bridge_node, whose clock the controller takes when use_sim_time is
true (the default); with robot:=hardware hardware_bridge_node on the servo bus at port:= and
baud_rate:=, the controller on the wall clock (use_sim_time is then false whatever it is set to)
and no simulator in any process; the robot stays limp until its ~/torque_on service is called.
With composed:=true the three controller nodes run in one process (amos_bringup's
amos_controller) with the same files.

The robot's state for a viewer: ``<namespace>/robot_description``, ``/tf_static`` and ``/tf``
of every link, from robot_state_publisher where ROS 2 is installed with it, else from
amos_description's state_publisher (the same topics, frames and QoS); state_publisher:= picks
one by name.

Every node of the graph takes its clock from ``<namespace>/clock`` (``/clock`` remapped), so
graphs launched in different namespaces on one ROS domain run side by side without taking each
other's time; outside the default namespace every TF frame carries the prefix ``<namespace>/``
(amos_common.names.frame_prefix), so their frames do not mix either.

ico_node keeps rho1 in weight_file (default $ROS_HOME/amos/<namespace>/rho1.json, ROS_HOME
defaulting to ~/.ros), so a relaunch goes on from what was learned; weight_file:=none stores
nothing. respawn:=true starts a node again when it dies (ico_node then restores its
weight); rviz:=true starts rviz2 with amos_bringup's config where rviz2 is installed. Ctrl-C
stops them all; the hardware bridge turns torque off first.
"""

import os
import shutil

from ament_index_python.packages import PackageNotFoundError, get_package_share_directory
from amos_common.names import frame_prefix
from amos_description.robot_model import URDF_PATH
from launch import LaunchContext, LaunchDescription
from launch.actions import DeclareLaunchArgument, LogInfo, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node
from launch_ros.substitutions import FindPackageShare

#: (package, executable) of the controller, in the order of the data flow.
CONTROLLER = (
    ("amos_preprocess", "preprocess_node"),
    ("amos_learning", "ico_node"),
    ("amos_cpg", "cpg_node"),
)
BRIDGE = ("amos_sim_bridge", "sim_bridge_node")
HARDWARE_BRIDGE = ("amos_hardware", "hardware_bridge_node")
#: Who publishes the robot's state: ROS 2's robot_state_publisher, or ours (the PyPI wheels).
ROBOT_STATE_PUBLISHER = ("robot_state_publisher", "robot_state_publisher")
STATE_PUBLISHER = ("amos_description", "state_publisher")
STATE_PUBLISHERS = {"robot_state_publisher": ROBOT_STATE_PUBLISHER, "amos": STATE_PUBLISHER}
#: The three controller nodes in one process (composed:=true).
COMPOSED = ("amos_bringup", "amos_controller")
#: What weight_file:= takes for "store nothing" (ros2 launch refuses an empty value).
NO_WEIGHT_FILE = "none"
#: Seconds before a node that died is started again (respawn:=true).
RESPAWN_DELAY_S = 1.0
LOG_LEVELS = ["debug", "info", "warn", "error", "fatal"]

_CHOICES = {"choices": ["true", "false"]}
ARGUMENTS = (
    ("robot", "sim", "sim: the PyBullet AMOS; hardware: the servo bus (hardware_bridge_node)",
     {"choices": ["sim", "hardware"]}),
    ("port", "/dev/ttyUSB0", "robot:=hardware: the servo bus", {}),
    ("baud_rate", "1000000", "robot:=hardware: the bus rate", {}),
    ("mode", "realtime", "realtime: 14 Hz on the wall clock; lockstep: as fast as the graph "
     "answers", {"choices": ["realtime", "lockstep"]}),
    ("namespace", "amos", "namespace of the whole graph (nested: fleet/robot1)", {}),
    ("predator", "true", "run the predator scenario", _CHOICES),
    ("use_sim_time", "true", "the controller nodes run on the simulation's clock", _CHOICES),
    ("composed", "false", "the three controller nodes in one process (amos_controller)",
     _CHOICES),
    ("weight_file", "", "where ico_node keeps rho1 across bring-ups (default "
     f"$ROS_HOME/amos/<namespace>/rho1.json); {NO_WEIGHT_FILE}: not stored", {}),
    ("params_file", "", "a YAML of parameters applied on top of the packages' params files",
     {}),
    ("log_level", "info", "log level of every node", {"choices": LOG_LEVELS}),
    ("respawn", "false", "start a node again when it dies", _CHOICES),
    ("rviz", "false", "start rviz2 with amos_bringup's config (where rviz2 is installed)",
     _CHOICES),
    ("state_publisher", "auto", "who publishes robot_description and TF: auto (ROS 2's "
     "robot_state_publisher where installed, else amos), robot_state_publisher or amos",
     {"choices": ["auto", *STATE_PUBLISHERS]}),
)  # fmt: skip


def default_weight_file(namespace: str) -> str:
    """$ROS_HOME/amos/<namespace>/rho1.json, as amos_learning.weight_store places it (the
    launch file runs in ros2 launch's process, so it computes the path the same way here)."""
    home = os.environ.get("ROS_HOME") or os.path.join(os.path.expanduser("~"), ".ros")
    return os.path.join(home, "amos", *[p for p in namespace.split("/") if p], "rho1.json")


def _graph(context: LaunchContext) -> list:
    value = {name: LaunchConfiguration(name).perform(context) for name, *_ in ARGUMENTS}
    namespace = value["namespace"]
    hardware = value["robot"] == "hardware"
    weight_file = value["weight_file"] or default_weight_file(namespace)
    controller = {
        # On hardware there is no simulation clock: the controller runs on the wall clock.
        "use_sim_time": value["use_sim_time"] == "true" and not hardware,
        "weight_file": "" if weight_file == NO_WEIGHT_FILE else weight_file,
    }

    def node(package: str, executable: str, parameters: dict, files: tuple | None = None) -> Node:
        package_files = [
            os.path.join(FindPackageShare(p).perform(context), "config", f"{p}.yaml")
            for p in (files if files is not None else (package,))
        ]
        user_file = [value["params_file"]] if value["params_file"] else []
        return Node(
            package=package,
            executable=executable,
            namespace=namespace,
            parameters=[*package_files, *user_file, parameters],
            remappings=[("/clock", "clock")],  # the graph's own clock: <namespace>/clock
            ros_arguments=["--log-level", value["log_level"]],
            respawn=value["respawn"] == "true",
            respawn_delay=RESPAWN_DELAY_S,
            output="screen",
            emulate_tty=True,
        )

    if value["composed"] == "true":
        packages = tuple(package for package, _ in CONTROLLER)
        nodes = [node(*COMPOSED, controller, packages)]
    else:
        clock_only = {"use_sim_time": controller["use_sim_time"]}
        nodes = [
            node(package, executable, controller if executable == "ico_node" else clock_only)
            for package, executable in CONTROLLER
        ]
    prefix = frame_prefix(namespace)
    package, executable = chosen_state_publisher(value["state_publisher"])
    state = {"use_sim_time": controller["use_sim_time"], "frame_prefix": prefix}
    if package == ROBOT_STATE_PUBLISHER[0]:
        # robot_state_publisher takes the description as a parameter; it has no params file.
        state["robot_description"] = URDF_PATH.read_text(encoding="utf-8")
        nodes.append(node(package, executable, state, files=()))
    else:
        nodes.append(node(package, executable, state))
    if hardware:
        robot = {"port": value["port"], "baud_rate": int(value["baud_rate"])}
        nodes.append(node(*HARDWARE_BRIDGE, robot))
    else:
        simulation = {
            "mode": value["mode"],
            "scenario.enabled": value["predator"] == "true",
            "frame_prefix": prefix,
        }
        nodes.append(node(*BRIDGE, simulation))
    if value["rviz"] == "true":
        nodes.append(_rviz(context, namespace, controller["use_sim_time"]))
    return nodes


def chosen_state_publisher(choice: str) -> tuple[str, str]:
    """(package, executable) of the state publisher state_publisher:=CHOICE starts."""
    if choice != "auto":
        return STATE_PUBLISHERS[choice]
    try:
        get_package_share_directory(ROBOT_STATE_PUBLISHER[0])
    except PackageNotFoundError:
        return STATE_PUBLISHER
    return ROBOT_STATE_PUBLISHER


def _rviz(context: LaunchContext, namespace: str, use_sim_time: bool):
    if shutil.which("rviz2") is None:
        return LogInfo(msg="rviz:=true, but rviz2 is not installed here: starting without it")
    config = os.path.join(FindPackageShare("amos_bringup").perform(context), "rviz", "amos.rviz")
    return Node(
        package="rviz2",
        executable="rviz2",
        namespace=namespace,
        arguments=["-d", config],
        parameters=[{"use_sim_time": use_sim_time}],
        remappings=[("/clock", "clock")],
        output="screen",
    )


def generate_launch_description() -> LaunchDescription:
    arguments = [
        DeclareLaunchArgument(name, default_value=default, description=text, **extra)
        for name, default, text, extra in ARGUMENTS
    ]
    return LaunchDescription([*arguments, OpaqueFunction(function=_graph)])
