"""One attack's figures at the edges of its ticks and of its escape threshold
(amos_experiment.metrics.attack_metrics), on tables of a few ticks worked by hand; the
survivors of scripts/mutate.sh metrics (docs/testing.md)."""

from __future__ import annotations

import math

import pytest
from amos_common.names import ATTACK_ENDINGS, SCENARIO_PHASES
from amos_experiment.metrics import attack_metrics

WAITING, APPROACH, PAUSE = (
    float(SCENARIO_PHASES.index(p)) for p in ("waiting", "approach", "pause")
)


def _table(phases, attacks, us, distance, speed, approach_speed=None):
    n = len(phases)
    columns = {
        "t": [0.5 * k for k in range(n)],
        "phase": phases,
        "attack": attacks,
        "us": us,
        "predator_distance": distance,
        "forward_speed": speed,
        "cs": [0.0] * n,
        "ir7_raw": [0.0] * n,
        "rho1": [0.0] * n,
        "v": [0.0] * n,
    }
    if approach_speed is not None:
        columns["approach_speed"] = approach_speed
    return columns


#: Row 0 waiting, rows 1-5 the approach of attack 1, rows 6-7 its pause. The US is on at rows
#: 0-1 (on already before the attack: no onset at its first tick) and at row 5 (an onset at
#: its last tick); the predator is closest, 0.1 m, in the pause, outside the attack.
ATTACK = dict(
    phases=[WAITING] + [APPROACH] * 5 + [PAUSE] * 2,
    attacks=[0.0] + [1.0] * 7,
    us=[1.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0],
    distance=[math.inf, 0.9, 0.8, 0.7, 0.6, 0.5, 0.1, 0.1],
    speed=[0.05] * 8,
)


def test_an_attack_spans_its_first_to_its_last_tick_and_counts_onsets_within() -> None:
    [attack] = attack_metrics(_table(**ATTACK), 0.3)
    assert (attack["start_s"], attack["end_s"]) == (0.5, 2.5)
    assert attack["us_onsets"] == 1
    assert attack["min_distance_m"] == 0.5


def test_an_onset_at_the_tables_first_tick_counts() -> None:
    # The attack starts at row 0: nothing before it; the US on at the table's last row (in the
    # pause) is not "just before" it.
    columns = _table(
        phases=[APPROACH] * 4 + [PAUSE],
        attacks=[1.0] * 5,
        us=[1.0, 0.0, 0.0, 0.0, 1.0],
        distance=[0.5] * 5,
        speed=[0.05] * 5,
    )
    assert attack_metrics(columns, 0.3)[0]["us_onsets"] == 1


@pytest.mark.parametrize(
    ("approach_speed", "threshold", "escaped"),
    [
        (0.3, 0.3, False),  # the table's speed is known: 0.05 m/s does not outrun 0.3
        (0.0, 0.01, True),  # 0 is no speed: the given 0.01 m/s, which 0.05 outruns
        (math.nan, 0.01, True),  # unknown: the given speed
    ],
)
def test_each_attack_is_judged_against_the_tables_approach_speed_where_it_is_known(
    approach_speed, threshold, escaped
) -> None:
    columns = _table(**ATTACK, approach_speed=[approach_speed] * 8)
    [attack] = attack_metrics(columns, 0.01)
    assert attack["approach_speed_m_s"] == threshold
    assert (attack["escape_lead_s"] is not None) is escaped


def test_walking_exactly_at_the_approach_speed_is_no_escape() -> None:
    # "above the predator's approach speed, so the gap grows": at the same speed it does not.
    columns = _table(**{**ATTACK, "speed": [0.25] * 8}, approach_speed=[0.25] * 8)
    assert attack_metrics(columns, 0.01)[0]["escape_lead_s"] is None


def test_every_figure_of_one_attack_worked_by_hand() -> None:
    """Attack 1 = rows 1-5 (t = 0.5 .. 2.5 s). CS >= 0.5 from row 2 (0.5 counts), on at the US
    onset (row 5); the sound >= 0.5 at rows 2-3, off from row 4. IR7 above 0.1 (0.1 itself is
    not) first at row 5. The speed over the last 3 ticks (1.6 s at 0.5 s ticks) first tops
    0.3 m/s at row 4: (0.05 + 0.5 + 0.5)/3. rho1 0.1 before the attack, 0.45 at its end."""
    columns = _table(**ATTACK, approach_speed=[0.3] * 8)
    columns.update(
        forward_speed=[0.05, 0.05, 0.05, 0.5, 0.5, 0.5, 0.5, 0.5],
        cs=[0.0, 0.0, 0.5, 1.0, 1.0, 1.0, 0.0, 0.0],
        sound_on=[0.0, 0.0, 0.5, 1.0, 0.0, 0.0, 0.0, 0.0],
        ir7_raw=[0.0, 0.0, 0.0, 0.1, 0.1, 0.5, 0.0, 0.0],
        rho1=[0.1, 0.15, 0.2, 0.25, 0.3, 0.45, 0.45, 0.45],
        ended_by=[math.nan] * 5 + [float(ATTACK_ENDINGS.index("caught"))] * 3,
    )
    [attack] = attack_metrics(columns, 0.01)
    assert attack == {
        "index": 1,
        "start_s": 0.5,
        "end_s": 2.5,
        "us_onsets": 1,
        "rho1_after": 0.45,
        "min_distance_m": 0.5,
        "cs_escape": True,  # fast from 2.0 s with the CS on, before the US at 2.5 s
        "escape_lead_s": 0.5,  # in IR7 range at 2.5 s, fast from 2.0 s
        "delta_rho1": 0.35,
        "paired_us_onsets": 1,
        "cs_onset_to_us_s": 1.5,  # 2.5 - 1.0
        "cs_offset_to_us_s": None,  # the CS still on
        "sound_onset_to_us_s": 1.5,
        "sound_offset_to_us_s": 0.5,  # 2.5 - 2.0
        "approach_speed_m_s": 0.3,
        "ended_by": "caught",
    }


def test_an_attack_without_a_finite_distance_or_a_sound_column_has_none_for_them() -> None:
    columns = _table(**{**ATTACK, "distance": [math.inf] * 8})
    [attack] = attack_metrics(columns, 0.3)
    assert attack["min_distance_m"] is None
    assert (attack["sound_onset_to_us_s"], attack["sound_offset_to_us_s"]) == (None, None)


def _fast_from_row_4(**changes) -> dict:
    """ATTACK with the robot fast from row 4: the mean over the last 3 ticks (1.6 s at 0.5 s
    ticks) is (0.05 + 0.5 + 0.5)/3 = 0.35 there, above 0.3, and 0.2 at row 3."""
    columns = _table(**ATTACK, approach_speed=[0.3] * 8)
    columns.update(forward_speed=[0.05] * 3 + [0.5] * 5, **changes)
    return columns


@pytest.mark.parametrize(
    ("cs", "with_the_cs"),
    [
        ([0.0] * 4 + [1.0, 0.0, 0.0, 0.0], True),  # on at the escape's first tick only
        ([0.0] * 5 + [1.0, 0.0, 0.0], False),  # on only at the escape's second tick
        ([0.0] * 4 + [0.5, 0.0, 0.0, 0.0], True),  # 0.5 counts as on
    ],
)
def test_the_cs_is_judged_at_the_escapes_first_tick(cs, with_the_cs) -> None:
    columns = _fast_from_row_4(cs=cs, us=[0.0] * 8)  # no US: only the CS decides
    [attack] = attack_metrics(columns, 0.3)
    assert attack["escape_lead_s"] == 0.5  # the attack's end (2.5 s) - the escape (2.0 s)
    assert attack["cs_escape"] is with_the_cs


@pytest.mark.parametrize(("us_onset_row", "cs_escape"), [(5, True), (4, False)])
def test_an_escape_is_on_the_cs_only_if_it_began_before_the_first_us(
    us_onset_row, cs_escape
) -> None:
    # Fast from row 4 (2.0 s), the CS on throughout the attack: a US at 2.5 s came after the
    # escape began; one at 2.0 s came with it, and the escape is the reflex's.
    us = [0.0] * 8
    us[us_onset_row] = 1.0
    columns = _fast_from_row_4(cs=[0.0] + [1.0] * 7, us=us)
    assert attack_metrics(columns, 0.3)[0]["cs_escape"] is cs_escape


@pytest.mark.parametrize(("cs_row", "paired"), [(3, 1), (2, 0)])
def test_a_us_onset_is_paired_when_the_cs_is_on_at_its_tick(cs_row, paired) -> None:
    # The US goes on at row 3; the CS is on at that row alone, or only just before it.
    cs = [0.0] * 8
    cs[cs_row] = 1.0
    columns = _table(**{**ATTACK, "us": [0.0] * 3 + [1.0] + [0.0] * 4})
    columns["cs"] = cs
    assert attack_metrics(columns, 0.3)[0]["paired_us_onsets"] == paired


def test_an_attack_from_the_tables_first_tick_changed_rho1_from_zero() -> None:
    # Nothing is recorded before the attack: rho1 counts from 0, where every run starts.
    columns = _table(
        phases=[APPROACH] * 4 + [PAUSE],
        attacks=[1.0] * 5,
        us=[0.0] * 5,
        distance=[0.5] * 5,
        speed=[0.05] * 5,
    )
    columns["rho1"] = [0.1, 0.2, 0.3, 0.4, 0.9]
    [attack] = attack_metrics(columns, 0.3)
    assert (attack["rho1_after"], attack["delta_rho1"]) == (0.4, 0.4)


def test_each_figure_is_rounded_as_metrics_json_states() -> None:
    """docs/experiment.md: times to the millisecond, rho1 to 1e-6, distances and speeds to
    1e-4. Tick k at 0.5012345·k s (each difference of ticks then has decimals too); fast from
    row 4 (the speed's 3-tick mean 0.35 against 0.3000449), IR7 in range at row 5."""
    columns = _fast_from_row_4(
        t=[0.5012345 * k for k in range(8)],
        approach_speed=[0.3000449] * 8,
        ir7_raw=[0.0] * 5 + [0.5, 0.0, 0.0],
        rho1=[0.1234567, 0.2, 0.3, 0.4, 0.45, 0.4567891234, 0.5, 0.5],
        predator_distance=[1.0, 0.9, 0.8, 0.7, 0.6, 0.123456, 0.1, 0.1],
    )
    [attack] = attack_metrics(columns, 0.3)
    assert (attack["start_s"], attack["end_s"]) == (0.501, 2.506)  # 0.5012345, 2.5061725
    assert attack["escape_lead_s"] == 0.501  # 2.5061725 - 2.004938
    assert attack["rho1_after"] == 0.456789
    assert attack["delta_rho1"] == 0.333332  # 0.4567891234 - 0.1234567
    assert attack["min_distance_m"] == 0.1235
    assert attack["approach_speed_m_s"] == 0.3
