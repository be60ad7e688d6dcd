"""tick_statistics, which writes the tick rows of the performance table, on tick times built by
hand: a 14 Hz grid with one slot missed and one tick 5 ms late."""

from __future__ import annotations

import math

import pytest
from amos_bench.tick import tick_statistics

PERIOD_S = 1.0 / 14.0


def _grid(missing: int | None, late: int, late_s: float, ticks: int = 28) -> list[float]:
    return [
        0.010 + k * PERIOD_S + (late_s if k == late else 0.0) for k in range(ticks) if k != missing
    ]


def test_a_missed_slot_and_a_late_tick_are_counted_and_measured() -> None:
    stats = tick_statistics(_grid(missing=10, late=20, late_s=0.005))
    assert stats["ticks"] == 27
    assert stats["missed_ticks"] == 1
    # The tick after the missed slot is that slot's tick, a whole period late; nothing else is
    # 10 ms late. The 5 ms tick shifts the grid's phase (the circular mean of 27 ticks, one
    # of them 0.44 rad off) by 0.18 ms, so it is 4.82 ms late.
    assert stats["worst_late_ms"] == pytest.approx(1000 * PERIOD_S, abs=1e-3)
    assert stats["late_over_10ms"] == 1
    assert stats["median_late_ms"] == 0.0
    # Periods: the gap over the missed slot is two periods; the late tick makes one 5 ms long
    # and the next 5 ms short.
    assert stats["max_period_ms"] == pytest.approx(2000 * PERIOD_S, abs=1e-3)
    assert stats["min_period_ms"] == pytest.approx(1000 * PERIOD_S - 5.0, abs=1e-3)


def test_a_late_tick_is_late_by_its_delay_less_the_phase_it_moves() -> None:
    stats = tick_statistics(_grid(missing=None, late=20, late_s=0.005))
    angle = 2 * math.pi * 0.005 / PERIOD_S
    phase_ms = math.atan2(math.sin(angle), 27 + math.cos(angle)) / (2 * math.pi) * 1000 * PERIOD_S
    assert stats["missed_ticks"] == 0 and stats["late_over_10ms"] == 0
    assert stats["worst_late_ms"] == pytest.approx(5.0 - phase_ms, abs=1e-3)


def test_a_steady_grid_with_an_offset_is_never_late() -> None:
    stats = tick_statistics([0.5 + k * PERIOD_S for k in range(50)])
    assert stats["missed_ticks"] == 0 and stats["worst_late_ms"] == 0.0
    assert stats["mean_period_ms"] == pytest.approx(1000 * PERIOD_S, abs=1e-4)
    assert stats["std_ms"] == pytest.approx(0.0, abs=1e-4)


def test_fewer_than_three_ticks_give_no_statistics() -> None:
    assert tick_statistics([0.0, PERIOD_S]) == {"ticks": 2, "std_ms": None, "worst_late_ms": None}
