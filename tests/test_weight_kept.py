"""The weight is kept by every bring-up (issue 20, item 5): ``ros2 launch amos_bringup
amos.launch.py``, ``scripts/run_nodes.sh`` and ``amos_controller`` store rho1 in
$ROS_HOME/amos/<namespace>/rho1.json unless told otherwise, so a relaunch goes on from what the
robot learned ("as the weight is stored", the paper); ``weight_file:=none`` (ros2 launch takes no
empty value) stores nothing."""

from __future__ import annotations

import signal

import pytest
from amos_common.names import Topics
from amos_common.qos import LATCHED_QOS
from amos_learning.weight_store import LoadResult, WeightStore, default_weight_file
from amos_testing import NodeProcess, unique_namespace
from ros2_cli import background, latched_rho1, ros2_env, wait_until, wait_until_gone
from std_msgs.msg import Float32

pytestmark = [pytest.mark.graph, pytest.mark.slow]


def _stored(path) -> float | None:
    return WeightStore(path).load().rho1 if path.exists() else None


def _launch(env, namespace: str, *arguments: str) -> list[str]:
    return [
        "ros2",
        "launch",
        "amos_bringup",
        "amos.launch.py",
        "mode:=lockstep",
        f"namespace:={namespace[1:]}",
        *arguments,
    ]


def test_a_relaunch_restores_what_the_launch_before_it_learned(tmp_path) -> None:
    env = {**ros2_env(), "ROS_HOME": str(tmp_path / "ros_home")}
    namespace = unique_namespace("amos_kept")
    stored = default_weight_file(namespace, env)
    with background(_launch(env, namespace), env, tmp_path / "learn.log") as launch:
        wait_until(lambda: (_stored(stored) or 0.0) >= 0.35, f"a learned rho1 in {stored}")
        launch.signal(signal.SIGINT)  # Ctrl-C
        assert launch.wait(60) == 0, launch.output()[-3000:]
    assert wait_until_gone(f"__ns:={namespace}") == []
    learned = _stored(stored)
    # Nothing to learn the second time (no predator): rho1 is what the first launch stored.
    with background(
        _launch(env, namespace, "predator:=false"), env, tmp_path / "again.log"
    ) as launch:
        assert latched_rho1(env, namespace) == pytest.approx(learned, abs=1e-6)
        launch.signal(signal.SIGINT)
        assert launch.wait(60) == 0, launch.output()[-3000:]
    assert _stored(stored) == learned


def test_weight_file_none_stores_nothing(tmp_path) -> None:
    env = {**ros2_env(), "ROS_HOME": str(tmp_path / "ros_home")}
    namespace = unique_namespace("amos_kept")
    WeightStore(default_weight_file(namespace, env)).save(0.7)  # would be restored if read
    command = _launch(env, namespace, "predator:=false", "weight_file:=none")
    with background(command, env, tmp_path / "launch.log") as launch:
        assert latched_rho1(env, namespace) == 0.0
        launch.signal(signal.SIGINT)
        assert launch.wait(60) == 0, launch.output()[-3000:]


def test_the_composed_controller_restores_its_weight_by_default(
    graph, tmp_path, monkeypatch
) -> None:
    monkeypatch.setenv("ROS_HOME", str(tmp_path / "ros_home"))
    stored = default_weight_file(graph.namespace)
    WeightStore(stored).save(0.7)
    controller = NodeProcess(
        "amos_bringup", "amos_controller", "-r", f"__ns:={graph.namespace}", log_dir=tmp_path
    )
    probe = graph.probe()
    rho1 = probe.record(Topics.RHO1, Float32, LATCHED_QOS)
    try:
        graph.spin_until(lambda: bool(rho1), timeout_s=60)
        assert rho1[-1].data == pytest.approx(0.7)
    finally:
        assert controller.stop() == 0, controller.output()
    assert WeightStore(stored).load() == LoadResult(0.7, None, None)
