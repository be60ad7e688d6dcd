"""The graph with the real ROS 2 Jazzy command-line tools: ros2 launch, ros2 run, topic echo,
topic hz, param set, service call, and every script that starts nodes stopping them all.

The CLI comes from a sourced ROS 2 Jazzy or from $AMOS_ROS2_TOOLS (tests/ros2_cli.py); without
either these tests skip, and fail in CI (AMOS_STRICT_SKIPS). The real ``ros2 run`` passes no
signal on to its node, so each script stops its nodes through their process groups.
"""

from __future__ import annotations

import re
import signal
import subprocess
import time
from pathlib import Path

import pytest
from amos_learning.weight_store import LoadResult, WeightStore
from amos_testing import ROOT, unique_namespace
from ros2_cli import (
    LATCHED_ECHO_QOS,
    Background,
    background,
    latched_rho1,
    processes_with,
    ros2,
    ros2_env,
    wait_until_gone,
)

pytestmark = [pytest.mark.graph, pytest.mark.slow]

NODES = ("preprocess_node", "ico_node", "cpg_node", "sim_bridge_node")
#: What the launch file and run_nodes.sh start besides: the robot's state for a viewer.
STATE_PUBLISHER = "state_publisher"
EXECUTABLES = {
    "amos_description": STATE_PUBLISHER,
    "amos_preprocess": "preprocess_node",
    "amos_learning": "ico_node",
    "amos_cpg": "cpg_node",
    "amos_sim_bridge": "sim_bridge_node",
    "amos_bringup": "amos_controller",
}
TF_MESSAGE = "tf2_msgs/msg/TFMessage"
#: Nodes an executable makes when it is not one (the composed controller).
NODES_PER_PROCESS = {"amos_controller": 3}


@pytest.fixture(scope="module")
def env() -> dict[str, str]:
    environment = ros2_env()
    assert (
        "ros2-tools"
        in subprocess.run(
            ["bash", "-c", "command -v ros2"], env=environment, capture_output=True, text=True
        ).stdout
        or environment.get("ROS_DISTRO") == "jazzy"
    )
    return environment


def _marker(namespace: str) -> str:
    """What the command line of every node of ``namespace`` contains."""
    return f"__ns:={namespace}"


def _wait_for_nodes(
    run: Background, namespace: str, count: int = 4, graph=None, nodes: int | None = None
) -> None:
    """Until ``count`` node processes of ``namespace`` run and, with ``graph``, their ``nodes``
    nodes (default ``count``: one each) have joined the ROS graph (so that they handle a stop
    signal: run_node has started)."""
    deadline = time.monotonic() + 60.0
    while len(_node_processes(namespace)) < count:
        assert run.process.poll() is None, run.output()[-3000:]
        assert time.monotonic() < deadline, f"{count} nodes not started:\n{run.output()[-3000:]}"
        time.sleep(0.1)
    if graph is not None:
        probe = graph.probe()

        def joined() -> bool:
            names = probe.get_node_names_and_namespaces()
            joined_nodes = sum(1 for _, node_namespace in names if node_namespace == namespace)
            return joined_nodes >= (count if nodes is None else nodes)

        graph.spin_until(joined, timeout_s=60)


def _node_processes(namespace: str) -> list[int]:
    """Node executables (not the ros2 or script processes that started them) of ``namespace``."""
    pids = []
    for pid in processes_with(_marker(namespace)):
        try:
            command = Path(f"/proc/{pid}/cmdline").read_bytes().decode()
        except OSError:
            continue
        if any(f"/lib/{package}/{exe}" in command for package, exe in EXECUTABLES.items()):
            pids.append(pid)
    return pids


def list_until_all(env, full_names: list[str]):
    """``ros2 node list`` until every one of ``full_names`` is in it (or the retries run out).
    Each try discovers for 3 s (--spin-time; the CLI's default is 0.5 s, too short for five
    processes to be found on a loaded 2-core machine: seen, the same one node 20 times)."""
    return ros2(
        env,
        "node",
        "list",
        "--no-daemon",
        "--spin-time",
        "3",
        retries=20,
        done=lambda result: all(name in result.stdout for name in full_names),
    )


def test_launch_starts_the_graph_the_cli_reaches_it_and_ctrl_c_stops_it(env, tmp_path) -> None:
    namespace = unique_namespace("amos_cli")
    # Without the predator rho1 stays 0 (nothing to learn from), whatever the timing.
    command = [
        "ros2",
        "launch",
        "amos_bringup",
        "amos.launch.py",
        f"namespace:={namespace[1:]}",
        "predator:=false",
    ]
    with background(command, env, tmp_path / "launch.log") as launch:
        _wait_for_nodes(launch, namespace, count=len(NODES) + 1)

        full_names = [f"{namespace}/{node}" for node in (*NODES, STATE_PUBLISHER)]
        listed = list_until_all(env, full_names)
        for node in NODES:
            assert f"{namespace}/{node}" in listed.stdout, listed.stdout

        # rho1 is latched: a late `echo --once` gets the current value at once (the CLI may
        # first report "A message was lost": rho1 is republished every tick).
        assert latched_rho1(env, namespace) == 0.0

        # What a viewer needs, live: the description (latched), the fixed frames (latched) and
        # every link on /tf, each frame with the namespace as its prefix.
        prefix = f"{namespace[1:]}/"
        latched = ("topic", "echo", "--once", *LATCHED_ECHO_QOS)
        description = ros2(
            env,
            *latched, "--full-length", f"{namespace}/robot_description", "std_msgs/msg/String",
            retries=5,
        )  # fmt: skip
        # The URDF's root joint: in the text whichever way the CLI quotes it.
        assert "base_link_to_body_front" in description.stdout, description.stderr
        static = ros2(env, *latched, "/tf_static", TF_MESSAGE, retries=5)
        assert f"child_frame_id: {prefix}body_front" in static.stdout, static.stdout
        assert f"frame_id: {prefix}base_link" in static.stdout, static.stdout

        def has_links(result: subprocess.CompletedProcess) -> bool:
            return f"child_frame_id: {prefix}coxa_R1" in result.stdout

        tf = ros2(env, "topic", "echo", "--once", "/tf", TF_MESSAGE, retries=20, done=has_links)
        assert has_links(tf), tf.stdout[-2000:] + tf.stderr
        odom = ros2(
            env, "topic", "echo", "--once", "/tf", TF_MESSAGE, retries=20,
            done=lambda r: f"child_frame_id: {prefix}base_link" in r.stdout,
        )  # fmt: skip
        assert f"frame_id: {prefix}odom" in odom.stdout, odom.stdout[-2000:]

        # v comes once per tick: 14 Hz on the wall clock in realtime mode (rate_hz). The bounds
        # tell the tick rate from half or double it, not a timing figure.
        hz_command = ["ros2", "topic", "hz", "--window", "28", f"{namespace}/learning/v"]
        with background(hz_command, env, tmp_path / "hz.log") as hz:
            # The second report: its window holds only messages of the running graph.
            text = hz.wait_for_output("average rate", timeout_s=60, count=2)
        rate = float(re.findall(r"average rate: ([0-9.]+)", text)[-1])
        assert 10.0 < rate < 20.0, text

        def found(result: subprocess.CompletedProcess) -> bool:
            return "Node not found" not in result.stderr

        ico = f"{namespace}/ico_node"
        refused = ros2(
            env, "param", "set", "--no-daemon", ico, "mu", "-1.0", retries=20, done=found
        )
        assert "Setting parameter failed" in refused.stdout + refused.stderr
        assert "mu" in refused.stdout + refused.stderr  # with the reason
        read_only = ros2(
            env, "param", "set", "--no-daemon", ico, "weight_file", "/x", retries=20, done=found
        )
        assert "read-only" in read_only.stdout + read_only.stderr

        reset = ros2(
            env,
            "service",
            "call",
            f"{namespace}/ico_node/reset",
            "std_srvs/srv/Trigger",
            retries=5,
        )
        assert "success=True" in reset.stdout, reset.stdout + reset.stderr

        launch.signal(signal.SIGINT)  # Ctrl-C
        assert launch.wait(60) == 0, launch.output()[-3000:]
    assert wait_until_gone(_marker(namespace)) == []
    assert launch.output().count("process has finished cleanly") == 5, launch.output()[-3000:]


@pytest.mark.parametrize("stop_signal", [signal.SIGINT, signal.SIGTERM], ids=["int", "term"])
def test_ros2run_sh_with_the_real_ros2_run_stops_its_node(
    env, graph, tmp_path, stop_signal
) -> None:
    namespace = unique_namespace("amos_cli")
    runs = []
    for package, executable in EXECUTABLES.items():
        command = [
            str(ROOT / "scripts" / "ros2run.sh"),
            package,
            executable,
            "--ros-args",
            "-r",
            _marker(namespace),
        ]
        runs.append(Background(command, env, tmp_path / f"{executable}.log"))
    try:
        # The composed controller is three nodes in one process: every process has joined
        # only once all of their nodes have.
        nodes = sum(NODES_PER_PROCESS.get(executable, 1) for executable in EXECUTABLES.values())
        _wait_for_nodes(runs[0], namespace, count=len(runs), graph=graph, nodes=nodes)
        for run in runs:
            run.signal(stop_signal)  # to the script alone, not to its process group
        for run in runs:
            assert run.wait(30) == 0, run.output()[-2000:]
            assert "SIGINT: stopping" in run.output()  # either signal goes on as Ctrl-C
    finally:
        for run in runs:
            if run.process.poll() is None:
                run.kill()
    assert wait_until_gone(_marker(namespace)) == []


@pytest.mark.parametrize("stop_signal", [signal.SIGINT, signal.SIGTERM], ids=["int", "term"])
def test_run_nodes_sh_with_the_real_ros2_run_stops_all_four(
    env, graph, tmp_path, stop_signal
) -> None:
    namespace = unique_namespace("amos_cli")
    command = [str(ROOT / "scripts" / "run_nodes.sh"), "--", "-r", _marker(namespace)]
    with background(command, env, tmp_path / "run_nodes.log") as run:
        _wait_for_nodes(run, namespace, count=len(NODES) + 1, graph=graph)
        run.wait_for_output("running;")
        run.signal(stop_signal)  # to the script alone
        assert run.wait(60) == 0, run.output()[-3000:]
    assert wait_until_gone(_marker(namespace)) == [], run.output()[-3000:]
    assert run.output().count(f"{signal.Signals(signal.SIGINT).name}: stopping") == 5


@pytest.mark.parametrize("stop_signal", [signal.SIGINT, signal.SIGTERM], ids=["int", "term"])
def test_experiment_sh_with_the_real_ros2_run_stops_its_nodes(
    env, graph, tmp_path, stop_signal
) -> None:
    namespace = unique_namespace("amos_cli")
    command = [
        str(ROOT / "scripts" / "experiment.sh"),
        "--namespace",
        namespace,
        "--out",
        str(tmp_path / "run"),
    ]
    with background(command, env, tmp_path / "experiment.log") as run:
        _wait_for_nodes(run, namespace, graph=graph)
        run.wait_for_output("attack")
        run.signal(stop_signal)  # to the script alone
        status = run.wait(60)
    assert wait_until_gone(_marker(namespace)) == [], run.output()[-3000:]
    assert "Traceback" not in run.output(), run.output()[-3000:]
    # run_experiment.main's status for a run that a stop signal ended, after its own report.
    assert status == 130, run.output()[-3000:]
    assert f"{stop_signal.name}: stopped; every node stopped" in run.output(), run.output()[-3000:]


def test_the_composed_controller_is_three_nodes_with_their_names_and_parameters(
    env, graph, tmp_path
) -> None:
    """``ros2 run amos_bringup amos_controller``: preprocess_node, ico_node and cpg_node in one
    process, with the names, parameters and services of the separate processes; a -p reaches
    the node that declares it, the package params files reach theirs; Ctrl-C stops all three,
    storing rho1 (the reset's rho1_initial)."""
    namespace = unique_namespace("amos_cli")
    installed = ROOT / "amos_ws" / "install" / "amos_learning" / "share" / "amos_learning"
    ours = tmp_path / "params.yaml"
    ours.write_text(
        "/**/cpg_node:\n  ros__parameters:\n    pattern: sideways_left\n"
        "/**/preprocess_node:\n  ros__parameters:\n    weights.output_threshold: 0.6\n"
    )
    weight_file = tmp_path / "rho1.json"
    command = ["ros2", "run", "amos_bringup", "amos_controller", "--ros-args", "-r"]
    command += [_marker(namespace), "--params-file", str(installed / "config/amos_learning.yaml")]
    command += ["--params-file", str(ours), "-p", "mu:=0.5", "-p", f"weight_file:={weight_file}"]
    command += ["-p", "rho1_initial:=0.25"]  # not the default 0, so that the stored value shows
    with background(command, env, tmp_path / "controller.log") as run:
        _wait_for_nodes(run, namespace, count=1)
        controller = f"{namespace}/ico_node"
        listed = ros2(
            env,
            "node",
            "list",
            "--no-daemon",
            retries=20,
            done=lambda result: controller in result.stdout and "cpg_node" in result.stdout,
        )
        names = {line for line in listed.stdout.splitlines() if line.startswith(namespace)}
        assert names == {f"{namespace}/{n}" for n in ("preprocess_node", "ico_node", "cpg_node")}
        assert len(_node_processes(namespace)) == 1  # one process

        def value(node: str, name: str) -> str:
            result = ros2(
                env, "param", "get", "--no-daemon", f"{namespace}/{node}", name, retries=20
            )
            return result.stdout.strip()

        assert value("ico_node", "mu") == "Double value is: 0.5"
        assert value("ico_node", "rho1_max") == "Double value is: 2.0"  # the installed file
        assert value("cpg_node", "pattern") == "String value is: sideways_left"
        assert value("preprocess_node", "weights.output_threshold") == "Double value is: 0.6"
        reset = ros2(
            env, "service", "call", f"{controller}/reset", "std_srvs/srv/Trigger", retries=5
        )
        assert "success=True" in reset.stdout, reset.stdout + reset.stderr
        run.signal(signal.SIGINT, group=True)  # Ctrl-C
        assert run.wait(60) == 0, run.output()[-3000:]
    assert wait_until_gone(_marker(namespace)) == []
    assert run.output().count("SIGINT: stopping") == 3, run.output()[-3000:]
    # The reset set rho1 = rho1_initial (0.25, given above), and nothing was learned since.
    assert WeightStore(weight_file).load() == LoadResult(0.25, None, None)


def test_launch_composed_runs_the_controller_in_one_process_beside_the_bridge(
    env, tmp_path
) -> None:
    namespace = unique_namespace("amos_cli")
    command = ["ros2", "launch", "amos_bringup", "amos.launch.py", "composed:=true"]
    command += [f"namespace:={namespace[1:]}", "predator:=false"]
    with background(command, env, tmp_path / "launch.log") as launch:
        # amos_controller, state_publisher and sim_bridge_node
        _wait_for_nodes(launch, namespace, count=3)
        full_names = [f"{namespace}/{node}" for node in NODES]
        listed = list_until_all(env, full_names)
        assert all(name in listed.stdout for name in full_names), listed.stdout
        assert len(_node_processes(namespace)) == 3
        # The composed controller answers: v goes out once per tick.
        echo = ros2(env, "topic", "echo", "--once", f"{namespace}/learning/v", retries=5)
        assert echo.returncode == 0 and "data: 0.0" in echo.stdout, echo.stdout + echo.stderr
        launch.signal(signal.SIGINT)  # Ctrl-C
        assert launch.wait(60) == 0, launch.output()[-3000:]
    assert wait_until_gone(_marker(namespace)) == []
    assert launch.output().count("process has finished cleanly") == 3, launch.output()[-3000:]
