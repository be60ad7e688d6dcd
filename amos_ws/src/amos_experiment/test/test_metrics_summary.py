"""metrics.json's run-wide figures (amos_experiment.metrics.summary) on small tables worked by
hand: the steady-speed masks, the times, the ticks missing, the empty and one-tick recordings;
the survivors of scripts/mutate.sh metrics (docs/testing.md)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from amos_common.names import SCENARIO_PHASES
from amos_experiment import metrics
from amos_experiment.metrics import STEADY_S, escaped_on_the_sound, summary

WAITING = float(SCENARIO_PHASES.index("waiting"))

#: 14 ticks, 0.5 s apart from t = 10 s, no attack. v: four ticks below NORMAL_V (0.05), one at
#: it, five at 1, four below again; the speeds differ by tick so that each mask shows.
V = [0.0, 0.0, 0.0, 0.0, 0.05, 1.0, 1.0, 1.0, 1.0, 1.0, 0.0, 0.0, 0.0, 0.0]
SPEED = [0.1, 0.1, 0.1, 0.2, 0.3, 0.5, 0.5, 0.5, 0.6, 0.7, 0.01, 0.02, 0.03, 0.05]


def _table(t: list[float], v: list[float], speed: list[float]) -> dict[str, list[float]]:
    n = len(t)
    return {
        "t": t,
        "v": v,
        "forward_speed": speed,
        "rho1": [0.25 * k for k in range(n)],
        "phase": [WAITING] * n,
        "attack": [0.0] * n,
        "us": [0.0] * n,
        "cs": [0.0] * n,
        "ir7_raw": [0.0] * n,
        "predator_distance": [math.inf] * n,
    }


def _summary(columns, wall_time_s: float = 0.5) -> dict:
    return summary(
        columns,
        profile="escape",
        mu=0.3,
        seed=7,
        wall_time_s=wall_time_s,
        escape_speed_m_s=0.12,
        conditions={"protocol": "delay"},
    )


def test_the_steady_speeds_count_only_ticks_after_stable_seconds_of_the_same_drive() -> None:
    """STEADY_S = 1.5 s. Normal (v < 0.05): the first stretch starts at 10 s, so only the tick
    at 11.5 s counts (at exactly 1.5 s); v = 0.05 is not below; the second stretch starts anew at
    15 s and counts at 16.5 s: (0.2 + 0.05)/2. Fast (v >= 1): from 12.5 s, the ticks at 14 and
    14.5 s: (0.6 + 0.7)/2."""
    assert STEADY_S == 1.5
    t = [10.0 + 0.5 * k for k in range(14)]
    result = _summary(_table(t, V, SPEED))
    assert result["speed_normal_m_s"] == pytest.approx(0.125, abs=1e-12)
    assert result["speed_fast_m_s"] == pytest.approx(0.65, abs=1e-12)


def test_the_run_wide_figures_of_a_table_with_a_tick_missing() -> None:
    """From 10 to 16.5 s at 0.5 s, the tick at 13 s lost: 6.5 s simulated, the median tick
    0.5 s, so 14 ticks were due and 13 recorded; 6.5 s in 0.5 s of wall time: 13 times real
    time; rho1 of the last row."""
    t = [10.0 + 0.5 * k for k in range(14)]
    keep = [k for k in range(14) if k != 6]
    columns = {name: [values[k] for k in keep] for name, values in _table(t, V, SPEED).items()}
    result = _summary(columns)
    assert result["attacks"] == [] and result["attacks_to_learn"] is None
    assert (result["sim_time_s"], result["wall_time_s"], result["realtime_factor"]) == (
        6.5,
        0.5,
        13.0,
    )
    assert (result["ticks_recorded"], result["ticks_missing"]) == (13, 1)
    assert result["rho1_final"] == 3.25  # row 13 of 0.25·k
    assert result["escape_speed_m_s"] == 0.12
    assert (result["profile"], result["mu"], result["seed"]) == ("escape", 0.3, 7)
    assert result["protocol"] == "delay"
    assert (result["us_onsets_total"], result["cs_escapes"], result["timeouts"]) == (0, 0, 0)


def test_without_wall_time_there_is_no_realtime_factor() -> None:
    t = [10.0 + 0.5 * k for k in range(14)]
    assert _summary(_table(t, V, SPEED), wall_time_s=0.0)["realtime_factor"] is None


@pytest.mark.parametrize("ticks", [0, 1, 2])
def test_a_recording_of_at_most_two_ticks_lacks_none_and_spans_what_it_spans(ticks: int) -> None:
    # 0 ticks: nothing simulated, nothing due; 1 tick: 0 s; 2 ticks: the 0.5 s between them.
    t = [10.0 + 0.5 * k for k in range(ticks)]
    result = _summary(_table(t, [0.0] * ticks, [0.1] * ticks))
    assert result["sim_time_s"] == [0.0, 0.0, 0.5][ticks]
    assert (result["ticks_recorded"], result["ticks_missing"]) == (ticks, 0)
    assert result["speed_normal_m_s"] is None and result["speed_fast_m_s"] is None
    assert result["rho1_final"] == (None if ticks == 0 else 0.25 * (ticks - 1))


@pytest.mark.parametrize(
    ("cs_escape", "us_onsets", "on_the_sound"),
    [(True, 0, True), (True, 1, False), (False, 0, False), (False, 2, False)],
)
def test_an_escape_on_the_sound_is_a_cs_escape_with_no_us(cs_escape, us_onsets, on_the_sound):
    attack = {"cs_escape": cs_escape, "us_onsets": us_onsets}
    assert escaped_on_the_sound(attack) is on_the_sound


def test_an_onset_is_a_tick_at_or_above_one_half_after_one_below() -> None:
    # "Indices i where signal goes from < 0.5 at i-1 to >= 0.5 at i."
    signal = np.array([0.0, 0.5, 0.4, 0.6, 1.0, 0.2, 0.5])
    assert metrics._onsets(signal).tolist() == [1, 3, 6]


def test_the_window_mean_is_over_the_last_window_with_fewer_ticks_at_the_start() -> None:
    values = np.array([1.0, 2.0, 3.0, 4.0, 5.0])
    t = np.array([0.0, 0.5, 1.0, 1.5, 2.0])
    # 1 s at 0.5 s ticks: two ticks; the first tick alone.
    assert metrics._window_mean(values, t, 1.0).tolist() == [1.0, 1.5, 2.5, 3.5, 4.5]
    # A window shorter than half a tick is one tick: the values themselves.
    assert metrics._window_mean(values, t, 0.1).tolist() == values.tolist()
    assert metrics._window_mean(values[:2], t[:2], 1.0).tolist() == [1.0, 1.5]
    assert metrics._window_mean(np.array([7.0]), np.array([3.0]), 1.0).tolist() == [7.0]


#: Irregular tick times, so that every figure needs its rounding to the millisecond.
T = np.array([0.0, 0.11, 0.23, 0.3456, 0.47, 0.5891, 0.71, 0.8333, 0.95, 1.07, 1.19, 1.31])


def _cs(*on: int) -> np.ndarray:
    cs = np.zeros(T.size, dtype=bool)
    cs[list(on)] = True
    return cs


@pytest.mark.parametrize(
    ("cs", "us_onset", "timing"),
    [
        # CS on at ticks 2-4, off from 5, US at 7: 0.8333 - 0.23 and 0.8333 - 0.5891.
        (_cs(2, 3, 4), 7, (0.603, 0.244)),
        # CS off at the US tick itself (on 2-6, on again at 8): a gap of 0.
        (_cs(2, 3, 4, 5, 6, 8), 7, (0.603, 0.0)),
        # CS on from the first tick (0-2), US at 6: from t[0]; off from tick 3: 0.71 - 0.3456.
        (_cs(0, 1, 2), 6, (0.71, 0.364)),
        # CS on at tick 0 only, US at 3: 0.3456 - 0 and 0.3456 - 0.11.
        (_cs(0), 3, (0.346, 0.236)),
        # CS still on at the US (on 1-9, US at 5): an onset, no gap.
        (_cs(1, 2, 3, 4, 5, 6, 7, 8, 9), 5, (0.5891 - 0.11, None)),
        # CS never on before the US: neither.
        (_cs(9), 4, (None, None)),
    ],
)
def test_the_pairing_is_timed_from_the_cs_onset_and_offset_before_the_first_us(
    cs, us_onset, timing
) -> None:
    """(first US onset - the CS onset before it, first US onset - the CS offset before it when
    the CS was off again), in seconds rounded to the millisecond (module docstring)."""
    onset, offset = metrics._pairing_timing(T, cs, np.array([us_onset, us_onset + 2]))
    expected_onset, expected_offset = timing
    assert onset == (None if expected_onset is None else round(expected_onset, 3))
    assert offset == expected_offset


def test_without_a_us_onset_the_pairing_has_no_timing() -> None:
    assert metrics._pairing_timing(T, _cs(1, 2), np.array([], dtype=int)) == (None, None)


def test_the_run_wide_figures_are_rounded_as_metrics_json_states() -> None:
    """docs/experiment.md: sim_time_s, wall_time_s and the realtime factor to 0.01, rho1 to
    1e-6, speeds to 1e-4. 14 ticks 0.5012345 s apart: 6.5160485 s; v below NORMAL_V all along,
    so every tick from 1.5 s on is at normal speed, 0.123456 m/s."""
    t = [0.5012345 * k for k in range(14)]
    columns = _table(t, [0.0] * 14, [0.123456] * 14)
    columns["rho1"] = [0.0] * 13 + [0.12345678]
    result = _summary(columns, wall_time_s=0.56789)
    assert (result["sim_time_s"], result["wall_time_s"]) == (6.52, 0.57)
    assert result["realtime_factor"] == 11.47  # 6.5160485 / 0.56789 = 11.474
    assert result["rho1_final"] == 0.123457
    assert result["speed_normal_m_s"] == 0.1235
