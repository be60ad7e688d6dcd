"""The launch arguments a Jazzy user expects, each through the real ``ros2 launch`` (issue 20,
items 4 and 6): graphs side by side in two namespaces of one domain, ``params_file:=``,
``log_level:=``, ``respawn:=``, ``rviz:=``, and the defaults with the predator end to end.

The CLI comes from a sourced ROS 2 Jazzy or from $AMOS_ROS2_TOOLS (tests/ros2_cli.py). Each test
keeps ROS_HOME (the stored weight) in its own folder.
"""

from __future__ import annotations

import os
import signal
import uuid

import pytest
from amos_learning.weight_store import WeightStore, default_weight_file
from ros2_cli import (
    background,
    latched_rho1,
    processes_with,
    ros2,
    ros2_env,
    wait_until,
    wait_until_gone,
)

pytestmark = [pytest.mark.graph, pytest.mark.slow]

#: What the lockstep bridge logs when a command does not answer its tick (docs/interfaces.md).
STRAY_COMMAND = "dropped at t ="


def _namespace(prefix: str) -> str:
    """A namespace no other test uses, without the leading slash (as namespace:= takes it)."""
    return f"{prefix}_{os.getpid()}_{uuid.uuid4().hex[:6]}"


def _launch(namespace: str, *arguments: str) -> list[str]:
    command = ["ros2", "launch", "amos_bringup", "amos.launch.py", f"namespace:={namespace}"]
    return [*command, *arguments]


def _stored(env, namespace: str) -> float:
    path = default_weight_file(namespace, env)
    return (WeightStore(path).load().rho1 or 0.0) if path.exists() else 0.0


def _stop(launch, namespace: str) -> str:
    launch.signal(signal.SIGINT)  # Ctrl-C
    assert launch.wait(60) == 0, launch.output()[-3000:]
    assert wait_until_gone(f"__ns:=/{namespace}") == []
    return launch.output()


@pytest.fixture
def env(tmp_path) -> dict[str, str]:
    return {**ros2_env(), "ROS_HOME": str(tmp_path / "ros_home")}


def test_two_graphs_in_two_namespaces_of_one_domain_run_side_by_side(env, tmp_path) -> None:
    """Both in lockstep, so each bridge drops (and logs) any command not stamped with its own
    tick: a controller taking the other graph's clock would show at once."""
    learner = f"fleet_{uuid.uuid4().hex[:6]}/robot1"  # a nested namespace
    bystander = _namespace("side")
    first = _launch(learner, "mode:=lockstep", "composed:=true")
    second = _launch(bystander, "mode:=lockstep", "predator:=false")
    with (
        background(first, env, tmp_path / "first.log") as one,
        background(second, env, tmp_path / "second.log") as two,
    ):
        wait_until(lambda: _stored(env, learner) >= 0.35, "learning in the first graph")
        assert latched_rho1(env, bystander) == 0.0
        outputs = (_stop(one, learner), _stop(two, bystander))
    assert _stored(env, bystander) == 0.0
    for output in outputs:
        assert STRAY_COMMAND not in output, output[-3000:]
        assert "lockstep: no joint command within" not in output, output[-3000:]


def test_params_file_goes_on_top_of_the_packages_files_and_log_level_reaches_every_node(
    env, tmp_path
) -> None:
    namespace = _namespace("params")
    mine = tmp_path / "mine.yaml"
    mine.write_text("/**/ico_node:\n  ros__parameters:\n    mu: 0.5\n")
    command = _launch(
        namespace, "predator:=false", f"params_file:={mine}", "log_level:=debug", "mode:=lockstep"
    )
    with background(command, env, tmp_path / "launch.log") as launch:
        got = ros2(
            env,
            "param",
            "get",
            "--no-daemon",
            f"/{namespace}/ico_node",
            "mu",
            retries=20,
            done=lambda result: "Node not found" not in result.stderr,
        )
        assert "Double value is: 0.5" in got.stdout, got.stdout + got.stderr
        output = _stop(launch, namespace)
    # ros2 launch prefixes each process's lines with [<executable>-<n>]; at info level no
    # process prints a DEBUG line (rcl's own are the first).
    debug = [line for line in output.splitlines() if "[DEBUG]" in line]
    for node in ("preprocess_node", "ico_node", "cpg_node", "sim_bridge_node"):
        assert any(line.startswith(f"[{node}-") for line in debug), node


def test_respawn_starts_a_dead_node_again_and_ico_node_restores_its_weight(env, tmp_path) -> None:
    namespace = _namespace("respawn")
    WeightStore(default_weight_file(namespace, env)).save(0.7)
    command = _launch(namespace, "predator:=false", "respawn:=true")
    with background(command, env, tmp_path / "launch.log") as launch:

        def ico_pids() -> set[int]:
            # One reading of /proc per call: a process may end between two readings.
            return set(processes_with(f"__ns:=/{namespace}", "lib/amos_learning/ico_node"))

        wait_until(lambda: len(ico_pids()) == 1, "ico_node")
        (first,) = ico_pids()
        assert latched_rho1(env, namespace) == pytest.approx(0.7)
        os.kill(first, signal.SIGKILL)  # a crash: no chance to store anything
        wait_until(lambda: ico_pids() - {first}, "ico_node started again")
        assert latched_rho1(env, namespace) == pytest.approx(0.7)
        _stop(launch, namespace)


def test_rviz_without_rviz2_installed_says_so_and_starts_the_graph(env, tmp_path) -> None:
    if any(os.access(os.path.join(d, "rviz2"), os.X_OK) for d in env["PATH"].split(":")):
        pytest.skip("rviz2 is installed here: it would open a window")
    namespace = _namespace("rviz")
    command = _launch(namespace, "predator:=false", "rviz:=true")
    with background(command, env, tmp_path / "launch.log") as launch:
        launch.wait_for_output("rviz2 is not installed here", timeout_s=60)
        assert latched_rho1(env, namespace) == 0.0  # the graph runs
        _stop(launch, namespace)


def test_the_defaults_with_the_predator_learn_end_to_end(env, tmp_path) -> None:
    """``ros2 launch amos_bringup amos.launch.py`` as it comes: realtime, the predator on; the
    first attack is paired and teaches mu (about 20 s of wall time)."""
    namespace = _namespace("defaults")
    with background(_launch(namespace), env, tmp_path / "launch.log") as launch:
        wait_until(lambda: _stored(env, namespace) >= 0.35, "rho1 learned", timeout_s=180)
        assert latched_rho1(env, namespace) == pytest.approx(0.35, abs=1e-6)
        output = _stop(launch, namespace)
    assert output.count("process has finished cleanly") == 5, output[-3000:]
