"""Exposure: parameters that would make the robot unsafe are refused with a reason, parameters
fixed at start cannot change while running, and the scripts keep a run to this machine and to
a ROS domain of its own."""

from __future__ import annotations

import math
import subprocess

import pytest
from amos_cpg.cpg_node import CpgNode
from amos_learning.ico_node import IcoNode
from amos_preprocess.preprocess_node import PreprocessNode
from amos_sim_bridge.sim_bridge_node import SimBridgeNode
from amos_testing import ROOT, environment, set_parameter

pytestmark = [pytest.mark.reliability, pytest.mark.graph]
COMMON_SH = ROOT / "scripts" / "lib" / "common.sh"


# (node, parameter, unsafe value, what the reason says, a safe value that is accepted)
UNSAFE = [
    (CpgNode, "gait.tc_amplitude", 5.0, "limits of joint", 0.3),
    (CpgNode, "gait.tc_offset_middle", 0.9, "limits of joint TR2", 0.1),
    (CpgNode, "gait.ctr_offset", 1.2, "limits of joint CR1", 0.1),
    (CpgNode, "gait.fti_amplitude", -2.0, "limits of joint FR1", -0.2),
    (CpgNode, "gait.backbone_offset", 1.0, "limits of joint BJ", 0.2),
    (CpgNode, "gait.tc_amplitude", -0.1, "tc_amplitude must be >= 0", 0.0),
    (CpgNode, "gait.ctr_weight", 100.0, "reflex", 12.0),
    (CpgNode, "gait.fti_offset", math.inf, "finite", 0.1),
    (CpgNode, "i1", 2.0, "i1", 1.0),
    (CpgNode, "i4", -math.inf, "i4", -1.0),
    (PreprocessNode, "weights.output_threshold", 1.5, "output_threshold", 0.6),
    (PreprocessNode, "weights.h2_self", -1.0, "h2_self", 5.0),
    (PreprocessNode, "aw.raw_max", -1.0, "raw_max", 2.0),
    (PreprocessNode, "ir7.raw_min", math.nan, "ir7.raw_min", -0.5),
    (IcoNode, "rho1_initial", -1.0, "rho1_initial", 0.5),
    (IcoNode, "rho1_initial", 2.5, "must not exceed rho1_max", 1.5),
    (IcoNode, "mu", 3.0, "mu", 1.0),
    (IcoNode, "rho0", 5.0, "rho0", 2.0),
    (IcoNode, "rho0", -1.0, "rho0", 0.0),
    (IcoNode, "rho1_max", 4.5, "rho1_max", 3.0),
    (IcoNode, "input_timeout_s", 0.0, "input_timeout_s", 0.5),
]


@pytest.mark.parametrize(
    ("node_class", "name", "value", "reason", "safe"),
    UNSAFE,
    ids=[f"{case[0].__name__}-{case[1]}={case[2]}" for case in UNSAFE],
)
def test_unsafe_parameter_is_refused_with_a_reason_and_the_old_value_kept(
    graph, node_class, name: str, value, reason: str, safe
) -> None:
    node = graph.add(node_class)
    probe = graph.probe()
    before = node.get_parameter(name).value
    result = set_parameter(graph, node.get_name(), name, value, probe=probe)
    assert not result.successful
    assert reason in result.reason, result.reason
    now = node.get_parameter(name).value
    assert now == before or (math.isnan(now) and math.isnan(before))
    # The refusal is about the value, not the parameter: a safe value is taken.
    assert set_parameter(graph, node.get_name(), name, safe, probe=probe).successful
    assert node.get_parameter(name).value == safe


# (package, executable, the invalid start-up parameter, what the message names)
INVALID_AT_START = [
    ("amos_cpg", "cpg_node", "gait.tc_amplitude:=5.0", "tc_amplitude"),
    ("amos_sim_bridge", "sim_bridge_node", "rate_hz:=0.0", "rate_hz"),
    ("amos_learning", "ico_node", "mu:=-1.0", "mu"),
    ("amos_learning", "ico_node", "mu:=fast", "mu"),
    ("amos_preprocess", "preprocess_node", "weights.output_threshold:=2.0", "output_threshold"),
]


@pytest.mark.parametrize(
    ("package", "executable", "parameter", "named"),
    INVALID_AT_START,
    ids=[case[2] for case in INVALID_AT_START],
)
def test_invalid_start_up_parameter_stops_the_node_with_a_clear_message(
    graph, node_processes, package: str, executable: str, parameter: str, named: str
) -> None:
    process = node_processes(package, executable, "-r", f"__ns:={graph.namespace}", "-p", parameter)
    try:
        code = process.process.wait(timeout=30)
    except subprocess.TimeoutExpired:
        pytest.fail(f"{executable} kept running with {parameter}:\n{process.output()}")
    output = process.output()
    assert code != 0, output
    assert "Traceback" not in output, output
    fatal = [line for line in output.splitlines() if line.startswith("[FATAL]")]
    assert fatal and named in fatal[0], output


READ_ONLY = [
    ("mode", "realtime"),
    ("rate_hz", 0.0),
    ("rate_hz", -14.0),
    ("rate_hz", 28.0),
    ("physics_hz", 480.0),
    ("seed", 7),
    ("scenario.enabled", True),
]


def test_parameters_fixed_at_start_are_read_only_while_running(graph) -> None:
    node = graph.add(SimBridgeNode, mode="lockstep", **{"scenario.enabled": False})
    probe = graph.probe()
    for name, value in READ_ONLY:
        before = node.get_parameter(name).value
        result = set_parameter(graph, node.get_name(), name, value, probe=probe)
        assert not result.successful, f"{name} := {value} was accepted"
        assert "read-only" in result.reason, result.reason
        assert node.get_parameter(name).value == before
    # The tick is still the one it started with.
    assert node.sim.config.rate_hz == 14.0
    # A parameter meant to be tuned while running still is.
    assert set_parameter(graph, node.get_name(), "command_timeout_s", 1.0, probe=probe).successful


# --- the scripts' isolation -------------------------------------------------------------------
def _bash(script: str, env: dict[str, str]) -> subprocess.Popen:
    return subprocess.Popen(
        ["bash", "-c", f"source {COMMON_SH}; {script}"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
    )


def test_concurrent_runs_claim_different_domains() -> None:
    env = environment(ROS_DOMAIN_ID=None)
    runs = [_bash("amos_claim_domain; echo $ROS_DOMAIN_ID; sleep 2", env) for _ in range(2)]
    ids = []
    for run in runs:
        out, err = run.communicate(timeout=30)
        assert run.returncode == 0, err
        ids.append(int(out.strip()))
    assert ids[0] != ids[1]
    assert all(101 <= i <= 232 for i in ids)


@pytest.mark.parametrize(
    ("user_setting", "expected"),
    [(None, "LOCALHOST"), ("SUBNET", "SUBNET"), ("LOCALHOST", "LOCALHOST")],
    ids=["unset", "subnet", "localhost"],
)
def test_discovery_is_localhost_unless_the_user_chose_a_range(
    user_setting: str | None, expected: str
) -> None:
    env = environment(ROS_AUTOMATIC_DISCOVERY_RANGE=user_setting, ROS_DOMAIN_ID=None)
    run = _bash("amos_isolation_defaults; echo $ROS_AUTOMATIC_DISCOVERY_RANGE $ROS_DOMAIN_ID", env)
    out, err = run.communicate(timeout=30)
    assert run.returncode == 0, err
    assert out.split() == [expected, "42"]


def test_a_domain_the_user_set_is_kept() -> None:
    env = environment(ROS_DOMAIN_ID="7")
    run = _bash("amos_isolation_defaults; echo $ROS_DOMAIN_ID", env)
    out, _ = run.communicate(timeout=30)
    assert out.strip() == "7"
