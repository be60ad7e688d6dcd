"""The soak (scripts/soak.sh, amos_bench.soak): what it measures is measured right.

The pure parts exactly: a run cut attack by attack gives the figures of the whole table, and the
/proc readings follow a process that works and allocates. Then a short soak through the graph,
for correctness only (nothing here asserts a time or a rate: the figures are the script's).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from amos_bench.soak import AttackLedger
from amos_bench.usage import UsageLog, cpu_seconds, resident_mb, slope_per_hour
from amos_common.names import SCENARIO_PHASES, NodeNames
from amos_experiment import metrics

ROOT = Path(__file__).resolve().parents[1]
ESCAPE_SPEED = 0.14


def synthetic_rows(attacks: int = 5, seed: int = 3) -> list[dict[str, float]]:
    """A table like the recorder's: waiting, then per attack approach, retreat and pause, with
    random sensor values; the US is on across the start of attack 3 (on in the pause before
    it), so an attack window that lost its previous row would count an onset too many."""
    rng = np.random.default_rng(seed)
    phase = {name: float(SCENARIO_PHASES.index(name)) for name in SCENARIO_PHASES}
    plan = [(0, "waiting", 12)]
    for k in range(1, attacks + 1):
        plan += [(k, "approach", 30 + k), (k, "retreat", 9), (k, "pause", 11)]
    rows, rho1, us = [], 0.0, 0.0
    for k, name, ticks in plan:
        for i in range(ticks):
            if rng.random() < 0.15:
                us = 1.0 - us
            if k == 3 and name == "approach" and i == 0:
                us = 1.0
            if k == 2 and name == "pause" and i == ticks - 1:
                us = 1.0
            rho1 += 0.01 if us and rng.random() < 0.2 else 0.0
            rows.append(
                {
                    "t": len(rows) / 14.0,
                    "attack": float(k),
                    "phase": phase[name],
                    "us": us,
                    "cs": float(rng.random() < 0.6),
                    "forward_speed": float(rng.uniform(0.0, 0.3)),
                    "ir7_raw": float(rng.uniform(0.0, 0.4)),
                    "predator_distance": float(rng.uniform(0.05, 1.0)),
                    "rho1": rho1,
                }
            )
    return rows


def columns(rows: list[dict[str, float]]) -> dict[str, list[float]]:
    return {name: [row[name] for row in rows] for name in rows[0]}


@pytest.mark.parametrize("chunk", [1, 7, 40])
def test_an_attack_by_attack_ledger_gives_the_figures_of_the_whole_table(chunk: int) -> None:
    rows = synthetic_rows()
    whole = metrics.attack_metrics(columns(rows), ESCAPE_SPEED)
    assert [a["index"] for a in whole] == [1, 2, 3, 4, 5]
    # Attack 3 begins with the US on since the pause: measured without the row before it, the
    # window would count one onset more (what the ledger must not do when it cuts the table).
    third = [i for i, row in enumerate(rows) if row["attack"] == 3]
    window = rows[third[0] : third[-1] + 1]
    alone = metrics.attack_metrics(columns(window), ESCAPE_SPEED)[0]
    assert alone["us_onsets"] == whole[2]["us_onsets"] + 1
    ledger = AttackLedger(ESCAPE_SPEED)
    table: list[dict[str, float]] = []
    longest = 0
    for start in range(0, len(rows), chunk):
        table += rows[start : start + chunk]
        ledger.harvest(table)
        longest = max(longest, len(table))
    ledger.close(table)
    assert ledger.attacks == whole
    assert ledger.ticks == len(rows) and ledger.ticks_missing == 0
    # Only the attack in progress is kept (the longest is 35 + 9 + 11 ticks), the 1.6 s of speed
    # before it (23 ticks) and a chunk.
    assert longest <= 55 + 24 + chunk + 1


def test_the_ledger_counts_missing_ticks_and_who_escaped_after_learning() -> None:
    rows = synthetic_rows()
    del rows[100:103]  # three ticks the recording lacks
    ledger = AttackLedger(ESCAPE_SPEED)
    ledger.close(rows)
    assert ledger.ticks_missing == 3
    for attack, escaped in zip(ledger.attacks, (False, True, False, True, True)):
        attack.update(cs_escape=escaped, us_onsets=0 if escaped else 1)
    summary = ledger.summary()
    assert summary["attacks_to_learn"] == 2
    assert summary["attacks_after_learning"] == 4
    assert summary["escaped_on_the_sound_after_learning"] == 3
    assert summary["not_escaped_after_learning"] == [3]
    assert summary["every_later_attack_escaped"] is False


def test_usage_follows_a_process_that_works_and_allocates(tmp_path: Path) -> None:
    """A child that spins for 0.5 s of CPU, then holds 200 MB: its CPU time grows by about that
    (±0.2 s: the clock tick is 10 ms, start-up adds some) and its resident memory by 200 MB."""
    script = (
        "import sys, time\n"
        "end = time.process_time() + 0.5\n"
        "while time.process_time() < end: pass\n"
        "block = bytearray(200 * 1024 * 1024)\n"
        "for i in range(0, len(block), 4096): block[i] = 1\n"
        "print('ready', flush=True)\n"
        "sys.stdin.readline()\n"
    )
    child = subprocess.Popen(
        [sys.executable, "-c", script], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True
    )
    try:
        assert child.stdout.readline().strip() == "ready"
        assert 0.4 <= cpu_seconds(child.pid) <= 0.9
        assert resident_mb(child.pid) >= 200.0
        log = UsageLog()
        log.sample({"child": child}, wall_s=0.0)
        log.sample({"child": child}, wall_s=10.0)
        summary = log.summary("child")
        assert summary["samples"] == 2 and summary["rss_mb_start"] >= 200.0
        assert summary["cpu_percent"] is not None and summary["cpu_percent"] < 10.0  # idle now
    finally:
        child.communicate("\n", timeout=30)
    assert cpu_seconds(child.pid) is None and resident_mb(child.pid) is None  # gone


def test_slope_per_hour_is_the_least_squares_slope() -> None:
    assert slope_per_hour([0.0, 1800.0, 3600.0], [10.0, 12.0, 14.0]) == pytest.approx(4.0)
    assert slope_per_hour([0.0], [1.0]) is None


def test_slope_per_hour_fits_every_point_not_only_the_ends() -> None:
    # Off a line, by hand: x = 0, 1, 2, 3 half-hours, y = 0, 2, 1, 3; the means are 1.5 and 1.5,
    # Sxy = 2.25 - 0.25 - 0.25 + 2.25 = 4 and Sxx = 5, so 0.8 per half-hour = 1.6 per hour. The
    # slope through the two end points alone would be 3 per 1.5 h = 2.0 per hour.
    times_s = [0.0, 1800.0, 3600.0, 5400.0]
    assert slope_per_hour(times_s, [0.0, 2.0, 1.0, 3.0]) == pytest.approx(1.6)


@pytest.mark.graph
@pytest.mark.slow
def test_a_short_soak_learns_escapes_and_reports_every_node(tmp_path: Path) -> None:
    """scripts/soak.sh, short: the realtime graph sampled, 4 lockstep attacks (learned at 3,
    as the default experiment), 2 from the ceiling (both escaped on the sound, no US, rho1 at
    rho1_max); every node heard from on /diagnostics and none refused an input."""
    out = tmp_path / "soak.json"
    env = {**os.environ, "ROS_LOG_DIR": str(tmp_path / "ros_log")}
    command = [str(ROOT / "scripts" / "soak.sh"), "--minutes", "0.25", "--attacks", "4"]
    command += ["--ceiling-attacks", "2", "--out", str(out)]
    result = subprocess.run(command, env=env, capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    runs = json.loads(out.read_text())["runs"]
    nodes = (NodeNames.PREPROCESS, NodeNames.ICO, NodeNames.CPG, NodeNames.SIM_BRIDGE)
    realtime = runs["realtime"]
    assert set(realtime["nodes"]) == set(nodes)
    for figures in realtime["nodes"].values():
        assert figures["samples"] >= 2 and figures["cpu_percent"] > 0.0
        # Sanity bounds, not a target: an rclpy process alone is about 63 MB (measured), so
        # below 20 MB the reading is not a node's, and above 1 GB something is very wrong.
        assert 20.0 < figures["rss_mb_start"] < 1000.0
    assert realtime["answers"]["answered"] > 0 and realtime["answers"]["unanswered"] == 0
    assert realtime["ticks"]["ticks"] > 0
    lockstep, ceiling = runs["lockstep"], runs["ceiling"]
    assert lockstep["attacks"]["attacks"] == 4
    assert lockstep["attacks"]["attacks_to_learn"] == 3
    assert lockstep["attacks"]["every_later_attack_escaped"] is True
    assert lockstep["attacks"]["ticks_missing"] == 0
    assert [p["attacks"] for p in lockstep["memory"]["points"]] == [1, 4]  # first, and the end
    assert ceiling["attacks"]["attacks_to_learn"] == 1
    assert ceiling["attacks"]["every_later_attack_escaped"] is True
    assert ceiling["attacks"]["us_onsets_total"] == 0
    assert ceiling["attacks"]["rho1_final"] == pytest.approx(2.0)
    for run in runs.values():
        assert run["inputs_refused"] == {}
        reporting = " ".join(run["diagnostics_from"])
        assert all(node in reporting for node in nodes), run["diagnostics_from"]
    assert "every later attack escaped: True" in result.stdout
