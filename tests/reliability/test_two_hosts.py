"""Two hosts: the robot (sim bridge) and a workstation (the controller) in two network
namespaces joined by a veth pair, talking through ROS 2's own DDS discovery and transport."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import pytest
from amos_common import lifecycle
from amos_common.names import NodeNames
from amos_common.robot import JOINT_NAMES
from amos_experiment.experiment import ExperimentConfig, run
from amos_experiment.node_launch import node_command, start_node, stop_nodes
from amos_testing import ROOT, skip_or_fail, stack_dump

pytestmark = [pytest.mark.reliability, pytest.mark.graph, pytest.mark.slow]
ROS2RUN = str(ROOT / "scripts" / "ros2run.sh")


@dataclass
class Hosts:
    robot: str
    workstation: str
    robot_link: str

    def env(self) -> dict[str, str]:
        environment = dict(os.environ)
        # Discovery across the link, and UDP only: the namespaces share /dev/shm, and shared
        # memory would carry the data past a cut link.
        environment["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "SUBNET"
        environment["FASTDDS_BUILTIN_TRANSPORTS"] = "UDPv4"
        return environment

    def on(self, host: str, *command: str) -> list[str]:
        return ["ip", "netns", "exec", host, *command]


def _ip(*args: str) -> None:
    subprocess.run(["ip", *args], check=True, capture_output=True, text=True)


@pytest.fixture
def two_hosts() -> Iterator[Hosts]:
    if os.geteuid() != 0 or shutil.which("ip") is None:
        skip_or_fail("needs root and iproute2 (ip netns) to create the two test hosts")
    tag = f"{os.getpid() % 100000}"
    robot, workstation = f"amos_robot{tag}", f"amos_ws{tag}"
    links = {robot: f"amr{tag}", workstation: f"amw{tag}"}
    subnet = f"10.231.{os.getpid() % 250}"
    try:
        _ip("netns", "add", robot)
        _ip("netns", "add", workstation)
        _ip("link", "add", links[robot], "type", "veth", "peer", "name", links[workstation])
        for number, (host, link) in enumerate(links.items(), start=1):
            _ip("link", "set", link, "netns", host)
            _ip("-n", host, "addr", "add", f"{subnet}.{number}/24", "dev", link)
            _ip("-n", host, "link", "set", link, "up")
            _ip("-n", host, "link", "set", "lo", "up")
            _ip("-n", host, "route", "add", "224.0.0.0/4", "dev", link)
    except subprocess.CalledProcessError as error:
        for host in (robot, workstation):
            subprocess.run(["ip", "netns", "del", host], capture_output=True)
        skip_or_fail(f"cannot create network namespaces here: {error.stderr.strip()}")
    try:
        yield Hosts(robot, workstation, links[robot])
    finally:
        for host in (robot, workstation):
            subprocess.run(["ip", "netns", "del", host], capture_output=True)


def test_experiment_split_across_two_hosts_gives_the_same_result(two_hosts, tmp_path) -> None:
    namespace = f"/hosts_{tmp_path.name}"
    command = two_hosts.on(
        two_hosts.workstation,
        sys.executable,
        "-m",
        "amos_experiment.run_experiment",
        "--attacks=2",
        "--mu=1",
        f"--out={tmp_path / 'split'}",
        f"--namespace={namespace}",
        f"--launcher={ROS2RUN}",
        f"--launcher-for=sim_bridge_node=ip netns exec {two_hosts.robot} {ROS2RUN}",
    )
    finished = subprocess.run(
        command, env=two_hosts.env(), capture_output=True, text=True, timeout=600
    )
    assert finished.returncode == 0, finished.stdout[-3000:] + finished.stderr[-3000:]
    split = json.loads((tmp_path / "split" / "metrics.json").read_text())
    one_host = run(
        ExperimentConfig(attacks=2, mu=1.0, namespace=f"{namespace}_local"),
        tmp_path / "local",
        in_process=True,
        out=lambda _: None,
    ).metrics
    assert_same_attacks(split["attacks"], one_host["attacks"])
    assert split["attacks_to_learn"] == one_host["attacks_to_learn"] == 2


def assert_same_attacks(split: list[dict], one_host: list[dict]) -> None:
    """The same behaviour; times may differ by the one tick by which a recorder in another
    process can see a controller value late."""
    tick = 1.0 / 14.0
    assert len(split) == len(one_host)
    for a, b in zip(split, one_host):
        for key in ("index", "us_onsets", "rho1_after", "cs_escape"):
            assert a[key] == b[key], (key, a, b)
        assert a["min_distance_m"] == pytest.approx(b["min_distance_m"], abs=0.01)
        for key in ("start_s", "end_s", "escape_lead_s"):
            assert a[key] == pytest.approx(b[key], abs=tick + 1e-6), (key, a, b)


def _wait_for_log(path: Path, text: str, count: int, timeout_s: float = 60.0) -> None:
    deadline = time.monotonic() + timeout_s
    while path.read_text().count(text) < count:
        if time.monotonic() > deadline:
            raise AssertionError(f"{text!r} did not appear {count}x in {path}:\n{path.read_text()}")
        time.sleep(0.1)


#: Run on the robot's host: the servo positions (rad, by joint) of the newest of a second of
#: joint_states (14 ticks), as JSON.
_POSTURE_PROBE = """
import json, sys, rclpy
from sensor_msgs.msg import JointState
rclpy.init()
node = rclpy.create_node("posture_probe")
got = []
node.create_subscription(JointState, sys.argv[1], got.append, 10)
while len(got) < 14:
    rclpy.spin_once(node, timeout_sec=1.0)
print(json.dumps(dict(zip(got[-1].name, got[-1].position))))
"""


def _posture_on(two_hosts: Hosts, namespace: str) -> dict[str, float]:
    probe = two_hosts.on(two_hosts.robot, sys.executable, "-c", _POSTURE_PROBE)
    done = subprocess.run(
        [*probe, f"{namespace}/joint_states"],
        env=two_hosts.env(),
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 0, done.stderr[-3000:]
    return json.loads(done.stdout.strip().splitlines()[-1])


def test_cut_link_makes_the_robot_hold_a_safe_posture_until_it_returns(two_hosts, tmp_path):
    namespace = f"/cut_{tmp_path.name}"
    env = two_hosts.env()
    processes: dict[str, subprocess.Popen] = {}
    logs = {}
    nodes = [
        (two_hosts.workstation, NodeNames.PREPROCESS, {}),
        (two_hosts.workstation, NodeNames.ICO, {}),
        (two_hosts.workstation, NodeNames.CPG, {}),
        (two_hosts.robot, NodeNames.SIM_BRIDGE, {"scenario.enabled": False}),
    ]
    try:
        for host, executable, parameters in nodes:
            logs[executable] = tmp_path / f"{executable}.log"
            command = node_command(two_hosts.on(host, ROS2RUN), executable, namespace, parameters)
            processes[executable] = start_node(command, logs[executable], env=env)
        bridge_log = logs[NodeNames.SIM_BRIDGE]
        hold, walk = "holding the standing posture", "walking again"
        _wait_for_log(bridge_log, walk, 1)  # the controller across the link drives it
        _ip("-n", two_hosts.robot, "link", "set", two_hosts.robot_link, "down")
        _wait_for_log(bridge_log, hold, 2)  # link cut: commands stop, the robot stands
        # Measured on the robot's side while the link is down, a second after the hold began:
        # every servo at the standing posture (all 0). 0.05 rad: the servos (2 rad/s) are home
        # within 0.3 s of the hold, and gravity's sag under them is a few hundredths of a
        # radian (as in test_sim_bridge_node's return to standing); walking swings 0.3 rad.
        posture = _posture_on(two_hosts, namespace)
        servos = {name: posture[name] for name in JOINT_NAMES}
        assert max(abs(q) for q in servos.values()) < 0.05, servos
        _ip("-n", two_hosts.robot, "link", "set", two_hosts.robot_link, "up")
        _ip("-n", two_hosts.robot, "route", "replace", "224.0.0.0/4", "dev", two_hosts.robot_link)
        _wait_for_log(bridge_log, walk, 2, timeout_s=120)  # link back: it walks again
        for process in processes.values():
            assert process.poll() is None
    finally:
        _stop_and_check(processes, logs)


def _stop_and_check(processes: dict[str, subprocess.Popen], logs: dict[str, Path]) -> None:
    """Every node stops on SIGTERM, with status 0. A stop whose middleware teardown hung and was
    ended by the node's own bound (amos_common.lifecycle.STOP_TIMEOUT_S: stacks, then status 1)
    fails the test with those stacks: a robot whose nodes cannot stop after a cut link is a
    fault of the link's handling, not a detail to warn about."""
    names = {process.pid: name for name, process in processes.items()}
    stuck = []

    def report_stuck(process: subprocess.Popen) -> None:
        name = names[process.pid]
        stuck.append(f"{name} did not stop on SIGTERM:\n{stack_dump(process.pid)}")

    stop_nodes(
        processes.values(), lifecycle.STOP_TIMEOUT_S + 10, signal.SIGTERM, on_stuck=report_stuck
    )
    for name, process in processes.items():
        log = logs[name].read_text()
        if process.returncode == -signal.SIGKILL:
            stuck.append(f"{name} was killed; its log:\n{log}")
        elif process.returncode != 0 and "Timeout (" in log:
            stuck.append(f"{name}'s teardown hung and was ended by its bound:\n{log}")
        elif process.returncode != 0:
            stuck.append(f"{name} exited with {process.returncode}:\n{log}")
    assert not stuck, "\n\n".join(stuck)
