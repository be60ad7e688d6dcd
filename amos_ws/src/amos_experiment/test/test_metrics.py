"""metrics.json from synthetic runs whose answer is known."""

import math

import numpy as np
import pytest
from amos_common.names import ATTACK_ENDINGS, SCENARIO_PHASES
from amos_experiment.metrics import ESCAPE_WINDOW_S, attack_metrics, summary

RATE = 14.0
APPROACH = SCENARIO_PHASES.index("approach")
RETREAT = SCENARIO_PHASES.index("retreat")
PAUSE = SCENARIO_PHASES.index("pause")
#: The predator approach speed of the synthetic runs, between their 0.07 and 0.17 m/s.
ESCAPE = 0.12


def synthetic_run(attacks: list[dict]) -> dict[str, list[float]]:
    """Each attack: 10 s long, CS on throughout; 'us_at' = seconds into it the US switches on
    (for 1 s) and the predator enters IR7 range; 'fast_at' = when v >= 0.5 begins (None: never)."""
    rows = []
    t = 0.0
    rho1 = 0.0
    for k, attack in enumerate(attacks, start=1):
        for i in range(int(12 * RATE)):
            s = i / RATE
            phase = APPROACH if s < 8 else RETREAT if s < 10 else PAUSE
            cs = 1.0 if s < 10 else 0.0
            us_at, fast_at = attack.get("us_at"), attack.get("fast_at")
            us = 1.0 if us_at is not None and us_at <= s < us_at + 1 else 0.0
            if us_at is not None and abs(s - us_at) < 0.5 / RATE:
                rho1 += 0.35
            v = us + rho1 * cs if fast_at is None else (1.0 if s >= fast_at and s < 10 else 0.0)
            in_range = us_at is not None and us_at <= s < us_at + 0.5
            rows.append(
                {
                    "t": t,
                    "aw_raw": 0.8 * cs,
                    "ir7_raw": 0.5 if in_range else 0.0,
                    "cs": cs,
                    "us": us,
                    "rho1": rho1,
                    "v": v,
                    "m_tc": 0.0,
                    "forward_speed": 0.17 if v >= 1 else 0.07,
                    "predator_distance": 1.0 - 0.08 * s if s < 10 else math.inf,
                    "attack": float(k),
                    "phase": float(phase),
                    "x": 0.0,
                    "y": 0.0,
                }
            )
            t += 1 / RATE
    return {name: [row[name] for row in rows] for name in rows[0]}


def test_caught_attacks_count_us_onsets_and_rho1() -> None:
    result = attack_metrics(synthetic_run([{"us_at": 5.0}, {"us_at": 4.0}]), ESCAPE)
    assert [a["us_onsets"] for a in result] == [1, 1]
    assert [a["rho1_after"] for a in result] == pytest.approx([0.35, 0.70])
    assert not any(a["cs_escape"] for a in result)


def test_escape_before_any_us_counts_as_cs_escape_with_its_lead() -> None:
    result = attack_metrics(synthetic_run([{"us_at": 5.0}, {"fast_at": 1.0}]), ESCAPE)
    second = result[1]
    assert second["cs_escape"] and second["us_onsets"] == 0
    # The predator never came within range: the attack's end (10 s - 1 tick) stands for it. The
    # escape is judged on the speed averaged over ESCAPE_WINDOW_S, so it shows within a window.
    lead_if_instant = 10.0 - 1 / RATE - 1.0
    assert lead_if_instant - ESCAPE_WINDOW_S < second["escape_lead_s"] < lead_if_instant


def test_reflex_escape_has_a_negative_lead() -> None:
    # Fast walking starts with the US, when the predator is already in IR7 range: no head start.
    result = attack_metrics(synthetic_run([{"us_at": 5.0}]), ESCAPE)
    assert -ESCAPE_WINDOW_S < result[0]["escape_lead_s"] < 0.0
    assert not result[0]["cs_escape"]


def test_attacks_to_learn_is_the_first_attack_escaped_on_the_sound_alone() -> None:
    columns = synthetic_run([{"us_at": 5.0}, {"us_at": 4.0}, {"fast_at": 1.0}, {"fast_at": 1.0}])
    report = summary(
        columns, profile="escape", mu=0.35, seed=0, wall_time_s=10.0, escape_speed_m_s=ESCAPE
    )
    assert report["attacks_to_learn"] == 3
    assert [a["index"] for a in report["attacks"]] == [1, 2, 3, 4]
    assert report["speed_fast_m_s"] == pytest.approx(0.17)
    assert report["speed_normal_m_s"] == pytest.approx(0.07)
    assert report["realtime_factor"] == pytest.approx(np.round(columns["t"][-1] / 10.0, 2))


def test_no_cs_escape_gives_null_attacks_to_learn() -> None:
    report = summary(
        synthetic_run([{"us_at": 5.0}]),
        profile="paper",
        mu=0.35,
        seed=1,
        wall_time_s=1.0,
        escape_speed_m_s=ESCAPE,
    )
    assert report["attacks_to_learn"] is None
    assert report["profile"] == "paper" and report["seed"] == 1


def test_a_recording_with_a_gap_reports_the_ticks_it_lacks() -> None:
    columns = synthetic_run([{"us_at": 5.0}])  # 12 s at 14 Hz: 168 rows, none missing
    whole = summary(
        columns, profile="escape", mu=0.35, seed=0, wall_time_s=12.0, escape_speed_m_s=ESCAPE
    )
    assert (whole["ticks_recorded"], whole["ticks_missing"]) == (168, 0)
    # Rows 50 to 54 dropped: the span (167 ticks of 1/14 s) and the median tick stay, so 168
    # rows are expected and 163 were recorded: 5 missing, by counting.
    gap = {name: values[:50] + values[55:] for name, values in columns.items()}
    report = summary(
        gap, profile="escape", mu=0.35, seed=0, wall_time_s=12.0, escape_speed_m_s=ESCAPE
    )
    assert (report["ticks_recorded"], report["ticks_missing"]) == (163, 5)


def test_the_totals_count_paired_onsets_and_timeouts_over_the_attacks() -> None:
    # Caught twice (a US each, the CS on throughout: both paired), then one escape with no US;
    # the first attack timed out, the other two did not.
    columns = synthetic_run([{"us_at": 5.0}, {"us_at": 4.0}, {"fast_at": 1.0}])
    endings = ("timeout", "caught", "outrun")
    columns["ended_by"] = [
        float(ATTACK_ENDINGS.index(endings[int(k) - 1])) for k in columns["attack"]
    ]
    result = summary(
        columns, profile="escape", mu=0.35, seed=1, wall_time_s=1.0, escape_speed_m_s=ESCAPE
    )
    assert [a["ended_by"] for a in result["attacks"]] == list(endings)
    assert (result["us_onsets_total"], result["paired_us_onsets_total"]) == (2, 2)
    assert result["timeouts"] == 1
