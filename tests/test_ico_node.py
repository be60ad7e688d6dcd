"""ico_node through its topics, spun in one process."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from amos_common.names import Topics
from amos_common.qos import LATCHED_QOS
from amos_learning.ico_node import IcoNode
from amos_testing import ico_outputs, send_tick, set_parameter
from std_msgs.msg import Float32
from std_srvs.srv import Trigger

pytestmark = pytest.mark.graph


def paired_attack(graph, probe, out, ticks_before_us: int = 3, us_ticks: int = 5) -> None:
    for _ in range(ticks_before_us):
        send_tick(graph, probe, {Topics.CS: 1.0, Topics.US: 0.0}, out[Topics.V])
    for _ in range(us_ticks):
        send_tick(graph, probe, {Topics.CS: 1.0, Topics.US: 1.0}, out[Topics.V])
    for _ in range(3):
        send_tick(graph, probe, {Topics.CS: 0.0, Topics.US: 0.0}, out[Topics.V])
    settle(graph, out)


def settle(graph, out) -> None:
    """rho1 is published once at start and then with every v: wait until all have arrived."""
    graph.spin_until(lambda: len(out[Topics.RHO1]) >= len(out[Topics.V]) + 1)


def rho1_after_paired_attacks(graph, probe, out, attacks: int) -> list[float]:
    """rho1 as published after each of ``attacks`` paired attacks."""
    rho1_after = []
    for _ in range(attacks):
        paired_attack(graph, probe, out)
        rho1_after.append(out[Topics.RHO1][-1].data)
    return rho1_after


def test_three_paired_attacks_raise_rho1_by_mu_each(graph, tmp_path: Path) -> None:
    graph.add(IcoNode, weight_file=str(tmp_path / "rho1.json"))
    probe = graph.probe()
    out = ico_outputs(graph, probe)
    rho1_after = rho1_after_paired_attacks(graph, probe, out, 3)
    assert rho1_after == pytest.approx([0.35, 0.70, 1.05], abs=1e-6)
    # CS alone after learning drives v = rho1 (fast walking); CS and US together v = 1 + rho1.
    v = send_tick(graph, probe, {Topics.CS: 1.0, Topics.US: 0.0}, out[Topics.V]).data
    assert v == pytest.approx(1.05, abs=1e-6)
    v = send_tick(graph, probe, {Topics.CS: 1.0, Topics.US: 1.0}, out[Topics.V]).data
    assert v == pytest.approx(2.05 + 0.35, abs=1e-6)  # that onset was paired too


def test_us_alone_and_us_offset_do_not_change_rho1(graph) -> None:
    graph.add(IcoNode)
    probe = graph.probe()
    out = ico_outputs(graph, probe)
    for cs, us in [(0, 1), (0, 1), (0, 0), (1, 0), (1, 0), (0, 0)]:
        send_tick(graph, probe, {Topics.CS: cs, Topics.US: us}, out[Topics.V])
    assert {m.data for m in out[Topics.RHO1]} == {0.0}
    assert [m.data for m in out[Topics.V]] == [1.0, 1.0, 0.0, 0.0, 0.0, 0.0]


def test_rho1_survives_a_restart_and_a_late_echo_sees_it(graph, tmp_path: Path) -> None:
    weight_file = tmp_path / "rho1.json"
    node = graph.add(IcoNode, weight_file=str(weight_file))
    probe = graph.probe()
    out = ico_outputs(graph, probe)
    paired_attack(graph, probe, out)
    graph.executor.remove_node(node)
    graph.nodes.remove(node)
    node.destroy_node()
    graph.add(IcoNode, weight_file=str(weight_file))
    late = graph.probe()
    seen = late.record(Topics.RHO1, Float32, LATCHED_QOS)
    graph.spin_until(lambda: len(seen) >= 1)
    assert seen[-1].data == pytest.approx(0.35)


def test_nan_input_is_rejected_and_rho1_unchanged(graph) -> None:
    graph.add(IcoNode)
    probe = graph.probe()
    out = ico_outputs(graph, probe)
    send_tick(graph, probe, {Topics.CS: 1.0, Topics.US: 0.0}, out[Topics.V])
    send_tick(graph, probe, {Topics.CS: 1.0, Topics.US: math.nan}, out[Topics.V])
    send_tick(graph, probe, {Topics.CS: 1.0, Topics.US: 7.0}, out[Topics.V])
    assert all(math.isfinite(m.data) for m in out[Topics.V] + out[Topics.RHO1])
    settle(graph, out)
    assert out[Topics.RHO1][-1].data == 0.0


def test_reset_service_returns_rho1_to_its_initial_value(graph) -> None:
    graph.add(IcoNode, rho1_initial=0.1)
    probe = graph.probe()
    out = ico_outputs(graph, probe)
    paired_attack(graph, probe, out)
    assert out[Topics.RHO1][-1].data == pytest.approx(0.45)
    client = probe.create_client(Trigger, f"{graph.namespace}/ico_node/reset")
    graph.spin_until(client.service_is_ready)
    future = client.call_async(Trigger.Request())
    graph.spin_until(future.done)
    assert future.result().success
    graph.spin_until(lambda: out[Topics.RHO1][-1].data == pytest.approx(0.1))


def test_invalid_learning_rate_is_refused_and_the_old_one_stays(graph) -> None:
    node = graph.add(IcoNode)
    graph.probe()
    assert not set_parameter(graph, "ico_node", "mu", -0.5).successful
    assert not set_parameter(graph, "ico_node", "mu", math.nan).successful
    assert not set_parameter(graph, "ico_node", "weight_file", "/tmp/elsewhere.json").successful
    assert node.get_parameter("mu").value == 0.35
    assert set_parameter(graph, "ico_node", "mu", 1.0).successful
    assert node.get_parameter("mu").value == 1.0


def test_diagnostics_count_refused_inputs_and_name_the_weight_file(graph, tmp_path) -> None:
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus

    weight_file = tmp_path / "rho1.json"
    graph.add(IcoNode, weight_file=str(weight_file))
    probe = graph.probe()
    out = ico_outputs(graph, probe)
    reports = probe.record(Topics.DIAGNOSTICS, DiagnosticArray)
    send_tick(graph, probe, {Topics.CS: math.nan, Topics.US: 0.0}, out[Topics.V])
    send_tick(graph, probe, {Topics.CS: 2.0, Topics.US: 0.0}, out[Topics.V])
    name = f"{graph.namespace}/ico_node"

    def warned() -> bool:
        return any(
            r.status[0].name == name and r.status[0].level == DiagnosticStatus.WARN for r in reports
        )

    graph.spin_until(warned, timeout_s=10)  # one report a second (wall clock: no sim time)
    report = next(r.status[0] for r in reports if r.status[0].level == DiagnosticStatus.WARN)
    values = {kv.key: kv.value for kv in report.values}
    assert values["cs_refused_total"] == "2" and values.get("us_refused_total", "0") == "0"
    assert "cs refused" in report.message
    assert values["weight_file"] == str(weight_file)
    assert values["rho1"] == "0"


def drive_pulse_pair(graph, probe, out, interval_s: float, rest_ticks: int = 70) -> float:
    """The learning window's pulses through the topics: a 1 s CS from tick 0, a 2 s US from
    round(interval * 14) ticks after it (interval >= 0), then rest; returns rho1."""
    from amos_learning.window import pulse_pair

    us, cs = pulse_pair(interval_s, cs_duration_s=1.0, us_duration_s=2.0)
    first = int(np.flatnonzero(cs)[0]) - 3  # the rest before them is all zeros: skip most of it
    last = int(max(np.flatnonzero(us)[-1], np.flatnonzero(cs)[-1])) + rest_ticks
    for u0, u1 in zip(us[first:last], cs[first:last]):
        send_tick(graph, probe, {Topics.CS: float(u1), Topics.US: float(u0)}, out[Topics.V])
    settle(graph, out)
    return out[Topics.RHO1][-1].data


@pytest.mark.parametrize(
    ("input_filter", "interval_s"), [("resonator", 0.5), ("resonator", 1.5), ("none", 1.5)]
)
def test_the_learning_window_through_the_topics_matches_the_pure_module(
    graph, input_filter: str, interval_s: float
) -> None:
    from amos_learning.window import delta_rho1

    graph.add(IcoNode, input_filter=input_filter)
    probe = graph.probe()
    out = ico_outputs(graph, probe)
    rho1 = drive_pulse_pair(graph, probe, out, interval_s)
    expected = delta_rho1(interval_s, input_filter, cs_duration_s=1.0, us_duration_s=2.0)
    # rho1 travels as a float32: equal to the pure module's value to float32 precision.
    assert rho1 == pytest.approx(expected, rel=1e-5, abs=1e-7)
    if input_filter == "resonator":
        # The US comes after the CS ended (T = 1.5 s) or late in it: the filtered rule still
        # learns, less than the mu one onset adds unfiltered, and by an amount set by T.
        assert 0.0 < rho1 < 0.35
    else:
        assert rho1 == 0.0  # the CS was off at the US onset


def test_invalid_filter_parameters_are_refused_and_the_filter_kept(graph) -> None:
    node = graph.add(IcoNode)
    graph.probe()
    refused = set_parameter(graph, "ico_node", "input_filter", "lowpass")
    assert not refused.successful and "none, resonator" in refused.reason
    refused = set_parameter(graph, "ico_node", "filter_q", 0.5)  # b = 0: no resonator
    assert not refused.successful and "filter_q" in refused.reason
    assert node.get_parameter("input_filter").value == "none"
    assert node.get_parameter("filter_q").value == pytest.approx(0.6)
    assert set_parameter(graph, "ico_node", "input_filter", "resonator").successful
    assert node.get_parameter("input_filter").value == "resonator"


def test_rho1_stops_at_rho1_max_and_v_stays_within_what_cpg_node_accepts(graph) -> None:
    """model.md D13: with rho1_max 0.7 the third and later paired attacks add nothing; v on the
    sound alone is then 0.7, with the US as well 1.7 (rho0 + rho1_max)."""
    graph.add(IcoNode, rho1_max=0.7)
    probe = graph.probe()
    out = ico_outputs(graph, probe)
    rho1_after = rho1_after_paired_attacks(graph, probe, out, 4)
    assert rho1_after == pytest.approx([0.35, 0.70, 0.70, 0.70], abs=1e-6)
    assert send_tick(graph, probe, {Topics.CS: 1.0, Topics.US: 0.0}, out[Topics.V]).data == (
        pytest.approx(0.7, abs=1e-6)
    )
    v = send_tick(graph, probe, {Topics.CS: 1.0, Topics.US: 1.0}, out[Topics.V]).data
    assert v == pytest.approx(1.7, abs=1e-6)


def test_a_ceiling_below_the_learned_rho1_is_refused_with_the_reason(graph) -> None:
    node = graph.add(IcoNode)
    probe = graph.probe()
    out = ico_outputs(graph, probe)
    paired_attack(graph, probe, out)
    paired_attack(graph, probe, out)
    result = set_parameter(graph, "ico_node", "rho1_max", 0.5, probe=probe)
    assert not result.successful and "below the learned rho1" in result.reason
    assert node.get_parameter("rho1_max").value == 2.0
    assert set_parameter(graph, "ico_node", "rho1_max", 0.7, probe=probe).successful
    paired_attack(graph, probe, out)
    assert out[Topics.RHO1][-1].data == pytest.approx(0.70, abs=1e-6)  # learning stopped


def test_parameter_ranges_keep_every_v_inside_what_cpg_node_accepts() -> None:
    """The largest v the learner can compute, rho0 + rho1_max with both inputs at 1 (and 1 %
    more for an input filter's overshoot), stays below the V_LIMIT cpg_node refuses beyond."""
    from amos_common.names import V_LIMIT
    from amos_learning.ico_node import PARAMETERS

    ranges = {spec.name: spec.maximum for spec in PARAMETERS}
    assert ranges["rho1_initial"] <= ranges["rho1_max"]
    assert 1.01 * (ranges["rho0"] + ranges["rho1_max"]) < V_LIMIT


def test_a_stored_weight_above_the_ceiling_is_used_at_the_ceiling(graph, tmp_path, capfd) -> None:
    """A weight file from before the ceiling (26 paired attacks: 9.1) is restored as rho1_max,
    with a warning; the file itself is kept until rho1 next changes."""
    import json

    from amos_learning.weight_store import WeightStore

    weight_file = tmp_path / "rho1.json"
    WeightStore(weight_file).save(9.1)
    stored = weight_file.read_bytes()
    graph.add(IcoNode, weight_file=str(weight_file))
    probe = graph.probe()
    out = ico_outputs(graph, probe)
    assert out[Topics.RHO1][0].data == pytest.approx(2.0)
    assert "above rho1_max = 2.0: using rho1_max" in capfd.readouterr().err
    assert weight_file.read_bytes() == stored
    assert send_tick(graph, probe, {Topics.CS: 1.0, Topics.US: 0.0}, out[Topics.V]).data == 2.0
    assert json.loads(weight_file.read_text())["rho1"] == 9.1
