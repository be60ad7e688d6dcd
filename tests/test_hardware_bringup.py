"""The hardware bring-up as a roboticist does it, against the bus emulator on a pty: the real
``ros2 launch amos_bringup amos.launch.py robot:=hardware port:=...``, ``ros2 service call`` to
arm, ``ros2 topic echo`` of the joint states, Ctrl-C; and SIGTERM to a bridge started as
``ros2 run`` starts it. Every exit must leave every servo with torque off.

The CLI comes from a sourced ROS 2 Jazzy or from $AMOS_ROS2_TOOLS (tests/ros2_cli.py).
"""

from __future__ import annotations

import signal

import pytest
from amos_hardware.bus_emulator import EmulatorLink, FirstOrderPhysics
from amos_hardware.control_table import TORQUE_ENABLE
from amos_hardware.emulator import BusEmulator
from amos_testing import NodeProcess, unique_namespace
from ros2_cli import background, processes_with, ros2, ros2_env, wait_until, wait_until_gone

pytestmark = [pytest.mark.graph, pytest.mark.slow]

IDS = range(1, 21)


@pytest.fixture
def emulated_bus(tmp_path):
    bus = BusEmulator(IDS)
    link = EmulatorLink(tmp_path / "bus", bus).start()
    physics = FirstOrderPhysics(bus).start()
    yield bus, link
    physics.stop()
    link.stop()


def _torque(bus: BusEmulator) -> list[int]:
    return [bus.servo(i).get(TORQUE_ENABLE) for i in IDS]


def test_launch_robot_hardware_is_armed_by_the_cli_and_ctrl_c_turns_torque_off(
    emulated_bus, tmp_path
) -> None:
    bus, link = emulated_bus
    env = ros2_env()
    namespace = unique_namespace("amos_hw")
    command = ["ros2", "launch", "amos_bringup", "amos.launch.py", "robot:=hardware"]
    command += [f"port:={link.link}", f"namespace:={namespace[1:]}", "composed:=true"]
    with background(command, env, tmp_path / "launch.log") as launch:
        wait_until(lambda: len(processes_with(f"__ns:={namespace}")) >= 2, "two node processes")
        # No simulator anywhere in the graph: the bridge and the composed controller only.
        for pid in processes_with(f"__ns:={namespace}"):
            maps = open(f"/proc/{pid}/maps").read()
            assert "pybullet" not in maps, f"process {pid} loaded pybullet"
        bridge = f"{namespace}/hardware_bridge_node"
        listed = ros2(
            env,
            "node",
            "list",
            "--no-daemon",
            retries=20,
            done=lambda result: bridge in result.stdout and "cpg_node" in result.stdout,
        )
        assert bridge in listed.stdout, listed.stdout
        assert _torque(bus) == [0] * 20  # limp until armed
        armed = ros2(
            env, "service", "call", f"{bridge}/torque_on", "std_srvs/srv/Trigger", retries=5
        )
        assert "success=True" in armed.stdout, armed.stdout + armed.stderr
        assert _torque(bus) == [1] * 20
        echo = ros2(
            env,
            "topic",
            "echo",
            "--once",
            f"{namespace}/joint_states",
            "sensor_msgs/msg/JointState",
            retries=5,
        )
        assert echo.returncode == 0 and "- TR1" in echo.stdout, echo.stdout + echo.stderr
        launch.signal(signal.SIGINT)  # Ctrl-C
        assert launch.wait(60) == 0, launch.output()[-3000:]
    assert wait_until_gone(f"__ns:={namespace}") == []
    assert _torque(bus) == [0] * 20
    assert "torque off on every servo" in launch.output()


@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGINT])
def test_a_stop_signal_turns_torque_off_on_every_servo_and_exits_0(
    emulated_bus, tmp_path, signum
) -> None:
    bus, link = emulated_bus
    namespace = unique_namespace("amos_hw")
    bridge = NodeProcess(
        "amos_hardware",
        "hardware_bridge_node",
        "-r",
        f"__ns:={namespace}",
        "-p",
        f"port:={link.link}",
        "-p",
        "torque_on_start:=true",
        log_dir=tmp_path,
    )
    wait_until(lambda: _torque(bus) == [1] * 20 or bridge.process.poll() is not None, "torque on")
    assert bridge.process.poll() is None, bridge.output()
    assert bridge.stop(signum) == 0, bridge.output()
    assert _torque(bus) == [0] * 20
    assert "torque off on every servo" in bridge.output()


def test_ctrl_c_through_the_real_ros2_run_turns_torque_off_and_the_node_exits_0(
    emulated_bus, tmp_path
) -> None:
    """The real ``ros2 run`` passes no signal on: a terminal's Ctrl-C reaches its whole process
    group, the node included, and that is how it stops."""
    bus, link = emulated_bus
    env = ros2_env()
    namespace = unique_namespace("amos_hw")
    command = ["ros2", "run", "amos_hardware", "hardware_bridge_node", "--ros-args"]
    command += ["-r", f"__ns:={namespace}", "-p", f"port:={link.link}"]
    command += ["-p", "torque_on_start:=true"]
    with background(command, env, tmp_path / "run.log") as run:
        wait_until(lambda: _torque(bus) == [1] * 20 or run.process.poll() is not None, "torque on")
        assert run.process.poll() is None, run.output()
        run.signal(signal.SIGINT, group=True)  # Ctrl-C in the terminal
        assert run.wait(30) == 0, run.output()[-3000:]
    assert wait_until_gone(f"__ns:={namespace}") == []
    assert _torque(bus) == [0] * 20
    assert "torque off on every servo" in run.output()
