"""The AMOS node graph: ros2 launch amos_bringup amos.launch.py [robot:=sim|hardware]
[mode:=realtime|lockstep] [namespace:=amos] [predator:=true|false] [use_sim_time:=true|false]
[composed:=false|true] [port:=/dev/ttyUSB0] [baud_rate:=1000000] [weight_file:=PATH]

Starts preprocess_node, ico_node and cpg_node, each with its package's params file
(share/<pkg>/config/<pkg>.yaml), and the robot: with robot:=sim (the default) sim_bridge_node,
whose /clock the controller takes when use_sim_time is true (the default); with robot:=hardware
hardware_bridge_node on the servo bus at port:= and baud_rate:=, the controller on the wall
clock (use_sim_time is then false whatever it is set to) and no simulator in any process; the
robot stays limp until its ~/torque_on service is called. With composed:=true the three
controller nodes run in one process (amos_bringup's amos_controller) with the same files.
ico_node keeps rho1 in weight_file (default $ROS_HOME/amos/<namespace>/rho1.json, ROS_HOME
defaulting to ~/.ros), so a relaunch goes on from what was learned; weight_file:=none stores
nothing.
Ctrl-C stops them all; the hardware bridge turns torque off first.
"""

from launch import LaunchContext, LaunchDescription, Substitution
from launch.actions import DeclareLaunchArgument
from launch.conditions import IfCondition, UnlessCondition
from launch.substitutions import (
    EnvironmentVariable,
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


#: What weight_file:= takes for "store nothing" (ros2 launch refuses an empty value).
NO_WEIGHT_FILE = "none"


class WeightFile(Substitution):
    """The weight_file launch argument as ico_node's parameter: ``none`` becomes empty."""

    def __init__(self) -> None:
        super().__init__()
        self._argument = LaunchConfiguration("weight_file")

    def perform(self, context: LaunchContext) -> str:
        value = self._argument.perform(context)
        return "" if value == NO_WEIGHT_FILE else value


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
            "weight_file",
            default_value=PathJoinSubstitution(
                [
                    EnvironmentVariable(
                        "ROS_HOME",
                        default_value=PathJoinSubstitution([EnvironmentVariable("HOME"), ".ros"]),
                    ),
                    "amos",
                    LaunchConfiguration("namespace"),
                    "rho1.json",
                ]
            ),
            description="where ico_node keeps rho1 across bring-ups "
            f"($ROS_HOME/amos/<namespace>/rho1.json); {NO_WEIGHT_FILE}: not stored",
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
    weight = {"weight_file": ParameterValue(WeightFile(), value_type=str)}
    nodes = [
        _node(
            package,
            executable,
            {**sim_time, **(weight if executable == "ico_node" else {})},
            condition=UnlessCondition(composed),
        )
        for package, executable in CONTROLLER
    ]
    packages = tuple(package for package, _ in CONTROLLER)
    nodes.append(
        _node(*COMPOSED, {**sim_time, **weight}, packages, condition=IfCondition(composed))
    )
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
