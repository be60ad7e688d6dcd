"""The AMOS node graph: ros2 launch amos_bringup amos.launch.py [mode:=realtime|lockstep]
[namespace:=amos] [predator:=true|false] [use_sim_time:=true|false] [composed:=false|true]

Starts preprocess_node, ico_node, cpg_node and sim_bridge_node, each with its package's params
file (share/<pkg>/config/<pkg>.yaml); with composed:=true the three controller nodes run in one
process (amos_bringup's amos_controller) with the same files. The controller nodes take the
simulation's /clock when use_sim_time is true (the default), so every stamp of the graph is
simulated time; the bridge is that clock. Ctrl-C stops them all.
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.conditions import IfCondition, UnlessCondition
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution
from launch_ros.actions import Node
from launch_ros.substitutions import FindPackageShare

#: (package, executable) of the controller, in the order of the data flow.
CONTROLLER = (
    ("amos_preprocess", "preprocess_node"),
    ("amos_learning", "ico_node"),
    ("amos_cpg", "cpg_node"),
)
BRIDGE = ("amos_sim_bridge", "sim_bridge_node")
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
    sim_time = {"use_sim_time": LaunchConfiguration("use_sim_time")}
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
        )
    )
    return LaunchDescription([*arguments, *nodes])
