"""The AMOS node graph: ros2 launch amos_bringup amos.launch.py [robot:=sim|hardware]
[mode:=realtime|lockstep] [namespace:=amos] [predator:=true|false] [use_sim_time:=true|false]
[composed:=false|true] [port:=/dev/ttyUSB0] [baud_rate:=1000000]

Starts preprocess_node, ico_node and cpg_node, each with its package's params file
(share/<pkg>/config/<pkg>.yaml), and the robot: with robot:=sim (the default) sim_bridge_node,
whose /clock the controller takes when use_sim_time is true (the default); with robot:=hardware
hardware_bridge_node on the servo bus at port:= and baud_rate:=, the controller on the wall
clock (use_sim_time is then false whatever it is set to) and no simulator in any process; the
robot stays limp until its ~/torque_on service is called. With composed:=true the three
controller nodes run in one process (amos_bringup's amos_controller) with the same files.
Ctrl-C stops them all; the hardware bridge turns torque off first.
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.conditions import IfCondition, UnlessCondition
from launch.substitutions import (
    EqualsSubstitution,
    LaunchConfiguration,
    PathJoinSubstitution,
    PythonExpression,
)
from launch_ros.actions import Node
from launch_ros.parameter_descriptions import ParameterValue
from launch_ros.substitutions import FindPackageShare

#: (package, executable) of the controller, in the order of the data flow.
CONTROLLER = (
    ("amos_preprocess", "preprocess_node"),
    ("amos_learning", "ico_node"),
    ("amos_cpg", "cpg_node"),
)
BRIDGE = ("amos_sim_bridge", "sim_bridge_node")
HARDWARE_BRIDGE = ("amos_hardware", "hardware_bridge_node")
#: The three controller nodes in one process (composed:=true).
COMPOSED = ("amos_bringup", "amos_controller")


def _params_file(package: str) -> PathJoinSubstitution:
    return PathJoinSubstitution([FindPackageShare(package), "config", f"{package}.yaml"])


def _node(
    package: str, executable: str, parameters: dict, files: tuple[str, ...] = (), **options
) -> Node:
    return Node(
        package=package,
        executable=executable,
        namespace=LaunchConfiguration("namespace"),
        parameters=[*(_params_file(p) for p in files or (package,)), parameters],
        output="screen",
        emulate_tty=True,
        **options,
    )


def generate_launch_description() -> LaunchDescription:
    arguments = [
        DeclareLaunchArgument(
            "robot",
            default_value="sim",
            choices=["sim", "hardware"],
            description="sim: the PyBullet AMOS; hardware: the servo bus (hardware_bridge_node)",
        ),
        DeclareLaunchArgument(
            "port", default_value="/dev/ttyUSB0", description="robot:=hardware: the servo bus"
        ),
        DeclareLaunchArgument(
            "baud_rate", default_value="1000000", description="robot:=hardware: the bus rate"
        ),
        DeclareLaunchArgument(
            "mode",
            default_value="realtime",
            choices=["realtime", "lockstep"],
            description="realtime: 14 Hz on the wall clock; lockstep: as fast as the graph answers",
        ),
        DeclareLaunchArgument(
            "namespace", default_value="amos", description="namespace of the whole graph"
        ),
        DeclareLaunchArgument(
            "predator",
            default_value="true",
            choices=["true", "false"],
            description="run the predator scenario",
        ),
        DeclareLaunchArgument(
            "use_sim_time",
            default_value="true",
            choices=["true", "false"],
            description="the controller nodes run on the simulation's /clock",
        ),
        DeclareLaunchArgument(
            "composed",
            default_value="false",
            choices=["true", "false"],
            description="the three controller nodes in one process (amos_controller)",
        ),
    ]
    hardware = EqualsSubstitution(LaunchConfiguration("robot"), "hardware")
    # On hardware there is no /clock: the controller runs on the wall clock.
    sim_time = {
        "use_sim_time": PythonExpression(
            [
                "'",
                LaunchConfiguration("use_sim_time"),
                "' == 'true' and '",
                LaunchConfiguration("robot"),
                "' != 'hardware'",
            ]
        )
    }
    composed = LaunchConfiguration("composed")
    nodes = [
        _node(package, executable, sim_time, condition=UnlessCondition(composed))
        for package, executable in CONTROLLER
    ]
    packages = tuple(package for package, _ in CONTROLLER)
    nodes.append(_node(*COMPOSED, sim_time, packages, condition=IfCondition(composed)))
    nodes.append(
        _node(
            *BRIDGE,
            {
                "mode": LaunchConfiguration("mode"),
                "scenario.enabled": LaunchConfiguration("predator"),
            },
            condition=UnlessCondition(hardware),
        )
    )
    nodes.append(
        _node(
            *HARDWARE_BRIDGE,
            {
                "port": LaunchConfiguration("port"),
                "baud_rate": ParameterValue(LaunchConfiguration("baud_rate"), value_type=int),
            },
            condition=IfCondition(hardware),
        )
    )
    return LaunchDescription([*arguments, *nodes])
